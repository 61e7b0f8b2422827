/* Virtual cameras: axc_view_init, axc_view_check and axc_view_source_pixel
 * against rays and scene points computed independently (in double). */
#include <math.h>
#include <string.h>
#include "support/test_util.h"
#include "support/fixtures.h"
#include "axcam_map.h"

static axc_model model_of(int which)
{
    axc_model m;
    assert_ok(fixture_model(which, &m));
    return m;
}

/* Rotation about the y axis (view frame -> camera frame), then about x. */
static void rotation_yx(float R[9], double yaw, double pitch)
{
    const double cy = cos(yaw), sy = sin(yaw), cp = cos(pitch), sp = sin(pitch);
    /* Ry * Rx */
    const double M[9] = {cy, sy * sp, sy * cp, 0, cp, -sp, -sy, cy * sp, cy * cp};
    for (int i = 0; i < 9; ++i) R[i] = (float)M[i];
}

static void expect_direction(const axc_model *m, const axc_view *v, double x, double y,
                             const double d[3], double tol)
{
    float px[2] = {(float)x, (float)y}, s[2], t[2];
    const float df[3] = {(float)d[0], (float)d[1], (float)d[2]};
    assert_ok(axc_view_source_pixel(m, v, px, s));
    assert_ok(axc_project_direction(m, df, t, NULL));
    assert_below(fabs(s[0] - t[0]), tol);
    assert_below(fabs(s[1] - t[1]), tol);
}

static void test_init(void **state)
{
    (void)state;
    axc_view v;
    assert_ok(axc_view_init(&v, AXC_VIEW_PERSPECTIVE, 1920, 1080, 90.0f));
    assert_int_equal(v.kind, AXC_VIEW_PERSPECTIVE);
    assert_below(fabs(v.focal[0] - 960.0), 1e-3);
    assert_true(v.focal[0] == v.focal[1]);
    assert_true(v.centre[0] == 959.5f && v.centre[1] == 539.5f);
    assert_true(v.rotation[0] == 1.0f && v.rotation[4] == 1.0f && v.rotation[8] == 1.0f);
    assert_true(v.rotation[1] == 0.0f && v.rotation[5] == 0.0f);
    assert_int_equal(v.depth_kind, AXC_DEPTH_INFINITY);
    assert_ok(axc_view_check(&v));
    const int32_t kinds[3] = {AXC_VIEW_EQUIRECT, AXC_VIEW_CYLINDRICAL, AXC_VIEW_FISHEYE};
    for (int k = 0; k < 3; ++k) {
        assert_ok(axc_view_init(&v, kinds[k], 720, 360, 360.0f));
        assert_below(fabs(v.focal[0] - 720.0 / (2.0 * M_PI)), 1e-3);
        assert_ok(axc_view_check(&v));
    }
    /* perspective 120 deg: f = 960 / tan 60 */
    assert_ok(axc_view_init(&v, AXC_VIEW_PERSPECTIVE, 1920, 1080, 120.0f));
    assert_below(fabs(v.focal[0] - 960.0 / tan(M_PI / 3)), 1e-3);

    assert_err(axc_view_init(NULL, AXC_VIEW_PERSPECTIVE, 10, 10, 90.0f), AXC_E_ARGUMENT);
    assert_err(axc_view_init(&v, 0, 10, 10, 90.0f), AXC_E_BAD_VIEW);
    assert_err(axc_view_init(&v, 5, 10, 10, 90.0f), AXC_E_BAD_VIEW);
    assert_err(axc_view_init(&v, AXC_VIEW_PERSPECTIVE, 0, 10, 90.0f), AXC_E_BAD_IMAGE_SIZE);
    assert_err(axc_view_init(&v, AXC_VIEW_PERSPECTIVE, 10, 65536, 90.0f), AXC_E_BAD_IMAGE_SIZE);
    assert_err(axc_view_init(&v, AXC_VIEW_PERSPECTIVE, 10, 10, 180.0f), AXC_E_BAD_VIEW);
    assert_err(axc_view_init(&v, AXC_VIEW_EQUIRECT, 10, 10, 360.5f), AXC_E_BAD_VIEW);
    assert_err(axc_view_init(&v, AXC_VIEW_FISHEYE, 10, 10, 0.0f), AXC_E_BAD_VIEW);
    assert_err(axc_view_init(&v, AXC_VIEW_FISHEYE, 10, 10, -5.0f), AXC_E_BAD_VIEW);
    assert_err(axc_view_init(&v, AXC_VIEW_FISHEYE, 10, 10, NAN), AXC_E_NONFINITE_PARAM);
    assert_err(axc_view_init(&v, AXC_VIEW_FISHEYE, 10, 10, INFINITY), AXC_E_NONFINITE_PARAM);
}

static void test_check(void **state)
{
    (void)state;
    axc_view v, w;
    assert_ok(axc_view_init(&v, AXC_VIEW_PERSPECTIVE, 64, 48, 90.0f));
    assert_err(axc_view_check(NULL), AXC_E_ARGUMENT);
    w = v; w.kind = 9;                 assert_err(axc_view_check(&w), AXC_E_BAD_VIEW);
    w = v; w.depth_kind = 3;           assert_err(axc_view_check(&w), AXC_E_BAD_VIEW);
    w = v; w.depth_kind = -1;          assert_err(axc_view_check(&w), AXC_E_BAD_VIEW);
    w = v; w.width = 0;                assert_err(axc_view_check(&w), AXC_E_BAD_IMAGE_SIZE);
    w = v; w.height = 70000;           assert_err(axc_view_check(&w), AXC_E_BAD_IMAGE_SIZE);
    w = v; w.focal[1] = 0.0f;          assert_err(axc_view_check(&w), AXC_E_BAD_VIEW);
    w = v; w.focal[0] = -1.0f;         assert_err(axc_view_check(&w), AXC_E_BAD_VIEW);
    w = v; w.focal[0] = NAN;           assert_err(axc_view_check(&w), AXC_E_NONFINITE_PARAM);
    w = v; w.centre[1] = INFINITY;     assert_err(axc_view_check(&w), AXC_E_NONFINITE_PARAM);
    w = v; w.rotation[4] = NAN;        assert_err(axc_view_check(&w), AXC_E_NONFINITE_PARAM);
    w = v; w.depth = NAN;              assert_err(axc_view_check(&w), AXC_E_NONFINITE_PARAM);
    w = v; w.rotation[0] = 1.001f;     assert_err(axc_view_check(&w), AXC_E_BAD_VIEW);
    w = v; w.rotation[1] = 0.01f;      assert_err(axc_view_check(&w), AXC_E_BAD_VIEW);
    w = v; w.rotation[8] = -1.0f;      assert_err(axc_view_check(&w), AXC_E_BAD_VIEW); /* det -1 */
    w = v; w.depth_kind = AXC_DEPTH_PLANE;  assert_err(axc_view_check(&w), AXC_E_BAD_VIEW); /* depth 0 */
    w.depth = -1.0f;                   assert_err(axc_view_check(&w), AXC_E_BAD_VIEW);
    w.depth = 0.5f;                    assert_ok(axc_view_check(&w));
    w = v; w.depth_kind = AXC_DEPTH_SPHERE; w.depth = 2.0f; assert_ok(axc_view_check(&w));
    /* a proper rotation, accurate to float, passes; tiny errors are tolerated */
    w = v; rotation_yx(w.rotation, 0.7, -0.3); assert_ok(axc_view_check(&w));
    w.rotation[0] += 2e-5f;            assert_ok(axc_view_check(&w));

    /* source_pixel checks its arguments and the view */
    axc_model m = model_of(FIXTURE_CENTRAL6);
    float px[2] = {1, 1}, s[2];
    assert_err(axc_view_source_pixel(NULL, &v, px, s), AXC_E_ARGUMENT);
    assert_err(axc_view_source_pixel(&m, NULL, px, s), AXC_E_ARGUMENT);
    assert_err(axc_view_source_pixel(&m, &v, NULL, s), AXC_E_ARGUMENT);
    assert_err(axc_view_source_pixel(&m, &v, px, NULL), AXC_E_ARGUMENT);
    axc_model zero;
    memset(&zero, 0, sizeof zero);
    assert_err(axc_view_source_pixel(&zero, &v, px, s), AXC_E_ARGUMENT);
    w = v; w.kind = 0;
    assert_err(axc_view_source_pixel(&m, &w, px, s), AXC_E_BAD_VIEW);
    px[0] = NAN;
    assert_err(axc_view_source_pixel(&m, &v, px, s), AXC_E_NONFINITE_INPUT);
    px[0] = 1.0f; px[1] = -INFINITY;
    assert_err(axc_view_source_pixel(&m, &v, px, s), AXC_E_NONFINITE_INPUT);
}

/* Rays of each kind, for each fixture. */
static void test_rays(void **state)
{
    (void)state;
    for (int which = 0; which < FIXTURE_COUNT; ++which) {
        axc_model m = model_of(which);
        axc_view v;
        const double tol = 1e-3;
        /* perspective: centre pixel along the rotation's z column, pixel
           (cx + f, cy) at 45 deg right */
        assert_ok(axc_view_init(&v, AXC_VIEW_PERSPECTIVE, 64, 48, 100.0f));
        const double ax[3] = {0, 0, 1};
        expect_direction(&m, &v, v.centre[0], v.centre[1], ax, tol);
        const double r45[3] = {1, 0, 1}, d45[3] = {0, 1, 1};
        expect_direction(&m, &v, v.centre[0] + v.focal[0], v.centre[1], r45, tol);
        expect_direction(&m, &v, v.centre[0], v.centre[1] + v.focal[1], d45, tol);
        rotation_yx(v.rotation, 0.6, 0.25);
        const double z[3] = {v.rotation[2], v.rotation[5], v.rotation[8]};
        expect_direction(&m, &v, v.centre[0], v.centre[1], z, tol);
        /* view (1, -0.5, 1) -> camera rotation * that */
        const double e[3] = {1, -0.5, 1};
        double d[3];
        for (int i = 0; i < 3; ++i)
            d[i] = v.rotation[3 * i] * e[0] + v.rotation[3 * i + 1] * e[1] + v.rotation[3 * i + 2] * e[2];
        expect_direction(&m, &v, v.centre[0] + v.focal[0], v.centre[1] - 0.5 * v.focal[1], d, tol);

        /* equirect 360 x 180: lon 90 deg looks along camera x, lat 45 deg
           down at lon 0 along (0, 1, 1) */
        assert_ok(axc_view_init(&v, AXC_VIEW_EQUIRECT, 720, 360, 360.0f));
        const double xa[3] = {1, 0, 0}, la[3] = {0, 1, 1}, lb[3] = {-1, 0, 1};
        expect_direction(&m, &v, v.centre[0] + v.focal[0] * M_PI / 2, v.centre[1], xa, tol);
        expect_direction(&m, &v, v.centre[0], v.centre[1] + v.focal[1] * M_PI / 4, la, tol);
        expect_direction(&m, &v, v.centre[0] - v.focal[0] * M_PI / 4, v.centre[1], lb, tol);
        /* cylindrical: height b is y / horizontal distance */
        assert_ok(axc_view_init(&v, AXC_VIEW_CYLINDRICAL, 720, 360, 200.0f));
        const double cyl[3] = {sin(0.5), 0.3, cos(0.5)};
        expect_direction(&m, &v, v.centre[0] + v.focal[0] * 0.5, v.centre[1] + v.focal[1] * 0.3, cyl, tol);
        /* fisheye (equidistant): theta = r / f along the pixel's azimuth */
        assert_ok(axc_view_init(&v, AXC_VIEW_FISHEYE, 400, 400, 180.0f));
        const double th = 1.2, az = 0.7;
        const double fe[3] = {sin(th) * cos(az), sin(th) * sin(az), cos(th)};
        expect_direction(&m, &v, v.centre[0] + v.focal[0] * th * cos(az),
                         v.centre[1] + v.focal[1] * th * sin(az), fe, tol);
        expect_direction(&m, &v, v.centre[0], v.centre[1], ax, tol);
    }
}

static void test_no_direction(void **state)
{
    (void)state;
    axc_model m = model_of(FIXTURE_CENTRAL6);
    axc_view v;
    float px[2], s[2];
    assert_ok(axc_view_init(&v, AXC_VIEW_EQUIRECT, 720, 360, 360.0f));
    px[0] = v.centre[0];
    px[1] = v.centre[1] + v.focal[1] * 1.6f; /* lat > 90 deg */
    assert_err(axc_view_source_pixel(&m, &v, px, s), AXC_E_OUT_OF_FOV);
    px[1] = v.centre[1];
    px[0] = v.centre[0] + v.focal[0] * 3.1f; /* straight back: not seen by a 185 deg lens */
    assert_err(axc_view_source_pixel(&m, &v, px, s), AXC_E_OUT_OF_FOV);
    assert_ok(axc_view_init(&v, AXC_VIEW_FISHEYE, 400, 400, 360.0f));
    px[0] = v.centre[0] + v.focal[0] * 3.2f; /* theta > 180 deg */
    px[1] = v.centre[1];
    assert_err(axc_view_source_pixel(&m, &v, px, s), AXC_E_OUT_OF_FOV);
    /* behind the plane: equirect lon 120 deg, plane z = 1 of the view */
    assert_ok(axc_view_init(&v, AXC_VIEW_EQUIRECT, 720, 360, 360.0f));
    v.depth_kind = AXC_DEPTH_PLANE;
    v.depth = 1.0f;
    px[0] = v.centre[0] + v.focal[0] * 2.1f;
    px[1] = v.centre[1];
    assert_err(axc_view_source_pixel(&m, &v, px, s), AXC_E_OUT_OF_FOV);
    v.depth_kind = AXC_DEPTH_SPHERE; /* on the sphere, but 120 deg: beyond the lens (92.5) */
    assert_err(axc_view_source_pixel(&m, &v, px, s), AXC_E_OUT_OF_FOV);
    px[0] = v.centre[0] + v.focal[0] * 1.5f; /* 86 deg: seen on the sphere, not on the plane */
    assert_ok(axc_view_source_pixel(&m, &v, px, s));
    /* a perspective view looking backwards */
    assert_ok(axc_view_init(&v, AXC_VIEW_PERSPECTIVE, 64, 48, 60.0f));
    rotation_yx(v.rotation, M_PI, 0.0);
    px[0] = v.centre[0];
    px[1] = v.centre[1];
    assert_err(axc_view_source_pixel(&m, &v, px, s), AXC_E_OUT_OF_FOV);
}

/* Scene point of a view pixel under each depth assumption, in double. */
static void scene_point(const axc_view *v, double x, double y, double P[3])
{
    const double a = (x - v->centre[0]) / v->focal[0], b = (y - v->centre[1]) / v->focal[1];
    double e[3] = {a, b, 1.0};
    if (v->kind == AXC_VIEW_EQUIRECT) {
        e[0] = sin(a) * cos(b); e[1] = sin(b); e[2] = cos(a) * cos(b);
    }
    double s = 1.0;
    if (v->depth_kind == AXC_DEPTH_PLANE) s = v->depth / e[2];
    if (v->depth_kind == AXC_DEPTH_SPHERE) s = v->depth / sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
    for (int i = 0; i < 3; ++i)
        P[i] = s * (v->rotation[3 * i] * e[0] + v->rotation[3 * i + 1] * e[1] + v->rotation[3 * i + 2] * e[2]);
}

static void test_depth(void **state)
{
    (void)state;
    axc_model m = model_of(FIXTURE_NONCENTRAL185);
    axc_view v;
    assert_ok(axc_view_init(&v, AXC_VIEW_PERSPECTIVE, 640, 360, 120.0f));
    rotation_yx(v.rotation, 0.4, -0.2);
    const double pix[4][2] = {{0, 0}, {639, 359}, {320, 10}, {600, 200}};
    double worst_shift = 0;
    for (int k = 0; k < 4; ++k) {
        float px[2] = {(float)pix[k][0], (float)pix[k][1]}, s_inf[2], s_plane[2], s_sph[2], t[2];
        v.depth_kind = AXC_DEPTH_INFINITY;
        assert_ok(axc_view_source_pixel(&m, &v, px, s_inf));
        v.depth_kind = AXC_DEPTH_PLANE;
        v.depth = 0.5f;
        assert_ok(axc_view_source_pixel(&m, &v, px, s_plane));
        double P[3];
        scene_point(&v, px[0], px[1], P);
        const float Pf[3] = {(float)P[0], (float)P[1], (float)P[2]};
        assert_ok(axc_project(&m, Pf, t, NULL));
        assert_below(fabs(s_plane[0] - t[0]), 2e-3);
        assert_below(fabs(s_plane[1] - t[1]), 2e-3);
        const double dd = hypot(s_plane[0] - s_inf[0], s_plane[1] - s_inf[1]);
        if (dd > worst_shift) worst_shift = dd;
        v.depth_kind = AXC_DEPTH_SPHERE;
        v.depth = 0.3f;
        assert_ok(axc_view_source_pixel(&m, &v, px, s_sph));
        scene_point(&v, px[0], px[1], P);
        const float Ps[3] = {(float)P[0], (float)P[1], (float)P[2]};
        assert_ok(axc_project(&m, Ps, t, NULL));
        assert_below(fabs(s_sph[0] - t[0]), 2e-3);
        assert_below(fabs(s_sph[1] - t[1]), 2e-3);
        assert_true(hypot(s_sph[0] - s_inf[0], s_sph[1] - s_inf[1]) > 0.05);
    }
    /* the viewpoint shift moves near points by pixels, not rounding */
    print_message("plane at 0.5 m vs infinity: up to %.3f px\n", worst_shift);
    assert_true(worst_shift > 0.5);

    /* equirect on a plane: the same rule, off-axis */
    assert_ok(axc_view_init(&v, AXC_VIEW_EQUIRECT, 720, 360, 360.0f));
    v.depth_kind = AXC_DEPTH_PLANE;
    v.depth = 0.5f;
    float px[2] = {v.centre[0] + v.focal[0] * 0.9f, v.centre[1] - v.focal[1] * 0.4f}, s[2], t[2];
    assert_ok(axc_view_source_pixel(&m, &v, px, s));
    double P[3];
    scene_point(&v, px[0], px[1], P);
    const float Pf[3] = {(float)P[0], (float)P[1], (float)P[2]};
    assert_ok(axc_project(&m, Pf, t, NULL));
    assert_below(fabs(s[0] - t[0]), 2e-3);
    assert_below(fabs(s[1] - t[1]), 2e-3);

    /* a central model ignores the depth */
    axc_model c = model_of(FIXTURE_CENTRAL6);
    float a[2], b[2];
    v.depth_kind = AXC_DEPTH_INFINITY;
    assert_ok(axc_view_source_pixel(&c, &v, px, a));
    v.depth_kind = AXC_DEPTH_SPHERE;
    v.depth = 0.2f;
    assert_ok(axc_view_source_pixel(&c, &v, px, b));
    assert_below(fabs(a[0] - b[0]) + fabs(a[1] - b[1]), 1e-3);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_init),         cmocka_unit_test(test_check),
        cmocka_unit_test(test_rays),         cmocka_unit_test(test_no_direction),
        cmocka_unit_test(test_depth),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
