// test_gross_errors.cpp — gross corner errors found and dropped by default
// (calib/gross_errors.hpp, Calibrator::select_corners): corrupted synthetic
// sessions against their clean originals, judged by the truth.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "calib/calibrate.hpp"
#include "calib/gross_errors.hpp"
#include "io/json_io.hpp"
#include "report/eval.hpp"
#include "sim/synth.hpp"
#include "support/run_axcam.hpp"

// CMocka last: its macros (fail, ...) clash with the C++ library.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}
#include "support/host_asserts.hpp"
#include "support/temp_dir.hpp"

using namespace axcam;

namespace {

constexpr double kPi = 3.14159265358979323846;
using CornerSet = std::set<std::pair<size_t, size_t>>;  // (view, corner)

SynthResult session(const char* lens, uint64_t seed, double noise_px = 0.3)
{
    SynthOptions o;
    o.lens = lens;
    o.views = 36;
    o.noise_px = noise_px;
    o.seed = seed;
    return synthesize(o);
}

size_t corner_count(const Observations& obs)
{
    size_t n = 0;
    for (const View& v : obs.views) n += v.corners.size();
    return n;
}

// fraction of the corners, drawn without repeats, each moved by `move`.
template <typename Move>
CornerSet corrupt(Observations& obs, double fraction, uint64_t seed, Move move)
{
    std::vector<std::pair<size_t, size_t>> all;
    for (size_t j = 0; j < obs.views.size(); ++j)
        for (size_t i = 0; i < obs.views[j].corners.size(); ++i) all.push_back({j, i});
    std::mt19937_64 rng(seed);
    std::shuffle(all.begin(), all.end(), rng);
    const size_t n = (size_t)std::lround(fraction * (double)all.size());
    CornerSet moved;
    for (size_t k = 0; k < n && k < all.size(); ++k)
        if (move(obs.views[all[k].first], all[k].second, rng)) moved.insert(all[k]);
    return moved;
}

// Moved by 5-20 px in a random direction.
bool random_move(View& v, size_t i, std::mt19937_64& rng)
{
    std::uniform_real_distribution<double> length(5, 20), angle(0, 2 * kPi);
    const double d = length(rng), a = angle(rng);
    v.corners[i].u += d * std::cos(a);
    v.corners[i].v += d * std::sin(a);
    return true;
}

CornerSet dropped_set(const CalibrationResult& r)
{
    CornerSet s;
    for (size_t j = 0; j < r.corner_dropped.size(); ++j)
        for (size_t i = 0; i < r.corner_dropped[j].size(); ++i)
            if (r.corner_dropped[j][i]) s.insert({j, i});
    return s;
}

struct Fit {
    CalibrationResult result;
    Evaluation eval;
};

// Judged on the clean observations' chart points, so that clean and
// corrupted fits are measured on the same true corners.
Fit fit(const Observations& obs, const SynthResult& clean, const CalibrationOptions& o, const char* label)
{
    Fit f{calibrate(obs, o), {}};
    f.eval = evaluate(f.result.params, clean.truth, clean.observations, f.result.poses);
    std::printf("  %-28s rms %.3f px, true corners %.3f / %.3f px, directions <= 85 deg %.3f / %.3f px, "
                "%zu dropped (> %.2f px, sigma %.3f px)\n",
                label, f.result.rms_px, f.eval.true_pose_px.mean, f.eval.true_pose_px.max,
                f.eval.directions_85deg_px.mean, f.eval.directions_85deg_px.max, dropped_set(f.result).size(),
                f.result.dropped_above_px, f.result.residual_sigma_px);
    return f;
}

void within(const char* what, double value, double reference, double factor)
{
    std::printf("    %-34s %.4f vs %.4f (%.3fx)\n", what, value, reference, value / reference);
    if (!(value <= factor * reference)) fail_msg("%s: %.4f exceeds %.2f x %.4f", what, value, factor, reference);
}

// The kernel: Rayleigh sigma of exact Rayleigh quantiles, the floor, the cap.
void test_threshold_kernel(void**)
{
    std::vector<double> norms;
    for (int k = 1; k < 1000; ++k) norms.push_back(0.3 * std::sqrt(-2 * std::log(1 - k / 1000.0)));
    assert_near(rayleigh_sigma(norms), 0.3, 1e-3);
    GrossErrorThreshold t = gross_error_threshold(norms);
    assert_near(t.threshold_px, 1.65, 5e-3);
    assert_int_equal(t.above, 0);
    for (int k = 0; k < 40; ++k) norms.push_back(10);  // 4 %: gross errors
    t = gross_error_threshold(norms);
    assert_int_equal(t.above, 40);
    assert_false(t.too_many);
    for (int k = 0; k < 20; ++k) norms.push_back(10);  // 5.7 %: too many
    assert_true(gross_error_threshold(norms).too_many);
    assert_near(gross_error_threshold({1e-9, 2e-9, 3e-9}).threshold_px, 0.5, 0);  // the floor
}

// (a) 2 % of the corners moved by 5-20 px: the default fit is as good as the
// clean session's, and what it dropped is what was moved.
void test_random_gross_errors(void**)
{
    const SynthResult clean = session("fisheye185", 1);
    Observations bad = clean.observations;
    const CornerSet moved = corrupt(bad, 0.02, 7, random_move);
    std::printf("  fisheye185 seed 1: %zu corners, %zu moved by 5-20 px\n", corner_count(bad), moved.size());
    const CalibrationOptions def;
    CalibrationOptions plain;
    plain.drop_gross_errors = false;
    const Fit c = fit(clean.observations, clean, def, "clean, default");
    const Fit p = fit(bad, clean, plain, "corrupted, --outliers none");
    const Fit d = fit(bad, clean, def, "corrupted, default");
    within("true corners mean (px)", d.eval.true_pose_px.mean, c.eval.true_pose_px.mean, 1.1);
    within("true corners max (px)", d.eval.true_pose_px.max, c.eval.true_pose_px.max, 1.1);
    within("directions <= 85 deg mean (px)", d.eval.directions_85deg_px.mean, c.eval.directions_85deg_px.mean, 1.1);
    within("directions <= 85 deg max (px)", d.eval.directions_85deg_px.max, c.eval.directions_85deg_px.max, 1.1);
    assert_true(p.eval.true_pose_px.mean > 2 * c.eval.true_pose_px.mean);  // the corruption matters
    const CornerSet dropped = dropped_set(d.result);
    size_t hit = 0;
    for (const auto& k : dropped) hit += moved.count(k);
    std::printf("    dropped %zu: %zu of the %zu moved, %zu others\n", dropped.size(), hit, moved.size(),
                dropped.size() - hit);
    assert_true(hit + 2 >= moved.size());  // a 5 px move may land near the noise's tail
    assert_true(dropped.size() - hit <= 2);
    assert_true(dropped_set(c.result).empty());
}


// (c) Clean sessions, seeds 1-10 at 0.3 px: nothing dropped. And a model too
// simple for the lens (central and Scaramuzza's on the non-central 185 deg
// lens): its systematic residuals are not taken for gross errors wholesale.
void test_clean_sessions_keep_every_corner(void**)
{
    size_t dropped = 0, corners = 0;
    for (uint64_t seed = 1; seed <= 10; ++seed) {
        const SynthResult s = session("fisheye185", seed);
        const CalibrationResult r = calibrate(s.observations, CalibrationOptions());
        const size_t n = dropped_set(r).size();
        std::printf("  clean seed %2d: %4zu corners, %zu dropped (threshold %.2f px, sigma %.3f px), rms %.3f px\n",
                    (int)seed, corner_count(s.observations), n, r.dropped_above_px, r.residual_sigma_px, r.rms_px);
        dropped += n;
        corners += corner_count(s.observations);
    }
    std::printf("  seeds 1-10: %zu of %zu clean corners dropped\n", dropped, corners);
    assert_int_equal(dropped, 0);
    const SynthResult s = session("fisheye185", 1);
    for (const ModelKind model : {ModelKind::central, ModelKind::ocam}) {
        CalibrationOptions o;
        o.model = model;
        o.shift_params = 0;
        if (model == ModelKind::ocam) o.sensor = SensorKind::affine;
        const CalibrationResult r = calibrate(s.observations, o);
        const size_t n = dropped_set(r).size();
        std::printf("  %s on the non-central lens: rms %.3f px, %zu of %zu corners dropped (> %.2f px)\n",
                    to_string(model), r.rms_px, n, corner_count(s.observations), r.dropped_above_px);
        assert_true(n <= corner_count(s.observations) / 100);
    }
}

// Moved 12 px towards a neighbour along the board's rows or columns, as a
// detector locked onto the wrong edge puts it; false for a corner without
// such a neighbour in its view.
bool edge_lock(View& v, size_t i, std::mt19937_64& rng)
{
    const double square = 0.04;
    const int axis = (int)(rng() % 2), sign = rng() % 2 ? 1 : -1;
    const Corner& c = v.corners[i];
    for (const Corner& n : v.corners) {
        const double dX = n.X - c.X, dY = n.Y - c.Y;
        const double want_X = axis == 0 ? sign * square : 0, want_Y = axis == 1 ? sign * square : 0;
        if (std::hypot(dX - want_X, dY - want_Y) > 1e-6) continue;
        const double du = n.u - c.u, dv = n.v - c.v, len = std::hypot(du, dv);
        v.corners[i].u += 12 * du / len;
        v.corners[i].v += 12 * dv / len;
        return true;
    }
    return false;
}

// (b) The OCamCalib case (a 190 deg lens, a few corners locked to wrong
// edges, 12 px off) on its synthetic stand-in: the default reaches what a
// fixed --outliers 1.0 reaches, without being told.
void test_edge_locked_corners(void**)
{
    const SynthResult clean = session("fisheye190-vga", 3, 0.2);
    Observations bad = clean.observations;
    const CornerSet moved = corrupt(bad, 0.004, 11, edge_lock);
    std::printf("  fisheye190-vga seed 3, 0.2 px: %zu corners, %zu locked 12 px onto a wrong edge\n",
                corner_count(bad), moved.size());
    assert_true(moved.size() >= 5);
    CalibrationOptions plain, fixed;
    plain.drop_gross_errors = false;
    fixed.outlier_px = 1.0;
    const Fit c = fit(clean.observations, clean, CalibrationOptions(), "clean, default");
    const Fit p = fit(bad, clean, plain, "locked, --outliers none");
    const Fit x = fit(bad, clean, fixed, "locked, --outliers 1.0");
    const Fit d = fit(bad, clean, CalibrationOptions(), "locked, default");
    assert_true(p.result.rms_px > 1.5 * x.result.rms_px);  // the locked corners matter
    within("rms (px)", d.result.rms_px, x.result.rms_px, 1.02);
    within("true corners mean (px)", d.eval.true_pose_px.mean, x.eval.true_pose_px.mean, 1.05);
    within("true corners max (px)", d.eval.true_pose_px.max, x.eval.true_pose_px.max, 1.05);
    within("directions <= 85 deg mean (px)", d.eval.directions_85deg_px.mean, x.eval.directions_85deg_px.mean, 1.05);
    within("directions <= 85 deg max (px)", d.eval.directions_85deg_px.max, x.eval.directions_85deg_px.max, 1.05);
    within("true corners mean vs clean (px)", d.eval.true_pose_px.mean, c.eval.true_pose_px.mean, 1.1);
    const CornerSet dropped = dropped_set(d.result);
    size_t hit = 0;
    for (const auto& k : dropped) hit += moved.count(k);
    std::printf("    dropped %zu: %zu of the %zu locked, %zu others (--outliers 1.0 dropped %zu)\n", dropped.size(),
                hit, moved.size(), dropped.size() - hit, dropped_set(x.result).size());
    assert_int_equal(hit, moved.size());
    assert_true(dropped.size() - hit <= 1);
}

// Most corners wrong: not dropped wholesale, refused. 30 % moved: more
// above the threshold than can be gross errors; 80 %: the robust sigma
// itself is a sizeable part of the chart's squares in the image.
void test_mostly_wrong_corners_are_refused(void**)
{
    const SynthResult clean = session("fisheye185", 2);
    for (const auto& [fraction, why] : {std::pair<double, const char*>{0.3, "cannot all be gross errors"},
                                        {0.8, "most corners are not where the chart's are"}}) {
        Observations bad = clean.observations;
        const CornerSet moved = corrupt(bad, fraction, 5, random_move);
        std::string message;
        try {
            calibrate(bad, CalibrationOptions());
        } catch (const std::runtime_error& e) {
            message = e.what();
        }
        std::printf("  %zu of %zu corners moved: %s\n", moved.size(), corner_count(bad), message.c_str());
        assert_true(message.find(why) != std::string::npos);
        CalibrationOptions plain;  // --outliers none: fitted as they are
        plain.drop_gross_errors = false;
        assert_true(dropped_set(calibrate(bad, plain)).empty());
    }
}

// Through the axcam program: the summary line counts the dropped corners and
// names their views; --outliers none keeps them (and says nothing).
void test_cli_names_the_views(void**)
{
    TempDir dir("axcam-gross");
    const std::string session = dir.file("session");
    assert_int_equal(run_axcam("synth --seed 4 --views 20 -o " + session).status, 0);
    Observations obs = read_observations(session + "/observations.json");
    std::mt19937_64 rng(2);
    for (size_t i = 0; i < 4; ++i) random_move(obs.views[3], 10 * i + 5, rng);
    for (size_t i = 0; i < 2; ++i) random_move(obs.views[11], 7 * i + 2, rng);
    write_observations(dir.file("bad.json"), obs);
    const Run r = run_axcam_logged("calibrate " + dir.file("bad.json") + " -o " + dir.file("cam.axc"));
    assert_int_equal(r.status, 0);
    const std::string line = "corners dropped as gross errors";
    const std::string views = ": " + obs.views[3].name + " (4), " + obs.views[11].name + " (2)\n";
    assert_true(r.out.find("calibrate: 6 " + line) != std::string::npos);
    assert_true(r.out.find(views) != std::string::npos);
    const Run none = run_axcam("calibrate " + dir.file("bad.json") + " --outliers none -o " + dir.file("cam2.axc"));
    assert_int_equal(none.status, 0);
    assert_true(none.out.find(line) == std::string::npos);
}

}  // namespace

int main()
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_threshold_kernel),
        cmocka_unit_test(test_random_gross_errors),
        cmocka_unit_test(test_clean_sessions_keep_every_corner),
        cmocka_unit_test(test_edge_locked_corners),
        cmocka_unit_test(test_mostly_wrong_corners_are_refused),
        cmocka_unit_test(test_cli_names_the_views),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
