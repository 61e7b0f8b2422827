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

/* Catmull-Rom on uniform samples: on segment i, with u in [0, 1] and
   tangents (y[i+1] - y[i-1]) / 2, the cubic ((a u + b) u + c) u + d. The table
   is mirrored at rho = 0 (sample -1 equals sample 1: an even function, flat at
   the centre) and extended linearly past its end (sample n = 2 y[n-1] - y[n-2]). */
static float table_eval(const axc_radial *r, float rho, float *deriv)
{
    const float *y = r->value;
    const int32_t n = r->count;
    const float x = rho * r->scale;
    /* clamp before converting: a float -> int conversion out of range is UB */
    const int32_t i = (x < 1.0f) ? 0 : (x < (float)(n - 2)) ? (int32_t)x : n - 2;
    const float u = x - (float)i;
    const float p0 = (i > 0) ? y[i - 1] : y[1], p1 = y[i], p2 = y[i + 1];
    const float p3 = (i + 2 < n) ? y[i + 2] : 2.0f * p2 - p1;
    const float a = 1.5f * (p1 - p2) + 0.5f * (p3 - p0);
    const float b = p0 - 2.5f * p1 + 2.0f * p2 - 0.5f * p3;
    const float c = 0.5f * (p2 - p0);
    *deriv = ((3.0f * a * u + 2.0f * b) * u + c) * r->scale;
    return ((a * u + b) * u + c) * u + p1;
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
