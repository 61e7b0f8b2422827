// test_hard_synth.cpp — the hard test images of `axcam synth`: the 190 deg
// lens on a 752x480 sensor (fisheye190-vga) rendered with a blur range,
// noise and JPEG compression keeps its ground truth (the drawn corner is
// where the truth projects it: a detection there lands within a loose bound),
// the degradations are deterministic and do what they say; `axcam detect -j N`
// gives the same output for every N, and bad values of the new options exit 2.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "sim/corner_truth.hpp"
#include "sim/render_chart.hpp"
#include "sim/synth.hpp"
#include "sim/truth_lens.hpp"
#include "vision/board.hpp"
#include "vision/detect.hpp"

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
#include "support/temp_dir.hpp"

using namespace axcam;

namespace {

// The hard session: 190 deg at 752x480, a 6x7 board of 60 mm squares.
SynthOptions hard_session(int views)
{
    SynthOptions o;
    o.lens = "fisheye190-vga";
    o.views = views;
    o.board_cols = 6;
    o.board_rows = 7;
    o.square_m = 0.06;
    o.heldout_views = 0;
    o.test_points_per_depth = 0;
    return o;
}

ChartRenderOptions hard_formation()
{
    ChartRenderOptions ro;
    ro.blur_sigma_px = 0.6;
    ro.blur_max_sigma_px = 1.5;
    ro.noise_sigma = 3;
    ro.jpeg_quality = 70;
    return ro;
}

std::string slurp(const std::string& path)
{
    std::ifstream f(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

// The lens: 752x480, its image circle of 190 deg cut by the sensor's top and
// bottom only, a viewpoint shift of a small lens.
void test_lens(void**)
{
    const TruthModel m(make_truth_lens("fisheye190-vga"));
    const TruthLens& l = m.lens();
    assert_int_equal(l.image_width, 752);
    assert_int_equal(l.image_height, 480);
    assert_near(m.theta_max() * 180 / 3.14159265358979323846, 95, 1e-6);
    assert_true(l.cy - l.image_circle_px < 0 && l.cy + l.image_circle_px > l.image_height - 1);
    assert_true(l.cx - l.image_circle_px > 0 && l.cx + l.image_circle_px < l.image_width - 1);
    assert_near(m.shift_m(3.14159265358979323846 / 2), 0.0015, 1e-6);
}

// Rendered through the truth with blur, noise and JPEG, every board found is
// where the truth says: each corner within 1 px of its exact pixel, the
// median within 0.3 px. (A wrong model, pose convention or pixel origin
// would be off by far more; the tight figures are the detector's business.)
void test_truth_consistent(void**)
{
    const SynthResult s = synthesize(hard_session(24));
    const BoardSpec board = parse_board("checkerboard:6x7:0.06");
    const TruthModel truth(s.truth.lens);
    const ChartRenderer renderer(chart_camera(s.truth.lens), board);
    int whole = 0, found = 0;
    std::vector<double> err;
    for (size_t k = 0; k < s.truth.poses.size() && whole < 6; ++k) {
        if (int(s.observations.views[k].corners.size()) != board.corner_count()) continue;
        ++whole;
        ChartRenderOptions ro = hard_formation();
        ro.seed = k;
        const Image img = renderer.render(s.truth.poses[k], ro);
        const cv::Mat grey(int(img.height), int(img.width), CV_8UC1, const_cast<uint8_t*>(img.pixels.data()));
        std::vector<Corner> corners;
        std::string reason;
        if (!detect_view(grey, board, DetectOptions{}, corners, reason)) {
            std::printf("view %zu: %s\n", k, reason.c_str());
            continue;
        }
        ++found;
        const std::vector<CornerError> e = corner_errors(truth, s.truth.poses[k], board, corners);
        assert_int_equal(e.size(), corners.size());
        for (const CornerError& c : e) {
            assert_below(c.norm(), 1.0);
            err.push_back(c.norm());
        }
    }
    std::printf("%d of %d whole boards found, %zu corners\n", found, whole, err.size());
    assert_int_equal(whole, 6);
    assert_above(found, 3);
    std::nth_element(err.begin(), err.begin() + long(err.size() / 2), err.end());
    assert_below(err[err.size() / 2], 0.3);
}

// The same options and seed give the same bytes; JPEG, the blur range and
// motion blur each change the picture; the blur range draws per seed.
void test_degradations(void**)
{
    const SynthResult s = synthesize(hard_session(1));
    const BoardSpec board = parse_board("checkerboard:6x7:0.06");
    const ChartRenderer renderer(chart_camera(s.truth.lens), board);
    const Pose& pose = s.truth.poses[0];
    auto render = [&](const ChartRenderOptions& ro) { return renderer.render(pose, ro).pixels; };
    const ChartRenderOptions hard = hard_formation();
    assert_true(render(hard) == render(hard));
    ChartRenderOptions plain = hard;
    plain.jpeg_quality = 0;
    assert_false(render(plain) == render(hard));
    ChartRenderOptions fixed = plain, ranged = plain, other_seed = plain, moved = plain;
    fixed.blur_max_sigma_px = 0;
    assert_false(render(fixed) == render(ranged));
    other_seed.seed = 2;
    ChartRenderOptions other_fixed = fixed;
    other_fixed.seed = 2;
    // a different draw of the blur, not only different noise: the images
    // differ from their fixed-blur counterparts by different amounts
    auto diff = [](const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
        long d = 0;
        for (size_t i = 0; i < a.size(); ++i) d += std::abs(int(a[i]) - int(b[i]));
        return d;
    };
    assert_true(diff(render(ranged), render(fixed)) != diff(render(other_seed), render(other_fixed)));
    moved.motion_blur_px = 6;
    assert_false(render(moved) == render(plain));
}

// axcam detect -j 1, -j 4 and without -j on a rendered hard session: the
// same observations, statuses and lines.
void test_jobs_same_output(void**)
{
    TempDir tmp("axcam-hard");
    const std::string dir = tmp.file("s");
    Run r = run_axcam("synth --lens fisheye190-vga --board 6x7 --square 0.06 --views 4 --render checkerboard "
                      "--blur 0.6:1.5 --image-noise 3 --jpeg 70 -o " + dir);
    assert_int_equal(r.status, 0);
    const std::string images = dir + "/images/*.png --board checkerboard:6x7:0.06";
    const Run one = run_axcam("detect " + images + " -j 1 -o " + tmp.file("o.json") + " --status " + tmp.file("s1"));
    const Run four = run_axcam("detect " + images + " -j 4 -o " + tmp.file("o4.json") + " --status " + tmp.file("s4"));
    std::printf("%s", four.out.c_str());
    assert_int_equal(one.status, 0);
    assert_int_equal(four.status, 0);
    assert_true(slurp(tmp.file("o.json")) == slurp(tmp.file("o4.json")));
    assert_true(slurp(tmp.file("s1")) == slurp(tmp.file("s4")));
    assert_true(one.out.substr(0, one.out.rfind("->")) == four.out.substr(0, four.out.rfind("->")));
    assert_true(slurp(tmp.file("o.json")).find("\"corners\"") != std::string::npos);
    // without -j: all cores, the same again
    const Run all = run_axcam("detect " + images + " -o " + tmp.file("oa.json"));
    assert_int_equal(all.status, 0);
    assert_true(slurp(tmp.file("o.json")) == slurp(tmp.file("oa.json")));
}

// Bad -j and image-formation values: exit 2 with the option named, nothing written.
void test_bad_values(void**)
{
    TempDir tmp("axcam-hard");
    const std::string img = tmp.file("x.png");
    std::ofstream(img) << "not an image";
    for (const char* j : {"0", "-1", "x", "1.5", "2000"}) {
        const Run r = run_axcam("detect " + img + " --board checkerboard:6x7:0.06 -o " + tmp.file("o.json") +
                                " -j " + j);
        std::printf("-j %s: %s", j, r.out.c_str());
        assert_int_equal(r.status, 2);
        assert_true(r.out.find("-j (--jobs) expects") != std::string::npos);
    }
    Run r = run_axcam("calibrate " + tmp.file("obs.json") + " -j 2 -o " + tmp.file("c.axc"));
    assert_int_equal(r.status, 2);
    assert_true(r.out.find("-j applies to --images only") != std::string::npos);
    const char* bad[][2] = {{"--render checkerboard --jpeg 101", "--jpeg"},
                            {"--render checkerboard --jpeg 0.5", "--jpeg"},
                            {"--render checkerboard --blur 2:1", "--blur"},
                            {"--render checkerboard --blur -1", "--blur"},
                            {"--render checkerboard --image-noise 101", "--image-noise"},
                            {"--render checkerboard --motion-blur 51", "--motion-blur"},
                            {"--jpeg 50", "need --render"},
                            {"--rig stereo --render checkerboard --jpeg 50", "not supported with --rig"}};
    for (const auto& b : bad) {
        r = run_axcam(std::string("synth --views 2 ") + b[0] + " -o " + tmp.file("s"));
        std::printf("%s: %s", b[0], r.out.c_str());
        assert_int_equal(r.status, 2);
        assert_true(r.out.find(b[1]) != std::string::npos);
    }
    assert_int_equal(tmp.entries(), 1);  // x.png only
}

}  // namespace

int main()
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lens),
        cmocka_unit_test(test_truth_consistent),
        cmocka_unit_test(test_degradations),
        cmocka_unit_test(test_jobs_same_output),
        cmocka_unit_test(test_bad_values),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
