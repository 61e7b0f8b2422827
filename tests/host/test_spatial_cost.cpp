// The spatial cost (25) of calib/chart_costs.hpp: its closed-form
// derivatives against automatic ones, its per-corner weight as the
// first-order pixel error, its accuracy against the truth next to the
// reprojection cost (24) on `axcam synth` sessions, its uncertainty, and
// calibrate()'s spatial first stage against (24) alone.
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "calib/calibrate.hpp"
#include "calib/chart_costs.hpp"
#include "report/eval.hpp"
#include "sim/synth.hpp"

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

void check_below(const char* what, double value, double limit)
{
    std::printf("  %s = %.4g (limit %.4g)\n", what, value, limit);
    if (!(value <= limit)) fail_msg("%s = %.4g exceeds %.4g", what, value, limit);
}

SynthResult session(uint64_t seed)
{
    SynthOptions so;
    so.seed = seed;
    return synthesize(so);
}

// A fit's intrinsics block, solver state and poses as the costs read them.
struct FitState {
    IntrinsicLayout layout;
    int block = 0;
    std::vector<double> x;
    SolverState state;
    std::vector<std::array<double, 6>> pose;

    explicit FitState(const CalibrationResult& r) : layout(r.layout)
    {
        block = block_size_for(layout.size());
        x.assign(block, 0.0);
        std::copy(r.parameter_values.begin(), r.parameter_values.end(), x.begin());
        state.layout = &layout;
        state.intrinsics = x.data();
        state.rho_limit = 2 * layout.rho_ref;
        state.update();
        pose.resize(r.poses.size());
        for (size_t j = 0; j < r.poses.size(); ++j) {
            ceres::RotationMatrixToAngleAxis(ceres::RowMajorAdapter3x3((const double*)r.poses[j].R.data()),
                                             pose[j].data());
            std::copy(r.poses[j].t.begin(), r.poses[j].t.end(), pose[j].begin() + 3);
        }
    }
};

// (25) by automatic differentiation through the unit ray (spatial_residual,
// as the rig's cost computes it), unweighted: the reference.
struct JetSpatial {
    const SolverState* state;
    Corner corner;

    template <typename T>
    bool operator()(const T* intrinsics, const T* pose, T* residual) const
    {
        auto to_chart = [pose](const T* origin, const T* direction, T* q, T* e) {
            const T inverse[3] = {-pose[0], -pose[1], -pose[2]};
            const T shifted[3] = {origin[0] - pose[3], origin[1] - pose[4], origin[2] - pose[5]};
            ceres::AngleAxisRotatePoint(inverse, shifted, q);
            ceres::AngleAxisRotatePoint(inverse, direction, e);
        };
        return spatial_residual(state, corner, 1.0, intrinsics, to_chart, residual);
    }
};

// Largest |closed form - automatic| of corner c at pose over the values and
// both Jacobians, relative to each entry's scale; -1 if neither evaluates.
double jacobian_difference(const FitState& f, const Corner& c, const double* pose)
{
    const double identity[4] = {1, 0, 0, 1};
    SpatialCost closed(&f.state, c, identity, f.block);
    std::unique_ptr<ceres::CostFunction> jet(make_cost<6>(f.block, JetSpatial{&f.state, c}));
    const double* p[2] = {f.x.data(), pose};
    std::vector<double> a0(2 * f.block), a1(12), b0(2 * f.block), b1(12);
    double ra[2], rb[2];
    double* ja[2] = {a0.data(), a1.data()};
    double* jb[2] = {b0.data(), b1.data()};
    const bool ok_a = closed.Evaluate(p, ra, ja), ok_b = jet->Evaluate(p, rb, jb);
    assert_int_equal(ok_a, ok_b);
    if (!ok_a) return -1;
    double worst = 0;
    for (int k = 0; k < 2; ++k) worst = std::max(worst, std::fabs(ra[k] - rb[k]) / 1e-3);  // m, vs 1 mm
    for (int pass = 0; pass < 2; ++pass) {
        const std::vector<double>& A = pass ? a1 : a0;
        const std::vector<double>& B = pass ? b1 : b0;
        const int cols = pass ? 6 : f.block;
        for (int col = 0; col < cols; ++col) {
            const double scale = std::max({std::fabs(B[col]), std::fabs(B[cols + col]), 1e-12});
            for (int k = 0; k < 2; ++k) worst = std::max(worst, std::fabs(A[k * cols + col] - B[k * cols + col]) / scale);
        }
    }
    return worst;
}

// jacobian_difference over every corner of the used views, and over a chart
// facing the camera at rotations of 0, 1e-5 and 1e-3 rad (the small-angle
// series of the rotation's derivative).
double largest_jacobian_difference(const SynthResult& s, const CalibrationOptions& o)
{
    const CalibrationResult r = calibrate(s.observations, o);
    FitState f(r);
    double worst = 0;
    size_t compared = 0;
    for (size_t j = 0; j < s.observations.views.size(); ++j) {
        if (!r.view_used[j]) continue;
        for (const Corner& c : s.observations.views[j].corners) {
            const double d = jacobian_difference(f, c, f.pose[j].data());
            if (d >= 0) ++compared;
            worst = std::max(worst, d);
        }
    }
    assert_true(compared > 1000);
    const Intrinsics<double> m = f.layout.unpack(f.x.data(), f.state.rho_valid);
    for (double angle : {0.0, 1e-5, 1e-3}) {
        const double pose[6] = {angle, -2 * angle, 0.5 * angle, -0.1, -0.05, 0.4};
        Corner c;
        c.X = 0.12, c.Y = 0.08;
        double P[3], uv[2];
        chart_to_camera(pose, c.X, c.Y, P);
        assert_true(project_point(m, P, uv));
        c.u = uv[0] + 0.4, c.v = uv[1] - 0.3;
        const double d = jacobian_difference(f, c, pose);
        assert_true(d >= 0);
        worst = std::max(worst, d);
    }
    return worst;
}

// The closed-form ray and its chained derivatives are those of the automatic
// ones through the unit ray, for the homography, the affine sensor with no
// shift, and Scaramuzza's polynomial (odd powers).
void test_closed_form_derivatives(void**)
{
    const SynthResult s = session(1);
    CalibrationOptions o;
    check_below("noncentral 6+2 homography: largest relative difference", largest_jacobian_difference(s, o), 1e-7);
    o.model = ModelKind::central;
    o.sensor = SensorKind::affine;
    check_below("central 6 affine: largest relative difference", largest_jacobian_difference(s, o), 1e-7);
    o = CalibrationOptions();
    o.model = ModelKind::ocam;
    check_below("ocam: largest relative difference", largest_jacobian_difference(s, o), 1e-7);
}

// With its weight, the spatial residual of a corner moved off its projection
// by delta is -delta to first order, as (24) gives it: over every corner of
// seed 2 (0.3 to 1 m, edge to centre), within 2 % of |delta|. The global
// px-per-metre factor it replaces is off by more than 10 % on some corners.
void test_weight_is_the_pixel_error(void**)
{
    const SynthResult s = session(2);
    const CalibrationResult r = calibrate(s.observations, CalibrationOptions());
    FitState f(r);
    const Intrinsics<double> m = f.layout.unpack(f.x.data(), f.state.rho_valid);
    const double delta[2] = {0.3, -0.2};
    const double size = std::hypot(delta[0], delta[1]);
    double worst = 0, worst_global = 0;
    std::vector<bool> used(r.view_used);
    const double centre[2] = {f.x[0], f.x[1]};
    const double global = spatial_scale(s.observations, used, centre, [&](size_t j, const Corner& c, double P[3]) {
        chart_to_camera(f.pose[j].data(), c.X, c.Y, P);
    });
    size_t n = 0;
    for (size_t j = 0; j < s.observations.views.size(); ++j) {
        if (!r.view_used[j]) continue;
        for (Corner c : s.observations.views[j].corners) {
            double P[3], uv[2];
            chart_to_camera(f.pose[j].data(), c.X, c.Y, P);
            if (!project_point(m, P, uv)) continue;
            c.u = uv[0] + delta[0];
            c.v = uv[1] + delta[1];
            double W[4], res[2] = {0, 0};
            assert_true(spatial_weight(&f.state, c, f.x.data(), f.pose[j].data(), f.block, W));
            const double* p[2] = {f.x.data(), f.pose[j].data()};
            assert_true(SpatialCost(&f.state, c, W, f.block).Evaluate(p, res, nullptr));
            worst = std::max(worst, std::hypot(res[0] + delta[0], res[1] + delta[1]) / size);
            const double scaled[4] = {global, 0, 0, global};
            assert_true(SpatialCost(&f.state, c, scaled, f.block).Evaluate(p, res, nullptr));
            worst_global = std::max(worst_global, std::fabs(std::hypot(res[0], res[1]) - size) / size);
            ++n;
        }
    }
    assert_true(n > 3000);
    check_below("weighted: largest |residual + delta| / |delta|", worst, 0.02);
    std::printf("  global factor: largest ||residual| - |delta|| / |delta| = %.3f\n", worst_global);
    assert_true(worst_global > 0.1);
}

struct Accuracy {
    double true_mean, true_max, heldout_mean, heldout_max, uncertainty_inf;
};

Accuracy accuracy(const SynthResult& s, const CalibrationOptions& o, CalibrationResult* out = nullptr)
{
    const CalibrationResult r = calibrate(s.observations, o);
    const Evaluation e = evaluate(r.params, s.truth, s.observations, r.poses, &r.view_used);
    double inf = NAN;
    for (const DepthUncertainty& d : r.projection_uncertainty)
        if (d.depth == "inf") inf = d.rms_px;
    if (out) *out = r;
    return {e.true_pose_px.mean, e.true_pose_px.max, e.heldout_refit_px.mean, e.heldout_refit_px.max, inf};
}

// Seeds 1-3 of the default session, defaults but the cost: the spatial fit's
// true errors (true corners at true poses, held-out views with re-fitted
// poses) within 5 % (max: 10 %) of the reprojection fit's, and its projection
// uncertainty within 3 %. With the global factor the spatial fit was 1.2-2.2x
// worse at the true poses (seed 2: 0.39 / 0.86 px against 0.18 / 0.49) and
// its uncertainty 1.6x larger.
void test_accuracy_against_the_truth(void**)
{
    for (uint64_t seed = 1; seed <= 3; ++seed) {
        const SynthResult s = session(seed);
        CalibrationOptions o;
        const Accuracy a = accuracy(s, o);
        o.cost = CostKind::spatial;
        const Accuracy b = accuracy(s, o);
        std::printf("seed %llu: true poses (24) %.4f / %.4f, (25) %.4f / %.4f px; held-out views (24) %.4f / %.4f, "
                    "(25) %.4f / %.4f px; uncertainty at infinity (24) %.4f, (25) %.4f px\n",
                    (unsigned long long)seed, a.true_mean, a.true_max, b.true_mean, b.true_max, a.heldout_mean,
                    a.heldout_max, b.heldout_mean, b.heldout_max, a.uncertainty_inf, b.uncertainty_inf);
        check_below("true-pose mean, (25) / (24)", b.true_mean / a.true_mean, 1.05);
        check_below("true-pose max, (25) / (24)", b.true_max / a.true_max, 1.10);
        check_below("held-out mean, (25) / (24)", b.heldout_mean / a.heldout_mean, 1.05);
        check_below("held-out max, (25) / (24)", b.heldout_max / a.heldout_max, 1.10);
        check_below("|uncertainty (25) / (24) - 1|", std::fabs(b.uncertainty_inf / a.uncertainty_inf - 1), 0.03);
    }
}

// The spatial first stage ends where (24) alone ends: every intrinsic within
// 1e-3 of its standard deviation, the RMS within 1e-6 px; for the default
// model, the affine sensor, the central model and Scaramuzza's, and with
// outlier rejection (its re-solves follow the polish).
void test_first_stage_gives_the_reprojection_result(void**)
{
    const SynthResult s = session(3);
    for (int variant = 0; variant < 5; ++variant) {
        CalibrationOptions o;
        if (variant == 1) o.sensor = SensorKind::affine;
        if (variant == 2) o.model = ModelKind::central;
        if (variant == 3) o.model = ModelKind::ocam;
        if (variant == 4) o.outlier_px = 1.0;
        const CalibrationResult a = calibrate(s.observations, o);
        o.spatial_first_stage = true;
        const CalibrationResult b = calibrate(s.observations, o);
        double worst = 0;
        assert_int_equal(a.parameter_values.size(), b.parameter_values.size());
        for (size_t i = 0; i < a.parameter_values.size(); ++i)
            worst = std::max(worst, std::fabs(a.parameter_values[i] - b.parameter_values[i]) / a.parameter_stddev[i]);
        std::printf("variant %d: (24) %d iterations, first stage %d; RMS %.6f / %.6f px\n", variant, a.iterations,
                    b.iterations, a.rms_px, b.rms_px);
        check_below("largest |difference| / sigma", worst, 1e-3);
        check_below("|RMS difference| (px)", std::fabs(a.rms_px - b.rms_px), 1e-6);
    }
}

}  // namespace

int main()
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_closed_form_derivatives),
        cmocka_unit_test(test_weight_is_the_pixel_error),
        cmocka_unit_test(test_accuracy_against_the_truth),
        cmocka_unit_test(test_first_stage_gives_the_reprojection_result),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
