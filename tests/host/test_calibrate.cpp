// calibrate() on synthetic observations of a known camera of the fitted
// family (FIXTURE_NONCENTRAL185: 6-term even f, 2-term g, homography),
// projected with the double model: recovery of the intrinsics from the linear
// initialisation alone, with and without noise, with both costs; degenerate
// and unusable input.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "calib/calibrate.hpp"
#include "calib/linear_init.hpp"
#include "core/model_math.hpp"
#include "support/fixtures.h"
#include "calib/uncertainty.hpp"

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

const double kPi = 3.14159265358979323846;

void check_below(const char* what, double value, double limit)
{
    if (!(value <= limit)) fail_msg("%s = %.4g exceeds %.4g", what, value, limit);
}

// A 14 x 10 corner chart with 0.04 m squares, at 0.3 - 0.5 m (half the views:
// the close range is what makes the viewpoint shift observable) and 0.5 - 1 m,
// tilted up to 60 degrees; every other view aimed at 70 - 95 degrees so the
// chart leaves the field of view (partial). Corners are projected with the
// true model and get Gaussian noise of noise_px on u and on v.
Observations synthesize(const axc_params& truth, int views, double noise_px, unsigned seed,
                        std::vector<Pose>* poses = nullptr)
{
    const Intrinsics<double> m = intrinsics_from_params(truth);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    std::normal_distribution<double> noise(0.0, noise_px > 0 ? noise_px : 1.0);
    Observations obs;
    obs.image_width = (int)truth.image_width;
    obs.image_height = (int)truth.image_height;
    const double cx = 0.26, cy = 0.18;  // chart centre
    while ((int)obs.views.size() < views) {
        const bool partial = obs.views.size() % 2 == 1;
        const bool near = obs.views.size() % 4 < 2;
        const double distance = near ? 0.3 + 0.2 * uniform(rng) : 0.5 + 0.5 * uniform(rng);
        const double theta = (partial ? 70.0 + 25.0 * uniform(rng) : 55.0 * uniform(rng)) * kPi / 180.0;
        const double phi = 2 * kPi * uniform(rng);
        const double C[3] = {distance * std::sin(theta) * std::cos(phi),
                             distance * std::sin(theta) * std::sin(phi), distance * std::cos(theta)};
        // Chart normal (its +z axis): away from the camera, tilted up to 60 degrees.
        const double tilt = 60.0 * kPi / 180.0 * uniform(rng), tilt_dir = 2 * kPi * uniform(rng);
        double e3[3];
        for (int i = 0; i < 3; ++i) e3[i] = C[i] / distance;
        double a[3] = {-e3[1], e3[0], 0.0};  // any perpendicular
        double an = std::hypot(a[0], a[1]);
        if (an < 1e-9) a[0] = 1, a[1] = 0, an = 1;
        for (double& v : a) v /= an;
        double b[3] = {e3[1] * a[2] - e3[2] * a[1], e3[2] * a[0] - e3[0] * a[2], e3[0] * a[1] - e3[1] * a[0]};
        for (int i = 0; i < 3; ++i)
            e3[i] = std::cos(tilt) * e3[i] + std::sin(tilt) * (std::cos(tilt_dir) * a[i] + std::sin(tilt_dir) * b[i]);
        // In-plane axes: a random roll about e3.
        double p[3] = {-e3[1], e3[0], 0.0};
        double pn = std::hypot(p[0], p[1]);
        if (pn < 1e-9) p[0] = 1, p[1] = 0, pn = 1;
        for (double& v : p) v /= pn;
        double q[3] = {e3[1] * p[2] - e3[2] * p[1], e3[2] * p[0] - e3[0] * p[2], e3[0] * p[1] - e3[1] * p[0]};
        const double roll = 2 * kPi * uniform(rng);
        double e1[3], e2[3];
        for (int i = 0; i < 3; ++i) {
            e1[i] = std::cos(roll) * p[i] + std::sin(roll) * q[i];
            e2[i] = -std::sin(roll) * p[i] + std::cos(roll) * q[i];
        }
        View v;
        v.name = "synthetic" + std::to_string(obs.views.size());
        for (int i = 0; i < 14; ++i)
            for (int k = 0; k < 10; ++k) {
                const double X = 0.04 * i, Y = 0.04 * k;
                double P[3], uv[2], xy[2];
                for (int r = 0; r < 3; ++r) P[r] = C[r] + e1[r] * (X - cx) + e2[r] * (Y - cy);
                if (!project_point(m, P, uv)) continue;
                if (!pixel_to_ideal(m, uv, xy) || std::hypot(xy[0], xy[1]) > 0.98 * m.rho_valid) continue;
                if (noise_px > 0) uv[0] += noise(rng), uv[1] += noise(rng);
                if (uv[0] < 0 || uv[1] < 0 || uv[0] > obs.image_width - 1 || uv[1] > obs.image_height - 1) continue;
                v.corners.push_back({X, Y, uv[0], uv[1]});
            }
        if (v.corners.size() < 15) continue;
        obs.views.push_back(v);
        if (poses) {  // chart -> camera: P = [e1 e2 e3] X + C - e1 cx - e2 cy
            Pose pose;
            for (int r = 0; r < 3; ++r) {
                pose.R[3 * r + 0] = e1[r];
                pose.R[3 * r + 1] = e2[r];
                pose.R[3 * r + 2] = e3[r];
                pose.t[r] = C[r] - e1[r] * cx - e2[r] * cy;
            }
            poses->push_back(pose);
        }
    }
    return obs;
}

struct Recovery {
    double centre_px, worst_px, rms_px;
};

// Held-out points: pixels of the true model on a grid within 0.95 of the
// largest observed radius, back-projected to 0.3, 1 and 3 m and infinity,
// projected through the fitted model.
Recovery compare(const axc_params& truth, const CalibrationResult& fit, const Observations& obs)
{
    const Intrinsics<double> t = intrinsics_from_params(truth), f = intrinsics_from_params(fit.params);
    double rho_data = 0;
    for (const View& v : obs.views)
        for (const Corner& c : v.corners) {
            const double uv[2] = {c.u, c.v};
            double xy[2];
            if (pixel_to_ideal(t, uv, xy)) rho_data = std::fmax(rho_data, std::hypot(xy[0], xy[1]));
        }
    Recovery r{std::hypot(fit.params.centre[0] - truth.centre[0], fit.params.centre[1] - truth.centre[1]), 0, 0};
    double sum = 0;
    int count = 0;
    const double limit = 0.95 * rho_data;
    for (double y = -limit; y <= limit; y += 40)
        for (double x = -limit; x <= limit; x += 40) {
            if (x * x + y * y > limit * limit) continue;
            const double xy[2] = {x, y};
            double uv[2], o[3], d[3];
            ideal_to_pixel(t, xy, uv);
            if (!unproject(t, uv, o, d)) continue;
            for (double depth : {0.3, 1.0, 3.0, 0.0}) {
                double P[3], got[2];
                for (int i = 0; i < 3; ++i) P[i] = depth > 0 ? o[i] + depth * d[i] : d[i];
                const bool ok = depth > 0 ? project_point(f, P, got) : project_direction(f, P, got);
                if (!ok) fail_msg("fitted model cannot project a held-out point at rho = %g", std::hypot(x, y));
                const double e = std::hypot(got[0] - uv[0], got[1] - uv[1]);
                r.worst_px = std::fmax(r.worst_px, e);
                sum += e * e;
                ++count;
            }
        }
    r.rms_px = std::sqrt(sum / count);
    return r;
}

void report(const char* what, const CalibrationResult& fit, const Recovery& r, size_t corners)
{
    std::printf("  %s: %zu corners, rms %.3g px, %d iterations, %.2f s; principal point off by %.3g px, "
                "held-out points: worst %.3g px, rms %.3g px\n",
                what, corners, fit.rms_px, fit.iterations, fit.seconds, r.centre_px, r.worst_px, r.rms_px);
    for (size_t i = 0; i < fit.parameter_names.size(); ++i)
        std::printf("    %-3s %14.8g +- %.2g\n", fit.parameter_names[i].c_str(), fit.parameter_values[i],
                    fit.parameter_stddev[i]);
    for (const std::string& w : fit.warnings) std::printf("    warning: %s\n", w.c_str());
}

size_t corner_count(const Observations& obs)
{
    size_t n = 0;
    for (const View& v : obs.views) n += v.corners.size();
    return n;
}

axc_params truth()
{
    axc_params p;
    fixture_params(FIXTURE_NONCENTRAL185, &p);
    return p;
}

void test_exact_data_and_a_degenerate_view(void**)
{
    const axc_params p = truth();
    Observations obs = synthesize(p, 20, 0.0, 1);
    // A view of one chart row only: all corners on a line.
    View line;
    line.name = "one-row";
    for (const Corner& c : obs.views[0].corners)
        if (c.Y == obs.views[0].corners[0].Y) line.corners.push_back(c);
    assert_true(line.corners.size() >= 6);
    obs.views.insert(obs.views.begin() + 3, line);

    const CalibrationResult fit = calibrate(obs, CalibrationOptions());
    const Recovery r = compare(p, fit, obs);
    report("noise 0", fit, r, corner_count(obs));
    assert_false(fit.view_used[3]);
    bool warned = false;
    for (const std::string& w : fit.warnings) warned = warned || w.find("one-row") != std::string::npos;
    assert_true(warned);
    for (size_t j = 0; j < obs.views.size(); ++j)
        if (j != 3) assert_true(fit.view_used[j]);
    axc_model m;
    assert_int_equal(axc_model_init(&m, &fit.params), AXC_OK);
    check_below("rms (px)", fit.rms_px, 1e-3);
    check_below("principal point error (px)", r.centre_px, 0.1);
    check_below("held-out worst error (px)", r.worst_px, 0.05);
    for (double s : fit.parameter_stddev) assert_true(std::isfinite(s));
}

// Over seeds 1-20 of this set-up the principal point is off by 0.20 px
// (median; max 0.59) and the held-out rms is 0.24 px (median; max 0.52), in
// line with the reported stddev of c1, c2 (about 0.2 px each).
void test_noisy_data(void**)
{
    const axc_params p = truth();
    const Observations obs = synthesize(p, 20, 0.3, 2);
    const CalibrationResult fit = calibrate(obs, CalibrationOptions());
    const Recovery r = compare(p, fit, obs);
    report("noise 0.3 px", fit, r, corner_count(obs));
    // 0.3 px on u and on v: an rms pixel error of 0.3 sqrt(2) = 0.42 px.
    check_below("rms (px)", fit.rms_px, 0.45);
    check_below("0.38 - rms (px)", 0.38 - fit.rms_px, 0.0);
    check_below("principal point error (px)", r.centre_px, 0.3);
    check_below("principal point error / its 3 sigma", r.centre_px / (3 * std::hypot(fit.parameter_stddev[0], fit.parameter_stddev[1])), 1.0);
    check_below("held-out rms error (px)", r.rms_px, 0.3);
}

// Projection uncertainty (uncertainty.hpp) of the noisy fit: the Jacobian
// against central differences of project_point; the axis direction projects
// to the centre, so its sigma is exactly hypot(stddev c1, stddev c2); the grid
// summary; and what cannot be computed is NaN or empty, not a crash. The
// agreement with the true error is tested in test_end_to_end.
void test_projection_uncertainty(void**)
{
    const axc_params p = truth();
    const Observations obs = synthesize(p, 20, 0.3, 2);
    const CalibrationResult fit = calibrate(obs, CalibrationOptions());
    const std::vector<double>& x = fit.parameter_values;
    const size_t n = x.size();
    assert_int_equal(fit.parameter_covariance.size(), n * n);
    const double rho_valid = intrinsics_from_params(fit.params).rho_valid;
    const double points[][3] = {{0.1, -0.05, 0.3}, {0.28, 0.05, 0.02}, {-0.6, 0.3, 0.08}};
    for (const auto& P : points) {
        for (bool direction : {false, true}) {
            std::vector<double> J;
            assert_true(projection_jacobian(fit.layout, x, rho_valid, P, direction, J));
            assert_int_equal(J.size(), 2 * n);
            for (size_t k = 0; k < n; ++k) {
                const double h = 1e-4 * std::fmax(std::fabs(x[k]), 1e-6);
                std::vector<double> xp = x, xm = x;
                xp[k] += h;
                xm[k] -= h;
                double a[2], b[2];
                assert_true(project_point(fit.layout.unpack(xp.data(), rho_valid), P, a, !direction));
                assert_true(project_point(fit.layout.unpack(xm.data(), rho_valid), P, b, !direction));
                for (int c = 0; c < 2; ++c) {
                    const double numeric = (a[c] - b[c]) / (2 * h), exact = J[c * n + k];
                    if (!(std::fabs(numeric - exact) <= 1e-5 * std::fmax(1.0, std::fabs(exact))))
                        fail_msg("d pixel %d / d %s: %.9g vs %.9g", c, fit.parameter_names[k].c_str(), exact, numeric);
                }
            }
        }
    }
    const double axis[3] = {0, 0, 1};
    const double sigma = projection_sigma(fit.layout, x, rho_valid, fit.parameter_covariance, axis, true);
    assert_true(std::fabs(sigma - std::hypot(fit.parameter_stddev[0], fit.parameter_stddev[1])) < 1e-9 * sigma);

    assert_int_equal(fit.projection_uncertainty.size(), 3);
    const char* depths[] = {"0.3", "1", "inf"};
    for (int d = 0; d < 3; ++d) {
        const DepthUncertainty& u = fit.projection_uncertainty[d];
        std::printf("  projection uncertainty at %s: rms %.3f px, max %.3f px, %d points\n", depths[d], u.rms_px,
                    u.max_px, u.points);
        assert_string_equal(u.depth.c_str(), depths[d]);
        assert_true(u.points > 500);
        assert_true(u.rms_px > 0.01 && u.rms_px < 1 && u.max_px >= u.rms_px);
    }
    assert_true(format_uncertainty(fit.projection_uncertainty).find("infinity") != std::string::npos);

    const double behind[3] = {0, 0, -1};  // 180 deg off the axis of a 185 deg lens
    assert_true(std::isnan(projection_sigma(fit.layout, x, rho_valid, fit.parameter_covariance, behind, true)));
    const double nan_point[3] = {NAN, 0, 1};
    assert_true(std::isnan(projection_sigma(fit.layout, x, rho_valid, fit.parameter_covariance, nan_point)));
    const std::vector<double> wrong(n * n - 1, 0.0);
    assert_true(std::isnan(projection_sigma(fit.layout, x, rho_valid, wrong, axis, true)));
    assert_true(projection_uncertainty(fit.layout, x, rho_valid, {}, 2448, 2048, 900).empty());
    std::vector<double> J;
    assert_false(projection_jacobian(fit.layout, std::vector<double>(30, 1.0), rho_valid, axis, true, J));
}

// The linear initialisation on exact data. Exact (to rounding) when the
// sensor is what the initialisation assumes, a translation to the image
// centre; with the fixture's sensor (centre 5.8 px off, stretch, tilt) every
// pose within 3 degrees and 2 cm, f(0) within 1%.
void check_linear_init(const axc_params& p, double max_deg, double max_m, double max_f0)
{
    std::vector<Pose> poses;
    const Observations obs = synthesize(p, 20, 0.0, 1, &poses);
    const LinearInit init = linear_init(obs, {0, 2, 4, 6, 8, 10}, {2, 4});
    double worst_angle = 0, worst_t = 0;
    for (size_t j = 0; j < obs.views.size(); ++j) {
        assert_true(init.view_used[j]);
        const Pose &a = init.poses[j], &b = poses[j];
        // Angle of M = a^T b: atan2(|axial vector of M - M^T| / 2, (trace M - 1) / 2).
        double M[9] = {0};
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c)
                for (int k = 0; k < 3; ++k) M[3 * r + c] += a.R[3 * k + r] * b.R[3 * k + c];
        const double s = 0.5 * std::hypot(M[7] - M[5], M[2] - M[6], M[3] - M[1]);
        worst_angle = std::fmax(worst_angle, std::atan2(s, 0.5 * (M[0] + M[4] + M[8] - 1)) * 180 / kPi);
        worst_t = std::fmax(worst_t, std::hypot(a.t[0] - b.t[0], a.t[1] - b.t[1], a.t[2] - b.t[2]));
    }
    const double f0_error = std::fabs(init.distortion[0] / p.distortion.value[0] - 1);
    std::printf("  linear init: f0 off by %.2g (relative), worst rotation %.3g deg, translation %.3g m\n", f0_error,
                worst_angle, worst_t);
    check_below("f0 relative error", f0_error, max_f0);
    check_below("rotation error (deg)", worst_angle, max_deg);
    check_below("translation error (m)", worst_t, max_m);
}

void test_linear_init(void**)
{
    axc_params p = truth();
    check_linear_init(p, 3.0, 0.02, 0.01);
    p.centre[0] = 0.5 * (p.image_width - 1);
    p.centre[1] = 0.5 * (p.image_height - 1);
    p.stretch[0] = 1.0;
    p.stretch[1] = 0.0;
    p.projective[0] = p.projective[1] = 0.0;
    p.sensor_kind = AXC_SENSOR_AFFINE;
    check_linear_init(p, 1e-9, 1e-9, 1e-9);
}

void test_spatial_cost(void**)
{
    const axc_params p = truth();
    const Observations obs = synthesize(p, 20, 0.0, 3);
    CalibrationOptions o;
    o.cost = CostKind::spatial;
    const CalibrationResult fit = calibrate(obs, o);
    const Recovery r = compare(p, fit, obs);
    report("spatial cost, noise 0", fit, r, corner_count(obs));
    check_below("rms (px)", fit.rms_px, 1e-3);
    check_below("principal point error (px)", r.centre_px, 0.1);
    check_below("held-out worst error (px)", r.worst_px, 0.05);
}

// Gross outliers (5 - 35 px) on exact data: outlier rejection finds exactly
// them and the fit is exact again. The other models run on the same data and
// give valid parameter files (they cannot fit this lens exactly).
void test_outliers_and_other_models(void**)
{
    const axc_params p = truth();
    Observations obs = synthesize(p, 20, 0.0, 1);
    std::mt19937 rng(5);
    for (int i = 0; i < 40; ++i) {
        View& v = obs.views[rng() % obs.views.size()];
        Corner& c = v.corners[rng() % v.corners.size()];
        c.u += 5 + (double)(rng() % 30);
        c.v -= 3 + (double)(rng() % 20);
    }
    CalibrationOptions o;
    o.outlier_px = 2.0;
    const CalibrationResult fit = calibrate(obs, o);
    const Recovery r = compare(p, fit, obs);
    std::printf("  40 outliers, outlier_px 2: principal point off by %.2g px, held-out worst %.2g px, %s\n",
                r.centre_px, r.worst_px, fit.warnings.back().c_str());
    check_below("principal point error (px)", r.centre_px, 0.01);
    check_below("held-out worst error (px)", r.worst_px, 0.01);
    assert_true(fit.warnings.back().find("40 corners") == 0);

    for (const ModelKind model : {ModelKind::ocam, ModelKind::central}) {
        CalibrationOptions m;
        m.model = model;
        const CalibrationResult f = calibrate(synthesize(p, 20, 0.0, 1), m);
        axc_model rt;
        assert_int_equal(axc_model_init(&rt, &f.params), AXC_OK);
        assert_int_equal(f.params.viewpoint_shift.kind, AXC_RADIAL_ZERO);
        std::printf("  model %-8s: %zu intrinsics, rms %.3f px\n", to_string(model), f.parameter_names.size(),
                    f.rms_px);
        check_below("rms (px)", f.rms_px, 2.0);
    }
}

template <typename E, typename F>
void expect_throw(const char* what, F f)
{
    try {
        f();
    } catch (const E& e) {
        std::printf("  %s: %s\n", what, e.what());
        return;
    }
    fail_msg("%s: no exception", what);
}

void test_unusable_input(void**)
{
    const axc_params p = truth();
    const Observations good = synthesize(p, 4, 0.0, 4);
    const CalibrationOptions o;
    Observations two = good;
    two.views.resize(2);
    expect_throw<std::runtime_error>("two views", [&] { calibrate(two, o); });
    Observations nan = good;
    nan.views[1].corners[5].u = std::nan("");
    expect_throw<std::runtime_error>("NaN", [&] { calibrate(nan, o); });
    Observations few = good;
    for (View& v : few.views) v.corners.resize(1);
    expect_throw<std::runtime_error>("4 corners", [&] { calibrate(few, o); });
    Observations line = good;
    for (View& v : line.views)
        for (Corner& c : v.corners) c.Y = 0.1;
    expect_throw<std::runtime_error>("collinear", [&] { calibrate(line, o); });
    Observations bad_views = good;
    for (size_t j = 1; j < bad_views.views.size(); ++j) bad_views.views[j].corners.resize(5);
    expect_throw<std::runtime_error>("one usable view", [&] { calibrate(bad_views, o); });
    CalibrationOptions wrong;
    wrong.model = static_cast<ModelKind>(7);  // no such model
    expect_throw<std::invalid_argument>("bad model", [&] { calibrate(good, wrong); });
}

}  // namespace

int main()
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_exact_data_and_a_degenerate_view),
        cmocka_unit_test(test_linear_init),
        cmocka_unit_test(test_noisy_data),
        cmocka_unit_test(test_projection_uncertainty),
        cmocka_unit_test(test_spatial_cost),
        cmocka_unit_test(test_outliers_and_other_models),
        cmocka_unit_test(test_unusable_input),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
