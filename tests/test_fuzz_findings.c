/* Every input that fuzzing (tools/fuzz) found to make the runtime misbehave,
 * kept as a regression test: the call that once failed now returns an error
 * code or finite results. The parameter files are in support/fuzz_findings.h. */
#include <math.h>
#include <string.h>
#include "support/test_util.h"
#include "support/fixtures.h"
#include "support/fuzz_findings.h"

static int all_finite(const float *v, int n)
{
    for (int i = 0; i < n; ++i)
        if (!isfinite(v[i])) return 0;
    return 1;
}

/* Projects P (point or direction), with and without the Jacobian: success
   only with finite values, failure only with a code that says why. */
static void check_project(const axc_model *m, float X, float Y, float Z, int direction)
{
    const float P[3] = {X, Y, Z};
    for (int with_j = 0; with_j < 2; ++with_j) {
        float pix[2] = {0, 0}, J[6] = {0};
        const int rc = direction ? axc_project_direction(m, P, pix, with_j ? J : NULL)
                                 : axc_project(m, P, pix, with_j ? J : NULL);
        if (rc == AXC_OK) {
            assert_true(all_finite(pix, 2));
            if (with_j) assert_true(all_finite(J, 6));
        } else if (rc != AXC_E_OUT_OF_FOV && rc != AXC_E_DEGENERATE && rc != AXC_E_RESULT_RANGE) {
            fail_msg("(%g, %g, %g): unexpected %s", X, Y, Z, axc_strerror(rc));
        }
    }
}

static void load(axc_model *m, const unsigned char *file, size_t size)
{
    assert_ok(axc_model_load(m, file, size));
}

/* Huge f(0) and g: w * guess_step_inverse went beyond int range, and the
   cast was undefined. Such a lens is now refused (|f| > AXC_MAX_DISTORTION). */
static void test_guess_index_overflow(void **state)
{
    (void)state;
    axc_model m;
    assert_err(axc_model_load(&m, finding_guess_index_overflow, sizeof finding_guess_index_overflow),
               AXC_E_BAD_DISTORTION);
}

/* f(0) = 4.6e-41 px: x^2 + y^2 + f^2 underflowed. Refused now: the subnormal
   f(0) loads as 0, and f(0) must be positive. */
static void test_tiny_f0_refused(void **state)
{
    (void)state;
    axc_model m;
    assert_err(axc_model_load(&m, finding_unproject_tiny_f0, sizeof finding_unproject_tiny_f0),
               AXC_E_BAD_DISTORTION);
}

/* dG/drho = 0 at the valid radius: the Jacobian is unbounded there. */
static void test_jacobian_at_turning_point(void **state)
{
    (void)state;
    axc_model m;
    load(&m, finding_fov_edge_jacobian, sizeof finding_fov_edge_jacobian);
    check_project(&m, 0.677f, 0, 0.734f, 0);
    /* this one's table has f(0) = 2e-41 px (loads as 0): refused now */
    assert_err(axc_model_load(&m, finding_flat_f_jacobian, sizeof finding_flat_f_jacobian),
               AXC_E_BAD_DISTORTION);
}

/* On the axis with f(0) = 1e38: k = f(0)/Z overflowed and k * 0 was NaN.
   Refused now; on a sane model the axis gives the centre exactly. */
static void test_axis_overflow(void **state)
{
    (void)state;
    axc_model m;
    assert_err(axc_model_load(&m, finding_axis_overflow, sizeof finding_axis_overflow),
               AXC_E_BAD_DISTORTION);
    axc_params p;
    fixture_params(FIXTURE_CENTRAL6, &p);
    assert_ok(axc_model_init(&m, &p));
    float pix[2];
    const float P[3] = {0, 0, 1e-30f};
    assert_ok(axc_project(&m, P, pix, NULL));
    assert_true(pix[0] == m.centre[0] && pix[1] == m.centre[1]);
    check_project(&m, 0, 0, 1e-30f, 0);
    check_project(&m, 0.0076f, -1e-30f, 7.6e34f, 0);
}

/* g(0) = -6e31 m: the point (0, 0, 0) counted as a direction but kept g(0).
   Refused now (|g| > AXC_MAX_SHIFT); the far-point path is checked on a lens
   with a large but allowed g(0). */
static void test_huge_axis_shift(void **state)
{
    (void)state;
    axc_model m;
    assert_err(axc_model_load(&m, finding_huge_axis_shift_jacobian,
                              sizeof finding_huge_axis_shift_jacobian),
               AXC_E_BAD_RADIAL);
    axc_params p;
    fixture_params(FIXTURE_NONCENTRAL185, &p);
    p.viewpoint_shift.power_mask |= 1u;
    p.viewpoint_shift.value[0] = -900.0; /* g(0) = -900 m */
    assert_ok(axc_model_init(&m, &p));
    float pix[2], J[6];
    const float origin[3] = {0, 0, -900.0f}, zero[3] = {0, 0, 0};
    assert_err(axc_project(&m, origin, pix, J), AXC_E_DEGENERATE);
    assert_ok(axc_project(&m, zero, pix, J)); /* on the axis, 900 m ahead of the origin */
    assert_true(all_finite(pix, 2) && all_finite(J, 6));
    check_project(&m, 0, 0, 2e15f, 0);
    check_project(&m, 3e15f, 0, 0, 0);
}

/* A table spanning 3e-36 px: f at the valid radius overflowed f^2 in
   axc_field_of_view. Refused now. */
static void test_fov_overflow(void **state)
{
    (void)state;
    axc_model m;
    assert_err(axc_model_load(&m, finding_fov_overflow, sizeof finding_fov_overflow),
               AXC_E_BAD_DISTORTION);
}

/* Points of 1e-40 on any model: 1/s overflowed and NaN reached a table index. */
static void test_subnormal_points(void **state)
{
    (void)state;
    for (int w = 0; w < FIXTURE_COUNT; ++w) {
        axc_params p;
        axc_model m;
        fixture_params(w, &p);
        assert_ok(axc_model_init(&m, &p));
        check_project(&m, 1e-40f, 1e-40f, 1e-40f, 0);
        check_project(&m, 1e-40f, 1e-40f, 1e-40f, 1);
        check_project(&m, 0, 0, 1e-37f, 0);
        check_project(&m, -1e-45f, 0, 1e-45f, 1);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_guess_index_overflow), cmocka_unit_test(test_tiny_f0_refused),
        cmocka_unit_test(test_jacobian_at_turning_point), cmocka_unit_test(test_axis_overflow),
        cmocka_unit_test(test_huge_axis_shift), cmocka_unit_test(test_fov_overflow),
        cmocka_unit_test(test_subnormal_points),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
