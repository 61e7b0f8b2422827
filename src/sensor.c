/* Sensor transform between the ideal image plane and pixels (Tezaur eq. (5),
   (6) in general form): pixel = stretch * x / (1 + projective . x) + centre. */
#include "internal.h"

void axc__ideal_to_pixel(const axc_model *m, float x, float y, float pixel[2],
                         float jacobian[4])
{
    const float *S = m->stretch, *q = m->projective;
    const float iw = 1.0f / (1.0f + q[0] * x + q[1] * y);
    const float su = (S[0] * x + S[1] * y) * iw;
    const float sv = (S[2] * x + S[3] * y) * iw;
    pixel[0] = su + m->centre[0];
    pixel[1] = sv + m->centre[1];
    if (jacobian) {
        jacobian[0] = (S[0] - su * q[0]) * iw;
        jacobian[1] = (S[1] - su * q[1]) * iw;
        jacobian[2] = (S[2] - sv * q[0]) * iw;
        jacobian[3] = (S[3] - sv * q[1]) * iw;
    }
}

int axc__pixel_to_ideal(const axc_model *m, float u, float v, float ideal[2])
{
    /* Inverse of [[S, 0], [q^T, 1]] is [[S^-1, 0], [-q^T S^-1, 1]]. */
    const float *Si = m->stretch_inverse, *q = m->projective;
    const float du = u - m->centre[0], dv = v - m->centre[1];
    const float xs = Si[0] * du + Si[1] * dv;
    const float ys = Si[2] * du + Si[3] * dv;
    const float w = 1.0f - q[0] * xs - q[1] * ys;
    if (!(w > 0.0f)) return AXC_E_OUT_OF_FOV; /* beyond the horizon */
    ideal[0] = xs / w;
    ideal[1] = ys / w;
    return AXC_OK;
}
