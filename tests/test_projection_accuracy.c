/* Float runtime against the double reference over the whole image circle of
 * every fixture camera: ray directions, projection of points at 0.1 m .. 100 m
 * and at infinity, round trips, and Jacobians. The worst case is asserted. */
#include <math.h>
#include "support/test_util.h"
#include "support/fixtures.h"
#include "support/reference.h"

#define MAX_PROJECTION_ERROR_PX 0.002
#define MAX_ROUND_TRIP_ERROR_PX 0.002
#define MAX_DIRECTION_ERROR_RAD 1e-6

static const double depths_m[] = {0.1, 0.3, 1.0, 3.0, 10.0, 100.0};
#define N_DEPTHS (sizeof depths_m / sizeof depths_m[0])

typedef struct stats {
    double projection, round_trip, direction, origin;
    long points;
} stats;

static double angle_between(const double a[3], const float b[3])
{
    /* atan2(|a x b|, a . b), accurate for tiny angles */
    const double cx = a[1] * b[2] - a[2] * b[1], cy = a[2] * b[0] - a[0] * b[2],
                 cz = a[0] * b[1] - a[1] * b[0];
    return atan2(sqrt(cx * cx + cy * cy + cz * cz), a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
}

static double pixel_distance(const double a[2], const float b[2])
{
    return hypot(a[0] - b[0], a[1] - b[1]);
}

/* A fixture camera as exact parameters, float model and double reference. */
static void load_fixture(int which, axc_params *p, axc_model *m, ref_model *ref)
{
    fixture_params(which, p);
    assert_ok(axc_model_init(m, p));
    ref_init(ref, p);
}

/* Every check for one pixel of the image circle. */
static void check_pixel(const axc_model *m, const ref_model *ref, double u, double v, stats *s)
{
    const double uv[2] = {u, v};
    double o[3], d[3];
    if (ref_unproject(ref, uv, o, d) != 0) return;
    const float uvf[2] = {(float)u, (float)v};
    float of[3], df[3], pix[2];
    /* (1) ray: direction and origin */
    assert_ok(axc_unproject(m, uvf, of, df));
    double ref_o[3], ref_d[3];
    const double uv_as_float[2] = {uvf[0], uvf[1]};
    assert_int_equal(ref_unproject(ref, uv_as_float, ref_o, ref_d), 0);
    s->direction = fmax(s->direction, angle_between(ref_d, df));
    s->origin = fmax(s->origin, fabs(ref_o[2] - of[2]));
    /* (2) projection of points on the exact ray, and of the direction */
    for (size_t k = 0; k <= N_DEPTHS; ++k) {
        float P[3];
        double Pd[3], expected[2];
        int rc;
        if (k < N_DEPTHS) {
            for (int i = 0; i < 3; ++i) P[i] = (float)(o[i] + depths_m[k] * d[i]);
            for (int i = 0; i < 3; ++i) Pd[i] = P[i];
            assert_int_equal(ref_project(ref, Pd, 0, expected), 0);
            rc = axc_project(m, P, pix, NULL);
        } else {
            for (int i = 0; i < 3; ++i) P[i] = (float)d[i];
            for (int i = 0; i < 3; ++i) Pd[i] = P[i];
            assert_int_equal(ref_project(ref, Pd, 1, expected), 0);
            rc = axc_project_direction(m, P, pix, NULL);
        }
        if (rc != AXC_OK)
            fail_msg("project failed (%s) at pixel (%.1f, %.1f), depth %d", axc_strerror(rc), u, v, (int)k);
        s->projection = fmax(s->projection, pixel_distance(expected, pix));
        ++s->points;
        /* (3) round trip in float, as a device does it */
        if (k < N_DEPTHS) {
            const float D = (float)depths_m[k];
            const float Q[3] = {of[0] + D * df[0], of[1] + D * df[1], of[2] + D * df[2]};
            assert_ok(axc_project(m, Q, pix, NULL));
        } else {
            assert_ok(axc_project_direction(m, df, pix, NULL));
        }
        s->round_trip = fmax(s->round_trip, pixel_distance(uv_as_float, pix));
    }
}

static void run_fixture(int which)
{
    axc_params p;
    axc_model m;
    ref_model ref;
    stats s = {0, 0, 0, 0, 0};
    load_fixture(which, &p, &m, &ref);
    /* the float valid radius is the reference's, to float precision */
    assert_below(fabs(m.rho_valid - ref.rho_valid), 1e-4 * ref.rho_valid);

    for (double v = 0; v < p.image_height; v += GRID_STEP_PX)
        for (double u = 0; u < p.image_width; u += GRID_STEP_PX)
            check_pixel(&m, &ref, u, v, &s);
    /* the rim of the image circle, just inside the valid radius */
    for (int i = 0; i < RING_SAMPLES; ++i) {
        const double a = 2 * M_PI * i / RING_SAMPLES, r = m.rho_valid * (1 - 1e-5);
        const double xy[2] = {r * cos(a), r * sin(a)};
        double uv[2];
        ref_ideal_to_pixel(&ref, xy, uv);
        check_pixel(&m, &ref, uv[0], uv[1], &s);
    }
    print_message("%-14s rho_valid %.3f px, %ld projections: worst projection %.2e px, "
                  "round trip %.2e px, direction %.2e rad, origin %.2e m\n",
                  fixture_name(which), m.rho_valid, s.points, s.projection, s.round_trip,
                  s.direction, s.origin);
    assert_true(s.points > 1000);
    assert_below(s.projection, MAX_PROJECTION_ERROR_PX);
    assert_below(s.round_trip, MAX_ROUND_TRIP_ERROR_PX);
    assert_below(s.direction, MAX_DIRECTION_ERROR_RAD);
    assert_below(s.origin, 1e-7);
}

static void test_ocamcalib(void **state) { (void)state; run_fixture(FIXTURE_OCAMCALIB); }
static void test_central6(void **state) { (void)state; run_fixture(FIXTURE_CENTRAL6); }
static void test_noncentral185(void **state) { (void)state; run_fixture(FIXTURE_NONCENTRAL185); }
static void test_table(void **state) { (void)state; run_fixture(FIXTURE_TABLE); }

/* d(u,v)/d(X,Y,Z) against central differences of the double reference. */
static void check_jacobians(int which)
{
    axc_params p;
    axc_model m;
    ref_model ref;
    load_fixture(which, &p, &m, &ref);
    double worst = 0;
    for (int i = 0; i < 400; ++i) {
        /* directions spread over the field of view, depths 0.2 .. 20 m */
        const double a = 0.7 * i, r = m.rho_valid * (0.02 + 0.97 * ((i * 37) % 400) / 400.0);
        const double xy[2] = {r * cos(a), r * sin(a)}, D = 0.2 * pow(10.0, (i % 5) * 0.5);
        double uv[2], o[3], d[3];
        ref_ideal_to_pixel(&ref, xy, uv);
        assert_int_equal(ref_unproject(&ref, uv, o, d), 0);
        for (int dir = 0; dir < 2; ++dir) {
            double P[3], J[6];
            for (int k = 0; k < 3; ++k) P[k] = dir ? d[k] : o[k] + D * d[k];
            const double h = 1e-6 * (dir ? 1.0 : D);
            for (int k = 0; k < 3; ++k) {
                double Pp[3] = {P[0], P[1], P[2]}, Pm[3] = {P[0], P[1], P[2]}, up[2], um[2];
                Pp[k] += h;
                Pm[k] -= h;
                assert_int_equal(ref_project(&ref, Pp, dir, up), 0);
                assert_int_equal(ref_project(&ref, Pm, dir, um), 0);
                J[k] = (up[0] - um[0]) / (2 * h);
                J[3 + k] = (up[1] - um[1]) / (2 * h);
            }
            const float Pf[3] = {(float)P[0], (float)P[1], (float)P[2]};
            float pix[2], Jf[6];
            if (dir) assert_ok(axc_project_direction(&m, Pf, pix, Jf));
            else assert_ok(axc_project(&m, Pf, pix, Jf));
            double scale = 0;
            for (int k = 0; k < 6; ++k) scale = fmax(scale, fabs(J[k]));
            for (int k = 0; k < 6; ++k) worst = fmax(worst, fabs(J[k] - Jf[k]) / scale);
        }
    }
    print_message("%-14s worst Jacobian error %.2e (relative to its largest entry)\n",
                  fixture_name(which), worst);
    assert_below(worst, 1e-3);
}

static void test_jacobians(void **state)
{
    (void)state;
    for (int w = 0; w < FIXTURE_COUNT; ++w) check_jacobians(w);
}

/* On-axis points: exact centre pixel and the pinhole-limit Jacobian. */
static void test_on_axis(void **state)
{
    (void)state;
    for (int w = 0; w < FIXTURE_COUNT; ++w) {
        axc_params p;
        axc_model m;
        ref_model ref;
        load_fixture(w, &p, &m, &ref);
        const float P[3] = {0.0f, 0.0f, 2.0f};
        float pix[2], J[6];
        assert_ok(axc_project(&m, P, pix, J));
        assert_below(fabs(pix[0] - p.centre[0]) + fabs(pix[1] - p.centre[1]), 1e-4);
        /* compare with a point a hair off the axis */
        const float Q[3] = {1e-4f, 0.0f, 2.0f};
        float pq[2];
        assert_ok(axc_project(&m, Q, pq, NULL));
        assert_below(fabs((pq[0] - pix[0]) / 1e-4 - J[0]), 1e-2 * fabs(J[0]));
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ocamcalib), cmocka_unit_test(test_central6),
        cmocka_unit_test(test_noncentral185), cmocka_unit_test(test_table),
        cmocka_unit_test(test_jacobians), cmocka_unit_test(test_on_axis),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
