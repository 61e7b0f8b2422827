// The templated model (host/src/core/model_math.hpp) against the double reference
// (tests/support/reference.c) and the float runtime on the polynomial fixture
// cameras; Jet derivatives against central finite differences; the
// optimiser's parameter layout round trip.
#include <cmath>
#include <cstdio>
#include <type_traits>
#include <vector>

#include "core/model_math.hpp"
#include "support/fixtures.h"
#include "support/reference.h"

// CMocka last: its fail() macro would break <ios>.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}

using namespace axcam;

namespace {

const int kPolyFixtures[] = {FIXTURE_OCAMCALIB, FIXTURE_CENTRAL6, FIXTURE_NONCENTRAL185};
const double kDepths[] = {0.3, 1.0, 10.0, 0.0};  // 0: the direction (at infinity)

void check_below(const char* what, double value, double limit)
{
    if (!(value <= limit)) fail_msg("%s = %.3g exceeds %.3g", what, value, limit);
}

struct Worst {
    double ref_px = 0, runtime_px = 0, direction = 0, origin = 0;
    int points = 0;
};

// Every check for one pixel: the ray against the reference, then points on
// the reference ray projected by the model, the reference and the runtime.
void check_pixel(const Intrinsics<double>& m, const ref_model& ref, const axc_model& rt,
                 const double uv[2], Worst& w)
{
    double ro[3], rd[3], o[3], d[3];
    if (ref_unproject(&ref, uv, ro, rd) != 0) return;
    if (!unproject(m, uv, o, d)) fail_msg("unproject failed at (%g, %g)", uv[0], uv[1]);
    for (int i = 0; i < 3; ++i) w.direction = std::fmax(w.direction, std::fabs(d[i] - rd[i]));
    w.origin = std::fmax(w.origin, std::fabs(o[2] - ro[2]));
    for (double depth : kDepths) {
        const bool dir = depth == 0.0;
        const double s = dir ? 1.0 : depth;
        double P[3], mine[2], theirs[2];
        for (int i = 0; i < 3; ++i) P[i] = (dir ? 0.0 : ro[i]) + s * rd[i];
        const bool ok = dir ? project_direction(m, P, mine) : project_point(m, P, mine);
        if (!ok) fail_msg("projection failed at (%g, %g), depth %g", uv[0], uv[1], depth);
        if (ref_project(&ref, P, dir, theirs) != 0) fail_msg("reference failed");
        w.ref_px = std::fmax(w.ref_px, std::hypot(mine[0] - theirs[0], mine[1] - theirs[1]));
        // The runtime sees P rounded to float: project that same point.
        float Pf[3] = {(float)P[0], (float)P[1], (float)P[2]}, pix[2];
        const double Pr[3] = {Pf[0], Pf[1], Pf[2]};
        const int rc = dir ? axc_project_direction(&rt, Pf, pix, nullptr) : axc_project(&rt, Pf, pix, nullptr);
        if (rc != AXC_OK) fail_msg("axc_project: %s", axc_strerror(rc));
        if (dir) project_direction(m, Pr, mine);
        else project_point(m, Pr, mine);
        w.runtime_px = std::fmax(w.runtime_px, std::hypot(mine[0] - pix[0], mine[1] - pix[1]));
        ++w.points;
    }
}

void test_agrees_with_reference_and_runtime(void**)
{
    for (int which : kPolyFixtures) {
        axc_params p;
        fixture_params(which, &p);
        const Intrinsics<double> m = intrinsics_from_params(p);
        ref_model ref;
        ref_init(&ref, &p);
        axc_model rt;
        assert_int_equal(axc_model_init(&rt, &p), AXC_OK);
        check_below("valid radius vs reference (px)", std::fabs(m.rho_valid - ref.rho_valid), 1e-6);
        // Pixels of the ideal-plane disc of 0.97 rho_valid, on a 12 px grid.
        const double r = 0.97 * m.rho_valid;
        Worst w;
        for (double y = -r; y <= r; y += 12.0)
            for (double x = -r; x <= r; x += 12.0) {
                if (x * x + y * y > r * r) continue;
                const double xy[2] = {x, y};
                double uv[2];
                ideal_to_pixel(m, xy, uv);
                check_pixel(m, ref, rt, uv, w);
            }
        std::printf("  %-14s %6d points: vs reference %.2e px, vs runtime %.2e px, "
                    "direction %.1e, origin %.1e m\n",
                    fixture_name(which), w.points, w.ref_px, w.runtime_px, w.direction, w.origin);
        assert_true(w.points > 1000);
        check_below("model vs reference (px)", w.ref_px, 1e-9);
        check_below("model vs float runtime (px)", w.runtime_px, 2e-3);
        check_below("direction vs reference", w.direction, 1e-12);
        check_below("origin vs reference (m)", w.origin, 1e-15);
    }
}

void test_sensor_round_trip(void**)
{
    axc_params p;
    fixture_params(FIXTURE_NONCENTRAL185, &p);
    const Intrinsics<double> m = intrinsics_from_params(p);
    double worst = 0;
    for (double u = 0; u < 2448; u += 97)
        for (double v = 0; v < 2048; v += 89) {
            const double uv[2] = {u, v};
            double xy[2], back[2];
            assert_true(pixel_to_ideal(m, uv, xy));
            ideal_to_pixel(m, xy, back);
            worst = std::fmax(worst, std::hypot(back[0] - u, back[1] - v));
        }
    check_below("pixel -> ideal -> pixel (px)", worst, 1e-10);
}

IntrinsicLayout layout_for(const axc_params& p)
{
    IntrinsicLayout L;
    L.sensor_kind = p.sensor_kind;
    L.rho_ref = p.rho_ref;
    L.distortion_powers.clear();
    L.shift_powers.clear();
    for (int k = 0; k <= AXC_POLY_MAX_DEGREE; ++k) {
        if ((p.distortion.power_mask >> k) & 1u) L.distortion_powers.push_back(k);
        if (p.viewpoint_shift.kind == AXC_RADIAL_POLY && ((p.viewpoint_shift.power_mask >> k) & 1u))
            L.shift_powers.push_back(k);
    }
    return L;
}

void test_layout_round_trip(void**)
{
    for (int which : {FIXTURE_CENTRAL6, FIXTURE_NONCENTRAL185}) {
        axc_params p;
        fixture_params(which, &p);
        IntrinsicLayout L = layout_for(p);
        const std::vector<double> x = L.pack(p);
        assert_int_equal((int)x.size(), L.size());
        assert_int_equal((int)L.names().size(), L.size());
        const axc_params q = L.to_params(x.data(), p.image_width, p.image_height, p.rho_max);
        for (int i = 0; i < 2; ++i) check_below("centre", std::fabs(q.centre[i] - p.centre[i]), 0);
        for (int i = 0; i < 4; ++i) check_below("stretch", std::fabs(q.stretch[i] - p.stretch[i]), 1e-15);
        for (int i = 0; i < 2; ++i)
            check_below("projective", std::fabs(q.projective[i] - p.projective[i]), 1e-20);
        for (int k = 0; k <= AXC_POLY_MAX_DEGREE; ++k) {
            check_below("f_k", std::fabs(q.distortion.value[k] - p.distortion.value[k]), 0);
            check_below("g_k", std::fabs(q.viewpoint_shift.value[k] - p.viewpoint_shift.value[k]), 0);
        }
        assert_int_equal(q.distortion.power_mask, p.distortion.power_mask);
        axc_model rt;
        assert_int_equal(axc_model_init(&rt, &q), AXC_OK);

        // Another normalisation radius: the same camera.
        L.rho_ref = 0.8 * p.rho_ref;
        const std::vector<double> x2 = L.pack(p);
        const Intrinsics<double> a = intrinsics_from_params(p);
        const Intrinsics<double> b = L.unpack(x2.data(), a.rho_valid);
        double worst = 0;
        for (double z = 0.05; z <= 1.0; z += 0.05) {
            const double P[3] = {0.7, -0.4, z};
            double ua[2], ub[2];
            assert_true(project_point(a, P, ua));
            assert_true(project_point(b, P, ub));
            worst = std::fmax(worst, std::hypot(ua[0] - ub[0], ua[1] - ub[1]));
        }
        check_below("rescaled rho_ref (px)", worst, 1e-9);
    }
    // A stretch with a3 != 0 is not of the layout's family.
    axc_params p;
    fixture_params(FIXTURE_OCAMCALIB, &p);
    IntrinsicLayout L = layout_for(p);
    bool threw = false;
    try {
        L.pack(p);
    } catch (const std::invalid_argument&) {
        threw = true;
    }
    assert_true(threw);
}

// Jet derivatives of (u, v) with respect to every intrinsic parameter and
// the point, against central differences with steps that move the pixel by
// about 1e-4 px (unproject: the direction by 1e-4).
constexpr int kMaxParams = 17;
using Jet = ceres::Jet<double, kMaxParams>;

template <typename F>
double worst_derivative_error(int n, std::vector<double> x, F eval)
{
    std::vector<Jet> xj(n);
    for (int i = 0; i < n; ++i) xj[i] = Jet(x[i], i);
    Jet out[3];
    assert_true(eval(xj.data(), out));
    double worst = 0;
    for (int i = 0; i < n; ++i) {
        double scale = 0;
        for (int r = 0; r < 2; ++r) scale = std::fmax(scale, std::fabs(out[r].v[i]));
        // A parameter whose 0.1% change moves the pixel by < 1e-6 px is skipped.
        if (scale * std::fmax(std::fabs(x[i]), 1.0) * 1e-3 < 1e-6) continue;
        const double h = 1e-4 / scale;
        std::vector<double> xp = x, xm = x;
        xp[i] += h;
        xm[i] -= h;
        double up[3], um[3];
        if (!eval(xp.data(), up)) fail_msg("parameter %d of %d, step %g, scale %g", i, n, h, scale);
        assert_true(eval(xm.data(), um));
        for (int r = 0; r < 2; ++r) {
            const double fd = (up[r] - um[r]) / (2 * h);
            worst = std::fmax(worst, std::fabs(fd - out[r].v[i]) / scale);
        }
    }
    return worst;
}

void test_jet_derivatives(void**)
{
    for (int which : {FIXTURE_CENTRAL6, FIXTURE_NONCENTRAL185}) {
        axc_params p;
        fixture_params(which, &p);
        const IntrinsicLayout L = layout_for(p);
        const int n = L.size();
        const double rho_valid = intrinsics_from_params(p).rho_valid;
        assert_true(n + 3 <= kMaxParams);
        double worst_project = 0, worst_unproject = 0;
        const double points[][3] = {{0.1, 0.05, 0.8}, {0.5, -0.3, 0.2}, {-0.4, 0.2, 0.03},
                                    {0.01, -0.02, 0.4}, {-2.0, -1.0, 3.0}};
        for (const auto& P : points) {
            std::vector<double> x = L.pack(p);
            x.insert(x.end(), P, P + 3);
            worst_project = std::fmax(worst_project, worst_derivative_error(n + 3, x, [&](auto* v, auto* uv) {
                return project_point(L.unpack(v, rho_valid), v + n, uv);
            }));
        }
        const double pixels[][2] = {{1300, 900}, {600, 1500}, {1900, 600}};
        for (const auto& pix : pixels) {
            std::vector<double> x = L.pack(p);
            x.insert(x.end(), pix, pix + 2);
            // Outputs: the direction's x, y (components 0, 1 of the ray).
            worst_unproject = std::fmax(worst_unproject, worst_derivative_error(n + 2, x, [&](auto* v, auto* out) {
                using T = std::remove_pointer_t<decltype(v)>;
                T o[3];
                return unproject(L.unpack(v, rho_valid), v + n, o, out);
            }));
        }
        std::printf("  %-14s relative derivative error: project %.1e, unproject %.1e\n",
                    fixture_name(which), worst_project, worst_unproject);
        check_below("project: Jet vs finite differences", worst_project, 1e-5);
        check_below("unproject: Jet vs finite differences", worst_unproject, 1e-5);
    }
}

}  // namespace

int main()
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_agrees_with_reference_and_runtime),
        cmocka_unit_test(test_sensor_round_trip),
        cmocka_unit_test(test_layout_round_trip),
        cmocka_unit_test(test_jet_derivatives),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
