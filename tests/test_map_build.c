/* Map building: sizes, both fixed-point formats against the exact float map
 * (axc_view_source_pixel), the invalid-entry rule, row ranges, and every
 * error code of axc_map_size / axc_map_build. */
#include <math.h>
#include <string.h>
#include "support/test_util.h"
#include "support/fixtures.h"
#include "axcam_map.h"

#ifdef AXC_TEST_COARSE
#define BIG_W 192
#define BIG_H 108
#else
#define BIG_W 1920
#define BIG_H 1080
#endif
/* The mesh accuracy view: 120 deg, cells of the same angular size on the
   cross targets (a quarter of the size, grid_log2 2 instead of 4). */
#ifdef AXC_TEST_COARSE
#define MESH_W 480
#define MESH_H 270
#define MESH_G 2
#else
#define MESH_W 1920
#define MESH_H 1080
#define MESH_G 4
#endif
#define SMALL_W 160
#define SMALL_H 100

/* Buffers 4-byte aligned through the uint32_t type. */
static uint32_t full_buf[(6u * BIG_W * BIG_H + 3u) / 4u];
static uint32_t aux_buf[(6u * SMALL_W * SMALL_H + 3u) / 4u];
static uint32_t aux2_buf[(6u * SMALL_W * SMALL_H + 3u) / 4u];

#define FULL_TOL (1.0 / 64 + 1e-3)

static axc_model model_of(int which)
{
    axc_model m;
    assert_ok(fixture_model(which, &m));
    return m;
}

/* Pinhole camera (f(rho) = f constant) of the given size, centred, whose
   valid radius reaches rho_max: sources far off the image are in view. */
static axc_model pinhole(uint32_t w, uint32_t h, double f, double rho_max)
{
    axc_params p;
    axc_model m;
    axc_params_defaults(&p, w, h, 0.5 * (w - 1.0), 0.5 * (h - 1.0));
    p.rho_ref = rho_max;
    p.rho_max = rho_max;
    p.distortion.power_mask = 1u;
    p.distortion.value[0] = f;
    assert_int_equal(axc_model_init(&m, &p), AXC_OK);
    return m;
}

static void rotation_y(float R[9], double a)
{
    memset(R, 0, 9 * sizeof(float));
    R[0] = (float)cos(a); R[2] = (float)sin(a);
    R[4] = 1.0f;
    R[6] = (float)-sin(a); R[8] = (float)cos(a);
}

static void test_sizes(void **state)
{
    (void)state;
    assert_int_equal(axc_map_size(AXC_MAP_FULL, 1920, 1080, 0), 1920u * 1080u * 6u);
    assert_int_equal(axc_map_size(AXC_MAP_MESH, 1920, 1080, 4), 121u * 69u * 4u);
    assert_int_equal(axc_map_size(AXC_MAP_MESH, 17, 1, 4), 2u * 1u * 4u);
    assert_int_equal(axc_map_size(AXC_MAP_MESH, 18, 33, 4), 3u * 3u * 4u);
    assert_int_equal(axc_map_size(AXC_MAP_MESH, 1, 1, 8), 4u);
    const uint64_t largest = 32768ull * 32768ull * 4u; /* 0 where size_t cannot hold it */
    assert_true(axc_map_size(AXC_MAP_MESH, 65535, 65535, 1) == (largest > SIZE_MAX ? 0u : (size_t)largest));
    const uint64_t full = 65535ull * 65535ull * 6u;
    assert_true(axc_map_size(AXC_MAP_FULL, 65535, 65535, 0) == (full > SIZE_MAX ? 0u : (size_t)full));
    assert_int_equal(axc_map_size(0, 10, 10, 0), 0);
    assert_int_equal(axc_map_size(3, 10, 10, 0), 0);
    assert_int_equal(axc_map_size(AXC_MAP_FULL, 10, 10, 1), 0);
    assert_int_equal(axc_map_size(AXC_MAP_MESH, 10, 10, 0), 0);
    assert_int_equal(axc_map_size(AXC_MAP_MESH, 10, 10, 9), 0);
    assert_int_equal(axc_map_size(AXC_MAP_FULL, 0, 10, 0), 0);
    assert_int_equal(axc_map_size(AXC_MAP_FULL, 10, 65536, 0), 0);
}

/* AXC_MAP_SIZE is a constant expression: it sizes static buffers and
   initialises static data. */
static uint32_t macro_sized_mesh[AXC_MAP_SIZE(AXC_MAP_MESH, 1920, 1080, 4) / 4u];
static const size_t macro_constants[] = {
    AXC_MAP_SIZE(AXC_MAP_FULL, 1920, 1080, 0), AXC_MAP_SIZE(AXC_MAP_MESH, 320, 240, 4),
    AXC_MAP_SIZE(AXC_MAP_MESH, 1, 1, 8),       AXC_MAP_SIZE(AXC_MAP_MESH, 65535, 65535, 1),
    AXC_MAP_SIZE(AXC_MAP_FULL, 65535, 65535, 0), AXC_MAP_SIZE(AXC_MAP_MESH, 10, 10, 9),
    AXC_MAP_SIZE(3, 10, 10, 0)};

/* AXC_MAP_SIZE equals axc_map_size over sizes around the grid steps and the
   limits, every kind and grid (valid or not), at compile time and at run
   time. */
static void test_size_macro(void **state)
{
    (void)state;
    assert_int_equal(sizeof macro_sized_mesh, axc_map_size(AXC_MAP_MESH, 1920, 1080, 4));
    assert_int_equal(macro_constants[0], axc_map_size(AXC_MAP_FULL, 1920, 1080, 0));
    assert_int_equal(macro_constants[1], axc_map_size(AXC_MAP_MESH, 320, 240, 4));
    assert_int_equal(macro_constants[2], axc_map_size(AXC_MAP_MESH, 1, 1, 8));
    assert_true(macro_constants[3] == axc_map_size(AXC_MAP_MESH, 65535, 65535, 1));
    assert_true(macro_constants[4] == axc_map_size(AXC_MAP_FULL, 65535, 65535, 0));
    assert_int_equal(macro_constants[5], axc_map_size(AXC_MAP_MESH, 10, 10, 9));
    assert_int_equal(macro_constants[6], axc_map_size(3, 10, 10, 0));

    static const uint32_t big[] = {0u,    63u,   64u,   65u,    255u,   256u,  257u, 1080u,
                                   1920u, 4095u, 4097u, 32767u, 65534u, 65535u, 65536u,
                                   100000u, 0xFFFFFFFFu};
    static const uint32_t grids[] = {0u, 1u, 2u, 3u, 4u, 5u, 6u, 7u, 8u, 9u, 31u, 32u, 0xFFFFFFFFu};
    const int32_t kinds[] = {-1, 0, AXC_MAP_FULL, AXC_MAP_MESH, 3};
    const size_t nb = sizeof big / sizeof big[0], ng = sizeof grids / sizeof grids[0];
    const size_t nk = sizeof kinds / sizeof kinds[0];
    const size_t nw = 40u + nb; /* 1..40, then big[] */
    long nonzero = 0;
    for (size_t k = 0; k < nk; ++k)
        for (size_t g = 0; g < ng; ++g)
            for (size_t i = 0; i < nw; ++i)
                for (size_t j = 0; j < nb + 3u; ++j) {
                    const uint32_t w = i < 40u ? (uint32_t)i + 1u : big[i - 40u];
                    const uint32_t h = j < 3u ? (uint32_t)j + 1u : big[j - 3u];
                    const size_t size = axc_map_size(kinds[k], w, h, grids[g]);
                    assert_true(AXC_MAP_SIZE(kinds[k], w, h, grids[g]) == size);
                    nonzero += size != 0u;
                }
    assert_true(nonzero > 0);
}

/* Worst error of a map against the exact map; also checks that an entry is
   invalid exactly where the exact map fails, and that saturated entries
   (exact source beyond int16) sit at +-32767. */
static double full_worst(const axc_map *map, const axc_model *m, const axc_view *v, int step,
                         long *invalid)
{
    double worst = 0;
    *invalid = 0;
    for (uint32_t y = 0; y < v->height; y += (uint32_t)step)
        for (uint32_t x = 0; x < v->width; x += (uint32_t)step) {
            const float px[2] = {(float)x, (float)y};
            float e[2], s[2];
            const int ee = axc_view_source_pixel(m, v, px, e);
            const int es = axc_map_source_pixel(map, x, y, s);
            if (ee != AXC_OK) {
                assert_int_equal(ee, AXC_E_OUT_OF_FOV);
                assert_err(es, AXC_E_OUT_OF_FOV);
                ++*invalid;
                continue;
            }
            assert_ok(es);
            for (int c = 0; c < 2; ++c) {
                if (fabsf(e[c]) >= 32767.0f) {
                    const int16_t q = map->xy[2 * ((size_t)y * map->width + x) + c];
                    assert_int_equal(q, e[c] > 0 ? 32767 : -32767);
                    continue;
                }
                /* beyond FULL_TOL: the float rounding of large coordinates */
                const double d = fabs((double)s[c] - e[c]) - 1e-6 * fabs(e[c]);
                if (d > worst) worst = d;
            }
        }
    return worst;
}

static void test_full_accuracy(void **state)
{
    (void)state;
    axc_map map;
    axc_view v;
    long invalid;
    /* the benchmark's view: 120 deg perspective of the non-central 185 deg lens */
    axc_model m = model_of(FIXTURE_NONCENTRAL185);
    assert_ok(axc_view_init(&v, AXC_VIEW_PERSPECTIVE, BIG_W, BIG_H, 120.0f));
    assert_ok(axc_map_build(&map, &m, &v, AXC_MAP_FULL, 0, full_buf, sizeof full_buf, 0, BIG_H));
    assert_int_equal(map.kind, AXC_MAP_FULL);
    assert_int_equal(map.width, BIG_W);
    assert_int_equal(map.cols, BIG_W);
    assert_int_equal(map.rows, BIG_H);
    assert_int_equal(map.source_width, 2448);
    assert_int_equal(map.source_height, 2048);
    assert_int_equal(map.grid_log2, 0);
    assert_int_equal(map.frac_bits, AXC_MAP_FRAC_BITS);
    assert_ptr_equal(map.xy, (const void *)full_buf);
    assert_ptr_equal(map.frac, (const void *)((const char *)full_buf + 4u * BIG_W * BIG_H));
    double w = full_worst(&map, &m, &v, 1, &invalid);
    print_message("FULL perspective %dx%d noncentral185: worst %.5f px, %ld invalid\n", BIG_W, BIG_H, w, invalid);
    assert_below(w, FULL_TOL);
    assert_int_equal(invalid, 0);

    /* the same view at finite depths: the projection table with distance
       terms (map_build.c), not the exact solve per pixel, on a non-central
       model; a sphere nearer than the plane, and a plane at 0.3 m */
    const int32_t depth_kinds[3] = {AXC_DEPTH_PLANE, AXC_DEPTH_SPHERE, AXC_DEPTH_PLANE};
    const float depths[3] = {1.0f, 0.5f, 0.3f};
    for (int k = 0; k < 3; ++k) {
        v.depth_kind = depth_kinds[k];
        v.depth = depths[k];
        assert_ok(axc_map_build(&map, &m, &v, AXC_MAP_FULL, 0, full_buf, sizeof full_buf, 0, BIG_H));
        w = full_worst(&map, &m, &v, 1, &invalid);
        print_message("FULL perspective %dx%d noncentral185, %s at %.1f m: worst %.5f px, %ld invalid\n",
                      BIG_W, BIG_H, depth_kinds[k] == AXC_DEPTH_PLANE ? "plane" : "sphere",
                      (double)depths[k], w, invalid);
        assert_below(w, FULL_TOL);
        assert_int_equal(invalid, 0);
    }

    /* every view kind and depth, for every fixture, at a smaller size */
    const int32_t kinds[4] = {AXC_VIEW_PERSPECTIVE, AXC_VIEW_EQUIRECT, AXC_VIEW_CYLINDRICAL, AXC_VIEW_FISHEYE};
    const float fovs[4] = {150.0f, 360.0f, 240.0f, 200.0f};
    for (int which = 0; which < FIXTURE_COUNT; ++which) {
        m = model_of(which);
        for (int k = 0; k < 4; ++k)
            for (int depth = 0; depth < 3; ++depth) {
                assert_ok(axc_view_init(&v, kinds[k], SMALL_W, SMALL_H, fovs[k]));
                rotation_y(v.rotation, 0.3 * k);
                v.depth_kind = depth;
                v.depth = 0.4f;
                assert_ok(axc_map_build(&map, &m, &v, AXC_MAP_FULL, 0, aux_buf, sizeof aux_buf, 0, SMALL_H));
                w = full_worst(&map, &m, &v, 1, &invalid);
                print_message("FULL %-13s kind %d depth %d: worst %.5f px, %ld invalid\n",
                              fixture_name(which), (int)kinds[k], depth, w, invalid);
                assert_below(w, FULL_TOL);
                if (kinds[k] == AXC_VIEW_EQUIRECT) assert_true(invalid > 0);
            }
    }
}

/* Sources beyond int16 (in view, far off the image) are saturated, not
   invalidated; a source image above 32767 px cannot be mapped. */
static void test_full_saturation(void **state)
{
    (void)state;
    axc_model m = pinhole(1000, 800, 1000.0, 5e5);
    axc_view v;
    axc_map map;
    long invalid;
    assert_ok(axc_view_init(&v, AXC_VIEW_PERSPECTIVE, SMALL_W, SMALL_H, 179.0f));
    assert_ok(axc_map_build(&map, &m, &v, AXC_MAP_FULL, 0, aux_buf, sizeof aux_buf, 0, SMALL_H));
    /* the left and right columns look 89.5 deg off axis: 1.1e5 px */
    const float px[2] = {0.0f, (float)(SMALL_H / 2)};
    float e[2];
    assert_ok(axc_view_source_pixel(&m, &v, px, e));
    assert_true(e[0] < -32768.0f);
    assert_int_equal(map.xy[2 * (size_t)(SMALL_H / 2) * SMALL_W], -32767);
    assert_int_equal(map.frac[(size_t)(SMALL_H / 2) * SMALL_W] & 31, 0);
    double w = full_worst(&map, &m, &v, 1, &invalid);
    assert_below(w, FULL_TOL);
    assert_int_equal(invalid, 0);

    axc_model big = pinhole(40000, 100, 1000.0, 2000.0);
    assert_err(axc_map_build(&map, &big, &v, AXC_MAP_FULL, 0, aux_buf, sizeof aux_buf, 0, SMALL_H),
               AXC_E_MAP_RANGE);
    assert_err(axc_map_build(&map, &big, &v, AXC_MAP_MESH, 4, aux_buf, sizeof aux_buf, 0, SMALL_H),
               AXC_E_MAP_RANGE);
    assert_int_equal(map.kind, 0);
    assert_null(map.xy);
}

static void test_mesh_accuracy(void **state)
{
    (void)state;
    axc_model m = model_of(FIXTURE_NONCENTRAL185);
    axc_view v;
    axc_map map;
    assert_ok(axc_view_init(&v, AXC_VIEW_PERSPECTIVE, MESH_W, MESH_H, 120.0f));
    assert_ok(axc_map_build(&map, &m, &v, AXC_MAP_MESH, MESH_G, full_buf, sizeof full_buf, 0, MESH_H));
    assert_int_equal(map.kind, AXC_MAP_MESH);
    assert_int_equal(map.grid_log2, MESH_G);
    assert_int_equal(map.cols, (MESH_W - 1 + (1 << MESH_G) - 1) / (1 << MESH_G) + 1);
    assert_int_equal(map.rows, (MESH_H - 1 + (1 << MESH_G) - 1) / (1 << MESH_G) + 1);
    assert_null(map.frac);
    /* nodes: round((exact offset - L / 16) 2^q), L the second difference of
       the exact sources over the four neighbours (the curvature correction
       of map_build.c); frac_bits is the largest that fits */
    double biggest = 0, correction = 0;
    const double k = ldexp(1.0, map.frac_bits), S = 1 << MESH_G;
    for (uint32_t j = 0; j < map.rows; ++j)
        for (uint32_t i = 0; i < map.cols; ++i) {
            const float px[2] = {(float)(i << MESH_G), (float)(j << MESH_G)};
            float e[2], nb[2];
            const int16_t *n = map.xy + 2 * ((size_t)j * map.cols + i);
            if (axc_view_source_pixel(&m, &v, px, e) != AXC_OK) {
                assert_int_equal(n[0], AXC_MAP_INVALID);
                assert_int_equal(n[1], AXC_MAP_INVALID);
                continue;
            }
            double L[2] = {0, 0};
            const double dx[4] = {S, -S, 0, 0}, dy[4] = {0, 0, S, -S};
            for (int t = 0; t < 4; ++t) {
                const float q[2] = {(float)(px[0] + dx[t]), (float)(px[1] + dy[t])};
                assert_ok(axc_view_source_pixel(&m, &v, q, nb));
                L[0] += (double)nb[0] - e[0];
                L[1] += (double)nb[1] - e[1];
            }
            for (int c = 0; c < 2; ++c) {
                const double o = (double)e[c] - px[c] - L[c] / 16;
                if (fabs(o) > biggest) biggest = fabs(o);
                if (fabs(L[c] / 16) > correction) correction = fabs(L[c] / 16);
                assert_below(fabs(n[c] / k - o), 0.5 / k + 1e-3);
            }
        }
    print_message("MESH nodes: largest offset %.1f px, largest curvature correction %.4f px\n",
                  biggest, correction);
    assert_true(map.frac_bits == 8 || biggest * 2 * k >= 32767.0);
    assert_true(biggest * k < 32767.5);

    double worst = 0;
    long count = 0;
    for (uint32_t y = 0; y < v.height; ++y)
        for (uint32_t x = 0; x < v.width; ++x) {
            const float px[2] = {(float)x, (float)y};
            float e[2], s[2];
            assert_ok(axc_view_source_pixel(&m, &v, px, e));
            assert_ok(axc_map_source_pixel(&map, x, y, s));
            for (int c = 0; c < 2; ++c)
                if (fabs((double)s[c] - e[c]) > worst) worst = fabs((double)s[c] - e[c]);
            ++count;
        }
    print_message("MESH g=%d perspective %dx%d noncentral185: frac_bits %d, worst %.4f px over %ld px, %lu bytes\n",
                  MESH_G, MESH_W, MESH_H, (int)map.frac_bits, worst, count,
                  (unsigned long)axc_map_size(AXC_MAP_MESH, MESH_W, MESH_H, MESH_G));
    assert_below(worst, 0.1);
}

/* Meshes of views with invalid parts: a node is invalid exactly where the
   exact map fails; each mesh pixel is valid iff its four nodes are. */
static void test_mesh_invalid(void **state)
{
    (void)state;
    axc_model m = model_of(FIXTURE_CENTRAL6);
    axc_view v;
    axc_map map;
    assert_ok(axc_view_init(&v, AXC_VIEW_EQUIRECT, SMALL_W, SMALL_H, 360.0f));
    for (uint32_t g = 1; g <= 8; ++g) {
        assert_ok(axc_map_build(&map, &m, &v, AXC_MAP_MESH, g, aux_buf, sizeof aux_buf, 0, SMALL_H));
        long invalid = 0;
        for (uint32_t j = 0; j < map.rows; ++j)
            for (uint32_t i = 0; i < map.cols; ++i) {
                const float px[2] = {(float)(i << g), (float)(j << g)};
                float e[2];
                const int16_t *n = map.xy + 2 * ((size_t)j * map.cols + i);
                const int seen = axc_view_source_pixel(&m, &v, px, e) == AXC_OK;
                assert_int_equal(!seen, n[0] == AXC_MAP_INVALID);
                assert_int_equal(!seen, n[1] == AXC_MAP_INVALID);
                invalid += !seen;
            }
        assert_true(invalid > 0);
        assert_true(map.frac_bits >= 0 && map.frac_bits <= 8);
    }
    /* offsets that fit no frac_bits: a wide view of a small camera */
    axc_model c = model_of(FIXTURE_OCAMCALIB);
    assert_ok(axc_view_init(&v, AXC_VIEW_PERSPECTIVE, 65535, 1, 90.0f));
    assert_err(axc_map_build(&map, &c, &v, AXC_MAP_MESH, 8, aux_buf, sizeof aux_buf, 0, 1), AXC_E_MAP_RANGE);
    /* ... but a narrow one fits at some frac_bits below 8 */
    assert_ok(axc_view_init(&v, AXC_VIEW_PERSPECTIVE, 3000, 1, 90.0f));
    assert_ok(axc_map_build(&map, &c, &v, AXC_MAP_MESH, 8, aux_buf, sizeof aux_buf, 0, 1));
    assert_true(map.frac_bits < 8);
}

static void fill(uint32_t *b, size_t n, uint32_t v)
{
    for (size_t i = 0; i < n; ++i) b[i] = v;
}

static void test_row_ranges(void **state)
{
    (void)state;
    axc_model m = model_of(FIXTURE_NONCENTRAL185);
    axc_view v;
    axc_map a, b;
    const size_t words = sizeof aux_buf / 4;
    assert_ok(axc_view_init(&v, AXC_VIEW_FISHEYE, SMALL_W, SMALL_H, 190.0f));
    /* FULL: rows outside the range stay untouched; bands make the whole */
    assert_ok(axc_map_build(&a, &m, &v, AXC_MAP_FULL, 0, aux_buf, sizeof aux_buf, 0, SMALL_H));
    fill(aux2_buf, words, 0x5A5A5A5Au);
    assert_ok(axc_map_build(&b, &m, &v, AXC_MAP_FULL, 0, aux2_buf, sizeof aux2_buf, 10, 37));
    assert_int_equal(b.rows, SMALL_H); /* the header is whole */
    for (uint32_t y = 0; y < SMALL_H; ++y) {
        const int in = y >= 10 && y < 37;
        const size_t k = (size_t)y * SMALL_W;
        const int same = !memcmp(a.xy + 2 * k, b.xy + 2 * k, 4 * SMALL_W) &&
                         !memcmp(a.frac + k, b.frac + k, 2 * SMALL_W);
        const int16_t *row = b.xy + 2 * k;
        assert_true(in ? same : (row[0] == 0x5A5A && row[2 * SMALL_W - 1] == 0x5A5A));
    }
    assert_ok(axc_map_build(&b, &m, &v, AXC_MAP_FULL, 0, aux2_buf, sizeof aux2_buf, 0, 10));
    assert_ok(axc_map_build(&b, &m, &v, AXC_MAP_FULL, 0, aux2_buf, sizeof aux2_buf, 37, SMALL_H));
    assert_ok(axc_map_build(&b, &m, &v, AXC_MAP_FULL, 0, aux2_buf, sizeof aux2_buf, 5, 5)); /* empty */
    assert_memory_equal(aux_buf, aux2_buf, axc_map_size(AXC_MAP_FULL, SMALL_W, SMALL_H, 0));

    /* MESH: node row j belongs to view row min(j 2^g, height - 1); disjoint
       bands write disjoint node rows, frac_bits is the same for every band */
    for (uint32_t g = 1; g <= 6; g += 5) {
        const size_t bytes = axc_map_size(AXC_MAP_MESH, SMALL_W, SMALL_H, g);
        assert_ok(axc_map_build(&a, &m, &v, AXC_MAP_MESH, g, aux_buf, sizeof aux_buf, 0, SMALL_H));
        fill(aux2_buf, words, 0x5A5A5A5Au);
        const uint32_t cuts[] = {0, 1, 13, 32, 33, SMALL_H - 1, SMALL_H};
        for (size_t c = 0; c + 1 < sizeof cuts / sizeof cuts[0]; ++c) {
            assert_ok(axc_map_build(&b, &m, &v, AXC_MAP_MESH, g, aux2_buf, sizeof aux2_buf, cuts[c], cuts[c + 1]));
            assert_int_equal(b.frac_bits, a.frac_bits);
            assert_int_equal(b.rows, a.rows);
        }
        assert_memory_equal(aux_buf, aux2_buf, bytes);
        /* one band alone: exactly its own node rows */
        fill(aux2_buf, words, 0x5A5A5A5Au);
        assert_ok(axc_map_build(&b, &m, &v, AXC_MAP_MESH, g, aux2_buf, sizeof aux2_buf, 13, 33));
        for (uint32_t j = 0; j < b.rows; ++j) {
            uint32_t owner = j << g;
            if (owner > SMALL_H - 1) owner = SMALL_H - 1;
            const int in = owner >= 13 && owner < 33;
            const int16_t *row = b.xy + 2 * (size_t)j * b.cols;
            if (in) assert_memory_equal(row, a.xy + 2 * (size_t)j * a.cols, 4 * a.cols);
            else assert_true(row[0] == 0x5A5A && row[2 * b.cols - 1] == 0x5A5A);
        }
    }
}

static void test_errors(void **state)
{
    (void)state;
    axc_model m = model_of(FIXTURE_CENTRAL6), zero;
    axc_view v, bad;
    axc_map map;
    memset(&zero, 0, sizeof zero);
    assert_ok(axc_view_init(&v, AXC_VIEW_PERSPECTIVE, 32, 16, 90.0f));
    void *buf = aux_buf;
    const size_t cap = sizeof aux_buf;
    assert_err(axc_map_build(NULL, &m, &v, AXC_MAP_FULL, 0, buf, cap, 0, 16), AXC_E_ARGUMENT);
    memset(&map, 0x33, sizeof map);
    assert_err(axc_map_build(&map, NULL, &v, AXC_MAP_FULL, 0, buf, cap, 0, 16), AXC_E_ARGUMENT);
    assert_int_equal(map.kind, 0); /* zeroed on error */
    assert_null(map.xy);
    assert_err(axc_map_build(&map, &m, NULL, AXC_MAP_FULL, 0, buf, cap, 0, 16), AXC_E_ARGUMENT);
    assert_err(axc_map_build(&map, &m, &v, AXC_MAP_FULL, 0, NULL, cap, 0, 16), AXC_E_ARGUMENT);
    assert_err(axc_map_build(&map, &zero, &v, AXC_MAP_FULL, 0, buf, cap, 0, 16), AXC_E_ARGUMENT);
    assert_err(axc_map_build(&map, &m, &v, AXC_MAP_FULL, 0, buf, cap, 9, 8), AXC_E_ARGUMENT);
    assert_err(axc_map_build(&map, &m, &v, AXC_MAP_FULL, 0, buf, cap, 0, 17), AXC_E_ARGUMENT);
    bad = v; bad.kind = 7;
    assert_err(axc_map_build(&map, &m, &bad, AXC_MAP_FULL, 0, buf, cap, 0, 16), AXC_E_BAD_VIEW);
    bad = v; bad.rotation[0] = 2.0f;
    assert_err(axc_map_build(&map, &m, &bad, AXC_MAP_FULL, 0, buf, cap, 0, 16), AXC_E_BAD_VIEW);
    bad = v; bad.width = 0;
    assert_err(axc_map_build(&map, &m, &bad, AXC_MAP_FULL, 0, buf, cap, 0, 16), AXC_E_BAD_IMAGE_SIZE);
    bad = v; bad.centre[0] = NAN;
    assert_err(axc_map_build(&map, &m, &bad, AXC_MAP_FULL, 0, buf, cap, 0, 16), AXC_E_NONFINITE_PARAM);
    assert_err(axc_map_build(&map, &m, &v, 0, 0, buf, cap, 0, 16), AXC_E_BAD_MAP);
    assert_err(axc_map_build(&map, &m, &v, 3, 0, buf, cap, 0, 16), AXC_E_BAD_MAP);
    assert_err(axc_map_build(&map, &m, &v, AXC_MAP_FULL, 2, buf, cap, 0, 16), AXC_E_BAD_MAP);
    assert_err(axc_map_build(&map, &m, &v, AXC_MAP_MESH, 0, buf, cap, 0, 16), AXC_E_BAD_MAP);
    assert_err(axc_map_build(&map, &m, &v, AXC_MAP_MESH, 9, buf, cap, 0, 16), AXC_E_BAD_MAP);
    assert_err(axc_map_build(&map, &m, &v, AXC_MAP_FULL, 0, (char *)buf + 2, cap - 4, 0, 16), AXC_E_ALIGNMENT);
    assert_err(axc_map_build(&map, &m, &v, AXC_MAP_MESH, 2, (char *)buf + 1, cap - 4, 0, 16), AXC_E_ALIGNMENT);
    const size_t need = axc_map_size(AXC_MAP_FULL, 32, 16, 0);
    assert_err(axc_map_build(&map, &m, &v, AXC_MAP_FULL, 0, buf, need - 1, 0, 16), AXC_E_BUFFER_TOO_SMALL);
    assert_ok(axc_map_build(&map, &m, &v, AXC_MAP_FULL, 0, buf, need, 0, 16));
    const size_t need_mesh = axc_map_size(AXC_MAP_MESH, 32, 16, 3);
    assert_err(axc_map_build(&map, &m, &v, AXC_MAP_MESH, 3, buf, need_mesh - 1, 0, 16), AXC_E_BUFFER_TOO_SMALL);
    assert_ok(axc_map_build(&map, &m, &v, AXC_MAP_MESH, 3, buf, need_mesh, 0, 16));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sizes),          cmocka_unit_test(test_size_macro),
        cmocka_unit_test(test_full_accuracy),
        cmocka_unit_test(test_full_saturation), cmocka_unit_test(test_mesh_accuracy),
        cmocka_unit_test(test_mesh_invalid),   cmocka_unit_test(test_row_ranges),
        cmocka_unit_test(test_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
