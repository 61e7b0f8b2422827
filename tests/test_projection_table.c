/* Fast projection table against axc_project (exact) on the fixture cameras:
 * points on the exact rays of pixels over the whole image circle, from
 * min_distance to infinity; worst pixel error per table size asserted
 * (bounds in docs/lookup-tables.md), and every error path. */
#include <math.h>
#include <string.h>
#include "support/test_util.h"
#include "support/fixtures.h"
#include "axcam_map.h"

#define MIN_DISTANCE 0.1f
static float values[8192];

/* Distances along each ray, from just beyond min_distance; 0 marks a
   point at infinity (the direction scaled to 1e13 m, against
   axc_project_direction). */
static const float depths_m[] = {0.1001f, 0.12f, 0.15f, 0.2f, 0.3f, 0.5f, 1.0f,
                                 2.0f, 5.0f, 20.0f, 1e3f, 0.0f};
#define N_DEPTHS (sizeof depths_m / sizeof depths_m[0])

typedef struct config {
    int fixture;
    uint32_t angle_samples, distance_samples;
    double max_error_px; /* about 1.5x the worst measured on the host grid */
} config;

static const config configs[] = {
    {FIXTURE_CENTRAL6, 32, 1, 0.0016},
    {FIXTURE_CENTRAL6, 64, 1, 0.0008},
    {FIXTURE_OCAMCALIB, 128, 1, 0.0047},
    {FIXTURE_OCAMCALIB, 256, 1, 0.001},
    {FIXTURE_NONCENTRAL185, 16, 4, 0.0105},
    {FIXTURE_NONCENTRAL185, 32, 3, 0.022}, /* 3 terms in s: too few for 0.01 px */
    {FIXTURE_NONCENTRAL185, 32, 4, 0.0014},
    {FIXTURE_NONCENTRAL185, 32, 5, 0.0014},
    {FIXTURE_NONCENTRAL185, 64, 4, 0.0014},
    {FIXTURE_TABLE, 128, 4, 0.0065},
    {FIXTURE_TABLE, 256, 5, 0.0012},
};

static void load(int which, axc_model *m) { assert_ok(fixture_model(which, m)); }

/* terms in s: distance_samples, 1 for a central model */
static uint32_t terms(const axc_model *m, uint32_t k) { return m->central ? 1u : k; }

static void check_config(const config *c)
{
    axc_model m;
    axc_projection_table t;
    load(c->fixture, &m);
    const size_t size = axc_projection_table_size(&m, c->angle_samples, c->distance_samples);
    assert_int_equal(size, (c->angle_samples - 1) * 4 * terms(&m, c->distance_samples) * sizeof(float));
    assert_true(size <= sizeof values);
    assert_ok(axc_projection_table_build(&t, &m, MIN_DISTANCE, c->angle_samples,
                                         c->distance_samples, values, sizeof values));
    double worst = 0;
    float worst_px[2] = {0, 0}, worst_depth = 0;
    long points = 0;
    for (uint32_t v = 0; v < m.image_height; v += GRID_STEP_PX)
        for (uint32_t u = 0; u < m.image_width; u += GRID_STEP_PX) {
            const float px[2] = {(float)u + 0.5f, (float)v + 0.25f};
            float o[3], d[3];
            if (axc_unproject(&m, px, o, d) != AXC_OK) continue;
            for (size_t k = 0; k < N_DEPTHS; ++k) {
                const float D = depths_m[k];
                float P[3], exact[2], fast[2];
                if (D > 0.0f) {
                    for (int i = 0; i < 3; ++i) P[i] = o[i] + D * d[i];
                    assert_ok(axc_project(&m, P, exact, NULL));
                } else {
                    for (int i = 0; i < 3; ++i) P[i] = 1e13f * d[i];
                    assert_ok(axc_project_direction(&m, d, exact, NULL));
                }
                const int rc = axc_projection_table_project(&t, P, fast);
                const double dist2 = (double)P[0] * P[0] + (double)P[1] * P[1] + (double)P[2] * P[2];
                if (dist2 < (double)MIN_DISTANCE * MIN_DISTANCE) {
                    /* a ray looking back past the shifted origin: nearer than 0.1 m */
                    assert_err(rc, AXC_E_OUT_OF_FOV);
                    continue;
                }
                if (rc != AXC_OK)
                    fail_msg("table projection failed (%s) at pixel (%u, %u), depth %g",
                             axc_strerror(rc), (unsigned)u, (unsigned)v, (double)D);
                const double e = hypot((double)exact[0] - fast[0], (double)exact[1] - fast[1]);
                ++points;
                if (e > worst) {
                    worst = e;
                    worst_px[0] = px[0];
                    worst_px[1] = px[1];
                    worst_depth = D;
                }
            }
        }
    print_message("%-14s %3u x %2u nodes, %5lu B: %lu points, worst %.2e px (pixel %.1f %.1f, "
                  "depth %g m)\n",
                  fixture_name(c->fixture), (unsigned)c->angle_samples, (unsigned)t.distance_samples,
                  (unsigned long)size, (unsigned long)points,
                  worst, (double)worst_px[0], (double)worst_px[1], (double)worst_depth);
    assert_true(points > 1000);
    assert_below(worst, c->max_error_px);
}

static void test_accuracy(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof configs / sizeof configs[0]; ++i) check_config(&configs[i]);
}

/* In view exactly where axc_project is: a fan of directions across the
   edge of the field of view, at several distances. */
static void test_field_of_view(void **state)
{
    (void)state;
    const int fixtures[2] = {FIXTURE_NONCENTRAL185, FIXTURE_TABLE};
    const uint32_t angle_samples[2] = {32, 128};
    for (int w = 0; w < 2; ++w) {
        axc_model m;
        axc_projection_table t;
        load(fixtures[w], &m);
        assert_ok(axc_projection_table_build(&t, &m, MIN_DISTANCE, angle_samples[w], 4, values,
                                             sizeof values));
        long in_view = 0, out = 0;
        for (int i = 0; i < 400; ++i) {
            const float a = 1.50f + 0.0005f * (float)i; /* 86 .. 97.4 degrees */
            const float D = (i % 4 == 0) ? 0.1f : (i % 4 == 1) ? 0.3f : (i % 4 == 2) ? 3.0f : 1e14f;
            const float P[3] = {D * sinf(a) * 0.6f, D * sinf(a) * 0.8f, D * cosf(a)};
            float e[2], f[2];
            const int rc_exact = axc_project(&m, P, e, NULL);
            const int rc = axc_projection_table_project(&t, P, f);
            if (rc_exact == AXC_E_OUT_OF_FOV) {
                assert_err(rc, AXC_E_OUT_OF_FOV);
                ++out;
            } else {
                assert_ok(rc_exact);
                assert_ok(rc);
                assert_below(hypot((double)e[0] - f[0], (double)e[1] - f[1]), 0.01);
                ++in_view;
            }
        }
        assert_true(in_view > 50 && out > 50);
    }
}

static void test_special_points(void **state)
{
    (void)state;
    for (int w = 0; w < FIXTURE_COUNT; ++w) {
        axc_model m;
        axc_projection_table t;
        load(w, &m);
        assert_ok(axc_projection_table_build(&t, &m, MIN_DISTANCE, 64, 4, values, sizeof values));
        /* on the axis: the centre */
        const float axis[3] = {0.0f, 0.0f, 2.0f};
        float e[2], f[2];
        assert_ok(axc_project(&m, axis, e, NULL));
        assert_ok(axc_projection_table_project(&t, axis, f));
        assert_below(fabs((double)e[0] - f[0]) + fabs((double)e[1] - f[1]), 1e-4);
        /* very far and very large coordinates: the direction */
        const float dir[3] = {0.3f, -0.2f, 0.5f};
        const float huge[3] = {3e37f, -2e37f, 5e37f};
        assert_ok(axc_project_direction(&m, dir, e, NULL));
        assert_ok(axc_projection_table_project(&t, huge, f));
        assert_below(hypot((double)e[0] - f[0], (double)e[1] - f[1]), 0.005);
        if (m.central) {
            /* scale does not matter: a tiny point is the same direction */
            const float tiny[3] = {3e-30f, -2e-30f, 5e-30f};
            assert_ok(axc_projection_table_project(&t, tiny, f));
            assert_below(hypot((double)e[0] - f[0], (double)e[1] - f[1]), 0.005);
            const float zero[3] = {0.0f, 0.0f, 0.0f};
            assert_err(axc_projection_table_project(&t, zero, f), AXC_E_DEGENERATE);
        }
    }
}

static void test_errors(void **state)
{
    (void)state;
    axc_model m, c, zero;
    axc_projection_table t;
    load(FIXTURE_NONCENTRAL185, &m);
    load(FIXTURE_CENTRAL6, &c);
    memset(&zero, 0, sizeof zero);
    /* sizes: one record of 4 x terms floats per angle interval; one term
       for a central model, whatever distance_samples is */
    assert_int_equal(axc_projection_table_size(&m, 32, 4), 31u * 4u * 4u * 4u);
    assert_int_equal(axc_projection_table_size(&m, 4, 2), 3u * 4u * 2u * 4u);
    assert_int_equal(axc_projection_table_size(&m, 65536, 8), 65535u * 4u * 8u * 4u);
    assert_int_equal(axc_projection_table_size(&c, 32, 4), 31u * 4u * 4u);
    assert_int_equal(axc_projection_table_size(&c, 32, 0), 31u * 4u * 4u);
    assert_int_equal(axc_projection_table_size(&c, 32, 100), 31u * 4u * 4u);
    assert_int_equal(axc_projection_table_size(&m, 3, 4), 0u);
    assert_int_equal(axc_projection_table_size(&m, 32, 1), 0u);
    assert_int_equal(axc_projection_table_size(&m, 65537, 4), 0u);
    assert_int_equal(axc_projection_table_size(&m, 32, 9), 0u);
    assert_int_equal(axc_projection_table_size(NULL, 32, 4), 0u);
    assert_int_equal(axc_projection_table_size(&zero, 32, 4), 0u);

    const size_t need = axc_projection_table_size(&m, 32, 4);
    assert_err(axc_projection_table_build(NULL, &m, 0.1f, 32, 4, values, need), AXC_E_ARGUMENT);
    assert_err(axc_projection_table_build(&t, NULL, 0.1f, 32, 4, values, need), AXC_E_ARGUMENT);
    assert_err(axc_projection_table_build(&t, &zero, 0.1f, 32, 4, values, need), AXC_E_ARGUMENT);
    assert_err(axc_projection_table_build(&t, &m, 0.1f, 32, 4, NULL, need), AXC_E_ARGUMENT);
    assert_err(axc_projection_table_build(&t, &m, 0.1f, 2, 8, values, need), AXC_E_ARGUMENT);
    assert_err(axc_projection_table_build(&t, &m, 0.1f, 32, 1, values, need), AXC_E_ARGUMENT);
    assert_err(axc_projection_table_build(&t, &m, 0.1f, 32, 9, values, sizeof values),
               AXC_E_ARGUMENT);
    assert_err(axc_projection_table_build(&t, &m, 0.1f, 32, 4, values, need - 1),
               AXC_E_BUFFER_TOO_SMALL);
    assert_err(axc_projection_table_build(&t, &m, 0.1f, 32, 4, (char *)values + 2, need),
               AXC_E_ALIGNMENT);
    /* min_distance: positive, finite, and well beyond the viewpoint shift (10 mm) */
    assert_err(axc_projection_table_build(&t, &m, 0.0f, 32, 4, values, need), AXC_E_ARGUMENT);
    assert_err(axc_projection_table_build(&t, &m, -1.0f, 32, 4, values, need), AXC_E_ARGUMENT);
    assert_err(axc_projection_table_build(&t, &m, NAN, 32, 4, values, need), AXC_E_ARGUMENT);
    assert_err(axc_projection_table_build(&t, &m, INFINITY, 32, 4, values, need), AXC_E_ARGUMENT);
    assert_err(axc_projection_table_build(&t, &m, 0.015f, 32, 4, values, need), AXC_E_ARGUMENT);
    /* central: min_distance is ignored */
    assert_ok(axc_projection_table_build(&t, &c, 0.0f, 32, 4, values, sizeof values));
    assert_int_equal(t.distance_samples, 1);
    assert_true(t.min_distance == 0.0f);
    {
        const float nan_c[3] = {NAN, 0.0f, 1.0f}, inf_c[3] = {0.0f, INFINITY, 1.0f};
        const float back[3] = {0.0f, 0.0f, -1e-3f}, fwd[3] = {0.0f, 0.0f, 1e-3f};
        float pc[2];
        assert_err(axc_projection_table_project(&t, nan_c, pc), AXC_E_NONFINITE_INPUT);
        assert_err(axc_projection_table_project(&t, inf_c, pc), AXC_E_NONFINITE_INPUT);
        assert_err(axc_projection_table_project(&t, back, pc), AXC_E_OUT_OF_FOV);
        assert_ok(axc_projection_table_project(&t, fwd, pc));
    }

    assert_ok(axc_projection_table_build(&t, &m, 0.1f, 32, 4, values, need));
    const float ok[3] = {0.1f, 0.2f, 1.0f};
    float px[2];
    assert_ok(axc_projection_table_project(&t, ok, px));
    assert_err(axc_projection_table_project(NULL, ok, px), AXC_E_ARGUMENT);
    assert_err(axc_projection_table_project(&t, NULL, px), AXC_E_ARGUMENT);
    assert_err(axc_projection_table_project(&t, ok, NULL), AXC_E_ARGUMENT);
    axc_projection_table bad = t;
    bad.values = NULL;
    assert_err(axc_projection_table_project(&bad, ok, px), AXC_E_ARGUMENT);
    bad = t;
    bad.angle_samples = 3;
    assert_err(axc_projection_table_project(&bad, ok, px), AXC_E_ARGUMENT);
    bad = t;
    bad.distance_samples = 0;
    assert_err(axc_projection_table_project(&bad, ok, px), AXC_E_ARGUMENT);
    bad.distance_samples = 9;
    assert_err(axc_projection_table_project(&bad, ok, px), AXC_E_ARGUMENT);
    const float nan_pt[3] = {0.1f, NAN, 1.0f}, inf_pt[3] = {INFINITY, 0.0f, 1.0f};
    assert_err(axc_projection_table_project(&t, nan_pt, px), AXC_E_NONFINITE_INPUT);
    assert_err(axc_projection_table_project(&t, inf_pt, px), AXC_E_NONFINITE_INPUT);
    const float ninf_pt[3] = {0.1f, 0.2f, -INFINITY}, nan_z[3] = {0.0f, 0.0f, NAN};
    assert_err(axc_projection_table_project(&t, ninf_pt, px), AXC_E_NONFINITE_INPUT);
    assert_err(axc_projection_table_project(&t, nan_z, px), AXC_E_NONFINITE_INPUT);
    /* nearer than min_distance (axc_project still serves it) */
    const float near[3] = {0.01f, 0.02f, 0.09f};
    assert_ok(axc_project(&m, near, px, NULL));
    assert_err(axc_projection_table_project(&t, near, px), AXC_E_OUT_OF_FOV);
    const float origin[3] = {0.0f, 0.0f, 0.0f};
    assert_err(axc_projection_table_project(&t, origin, px), AXC_E_OUT_OF_FOV);
    /* behind the field of view (92.5 degrees) */
    const float behind[3] = {0.0f, 0.0f, -1.0f}, side[3] = {1.0f, 0.0f, -0.5f};
    assert_err(axc_projection_table_project(&t, behind, px), AXC_E_OUT_OF_FOV);
    assert_err(axc_projection_table_project(&t, side, px), AXC_E_OUT_OF_FOV);
    assert_err(axc_project(&m, side, px, NULL), AXC_E_OUT_OF_FOV);
}

/* ---- axc_projection_table_project_many ---------------------------------- */
#define MANY 509 /* not a multiple of the 4-point groups: a tail */
#define STRIDE 4 /* xyz and one unused float */
static float many_points[MANY * STRIDE], many_pixels[2 * MANY];
static int32_t many_status[MANY];

static uint32_t lcg(uint32_t *state)
{
    *state = *state * 1664525u + 1013904223u;
    return *state >> 8;
}
static float uniform(uint32_t *state) { return (float)lcg(state) * (1.0f / 16777216.0f); }

/* Points of every kind: most on the common path (random directions, 0.05 m
   to 1e4 m and the far and direction scales), some across the edge of the
   field of view and behind, and special points scattered among them so
   that groups mix paths. */
static void make_points(uint32_t seed)
{
    static const float special[][3] = {
        {NAN, 0.0f, 1.0f},         {0.0f, INFINITY, 1.0f},   {0.1f, 0.2f, -INFINITY},
        {0.0f, 0.0f, 0.0f},        {3e37f, -2e37f, 5e37f},   {3e-30f, -2e-30f, 5e-30f},
        {0.01f, 0.02f, 0.09f},     {0.0f, 0.0f, -1.0f},      {1.0f, 0.0f, -0.5f},
        {0.0f, 0.0f, 2.0f},        {0.0f, 0.0f, 1e-3f},      {1e13f, 2e13f, 3e12f},
    };
    const size_t n_special = sizeof special / sizeof special[0];
    uint32_t st = seed;
    for (size_t k = 0; k < MANY; ++k) {
        float *P = many_points + k * STRIDE;
        P[3] = -7.0f;
        if (k % 23 == 5) {
            const float *q = special[(k / 23) % n_special];
            P[0] = q[0];
            P[1] = q[1];
            P[2] = q[2];
            continue;
        }
        /* angle to the axis 0 .. 110 degrees, denser near the edge */
        const float a = (k % 3 == 0) ? 1.45f + 0.47f * uniform(&st) : 1.92f * uniform(&st);
        const float az = 6.2831853f * uniform(&st);
        const float r = uniform(&st);
        const float D = (k % 7 == 0) ? 1e13f : 0.05f * powf(2e5f, r);
        P[0] = D * sinf(a) * cosf(az);
        P[1] = D * sinf(a) * sinf(az);
        P[2] = D * cosf(a);
    }
}

static void check_many(const axc_projection_table *t, int *seen)
{
    memset(many_pixels, 0x5a, sizeof many_pixels);
    memset(many_status, 0x5a, sizeof many_status);
    assert_ok(axc_projection_table_project_many(t, many_points, MANY, STRIDE, many_pixels,
                                                many_status));
    for (size_t k = 0; k < MANY; ++k) {
        float px[2] = {-1.0f, -1.0f};
        const int rc = axc_projection_table_project(t, many_points + k * STRIDE, px);
        assert_int_equal(many_status[k], rc);
        seen[rc == AXC_OK ? 0 : rc == AXC_E_OUT_OF_FOV ? 1 : rc == AXC_E_NONFINITE_INPUT ? 2 : 3] = 1;
        if (rc == AXC_OK) {
            /* bit for bit */
            if (memcmp(px, many_pixels + 2 * k, sizeof px) != 0)
                fail_msg("point %u: batched (%.9g, %.9g) != single (%.9g, %.9g)", (unsigned)k,
                         (double)many_pixels[2 * k], (double)many_pixels[2 * k + 1],
                         (double)px[0], (double)px[1]);
        } else {
            assert_true(isnan(many_pixels[2 * k]) && isnan(many_pixels[2 * k + 1]));
        }
    }
    /* without status: the same pixels; every count, so that every tail and
       group start is seen */
    static float again[2 * MANY];
    for (size_t count = 0; count <= 9; ++count) {
        memset(again, 0, sizeof again);
        assert_ok(axc_projection_table_project_many(t, many_points + STRIDE, count, STRIDE, again,
                                                    NULL));
        assert_memory_equal(again, many_pixels + 2, count * 2 * sizeof(float));
        assert_true(again[2 * count] == 0.0f);
    }
    assert_ok(axc_projection_table_project_many(t, many_points, MANY, STRIDE, again, NULL));
    assert_memory_equal(again, many_pixels, sizeof again);
}

static void test_project_many(void **state)
{
    (void)state;
    /* 64 x 4 (K = 4, or 1 for a central model), 32 x 3 and 16 x 8 (the
       general term loop) */
    static const uint32_t sizes[3][2] = {{64, 4}, {32, 3}, {16, 8}};
    int seen[4] = {0, 0, 0, 0};
    for (int w = 0; w < FIXTURE_COUNT; ++w) {
        axc_model m;
        load(w, &m);
        for (int z = 0; z < 3; ++z) {
            axc_projection_table t;
            assert_ok(axc_projection_table_build(&t, &m, MIN_DISTANCE, sizes[z][0], sizes[z][1],
                                                 values, sizeof values));
            make_points(0x1234u + (uint32_t)(w * 3 + z));
            check_many(&t, seen);
            if (z == 0) {
                /* a table with refused (NaN) records: NaN pixels, AXC_OK */
                const size_t n = axc_projection_table_size(&m, sizes[z][0], sizes[z][1]) / sizeof(float);
                for (size_t k = n / 2; k < n; ++k) values[k] = NAN;
                check_many(&t, seen);
            }
        }
    }
    /* every path met: in view, out of view, not finite, degenerate */
    assert_true(seen[0] && seen[1] && seen[2] && seen[3]);

    /* argument errors: nothing written */
    axc_model m;
    axc_projection_table t;
    load(FIXTURE_NONCENTRAL185, &m);
    assert_ok(axc_projection_table_build(&t, &m, MIN_DISTANCE, 32, 4, values, sizeof values));
    make_points(99u);
    float px[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    int32_t stt[4] = {1, 1, 1, 1};
    const float px0[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    const int32_t st0[4] = {1, 1, 1, 1};
    assert_err(axc_projection_table_project_many(NULL, many_points, 4, 3, px, stt), AXC_E_ARGUMENT);
    assert_err(axc_projection_table_project_many(&t, NULL, 4, 3, px, stt), AXC_E_ARGUMENT);
    assert_err(axc_projection_table_project_many(&t, many_points, 4, 3, NULL, stt), AXC_E_ARGUMENT);
    assert_err(axc_projection_table_project_many(&t, many_points, 4, 2, px, stt), AXC_E_ARGUMENT);
    assert_err(axc_projection_table_project_many(&t, many_points, 4, 0, px, stt), AXC_E_ARGUMENT);
    axc_projection_table bad = t;
    bad.values = NULL;
    assert_err(axc_projection_table_project_many(&bad, many_points, 4, 3, px, stt), AXC_E_ARGUMENT);
    bad = t;
    bad.angle_samples = 3;
    assert_err(axc_projection_table_project_many(&bad, many_points, 4, 3, px, stt), AXC_E_ARGUMENT);
    bad = t;
    bad.distance_samples = 9;
    assert_err(axc_projection_table_project_many(&bad, many_points, 4, 3, px, stt), AXC_E_ARGUMENT);
    bad.distance_samples = 0;
    assert_err(axc_projection_table_project_many(&bad, many_points, 4, 3, px, stt), AXC_E_ARGUMENT);
    assert_memory_equal(px, px0, sizeof px);
    assert_memory_equal(stt, st0, sizeof stt);
    /* count 0: nothing to do, NULL buffers allowed; the stride is still checked */
    assert_ok(axc_projection_table_project_many(&t, NULL, 0, 3, NULL, NULL));
    assert_err(axc_projection_table_project_many(&t, NULL, 0, 1, NULL, NULL), AXC_E_ARGUMENT);
    assert_err(axc_projection_table_project_many(NULL, NULL, 0, 3, NULL, NULL), AXC_E_ARGUMENT);
    /* packed points (stride 3) */
    float packed[3 * 8], pp[16], ps[16];
    for (int k = 0; k < 8; ++k)
        for (int i = 0; i < 3; ++i) packed[3 * k + i] = many_points[k * STRIDE + i];
    assert_ok(axc_projection_table_project_many(&t, packed, 8, 3, pp, NULL));
    assert_ok(axc_projection_table_project_many(&t, many_points, 8, STRIDE, ps, NULL));
    assert_memory_equal(pp, ps, sizeof pp);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_special_points),
        cmocka_unit_test(test_field_of_view),
        cmocka_unit_test(test_project_many),
        cmocka_unit_test(test_accuracy),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
