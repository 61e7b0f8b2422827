// test_end_to_end.cpp — synth -> calibrate -> eval on the 185-degree lens with
// a 10 mm viewpoint shift (ground truth outside the fitted family): the
// non-central model recovers the truth; central models show their bias.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "calib/calibrate.hpp"
#include "calib/model_selection.hpp"
#include "report/eval.hpp"
#include "core/model_math.hpp"
#include "sim/synth.hpp"
#include "sim/truth_lens.hpp"
#include "calib/uncertainty.hpp"

// CMocka last: its macros (fail, ...) clash with the C++ library.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}
#include "support/host_asserts.hpp"

using namespace axcam;

namespace {

struct Fit {
    CalibrationResult result;
    Evaluation eval;
};

Fit fit(const SynthResult& s, ModelKind model, int dist, int shift, SensorKind sensor = SensorKind::homography)
{
    CalibrationOptions o;
    o.model = model;
    o.sensor = sensor;
    o.dist_params = dist;
    o.shift_params = shift;
    Fit f{calibrate(s.observations, o), {}};
    f.eval = evaluate(f.result.params, s.truth, s.observations, f.result.poses);
    std::printf("  %-10s %d+%d: rms %.3f px, principal point %.3f px, true corners %.3f / %.3f px, "
                "directions <= 85 deg %.3f / %.3f px, 0.3 m %.3f px, held-out %.3f px (true lens %.3f)\n",
                to_string(model), dist, shift, f.result.rms_px, f.eval.principal_point_px,
                f.eval.true_pose_px.mean, f.eval.true_pose_px.max, f.eval.directions_85deg_px.mean,
                f.eval.directions_85deg_px.max, f.eval.prediction[0].error_px.mean, f.eval.heldout_refit_px.mean,
                f.eval.heldout_refit_truth_px.mean);
    return f;
}

// heldout_views: drawn from random streams of their own (sim/synth.cpp), so
// the 36 calibration views are the same whatever their number.
SynthResult session(uint64_t seed, int heldout_views = 12)
{
    SynthOptions o;
    o.lens = "fisheye185";
    o.views = 36;
    o.noise_px = 0.3;
    o.seed = seed;
    o.heldout_views = heldout_views;
    return synthesize(o);
}

// Seed 1: measured 0.20 / 0.34 px on true corners, 0.20 / 0.30 px on
// directions within 85 deg; the limits leave a little room.
void test_noncentral_recovers_truth(void**)
{
    const SynthResult s = session(1);
    const Fit nc = fit(s, ModelKind::noncentral, 6, 2);
    assert_true(nc.result.rms_px < 0.45);  // noise alone: 0.3 * sqrt(2) = 0.42 px
    assert_true(nc.eval.principal_point_px < 0.3);
    assert_true(nc.eval.true_pose_px.mean < 0.25);
    assert_true(nc.eval.true_pose_px.max < 0.45);
    assert_true(nc.eval.directions_85deg_px.max < 0.4);
    assert_int_equal(nc.eval.true_pose_px.failed, 0);
    for (const DepthStats& d : nc.eval.prediction) assert_true(d.error_px.mean < 0.3);
}

// The plain default, as `axcam calibrate OBS.json -o CAM.axc` runs it: the
// model search (docs/calibration.md, "Model choice"), then the chosen model's
// fit. On seeds 1-10: the per-seed bar (true corners at true poses mean <=
// 0.2 px and max <= 0.5 px, directions within 85 deg <= 0.3 px) in at least
// 8 of 10 seeds, the median over seeds of the true-pose mean <= 0.15 px, and
// held-out views within 1.10x of the true lens's floor in every seed. The
// floor ratio is measured on 120 held-out views: with synth's 12 it carries
// a sampling noise of a few per cent (seed 5, the same fit: 1.104 on 12
// views, 1.078 on 120). Under the sanitizers two seeds: the search ends on a
// non-central model near the floor.
void test_ten_seeds(void**)
{
    const int seeds = kSanitizerBuild ? 2 : 10;
    std::vector<double> means;
    int passed = 0;
    double worst_floor = 0;
    std::printf("  seed  chosen model               true-pose mean / max  dir<=85 max  held-out/floor  time\n");
    for (int seed = 1; seed <= seeds; ++seed) {
        const SynthResult s = session(seed, 120);
        const auto start = std::chrono::steady_clock::now();
        const ModelSelection m = select_model(s.observations, SelectionOptions());
        WarmStart warm;
        const CalibrationResult r = calibrate(s.observations, chosen_options(m, CalibrationOptions(), &warm));
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const Evaluation e = evaluate(r.params, s.truth, s.observations, r.poses);
        const bool pass = e.true_pose_px.mean <= 0.2 && e.true_pose_px.max <= 0.5 && e.directions_85deg_px.max <= 0.3;
        const double floor_ratio = e.heldout_refit_px.mean / e.heldout_refit_truth_px.mean;
        std::printf("  %4d  %-26s %8.3f / %.3f %12.3f %15.4f %5.1f s%s\n", seed, m.table[m.chosen].label.c_str(),
                    e.true_pose_px.mean, e.true_pose_px.max, e.directions_85deg_px.max, floor_ratio, seconds,
                    pass ? "" : "  (fails the bar)");
        assert_true(m.table[m.chosen].candidate.model == ModelKind::noncentral);
        assert_int_equal(m.table[m.chosen].folds_failed, 0);
        assert_int_equal(e.true_pose_px.failed, 0);
        means.push_back(e.true_pose_px.mean);
        passed += pass;
        worst_floor = std::max(worst_floor, floor_ratio);
    }
    std::sort(means.begin(), means.end());
    const double median = seeds % 2 ? means[seeds / 2] : 0.5 * (means[seeds / 2 - 1] + means[seeds / 2]);
    std::printf("  the bar passed in %d of %d seeds; median true-pose mean %.3f px; worst held-out/floor %.4f\n",
                passed, seeds, median, worst_floor);
    if (kSanitizerBuild) {
        assert_true(worst_floor < 1.25);
        return;
    }
    assert_true(passed >= 8);
    assert_true(median <= 0.15);
    assert_true(worst_floor <= 1.10);
}

// The paper's warning: central fits reach almost the same RMS, yet their
// predictions are an order of magnitude worse.
void test_central_models_show_their_bias(void**)
{
    const SynthResult s = session(1);
    const Fit nc = fit(s, ModelKind::noncentral, 6, 2);
    const Fit c6 = fit(s, ModelKind::central, 6, 0);
    const Fit oc = fit(s, ModelKind::ocam, 4, 0);
    assert_true(c6.result.rms_px < 1.5 * nc.result.rms_px);
    assert_true(c6.eval.true_pose_px.mean > 10 * nc.eval.true_pose_px.mean);
    assert_true(oc.eval.true_pose_px.mean > 10 * nc.eval.true_pose_px.mean);
    assert_true(c6.eval.prediction[0].error_px.mean > 10 * nc.eval.prediction[0].error_px.mean);
}

// Held-out views, poses re-fitted (mrcal's measure): the true lens itself
// gives the noise floor of a 6-parameter pose fit from ~110 corners at
// 0.3 px (measured 0.054 px on seed 1). The 6 + 2 fit is 19 % above it (the
// truth is not in the model family: 6 even terms leave a model error), a
// fit with one more distortion term and the affine sensor 6 % (measured
// 1.19 and 1.06); a central fit is far off even with its poses re-fitted.
void test_heldout_views(void**)
{
    const SynthResult s = session(1);
    const Fit nc = fit(s, ModelKind::noncentral, 6, 2);
    const Fit nc7 = fit(s, ModelKind::noncentral, 7, 2, SensorKind::affine);
    const Fit c6 = fit(s, ModelKind::central, 6, 0);
    const double floor_px = nc.eval.heldout_refit_truth_px.mean;
    assert_true(floor_px > 0.03 && floor_px < 0.08);
    assert_int_equal(nc.eval.heldout_refit_px.failed, 0);
    assert_true(nc.eval.heldout_refit_px.count > 12 * 15);
    assert_true(nc.eval.heldout_refit_px.mean < 1.3 * floor_px);
    assert_true(nc7.eval.heldout_refit_px.mean < 1.1 * floor_px);
    assert_true(c6.eval.heldout_refit_px.mean > 3 * nc.eval.heldout_refit_px.mean);
}

// On the lens without a shift the shift terms change nothing that matters.
void test_shift_terms_harmless_on_central_lens(void**)
{
    SynthOptions o;
    o.lens = "fisheye185-central";
    o.seed = 1;
    const SynthResult s = synthesize(o);
    const Fit nc = fit(s, ModelKind::noncentral, 6, 2);
    const Fit c6 = fit(s, ModelKind::central, 6, 0);
    assert_true(c6.eval.true_pose_px.mean < 0.3);
    assert_true(std::fabs(nc.eval.true_pose_px.mean - c6.eval.true_pose_px.mean) < 0.1);
    assert_true(std::fabs(nc.result.params.viewpoint_shift.value[2]) < 2e-3);  // metres at t = 1
}

// The covariance's projection uncertainty against the truth: over the seeds,
// the RMS error of the held-out points (0.3 m, 1 m, infinity, true camera
// frame) and of the true corners at their true poses is what
// projection_sigma predicts for the same points (measured ratios 0.83-1.03).
// The 7 + 2 affine fit, whose model error is small (noise-free 0.012 px on
// true corners), so the error is the corners' noise carried through.
//
// Then, per seed, what that noise alone allows: intrinsics drawn from their
// covariance, linearised (J dtheta), scored on the accuracy bar (true corners
// mean <= 0.2 and max <= 0.5 px, directions within 85 deg <= 0.3 px). Printed,
// not asserted: the chance that an estimator at this covariance passes.
void test_uncertainty_predicts_error(void**)
{
    const char* names[] = {"0.3 m", "1 m", "infinity", "true corners"};
    double err2[4] = {0, 0, 0, 0}, sigma2[4] = {0, 0, 0, 0};
    int count[4] = {0, 0, 0, 0};
    double pass_all = 1;
    for (uint64_t seed = 1; seed <= (kSanitizerBuild ? 2u : 10u); ++seed) {
        const SynthResult s = session(seed);
        const Fit f = fit(s, ModelKind::noncentral, 7, 2, SensorKind::affine);
        const CalibrationResult& r = f.result;
        const size_t n = r.parameter_values.size();
        assert_int_equal(r.parameter_covariance.size(), n * n);
        const Intrinsics<double> m = intrinsics_from_params(r.params);
        std::vector<std::vector<double>> corner_J, direction_J;
        auto add = [&](int k, const double P[3], bool direction, double u, double v) {
            double uv[2];
            assert_true(project_point(m, P, uv, !direction));
            const double sigma =
                projection_sigma(r.layout, r.parameter_values, m.rho_valid, r.parameter_covariance, P, direction);
            assert_true(std::isfinite(sigma) && sigma > 0);
            err2[k] += std::pow(uv[0] - u, 2) + std::pow(uv[1] - v, 2);
            sigma2[k] += sigma * sigma;
            ++count[k];
            std::vector<double> J;
            assert_true(projection_jacobian(r.layout, r.parameter_values, m.rho_valid, P, direction, J));
            if (k == 3) corner_J.push_back(J);
            if (k == 2 && std::atan2(std::hypot(P[0], P[1]), P[2]) <= 85 * M_PI / 180) direction_J.push_back(J);
        };
        for (const TestPoint& t : s.truth.test_points) {
            const int k = t.at_infinity ? 2 : std::fabs(t.depth_m - 0.3) < 1e-9 ? 0 : std::fabs(t.depth_m - 1) < 1e-9 ? 1 : -1;
            const double P[3] = {t.X, t.Y, t.Z};
            if (k >= 0) add(k, P, t.at_infinity, t.u, t.v);
        }
        const TruthModel truth(s.truth.lens);
        for (size_t j = 0; j < s.observations.views.size(); ++j) {
            const Pose& p = s.truth.poses[j];
            for (const Corner& c : s.observations.views[j].corners) {
                double P[3], uv[2];
                for (int i = 0; i < 3; ++i) P[i] = p.R[3 * i] * c.X + p.R[3 * i + 1] * c.Y + p.t[i];
                if (truth.project(P, false, uv)) add(3, P, false, uv[0], uv[1]);
            }
        }
        // dtheta = L z, L L^T = C (C is positive definite here: it was inverted).
        const Eigen::Map<const Eigen::MatrixXd> C(r.parameter_covariance.data(), (Eigen::Index)n, (Eigen::Index)n);
        const Eigen::LLT<Eigen::MatrixXd> llt(C);
        assert_true(llt.info() == Eigen::Success);
        const Eigen::MatrixXd L = llt.matrixL();
        std::mt19937_64 rng(seed);
        std::normal_distribution<double> normal;
        const int draws = 400;
        int fails = 0;
        auto shift = [&](const std::vector<double>& J, const Eigen::VectorXd& d) {
            double du = 0, dv = 0;
            for (size_t i = 0; i < n; ++i) du += J[i] * d[(Eigen::Index)i], dv += J[n + i] * d[(Eigen::Index)i];
            return std::hypot(du, dv);
        };
        for (int t = 0; t < draws; ++t) {
            Eigen::VectorXd z((Eigen::Index)n);
            for (Eigen::Index i = 0; i < (Eigen::Index)n; ++i) z[i] = normal(rng);
            const Eigen::VectorXd d = L * z;
            double sum = 0, worst = 0, worst_direction = 0;
            for (const auto& J : corner_J) {
                const double e = shift(J, d);
                sum += e;
                worst = std::max(worst, e);
            }
            for (const auto& J : direction_J) worst_direction = std::max(worst_direction, shift(J, d));
            fails += sum / (double)corner_J.size() > 0.2 || worst > 0.5 || worst_direction > 0.3;
        }
        std::printf("  seed %2d: the corners' noise alone fails the bar in %4.1f %% of draws\n", int(seed),
                    100.0 * fails / draws);
        pass_all *= 1 - (double)fails / draws;
    }
    std::printf("  chance that all of these seeds pass: %.3f\n", pass_all);
    for (int k = 0; k < 4; ++k) {
        const double ratio = std::sqrt(err2[k] / sigma2[k]);
        std::printf("  %-12s actual / predicted RMS error: %.3f / %.3f px = %.2f\n", names[k],
                    std::sqrt(err2[k] / count[k]), std::sqrt(sigma2[k] / count[k]), ratio);
        assert_true(ratio > 0.7 && ratio < 1.4);
    }
}

}  // namespace

int main()
{
    const CMUnitTest tests[] = {
        cmocka_unit_test(test_noncentral_recovers_truth),
        cmocka_unit_test(test_ten_seeds),
        cmocka_unit_test(test_central_models_show_their_bias),
        cmocka_unit_test(test_heldout_views),
        cmocka_unit_test(test_shift_terms_harmless_on_central_lens),
        cmocka_unit_test(test_uncertainty_predicts_error),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
