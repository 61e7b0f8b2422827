/* Radial functions f(rho) and g(rho): polynomial in t = rho / rho_ref, or a
   uniformly sampled table with a Catmull-Rom (cubic Hermite) interpolant. */
#include "internal.h"

/* Horner's scheme for p(s) = sum v[i] s^i and p'(s) together. */
static float horner(const float *v, int32_t n, float s, float *dp)
{
    float p = v[n - 1], d = 0.0f;
    for (int32_t i = n - 2; i >= 0; --i) {
        d = d * s + p;
        p = p * s + v[i];
    }
    *dp = d;
    return p;
}

/* Catmull-Rom on uniform samples. The table is mirrored at rho = 0 (sample -1
   equals sample 1: an even function, flat at the centre) and extended
   linearly past its end (one-sided tangent at the last sample). */
static float table_eval(const axc_radial *r, float rho, float *deriv)
{
    const float *y = r->value;
    const int32_t n = r->count;
    const float x = rho * r->scale;
    /* clamp before converting: a float -> int conversion out of range is UB */
    const int32_t i = (x < 1.0f) ? 0 : (x < (float)(n - 2)) ? (int32_t)x : n - 2;
    const float u = x - (float)i;
    const float y0 = y[i], y1 = y[i + 1];
    const float ym = (i > 0) ? y[i - 1] : y[1];
    const float yp = (i + 2 < n) ? y[i + 2] : 2.0f * y1 - y0;
    const float m0 = 0.5f * (y1 - ym), m1 = 0.5f * (yp - y0);
    const float u2 = u * u, u3 = u2 * u;
    *deriv = ((6.0f * u2 - 6.0f * u) * (y0 - y1) + (3.0f * u2 - 4.0f * u + 1.0f) * m0 +
              (3.0f * u2 - 2.0f * u) * m1) * r->scale;
    return (2.0f * u3 - 3.0f * u2 + 1.0f) * y0 + (u3 - 2.0f * u2 + u) * m0 +
           (-2.0f * u3 + 3.0f * u2) * y1 + (u3 - u2) * m1;
}

float axc__radial_eval(const axc_radial *r, float rho, float *deriv)
{
    float value = 0.0f, d = 0.0f;
    if (r->kind == AXC_RADIAL_POLY) {
        const float t = rho * r->scale;
        value = horner(r->value, r->count, r->even_only ? t * t : t, &d);
        if (r->even_only) d *= 2.0f * t; /* f(t) = p(t^2): f' = 2t p'(t^2) */
        d *= r->scale;
    } else if (r->kind == AXC_RADIAL_TABLE) {
        value = table_eval(r, rho, &d);
    }
    if (deriv) *deriv = d;
    return value;
}
