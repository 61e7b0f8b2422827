// test_aprilgrid.cpp — Kalibr's AprilGrid as a board (board.hpp, detect_aprilgrid.*,
// render_chart.cpp's texture): the spec and its messages, the corner layout
// against Kalibr's formula, the printed tags against Kalibr's codes, detection
// of rendered pinhole and fisheye views against the exact pixels, a partial
// view, a mirrored view, two boards, and synth -> detect -> calibrate.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

#include <opencv2/imgproc.hpp>

#include "io/image_io.hpp"
#include "sim/render_chart.hpp"
#include "sim/synth.hpp"
#include "sim/truth_lens.hpp"
#include "vision/board.hpp"
#include "vision/detect.hpp"
#include "vision/detect_aprilgrid.hpp"

// CMocka last: it defines macros (fail, ...) that clash with the C++ library.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}
#include "support/host_asserts.hpp"
#include "support/pinhole.hpp"
#include "support/run_axcam.hpp"
#include "support/temp_dir.hpp"

using namespace axcam;

namespace {

// Kalibr's common example target: 6x6 tags of 88 mm, spacing 0.3.
const char* const kKalibr = "aprilgrid:6x6:0.088:0.3";

// The id of a detected corner, from its chart point (board.hpp's layout).
int corner_id(const BoardSpec& b, const Corner& c)
{
    int i = 0, j = 0;
    for (int k = 0; k < b.cols; ++k)
        if (std::fabs(b.along(k) - c.X) < 1e-9) i = k;
    for (int k = 0; k < b.rows; ++k)
        if (std::fabs(b.along(k) - c.Y) < 1e-9) j = k;
    return j * b.cols + i;
}

struct Errors {
    std::vector<double> e;  // per axis, px
    double median() const
    {
        std::vector<double> s = e;
        std::sort(s.begin(), s.end());
        return s.empty() ? NAN : s[s.size() / 2];
    }
    double max() const { return e.empty() ? NAN : *std::max_element(e.begin(), e.end()); }
};

// ---- the spec and the layout ---------------------------------------------------------

void test_spec(void**)
{
    const BoardSpec b = parse_board(kKalibr);
    assert_int_equal(b.kind, BoardSpec::AprilGrid);
    assert_int_equal(b.cols, 12);
    assert_int_equal(b.rows, 12);
    assert_int_equal(b.corner_count(), 144);
    assert_near(b.square_m, 0.088, 1e-15);
    assert_near(b.spacing, 0.3, 1e-15);
    const BoardSpec r = parse_board("aprilgrid:7x5:0.05:0.25");
    assert_int_equal(r.cols, 14);
    assert_int_equal(r.rows, 10);
    struct Bad {
        const char* spec;
        const char* says;
    } bad[] = {
        {"aprilgrid:6x6:0.088", "wrong number of fields"},
        {"aprilgrid:6x6:0.088:0.3:1", "wrong number of fields"},
        {"aprilgrid:0x6:0.088:0.3", "COLSxROWS must be two integers >= 1 (tags)"},
        {"aprilgrid:6x:0.088:0.3", "COLSxROWS must be two integers >= 1 (tags)"},
        {"aprilgrid:6x6:-1:0.3", "TAG must be a length > 0 in metres"},
        {"aprilgrid:6x6:0.088:0", "SPACING must be the gap between tags"},
        {"aprilgrid:6x6:0.088:1.5", "SPACING must be the gap between tags"},
        {"aprilgrid:6x6:0.088:nan", "SPACING must be the gap between tags"},
        {"aprilgrid:30x20:0.01:0.3", "600 tags, but AprilTag 36h11 has only 587"},
    };
    for (const Bad& c : bad) {
        try {
            parse_board(c.spec);
            fail_msg("%s accepted", c.spec);
        } catch (const std::invalid_argument& e) {
            const std::string m = e.what();
            if (m.find(c.says) == std::string::npos || m.find(c.spec) == std::string::npos ||
                m.find("aprilgrid:COLSxROWS:TAG:SPACING") == std::string::npos)
                fail_msg("%s: '%s'", c.spec, e.what());
        }
    }
}

// Kalibr (GridCalibrationTargetAprilgrid::createGridPoints): point r * 2C + c at
// x = (c / 2)(1 + s) t + (c % 2) t, y likewise, y up the printed board from the
// bottom-left tag's bottom-left corner. docs/detection.md: Axcam's corner
// (i, j) is Kalibr's point (2R - 1 - j) * 2C + i, at X = x, Y = H - y.
void test_layout_against_kalibr(void**)
{
    const BoardSpec b = parse_board(kKalibr);
    const int C2 = 12, R2 = 12;
    const double t = 0.088, s = 0.3;
    auto kalibr = [&](int p, double& x, double& y) {
        const int r = p / C2, c = p % C2;
        x = (c / 2) * (1 + s) * t + (c % 2) * t;
        y = (r / 2) * (1 + s) * t + (r % 2) * t;
    };
    double x_top = 0, y_top = 0;
    kalibr(C2 * R2 - 1, x_top, y_top);
    const double H = y_top;
    assert_near(H, 5 * 1.3 * 0.088 + 0.088, 1e-12);
    for (int j = 0; j < R2; ++j)
        for (int i = 0; i < C2; ++i) {
            const int id = j * C2 + i, p = (R2 - 1 - j) * C2 + i;
            double x, y;
            kalibr(p, x, y);
            assert_near(b.corner_x(id), x, 1e-12);
            assert_near(b.corner_y(id), H - y, 1e-12);
        }
    // a few by hand: the second tag's corners, the gap
    assert_near(b.corner_x(1), 0.088, 1e-12);
    assert_near(b.corner_x(2), 0.1144, 1e-12);
    assert_near(b.corner_x(3), 0.2024, 1e-12);
    assert_near(b.corner_y(2 * 12), 0.1144, 1e-12);
    // Kalibr's tag id of the tag c-th from the left, r-th from the top
    assert_int_equal(b.tag_id(0, 5), 0);   // bottom-left
    assert_int_equal(b.tag_id(5, 5), 5);   // bottom-right
    assert_int_equal(b.tag_id(0, 0), 30);  // top-left
}

// ---- the printed tags -----------------------------------------------------------------

// Kalibr's kalibr_create_target_pdf draws tag k from AprilTag 36h11 code k: bit
// (6i + j) of the code, MSB first after its half turn, is the cell in row i from
// the top and column j from the left of the 6x6 code area, black where the bit is
// 0, inside a black border 2 cells wide; tag 0 at the bottom-left of the board.
void test_tags_as_kalibr_prints_them(void**)
{
    const BoardSpec b = parse_board("aprilgrid:3x2:0.05:0.3");
    const Pinhole ph{1000, 639.5, 479.5, 1280, 960};
    const Pose pose = frontal_pose(b, 0, 0, 0.3);
    ChartRenderOptions o;
    o.blur_sigma_px = 0;
    o.noise_sigma = 0;
    o.vignetting = 0;
    const cv::Mat img = as_mat(render_chart_view(ph.camera(), pose, b, o));
    const unsigned long long codes[] = {0xd5d628584ULL, 0xd97f18b49ULL, 0xdd280910eULL,
                                        0xe479e9c98ULL, 0xebcbca822ULL, 0xf31dab3acULL};
    int checked = 0;
    for (int k = 0; k < 6; ++k) {
        const int c = k % 3, r = 1 - k / 3;  // Kalibr's id k: from the bottom-left, row-major
        for (int i = -2; i < 8; ++i)
            for (int j = -2; j < 8; ++j) {
                // the cell's centre, chart metres
                const double X = c * 1.3 * 0.05 + (j + 2.5) * 0.005, Y = r * 1.3 * 0.05 + (i + 2.5) * 0.005;
                double uv[2];
                ph.project(pose, X, Y, uv);
                const bool black = img.at<uint8_t>(int(std::lround(uv[1])), int(std::lround(uv[0]))) < 125;
                const bool border = i < 0 || j < 0 || i >= 6 || j >= 6;
                const bool want = border || !((codes[k] >> (35 - (6 * i + j))) & 1);
                if (black != want) fail_msg("tag %d cell (%d, %d): black %d, Kalibr %d", k, i, j, black, want);
                ++checked;
            }
    }
    // the gap crossings are black, the gaps between them white
    double uv[2];
    ph.project(pose, 0.05 + 0.0075, 0.05 + 0.0075, uv);
    assert_true(img.at<uint8_t>(int(std::lround(uv[1])), int(std::lround(uv[0]))) < 125);
    ph.project(pose, -0.0075, -0.0075, uv);
    assert_true(img.at<uint8_t>(int(std::lround(uv[1])), int(std::lround(uv[0]))) < 125);
    ph.project(pose, 0.05 + 0.0075, 0.025, uv);
    assert_true(img.at<uint8_t>(int(std::lround(uv[1])), int(std::lround(uv[0]))) > 125);
    assert_int_equal(checked, 600);
}

// ---- detection ----------------------------------------------------------------------

// Every detected corner against the exact pixel of its chart point; fails on a
// corner further than `worst` px (a mislabelled one is a tag away).
template <class Project>
Errors corner_errors(const BoardSpec& b, const std::vector<Corner>& corners, Project project, double worst)
{
    Errors e;
    for (const Corner& c : corners) {
        double uv[2];
        project(c.X, c.Y, uv);
        const double du = std::fabs(c.u - uv[0]), dv = std::fabs(c.v - uv[1]);
        if (!(du <= worst && dv <= worst))
            fail_msg("corner %d at (%.2f, %.2f), truth (%.2f, %.2f)", corner_id(b, c), c.u, c.v, uv[0], uv[1]);
        e.e.push_back(du);
        e.e.push_back(dv);
    }
    return e;
}

void test_pinhole_views(void**)
{
    const BoardSpec b = parse_board(kKalibr);
    const Pinhole ph{900, 639.5, 479.5, 1280, 960};
    const ChartRenderer r(ph.camera(), b);
    Errors all;
    const double poses[][3] = {{0, 0, 0.9}, {0.3, 0.5, 1.0}, {-0.2, -0.7, 1.1}, {3.3, 0.4, 0.95}};
    for (const auto& q : poses) {
        const Pose pose = frontal_pose(b, q[0], q[1], q[2]);
        const cv::Mat img = as_mat(r.render(pose, ChartRenderOptions()));
        std::vector<Corner> corners;
        std::string reason;
        const bool ok = detect_view(img, b, DetectOptions(), corners, reason);
        if (!ok) fail_msg("pose (%g, %g, %g): %s", q[0], q[1], q[2], reason.c_str());
        assert_int_equal(corners.size(), 144);
        const Errors e = corner_errors(b, corners, [&](double X, double Y, double* uv) { ph.project(pose, X, Y, uv); }, 0.5);
        all.e.insert(all.e.end(), e.e.begin(), e.e.end());
    }
    std::printf("  pinhole: %zu corners, per axis median %.3f px, max %.3f px\n", all.e.size() / 2, all.median(),
                all.max());
    assert_below(all.median(), 0.05);
    assert_below(all.max(), 0.3);
}

// Views of a session through the 185 deg fisheye (noise-free observations:
// the exact pixels), rendered with the renderer's blur, vignetting and noise.
void test_fisheye_views(void**)
{
    SynthOptions so;
    so.lens = "fisheye185";
    so.views = kSanitizerBuild ? 2 : 6;
    so.noise_px = 0;
    so.heldout_views = 0;
    so.test_points_per_depth = 0;
    so.seed = 3;
    so.board_cols = so.board_rows = 12;
    so.square_m = 0.088;
    so.tag_spacing = 0.3;
    const SynthResult s = synthesize(so);
    const BoardSpec b = parse_board(kKalibr);
    const TruthModel truth(s.truth.lens);
    const ChartRenderer r(chart_camera(s.truth.lens), b);
    Errors all;
    size_t in_view = 0, found = 0;
    for (size_t k = 0; k < s.observations.views.size(); ++k) {
        const Pose& pose = s.truth.poses[k];
        const cv::Mat img = as_mat(r.render(pose, ChartRenderOptions()));
        std::vector<Corner> corners;
        std::string reason;
        const bool ok = detect_view(img, b, DetectOptions(), corners, reason);
        const size_t n = s.observations.views[k].corners.size();
        std::printf("  view %zu: %zu of %zu corners in view%s%s\n", k, corners.size(), n, ok ? "" : ", rejected: ",
                    reason.c_str());
        in_view += n;
        if (!ok) continue;
        found += corners.size();
        const Errors e = corner_errors(b, corners, [&](double X, double Y, double* uv) {
            double P[3];
            pose.chart_to_camera(X, Y, P);
            assert_true(truth.project(P, false, uv));
        }, 0.5);
        all.e.insert(all.e.end(), e.e.begin(), e.e.end());
    }
    std::printf("  fisheye: %zu of %zu corners, per axis median %.3f px, max %.3f px\n", found, in_view, all.median(),
                all.max());
    assert_above(double(found), 0.75 * double(in_view));
    assert_below(all.median(), 0.05);
    assert_below(all.max(), 0.5);
}

// The board partly out of the picture: the tags in view label their corners.
void test_partial_view(void**)
{
    const BoardSpec b = parse_board(kKalibr);
    const Pinhole ph{900, 639.5, 479.5, 1280, 960};
    const Pose pose = frontal_pose(b, 0.2, 0.3, 0.9, 0.5, -0.12);
    const cv::Mat img = as_mat(render_chart_view(ph.camera(), pose, b, ChartRenderOptions()));
    std::vector<Corner> corners;
    std::string reason;
    assert_true(detect_view(img, b, DetectOptions(), corners, reason));
    int right_half = 0;
    for (const Corner& c : corners) right_half += c.X > b.corner_x(b.cols - 1) / 2;
    std::printf("  partial: %zu of 144 corners, %d in the board's right half\n", corners.size(), right_half);
    assert_in_range(corners.size(), 30, 120);
    assert_true(right_half < int(corners.size()) / 3);  // the right part is out of view
    const Errors e = corner_errors(b, corners, [&](double X, double Y, double* uv) { ph.project(pose, X, Y, uv); }, 0.3);
    assert_below(e.median(), 0.05);
}

// The board seen from behind (a print on film, a view through a mirror): the
// picture mirrored. It must not come out as a board.
void test_mirrored_view(void**)
{
    const BoardSpec b = parse_board(kKalibr);
    const Pinhole ph{900, 639.5, 479.5, 1280, 960};
    const Pose pose = frontal_pose(b, 0.1, 0.3, 0.9);
    const cv::Mat img = as_mat(render_chart_view(ph.camera(), pose, b, ChartRenderOptions()));
    std::vector<Corner> corners;
    std::string reason;
    assert_true(detect_view(img, b, DetectOptions(), corners, reason));
    cv::Mat mirrored;
    cv::flip(img, mirrored, 1);
    assert_false(detect_view(mirrored, b, DetectOptions(), corners, reason));
    std::printf("  mirrored: %s\n", reason.c_str());
}

// The tags of a view placed exactly, as TagSeen.
std::vector<TagSeen> exact_tags(const BoardSpec& b, const Pinhole& ph, const Pose& pose)
{
    std::vector<TagSeen> tags;
    for (int r = 0; r < b.rows / 2; ++r)
        for (int c = 0; c < b.cols / 2; ++c) {
            TagSeen t;
            t.c = c;
            t.r = r;
            t.id = b.tag_id(c, r);
            static const int di[4] = {0, 1, 1, 0}, dj[4] = {0, 0, 1, 1};
            for (int q = 0; q < 4; ++q) {
                const int id = (2 * r + dj[q]) * b.cols + 2 * c + di[q];
                double uv[2];
                ph.project(pose, b.corner_x(id), b.corner_y(id), uv);
                t.p[size_t(q)] = cv::Point2f(float(uv[0]), float(uv[1]));
            }
            tags.push_back(t);
        }
    return tags;
}

// The validation itself: every tag read right but the whole mirrored (each tag
// still turning like a front view), one tag folded, one tag given a
// neighbour's id: each rejected; the exact view passes.
void test_validation(void**)
{
    const BoardSpec b = parse_board(kKalibr);
    const Pinhole ph{900, 639.5, 479.5, 1280, 960};
    const Pose pose = frontal_pose(b, 0.4, 0.5, 0.9);
    const std::vector<TagSeen> exact = exact_tags(b, ph, pose);
    std::string reason;
    assert_true(validate_tags(exact, b, 0.25, reason));
    std::vector<TagSeen> mirrored = exact;
    for (TagSeen& t : mirrored) {
        for (cv::Point2f& p : t.p) p.x = float(ph.w - 1) - p.x;
        t.p = {t.p[1], t.p[0], t.p[3], t.p[2]};  // clockwise again
    }
    assert_false(validate_tags(mirrored, b, 0.25, reason));
    std::printf("  mirrored tags: %s\n", reason.c_str());
    assert_non_null(std::strstr(reason.c_str(), "off where its neighbour"));
    std::vector<TagSeen> folded = exact;
    std::swap(folded[7].p[1], folded[7].p[3]);
    assert_false(validate_tags(folded, b, 0.25, reason));
    assert_non_null(std::strstr(reason.c_str(), "folded or seen mirrored"));
    std::vector<TagSeen> misread = exact;
    misread[14].id = misread[15].id;  // read as its right-hand neighbour, placed there
    misread[14].c = misread[15].c;
    misread.erase(misread.begin() + 15);
    assert_false(validate_tags(misread, b, 0.25, reason));
    std::printf("  misread tag: %s\n", reason.c_str());
}

// Two copies of the board in one picture: every tag seen twice.
void test_two_boards(void**)
{
    const BoardSpec b = parse_board(kKalibr);
    const Pinhole ph{900, 319.5, 479.5, 640, 960};
    const cv::Mat one = as_mat(render_chart_view(ph.camera(), frontal_pose(b, 0.1, 0.2, 1.3), b, ChartRenderOptions()));
    std::vector<Corner> corners;
    std::string reason;
    assert_true(detect_view(one, b, DetectOptions(), corners, reason));
    cv::Mat two;
    cv::hconcat(one, one, two);
    assert_false(detect_view(two, b, DetectOptions(), corners, reason));
    std::printf("  two boards: %s\n", reason.c_str());
    assert_non_null(std::strstr(reason.c_str(), "board found twice"));
}

// Images with no board: blank, saturated, tiny, noise, a checkerboard, 16-bit:
// each a reason, no corner, no crash.
void test_no_board(void**)
{
    const BoardSpec b = parse_board(kKalibr);
    cv::Mat noise(480, 640, CV_8UC1);
    cv::randu(noise, 0, 256);
    BoardSpec cb;
    cb.cols = 9;
    cb.rows = 6;
    cb.square_m = 0.03;
    const Pinhole ph{900, 639.5, 479.5, 1280, 960};
    const cv::Mat checker = as_mat(render_chart_view(ph.camera(), frontal_pose(cb, 0.1, 0.2, 0.5), cb, ChartRenderOptions()));
    const cv::Mat images[] = {cv::Mat(480, 640, CV_8UC1, cv::Scalar(0)), cv::Mat(480, 640, CV_8UC1, cv::Scalar(255)),
                              cv::Mat(5, 7, CV_8UC1, cv::Scalar(128)), noise, checker,
                              cv::Mat(480, 640, CV_16UC1, cv::Scalar(1000))};
    for (const cv::Mat& img : images) {
        std::vector<Corner> corners;
        std::string reason;
        assert_false(detect_view(img, b, DetectOptions(), corners, reason));
        assert_true(corners.empty());
        assert_false(reason.empty());
        std::printf("  %dx%d: %s\n", img.cols, img.rows, reason.c_str());
    }
}

// What a user runs: synth renders an AprilGrid session, detect reads it with
// the spec synth printed, calibrate fits the camera.
void test_synth_detect_calibrate(void**)
{
    const TempDir tmp("axcam-aprilgrid");
    const std::string dir = tmp.path.string();
    Run r = run_axcam_logged("synth --views 8 --board 6x6 --square 0.088 --render aprilgrid:0.3 --seed 5 -o " + dir);
    assert_int_equal(r.status, 0);
    assert_non_null(std::strstr(r.out.c_str(), "(board aprilgrid:6x6:0.088:0.3)"));
    r = run_axcam_logged("detect " + dir + "/images/*.png --board aprilgrid:6x6:0.088:0.3 -o " + dir + "/det.json");
    assert_int_equal(r.status, 0);
    assert_non_null(std::strstr(r.out.c_str(), "8 of 8 images used"));
    r = run_axcam_logged("calibrate " + dir + "/det.json -o " + dir + "/cam.axc");
    assert_int_equal(r.status, 0);
    const size_t at = r.out.find("RMS 0");
    assert_true(at != std::string::npos);
    double rms = 0;
    assert_int_equal(std::sscanf(r.out.c_str() + at, "RMS %lf", &rms), 1);
    assert_below(rms, 0.1);
    r = run_axcam_logged("synth --board 6x6 --render aprilgrid:2 -o " + dir + "/x");
    assert_int_equal(r.status, 2);
    assert_non_null(std::strstr(r.out.c_str(), "aprilgrid[:SPACING] expects SPACING in (0, 1]"));
}

}  // namespace

int main()
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_spec),
        cmocka_unit_test(test_layout_against_kalibr),
        cmocka_unit_test(test_tags_as_kalibr_prints_them),
        cmocka_unit_test(test_pinhole_views),
        cmocka_unit_test(test_fisheye_views),
        cmocka_unit_test(test_partial_view),
        cmocka_unit_test(test_mirrored_view),
        cmocka_unit_test(test_validation),
        cmocka_unit_test(test_two_boards),
        cmocka_unit_test(test_no_board),
        cmocka_unit_test(test_synth_detect_calibrate),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
