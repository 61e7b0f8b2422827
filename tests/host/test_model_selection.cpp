// test_model_selection.cpp — warm starts, the held-out statistics, the model
// search and its one-standard-error rule, and the default of `axcam
// calibrate` (the search, its table in the output and the report).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "calib/calibrate.hpp"
#include "calib/compare.hpp"
#include "calib/model_selection.hpp"
#include "io/json_io.hpp"
#include "sim/synth.hpp"

// CMocka last: its macros (fail, ...) clash with the C++ library.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}
#include "support/host_asserts.hpp"
#include "support/run_axcam.hpp"

using namespace axcam;
using nlohmann::json;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

SynthResult session(int views, uint64_t seed = 1)
{
    SynthOptions o;
    o.views = views;
    o.seed = seed;
    return synthesize(o);
}

CalibrationOptions layout(int dist, int shift, SensorKind sensor)
{
    CalibrationOptions o;
    o.model = shift ? ModelKind::noncentral : ModelKind::central;
    o.dist_params = dist;
    o.shift_params = shift;
    o.sensor = sensor;
    return o;
}

// A warm start from a neighbouring layout (one distortion term more, the
// other sensor) reaches the minimum the linear start reaches; from the fit
// itself it stays there. No uncertainty on request.
void test_warm_start_other_layout(void**)
{
    const SynthResult s = session(20);
    const CalibrationResult from = calibrate(s.observations, layout(6, 2, SensorKind::homography));
    const WarmStart w = warm_start_of(from);
    CalibrationOptions o = layout(7, 2, SensorKind::affine);
    const CalibrationResult cold = calibrate(s.observations, o);
    o.warm_start = &w;
    o.uncertainty = false;
    const CalibrationResult warm = calibrate(s.observations, o);
    std::printf("  7+2 affine: linear start %.6f px in %d iterations, warm %.6f px in %d\n", cold.rms_px,
                cold.iterations, warm.rms_px, warm.iterations);
    assert_true(std::fabs(warm.rms_px - cold.rms_px) < 1e-5);
    assert_true(warm.parameter_covariance.empty() && warm.projection_uncertainty.empty());
    assert_true(std::isnan(warm.parameter_stddev[0]));
    assert_false(cold.parameter_covariance.empty());
    // fewer terms and the other sensor: f4.. dropped, the projective part dropped
    CalibrationOptions fewer = layout(4, 0, SensorKind::affine);
    fewer.warm_start = &w;
    const CalibrationResult c4 = calibrate(s.observations, fewer);
    assert_true(c4.rms_px > 0 && c4.rms_px < 2.0);
    // the same layout: already at its minimum
    CalibrationOptions same = layout(6, 2, SensorKind::homography);
    same.warm_start = &w;
    assert_true(calibrate(s.observations, same).iterations <= 2);
}

void test_warm_start_wrong_views(void**)
{
    const SynthResult s = session(8);
    WarmStart w = warm_start_of(calibrate(s.observations, CalibrationOptions()));
    w.poses.pop_back();
    CalibrationOptions o;
    o.warm_start = &w;
    bool threw = false;
    try {
        calibrate(s.observations, o);
    } catch (const std::invalid_argument& e) {
        threw = std::string(e.what()).find("warm start has 7 poses for 8 views") != std::string::npos;
    }
    assert_true(threw);
}

// A fold warm-started from the all-views fit takes a fraction of that fit
// (measured 0.06-0.09 s against 0.4-0.6 s, 2 iterations against 10).
void test_fold_is_cheap(void**)
{
    const SynthResult s = session(36);
    CalibrationOptions o = layout(7, 2, SensorKind::affine);
    o.threads = 1;
    auto t = std::chrono::steady_clock::now();
    const CalibrationResult full = calibrate(s.observations, o);
    const double full_s = seconds_since(t);
    HeldOut h(s.observations.views.size());
    t = std::chrono::steady_clock::now();
    assert_true(run_fold(s.observations, o, full, 5, 0, h));
    const double fold_s = seconds_since(t);
    std::printf("  all-views fit %.3f s (%d iterations), one fold warm-started from it %.3f s\n", full_s,
                full.iterations, fold_s);
    assert_true(h.views() >= 6);
    // Why a fold is cheap, counted rather than timed (times go to make bench):
    // fold 0's training views (j % 5 != 0) from the linear start, and
    // warm-started from the all-views fit (its poses of those views).
    Observations train = s.observations;
    train.views.clear();
    CalibrationResult start = full;
    start.poses.clear();
    start.view_used.clear();
    for (size_t j = 0; j < s.observations.views.size(); ++j)
        if (j % 5 != 0) {
            train.views.push_back(s.observations.views[j]);
            start.poses.push_back(full.poses[j]);
            start.view_used.push_back(full.view_used[j]);
        }
    const CalibrationResult cold = calibrate(train, o);
    const WarmStart warm = warm_start_of(start);
    CalibrationOptions w = o;
    w.warm_start = &warm;
    w.uncertainty = false;
    const CalibrationResult hot = calibrate(train, w);
    std::printf("  fold 0's training views: %d iterations from the linear start, %d warm-started (RMS %.6f / %.6f px)\n",
                cold.iterations, hot.iterations, cold.rms_px, hot.rms_px);
    assert_true(hot.iterations <= 6 && 2 * hot.iterations <= cold.iterations);
    assert_true(std::fabs(hot.rms_px - cold.rms_px) < 1e-5);
}

// The standard errors against hand computation: views (sum of squares,
// corners) (4, 4), (9, 4), (1, 2): RMS^2 = 14 / 10; the paired excess of
// (5, 4), (9, 4), (2, 2) is (1 + 0 + 1) / 10.
void test_heldout_statistics(void**)
{
    HeldOut a(3), b(3);
    a.sum_sq = {4, 9, 1};
    a.count = {4, 4, 2};
    b.sum_sq = {5, 9, 2};
    b.count = {4, 4, 2};
    assert_true(std::fabs(a.rms_px() - std::sqrt(1.4)) < 1e-12);
    // ratio estimator: R = 1.4, deviations 4 - 5.6, 9 - 5.6, 1 - 2.8
    const double var_R = 1.5 * (1.6 * 1.6 + 3.4 * 3.4 + 1.8 * 1.8) / 100;
    assert_true(std::fabs(a.se_px() - std::sqrt(var_R) / (2 * std::sqrt(1.4))) < 1e-12);
    double se = 0;
    const double excess = b.difference_px(a, &se);
    assert_true(std::fabs(excess - (std::sqrt(1.6) - std::sqrt(1.4))) < 1e-12);
    // d = (1, 0, 1), D = 0.2, deviations 1 - 0.8, 0 - 0.8, 1 - 0.4
    const double var_D = 1.5 * (0.2 * 0.2 + 0.8 * 0.8 + 0.6 * 0.6) / 100;
    assert_true(std::fabs(se - std::sqrt(var_D) / (std::sqrt(1.6) + std::sqrt(1.4))) < 1e-12);
    HeldOut one(3);
    one.sum_sq[0] = 1, one.count[0] = 1;
    assert_true(std::isnan(one.se_px()));
}

// The search on the shifted lens: a non-central model with no failed fold,
// chosen by the rule (no scored candidate with fewer parameters within one
// paired SE of the best), the central and Scaramuzza's models pruned, and
// fewer candidates fitted than the lattice holds.
void test_search_and_rule(void**)
{
    const SynthResult s = session(kSanitizerBuild ? 12 : 16);
    SelectionOptions so;
    const auto t = std::chrono::steady_clock::now();
    const ModelSelection m = select_model(s.observations, so);
    std::printf("  %zu candidates in %.1f s, chosen %s, best %s\n", m.table.size(), seconds_since(t),
                m.table[m.chosen].label.c_str(), m.table[m.best].label.c_str());
    assert_true(m.chosen >= 0 && m.best >= 0);
    const ScoredCandidate &c = m.table[m.chosen], &b = m.table[m.best];
    assert_true(c.candidate.model == ModelKind::noncentral);
    assert_int_equal(c.folds_failed, 0);
    assert_int_equal(c.folds_run, 5);
    assert_true(c.excess_px <= c.excess_se_px);
    assert_true(m.table.size() < 21);  // the lattice: 5 x 2 x 2 and Scaramuzza's
    for (const ScoredCandidate& r : m.table) {
        assert_true(r.error.empty());
        assert_true(r.fit_rms_px > 0.3 && r.fit_rms_px < 1.5);
        if (r.candidate.model != ModelKind::noncentral) assert_true(r.pruned);
        if (!r.scored()) continue;
        assert_int_equal(r.folds_failed, 0);
        assert_true(r.heldout_rms_px >= b.heldout_rms_px);
        if (r.parameters < c.parameters) assert_true(r.excess_px > r.excess_se_px);
    }
    assert_true(b.heldout_rms_px < 0.45);  // 0.3 px noise alone: 0.42
}

void test_search_restricted_sensor(void**)
{
    const SynthResult s = session(12);
    SelectionOptions so;
    so.restrict_sensor = true;
    so.base.sensor = SensorKind::homography;
    const ModelSelection m = select_model(s.observations, so);
    for (const ScoredCandidate& r : m.table) assert_true(r.candidate.sensor == SensorKind::homography);
    bool threw = false;
    try {
        Observations few = s.observations;
        few.views.resize(6);
        select_model(few, so);
    } catch (const std::runtime_error& e) {
        threw = std::string(e.what()).find("6 views are too few for 5-fold") != std::string::npos;
    }
    assert_true(threw);
}

// The command: no --model runs the search, prints the table with the chosen
// row and keeps it in --report and the report directory; --model forces one.
void test_command_default(void**)
{
    char tmpl[] = "/tmp/axcam_select_XXXXXX";
    assert_non_null(mkdtemp(tmpl));
    const std::string d = tmpl;
    assert_int_equal(run_axcam("synth --views 12 -o " + d + "/s").status, 0);
    Run r = run_axcam_logged("calibrate " + d + "/s/observations.json -o " + d + "/cam.axc --report " + d +
                             "/rep.json --report-dir " + d + "/rd");
    assert_int_equal(r.status, 0);
    assert_true(r.out.find("the model chosen by the data") != std::string::npos);
    assert_true(r.out.find("<- chosen: ") != std::string::npos);
    // printed once, though the printed report summary has it too
    assert_true(r.out.find("<- chosen: ") == r.out.rfind("<- chosen: "));
    const json rep = json::parse(read_text_file(d + "/rep.json"));
    assert_true(rep.contains("model_selection"));
    int chosen = 0;
    for (const auto& c : rep["model_selection"]["candidates"]) chosen += c["chosen"].get<bool>();
    assert_int_equal(chosen, 1);
    assert_true(read_text_file(d + "/rd/summary.txt").find("<- chosen: ") != std::string::npos);
    assert_true(json::parse(read_text_file(d + "/rd/report.json")).contains("model_selection"));
    r = run_axcam_logged("calibrate " + d + "/s/observations.json --model central -o " + d + "/c.axc");
    assert_int_equal(r.status, 0);
    assert_true(r.out.find("model chosen by the data") == std::string::npos);
    assert_true(r.out.find("calibrate: central, RMS") != std::string::npos);
    // too few views to cross-validate: the default model, said so
    assert_int_equal(run_axcam("synth --views 5 -o " + d + "/few").status, 0);
    r = run_axcam_logged("calibrate " + d + "/few/observations.json -o " + d + "/few.axc");
    assert_int_equal(r.status, 0);
    assert_true(r.out.find("5 views are too few to choose the model") != std::string::npos);
    std::filesystem::remove_all(d);
}

}  // namespace

int main()
{
    const CMUnitTest tests[] = {
        cmocka_unit_test(test_warm_start_other_layout),
        cmocka_unit_test(test_warm_start_wrong_views),
        cmocka_unit_test(test_fold_is_cheap),
        cmocka_unit_test(test_heldout_statistics),
        cmocka_unit_test(test_search_and_rule),
        cmocka_unit_test(test_search_restricted_sensor),
        cmocka_unit_test(test_command_default),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
