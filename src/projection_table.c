/* Fast projection table (axcam_map.h section 2): point -> pixel without
 * solving Tezaur (11) per point.
 *
 * Measure the point from the ray origin of the valid radius, P' = P - (0, 0,
 * g_v): with a its angle to the axis and s = 1 / |P'|, Tezaur (11) divided
 * by |P'| reads
 *
 *     sin(a) f(rho) - (cos(a) - s (g(rho) - g_v)) rho = 0,
 *
 * so rho depends on (a, s) only, and the edge of the field of view (rho =
 * rho_v, where g(rho) = g_v) is the fixed angle a_v whatever s is: the edge
 * ray from (0, 0, g_v) holds the points at rho_v. The table holds T = rho /
 * sin(a) over v = sin^2(a / 2) = (1 - cos a) / 2 in [0, v_edge] and s in
 * [0, s_max], s_max = 1 / (min_distance - |g_v|). T is smooth in both (even
 * in a, so smooth in v, with no kink at 90 degrees; analytic in s), and the
 * lookup is cheap: with n = 1 / |P'| (one sqrtf, one division), cos a = Z' n
 * and sin a = R n, so the ideal-plane point is
 *
 *     (x, y) = (rho / R) (X, Y) = T n (X, Y),
 *
 * no 1 / R, no trigonometry, and the node index is an affine function of
 * Z' n (uniform grid in v: no division, no per-distance scaling).
 *
 * Layout: one record per angle interval [v_i, v_i+1], i < angle_samples - 1,
 * of 4 x K floats (K = distance_samples terms in s, 1 for a central model):
 * record[4 k + l] is the coefficient of sigma^k t^l, sigma = s / s_max in
 * [0, 1], t in [0, 1] the position in the interval:
 *
 *     T(t, sigma) = sum_k sigma^k sum_l record[4 k + l] t^l.
 *
 * In t it is the cubic through the 4 nodes around the interval (one-sided at
 * the ends: cubic Lagrange interpolation); in sigma, the polynomial through
 * the K Chebyshev-Lobatto nodes (sigma = 0, the direction, is one of them).
 * Every node value comes from the runtime's solver; the lookup touches one
 * record (16 K bytes, contiguous) and has no data-dependent branch. The
 * field-of-view test is axc_project's (G(rho_valid) <= 0, i.e. a <= a_v)
 * read on the node index, with a 2^-20 slack for rounding.
 */
#include <math.h>
#include "internal.h"
#include "axcam_map.h"

#define MIN_SAMPLES 4u
#define MAX_ANGLE_SAMPLES 65536u
#define MIN_TERMS 2u
#define MAX_TERMS 8u
/* Above this |P|^2 a point is rescaled before squaring and, for a
   non-central model, served as a direction (s = 0): at 1e12 m the viewpoint
   shift is far below float resolution. */
#define FAR_SQUARED 1e24f
/* Below this |P|^2 a point of a central model is rescaled (scale does not
   matter there). Non-central points are at least min_distance away. */
#define NEAR_SQUARED 1e-24f
/* Smallest sin(a) at the edge of the field of view: T = rho / sin(a) must
   stay moderate (a field of view up to about 354 degrees). */
#define MIN_EDGE_SINE 0.05f
/* Relative width of the field-of-view test's tolerance: 2^-20. */
#define EDGE_SLACK 9.5367431640625e-7f

/* Chebyshev-Lobatto nodes on [0, 1], (1 - cos(pi j / (K - 1))) / 2, for
   K = 2 .. MAX_TERMS (row K - 2). */
static const float lobatto[MAX_TERMS - 1u][MAX_TERMS] = {
    {0.0f, 1.0f},
    {0.0f, 0.5f, 1.0f},
    {0.0f, 0.25f, 0.75f, 1.0f},
    {0.0f, 0.14644660940672624f, 0.5f, 0.8535533905932738f, 1.0f},
    {0.0f, 0.09549150281252629f, 0.3454915028125263f, 0.6545084971874737f,
     0.9045084971874737f, 1.0f},
    {0.0f, 0.0669872981077807f, 0.25f, 0.5f, 0.75f, 0.9330127018922193f, 1.0f},
    {0.0f, 0.0495155660487904f, 0.1882550990706332f, 0.3887395330218428f,
     0.6112604669781572f, 0.8117449009293668f, 0.9504844339512096f, 1.0f},
};

static int table_terms(const axc_model *m, uint32_t angle_samples,
                       uint32_t distance_samples, uint32_t *terms)
{
    if (!m || !(m->rho_valid > 0.0f)) return 0;
    if (angle_samples < MIN_SAMPLES || angle_samples > MAX_ANGLE_SAMPLES) return 0;
    if (m->central) {
        *terms = 1u; /* rho does not depend on the distance */
        return 1;
    }
    if (distance_samples < MIN_TERMS || distance_samples > MAX_TERMS) return 0;
    *terms = distance_samples;
    return 1;
}

size_t axc_projection_table_size(const axc_model *model, uint32_t angle_samples,
                                 uint32_t distance_samples)
{
    uint32_t terms;
    if (!table_terms(model, angle_samples, distance_samples, &terms)) return 0;
    /* at most 65535 * 32 floats: no overflow */
    return (size_t)(angle_samples - 1u) * 4u * terms * sizeof(float);
}

/* Coefficients (in place) of the polynomial through (x[j], y[j]), j < n:
   Newton's divided differences, then expanded to powers of x. */
static void interpolate(const float *x, float *y, uint32_t n)
{
    for (uint32_t j = 1; j < n; ++j)
        for (uint32_t i = n - 1u; i >= j; --i) y[i] = (y[i] - y[i - 1u]) / (x[i] - x[i - j]);
    /* p = y[n-1]; p = p (x - x[j]) + y[j] for j = n-2 .. 0, coefficients in y */
    for (uint32_t j = n - 1u; j-- > 0u;) {
        /* y[j+1 ..] holds p's coefficients; multiply by (x - x[j]) and add y[j] */
        const float c = y[j];
        y[j] = 0.0f;
        for (uint32_t i = j; i + 1u < n; ++i) y[i] -= x[j] * y[i + 1u];
        y[j] += c;
    }
}

/* T at angle node i (v = i / (angle_samples - 1) v_edge) for every sigma
   node, as coefficients of the polynomial in sigma. rho[k]: the previous
   node's radii (the solver's start), updated. */
static void node_terms(const axc_model *m, const axc_projection_table *t, uint32_t i,
                       uint32_t intervals, float v_edge, float edge_T, float s_max,
                       float f0, float *rho, float *out)
{
    const uint32_t K = t->distance_samples;
    const float *sigma = (K > 1u) ? lobatto[K - 2u] : 0;
    const float gv = t->shift, g0 = m->central ? 0.0f : m->axis_shift;
    for (uint32_t k = 0; k < K; ++k) {
        const float s = (K > 1u) ? sigma[k] * s_max : 0.0f;
        if (i == 0u) {
            /* on the axis rho / sin(a) -> f(0) / (cos a + s (g_v - g(0))) */
            out[k] = f0 / (1.0f + s * (gv - g0));
        } else if (i == intervals) {
            /* the edge ray from (0, 0, g_v): rho_v / sin(a_v) = |(f_v, rho_v)| */
            out[k] = edge_T;
        } else {
            const float v = (float)i / (float)intervals * v_edge;
            const float C = 1.0f - 2.0f * v, S = 2.0f * sqrtf(v * (1.0f - v));
            /* the point (S, C) / s + (0, 0, g_v): the runtime's solver */
            rho[k] = (s > 0.0f) ? axc__solve_radius(m, S / s, C / s + gv, 1, rho[k])
                                : axc__solve_radius(m, S, C, 0, rho[k]);
            out[k] = rho[k] / S;
        }
    }
    if (K > 1u) interpolate(sigma, out, K);
}

int axc_projection_table_build(axc_projection_table *table, const axc_model *model,
                               float min_distance, uint32_t angle_samples,
                               uint32_t distance_samples, void *buffer, size_t capacity)
{
    uint32_t K;
    if (!table || !model || !buffer || !(model->rho_valid > 0.0f)) return AXC_E_ARGUMENT;
    if (!table_terms(model, angle_samples, distance_samples, &K)) return AXC_E_ARGUMENT;
    if (((uintptr_t)buffer & 3u) != 0u) return AXC_E_ALIGNMENT;
    if (capacity < axc_projection_table_size(model, angle_samples, distance_samples))
        return AXC_E_BUFFER_TOO_SMALL;

    const float rv = model->rho_valid, fv = model->valid_distortion;
    const float gv = model->central ? 0.0f : model->valid_shift;
    const float g0 = model->central ? 0.0f : model->axis_shift;
    float s_max = 0.0f;
    if (!model->central) {
        if (!(min_distance >= 1e-6f && min_distance < 3e38f)) return AXC_E_ARGUMENT;
        /* Points well beyond the ray origins. */
        if (!(fabsf(g0) <= 0.5f * min_distance && fabsf(gv) <= 0.5f * min_distance))
            return AXC_E_ARGUMENT;
        /* |P'| >= |P| - |g_v| >= min_distance - |g_v| */
        s_max = 1.0f / (min_distance - fabsf(gv));
    }

    axc_projection_table t;
    for (int i = 0; i < 2; ++i) t.centre[i] = model->centre[i];
    for (int i = 0; i < 4; ++i) t.stretch[i] = model->stretch[i];
    for (int i = 0; i < 2; ++i) t.projective[i] = model->projective[i];
    t.sensor_kind = model->sensor_kind;
    t.angle_samples = angle_samples;
    t.distance_samples = K;
    t.min_distance = model->central ? 0.0f : min_distance;
    t.distance_scale = model->central ? 0.0f : 1.0f / s_max;
    /* rho_valid and f_v are below 1e6 and 1e8: the squares fit a float */
    const float N = sqrtf(fv * fv + rv * rv);
    /* the edge direction from (0, 0, g_v): (sin, cos) = (rho_v, f_v) / N */
    const float edge_sin = rv / N, edge_cos = fv / N;
    if (!(edge_sin >= MIN_EDGE_SINE || edge_cos > 0.0f)) return AXC_E_ARGUMENT;
    const float v_edge = 0.5f - 0.5f * edge_cos;
    if (!(v_edge > 0.0f)) return AXC_E_ARGUMENT;
    t.shift = gv;
    const uint32_t intervals = angle_samples - 1u;
    /* node index x = intervals v / v_edge = c - c cos(a) */
    t.angle_scale = 0.5f * (float)intervals / v_edge;
    t.index_limit = (float)intervals * (1.0f + EDGE_SLACK);
    t.values = (const float *)buffer;

    const float f0 = axc__radial_eval(&model->distortion, 0.0f, 0);
    float rho[MAX_TERMS], win[4][MAX_TERMS], p[4];
    for (uint32_t k = 0; k < MAX_TERMS; ++k) rho[k] = 0.0f;
    /* win: the nodes first .. first + 3 (polynomials in sigma) */
    uint32_t first = 0;
    for (uint32_t j = 0; j < 4u; ++j)
        node_terms(model, &t, j, intervals, v_edge, N, s_max, f0, rho, win[j]);
    float *rec = (float *)buffer;
    for (uint32_t i = 0; i < intervals; ++i, rec += 4u * K) {
        const uint32_t want = (i < 1u) ? 0u : (i - 1u < intervals - 3u) ? i - 1u : intervals - 3u;
        if (want != first) { /* advance by one node */
            for (uint32_t j = 0; j < 3u; ++j)
                for (uint32_t k = 0; k < K; ++k) win[j][k] = win[j + 1u][k];
            first = want;
            node_terms(model, &t, first + 3u, intervals, v_edge, N, s_max, f0,
                       rho, win[3]);
        }
        /* the cubic through nodes first + j at t = first + j - i, in powers of t */
        const float tn[4] = {(float)first - (float)i, (float)first - (float)i + 1.0f,
                             (float)first - (float)i + 2.0f, (float)first - (float)i + 3.0f};
        for (uint32_t k = 0; k < K; ++k) {
            for (uint32_t j = 0; j < 4u; ++j) p[j] = win[j][k];
            interpolate(tn, p, 4u);
            for (uint32_t l = 0; l < 4u; ++l) rec[4u * k + l] = p[l];
        }
    }
    *table = t;
    return AXC_OK;
}

/* Force inlining where the compiler allows it: the batched call below
   specialises the lane code on the record size and the sensor kind. */
#if defined(__GNUC__)
#define LANE_INLINE static inline __attribute__((always_inline))
#else
#define LANE_INLINE static inline
#endif

static int table_usable(const axc_projection_table *t)
{
    return t && t->values && t->angle_samples >= MIN_SAMPLES && t->distance_samples >= 1u &&
           t->distance_samples <= MAX_TERMS;
}

/* T on record r (K terms) at position t in the interval, sigma (ignored
   for K = 1). The one formula both calls evaluate. */
LANE_INLINE float record_T(const float *r, uint32_t K, float t, float sigma)
{
    const float t2 = t * t, t3 = t2 * t;
    float c[4]; /* coefficient l of t^l: four independent sums (vector friendly) */
    if (K == 1u) {
        for (int l = 0; l < 4; ++l) c[l] = r[l];
    } else {
        const float sigma2 = sigma * sigma;
        if (K == 4u) { /* the usual size: sums as trees */
            const float sigma3 = sigma2 * sigma;
            for (int l = 0; l < 4; ++l)
                c[l] = (r[l] + sigma * r[4 + l]) + (sigma2 * r[8 + l] + sigma3 * r[12 + l]);
        } else {
            for (int l = 0; l < 4; ++l) c[l] = r[l] + sigma * r[4 + l];
            float p = sigma2;
            for (uint32_t k = 2; k < K; ++k, p *= sigma) {
                const float *rk = r + 4u * k;
                for (int l = 0; l < 4; ++l) c[l] += p * rk[l];
            }
        }
    }
    return (c[0] + c[1] * t) + (c[2] * t2 + c[3] * t3);
}

/* (x, y) = T n (X, Y), then the sensor transform (sensor.c): affine, or
   with the homography's division. */
LANE_INLINE void sensor_pixel(const axc_projection_table *table, int homography, float T,
                              float n, float X, float Y, float pixel[2])
{
    const float *S = table->stretch;
    float u = T * (n * (S[0] * X + S[1] * Y)), w = T * (n * (S[2] * X + S[3] * Y));
    if (homography) {
        const float iw =
            1.0f / (1.0f + T * (n * (table->projective[0] * X + table->projective[1] * Y)));
        u *= iw;
        w *= iw;
    }
    pixel[0] = u + table->centre[0];
    pixel[1] = w + table->centre[1];
}

/* One point, every path (the table checked by the caller). */
static int project_point(const axc_projection_table *table, const float point[3], float pixel[2])
{
    float X = point[0], Y = point[1], Z = point[2];
    const uint32_t K = table->distance_samples;
    const int central = K == 1u;
    const float md = table->min_distance;
    float R2 = X * X + Y * Y, gv = table->shift, sigma_scale = table->distance_scale;
    const float D2 = R2 + Z * Z;
    /* Common case first: finite, at least min_distance away (central: not
       tiny) and not far; a NaN or infinity fails this test too. */
    if (!(D2 >= (central ? NEAR_SQUARED : md * md) && D2 <= FAR_SQUARED)) {
        if (!((X - X) + (Y - Y) + (Z - Z) == 0.0f)) return AXC_E_NONFINITE_INPUT;
        if (!(D2 >= md * md)) return AXC_E_OUT_OF_FOV; /* central: md = 0 */
        float m = fabsf(X);
        if (fabsf(Y) > m) m = fabsf(Y);
        if (fabsf(Z) > m) m = fabsf(Z);
        if (m == 0.0f) return AXC_E_DEGENERATE;
        m = 1.0f / m;
        X *= m;
        Y *= m;
        Z *= m;
        R2 = X * X + Y * Y;
        gv = 0.0f;          /* far: a direction */
        sigma_scale = 0.0f; /* s = 0 */
    }
    const float Zs = Z - gv;
    /* n = 1 / |P'|: the square root and the reciprocal run in parallel */
    const float D = R2 + Zs * Zs, n = sqrtf(D) * (1.0f / D);
    /* node index: intervals v / v_edge, v = (1 - Zs n) / 2 */
    const float c = table->angle_scale;
    const float x = c - (c * Zs) * n;
    /* In view iff a <= a_v, i.e. x <= angle_samples - 1 (axc_project's
       test, G(rho_valid) <= 0, in this coordinate), widened by 2^-20 so that
       rounding never rejects a point axc_project accepts (the edge
       interval's cubic extends smoothly a hair past the edge). */
    if (!(x <= table->index_limit)) return AXC_E_OUT_OF_FOV;
    const int32_t top = (int32_t)table->angle_samples - 2;
    int32_t i = (int32_t)x; /* x >= 0 up to rounding: truncation gives 0 */
    i = (i < top) ? i : top;
    const float t = x - (float)i;
    const float T = record_T(table->values + (size_t)i * 4u * K, K, t, n * sigma_scale);
    sensor_pixel(table, table->sensor_kind == AXC_SENSOR_HOMOGRAPHY, T, n, X, Y, pixel);
    return AXC_OK;
}

int axc_projection_table_project(const axc_projection_table *table, const float point[3],
                                 float pixel[2])
{
    if (!table_usable(table) || !point || !pixel) return AXC_E_ARGUMENT;
    return project_point(table, point, pixel);
}

/* ---- Batched projection ----------------------------------------------------
   Groups of LANES points. A group whose points are all on the common path
   (finite, from min_distance (central: not tiny) to not far) runs the
   single call's common-path formulas lane by lane with no data-dependent
   branch: the field-of-view test becomes a select (the cell index is
   clamped to the table whichever way it goes), so the lanes' square roots,
   divisions and record loads overlap. Any other group, and the tail, go
   through project_point point by point. Same operations in the same order
   as the single call: the same bits. */
#define LANES 4

LANE_INLINE void project_group(const axc_projection_table *table, const float *points,
                               size_t stride, float *pixels, int32_t *status, uint32_t K,
                               int homography)
{
    const float lo = (K == 1u) ? NEAR_SQUARED : table->min_distance * table->min_distance;
    const float gv = table->shift, sigma_scale = table->distance_scale;
    const float c = table->angle_scale, limit = table->index_limit;
    const int32_t top = (int32_t)table->angle_samples - 2;
    const float *values = table->values;
    float X[LANES], Y[LANES], Z[LANES], R2[LANES], n[LANES], t[LANES], T[LANES];
    int32_t in[LANES], i[LANES];
    int all = 1;
    for (int j = 0; j < LANES; ++j) {
        X[j] = points[(size_t)j * stride];
        Y[j] = points[(size_t)j * stride + 1u];
        Z[j] = points[(size_t)j * stride + 2u];
        R2[j] = X[j] * X[j] + Y[j] * Y[j];
        const float D2 = R2[j] + Z[j] * Z[j];
        all &= D2 >= lo && D2 <= FAR_SQUARED;
    }
    if (!all) {
        for (int j = 0; j < LANES; ++j) {
            float *px = pixels + 2 * j;
            const int rc = project_point(table, points + (size_t)j * stride, px);
            if (rc != AXC_OK) px[0] = px[1] = NAN;
            if (status) status[j] = rc;
        }
        return;
    }
    for (int j = 0; j < LANES; ++j) {
        const float Zs = Z[j] - gv;
        const float D = R2[j] + Zs * Zs;
        n[j] = sqrtf(D) * (1.0f / D);
        const float x = c - (c * Zs) * n[j];
        in[j] = x <= limit;
        int32_t k = (int32_t)x;
        k = (k < top) ? k : top;
        i[j] = k;
        t[j] = x - (float)k;
    }
    for (int j = 0; j < LANES; ++j)
        T[j] = record_T(values + (size_t)i[j] * 4u * K, K, t[j], n[j] * sigma_scale);
    for (int j = 0; j < LANES; ++j) {
        float px[2];
        sensor_pixel(table, homography, T[j], n[j], X[j], Y[j], px);
        pixels[2 * j] = in[j] ? px[0] : NAN;
        pixels[2 * j + 1] = in[j] ? px[1] : NAN;
    }
    if (status)
        for (int j = 0; j < LANES; ++j) status[j] = in[j] ? AXC_OK : AXC_E_OUT_OF_FOV;
}

/* The group loop for one record size and sensor kind. */
LANE_INLINE void project_groups(const axc_projection_table *table, const float *points,
                                size_t count, size_t stride, float *pixels, int32_t *status,
                                uint32_t K, int homography)
{
    for (size_t k = 0; k + LANES <= count; k += LANES)
        project_group(table, points + k * stride, stride, pixels + 2u * k,
                      status ? status + k : 0, K, homography);
}

int axc_projection_table_project_many(const axc_projection_table *table, const float *points,
                                      size_t count, size_t point_stride, float *pixels,
                                      int32_t *status)
{
    if (!table_usable(table) || point_stride < 3u) return AXC_E_ARGUMENT;
    if (count == 0u) return AXC_OK;
    if (!points || !pixels) return AXC_E_ARGUMENT;
    /* a local copy: the compiler need not reload it after each store */
    const axc_projection_table t = *table;
    const uint32_t K = t.distance_samples;
    const int homography = t.sensor_kind == AXC_SENSOR_HOMOGRAPHY;
    if (K == 1u) {
        if (homography) project_groups(&t, points, count, point_stride, pixels, status, 1u, 1);
        else project_groups(&t, points, count, point_stride, pixels, status, 1u, 0);
    } else if (K == 4u) {
        if (homography) project_groups(&t, points, count, point_stride, pixels, status, 4u, 1);
        else project_groups(&t, points, count, point_stride, pixels, status, 4u, 0);
    } else {
        project_groups(&t, points, count, point_stride, pixels, status, K, homography);
    }
    for (size_t k = count - count % LANES; k < count; ++k) {
        float *px = pixels + 2u * k;
        const int rc = project_point(&t, points + k * point_stride, px);
        if (rc != AXC_OK) px[0] = px[1] = NAN;
        if (status) status[k] = rc;
    }
    return AXC_OK;
}
