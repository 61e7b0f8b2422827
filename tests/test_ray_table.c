/* Ray tables against axc_unproject (the exact ray) on the fixture cameras:
 * worst direction and origin error for both node formats and several grids,
 * asserted (bounds in docs/lookup-tables.md), and every error path. */
#include <math.h>
#include <string.h>
#include "support/test_util.h"
#include "support/fixtures.h"
#include "axcam_map.h"

/* Finest grid tested; the node buffer is sized for it (2448 x 2048 images). */
#ifdef AXC_TEST_COARSE
#define FINEST_GRID 4
#define PIXEL_STEP 37
#else
#define FINEST_GRID 3
#define PIXEL_STEP 5
#endif
#define MAX_COLS ((2448 + (1 << FINEST_GRID) - 2) / (1 << FINEST_GRID) + 1)
#define MAX_ROWS ((2048 + (1 << FINEST_GRID) - 2) / (1 << FINEST_GRID) + 1)
static float nodes[MAX_COLS * MAX_ROWS * 4];

typedef struct bound {
    int fixture;
    uint32_t grid_log2;
    int32_t format;
    double direction_rad, origin_m;
} bound;

/* Worst errors allowed: about 1.5x the worst measured on the host grid
   (docs/lookup-tables.md); the interpolation error grows 4x per grid step. */
static const bound bounds[] = {
    {FIXTURE_CENTRAL6, 3, AXC_RAYS_FLOAT, 2e-5, 0},
    {FIXTURE_CENTRAL6, 4, AXC_RAYS_FLOAT, 8e-5, 0},
    {FIXTURE_CENTRAL6, 4, AXC_RAYS_Q15, 1e-4, 0},
    {FIXTURE_CENTRAL6, 6, AXC_RAYS_FLOAT, 1.3e-3, 0},
    {FIXTURE_CENTRAL6, 6, AXC_RAYS_Q15, 1.3e-3, 0},
    {FIXTURE_NONCENTRAL185, 3, AXC_RAYS_FLOAT, 5e-5, 1e-6},
    {FIXTURE_NONCENTRAL185, 4, AXC_RAYS_FLOAT, 2e-4, 3.5e-6},
    {FIXTURE_NONCENTRAL185, 4, AXC_RAYS_Q15, 2e-4, 3.5e-6},
    {FIXTURE_NONCENTRAL185, 6, AXC_RAYS_FLOAT, 3e-3, 5e-5},
    {FIXTURE_NONCENTRAL185, 6, AXC_RAYS_Q15, 3e-3, 5e-5},
    {FIXTURE_OCAMCALIB, 3, AXC_RAYS_FLOAT, 4e-4, 0},
    {FIXTURE_OCAMCALIB, 4, AXC_RAYS_FLOAT, 1.6e-3, 0},
    {FIXTURE_OCAMCALIB, 4, AXC_RAYS_Q15, 1.6e-3, 0},
    {FIXTURE_TABLE, 4, AXC_RAYS_FLOAT, 1.1e-4, 1.2e-5},
    {FIXTURE_TABLE, 4, AXC_RAYS_Q15, 1.2e-4, 1.2e-5},
};

static double angle_between(const float a[3], const float b[3])
{
    const double cx = (double)a[1] * b[2] - (double)a[2] * b[1];
    const double cy = (double)a[2] * b[0] - (double)a[0] * b[2];
    const double cz = (double)a[0] * b[1] - (double)a[1] * b[0];
    const double dot = (double)a[0] * b[0] + (double)a[1] * b[1] + (double)a[2] * b[2];
    return atan2(sqrt(cx * cx + cy * cy + cz * cz), dot);
}

static void load(int which, axc_model *m) { assert_ok(fixture_model(which, m)); }

static void check_bound(const bound *b)
{
    axc_model m;
    axc_ray_table t;
    load(b->fixture, &m);
    const size_t size = axc_ray_table_size(m.image_width, m.image_height, b->grid_log2, b->format);
    assert_true(size > 0 && size <= sizeof nodes);
    assert_ok(axc_ray_table_build(&t, &m, b->grid_log2, b->format, nodes, sizeof nodes));
    assert_int_equal(t.cols, (m.image_width - 1 + (1u << b->grid_log2) - 1) / (1u << b->grid_log2) + 1);
    assert_true((t.cols - 1) << b->grid_log2 >= m.image_width - 1);
    assert_true((t.rows - 1) << b->grid_log2 >= m.image_height - 1);
    double worst_dir = 0, worst_origin = 0;
    long served = 0, exact = 0;
    for (uint32_t v = 0; v < m.image_height; v += PIXEL_STEP)
        for (uint32_t u = 0; u < m.image_width; u += PIXEL_STEP) {
            /* off-node positions: a quarter pixel shifted */
            const float px[2] = {(float)u + 0.25f, (float)v + 0.75f};
            float o[3], d[3], ot[3], dt[3];
            if (axc_unproject(&m, px, o, d) != AXC_OK) {
                /* never a ray where the model has none */
                assert_int_equal(axc_ray_table_lookup(&t, px, ot, dt), AXC_E_OUT_OF_FOV);
                continue;
            }
            ++exact;
            const int rc = axc_ray_table_lookup(&t, px, ot, dt);
            if (rc == AXC_E_OUT_OF_FOV) continue; /* a cell touching the image circle */
            assert_ok(rc);
            ++served;
            const double e = angle_between(d, dt);
            if (e > worst_dir) worst_dir = e;
            if (fabs((double)o[2] - ot[2]) > worst_origin) worst_origin = fabs((double)o[2] - ot[2]);
            assert_true(ot[0] == 0.0f && ot[1] == 0.0f);
            assert_true(fabs(dt[0] * dt[0] + dt[1] * dt[1] + dt[2] * dt[2] - 1.0) < 1e-6);
        }
    print_message("%-14s grid %u %-5s %lu B: %lu of %lu pixels served, worst direction %.2e rad, "
                  "origin %.2e m\n",
                  fixture_name(b->fixture), (unsigned)b->grid_log2,
                  b->format == AXC_RAYS_FLOAT ? "float" : "q15", (unsigned long)size,
                  (unsigned long)served, (unsigned long)exact, worst_dir,
                  worst_origin);
    assert_true(served > exact * 9 / 10);
    assert_below(worst_dir, b->direction_rad);
    assert_below(worst_origin, b->origin_m + 1e-9);
}

static void test_accuracy(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof bounds / sizeof bounds[0]; ++i)
        if (bounds[i].grid_log2 >= FINEST_GRID) check_bound(&bounds[i]);
}

/* grid 0: every pixel a node; the lookup returns the node's ray. */
static void test_nodes_exact(void **state)
{
    (void)state;
    axc_params p;
    axc_model m;
    axc_ray_table t;
    fixture_params(FIXTURE_NONCENTRAL185, &p);
    p.image_width = 120; /* a crop around the centre, so grid 0 fits the buffer */
    p.image_height = 90;
    p.centre[0] = 60.0;
    p.centre[1] = 45.0;
    assert_ok(axc_model_init(&m, &p));
    assert_int_equal(axc_ray_table_size(120, 90, 0, AXC_RAYS_FLOAT), 120u * 90u * 16u);
    assert_ok(axc_ray_table_build(&t, &m, 0, AXC_RAYS_FLOAT, nodes, sizeof nodes));
    assert_int_equal(t.cols, 120);
    assert_int_equal(t.rows, 90);
    for (int k = 0; k < 50; ++k) {
        const float px[2] = {(float)(k * 7 % 120), (float)(k * 5 % 90)};
        float o[3], d[3], ot[3], dt[3];
        assert_ok(axc_unproject(&m, px, o, d));
        assert_ok(axc_ray_table_lookup(&t, px, ot, dt));
        assert_true(angle_between(d, dt) < 1e-6);
        assert_true(fabsf(o[2] - ot[2]) < 1e-9f);
    }
    /* the last pixel is served (its node is the last node) */
    const float last[2] = {119.0f, 89.0f};
    float d[3];
    assert_ok(axc_ray_table_lookup(&t, last, NULL, d));
    /* Q15 keeps the origin to its scale */
    assert_ok(axc_ray_table_build(&t, &m, 0, AXC_RAYS_Q15, nodes, sizeof nodes));
    assert_true(t.origin_scale > 0.0f);
    float o[3], dq[3];
    assert_ok(axc_ray_table_lookup(&t, last, o, dq));
    assert_true(angle_between(d, dq) < 1e-4);
}

static void test_sizes(void **state)
{
    (void)state;
    /* cols = ceil((w - 1) / 2^g) + 1 */
    assert_int_equal(axc_ray_table_size(1920, 1080, 4, AXC_RAYS_FLOAT), 121u * 69u * 16u);
    assert_int_equal(axc_ray_table_size(1920, 1080, 4, AXC_RAYS_Q15), 121u * 69u * 8u);
    assert_int_equal(axc_ray_table_size(17, 17, 4, AXC_RAYS_Q15), 2u * 2u * 8u);
    assert_int_equal(axc_ray_table_size(18, 17, 4, AXC_RAYS_Q15), 3u * 2u * 8u);
    assert_int_equal(axc_ray_table_size(1, 1, 8, AXC_RAYS_Q15), 8u);
    assert_int_equal(axc_ray_table_size(0, 10, 4, AXC_RAYS_Q15), 0u);
    assert_int_equal(axc_ray_table_size(10, 65536, 4, AXC_RAYS_Q15), 0u);
    assert_int_equal(axc_ray_table_size(10, 10, AXC_MAX_GRID_LOG2 + 1, AXC_RAYS_Q15), 0u);
    assert_int_equal(axc_ray_table_size(10, 10, 4, 0), 0u);
    assert_int_equal(axc_ray_table_size(10, 10, 4, 3), 0u);
    /* 65535^2 nodes of 16 B: 68.7 GB, or 0 where size_t cannot hold it */
    const size_t big = axc_ray_table_size(65535, 65535, 0, AXC_RAYS_FLOAT);
    if (sizeof(size_t) >= 8) assert_true(big == (size_t)65535 * 65535 * 16);
    else assert_int_equal(big, 0u);
}

static void test_errors(void **state)
{
    (void)state;
    axc_model m, zero;
    axc_ray_table t;
    load(FIXTURE_CENTRAL6, &m);
    memset(&zero, 0, sizeof zero);
    const size_t need = axc_ray_table_size(m.image_width, m.image_height, 6, AXC_RAYS_FLOAT);
    assert_err(axc_ray_table_build(NULL, &m, 6, AXC_RAYS_FLOAT, nodes, sizeof nodes), AXC_E_ARGUMENT);
    assert_err(axc_ray_table_build(&t, NULL, 6, AXC_RAYS_FLOAT, nodes, sizeof nodes), AXC_E_ARGUMENT);
    assert_err(axc_ray_table_build(&t, &m, 6, AXC_RAYS_FLOAT, NULL, sizeof nodes), AXC_E_ARGUMENT);
    assert_err(axc_ray_table_build(&t, &zero, 6, AXC_RAYS_FLOAT, nodes, sizeof nodes), AXC_E_ARGUMENT);
    assert_err(axc_ray_table_build(&t, &m, AXC_MAX_GRID_LOG2 + 1, AXC_RAYS_FLOAT, nodes, sizeof nodes),
               AXC_E_BAD_MAP);
    assert_err(axc_ray_table_build(&t, &m, 6, 0, nodes, sizeof nodes), AXC_E_BAD_MAP);
    assert_err(axc_ray_table_build(&t, &m, 6, 7, nodes, sizeof nodes), AXC_E_BAD_MAP);
    assert_err(axc_ray_table_build(&t, &m, 6, AXC_RAYS_FLOAT, nodes, need - 1), AXC_E_BUFFER_TOO_SMALL);
    assert_err(axc_ray_table_build(&t, &m, 6, AXC_RAYS_Q15, (char *)nodes + 2, need), AXC_E_ALIGNMENT);
    assert_ok(axc_ray_table_build(&t, &m, 6, AXC_RAYS_FLOAT, nodes, need));

    const float centre[2] = {1226.0f, 1021.0f};
    float o[3], d[3];
    assert_ok(axc_ray_table_lookup(&t, centre, NULL, d));
    assert_err(axc_ray_table_lookup(NULL, centre, o, d), AXC_E_ARGUMENT);
    assert_err(axc_ray_table_lookup(&t, NULL, o, d), AXC_E_ARGUMENT);
    assert_err(axc_ray_table_lookup(&t, centre, o, NULL), AXC_E_ARGUMENT);
    const float nan_px[2] = {NAN, 10.0f}, inf_px[2] = {10.0f, INFINITY};
    assert_err(axc_ray_table_lookup(&t, nan_px, o, d), AXC_E_NONFINITE_INPUT);
    assert_err(axc_ray_table_lookup(&t, inf_px, o, d), AXC_E_NONFINITE_INPUT);
    /* outside [0, W-1] x [0, H-1] */
    const float left[2] = {-0.01f, 1000.0f}, below[2] = {1000.0f, 2047.5f};
    const float right[2] = {2447.01f, 1000.0f};
    assert_err(axc_ray_table_lookup(&t, left, o, d), AXC_E_OUT_OF_FOV);
    assert_err(axc_ray_table_lookup(&t, below, o, d), AXC_E_OUT_OF_FOV);
    assert_err(axc_ray_table_lookup(&t, right, o, d), AXC_E_OUT_OF_FOV);
    /* the image corner is outside the image circle: invalid nodes */
    const float corner[2] = {2.0f, 2.0f};
    assert_err(axc_unproject(&m, corner, o, d), AXC_E_OUT_OF_FOV);
    assert_err(axc_ray_table_lookup(&t, corner, o, d), AXC_E_OUT_OF_FOV);
    assert_true(isnan(((const float *)t.nodes)[3])); /* node (0, 0) is invalid: dz NaN */
    /* a corrupted header */
    axc_ray_table bad = t;
    bad.format = 5;
    assert_err(axc_ray_table_lookup(&bad, centre, o, d), AXC_E_BAD_MAP);
    bad = t;
    bad.grid_log2 = AXC_MAX_GRID_LOG2 + 1;
    assert_err(axc_ray_table_lookup(&bad, centre, o, d), AXC_E_BAD_MAP);
    bad = t;
    bad.nodes = NULL;
    assert_err(axc_ray_table_lookup(&bad, centre, o, d), AXC_E_ARGUMENT);
    /* Q15 invalid nodes are all-zero directions */
    assert_ok(axc_ray_table_build(&t, &m, 6, AXC_RAYS_Q15, nodes, need));
    assert_true(t.origin_scale == 0.0f); /* central */
    const int16_t *q = (const int16_t *)t.nodes;
    assert_true(q[0] == 0 && q[1] == 0 && q[2] == 0);
    assert_err(axc_ray_table_lookup(&t, corner, o, d), AXC_E_OUT_OF_FOV);
    assert_ok(axc_ray_table_lookup(&t, centre, o, d));
    assert_true(o[2] == 0.0f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sizes),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_nodes_exact),
        cmocka_unit_test(test_accuracy),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
