// calibrate --rig (calib/rig_calibration.hpp): the start's pieces on their
// own (relative pose, the robust consensus with a corrupted set, the spanning
// tree, a rig in two groups), then the joint calibration of a synthetic ring
// of six cameras (axcam synth --rig ring:6, 0.3 px noise) against its truth,
// and the errors a user can meet (a rig in two groups, a camera with too few
// views, a set name given twice).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "axcam.h"
#include "calib/rig_calibration.hpp"
#include "core/rig.hpp"
#include "io/json_io.hpp"
#include "io/rig_files.hpp"
#include "support/run_axcam.hpp"

// CMocka last: its fail() macro would break <ios>.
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

const double kPi = 3.14159265358979323846;
std::string dir;  // this run's own folder (mkdtemp), removed at the end

std::string at(const std::string& name) { return dir + "/" + name; }

Run run(const std::string& args) { return run_axcam_logged(args); }

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// Rotation by angle (rad) about the unit axis a, and translation t.
Pose pose(double angle, const double a[3], double tx, double ty, double tz)
{
    const double c = std::cos(angle), s = std::sin(angle), C = 1 - c;
    const double x = a[0], y = a[1], z = a[2];
    Pose p;
    p.R = {c + x * x * C,     x * y * C - z * s, x * z * C + y * s, y * x * C + z * s, c + y * y * C,
           y * z * C - x * s, z * x * C - y * s, z * y * C + x * s, c + z * z * C};
    p.t = {tx, ty, tz};
    return p;
}

double angle_deg(const Pose& a, const Pose& b)
{
    double trace = 0;
    for (int i = 0; i < 9; ++i) trace += a.R[i] * b.R[i];
    return std::acos(std::max(-1.0, std::min(1.0, (trace - 1) / 2))) * 180 / kPi;
}

double distance_m(const Pose& a, const Pose& b)
{
    return std::hypot(a.t[0] - b.t[0], a.t[1] - b.t[1], a.t[2] - b.t[2]);
}

const double kAxisY[3] = {0, 1, 0};

// Ten estimates near (60 deg about y, (52, 0, -30) mm), 0.05 deg and 0.5 mm
// apart, and one corrupted set 3 deg and 20 mm off.
std::vector<Pose> estimates_with_a_bad_set(Pose* truth)
{
    *truth = pose(60 * kPi / 180, kAxisY, 0.052, 0, -0.030);
    std::vector<Pose> e;
    for (int i = 0; i < 10; ++i) {
        const double d = (i % 3 - 1) * 0.05 * kPi / 180;
        Pose p = pose(60 * kPi / 180 + d, kAxisY, 0.052 + 0.0005 * (i % 2), 0, -0.030 - 0.0003 * (i % 3));
        if (i % 4 == 0) p = *truth;  // some exact
        e.push_back(p);
    }
    e.push_back(pose(63 * kPi / 180, kAxisY, 0.072, 0, -0.030));
    return e;
}

void test_relative_pose(void**)
{
    // chart -> b, and b in a: chart -> a is their composition; relative_pose recovers b in a.
    const double axis[3] = {0.0, 0.6, 0.8};
    const Pose b_in_a = pose(0.7, axis, 0.05, -0.01, 0.02), chart_to_b = pose(-0.4, kAxisY, 0.1, 0.2, 0.6);
    Pose chart_to_a;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            double s = 0;
            for (int m = 0; m < 3; ++m) s += b_in_a.R[3 * i + m] * chart_to_b.R[3 * m + j];
            chart_to_a.R[3 * i + j] = s;
        }
        double s = b_in_a.t[i];
        for (int m = 0; m < 3; ++m) s += b_in_a.R[3 * i + m] * chart_to_b.t[m];
        chart_to_a.t[i] = s;
    }
    const Pose r = relative_pose(chart_to_a, chart_to_b);
    assert_true(angle_deg(r, b_in_a) < 1e-6);
    assert_true(distance_m(r, b_in_a) < 1e-12);
}

void test_consensus_ignores_a_corrupted_set(void**)
{
    Pose truth;
    const std::vector<Pose> e = estimates_with_a_bad_set(&truth);
    size_t agreeing = 0;
    const Pose c = pose_consensus(e, 1.0, 0.005, &agreeing);
    assert_int_equal(agreeing, 10);
    assert_true(angle_deg(c, truth) < 0.05);
    assert_true(distance_m(c, truth) < 0.0005);
    // The plain mean of the translations is spoiled by the bad set (what the consensus avoids).
    double mean_x = 0;
    for (const Pose& p : e) mean_x += p.t[0] / (double)e.size();
    assert_true(std::fabs(mean_x - truth.t[0]) > 0.0015);
    // Even with the corrupted set first.
    std::vector<Pose> first{e.back()};
    first.insert(first.end(), e.begin(), e.end() - 1);
    assert_true(distance_m(pose_consensus(first), truth) < 0.0005);
}

void test_spanning_tree_prefers_the_best_links(void**)
{
    // 0-1 and 1-2 share 20 sets each, 0-2 only one (and a wrong pose), 2-3 five.
    const Pose step = pose(kPi / 3, kAxisY, 0.05, 0, -0.03), wrong = pose(1.5, kAxisY, 0.3, 0, 0);
    const std::vector<RigLink> links = {{0, 1, 20, step}, {1, 2, 20, step}, {0, 2, 1, wrong}, {2, 3, 5, step}};
    const std::vector<Pose> p = compose_rig(4, 0, links, {"a", "b", "c", "d"});
    const Pose expect2 = pose(2 * kPi / 3, kAxisY, 0.05 + 0.05 * 0.5 + (-0.03) * std::sin(kPi / 3), 0,
                              -0.03 + 0.05 * -std::sin(kPi / 3) + (-0.03) * 0.5);
    assert_true(angle_deg(p[2], expect2) < 1e-9);
    assert_true(distance_m(p[2], expect2) < 1e-12);
    assert_true(std::fabs(angle_deg(p[3], Pose()) - 180.0) < 1e-6);
    // From another rig frame: camera 1's frame; camera 0 is then step^-1.
    const std::vector<Pose> q = compose_rig(4, 1, links, {"a", "b", "c", "d"});
    assert_true(std::fabs(angle_deg(q[0], Pose()) - 60.0) < 1e-9);
    assert_true(angle_deg(q[1], Pose()) < 1e-12);
}

void test_groups_are_named(void**)
{
    const Pose step = pose(kPi / 3, kAxisY, 0.05, 0, -0.03);
    try {
        compose_rig(5, 0, {{0, 1, 3, step}, {2, 3, 4, step}, {3, 4, 1, step}},
                    {"camera 0 (a)", "camera 1 (b)", "camera 2 (c)", "camera 3 (d)", "camera 4 (e)"});
        fail_msg("no error for a rig in two groups");
    } catch (const std::runtime_error& e) {
        std::printf("%s\n", e.what());
        assert_true(contains(e.what(), "2 groups"));
        assert_true(contains(e.what(), "{camera 0 (a), camera 1 (b)} and {camera 2 (c), camera 3 (d), camera 4 (e)}"));
    }
}

// ---- the synthetic ring --------------------------------------------------------

int setup(void**)
{
    std::string t = (fs::temp_directory_path() / "axcam_rig_XXXXXX").string();
    if (!mkdtemp(t.data())) return -1;
    dir = t;
    if (run("synth --rig ring:6 --noise 0.3 -o " + at("ring")).status != 0) return -1;
    return 0;
}

int teardown(void**)
{
    std::error_code ec;
    fs::remove_all(dir, ec);
    return 0;
}

json read_json(const std::string& path)
{
    std::ifstream in(path);
    return json::parse(in);
}

Pose pose_from(const json& j)
{
    Pose p;
    for (int i = 0; i < 9; ++i) p.R[i] = j.at("R").at(i).get<double>();
    for (int i = 0; i < 3; ++i) p.t[i] = j.at("t").at(i).get<double>();
    return p;
}

double root_sum_square(const json& v)
{
    double s = 0;
    for (const auto& x : v) s += x.get<double>() * x.get<double>();
    return std::sqrt(s);
}

void test_ring_of_six_against_its_truth(void**)
{
    const Run r = run("calibrate --rig " + at("ring") + " -o " + at("out"));
    assert_int_equal(r.status, 0);
    assert_true(contains(r.out, "MRE alone"));
    const RigTruth truth = read_rig_truth(at("ring"));
    const json report = read_json(at("out/rig_report.json"));
    assert_int_equal(report.at("cameras").size(), 6);
    for (size_t k = 0; k < 6; ++k) {
        const json& c = report["cameras"][k];
        const Pose fitted = pose_from(c.at("pose"));
        const Pose& expect = truth.cameras[k].pose;
        const double rot = angle_deg(fitted, expect), mm = 1000 * distance_m(fitted, expect);
        const double s_rot = root_sum_square(c.at("rotation_stddev_deg"));
        const double s_mm = root_sum_square(c.at("translation_stddev_mm"));
        std::printf("cam%zu: %.4f deg (stddev %.4f), %.3f mm (stddev %.3f); MRE alone %.3f, array %.3f px\n", k, rot,
                    s_rot, mm, s_mm, c["mre_alone_px"].get<double>(), c["mre_array_px"].get<double>());
        if (k == 0) {
            assert_true(rot == 0 && mm == 0);
        } else {
            assert_true(s_rot > 0 && s_rot < 0.05 && s_mm > 0 && s_mm < 1);
            assert_true(rot < 4 * s_rot);
            assert_true(mm < 4 * s_mm);
        }
        // Two coordinates of 0.3 px noise: sqrt(2) 0.3 = 0.42 px.
        const double array = c["mre_array_px"].get<double>(), alone = c["mre_alone_px"].get<double>();
        assert_true(array > 0.36 && array < 0.48);
        assert_true(array >= alone - 1e-9 && array < alone + 0.03);
        // The parameter file carries the pose.
        axc_params p;
        assert_int_equal(axc_params_read_file(&p, at("out/cam" + std::to_string(k) + ".axc").c_str()), AXC_OK);
        assert_int_equal(p.has_pose, 1);
        assert_int_equal(p.rig_index, k);
        for (int i = 0; i < 9; ++i) assert_true(std::fabs(p.pose.rotation[i] - fitted.R[i]) < 1e-12);
    }
    const RigDescription rig = read_rig(at("out/rig.json"));
    assert_int_equal(rig.cameras.size(), 6);
    assert_string_equal(rig.cameras[3].file.c_str(), "cam3.axc");
    assert_int_equal(rig.neighbours.size(), 6);
    for (const auto& s : report.at("sets")) assert_true(s.at("used").get<bool>());
}

// The cameras calibrated alone at once (threads) or one after the other
// give the same rig; a failing camera among them is named as in order.
void test_parallel_alone_equals_serial(void**)
{
    std::vector<std::string> files;
    std::vector<Observations> obs;
    for (int k = 0; k < 4; ++k) {
        files.push_back(at("ring/cam" + std::to_string(k) + "/observations.json"));
        obs.push_back(read_observations(files.back()));
    }
    RigOptions serial, parallel;
    serial.threads = 1;
    parallel.threads = 3;
    const RigResult a = calibrate_rig(files, obs, serial), b = calibrate_rig(files, obs, parallel);
    for (size_t k = 0; k < 4; ++k) {
        const std::vector<double> &x = a.cameras[k].alone.parameter_values, &y = b.cameras[k].alone.parameter_values;
        assert_int_equal(x.size(), y.size());
        for (size_t i = 0; i < x.size(); ++i) assert_true(std::fabs(x[i] - y[i]) <= 1e-9 * (1 + std::fabs(x[i])));
        assert_true(std::fabs(a.cameras[k].alone.rms_px - b.cameras[k].alone.rms_px) < 1e-9);
        for (int i = 0; i < 9; ++i) assert_true(std::fabs(a.cameras[k].pose.R[i] - b.cameras[k].pose.R[i]) < 1e-10);
        assert_true(distance_m(a.cameras[k].pose, b.cameras[k].pose) < 1e-9);
        assert_true(std::fabs(a.cameras[k].array.rms_px - b.cameras[k].array.rms_px) < 1e-9);
    }
    obs[1].views.resize(2), obs[3].views.resize(2);
    try {
        calibrate_rig(files, obs, parallel);
        fail_msg("no error for cameras with two views");
    } catch (const std::runtime_error& e) {
        std::printf("%s\n", e.what());
        assert_true(contains(e.what(), "camera 1 (" + files[1] + ") cannot be calibrated alone"));
    }
}

// cam1's observations of the ring, changed by `edit`, written to NAME.
std::string edited_cam1(const std::string& name, void (*edit)(Observations&))
{
    Observations o = read_observations(at("ring/cam1/observations.json"));
    edit(o);
    write_observations(at(name), o);
    return at(name);
}

void test_two_groups_named_by_the_command(void**)
{
    const std::string cam1 = edited_cam1("renamed.json", [](Observations& o) {
        for (View& v : o.views) v.name = "other_" + v.name;
    });
    const Run r = run("calibrate --rig " + at("ring/cam0/observations.json") + " " + cam1 + " " +
                      at("ring/cam2/observations.json") + " -o " + at("groups"));
    assert_int_equal(r.status, 1);
    assert_true(contains(r.out, "2 groups"));
    assert_true(contains(r.out, "{camera 0 (" + at("ring/cam0/observations.json") + "), camera 2 ("));
    assert_true(contains(r.out, "{camera 1 (" + cam1 + ")}"));
    assert_false(fs::exists(at("groups")));
}

void test_camera_with_too_few_views_named(void**)
{
    const std::string cam1 = edited_cam1("two_views.json", [](Observations& o) { o.views.resize(2); });
    const Run r = run("calibrate --rig " + at("ring/cam0/observations.json") + " " + cam1 + " -o " + at("few"));
    assert_int_equal(r.status, 1);
    assert_true(contains(r.out, "camera 1 (" + cam1 + ") cannot be calibrated alone"));
    assert_true(contains(r.out, "2 views, at least 3 needed"));
    assert_false(fs::exists(at("few")));
}

void test_set_named_twice(void**)
{
    const std::string cam1 =
        edited_cam1("twice.json", [](Observations& o) { o.views[3].name = o.views[1].name; });
    const std::string set = read_observations(cam1).views[1].name;
    const Run r = run("calibrate --rig " + at("ring/cam0/observations.json") + " " + cam1 + " -o " + at("twice"));
    assert_int_equal(r.status, 1);
    assert_true(contains(r.out, cam1));
    assert_true(contains(r.out, "'" + set + "'"));
    assert_false(fs::exists(at("twice")));
}

void test_usage_errors(void**)
{
    const std::string cam0 = at("ring/cam0/observations.json"), cam1 = at("ring/cam1/observations.json");
    Run r = run("calibrate --rig " + cam0 + " " + cam1 + " --rig-frame 2 -o " + at("u"));
    assert_int_equal(r.status, 2);
    assert_true(contains(r.out, "--rig-frame"));
    r = run("calibrate --rig " + cam0 + " -o " + at("u"));
    assert_int_equal(r.status, 2);
    r = run("calibrate --rig " + cam0 + " " + cam1 + " --compare -o " + at("u"));
    assert_int_equal(r.status, 2);
    assert_true(contains(r.out, "--compare is for one camera only"));
    r = run("calibrate --rig " + at("ring/cam0") + " -o " + at("u"));
    assert_int_equal(r.status, 1);
    assert_true(contains(r.out, "not a rig's session folder"));
    assert_false(fs::exists(at("u")));
}

}  // namespace

int main()
{
    const CMUnitTest tests[] = {
        cmocka_unit_test(test_relative_pose),
        cmocka_unit_test(test_consensus_ignores_a_corrupted_set),
        cmocka_unit_test(test_spanning_tree_prefers_the_best_links),
        cmocka_unit_test(test_groups_are_named),
        cmocka_unit_test(test_ring_of_six_against_its_truth),
        cmocka_unit_test(test_parallel_alone_equals_serial),
        cmocka_unit_test(test_two_groups_named_by_the_command),
        cmocka_unit_test(test_camera_with_too_few_views_named),
        cmocka_unit_test(test_set_named_twice),
        cmocka_unit_test(test_usage_errors),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
