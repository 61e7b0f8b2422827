/* Model construction: every parameter check, the float conversion, radial
 * functions against the reference, the valid radius, special projections. */
#include <math.h>
#include <stddef.h>
#include <string.h>
#include "support/test_util.h"
#include "support/fixtures.h"
#include "support/reference.h"
#include "../src/internal.h"

static axc_params fixture(int which)
{
    axc_params p;
    fixture_params(which, &p);
    return p;
}

static void test_version_and_errors(void **state)
{
    (void)state;
    assert_int_equal(axc_version_number(), AXC_VERSION_NUMBER);
    assert_string_equal(axc_version_string(), "0.1.0");
    /* every code has its own text */
    const int codes[] = {AXC_OK, AXC_E_ARGUMENT, AXC_E_NONFINITE_INPUT, AXC_E_OUT_OF_FOV,
                         AXC_E_DEGENERATE, AXC_E_BUFFER_TOO_SMALL, AXC_E_RESULT_RANGE, AXC_E_BAD_SENSOR,
                         AXC_E_BAD_RADIAL, AXC_E_BAD_DISTORTION, AXC_E_BAD_RADIUS,
                         AXC_E_BAD_IMAGE_SIZE, AXC_E_NONFINITE_PARAM, AXC_E_PARAM_RANGE, AXC_E_BAD_POSE,
                         AXC_E_TRUNCATED, AXC_E_BAD_MAGIC, AXC_E_VERSION, AXC_E_OVERSIZED,
                         AXC_E_TRAILING_DATA, AXC_E_CRC, AXC_E_BAD_RECORD,
                         AXC_E_UNKNOWN_RECORD, AXC_E_DUPLICATE_RECORD,
                         AXC_E_MISSING_RECORD, AXC_E_IO, AXC_E_BAD_VIEW, AXC_E_BAD_MAP,
                         AXC_E_MAP_RANGE, AXC_E_BAD_IMAGE, AXC_E_ALIGNMENT};
    const size_t n = sizeof codes / sizeof codes[0];
    for (size_t i = 0; i < n; ++i) {
        assert_string_not_equal(axc_strerror(codes[i]), axc_strerror(12345));
        for (size_t j = 0; j < i; ++j)
            assert_string_not_equal(axc_strerror(codes[i]), axc_strerror(codes[j]));
    }
}

/* The structs that cross the ABI have the same layout on every target
   (fixed-width members only): this runs on x86-64, aarch64 and Cortex-M4F. */
static void test_abi_layout(void **state)
{
    (void)state;
    assert_int_equal(sizeof(axc_params), 1272);
    assert_int_equal(sizeof(axc_model), 964);
    assert_int_equal(sizeof(axc_rig_pose), 96);
    assert_int_equal(offsetof(axc_params, has_pose), 1168);
    assert_int_equal(offsetof(axc_params, pose), 1176);
    assert_int_equal(offsetof(axc_model, rotation), 92);
    assert_int_equal(sizeof(axc_radial_params), 536);
    assert_int_equal(offsetof(axc_params, centre), 16);
    assert_int_equal(offsetof(axc_params, distortion), 96);
    assert_int_equal(offsetof(axc_model, rho_valid), 68);
    assert_int_equal(offsetof(axc_model, guess_rho), 708);
}

static void test_f64_to_f32_matches_cast(void **state)
{
    (void)state;
    const double special[] = {0.0, -0.0, 1.0, -1.0, 0.1, 1.1754943508222875e-38 /* 2^-126 */, 3.4028234e38,
                              3.40282356e38 /* rounds to FLT_MAX */, 1.0 + 1e-12,
                              16777217.0, 16777219.0, 619.4141945172565, -547.877647309808};
    for (size_t i = 0; i < sizeof special / sizeof special[0]; ++i) {
        float a;
        assert_ok(axc__f64_to_f32(special[i], &a));
        const float b = (float)special[i];
        assert_memory_equal(&a, &b, sizeof a);
    }
    /* pseudo-random bit patterns over the whole float range */
    uint64_t x = 88172645463325252ull;
    for (int i = 0; i < 200000; ++i) {
        x ^= x << 13; x ^= x >> 7; x ^= x << 17;
        /* exponents of float's normal range and a little beyond its top */
        uint64_t bits = (x & 0x800FFFFFFFFFFFFFull) | ((uint64_t)(897 + (x >> 40) % 256) << 52);
        double d;
        memcpy(&d, &bits, sizeof d);
        float a;
        if (fabs(d) >= 3.4028235677973366e38) {
            assert_err(axc__f64_to_f32(d, &a), AXC_E_PARAM_RANGE);
            continue;
        }
        assert_ok(axc__f64_to_f32(d, &a));
        const float b = (float)d;
        assert_memory_equal(&a, &b, sizeof a);
    }
    float a;
    /* below float's normal range: signed zero (documented; no subnormals) */
    const double tiny[] = {1e-40, -1e-40, 1.401298464324817e-45, 1e-300, -4.9e-324,
                           1.17549435e-38 /* just below 2^-126 */};
    for (size_t i = 0; i < sizeof tiny / sizeof tiny[0]; ++i) {
        assert_ok(axc__f64_to_f32(tiny[i], &a));
        assert_true(a == 0.0f && (signbit(a) != 0) == (tiny[i] < 0));
    }
    assert_err(axc__f64_to_f32(NAN, &a), AXC_E_NONFINITE_PARAM);
    assert_err(axc__f64_to_f32(-INFINITY, &a), AXC_E_NONFINITE_PARAM);
    assert_err(axc__f64_to_f32(1e39, &a), AXC_E_PARAM_RANGE);
}

static void test_crc32_known_value(void **state)
{
    (void)state;
    assert_int_equal(axc_crc32(0, "123456789", 9), 0xCBF43926u); /* the check value */
    assert_int_equal(axc_crc32(0, "", 0), 0u);
    /* incremental use gives the same result */
    assert_int_equal(axc_crc32(axc_crc32(0, "1234", 4), "56789", 5), 0xCBF43926u);
}

static void test_all_fixtures_init(void **state)
{
    (void)state;
    for (int w = 0; w < FIXTURE_COUNT; ++w) {
        axc_params p = fixture(w);
        axc_model m;
        assert_ok(axc_model_init(&m, &p));
        assert_int_equal(m.central, w == FIXTURE_OCAMCALIB || w == FIXTURE_CENTRAL6);
        assert_int_equal(m.image_width, p.image_width);
    }
}

/* Each broken parameter gets its own error code. */
static void test_parameter_checks(void **state)
{
    (void)state;
    axc_model m;
    axc_params p = fixture(FIXTURE_CENTRAL6);
#define EXPECT(mutation, code) \
    do { p = fixture(FIXTURE_NONCENTRAL185); mutation; assert_err(axc_model_init(&m, &p), code); } while (0)
    assert_err(axc_model_init(NULL, &p), AXC_E_ARGUMENT);
    /* a failed init leaves a zeroed model that every call refuses */
    p.rho_ref = NAN;
    assert_err(axc_model_init(&m, &p), AXC_E_NONFINITE_PARAM);
    {
        static const axc_model zero;
        const float P[3] = {0.1f, 0.2f, 1.0f}, uv[2] = {1, 1};
        float pix[2], o[3], d[3], sn, cs;
        assert_memory_equal(&m, &zero, sizeof m);
        assert_err(axc_project(&m, P, pix, NULL), AXC_E_ARGUMENT);
        assert_err(axc_project_direction(&m, P, pix, NULL), AXC_E_ARGUMENT);
        assert_err(axc_unproject(&m, uv, o, d), AXC_E_ARGUMENT);
        assert_err(axc_field_of_view(&m, &sn, &cs), AXC_E_ARGUMENT);
    }
    assert_err(axc_model_init(&m, NULL), AXC_E_ARGUMENT);
    EXPECT(p.image_width = 0, AXC_E_BAD_IMAGE_SIZE);
    EXPECT(p.image_height = 70000, AXC_E_BAD_IMAGE_SIZE);
    EXPECT(p.sensor_kind = 7, AXC_E_BAD_SENSOR);
    EXPECT(p.sensor_kind = AXC_SENSOR_AFFINE, AXC_E_BAD_SENSOR);   /* projective != 0 */
    EXPECT((p.sensor_kind = AXC_SENSOR_IDENTITY, p.projective[0] = p.projective[1] = 0),
           AXC_E_BAD_SENSOR);                                       /* stretch != I */
    EXPECT((p.stretch[0] = 0, p.stretch[1] = 0), AXC_E_BAD_SENSOR); /* singular */
    EXPECT(p.stretch[0] = -1, AXC_E_BAD_SENSOR);                     /* mirrored */
    EXPECT(p.projective[0] = 1e-2, AXC_E_BAD_SENSOR);                /* horizon in view */
    EXPECT(p.reserved = 1, AXC_E_BAD_SENSOR);
    EXPECT(p.centre[0] = NAN, AXC_E_NONFINITE_PARAM);
    EXPECT(p.stretch[1] = INFINITY, AXC_E_NONFINITE_PARAM);
    EXPECT(p.centre[1] = 1e300, AXC_E_PARAM_RANGE);
    EXPECT(p.rho_ref = 0, AXC_E_BAD_RADIUS);
    EXPECT(p.rho_max = -5, AXC_E_BAD_RADIUS);
    EXPECT(p.rho_max = 2e6, AXC_E_BAD_RADIUS);                      /* > AXC_MAX_RADIUS */
    EXPECT((p.rho_max = 0.5), AXC_E_BAD_RADIUS);                    /* under a pixel */
    EXPECT((p.distortion.value[0] = 2e8), AXC_E_BAD_DISTORTION);    /* > AXC_MAX_DISTORTION */
    EXPECT((p.viewpoint_shift.value[2] = 5e3), AXC_E_BAD_RADIAL);   /* > AXC_MAX_SHIFT */
    EXPECT(p.rho_ref = NAN, AXC_E_NONFINITE_PARAM);
    EXPECT(p.distortion.kind = AXC_RADIAL_ZERO, AXC_E_BAD_RADIAL);
    EXPECT(p.distortion.kind = 9, AXC_E_BAD_RADIAL);
    EXPECT(p.distortion.power_mask = 0, AXC_E_BAD_RADIAL);
    EXPECT(p.distortion.power_mask |= 1u << 20, AXC_E_BAD_RADIAL);
    EXPECT(p.distortion.value[1] = 0.5, AXC_E_BAD_RADIAL);          /* outside the mask */
    EXPECT(p.distortion.value[3] = NAN, AXC_E_BAD_RADIAL);          /* outside the mask */
    EXPECT(p.distortion.value[2] = NAN, AXC_E_NONFINITE_PARAM);
    EXPECT(p.distortion.value[0] = -600, AXC_E_BAD_DISTORTION);     /* looks backwards */
    EXPECT(p.distortion.value[0] = 0, AXC_E_BAD_DISTORTION);
    EXPECT(p.distortion.reserved = 2, AXC_E_BAD_RADIAL);
    EXPECT(p.viewpoint_shift.value[0] = 1e60, AXC_E_BAD_RADIAL);    /* outside the mask */
    EXPECT((p.viewpoint_shift.kind = AXC_RADIAL_ZERO), AXC_E_BAD_RADIAL); /* values left */
    EXPECT((p.viewpoint_shift.value[2] = 1e300), AXC_E_PARAM_RANGE);
    EXPECT((p.distortion.power_mask = 1u, p.distortion.value[2] = p.distortion.value[4] =
            p.distortion.value[6] = p.distortion.value[8] = p.distortion.value[10] = 0,
            p.distortion.value[0] = 0.5), AXC_E_BAD_DISTORTION); /* f(0) = 0.5 px: no lens */
    /* turning point at the very centre: no valid radius */
    EXPECT((p.distortion.value[2] = 1e12), AXC_E_BAD_RADIUS);
#undef EXPECT
#define EXPECT(mutation, code) \
    do { p = fixture(FIXTURE_TABLE); mutation; assert_err(axc_model_init(&m, &p), code); } while (0)
    EXPECT(p.distortion.count = 1, AXC_E_BAD_RADIAL);
    EXPECT(p.distortion.count = AXC_TABLE_MAX_SAMPLES + 1, AXC_E_BAD_RADIAL);
    EXPECT(p.distortion.table_rho_max = 0, AXC_E_BAD_RADIAL);
    EXPECT(p.distortion.table_rho_max = 1e-44, AXC_E_BAD_RADIAL);
    EXPECT(p.viewpoint_shift.value[40] = 1, AXC_E_BAD_RADIAL);      /* past count */
    EXPECT(p.distortion.value[5] = INFINITY, AXC_E_NONFINITE_PARAM);
#undef EXPECT
}

static void test_radial_functions_match_reference(void **state)
{
    (void)state;
    for (int w = 0; w < FIXTURE_COUNT; ++w) {
        axc_params p = fixture(w);
        axc_model m;
        assert_ok(axc_model_init(&m, &p));
        double worst_f = 0, worst_df = 0, worst_g = 0;
        for (int i = 0; i <= 2000; ++i) {
            const double rho = m.rho_valid * i / 2000.0;
            double dref, gref_d;
            const double fref = ref_radial(&p.distortion, p.rho_ref, rho, &dref);
            const double gref = ref_radial(&p.viewpoint_shift, p.rho_ref, rho, &gref_d);
            float df, dg;
            const float f = axc__radial_eval(&m.distortion, (float)rho, &df);
            const float g = axc__radial_eval(&m.viewpoint_shift, (float)rho, &dg);
            worst_f = fmax(worst_f, fabs(f - fref));
            worst_df = fmax(worst_df, fabs(df - dref));
            worst_g = fmax(worst_g, fabs(g - gref));
        }
        assert_below(worst_f, 2e-3);  /* px, f ~ 1000 px */
        assert_below(worst_df, 1e-5);
        assert_below(worst_g, 1e-8);  /* m */
    }
}

static void test_table_interpolant_properties(void **state)
{
    (void)state;
    axc_params p = fixture(FIXTURE_TABLE);
    axc_model m;
    assert_ok(axc_model_init(&m, &p));
    const double h = p.distortion.table_rho_max / (p.distortion.count - 1);
    for (int i = 0; i < p.distortion.count - 1; ++i) {
        /* passes through the samples */
        float d;
        const float f = axc__radial_eval(&m.distortion, (float)(i * h), &d);
        assert_below(fabs(f - p.distortion.value[i]), 1e-4 * fabs(p.distortion.value[0]));
        /* continuous slope across the knots */
        float dl, dr;
        if (i > 0) {
            axc__radial_eval(&m.distortion, (float)(i * h - 1e-3), &dl);
            axc__radial_eval(&m.distortion, (float)(i * h + 1e-3), &dr);
            assert_below(fabs(dl - dr), 1e-4);
        }
    }
    /* even at the centre: zero slope */
    float d0;
    axc__radial_eval(&m.distortion, 0.0f, &d0);
    assert_below(fabs(d0), 1e-6);
}

/* The valid radius follows the first turning point of the incidence angle. */
static void test_valid_radius_turning_point(void **state)
{
    (void)state;
    /* f = 1000 - 600 t^2 + 200 t^4: the angle turns back at t = 1.373 */
    axc_params p;
    axc_params_defaults(&p, 3000, 3000, 1500, 1500);
    p.rho_ref = 1000;
    p.rho_max = 2000;
    p.distortion.power_mask = 1u | 4u | 16u;
    p.distortion.value[0] = 1000;
    p.distortion.value[2] = -600;
    p.distortion.value[4] = 200;
    axc_model m;
    ref_model ref;
    assert_ok(axc_model_init(&m, &p));
    ref_init(&ref, &p);
    assert_below(fabs(ref.rho_valid - 1373.0), 1.0);
    assert_below(fabs(m.rho_valid - ref.rho_valid), 1e-4 * ref.rho_valid);
    /* angle grows up to it and shrinks after */
    double df;
    const double r = ref.rho_valid;
    const double f1 = ref_f(&ref, r * 0.999, &df), g1 = f1 - 0.999 * r * df;
    const double f2 = ref_f(&ref, r * 1.001, &df), g2 = f2 - 1.001 * r * df;
    assert_true(g1 > 0 && g2 < 0);
    /* projecting just inside works, just outside is out of view */
    float sn, cs;
    assert_ok(axc_field_of_view(&m, &sn, &cs));
    const double a = atan2(sn, cs);
    const float in[3] = {(float)sin(0.999 * a), 0, (float)cos(0.999 * a)};
    float pix[2];
    assert_ok(axc_project_direction(&m, in, pix, NULL));
    const float out[3] = {(float)sin(1.001 * a), 0, (float)cos(1.001 * a)};
    assert_err(axc_project_direction(&m, out, pix, NULL), AXC_E_OUT_OF_FOV);
    /* at the edge itself d theta / d rho = 0: the Jacobian may be unbounded,
       but a success never comes with a non-finite value */
    for (int i = -20; i <= 20; ++i) {
        const double b = a * (1 + i * 1e-7);
        const float edge[3] = {(float)sin(b), 0, (float)cos(b)};
        float J[6];
        const int rc = axc_project_direction(&m, edge, pix, J);
        assert_true(rc == AXC_OK || rc == AXC_E_OUT_OF_FOV || rc == AXC_E_RESULT_RANGE);
        if (rc == AXC_OK)
            for (int k = 0; k < 6; ++k) assert_true(isfinite(J[k]));
    }
}

static void test_special_points(void **state)
{
    (void)state;
    axc_params p = fixture(FIXTURE_NONCENTRAL185);
    axc_model m;
    assert_ok(axc_model_init(&m, &p));
    float pix[2] = {-7, -7}, J[6];
    const float nan3[3] = {NAN, 0, 1}, inf3[3] = {0, INFINITY, 1}, zero[3] = {0, 0, 0};
    assert_err(axc_project(&m, nan3, pix, J), AXC_E_NONFINITE_INPUT);
    assert_err(axc_project(&m, inf3, pix, J), AXC_E_NONFINITE_INPUT);
    assert_err(axc_project_direction(&m, nan3, pix, J), AXC_E_NONFINITE_INPUT);
    assert_err(axc_project(&m, zero, pix, J), AXC_E_DEGENERATE);       /* the ray origin g(0) = 0 */
    assert_err(axc_project_direction(&m, zero, pix, J), AXC_E_DEGENERATE);
    assert_true(pix[0] == -7 && pix[1] == -7);                          /* untouched on error */
    assert_err(axc_project(NULL, zero, pix, J), AXC_E_ARGUMENT);
    assert_err(axc_project(&m, zero, NULL, J), AXC_E_ARGUMENT);
    /* straight behind the camera, and 100 deg off axis on a 185 deg lens */
    const float behind[3] = {0, 0, -1}, past[3] = {0.9848f, 0, -0.1736f};
    assert_err(axc_project(&m, behind, pix, NULL), AXC_E_OUT_OF_FOV);
    assert_err(axc_project_direction(&m, past, pix, NULL), AXC_E_OUT_OF_FOV);
    /* 91 deg off axis (z < 0) is inside a 185 deg field of view */
    const float side[3] = {0.99985f, 0, -0.01745f};
    assert_ok(axc_project_direction(&m, side, pix, NULL));
    assert_ok(axc_project(&m, side, pix, NULL));
    /* the sin/cos of the half field of view match 92.5 deg */
    float sn, cs;
    assert_ok(axc_field_of_view(&m, &sn, &cs));
    assert_below(fabs(atan2(sn, cs) * 180 / M_PI - 92.5), 0.1);
    /* unproject: NaN, outside the circle, origin optional */
    float o[3], d[3];
    const float nanpix[2] = {NAN, 3}, corner[2] = {0, 0}, centre[2] = {1227.4f, 1019.2f};
    assert_err(axc_unproject(&m, nanpix, o, d), AXC_E_NONFINITE_INPUT);
    assert_err(axc_unproject(&m, corner, o, d), AXC_E_OUT_OF_FOV);
    assert_ok(axc_unproject(&m, centre, NULL, d));
    assert_below(fabs(d[2] - 1.0), 1e-6);
    /* a point 1e-37 m from a central camera: the pixel is fine, its Jacobian
       (~f / distance) does not fit a float */
    {
        axc_params pc = fixture(FIXTURE_CENTRAL6);
        axc_model mc;
        assert_ok(axc_model_init(&mc, &pc));
        const float tiny[3] = {1e-38f, 0, 1e-37f};
        assert_ok(axc_project(&mc, tiny, pix, NULL));
        assert_err(axc_project(&mc, tiny, pix, J), AXC_E_RESULT_RANGE);
    }
    /* a pixel far beyond the homography's horizon */
    const float far[2] = {-3e6f, 1e6f};
    assert_err(axc_unproject(&m, far, o, d), AXC_E_OUT_OF_FOV);
}

/* Tiny and huge coordinates: no overflow or underflow in R = |(X, Y)|. */
static void test_extreme_scales(void **state)
{
    (void)state;
    for (int w = 0; w < FIXTURE_COUNT; ++w) {
        axc_params p = fixture(w);
        axc_model m;
        assert_ok(axc_model_init(&m, &p));
        const float unit[3] = {0.3f, -0.2f, 0.9f};
        float ref[2], pix[2], Jref[6], J[6];
        assert_ok(axc_project_direction(&m, unit, ref, Jref));
        const float scales[] = {1e-30f, 1e-20f, 1e20f, 1e30f, 3e38f};
        for (size_t i = 0; i < sizeof scales / sizeof scales[0]; ++i) {
            const float s = scales[i], P[3] = {unit[0] * s, unit[1] * s, unit[2] * s};
            assert_ok(axc_project_direction(&m, P, pix, J));
            assert_below(fabs(pix[0] - ref[0]) + fabs(pix[1] - ref[1]), 1e-3);
            assert_below(fabs(J[0] * s - Jref[0]), 1e-3 * fabs(Jref[0]));
            const int rc = axc_project(&m, P, pix, NULL);
            if (!m.central && s < 1e-15f) {
                assert_err(rc, AXC_E_DEGENERATE); /* inside the axial ray origin's scale */
            } else {
                assert_ok(rc);
                assert_below(fabs(pix[0] - ref[0]) + fabs(pix[1] - ref[1]), s > 1 ? 1e-3 : 1e-2);
            }
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_version_and_errors),
        cmocka_unit_test(test_abi_layout),
        cmocka_unit_test(test_f64_to_f32_matches_cast),
        cmocka_unit_test(test_crc32_known_value),
        cmocka_unit_test(test_all_fixtures_init),
        cmocka_unit_test(test_parameter_checks),
        cmocka_unit_test(test_radial_functions_match_reference),
        cmocka_unit_test(test_table_interpolant_properties),
        cmocka_unit_test(test_valid_radius_turning_point),
        cmocka_unit_test(test_special_points),
        cmocka_unit_test(test_extreme_scales),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
