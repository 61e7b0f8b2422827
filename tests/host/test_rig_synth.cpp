// test_rig_synth.cpp — synthetic camera rigs (sim/rig_synth.*, axcam synth
// --rig): camera poses, exact reprojection through each camera's true lens
// at its pose in the rig, shared sets, test sets, the per-camera lenses,
// determinism, the files and the refused options.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>

// CMocka last: it defines macros (fail, ...) that clash with the C++ library.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}
#include "support/host_asserts.hpp"
#include "support/run_axcam.hpp"
#include "support/temp_dir.hpp"

#include "io/json_io.hpp"
#include "io/rig_files.hpp"
#include "sim/rig_synth.hpp"
#include "sim/truth_lens.hpp"

using namespace axcam;
namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;

RigSynthOptions ring(int n, uint64_t seed = 1, double noise = 0.3)
{
    RigSynthOptions o;
    o.cameras = n;
    o.view.seed = seed;
    o.view.noise_px = noise;
    return o;
}

RigSynthOptions stereo()
{
    RigSynthOptions o;
    o.layout = RigLayout::stereo;
    o.cameras = 2;
    return o;
}

// R orthonormal with determinant +1, to tol.
void assert_rotation(const Pose& p, double tol)
{
    const auto& R = p.R;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            double d = 0;
            for (int k = 0; k < 3; ++k) d += R[3 * i + k] * R[3 * j + k];
            assert_near(d, i == j ? 1.0 : 0.0, tol);
        }
    const double det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) +
                       R[2] * (R[3] * R[7] - R[4] * R[6]);
    assert_near(det, 1.0, tol);
}

// (camera -> rig)^-1 * (chart -> rig): chart -> camera.
Pose chart_to_camera(const Pose& camera, const Pose& set)
{
    Pose p;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            double s = 0;
            for (int k = 0; k < 3; ++k) s += camera.R[3 * k + i] * set.R[3 * k + j];
            p.R[3 * i + j] = s;
        }
        double s = 0;
        for (int k = 0; k < 3; ++k) s += camera.R[3 * k + i] * (set.t[k] - camera.t[k]);
        p.t[i] = s;
    }
    return p;
}

std::map<std::string, Pose> by_name(const std::vector<NamedPose>& poses)
{
    std::map<std::string, Pose> out;
    for (const NamedPose& p : poses) out[p.name] = p.pose;
    return out;
}

std::set<std::string> names(const std::vector<View>& views)
{
    std::set<std::string> out;
    for (const View& v : views) out.insert(v.name);
    return out;
}

// Camera poses are rotations, camera 0 is the rig frame exactly, the others
// sit on the ring (within the mounting error) looking outward at 360 k / N.
void test_camera_poses(void**)
{
    const RigSynthResult r = synthesize_rig(ring(6));
    assert_int_equal(r.truth.cameras.size(), 6);
    const Pose& c0 = r.truth.cameras[0].pose;
    for (int i = 0; i < 9; ++i) assert_true(c0.R[size_t(i)] == (i % 4 == 0 ? 1.0 : 0.0));
    for (double t : c0.t) assert_true(t == 0.0);
    for (size_t k = 0; k < 6; ++k) {
        const Pose& p = r.truth.cameras[k].pose;
        assert_rotation(p, 1e-12);
        // the optical axis (third column) in the horizontal plane at yaw 60 k deg, within 1 deg
        const double yaw = std::atan2(p.R[2], p.R[8]), want = std::remainder(2 * kPi * double(k) / 6, 2 * kPi);
        assert_below(std::fabs(std::remainder(yaw - want, 2 * kPi)), 1 * kPi / 180);
        assert_below(std::fabs(p.R[5]), 1.5 * kPi / 180);
        // 60 mm from the rig axis through (0, 0, -0.06), within 2 mm
        assert_near(std::hypot(p.t[0], p.t[2] + 0.06), 0.06, 0.002);
        assert_below(std::fabs(p.t[1]), 0.001 + 1e-12);
    }
    for (const NamedPose& s : r.truth.sets) assert_rotation(s.pose, 1e-12);
    for (const NamedPose& s : r.truth.test_sets) assert_rotation(s.pose, 1e-12);
    const RigSynthResult st = synthesize_rig(stereo());
    assert_near(st.truth.cameras[1].pose.t[0], 0.12, 0.001 + 1e-12);
}

// With no noise every corner of every view (and test set) is where the
// camera's true lens projects it at (camera -> rig)^-1 (chart -> rig), and the
// camera's truth.json pose of a view is that pose: the same set name is the
// same chart in every camera.
void test_exact_reprojection(void**)
{
    for (const RigSynthOptions& o : {ring(6, 3, 0.0), ring(4, 5, 0.0)}) {
        const RigSynthResult r = synthesize_rig(o);
        const auto sets = by_name(r.truth.sets), tests = by_name(r.truth.test_sets);
        size_t corners = 0;
        double worst = 0, pose_diff = 0;
        for (size_t k = 0; k < r.cameras.size(); ++k) {
            const TruthModel lens(r.cameras[k].session.truth.lens);
            const Pose& camera = r.truth.cameras[k].pose;
            auto check = [&](const std::vector<Corner>& cs, const Pose& set) {
                const Pose p = chart_to_camera(camera, set);
                for (const Corner& c : cs) {
                    double P[3], uv[2];
                    p.chart_to_camera(c.X, c.Y, P);
                    assert_true(lens.project(P, false, uv));
                    worst = std::fmax(worst, std::hypot(uv[0] - c.u, uv[1] - c.v));
                    ++corners;
                }
                return p;
            };
            const SynthResult& s = r.cameras[k].session;
            assert_int_equal(s.observations.views.size(), s.truth.poses.size());
            for (size_t j = 0; j < s.observations.views.size(); ++j) {
                const View& v = s.observations.views[j];
                assert_true(sets.count(v.name) == 1);
                assert_true(s.truth.view_names[j] == v.name);
                const Pose p = check(v.corners, sets.at(v.name));
                for (int i = 0; i < 9; ++i) pose_diff = std::fmax(pose_diff, std::fabs(p.R[i] - s.truth.poses[j].R[i]));
                for (int i = 0; i < 3; ++i) pose_diff = std::fmax(pose_diff, std::fabs(p.t[i] - s.truth.poses[j].t[i]));
            }
            for (const View& v : r.cameras[k].test_observations.views) check(v.corners, tests.at(v.name));
        }
        assert_above(double(corners), 5000);
        assert_below(worst, 1e-9);
        assert_below(pose_diff, 1e-12);
    }
}

// Each set is seen by some camera, at most once per camera; each pair of
// neighbours of ring:6 shares at least 5 sets (several seeds); every test set
// is seen by 3 cameras (both of a stereo pair) and is the camera's held-out view.
void test_sharing(void**)
{
    for (uint64_t seed = 1; seed <= (kSanitizerBuild ? 2u : 6u); ++seed) {
        const RigSynthResult r = synthesize_rig(ring(6, seed));
        assert_int_equal(r.truth.sets.size(), 48);
        assert_int_equal(r.truth.test_sets.size(), 12);
        assert_true(r.truth.neighbours == ring_neighbours(6));
        std::map<std::string, int> seen, test_seen;
        std::vector<std::set<std::string>> views;
        for (const RigCameraSession& c : r.cameras) {
            views.push_back(names(c.session.observations.views));
            assert_int_equal(views.back().size(), c.session.observations.views.size());  // names unique
            assert_above(double(views.back().size()), 12);
            for (const std::string& n : views.back()) ++seen[n];
            assert_int_equal(c.session.truth.heldout_views.size(), c.test_observations.views.size());
            for (size_t j = 0; j < c.test_observations.views.size(); ++j) {
                assert_true(c.session.truth.heldout_views[j].name == c.test_observations.views[j].name);
                ++test_seen[c.test_observations.views[j].name];
            }
        }
        assert_int_equal(seen.size(), 48);
        for (const CameraPair& p : r.truth.neighbours) {
            int shared = 0;
            for (const std::string& n : views[size_t(p[0])]) shared += int(views[size_t(p[1])].count(n));
            if (shared < 5) fail_msg("seed %llu: cam%d-cam%d share %d sets", (unsigned long long)seed, p[0], p[1], shared);
        }
        assert_int_equal(test_seen.size(), 12);
        for (const auto& t : test_seen) assert_above(t.second, 3);
    }
    const RigSynthResult st = synthesize_rig(stereo());
    assert_int_equal(st.truth.sets.size(), 36);
    for (const RigCameraSession& c : st.cameras) assert_int_equal(c.test_observations.views.size(), 12);
}

// Every camera has its own lens: viewpoint shift at 90 deg within 8-12 mm,
// focal scale within 3 %, principal point within 15 px of the image centre.
void test_lenses(void**)
{
    const RigSynthResult r = synthesize_rig(ring(16, 2));
    const TruthModel base(make_truth_lens("fisheye185"));
    std::set<double> shifts;
    for (const RigCameraSession& c : r.cameras) {
        const TruthModel m(c.session.truth.lens);
        const TruthLens& l = m.lens();
        const double shift = m.shift_m(kPi / 2);
        assert_above(shift, 0.008);
        assert_below(shift, 0.012);
        shifts.insert(shift);
        assert_near(m.radius_px(0.05) / base.radius_px(0.05), 1.0, 0.0301);
        assert_below(std::fabs(l.cx - (l.image_width - 1) / 2.0), 15);
        assert_below(std::fabs(l.cy - (l.image_height - 1) / 2.0), 15);
        assert_int_equal(c.session.truth.test_points.size(), 2500);
    }
    assert_int_equal(shifts.size(), 16);
}

std::string file_bytes(const fs::path& p)
{
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

// Every file below dir, by relative path, with its bytes.
std::map<std::string, std::string> tree(const fs::path& dir)
{
    std::map<std::string, std::string> out;
    for (const auto& e : fs::recursive_directory_iterator(dir))
        if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = file_bytes(e.path());
    return out;
}

// The files: same seed, same bytes; another seed, other bytes; every file
// read back as its reader sees it.
void test_files_and_determinism(void**)
{
    const TempDir root("axcam-rig-synth");
    const std::string a = root.file("a"), b = root.file("b"), c = root.file("c");
    const Run ra = run_axcam("synth --rig ring:4 --seed 9 -o " + a);
    assert_int_equal(ra.status, 0);
    assert_true(ra.out.find("sets shared by neighbours: cam0-cam1") != std::string::npos);
    assert_int_equal(run_axcam("synth --rig ring:4 --seed 9 -o " + b).status, 0);
    assert_int_equal(run_axcam("synth --rig ring:4 --seed 10 -o " + c).status, 0);
    const auto ta = tree(a), tb = tree(b), tc = tree(c);
    assert_int_equal(ta.size(), 1 + 4 * 4);
    assert_true(ta == tb);
    assert_true(ta.at("cam2/observations.json") != tc.at("cam2/observations.json"));

    const RigTruth truth = read_rig_truth(a);
    assert_int_equal(truth.cameras.size(), 4);
    const auto sets = by_name(truth.sets);
    for (int k = 0; k < 4; ++k) {
        const std::string cam = a + "/cam" + std::to_string(k);
        assert_true(truth.cameras[size_t(k)].name == "cam" + std::to_string(k));
        const Observations obs = read_observations(cam + "/observations.json");
        const Observations test = read_observations(cam + "/test_observations.json");
        const Truth t = read_truth(cam);
        assert_int_equal(obs.views.size(), t.poses.size());
        assert_int_equal(test.views.size(), t.heldout_views.size());
        for (const View& v : obs.views) assert_true(sets.count(v.name) == 1);
        assert_true(t.test_points.size() == 2500);
    }
    // the library gives the same rig
    RigSynthOptions o = ring(4, 9);
    const RigSynthResult r = synthesize_rig(o);
    assert_int_equal(r.truth.sets.size(), truth.sets.size());
    assert_near(r.truth.sets[5].pose.t[2], truth.sets[5].pose.t[2], 1e-15);
}

// Bad --rig values and options that do not apply: exit 2 naming the option, nothing written.
void test_bad_options(void**)
{
    const TempDir root("axcam-rig-synth");
    const std::string out = root.file("out");
    const struct {
        const char* args;
        const char* message;
    } cases[] = {
        {"--rig ring:0", "3..64"},
        {"--rig ring:1", "--rig 'ring:1': ring:N needs N, the number of cameras, 3..64 (two: stereo), got '1'"},
        {"--rig ring:2", "3..64"},
        {"--rig ring:65", "3..64"},
        {"--rig ring:x", "ring:N needs N"},
        {"--rig ring:6.5", "ring:N needs N"},
        {"--rig ring", "ring:N needs N"},
        {"--rig ring:6:-5", "--rig 'ring:6:-5': the radius must be in (0, 5000] mm, got '-5'"},
        {"--rig ring:6:abc", "radius must be in"},
        {"--rig ring:6:60:1", "--rig expects ring:N"},
        {"--rig stereo:0", "baseline must be in (0, 10000] mm, got '0'"},
        {"--rig stereo:nan", "baseline must be in"},
        {"--rig cube:4", "--rig expects ring:N[:RADIUS_MM] or stereo[:BASELINE_MM]"},
        {"--rig ''", "--rig expects"},
        {"--rig ring:6 --dense 4", "--dense is not supported with --rig"},
        {"--rig ring:6 --render charuco --patterns 64x64", "--patterns is not supported with --rig"},
        {"--rig stereo --lens fullframe16mm", "--lens does not apply to --rig"},
        {"--rig ring:6 --views 0", "--views expects a whole number"},
        {"--rig ring:6 --test-sets -1", "--test-sets expects a whole number"},
        {"--rig ring:6 --distance 0.05:1", "min distance"},
        {"--rig stereo --distance 0:0", "min distance"},
        {"--rig ring:6 --noise -1", "noise must be >= 0"},
        {"--rig ring:6 --render png", "--render: charuco or checkerboard"},
    };
    for (const auto& c : cases) {
        const Run r = run_axcam(std::string("synth ") + c.args + " -o " + out);
        if (r.status != 2 || r.out.find(c.message) == std::string::npos)
            fail_msg("synth %s: exit %d, expected 2 with \"%s\":\n%s", c.args, r.status, c.message, r.out.c_str());
        assert_false(fs::exists(out));
    }
    const Run r = run_axcam("synth --rig ring:6");
    assert_int_equal(r.status, 2);
    assert_true(r.out.find("-o DIR is required") != std::string::npos);
    // test sets that no three cameras see: exit 1, nothing written
    const Run far = run_axcam("synth --rig ring:3 --distance 5:6 -o " + out);
    assert_int_equal(far.status, 1);
    assert_true(far.out.find("cannot place test sets seen by 3 cameras") != std::string::npos);
    assert_false(fs::exists(out));
}

}  // namespace

int main()
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_camera_poses),
        cmocka_unit_test(test_exact_reprojection),
        cmocka_unit_test(test_sharing),
        cmocka_unit_test(test_lenses),
        cmocka_unit_test(test_files_and_determinism),
        cmocka_unit_test(test_bad_options),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
