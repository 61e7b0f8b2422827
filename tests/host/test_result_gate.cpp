// test_result_gate.cpp — the result gate (calib/result_gate.hpp): the corners'
// noise level against the synthetic truth, each of the four tests triggered
// on constructed inputs, and `axcam calibrate` refusing a garbage model
// (--centre 0,0 on a good session) unless --force.
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "calib/corner_noise.hpp"
#include "calib/result_gate.hpp"
#include "core/format.hpp"
#include "core/model_math.hpp"
#include "core/rng.hpp"
#include "io/json_io.hpp"
#include "sim/synth.hpp"
#include "support/run_axcam.hpp"

// CMocka last: its macros (fail, ...) clash with the C++ library.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>

#include "support/temp_dir.hpp"
}
#include "support/host_asserts.hpp"

using namespace axcam;
namespace fs = std::filesystem;

namespace {

// ---- constructed inputs -------------------------------------------------------------

// Twelve views of a 14 x 10 corner grid (3 cm pitch) on a 1280 x 960 image,
// three at each of four places: each a smooth map of the chart (an offset, a
// scale, a quadratic bend) plus Gaussian noise of sigma px on u and v. The
// views reach out to about 700 px from the image centre.
Observations grid_session(double sigma, uint64_t seed = 7)
{
    Observations obs;
    obs.image_width = 1280;
    obs.image_height = 960;
    Rng rng(seed);
    const double origin[4][2] = {{60, 90}, {380, 300}, {420, 90}, {60, 400}};
    for (int k = 0; k < 12; ++k) {
        const double* at = origin[k % 4];
        View view{"view_" + std::to_string(k), {}};
        for (int j = 0; j < 10; ++j)
            for (int i = 0; i < 14; ++i) {
                Corner c;
                c.X = 0.03 * i;
                c.Y = 0.03 * j;
                c.u = at[0] + 55 * i + 0.4 * i * j + 0.3 * j * j + sigma * rng.normal();
                c.v = at[1] + 48 * j - 0.5 * i * i + 0.2 * i * j + sigma * rng.normal();
                view.corners.push_back(c);
            }
        obs.views.push_back(view);
    }
    return obs;
}

// A central camera for grid_session's image: identity sensor, principal
// point (cx, cy), f = f0 + f2 t^2 (t = rho / 500 px). f2 < 0: the incidence
// angle grows everywhere; f2 > 0: it turns back at t = sqrt(f0 / f2).
axc_params camera(double cx, double cy, double f0, double f2, double rho_max)
{
    axc_params p;
    axc_params_defaults(&p, 1280, 960, cx, cy);
    const double c[2] = {f0, f2};
    set_radial_poly(p.distortion, {0, 2}, c);
    p.rho_ref = 500;
    p.rho_max = rho_max;
    return p;
}

axc_params good_camera() { return camera(640, 480, 600, -200, 2000); }

bool has_reason(const GateVerdict& v, const std::string& text)
{
    for (const std::string& r : v.reasons)
        if (r.find(text) != std::string::npos) return true;
    return false;
}

void print(const char* what, const GateVerdict& v)
{
    std::printf("  %s: noise %.4f px, data radius %.1f px, %zu reason(s)\n", what, v.noise.sigma_px,
                v.data_radius_px, v.reasons.size());
    for (const std::string& r : v.reasons) std::printf("    %s\n", r.c_str());
}

// ---- the corners' noise level --------------------------------------------------------

// axcam synth --noise S (36 views): the estimate within 15 % of S for
// S = 0.1 .. 1 px (measured: within 6 %), and near 0 without noise, for the
// 185-degree fisheye and the 16 mm full-frame lens.
void test_noise_estimate_matches_synthetic_truth(void**)
{
    for (const char* lens : {"fisheye185", "fullframe16mm"})
        for (double sigma : {0.0, 0.1, 0.3, 1.0}) {
            SynthOptions o;
            o.lens = lens;
            o.noise_px = sigma;
            o.heldout_views = 0;
            o.test_points_per_depth = 0;
            const NoiseEstimate e = estimate_corner_noise(synthesize(o).observations);
            std::printf("  %s, noise %.1f px: estimate %.4f px from %zu fits\n", lens, sigma, e.sigma_px, e.fits);
            assert_true(e.estimated());
            assert_above(double(e.fits), 2000);
            if (sigma == 0)
                assert_below(e.sigma_px, 0.02);
            else
                assert_near(e.sigma_px / sigma, 1.0, 0.15);
        }
}

// The same on constructed grids (a quadratic map: the local fits are exact).
void test_noise_estimate_on_constructed_grids(void**)
{
    for (double sigma : {0.05, 0.5, 2.0}) {
        const NoiseEstimate e = estimate_corner_noise(grid_session(sigma));
        std::printf("  constructed, noise %.2f px: estimate %.4f px from %zu fits\n", sigma, e.sigma_px, e.fits);
        assert_near(e.sigma_px / sigma, 1.0, 0.12);
    }
}

// No grid of corners (dense correspondences), or too few corners with their
// 3 x 3 neighbours: no estimate, and the reason.
void test_noise_estimate_not_possible(void**)
{
    SynthOptions o;
    o.views = 4;
    o.heldout_views = 0;
    o.test_points_per_depth = 0;
    const NoiseEstimate dense = estimate_corner_noise(synthesize_dense(synthesize(o), o, 64, 2e-5));
    assert_false(dense.estimated());
    assert_true(std::isnan(dense.sigma_px));
    assert_true(dense.why_not.find("grid of corners") != std::string::npos);

    Observations small = grid_session(0.5);
    for (View& v : small.views) v.corners.resize(3 + 14 * 2);  // rows 0-1 and 3 corners of row 2: no full 3 x 3
    const NoiseEstimate few = estimate_corner_noise(small);
    assert_false(few.estimated());
    assert_true(few.why_not.find("30 needed") != std::string::npos);
}

// ---- the four tests on constructed inputs ---------------------------------------------

void test_good_calibration_passes(void**)
{
    const GateVerdict v = judge_calibration(good_camera(), grid_session(0.5), 0.7);
    print("good", v);
    assert_true(v.passed());
    assert_true(v.notes.empty());
    assert_above(v.data_radius_px, 650);
    assert_below(v.data_radius_px, 750);
}

// 1. RMS far above the noise level: above 10 times it and 2 px (5 px for the
// linear start alone).
void test_rms_far_above_the_noise_fails(void**)
{
    const Observations obs = grid_session(0.5);
    const GateVerdict bad = judge_calibration(good_camera(), obs, 174.2);
    print("RMS 174.2 px", bad);
    assert_int_equal(bad.reasons.size(), 1);
    assert_true(has_reason(bad, "RMS 174.2 px is "));
    assert_true(has_reason(bad, " times the corners' noise level " + fmt("%.2f", bad.noise.sigma_px) + " px"));
    assert_true(judge_calibration(good_camera(), obs, 4.0).passed());    // 8 times
    assert_false(judge_calibration(good_camera(), obs, 6.0).passed());   // 12 times
    // Near noise-free corners: model error up to 2 px passes.
    const Observations clean = grid_session(0.05);
    assert_true(judge_calibration(good_camera(), clean, 1.9).passed());  // 38 times, under 2 px
    assert_false(judge_calibration(good_camera(), clean, 2.5).passed());
    CalibrationOptions linear;
    linear.refine = false;
    assert_true(judge_calibration(good_camera(), clean, 4.5, gate_limits(linear)).passed());
    assert_false(judge_calibration(good_camera(), clean, 5.5, gate_limits(linear)).passed());
    // Without a noise estimate the RMS is not judged, and a note says so.
    Observations few = obs;
    for (View& v : few.views) v.corners.resize(20);
    const GateVerdict unjudged = judge_calibration(good_camera(), few, 174.2);
    assert_true(unjudged.passed());
    assert_int_equal(unjudged.notes.size(), 1);
    assert_true(unjudged.notes[0].find("RMS not judged") != std::string::npos);
}

// 2. The principal point outside the image (its edges: pixel centres -0.5 .. W - 0.5).
void test_principal_point_outside_fails(void**)
{
    const Observations obs = grid_session(0.5);
    const GateVerdict v = judge_calibration(camera(-12, 3, 600, -200, 5000), obs, 0.7);
    print("principal point", v);
    assert_int_equal(v.reasons.size(), 1);
    assert_true(has_reason(v, "principal point (-12.0, 3.0) lies outside the 1280x960 image"));
    assert_false(judge_calibration(camera(640, 961, 600, -200, 5000), obs, 0.7).passed());
    assert_true(judge_calibration(camera(-0.5, 959.5, 600, -200, 5000), obs, 0.7).passed());
}

// 3. f turning back (f - rho f' = 600 (1 - t^2): at rho = 500 px) inside the data.
void test_turning_point_inside_the_data_fails(void**)
{
    const Observations obs = grid_session(0.5);
    const GateVerdict v = judge_calibration(camera(640, 480, 600, 600, 2000), obs, 0.7);
    print("turning point", v);
    assert_int_equal(v.reasons.size(), 1);  // the valid radius it causes is not a second reason
    assert_true(has_reason(v, "the distortion function turns back at rho = 500.0 px, inside the data (up to " +
                                  fmt("%.1f", v.data_radius_px) + " px)"));
    // Beyond the data it is harmless: the same f with rho_ref 900 px turns at 900 px.
    axc_params far = camera(640, 480, 600, 600, 2000);
    far.rho_ref = 900;
    assert_true(judge_calibration(far, obs, 0.7).passed());
}

// 4. A valid radius (here rho_max) smaller than the data's extent.
void test_valid_radius_below_the_data_fails(void**)
{
    const Observations obs = grid_session(0.5);
    const GateVerdict v = judge_calibration(camera(640, 480, 600, -200, 300), obs, 0.7);
    print("valid radius", v);
    assert_int_equal(v.reasons.size(), 1);
    assert_true(has_reason(v, "valid radius 300.0 px is smaller than the data's extent " +
                                  fmt("%.1f", v.data_radius_px) + " px"));
}

// used_observations: the used views, without the outliers the fit left out;
// corners the model cannot project stay.
void test_used_observations(void**)
{
    CalibrationResult r;
    r.params = camera(640, 480, 600, -200, 700);  // valid to 73 deg off the axis
    const Intrinsics<double> m = intrinsics_from_params(r.params);
    Observations obs;
    obs.image_width = 1280;
    obs.image_height = 960;
    for (int k = 0; k < 2; ++k) {
        Pose pose;
        pose.t = {-0.2, -0.15, 0.5};
        View view{"v" + std::to_string(k), {}};
        for (int i = 0; i < 5; ++i) {
            Corner c{0.1 * i, 0.05 * i, 0, 0};
            double P[3], uv[2];
            pose.chart_to_camera(c.X, c.Y, P);
            assert_true(project_point(m, P, uv));
            c.u = uv[0] + (i == 2 ? 5.0 : 0.1);  // corner 2: 5 px off, an outlier at 2 px
            c.v = uv[1];
            view.corners.push_back(c);
        }
        view.corners.push_back(Corner{10, 0, 1270, 480});  // 87 deg off the axis: not projected
        obs.views.push_back(view);
        r.poses.push_back(pose);
    }
    r.view_used = {true, false};
    const Observations used = used_observations(obs, r, 2.0);
    assert_int_equal(used.views.size(), 1);
    assert_string_equal(used.views[0].name.c_str(), "v0");
    assert_int_equal(used.views[0].corners.size(), 5);  // the outlier out, the unprojectable corner in
    assert_int_equal(used_observations(obs, r, 0).views[0].corners.size(), 6);
}

// ---- axcam calibrate ----------------------------------------------------------------


Run run(const std::string& args) { return run_axcam(args); }

bool contains(const Run& r, const std::string& s) { return r.out.find(s) != std::string::npos; }

// --centre 0,0 on a good session (seed 3) converges to RMS ~174 px for the
// forced non-central model (the default's search finds a good one): exit 1,
// the reasons, nothing written; with --force written, the reasons as
// warnings in the report; the same session with the image centre passes.
void test_calibrate_refuses_a_garbage_model(void**)
{
    const TempDir d;
    assert_int_equal(run("synth --seed 3 -o " + d.file("s")).status, 0);
    const std::string obs = d.file("s/observations.json");
    Run r = run("calibrate " + obs + " --model noncentral --centre 0,0 -o " + d.file("bad.axc") + " --report " +
                d.file("bad.json"));
    std::printf("%s", r.out.c_str());
    assert_int_equal(r.status, 1);
    assert_true(contains(r, "calibrate: failed: RMS "));
    assert_true(contains(r, " times the corners' noise level 0.3"));
    assert_true(contains(r, "use --force to write it anyway"));
    assert_false(fs::exists(d.file("bad.axc")));
    assert_false(fs::exists(d.file("bad.json")));

    r = run("calibrate " + obs + " --model noncentral --centre 0,0 --force -o " + d.file("bad.axc") + " --report " +
            d.file("bad.json"));
    assert_int_equal(r.status, 0);
    assert_true(contains(r, "calibrate: warning: RMS "));
    assert_true(fs::exists(d.file("bad.axc")));
    const nlohmann::json rep = nlohmann::json::parse(read_text_file(d.file("bad.json")));
    bool recorded = false;
    for (const auto& w : rep["warnings"]) recorded |= w.get<std::string>().find("times the corners' noise level") != std::string::npos;
    assert_true(recorded);

    r = run("calibrate " + obs + " -o " + d.file("good.axc"));
    assert_int_equal(r.status, 0);
    assert_true(contains(r, "calibrate: corners' noise level 0."));
    assert_false(contains(r, "failed"));
    assert_true(fs::exists(d.file("good.axc")));

    // The linear start alone: the same garbage, refused; the right start passes.
    r = run("calibrate " + obs + " --linear-only --centre 0,0 -o " + d.file("lin.axc"));
    assert_int_equal(r.status, 1);
    assert_false(fs::exists(d.file("lin.axc")));
    assert_int_equal(run("calibrate " + obs + " --linear-only -o " + d.file("lin.axc")).status, 0);
    // --force takes no value.
    assert_int_equal(run("calibrate " + obs + " --force=yes -o " + d.file("x.axc")).status, 2);
}

}  // namespace

int main()
{
    const CMUnitTest tests[] = {
        cmocka_unit_test(test_noise_estimate_matches_synthetic_truth),
        cmocka_unit_test(test_noise_estimate_on_constructed_grids),
        cmocka_unit_test(test_noise_estimate_not_possible),
        cmocka_unit_test(test_good_calibration_passes),
        cmocka_unit_test(test_rms_far_above_the_noise_fails),
        cmocka_unit_test(test_principal_point_outside_fails),
        cmocka_unit_test(test_turning_point_inside_the_data_fails),
        cmocka_unit_test(test_valid_radius_below_the_data_fails),
        cmocka_unit_test(test_used_observations),
        cmocka_unit_test(test_calibrate_refuses_a_garbage_model),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
