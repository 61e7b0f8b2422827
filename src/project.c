/* Projection (point or direction -> pixel) and back-projection (pixel -> ray).
 *
 * A ray of the ideal-plane point (x, y) is (0, 0, g(rho)) + d (x, y, f(rho)).
 * For a point P = (X, Y, Z), R = |(X, Y)|, comparing components gives
 * d = R / rho and rho (Z - g(rho)) = R f(rho), so rho is the root of
 *
 *     G(rho) = R f(rho) - (Z - g(rho)) rho                      (Tezaur (11),
 *                                                   corrected: rho g(rho))
 * and then (x, y) = (rho / R) (X, Y)  (Tezaur (12)). For a direction g drops
 * out. G(0) = R f(0) > 0; the point is in view iff G(rho_valid) <= 0.
 */
#include <math.h>
#include "internal.h"

#define SOLVER_MAX_ITERATIONS 60

static int is_finite3(const float v[3])
{
    /* x - x is 0 for finite x and NaN otherwise; the sum propagates NaN. */
    float s = (v[0] - v[0]) + (v[1] - v[1]) + (v[2] - v[2]);
    return s == 0.0f;
}





static int is_finite2(const float v[2])
{
    return (v[0] - v[0]) + (v[1] - v[1]) == 0.0f;
}

float axc__solve_radius(const axc_model *m, float R, float Z, int use_shift,
                        float rho)
{
    /* Target: about one float ulp of the valid radius. A Newton step of size
       d leaves an error of at most max|G''| d^2 / (2 |G'|); once that bound is
       below the target the step's result is returned, so a good start needs a
       single evaluation. max|G''| comes from curvature bounds found at init. */
    const float tol = m->rho_valid * (1.0f / 8388608.0f);
    const float ddG = R * m->distortion_curvature + (use_shift ? m->shift_curvature : 0.0f);
    float lo = 0.0f, hi = m->rho_valid;
    for (int i = 0; i < SOLVER_MAX_ITERATIONS; ++i) {
        float df, g = 0.0f, dg = 0.0f;
        const float f = axc__radial_eval(&m->distortion, rho, &df);
        if (use_shift) g = axc__radial_eval(&m->viewpoint_shift, rho, &dg);
        const float G = R * f - (Z - g) * rho;
        const float dG = R * df - Z + g + rho * dg;
        if (G > 0.0f) lo = rho;
        else if (G < 0.0f) hi = rho;
        else return rho;
        const float step = G / dG, next = rho - step;
        if (next >= lo && next <= hi) { /* closed: a sub-ulp step may land on rho */
            if (ddG * step * step <= 2.0f * fabsf(dG) * tol) return next;
            rho = next;
        } else { /* Newton left the bracket (or dG has the wrong sign): bisect */
            rho = 0.5f * (lo + hi);
            if (hi - lo <= tol) return rho;
        }
    }
    return rho;
}

/* Starting radius: the central guess table (linear interpolation) at the
   angle of (R, Z - g(0)), then a first-order correction for the shift of the
   ray origin at that radius: with a = w in front, 2 - w behind, dw/dZ = -a^2/R,
   so moving the origin up by dg moves w by a^2 dg / R. */
static float start_radius(const axc_model *m, float R, float Z, float inv_R, int use_shift)
{
    const float Zc = Z - (use_shift ? m->axis_shift : 0.0f);
    const float w = axc__angle_coordinate(R, Zc);
    const float x = w * m->guess_step_inverse;
    if (!(x < (float)(AXC_GUESS_SAMPLES - 1))) return m->rho_valid; /* also NaN */
    const int32_t i = (int32_t)x;
    const float slope = m->guess_rho[i + 1] - m->guess_rho[i]; /* per step */
    float rho = m->guess_rho[i] + (x - (float)i) * slope;
    if (use_shift) {
        const float dg = axc__radial_eval(&m->viewpoint_shift, rho, 0) - m->axis_shift;
        const float a = (Zc >= 0.0f) ? w : 2.0f - w;
        rho += slope * m->guess_step_inverse * a * a * inv_R * dg;
        if (!(rho > 0.0f)) rho = 0.0f;
        if (rho > m->rho_valid) rho = m->rho_valid;
    }
    return rho;
}

/* Points far from the usual scale are rescaled before squaring so X^2 + Y^2
   neither overflows nor underflows; the Jacobian scales back. */
#define RESCALE_ABOVE 1e15f
#define RESCALE_BELOW 1e-15f

static float max_abs3(float a, float b, float c)
{
    float m = fabsf(a);
    if (fabsf(b) > m) m = fabsf(b);
    if (fabsf(c) > m) m = fabsf(c);
    return m;
}

/* Point (use_shift) or direction -> pixel. */
static int project(const axc_model *m, const float P[3], int use_shift, float pixel[2],
                   float jacobian[6])
{
    if (!m || !P || !pixel || !(m->rho_valid > 0.0f)) return AXC_E_ARGUMENT; /* not a model */
    if (!is_finite3(P)) return AXC_E_NONFINITE_INPUT;
    use_shift = use_shift && !m->central;
    float g_axis = use_shift ? m->axis_shift : 0.0f, scale = 1.0f;
    float X = P[0], Y = P[1], Z = P[2];
    /* Common case first: R and Z of ordinary size, nothing to rescale. */
    const float R2 = X * X + Y * Y;
    if (!(R2 >= RESCALE_BELOW * RESCALE_BELOW && R2 <= RESCALE_ABOVE * RESCALE_ABOVE &&
          fabsf(Z) <= RESCALE_ABOVE)) {
        float s = max_abs3(X, Y, Z - g_axis);
        /* At 1e15 m the viewpoint shift is far below float resolution: a direction. */
        if (s > RESCALE_ABOVE) {
            use_shift = 0;
            g_axis = 0.0f;
            s = max_abs3(X, Y, Z);
        }
        /* Without the shift the scale of P does not matter. */
        if (use_shift ? s < RESCALE_BELOW : s == 0.0f) return AXC_E_DEGENERATE;
        if (!use_shift && (s < RESCALE_BELOW || s > RESCALE_ABOVE)) scale = 1.0f / s;
        X *= scale;
        Y *= scale;
        Z *= scale;
    }
    const float R = sqrtf(X * X + Y * Y);
    float rho = 0.0f, k;

    if (R == 0.0f) {
        /* On the axis: the ray of rho = 0 (origin (0,0,g(0)), looking +z);
           rho / R -> f(0) / (Z - g(0)). */
        if (!(Z - g_axis > 0.0f)) return AXC_E_OUT_OF_FOV;
        k = axc__radial_eval(&m->distortion, 0.0f, 0) / (Z - g_axis);
    } else {
        const float valid_g = use_shift ? m->valid_shift : 0.0f;
        if (R * m->valid_distortion - (Z - valid_g) * m->rho_valid > 0.0f)
            return AXC_E_OUT_OF_FOV;
        const float inv_R = 1.0f / R;
        rho = axc__solve_radius(m, R, Z, use_shift, start_radius(m, R, Z, inv_R, use_shift));
        k = rho * inv_R;
    }

    float J_sensor[4], uv[2], J[6];
    axc__ideal_to_pixel(m, (R > 0.0f) ? k * X : 0.0f, (R > 0.0f) ? k * Y : 0.0f, uv, J_sensor);
    if (!is_finite2(uv)) return AXC_E_RESULT_RANGE;
    if (jacobian) {
        /* Implicit function theorem on G(rho; R, Z): rho_R = -f / G', rho_Z =
           rho / G' (at R = 0 too: G' = g(0) - Z and rho_R = k). Then x = k X:
           dx/dX = k + cX^2 (rho_R - k), dx/dY = cX cY (rho_R - k), dx/dZ = cX rho_Z. */
        float df, g = 0.0f, dg = 0.0f;
        const float f = axc__radial_eval(&m->distortion, rho, &df);
        if (use_shift) g = axc__radial_eval(&m->viewpoint_shift, rho, &dg);
        const float dG = R * df - Z + g + rho * dg;
        const float rho_Z = rho / dG, e = -f / dG - k;
        const float cx = (R > 0.0f) ? X / R : 0.0f, cy = (R > 0.0f) ? Y / R : 0.0f;
        const float Jxy[6] = {k + cx * cx * e, cx * cy * e, cx * rho_Z,
                              cx * cy * e, k + cy * cy * e, cy * rho_Z};
        for (int r = 0; r < 2; ++r)
            for (int c = 0; c < 3; ++c)
                J[3 * r + c] = (J_sensor[2 * r] * Jxy[c] + J_sensor[2 * r + 1] * Jxy[3 + c]) * scale;
        /* Infinite at the very edge of the field of view, where dtheta/drho = 0. */
        if (!is_finite3(J) || !is_finite3(J + 3)) return AXC_E_RESULT_RANGE;
        for (int i = 0; i < 6; ++i) jacobian[i] = J[i];
    }
    pixel[0] = uv[0];
    pixel[1] = uv[1];
    return AXC_OK;
}

int axc_project(const axc_model *model, const float point[3], float pixel[2],
                float jacobian[6])
{
    return project(model, point, 1, pixel, jacobian);
}

int axc_project_direction(const axc_model *model, const float direction[3],
                          float pixel[2], float jacobian[6])
{
    return project(model, direction, 0, pixel, jacobian);
}

int axc_unproject(const axc_model *model, const float pixel[2], float origin[3],
                  float direction[3])
{
    float ideal[2];
    if (!model || !pixel || !direction || !(model->rho_valid > 0.0f)) return AXC_E_ARGUMENT;
    if (!is_finite2(pixel)) return AXC_E_NONFINITE_INPUT;
    int err = axc__pixel_to_ideal(model, pixel[0], pixel[1], ideal);
    if (err) return err;
    const float rho = sqrtf(ideal[0] * ideal[0] + ideal[1] * ideal[1]);
    if (!(rho <= model->rho_valid)) return AXC_E_OUT_OF_FOV;
    const float f = axc__radial_eval(&model->distortion, rho, 0);
    const float inv = 1.0f / sqrtf(ideal[0] * ideal[0] + ideal[1] * ideal[1] + f * f);
    direction[0] = ideal[0] * inv;
    direction[1] = ideal[1] * inv;
    direction[2] = f * inv;
    if (origin) {
        origin[0] = origin[1] = 0.0f;
        origin[2] = model->central ? 0.0f
                                   : axc__radial_eval(&model->viewpoint_shift, rho, 0);
    }
    return AXC_OK;
}

int axc_field_of_view(const axc_model *model, float *sin_max, float *cos_max)
{
    if (!model || !sin_max || !cos_max || !(model->rho_valid > 0.0f)) return AXC_E_ARGUMENT;
    const float r = model->rho_valid, f = model->valid_distortion; /* both < 1e9 */
    const float inv = 1.0f / sqrtf(r * r + f * f);
    *sin_max = r * inv;
    *cos_max = f * inv;
    return AXC_OK;
}
