// test_rig_eval.cpp — the array test (report/rig_eval.hpp) on rigs built
// here: true cameras in a ring or a row, chart corners projected exactly.
// With the true cameras every prediction is exact; a camera turned by 1 deg
// mispredicts by its lens's slope times 1 deg; a corner seen by two cameras
// gives no prediction; nearly parallel rays are lost, and counted. Also the
// rig's poses against the truth, and a calibrated camera's pose convention.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "axcam.h"
#include "report/rig_eval.hpp"
#include "sim/truth_lens.hpp"
#include "support/run_axcam.hpp"

// CMocka last: its macros (fail, ...) clash with the C++ library.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}

#include "support/temp_dir.hpp"  // uses CMocka's fail_msg

using namespace axcam;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const double kDeg = M_PI / 180;

// Rotation about the camera's y axis (down): a turn to the right.
Pose yaw(double angle)
{
    Pose p;
    p.R = {std::cos(angle), 0, std::sin(angle), 0, 1, 0, -std::sin(angle), 0, std::cos(angle)};
    return p;
}

// a * b (rotations and translations composed: X -> a (b X)).
Pose compose(const Pose& a, const Pose& b)
{
    Pose c;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            c.R[3 * i + j] = 0;
            for (int k = 0; k < 3; ++k) c.R[3 * i + j] += a.R[3 * i + k] * b.R[3 * k + j];
        }
        c.t[i] = a.t[i];
        for (int k = 0; k < 3; ++k) c.t[i] += a.R[3 * i + k] * b.t[k];
    }
    return c;
}

Pose translated(Pose p, double x, double y, double z)
{
    p.t[0] += x, p.t[1] += y, p.t[2] += z;
    return p;
}

// n cameras looking out of a ring of radius r; camera 0's frame is the rig frame.
std::vector<Pose> ring(int n, double r)
{
    std::vector<Pose> poses;
    for (int k = 0; k < n; ++k) {
        const Pose turn = yaw(2 * M_PI * k / n);
        poses.push_back(compose(translated(Pose{}, 0, 0, -r), compose(turn, translated(Pose{}, 0, 0, r))));
    }
    return poses;
}

// n cameras side by side along x, looking forward, baseline b.
std::vector<Pose> row(int n, double b)
{
    std::vector<Pose> poses;
    for (int k = 0; k < n; ++k) poses.push_back(translated(Pose{}, b * k, 0, 0));
    return poses;
}

struct Rig {
    TruthLens lens = make_truth_lens("fisheye185");
    std::vector<std::unique_ptr<TrueCamera>> owned;
    std::vector<const ArrayCamera*> cameras;

    explicit Rig(const std::vector<Pose>& poses)
    {
        for (const Pose& p : poses) {
            owned.push_back(std::make_unique<TrueCamera>(lens, p));
            cameras.push_back(owned.back().get());
        }
    }
};

// A 10 x 8 chart of 30 mm squares, chart -> rig: facing the way `towards`
// looks, its centre `distance` m ahead of it, shifted by (dx, dy).
Pose chart_before(const Pose& towards, double distance, double dx = 0, double dy = 0)
{
    return compose(towards, translated(Pose{}, dx - 0.135, dy - 0.105, distance));
}

// Camera k's view `name` of the chart at chart_to_rig: every corner the
// camera sees inside its image, at its exact pixel.
View view_of(const ArrayCamera& camera, const TruthLens& lens, const Pose& chart_to_rig, const std::string& name)
{
    View v{name, {}};
    for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 10; ++i) {
            Corner c;
            c.X = 0.03 * i, c.Y = 0.03 * j;
            double P[3], uv[2];
            chart_to_rig.chart_to_camera(c.X, c.Y, P);
            const float Pf[3] = {float(P[0]), float(P[1]), float(P[2])};
            if (!camera.project(Pf, uv) || uv[0] < 0 || uv[1] < 0 || uv[0] > lens.image_width - 1 ||
                uv[1] > lens.image_height - 1)
                continue;
            c.u = uv[0], c.v = uv[1];
            v.corners.push_back(c);
        }
    return v;
}

// Each camera's observations of the charts (set_000, ...).
std::vector<Observations> observe(const Rig& rig, const std::vector<Pose>& charts)
{
    std::vector<Observations> test(rig.cameras.size());
    for (size_t k = 0; k < test.size(); ++k) {
        test[k].image_width = rig.lens.image_width, test[k].image_height = rig.lens.image_height;
        for (size_t s = 0; s < charts.size(); ++s) {
            const View v = view_of(*rig.cameras[k], rig.lens, charts[s], "set_" + std::to_string(s));
            if (!v.corners.empty()) test[k].views.push_back(v);
        }
    }
    return test;
}

// Charts all round a 6-camera ring, between neighbours and before each camera.
std::vector<Pose> charts_round(const std::vector<Pose>& cameras)
{
    std::vector<Pose> charts;
    for (size_t k = 0; k < cameras.size(); ++k) {
        charts.push_back(chart_before(cameras[k], 0.5, 0.1, 0.05));
        charts.push_back(chart_before(compose(cameras[k], yaw(30 * kDeg)), 0.7));
    }
    return charts;
}

// ---- the tests ---------------------------------------------------------------------

// True cameras, exact corners: every prediction is right (float triangulation
// only), none lost, and the counts add up over the pairs.
void test_true_cameras_predict_exactly(void**)
{
    const std::vector<Pose> poses = ring(6, 0.1);
    const Rig rig(poses);
    const ArrayTest t = array_test(rig.cameras, observe(rig, charts_round(poses)), ring_neighbours(6));
    std::printf("%d sets, %d corners, %d predictions, max %.2e px\n", t.sets, t.corners, t.all.px.count, t.all.px.max);
    assert_true(t.sets >= 6);
    assert_true(t.corners > 300);
    assert_true(t.all.px.count > 1000);
    assert_int_equal(t.all.lost(), 0);
    assert_true(t.all.px.max < 1e-3);
    assert_true(t.all.under_1px_pct == 100 && t.all.over_5px_pct == 0);
    int sum = 0;
    for (const PairErrors& p : t.pairs) sum += p.errors.px.count;
    assert_int_equal(sum, t.all.px.count);
    assert_int_equal(int(t.pairs.size()), 6);
}

// A row of three cameras, pair (0, 1) triangulating, camera 2 predicting a
// chart 1 m before it: turned by 1 deg, camera 2 mispredicts by the lens's
// slope near the axis times 1 deg (685 px/rad: 12 px).
void test_turned_camera_mispredicts_by_its_angle(void**)
{
    const std::vector<Pose> truth = row(3, 0.1);
    const Rig exact(truth);
    const std::vector<Observations> test = observe(exact, {chart_before(truth[2], 1.0)});
    std::vector<Pose> turned = truth;
    turned[2] = compose(truth[2], yaw(1 * kDeg));
    const Rig wrong(turned);
    const ArrayTest t = array_test(wrong.cameras, test, {{0, 1}});
    const TruthModel lens(exact.lens);
    const double expected = (lens.radius_px(0.01) / 0.01) * 1 * kDeg;
    std::printf("%d predictions, mean %.3f px (expected %.3f), max %.3f\n", t.all.px.count, t.all.px.mean, expected,
                t.all.px.max);
    assert_int_equal(t.all.px.count, 80);
    assert_int_equal(t.all.lost(), 0);
    assert_true(std::fabs(t.all.px.mean - expected) < 0.05 * expected);
    assert_true(t.all.px.max < 1.1 * expected);
    assert_true(t.all.over_5px_pct == 100);
    // the same with the true pose: nothing to mispredict
    assert_true(array_test(exact.cameras, test, {{0, 1}}).all.px.max < 1e-3);
}

// A camera moved 5 mm sideways mispredicts a point 1 m away by about
// slope * 5 mm / 1 m (3.4 px) when it predicts, and misplaces the point when
// it triangulates.
void test_moved_camera_mispredicts_by_its_shift(void**)
{
    const std::vector<Pose> truth = row(3, 0.1);
    const Rig exact(truth);
    const std::vector<Observations> test = observe(exact, {chart_before(truth[1], 1.0)});
    std::vector<Pose> moved = truth;
    moved[2] = translated(truth[2], 0.005, 0, 0);
    const Rig wrong(moved);
    const ArrayTest t = array_test(wrong.cameras, test, {{0, 1}, {1, 2}});
    const double expected = (TruthModel(exact.lens).radius_px(0.01) / 0.01) * 0.005;
    const ErrorStats& into_2 = t.pairs[0].errors.px;   // (0, 1) predicting camera 2
    const ErrorStats& from_2 = t.pairs[1].errors.px;   // (1, 2) predicting camera 0
    std::printf("into the moved camera %.3f px (expected about %.3f), from it %.3f\n", into_2.mean, expected,
                from_2.mean);
    assert_true(std::fabs(into_2.mean - expected) < 0.1 * expected);
    assert_true(from_2.mean > 0.5 * expected);
}

// A corner detected by two cameras only is not predicted, and is no loss:
// the statistics are over nothing (NaN), not 0.
void test_two_cameras_predict_nothing(void**)
{
    const std::vector<Pose> truth = row(3, 0.1);
    const Rig rig(truth);
    std::vector<Observations> test = observe(rig, {chart_before(truth[1], 1.0)});
    test[2].views.clear();
    const ArrayTest t = array_test(rig.cameras, test, {{0, 1}, {1, 2}});
    assert_int_equal(t.sets, 0);
    assert_int_equal(t.corners, 0);
    assert_int_equal(t.all.px.count, 0);
    assert_int_equal(t.all.lost(), 0);
    assert_true(std::isnan(t.all.px.mean) && std::isnan(t.all.px.max) && std::isnan(t.all.px.p90));
    assert_true(std::isnan(t.all.under_1px_pct) && std::isnan(t.all.over_5px_pct));
    // the set seen by three, but half its corners by two only
    test = observe(rig, {chart_before(truth[1], 1.0)});
    test[2].views[0].corners.resize(40);
    const ArrayTest half = array_test(rig.cameras, test, {{0, 1}});
    assert_int_equal(half.corners, 40);
    assert_int_equal(half.all.px.count, 40);
}

// Cameras 1 cm apart triangulating a chart 2 m away: rays 0.3 deg apart,
// below AXC_TRIANGULATION_MIN_ANGLE: every prediction lost, and said why;
// 1 mm apart (0.03 deg) the lines have no closest point in float: lost too.
// A corner seen by three cameras but by no neighbouring pair is counted.
void test_nearly_parallel_rays_are_lost(void**)
{
    for (const double baseline : {0.01, 0.001}) {
        std::vector<Pose> truth = row(3, baseline);
        truth[2] = translated(truth[2], 0.3, 0, 0);
        const Rig rig(truth);
        const std::vector<Observations> test = observe(rig, {chart_before(truth[0], 2.0)});
        const ArrayTest t = array_test(rig.cameras, test, {{0, 1}});
        assert_int_equal(t.corners, 80);
        assert_int_equal(t.all.px.count, 0);
        assert_int_equal(baseline == 0.01 ? t.all.near_parallel : t.all.degenerate, 80);
        assert_int_equal(t.all.lost(), 80);
        assert_int_equal(t.all.px.failed, 80);
        assert_int_equal(baseline == 0.01 ? t.pairs[0].errors.near_parallel : t.pairs[0].errors.degenerate, 80);
        assert_true(std::isnan(t.all.px.mean));
        // pair (1, 2) has a baseline: all predicted, and no corner is left without a pair
        const ArrayTest wide = array_test(rig.cameras, test, {{1, 2}});
        assert_int_equal(wide.all.px.count, 80);
        assert_int_equal(wide.all.lost(), 0);
        assert_int_equal(wide.corners_without_pair, 0);
        // no pair among the three: each corner is one without a pair
        assert_int_equal(array_test(rig.cameras, test, {}).corners_without_pair, 80);
    }
}

// Views are matched by name, corners by chart coordinates: order does not
// matter, and a set one camera alone has is no prediction.
void test_matching_by_name_and_chart_point(void**)
{
    const std::vector<Pose> poses = ring(6, 0.1);
    const Rig rig(poses);
    std::vector<Observations> test = observe(rig, charts_round(poses));
    const ArrayTest before = array_test(rig.cameras, test, ring_neighbours(6));
    std::mt19937 rng(3);
    for (Observations& o : test) {
        std::shuffle(o.views.begin(), o.views.end(), rng);
        for (View& v : o.views) std::shuffle(v.corners.begin(), v.corners.end(), rng);
    }
    test[4].views.push_back(test[4].views[0]);
    test[4].views.back().name = "only_in_camera_4";
    const ArrayTest after = array_test(rig.cameras, test, ring_neighbours(6));
    assert_int_equal(after.all.px.count, before.all.px.count);
    assert_int_equal(after.corners, before.corners);
    assert_int_equal(after.sets, before.sets);
    // a name twice in one camera's file is refused
    test[2].views.push_back(test[2].views[0]);
    bool refused = false;
    try {
        array_test(rig.cameras, test, ring_neighbours(6));
    } catch (const std::runtime_error& e) {
        refused = std::string(e.what()).find("two views") != std::string::npos;
    }
    assert_true(refused);
}

void test_bad_arguments_refused(void**)
{
    const Rig rig(row(3, 0.1));
    bool sizes = false, pair = false;
    try {
        array_test(rig.cameras, std::vector<Observations>(2), {{0, 1}});
    } catch (const std::invalid_argument&) {
        sizes = true;
    }
    try {
        array_test(rig.cameras, std::vector<Observations>(3), {{0, 3}});
    } catch (const std::invalid_argument&) {
        pair = true;
    }
    assert_true(sizes && pair);
}

// Pose errors: 1 deg and 5 mm on one camera; the same rig expressed in
// another camera's frame has none.
void test_pose_errors(void**)
{
    const std::vector<Pose> truth = ring(6, 0.1);
    std::vector<Pose> fitted = truth;
    fitted[3] = translated(compose(truth[3], yaw(1 * kDeg)), 0.005, 0, 0);
    const RigPoseErrors e = rig_pose_errors(fitted, truth, 0);
    assert_true(std::fabs(e.rotation_deg[3] - 1) < 1e-9 && std::fabs(e.translation_mm[3] - 5) < 1e-9);
    assert_true(e.rotation_deg[1] < 1e-6 && e.translation_mm[1] < 1e-6);
    assert_int_equal(e.rotation.count, 6);
    assert_true(std::fabs(e.rotation.max - 1) < 1e-9);
    // the truth in camera 2's frame: X_2 = T_2^-1 X_rig
    Pose inverse2;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) inverse2.R[3 * i + j] = truth[2].R[3 * j + i];
    for (int i = 0; i < 3; ++i)
        inverse2.t[i] = -(inverse2.R[3 * i] * truth[2].t[0] + inverse2.R[3 * i + 1] * truth[2].t[1] +
                          inverse2.R[3 * i + 2] * truth[2].t[2]);
    std::vector<Pose> in_frame_2;
    for (const Pose& p : truth) in_frame_2.push_back(compose(inverse2, p));
    const RigPoseErrors none = rig_pose_errors(in_frame_2, truth, 2);
    assert_true(none.rotation.max < 1e-6 && none.translation.max < 1e-6);
    // any common reference gives the same: the errors are of the cameras' relative poses
    assert_true(rig_pose_errors(in_frame_2, truth, 0).rotation.max < 1e-6);
    // camera 3 turned, seen from camera 3: the others are off by 1 deg, it by nothing
    const RigPoseErrors from_3 = rig_pose_errors(fitted, truth, 3);
    assert_true(from_3.rotation_deg[3] < 1e-9 && std::fabs(from_3.rotation_deg[0] - 1) < 1e-9);
}

// A calibrated camera casts its rays and projects through its RIG_POSE:
// a pinhole (f = 500 px) placed 0.2 m along x and turned 90 deg.
void test_calibrated_camera_uses_its_pose(void**)
{
    axc_params p;
    axc_params_defaults(&p, 1000, 1000, 499.5, 499.5);
    p.rho_ref = 500;
    p.rho_max = 700;
    p.distortion.power_mask = 1u;
    p.distortion.value[0] = 500;
    const Pose pose = translated(yaw(90 * kDeg), 0.2, 0, 0);
    p.has_pose = 1;
    p.rig_index = 1;
    for (int i = 0; i < 9; ++i) p.pose.rotation[i] = pose.R[i];
    for (int i = 0; i < 3; ++i) p.pose.translation[i] = pose.t[i];
    const CalibratedCamera camera(p);
    // the camera looks along rig +x (its z turned right): a point 1 m ahead, 0.1 m down
    const float X[3] = {1.2f, 0.1f, 0};
    double uv[2];
    assert_true(camera.project(X, uv));
    assert_true(std::fabs(uv[0] - 499.5) < 1e-3 && std::fabs(uv[1] - (499.5 + 50)) < 1e-3);
    float o[3], d[3];
    assert_true(camera.unproject(uv, o, d));
    assert_true(std::fabs(o[0] - 0.2f) < 1e-6 && std::fabs(o[1]) < 1e-6 && std::fabs(o[2]) < 1e-6);
    const double n = std::hypot(1.0, 0.1);
    assert_true(std::fabs(d[0] - 1 / n) < 1e-5 && std::fabs(d[1] - 0.1 / n) < 1e-5 && std::fabs(d[2]) < 1e-5);
    assert_true(camera_to_rig(p).t[0] == 0.2);
    // behind it: not projected
    const float behind[3] = {-1, 0, 0};
    assert_false(camera.project(behind, uv));
}


// ---- axcam eval --rig on a synthetic ring of 6 calibrated together -----------------------

std::unique_ptr<TempDir> dir;  // this run's own folder, removed at the end

std::string at(const std::string& name) { return dir->file(name); }

Run run(const std::string& args)
{
    const Run r = run_axcam(args);
    std::printf("$ axcam %s\n%s", args.c_str(), r.out.c_str());
    return r;
}

bool says(const Run& r, const std::string& s) { return r.out.find(s) != std::string::npos; }

json read_json(const std::string& path)
{
    std::ifstream in(path);
    return json::parse(in);
}

std::string test_files()
{
    std::string files;
    for (int k = 0; k < 6; ++k) files += " " + at("R/cam" + std::to_string(k) + "/test_observations.json");
    return files;
}

int setup_rig(void**)
{
    dir = std::make_unique<TempDir>("axcam-rig-eval");
    if (run("synth --rig ring:6 --seed 2 -o " + at("R")).status != 0) return -1;
    return run("calibrate --rig " + at("R") + " -o " + at("out")).status == 0 ? 0 : -1;
}

int teardown_rig(void**)
{
    dir.reset();
    return 0;
}

// With the truth: the poses, the array test near its floor, every number in --json.
void test_eval_rig_with_truth(void**)
{
    const Run r = run("eval --rig " + at("out") + " --truth " + at("R") + " --json " + at("e.json"));
    assert_int_equal(r.status, 0);
    assert_true(says(r, "true cameras (floor)") && says(r, "camera poses (camera -> rig) against the truth"));
    const json e = read_json(at("e.json"));
    const json& a = e["array_test"];
    assert_true(a["count"].get<int>() > 100);
    assert_true(a["mean"].get<double>() < 2 && e["floor"]["mean"].get<double>() < 2);
    assert_true(a["mean"].get<double>() > 0.5 * e["floor"]["mean"].get<double>());
    assert_true(e["poses"]["rotation_deg"]["max"].get<double>() < 0.2);
    assert_true(e["poses"]["translation_mm"]["max"].get<double>() < 2);
    assert_int_equal(int(e["poses"]["cameras"].size()), 6);
    assert_int_equal(int(e["pairs"].size()), 6);
    // --test with the same files: the same test, without truth
    const Run t = run("eval --rig " + at("out") + " --test" + test_files() + " --json " + at("t.json"));
    assert_int_equal(t.status, 0);
    const json j = read_json(at("t.json"));
    assert_int_equal(j["array_test"]["count"].get<int>(), a["count"].get<int>());
    assert_true(j["floor"].is_null() && !j.contains("poses"));
}

// A pair that predicts nothing next to one that does: n/a in the text, null
// in the JSON; no pair that predicts anything: exit 1, no file.
void test_eval_rig_over_nothing(void**)
{
    const Run r = run("eval --rig " + at("out") + " --truth " + at("R") + " --neighbours 0-1,0-3 --json " +
                      at("n.json"));
    assert_int_equal(r.status, 0);
    const json e = read_json(at("n.json"));
    const json& opposite = e["pairs"][1];
    assert_int_equal(opposite["count"].get<int>(), 0);
    assert_true(opposite["mean"].is_null() && opposite["under_1px_pct"].is_null());
    assert_true(says(r, "cam0-cam3                    n/a       n/a       n/a       n/a       n/a  0"));
    const Run none = run("eval --rig " + at("out") + " --truth " + at("R") + " --neighbours 0-3,1-4 --json " +
                         at("none.json"));
    assert_int_equal(none.status, 1);
    assert_true(says(none, "nothing could be measured: no neighbouring pair detected any of the"));
    assert_false(fs::exists(at("none.json")));
}

// Usage errors exit 2 before anything is read; a camera that is not the rig's exits 1, named.
void test_eval_rig_refuses(void**)
{
    const std::string rig = "eval --rig " + at("out");
    assert_int_equal(run(rig).status, 2);
    assert_int_equal(run(rig + " --test " + at("R/cam0/test_observations.json")).status, 2);
    assert_int_equal(run(rig + " --truth " + at("R") + " --neighbours 0-6").status, 2);
    assert_int_equal(run(rig + " --truth " + at("R") + " --neighbours 1-0,0-1").status, 2);
    assert_int_equal(run("eval --neighbours 0-1 --truth " + at("R")).status, 2);
    // camera 1 without its pose
    axc_params p;
    assert_int_equal(axc_params_read_file(&p, at("out/cam1.axc").c_str()), AXC_OK);
    p.has_pose = 0;
    fs::create_directories(at("nopose"));
    for (int k = 0; k < 6; ++k)
        fs::copy_file(at("out/cam" + std::to_string(k) + ".axc"), at("nopose/cam" + std::to_string(k) + ".axc"));
    fs::copy_file(at("out/rig.json"), at("nopose/rig.json"));
    assert_int_equal(axc_params_write_file(&p, at("nopose/cam1.axc").c_str()), AXC_OK);
    const Run r = run("eval --rig " + at("nopose") + " --truth " + at("R"));
    assert_int_equal(r.status, 1);
    assert_true(says(r, "nopose/cam1.axc: has no rig pose"));
    // the test observations of a camera of another size, in camera 5's place
    assert_int_equal(run("synth --lens fullframe16mm --views 3 -o " + at("ff")).status, 0);
    std::string files = test_files();
    files = files.substr(0, files.rfind(' ')) + " " + at("ff/observations.json");
    const Run other = run(rig + " --test" + files);
    assert_int_equal(other.status, 1);
    assert_true(says(other, "ff/observations.json: its images are 3000x2000 px, ") &&
                says(other, "the test observations of another camera?"));
}
}  // namespace

int main()
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_true_cameras_predict_exactly),
        cmocka_unit_test(test_turned_camera_mispredicts_by_its_angle),
        cmocka_unit_test(test_moved_camera_mispredicts_by_its_shift),
        cmocka_unit_test(test_two_cameras_predict_nothing),
        cmocka_unit_test(test_nearly_parallel_rays_are_lost),
        cmocka_unit_test(test_matching_by_name_and_chart_point),
        cmocka_unit_test(test_bad_arguments_refused),
        cmocka_unit_test(test_pose_errors),
        cmocka_unit_test(test_calibrated_camera_uses_its_pose),
    };
    const struct CMUnitTest cli_tests[] = {
        cmocka_unit_test(test_eval_rig_with_truth),
        cmocka_unit_test(test_eval_rig_over_nothing),
        cmocka_unit_test(test_eval_rig_refuses),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr) | cmocka_run_group_tests(cli_tests, setup_rig, teardown_rig);
}
