// capture_advice() against ground truth (sim/synth.hpp, the fisheye185 truth
// lens): a session whose corners lie near the image centre is told to go to
// the periphery; a session of far views only raises the near-range flag and
// is told to come close; and, the strongest check, the advised view,
// synthesised through the true lens and added, lowers the re-calibrated
// projection uncertainty and the true error more than a view at a place the
// advice scores low. Also: the time for a 36-view session, the background
// worker of the live capture and its display, bad input.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "calib/calibrate.hpp"
#include "calib/capture_advice.hpp"
#include "calib/live_advice.hpp"
#include "capture/coverage.hpp"
#include "report/eval.hpp"
#include "report/report.hpp"
#include "sim/synth.hpp"
#include "sim/truth_lens.hpp"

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

// A session's corners within `radius_px` of the principal point only (views
// with fewer than 15 left are dropped, with their truth poses).
SynthResult centre_only(SynthResult s, double radius_px)
{
    Observations obs = s.observations;
    obs.views.clear();
    std::vector<Pose> poses;
    std::vector<std::string> names;
    const TruthLens& L = s.truth.lens;
    for (size_t j = 0; j < s.observations.views.size(); ++j) {
        View v = s.observations.views[j];
        v.corners.erase(std::remove_if(v.corners.begin(), v.corners.end(),
                                       [&](const Corner& c) { return std::hypot(c.u - L.cx, c.v - L.cy) > radius_px; }),
                        v.corners.end());
        if (v.corners.size() < 15) continue;
        obs.views.push_back(v);
        poses.push_back(s.truth.poses[j]);
        if (j < s.truth.view_names.size()) names.push_back(s.truth.view_names[j]);
    }
    s.observations = obs;
    s.truth.poses = poses;
    s.truth.view_names = names;
    return s;
}

SynthOptions session_options(uint64_t seed, int views)
{
    SynthOptions o;
    o.seed = seed;
    o.views = views;
    o.test_points_per_depth = 200;
    o.heldout_views = 0;
    return o;
}

template <typename F>
void expect_invalid(F f)
{
    try {
        f();
    } catch (const std::invalid_argument& e) {
        assert_non_null(std::strstr(e.what(), "capture advice"));
        return;
    }
    fail_msg("no std::invalid_argument");
}

CaptureAdvice advise(const CalibrationResult& r, const Observations& obs, AdviceOptions o = {})
{
    return capture_advice(advice_input(r, obs), o);
}

// The session with one more view: the chart at `pose` (the fitted camera's
// frame, close to the true lens's) through the true lens, with the session's noise.
SynthResult with_view(SynthResult s, const SynthOptions& o, const Pose& pose, uint64_t seed)
{
    const TruthModel truth(s.truth.lens);
    View exact, noisy;
    exact.name = noisy.name = "added";
    exact.corners = visible_corners(truth, pose, o);
    noisy.corners = exact.corners;
    Rng rng(seed);
    add_corner_noise(s.truth.lens, o.noise_px, rng, exact, noisy);
    s.observations.views.push_back(noisy);
    s.truth.poses.push_back(pose);
    if (!s.truth.view_names.empty()) s.truth.view_names.push_back("added");
    return s;
}

// True error: held-out points of every depth, the fitted model.
double true_error(const CalibrationResult& r, const SynthResult& s)
{
    const Evaluation e = evaluate(r.params, s.truth, s.observations, r.poses, &r.view_used);
    double sum = 0;
    int count = 0;
    for (const DepthStats& d : e.prediction) sum += d.error_px.mean * d.error_px.count, count += d.error_px.count;
    return count ? sum / count : NAN;
}

void print(const char* what, const CaptureAdvice& a)
{
    std::printf("%s (%d candidates, %.3f s, field %.0f px):\n", what, a.candidates, a.seconds, a.rho_field);
    for (const std::string& l : a.lines) std::printf("  %s\n", l.c_str());
}

void test_centre_only_session_is_sent_to_the_periphery(void**)
{
    const SynthOptions o = session_options(3, 24);
    const SynthResult s = centre_only(synthesize(o), 700);
    const CalibrationResult r = calibrate(s.observations, CalibrationOptions{});
    const CaptureAdvice a = advise(r, s.observations);
    print("centre-only session", a);
    assert_true(!a.suggestions.empty());
    // corners reach 700 px (about 60 deg); the image circle is at 1000 px, 92.5 deg.
    // The first advised view, taken through the true lens, reaches well beyond.
    const SynthResult more = with_view(s, o, a.suggestions[0].pose, 99);
    const View& added = more.observations.views.back();
    int beyond = 0;
    for (const Corner& c : added.corners) beyond += std::hypot(c.u - s.truth.lens.cx, c.v - s.truth.lens.cy) > 750;
    std::printf("  first advised view: %zu corners, %d beyond 750 px\n", added.corners.size(), beyond);
    assert_true(beyond >= 20 && beyond >= (int)added.corners.size() / 4);
    // the map agrees: the best region is in the periphery, the centre gains little
    double best_outer = 0, best_inner = 0, least = 2;
    int least_at = -1;
    for (const AdviceCell& c : a.cells) {
        std::printf(c.x ? " %3.0f" : "\n  %3.0f", c.in_field ? 100 * c.reduction : -1.0);
        if (!c.in_field) continue;
        if (c.reduction < least) least = c.reduction, least_at = c.y * a.cells_x + c.x;
        const double u = (c.x + 0.5) * s.observations.image_width / a.cells_x - s.truth.lens.cx;
        const double v = (c.y + 0.5) * s.observations.image_height / a.cells_y - s.truth.lens.cy;
        (std::hypot(u, v) < 600 ? best_inner : best_outer) =
            std::max(std::hypot(u, v) < 600 ? best_inner : best_outer, c.reduction);
    }
    std::printf("  best reduction inside the data %.3f, outside %.3f\n", best_inner, best_outer);
    assert_true(best_outer > best_inner);
    // the region that gains least is one the data already cover
    const AdviceCell& lc = a.cells[(size_t)least_at];
    assert_true(std::hypot((lc.x + 0.5) * s.observations.image_width / a.cells_x - s.truth.lens.cx,
                           (lc.y + 0.5) * s.observations.image_height / a.cells_y - s.truth.lens.cy) < 600);
}

// Far views only (1.5 - 2.5 m): the viewpoint shift is barely seen, so the
// near range is much less certain than infinity; the advice says so and asks
// for a close view.
void test_far_session_asks_for_close_views(void**)
{
    SynthOptions o = session_options(4, 24);
    o.min_distance_m = 1.5;
    o.max_distance_m = 2.5;
    const SynthResult s = synthesize(o);
    const CalibrationResult r = calibrate(s.observations, CalibrationOptions{});
    const CaptureAdvice a = advise(r, s.observations);
    print("far session", a);
    assert_true(a.near_flag);
    assert_true(a.suggestions[0].distance == AdviceDistance::close);

    // the report: advice.png, the advice in report.json and summary.txt, the flag
    char tmpl[] = "/tmp/test_capture_advice_XXXXXX";
    assert_non_null(mkdtemp(tmpl));
    const std::string dir = std::string(tmpl) + "/report";
    ReportInput ri;
    ri.camera = &r.params;
    ri.observations = &s.observations;
    ri.result = &r;
    ri.poses = r.poses;
    const ReportResult rep = write_report(ri, dir);
    assert_true(std::filesystem::exists(dir + "/advice.png"));
    assert_true(rep.json["advice"]["available"].get<bool>());
    assert_int_equal(rep.json["advice"]["suggestions"].size(), 3);
    assert_string_equal(rep.json["advice"]["suggestions"][0]["distance"].get<std::string>().c_str(), "close");
    assert_true(std::find(rep.flags.begin(), rep.flags.end(), "near_range_uncertainty") != rep.flags.end());
    assert_non_null(std::strstr(rep.summary.c_str(), "add close views"));
    // without a result: no advice, said so
    ReportInput bare = ri;
    bare.result = nullptr;
    const ReportResult rep2 = write_report(bare, dir + "2");
    assert_false(std::filesystem::exists(dir + "2/advice.png"));
    assert_false(rep2.json["advice"]["available"].get<bool>());
    assert_true(std::find(rep2.flags.begin(), rep2.flags.end(), "near_range_uncertainty") == rep2.flags.end());
    std::filesystem::remove_all(tmpl);
}

// The strongest check: the advised view against a low-scored one, each taken
// through the true lens and added to the session, then re-calibrated.
void test_advised_view_helps_more_than_a_poor_one(void**)
{
    const SynthOptions o = session_options(5, 12);
    const SynthResult s = centre_only(synthesize(o), 700);
    const CalibrationResult r = calibrate(s.observations, CalibrationOptions{});
    AdviceOptions ao;
    ao.suggestions = 1;
    const CaptureAdvice a = advise(r, s.observations, ao);
    print("12-view session", a);
    // a poor place: a far view facing the camera on the axis, which the
    // advice scores low
    ViewSuggestion poor;
    poor.pose.t = {-0.26, -0.18, 1.26};
    const AdviceInput in = advice_input(r, s.observations);
    const double poor_predicted = predicted_uncertainty(in, poor.pose);
    std::printf("  predicted with the poor view %.3f px\n", poor_predicted);
    assert_true(poor_predicted > 5 * a.suggestions[0].after_px);
    assert_true(std::fabs(predicted_uncertainty(in, a.suggestions[0].pose) - a.suggestions[0].after_px) < 1e-9);
    const SynthResult good_s = with_view(s, o, a.suggestions[0].pose, 7);
    const SynthResult poor_s = with_view(s, o, poor.pose, 7);
    const CalibrationResult good_r = calibrate(good_s.observations, CalibrationOptions{});
    const CalibrationResult poor_r = calibrate(poor_s.observations, CalibrationOptions{});
    const CaptureAdvice good_a = advise(good_r, good_s.observations), poor_a = advise(poor_r, poor_s.observations);
    const double e0 = true_error(r, s), eg = true_error(good_r, good_s), ep = true_error(poor_r, poor_s);
    std::printf("  uncertainty: now %.3f, advised view added %.3f (predicted %.3f), poor view added %.3f px\n",
                a.current_px, good_a.current_px, a.suggestions[0].after_px, poor_a.current_px);
    std::printf("  true error: now %.3f, advised %.3f, poor %.3f px\n", e0, eg, ep);
    assert_true(good_a.current_px < 0.7 * poor_a.current_px);
    // and the prediction holds roughly (the true lens is not the model, the
    // real view has every corner, not the advice's samples)
    assert_true(good_a.current_px < 2 * a.suggestions[0].after_px);
    assert_true(eg < ep);
}

// A full 36-view session: the advice still has something to say (each
// suggestion lowers the uncertainty) without a flag. Its time is printed,
// not asserted (speed is measured in make bench, not in tests).
void test_full_session_quick(void**)
{
    const SynthOptions o = session_options(2, 36);
    const SynthResult s = synthesize(o);
    const CalibrationResult r = calibrate(s.observations, CalibrationOptions{});
    const auto start = std::chrono::steady_clock::now();
    const CaptureAdvice a = advise(r, s.observations);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    print("36-view session", a);
    std::printf("  advice in %.3f s\n", seconds);
    assert_int_equal(a.suggestions.size(), 3);
    for (const ViewSuggestion& v : a.suggestions) assert_true(v.after_px < v.before_px);
    assert_false(a.near_flag);
}

// The live part: views handed over one by one return at once, even while a
// calibration runs; no advice before 6 views; then the far session's flag.
void test_background_advice(void**)
{
    SynthOptions o = session_options(4, 14);
    o.min_distance_m = 1.5;
    o.max_distance_m = 2.5;
    const SynthResult s = synthesize(o);
    LiveAdviceOptions lo;
    lo.min_interval_s = 0;
    BackgroundAdvice bg(lo);
    LiveAdvice la;
    double slowest = 0;
    for (size_t j = 0; j < s.observations.views.size(); ++j) {
        const auto t0 = std::chrono::steady_clock::now();
        bg.add_view(0, s.observations.image_width, s.observations.image_height, s.observations.views[j].corners);
        bg.latest(0, &la);
        slowest = std::max(slowest, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        if (j == 4) {
            assert_true(bg.wait_idle(5));
            assert_false(bg.latest(0, &la));  // 5 views: nothing yet
            assert_int_equal(bg.calibrations(), 0);
        }
    }
    assert_true(bg.wait_idle(60));
    assert_true(bg.latest(0, &la));
    std::printf("background advice: %d calibrations, slowest hand-over %.2f ms\n%s", bg.calibrations(),
                1e3 * slowest, capture::format_advice(la, true).c_str());
    assert_true(slowest < 0.005);
    assert_int_equal(la.views, (int)s.observations.views.size());
    assert_true(la.near_flag);
    assert_false(la.suggestions.empty());
    assert_non_null(std::strstr(capture::format_advice(la, false).c_str(), "add close views"));
}

// The display: the map's digits over its range, '.' outside the field.
void test_format_advice(void**)
{
    LiveAdvice a;
    a.views = 7;
    a.uncertainty_px = 0.4567;
    a.cells_x = 3;
    a.cells_y = 2;
    a.reduction = {NAN, 0.2, 0.4, 0.6, NAN, 0.3};
    a.suggestions = {"a close view", "a far view"};
    const std::string map = capture::format_advice(a, true);
    std::printf("%s", map.c_str());
    assert_non_null(std::strstr(map.c_str(), "advice (7 views): uncertainty 0.457 px"));
    assert_non_null(std::strstr(map.c_str(), "    . 0 5\n    9 . 2\n"));
    assert_non_null(std::strstr(map.c_str(), "next 2: a far view"));
    assert_null(std::strstr(map.c_str(), "close views"));
    a.near_flag = true;
    a.near_ratio = 3.04;
    assert_string_equal(capture::format_advice(a, false).c_str(),
                        "advice (7 views): uncertainty 0.457 px; next: a close view; add close views (0.3 m "
                        "uncertainty 3.0 x that at infinity)");
}

void test_bad_input(void**)
{
    CalibrationResult r;
    Observations obs;
    expect_invalid([&] { advice_input(r, obs); });
    AdviceInput in;
    expect_invalid([&] { capture_advice(in); });
}

}  // namespace

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_centre_only_session_is_sent_to_the_periphery),
        cmocka_unit_test(test_far_session_asks_for_close_views),
        cmocka_unit_test(test_advised_view_helps_more_than_a_poor_one),
        cmocka_unit_test(test_full_session_quick),
        cmocka_unit_test(test_background_advice),
        cmocka_unit_test(test_format_advice),
        cmocka_unit_test(test_bad_input),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
