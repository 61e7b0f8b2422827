// test_eval.cpp — axcam eval measures what it can and says what it could not:
// a statistic over nothing is n/a (null in --json) with its count, a camera
// that projects none of the truth's points is a failed run (exit 1, nothing
// written), a partial measurement is said to be one, and --report must be a
// calibration report (the file named otherwise). Also axcam report on data
// that give no residual.
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <nlohmann/json.hpp>

#include "axcam.h"
#include "io/json_io.hpp"
#include "report/eval.hpp"
#include "support/run_axcam.hpp"

// CMocka last: its macros (fail, ...) clash with the C++ library.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}

using namespace axcam;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string dir;  // this run's own folder (mkdtemp), removed at the end

std::string at(const std::string& name) { return dir + "/" + name; }

Run run(const std::string& args) { return run_axcam_logged(args); }

bool contains(const Run& r, const std::string& s) { return r.out.find(s) != std::string::npos; }

json read_json(const std::string& path)
{
    std::ifstream in(path);
    return json::parse(in);
}

void write_json(const std::string& path, const json& j) { std::ofstream(path) << j.dump(1); }

// cam.axc with another rho_max: the same model, valid to that radius only.
void camera_with_rho_max(const std::string& from, const std::string& to, double rho_max)
{
    axc_params p;
    assert_int_equal(axc_params_read_file(&p, from.c_str()), AXC_OK);
    p.rho_max = rho_max;
    assert_int_equal(axc_params_write_file(&p, to.c_str()), AXC_OK);
}

// A 12-view session with its calibration (cam.axc, rep.json), the camera valid
// to 1.5 px (tiny.axc, nothing projects) and to 500 px (half.axc, part does).
int setup(void**)
{
    std::string t = (fs::temp_directory_path() / "axcam_eval_XXXXXX").string();
    if (!mkdtemp(t.data())) return -1;
    dir = t;
    if (run("synth --views 12 --seed 4 -o " + at("s")).status != 0) return -1;
    if (run("calibrate " + at("s/observations.json") + " -o " + at("cam.axc") + " --report " + at("rep.json"))
            .status != 0)
        return -1;
    camera_with_rho_max(at("cam.axc"), at("tiny.axc"), 1.5);
    camera_with_rho_max(at("cam.axc"), at("half.axc"), 500);
    return 0;
}

int teardown(void**)
{
    fs::remove_all(dir);
    return 0;
}

// A camera valid to 1.5 px projects none of the truth's points: every
// statistic over them is n/a with its count, the run fails and writes nothing.
void test_nothing_measured(void**)
{
    for (const std::string& report : {std::string(), " --report " + at("rep.json")}) {
        const Run r = run("eval " + at("tiny.axc") + " --truth " + at("s") + report + " --json " + at("e.json"));
        assert_int_equal(r.status, 1);
        assert_true(contains(r, "nothing could be measured: the camera projects none of the"));
        assert_true(contains(r, "valid radius 1.5 px"));
        assert_true(contains(r, "n/a        n/a   (0 of 500 points projected)"));
        assert_true(contains(r, "(0 of 12 views re-posed, 0 of "));
        assert_true(contains(r, "ratio of means n/a"));
        assert_false(contains(r, "0.000      0.000"));
        assert_false(fs::exists(at("e.json")));
    }
}

// The same through evaluate(): no sample, no number.
void test_evaluate_over_nothing(void**)
{
    axc_params tiny, cam;
    assert_int_equal(axc_params_read_file(&tiny, at("tiny.axc").c_str()), AXC_OK);
    assert_int_equal(axc_params_read_file(&cam, at("cam.axc").c_str()), AXC_OK);
    const Truth truth = read_truth(at("s"));
    const Observations obs = read_observations(at("s/observations.json"));
    const Evaluation e = evaluate(tiny, truth, obs, {});
    assert_int_equal(e.true_pose_px.count, 0);
    assert_true(e.true_pose_px.failed > 0);
    assert_true(std::isnan(e.true_pose_px.mean) && std::isnan(e.true_pose_px.max) && std::isnan(e.true_pose_px.p90));
    for (const DepthStats& d : e.prediction) {
        assert_int_equal(d.error_px.count, 0);
        assert_true(std::isnan(d.error_px.mean));
    }
    assert_int_equal(e.heldout_posed, 0);
    assert_true(std::isnan(e.heldout_refit_px.mean));
    assert_true(measured_nothing(e, false));
    assert_true(e.curve_to_deg < 1);  // the fitted field of view ends at 0.1 deg
    assert_false(measured_nothing(evaluate(cam, truth, obs, {}), false));
    assert_true(std::isnan(error_stats({}).mean));
}

// Valid to 500 px: the rows count what they measured, and the run says it is partial.
void test_partial_measurement(void**)
{
    const Run r = run("eval " + at("half.axc") + " --truth " + at("s") + " --report " + at("rep.json") + " --json " +
                      at("e.json"));
    assert_int_equal(r.status, 0);
    assert_true(contains(r, "eval: warning: partial measurement"));
    assert_true(contains(r, " of 500 points projected)"));
    assert_true(contains(r, "the fitted field of view ends there"));
    const json e = read_json(at("e.json"));
    const json& t = e["true_pose_px"];
    assert_true(t["count"].get<int>() > 0 && t["failed"].get<int>() > 0);
    assert_true(e["partial"].get<std::string>().find("true corners") != std::string::npos);
    assert_true(e["distortion_curve_px"]["to_deg"].get<double>() < e["distortion_curve_px"]["true_field_deg"].get<double>());
    fs::remove(at("e.json"));
    // the good camera: every row complete
    const Run g = run("eval " + at("cam.axc") + " --truth " + at("s") + " --report " + at("rep.json") + " --json " +
                      at("e.json"));
    assert_int_equal(g.status, 0);
    assert_false(contains(g, "partial"));
    assert_false(contains(g, "n/a"));
    assert_true(read_json(at("e.json"))["partial"].is_null());
}

// No test point at 0.3 m: that row is n/a (0 points), null in the JSON, the rest measured.
void test_empty_statistic_is_null(void**)
{
    fs::create_directories(at("s03"));
    for (const char* f : {"observations.json", "truth.json"}) fs::copy_file(at("s/") + f, at("s03/") + f);
    json points = read_json(at("s/test_points.json"));
    json kept = json::array();
    for (const json& p : points["points"])
        if (p["direction"].get<bool>() || p["depth_m"].get<double>() != 0.3) kept.push_back(p);
    points["points"] = kept;
    write_json(at("s03/test_points.json"), points);
    const Run r = run("eval " + at("cam.axc") + " --truth " + at("s03") + " --json " + at("e03.json"));
    assert_int_equal(r.status, 0);
    assert_true(contains(r, "prediction at 0.3 m                   n/a        n/a   (0 points)"));
    const json e = read_json(at("e03.json"));
    const json& p03 = e["prediction_px"]["0.3"];
    assert_true(p03["mean"].is_null() && p03["max"].is_null() && p03["p90"].is_null());
    assert_int_equal(p03["count"].get<int>(), 0);
    assert_true(e["prediction_px"]["1"]["mean"].is_number());
}

// --report must be a calibration report; every error about it names the file.
void test_bad_report(void**)
{
    const std::string eval = "eval " + at("cam.axc") + " --truth " + at("s") + " --report ";
    Run r = run(eval + at("s/observations.json"));
    assert_int_equal(r.status, 1);
    assert_true(contains(r, at("s/observations.json") + ": not a calibration report"));
    assert_true(contains(r, "views[0] has no \"used\""));
    r = run(eval + at("missing.json"));
    assert_int_equal(r.status, 1);
    assert_true(contains(r, at("missing.json") + ": cannot open"));
    std::ofstream(at("broken.json")) << "{\"views\": [";
    r = run(eval + at("broken.json"));
    assert_int_equal(r.status, 1);
    assert_true(contains(r, at("broken.json") + ": invalid JSON"));
    r = run(eval + at("s"));
    assert_int_equal(r.status, 1);
    assert_true(contains(r, at("s") + ": a folder"));
    write_json(at("list.json"), json::array());
    r = run(eval + at("list.json"));
    assert_int_equal(r.status, 1);
    assert_true(contains(r, at("list.json") + ": not a calibration report (axcam calibrate --report writes one): no \"views\""));

    const json rep = read_json(at("rep.json"));
    json bad = rep;
    bad["views"][2]["pose"]["R"].erase(0);
    write_json(at("r8.json"), bad);
    r = run(eval + at("r8.json"));
    assert_int_equal(r.status, 1);
    assert_true(contains(r, at("r8.json") + ": views[2].pose.R: expected 9 numbers"));
    bad = rep;
    bad["views"][1].erase("pose");
    write_json(at("nopose.json"), bad);
    r = run(eval + at("nopose.json"));
    assert_int_equal(r.status, 1);
    assert_true(contains(r, at("nopose.json") + ": not a calibration report (axcam calibrate --report writes one): "
                                                "views[1] is used but has no \"pose\""));
    bad = rep;
    for (json& v : bad["views"]) v["name"] = "other_" + v["name"].get<std::string>();
    write_json(at("other.json"), bad);
    r = run(eval + at("other.json"));
    assert_int_equal(r.status, 1);
    assert_true(contains(r, at("other.json") + ": none of its 12 posed views is a view of " + at("s")));
    // half the views in the report: the pose rows count them
    bad = rep;
    bad["views"].erase(bad["views"].begin() + 6, bad["views"].end());
    write_json(at("six.json"), bad);
    r = run(eval + at("six.json"));
    assert_int_equal(r.status, 0);
    assert_true(contains(r, "(6 of 12 views in the report)"));
    assert_true(contains(r, "partial measurement: not every point or view could be measured for: chart poses"));
}

// axcam report on a camera that poses no view: exit 1, why, no file.
void test_report_nothing_measured(void**)
{
    Run r = run("report " + at("tiny.axc") + " " + at("s/observations.json") + " -o " + at("rep_tiny"));
    assert_int_equal(r.status, 1);
    assert_true(contains(r, "axcam report: nothing could be measured: no view could be posed for the camera: 0 of "));
    assert_true(contains(r, "corners lie inside its valid radius (1.5 px"));
    assert_false(contains(r, "RMS 0.0000"));
    assert_false(fs::exists(at("rep_tiny")));
    // part of the views posed: a report, flagged
    r = run("report " + at("half.axc") + " " + at("s/observations.json") + " -o " + at("rep_half"));
    assert_int_equal(r.status, 0);
    assert_true(contains(r, "FLAG unposed_views: "));
    assert_true(contains(r, " of 12 view(s) could not be posed for the camera"));
}

// A coverage ring that lies outside the image has no area to cover: its
// fraction is null (n/a in summary.txt), not 0 %. A 16 mm lens sees 90 deg
// in its corners; the camera stated valid to 3000 px reaches far beyond.
void test_ring_outside_image(void**)
{
    assert_int_equal(run("synth --lens fullframe16mm --views 12 --seed 4 -o " + at("ff")).status, 0);
    assert_int_equal(run("calibrate " + at("ff/observations.json") + " -o " + at("ff.axc")).status, 0);
    camera_with_rho_max(at("ff.axc"), at("wide.axc"), 3000);
    const Run r = run("report " + at("wide.axc") + " " + at("ff/observations.json") + " -o " + at("rep_wide"));
    assert_int_equal(r.status, 0);
    const json rings = read_json(at("rep_wide/report.json"))["coverage"]["rings"];
    int outside = 0;
    for (const json& ring : rings) {
        if (!ring["area_fraction"].is_null()) continue;
        ++outside;
        assert_int_equal(ring["corners"].get<int>(), 0);
    }
    assert_true(outside > 0);
    std::ifstream in(at("rep_wide/summary.txt"));
    const std::string summary((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    assert_true(summary.find("n/a (the ring lies outside the image)") != std::string::npos);
}

}  // namespace

int main()
{
    const CMUnitTest tests[] = {
        cmocka_unit_test(test_nothing_measured),      cmocka_unit_test(test_evaluate_over_nothing),
        cmocka_unit_test(test_partial_measurement),   cmocka_unit_test(test_empty_statistic_is_null),
        cmocka_unit_test(test_bad_report),            cmocka_unit_test(test_report_nothing_measured),
        cmocka_unit_test(test_ring_outside_image),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
