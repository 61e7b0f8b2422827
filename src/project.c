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

float axc__solve_radius(const axc_model *m, float R, float Z, int use_shift,
                        float rho)
{
    /* Stop at a step of ~1 ulp of the valid radius, or when Newton steps stop
       shrinking quadratically near that size: the rounding noise of G. */
    const float tol = m->rho_valid * (1.0f / 8388608.0f);
    float lo = 0.0f, hi = m->rho_valid, previous = hi;
    for (int i = 0; i < SOLVER_MAX_ITERATIONS; ++i) {
        float df, g = 0.0f, dg = 0.0f;
        const float f = axc__radial_eval(&m->distortion, rho, &df);
        if (use_shift) g = axc__radial_eval(&m->viewpoint_shift, rho, &dg);
        const float G = R * f - (Z - g) * rho;
        const float dG = R * df - Z + g + rho * dg;
        if (G > 0.0f) lo = rho;
        else if (G < 0.0f) hi = rho;
        else return rho;
        float next = rho - G / dG;
        float step = fabsf(next - rho);
        if (next >= lo && next <= hi) { /* closed: a sub-ulp step may land on rho */
            if (step <= tol || (step < 64.0f * tol && step > 0.5f * previous)) return next;
        } else { /* Newton left the bracket (or dG has the wrong sign): bisect */
            next = 0.5f * (lo + hi);
            step = fabsf(next - rho);
            if (step <= tol) return next;
        }
        previous = step;
        rho = next;
    }
    return rho;
}

/* Stereographic-like angle coordinate of the direction (R, Z):
   w = tan(a/2) / (1 + tan(a/2)), a = atan2(R, Z). It grows smoothly from 0 on
   the axis to 1 straight backwards with dw/da in [1/4, 1/2], needs no
   trigonometry and stays accurate past 90 degrees. */
static float angle_coordinate(float R, float Z)
{
    const float L = sqrtf(R * R + Z * Z);
    const float s = (Z >= 0.0f) ? L + Z : R * R / (L - Z);
    return R / (s + R);
}

/* Starting radius from the central guess table (linear interpolation). */
static float guess_radius(const axc_model *m, float R, float Z)
{
    const float x = angle_coordinate(R, Z) * m->guess_step_inverse;
    const int32_t i = (int32_t)x;
    if (i >= AXC_GUESS_SAMPLES - 1) return m->rho_valid;
    const float a = x - (float)i;
    return m->guess_rho[i] + a * (m->guess_rho[i + 1] - m->guess_rho[i]);
}

static int project_core(const axc_model *m, float X, float Y, float Z,
                        int use_shift, float pixel[2], float jacobian[6])
{
    const float R = sqrtf(X * X + Y * Y);
    const float g_axis = use_shift ? m->axis_shift : 0.0f;
    float rho = 0.0f, k, rho_R, rho_Z;

    if (R == 0.0f) {
        /* On the axis: the ray of rho = 0 (origin (0,0,g(0)), looking +z). */
        const float depth = Z - g_axis;
        if (depth == 0.0f) return AXC_E_DEGENERATE;
        if (depth < 0.0f) return AXC_E_OUT_OF_FOV;
        /* Limit of rho / R for R -> 0: f(0) / (Z - g(0)); dG/drho = -depth. */
        k = axc__radial_eval(&m->distortion, 0.0f, 0) / depth;
        rho_R = k;
        rho_Z = 0.0f;
    } else {
        const float valid_g = use_shift ? m->valid_shift : 0.0f;
        if (R * m->valid_distortion - (Z - valid_g) * m->rho_valid > 0.0f)
            return AXC_E_OUT_OF_FOV;
        rho = guess_radius(m, R, Z - g_axis);
        if (use_shift) /* refine the guess with the shift at that radius */
            rho = guess_radius(m, R, Z - axc__radial_eval(&m->viewpoint_shift, rho, 0));
        rho = axc__solve_radius(m, R, Z, use_shift, rho);
        k = rho / R;
        rho_R = rho_Z = 0.0f;
        if (jacobian) {
            float df, g = 0.0f, dg = 0.0f;
            const float f = axc__radial_eval(&m->distortion, rho, &df);
            if (use_shift) g = axc__radial_eval(&m->viewpoint_shift, rho, &dg);
            const float dG = R * df - Z + g + rho * dg;
            rho_R = -f / dG;   /* implicit function theorem on G(rho; R, Z) */
            rho_Z = rho / dG;
        }
    }

    float J_sensor[4];
    axc__ideal_to_pixel(m, k * X, k * Y, pixel, jacobian ? J_sensor : 0);
    if (jacobian) {
        /* x = (rho/R) X: d/dX = k + cX^2 (rho_R - k), d/dZ = cX rho_Z, ... */
        const float cx = (R > 0.0f) ? X / R : 0.0f, cy = (R > 0.0f) ? Y / R : 0.0f;
        const float e = rho_R - k;
        const float Jxy[6] = {k + cx * cx * e, cx * cy * e, cx * rho_Z,
                              cx * cy * e, k + cy * cy * e, cy * rho_Z};
        for (int r = 0; r < 2; ++r)
            for (int c = 0; c < 3; ++c)
                jacobian[3 * r + c] = J_sensor[2 * r] * Jxy[c] +
                                      J_sensor[2 * r + 1] * Jxy[3 + c];
    }
    return AXC_OK;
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

/* Projection where the scale of P does not matter (a direction, or any point
   for a central model). */
static int project_homogeneous(const axc_model *m, const float P[3], float pixel[2],
                               float jacobian[6])
{
    const float s = max_abs3(P[0], P[1], P[2]);
    if (s == 0.0f) return AXC_E_DEGENERATE;
    if (s >= RESCALE_BELOW && s <= RESCALE_ABOVE)
        return project_core(m, P[0], P[1], P[2], 0, pixel, jacobian);
    const float k = 1.0f / s;
    int err = project_core(m, P[0] * k, P[1] * k, P[2] * k, 0, pixel, jacobian);
    if (!err && jacobian)
        for (int i = 0; i < 6; ++i) jacobian[i] *= k;
    return err;
}

int axc_project(const axc_model *model, const float point[3], float pixel[2],
                float jacobian[6])
{
    if (!model || !point || !pixel) return AXC_E_ARGUMENT;
    if (!is_finite3(point)) return AXC_E_NONFINITE_INPUT;
    if (model->central) return project_homogeneous(model, point, pixel, jacobian);
    const float s = max_abs3(point[0], point[1], point[2] - model->axis_shift);
    /* At 1e15 m the viewpoint shift is far below float resolution: a direction. */
    if (s > RESCALE_ABOVE) return project_homogeneous(model, point, pixel, jacobian);
    if (s < RESCALE_BELOW) return AXC_E_DEGENERATE; /* at the axial ray origin */
    return project_core(model, point[0], point[1], point[2], 1, pixel, jacobian);
}

int axc_project_direction(const axc_model *model, const float direction[3],
                          float pixel[2], float jacobian[6])
{
    if (!model || !direction || !pixel) return AXC_E_ARGUMENT;
    if (!is_finite3(direction)) return AXC_E_NONFINITE_INPUT;
    return project_homogeneous(model, direction, pixel, jacobian);
}

int axc_unproject(const axc_model *model, const float pixel[2], float origin[3],
                  float direction[3])
{
    float ideal[2];
    if (!model || !pixel || !direction) return AXC_E_ARGUMENT;
    if (!((pixel[0] - pixel[0]) + (pixel[1] - pixel[1]) == 0.0f))
        return AXC_E_NONFINITE_INPUT;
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
    if (!model || !sin_max || !cos_max) return AXC_E_ARGUMENT;
    const float r = model->rho_valid, f = model->valid_distortion;
    const float inv = 1.0f / sqrtf(r * r + f * f);
    *sin_max = r * inv;
    *cos_max = f * inv;
    return AXC_OK;
}
