// test_render_chart.cpp — rendered chart images (render_chart.*): corner
// labelling against OpenCV's detectors on frontal pinhole renders (ChArUco and
// checkerboard), corner positions in a fisheye render of a synthetic session,
// determinism, the effect of noise, blur and vignetting, render_session's
// files. AXCAM_RENDER_BENCH=1 also times a full 36-view session.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "vision/board.hpp"
#include "io/image_io.hpp"
#include "sim/render_chart.hpp"
#include "sim/synth.hpp"
#include "sim/truth_lens.hpp"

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

using namespace axcam;

namespace {

constexpr double kPi = 3.14159265358979323846;

double bilinear(const cv::Mat& m, double u, double v)
{
    const int x = int(std::floor(u)), y = int(std::floor(v));
    if (x < 0 || y < 0 || x + 1 >= m.cols || y + 1 >= m.rows) return NAN;
    const double a = u - x, b = v - y;
    auto at = [&](int yy, int xx) { return double(m.at<uint8_t>(yy, xx)); };
    return (1 - a) * (1 - b) * at(y, x) + a * (1 - b) * at(y, x + 1) + (1 - a) * b * at(y + 1, x) +
           a * b * at(y + 1, x + 1);
}

// ---- labelling --------------------------------------------------------------------

void charuco_case(double roll, double tilt)
{
    const BoardSpec b = parse_board("charuco:9x6:0.03:0.022:DICT_5X5_1000");
    const Pinhole ph{900, 639.5, 479.5, 1280, 960};
    const Pose pose = frontal_pose(b, roll, tilt, 0.42, 0.01, -0.005);
    ChartRenderOptions o;
    o.vignetting = 0.2;
    const cv::Mat img = as_mat(render_chart_view(ph.camera(), pose, b, o));

    const cv::Ptr<cv::aruco::Dictionary> dict = cv::aruco::getPredefinedDictionary(aruco_dictionary_id(b.dictionary));
    const cv::Ptr<cv::aruco::CharucoBoard> cb =
        cv::aruco::CharucoBoard::create(b.cols + 1, b.rows + 1, float(b.square_m), float(b.marker_m), dict);
    std::vector<std::vector<cv::Point2f>> markers;
    std::vector<int> marker_ids;
    // sub-pixel marker corners, as a detector would use them: the homography
    // that seeds the ChArUco corners' refinement starts close enough
    const cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
    params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
    cv::aruco::detectMarkers(img, dict, markers, marker_ids, params);
    const int expected_markers = ((b.cols + 1) * (b.rows + 1)) / 2;
    if (int(marker_ids.size()) < expected_markers * 9 / 10)
        fail_msg("only %zu of %d markers detected", marker_ids.size(), expected_markers);
    std::vector<cv::Point2f> corners;
    std::vector<int> ids;
    cv::aruco::interpolateCornersCharuco(markers, marker_ids, img, cb, corners, ids);
    if (int(ids.size()) < b.corner_count() * 9 / 10)
        fail_msg("only %zu of %d ChArUco corners", ids.size(), b.corner_count());
    // OpenCV 4.6's interpolateCornersCharuco refines with a window reaching
    // towards the markers and stops at 0.1 px steps: its corners are off by up
    // to ~1.3 px. That is plenty to prove the labels (a wrong id is a square,
    // > 50 px, away); the positions are checked after the usual cornerSubPix.
    std::vector<cv::Point2f> refined = corners;
    cv::cornerSubPix(img, refined, cv::Size(5, 5), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-5));
    double worst_label = 0, worst = 0;
    for (size_t k = 0; k < ids.size(); ++k) {
        assert_true(ids[k] >= 0 && ids[k] < b.corner_count());
        double uv[2];
        ph.project(pose, b.corner_x(ids[k]), b.corner_y(ids[k]), uv);
        worst_label = std::max(worst_label, double(std::hypot(corners[k].x - uv[0], corners[k].y - uv[1])));
        worst = std::max(worst, double(std::hypot(refined[k].x - uv[0], refined[k].y - uv[1])));
    }
    std::printf("  charuco roll %.0f tilt %.0f deg: %zu corners, worst %.3f px as interpolated, %.3f px refined\n",
                roll * 180 / kPi, tilt * 180 / kPi, ids.size(), worst_label, worst);
    assert_below(worst_label, 2.0);
    assert_below(worst, 0.2);
}

void test_charuco_labelling(void**)
{
    charuco_case(0, 0);
    charuco_case(25 * kPi / 180, 20 * kPi / 180);
    charuco_case(170 * kPi / 180, -15 * kPi / 180);  // upside down: labels follow the markers, not the image
}

void checkerboard_case(const BoardSpec& b, double roll, double tilt)
{
    const Pinhole ph{900, 639.5, 479.5, 1280, 960};
    const Pose pose = frontal_pose(b, roll, tilt, 0.45);
    ChartRenderOptions o;
    const cv::Mat img = as_mat(render_chart_view(ph.camera(), pose, b, o));
    std::vector<cv::Point2f> found;
    assert_true(cv::findChessboardCornersSB(img, cv::Size(b.cols, b.rows), found, cv::CALIB_CB_ACCURACY));
    assert_int_equal(int(found.size()), b.corner_count());
    double forward = 0, reverse = 0;
    const int n = b.corner_count();
    for (int id = 0; id < n; ++id) {
        double uv[2];
        ph.project(pose, b.corner_x(id), b.corner_y(id), uv);
        forward = std::max(forward, double(std::hypot(found[id].x - uv[0], found[id].y - uv[1])));
        reverse = std::max(reverse, double(std::hypot(found[n - 1 - id].x - uv[0], found[n - 1 - id].y - uv[1])));
    }
    std::printf("  checkerboard %dx%d roll %.0f: worst %.3f px (forward) / %.3f px (reversed)\n", b.cols, b.rows,
                roll * 180 / kPi, forward, reverse);
    assert_below(std::min(forward, reverse), 0.2);
}

void test_checkerboard_labelling(void**)
{
    const BoardSpec b = parse_board("checkerboard:9x6:0.03");
    checkerboard_case(b, 0, 0);
    checkerboard_case(b, 20 * kPi / 180, 25 * kPi / 180);
}

// The centre of the outer squares: the corner (i, j) at (i s, j s), the
// top-left square (chart [-s, 0)^2) black, one square beyond the inner corners.
void test_checkerboard_layout(void**)
{
    const BoardSpec b = parse_board("checkerboard:4x3:0.05");
    const Pinhole ph{1000, 399.5, 299.5, 800, 600};
    const Pose pose = frontal_pose(b, 0, 0, 0.6);
    ChartRenderOptions o;
    o.noise_sigma = 0;
    o.vignetting = 0;
    const cv::Mat img = as_mat(render_chart_view(ph.camera(), pose, b, o));
    const double s = b.square_m;
    auto level = [&](double X, double Y) {
        double uv[2];
        ph.project(pose, X, Y, uv);
        return bilinear(img, uv[0], uv[1]);
    };
    assert_below(level(-0.5 * s, -0.5 * s), 40);                // top-left square: black
    assert_above(level(0.5 * s, -0.5 * s), 200);                // its neighbour along X: white
    assert_above(level(-0.5 * s, 0.5 * s), 200);                // and along Y
    assert_above(level(b.cols * s - 0.5 * s, b.rows * s - 0.5 * s), 200);  // square (4, 3): odd parity, white
    assert_below(level(b.cols * s - 1.5 * s, b.rows * s - 0.5 * s), 40);   // square (3, 3): black
    assert_above(level(-1.5 * s, -1.5 * s), 200);               // the paper margin: white
    assert_above(level(b.cols * s + 0.5 * s, 0.5 * s), 200);
    const double bg = level(-3 * s, 0.5 * s);                   // beyond the paper: background grey
    assert_true(bg > 80 && bg < 170);
}

// ---- a fisheye session ------------------------------------------------------------

void test_fisheye_session_corners(void**)
{
    SynthOptions so;
    so.lens = "fisheye185";
    so.views = 4;
    so.noise_px = 0;
    so.heldout_views = 0;
    so.test_points_per_depth = 0;
    so.seed = 7;
    const SynthResult s = synthesize(so);
    BoardSpec b;
    b.kind = BoardSpec::Checkerboard;
    b.cols = so.board_cols;
    b.rows = so.board_rows;
    b.square_m = so.square_m;
    const TruthModel truth(s.truth.lens);
    const ChartRenderer r(chart_camera(s.truth.lens), b);
    ChartRenderOptions o;
    int tested = 0, alternating = 0, refined = 0;
    double sum_err = 0;
    for (size_t k = 0; k < s.observations.views.size(); ++k) {
        const Pose& pose = s.truth.poses[k];
        const cv::Mat img = as_mat(r.render(pose, o));
        std::vector<cv::Point2f> starts, at;
        for (const Corner& c : s.observations.views[k].corners) {
            // the four quadrants, a quarter square from the corner along the chart axes
            double q[4];
            bool ok = true;
            for (int n = 0; n < 4; ++n) {
                const double X = c.X + (n & 1 ? 0.25 : -0.25) * b.square_m;
                const double Y = c.Y + (n & 2 ? 0.25 : -0.25) * b.square_m;
                double P[3], uv[2];
                for (int i = 0; i < 3; ++i) P[i] = pose.R[3 * i] * X + pose.R[3 * i + 1] * Y + pose.t[i];
                if (!truth.project(P, false, uv)) ok = false;
                else q[n] = bilinear(img, uv[0], uv[1]);
                if (!(q[n] == q[n])) ok = false;
            }
            if (!ok) continue;
            ++tested;
            // corner (i, j): the squares (-,-) and (+,+) share the parity of i + j, even = black
            const int i = int(std::lround(c.X / b.square_m)), j = int(std::lround(c.Y / b.square_m));
            const double diag = (q[0] + q[3]) / 2, anti = (q[1] + q[2]) / 2;
            const bool black_diag = ((i + j) & 1) == 0;
            if ((black_diag ? anti - diag : diag - anti) > 60 && std::fabs(q[0] - q[3]) < 60 &&
                std::fabs(q[1] - q[2]) < 60)
                ++alternating;
            // the saddle point: cornerSubPix from a start 0.8 px off comes back to the truth
            starts.push_back(cv::Point2f(float(c.u + 0.8), float(c.v - 0.6)));
            at.push_back(cv::Point2f(float(c.u), float(c.v)));
        }
        if (starts.empty()) continue;
        std::vector<cv::Point2f> sub = starts;
        cv::cornerSubPix(img, sub, cv::Size(3, 3), cv::Size(-1, -1),
                         cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
        for (size_t n = 0; n < sub.size(); ++n) {
            const double e = std::hypot(sub[n].x - at[n].x, sub[n].y - at[n].y);
            if (e < 0.3) ++refined;
            sum_err += std::min(e, 2.0);
        }
    }
    std::printf("  fisheye: %d corners, %d alternate, %d refine to < 0.3 px (mean %.3f px)\n", tested, alternating,
                refined, tested ? sum_err / tested : 0.0);
    assert_above(tested, 200);
    assert_above(alternating, 0.95 * tested);
    assert_above(refined, 0.85 * tested);
}

// ---- determinism and the image-formation parameters --------------------------------

void test_determinism(void**)
{
    const BoardSpec b = parse_board("charuco:5x4:0.04");
    const Pinhole ph{500, 319.5, 239.5, 640, 480};
    const Pose pose = frontal_pose(b, 0.3, 0.4, 0.35);
    ChartRenderOptions o;
    o.seed = 42;
    const Image a = render_chart_view(ph.camera(), pose, b, o);
    const Image c = ChartRenderer(ph.camera(), b, 1).render(pose, o);  // one thread: same bytes
    assert_true(a.pixels == c.pixels);
    const ChartRenderer two(ph.camera(), b, 2);
    assert_true(two.render(pose, o).pixels == a.pixels);
    o.seed = 43;
    assert_false(two.render(pose, o).pixels == a.pixels);
}

void test_noise_blur_vignetting(void**)
{
    const BoardSpec b = parse_board("checkerboard:6x5:0.04");
    const Pinhole ph{600, 399.5, 299.5, 800, 600};
    const Pose pose = frontal_pose(b, 0.2, 0.3, 0.4);
    const ChartRenderer r(ph.camera(), b, 2);

    // noise: the difference of two seeds has variance 2 sigma^2 (+ rounding)
    ChartRenderOptions o;
    o.noise_sigma = 3.0;
    o.vignetting = 0;
    o.seed = 5;
    const Image n1 = r.render(pose, o);
    o.seed = 6;
    const Image n2 = r.render(pose, o);
    double ss = 0;
    size_t count = 0;
    for (size_t i = 0; i < n1.pixels.size(); ++i) {
        if (n1.pixels[i] < 15 || n1.pixels[i] > 240) continue;  // away from clipping
        const double d = double(n1.pixels[i]) - n2.pixels[i];
        ss += d * d;
        ++count;
    }
    const double sigma = std::sqrt(std::max(0.0, ss / count / 2 - 1.0 / 12));
    std::printf("  noise: requested 3.0, measured %.3f\n", sigma);
    assert_true(std::fabs(sigma - 3.0) < 0.15);

    // blur: the renderer's blur is a Gaussian of the unblurred render
    o.noise_sigma = 0;
    o.blur_sigma_px = 0;
    const cv::Mat sharp = as_mat(r.render(pose, o));
    o.blur_sigma_px = 1.5;
    const cv::Mat blurred = as_mat(r.render(pose, o));
    cv::Mat expect, sharpf;
    sharp.convertTo(sharpf, CV_32F);
    cv::GaussianBlur(sharpf, expect, cv::Size(0, 0), 1.5, 1.5, cv::BORDER_REPLICATE);
    double worst = 0, changed = 0;
    for (int y = 0; y < sharp.rows; ++y)
        for (int x = 0; x < sharp.cols; ++x) {
            worst = std::max(worst, std::fabs(double(expect.at<float>(y, x)) - blurred.at<uint8_t>(y, x)));
            changed = std::max(changed, std::fabs(double(sharp.at<uint8_t>(y, x)) - blurred.at<uint8_t>(y, x)));
        }
    std::printf("  blur: largest change %.0f levels, largest deviation from a Gaussian %.2f\n", changed, worst);
    assert_below(worst, 1.01);  // the rounding of the sharp image
    assert_above(changed, 50);

    // vignetting: the ratio to the unvignetted image follows the falloff
    o.blur_sigma_px = 0.6;
    o.vignetting = 0;
    const cv::Mat flat = as_mat(r.render(pose, o));
    o.vignetting = 0.35;
    const cv::Mat vig = as_mat(r.render(pose, o));
    const double R = ph.camera().vignetting_radius_px;
    double worst_gain = 0;
    for (int y = 0; y < flat.rows; y += 3)
        for (int x = 0; x < flat.cols; x += 3) {
            const double f = flat.at<uint8_t>(y, x);
            if (f < 100) continue;
            const double s = std::min(1.0, std::hypot(x - ph.cx, y - ph.cy) / R);
            const double gain = 1 - 0.35 * s * s * (2 - s * s);
            worst_gain = std::max(worst_gain, std::fabs(vig.at<uint8_t>(y, x) - gain * f));
        }
    std::printf("  vignetting: worst deviation from the falloff %.2f levels\n", worst_gain);
    assert_below(worst_gain, 1.0);
    // the corner of the image is darker than the centre by about 0.35 * (its s)
    const double s_corner = std::min(1.0, std::hypot(ph.cx, ph.cy) / R);
    assert_true(s_corner > 0.99);
}

void test_bad_options(void**)
{
    const BoardSpec b = parse_board("checkerboard:4x3:0.05");
    const Pinhole ph{300, 99.5, 79.5, 200, 160};
    const Pose pose = frontal_pose(b, 0, 0, 0.5);
    ChartRenderOptions o;
    o.supersampling = 0;
    bool threw = false;
    try {
        render_chart_view(ph.camera(), pose, b, o);
    } catch (const std::invalid_argument&) {
        threw = true;
    }
    assert_true(threw);
    o = ChartRenderOptions();
    o.vignetting = 1.5;
    threw = false;
    try {
        render_chart_view(ph.camera(), pose, b, o);
    } catch (const std::invalid_argument&) {
        threw = true;
    }
    assert_true(threw);
    // the spelled-out overload gives the same image as the ChartCamera one
    o = ChartRenderOptions();
    const ChartCamera c = ph.camera();
    const Image a = render_chart_view(c, pose, b, o);
    const Image d = render_chart_view(c.ray, c.width, c.height, pose, b, o, c.vignetting_radius_px, c.cx, c.cy);
    assert_true(a.pixels == d.pixels);
}

// ---- render_session ---------------------------------------------------------------

void test_render_session(void**)
{
    SynthOptions so;
    so.views = 2;
    so.heldout_views = 1;
    so.test_points_per_depth = 0;
    const SynthResult s = synthesize(so);
    BoardSpec b;
    b.cols = so.board_cols;
    b.rows = so.board_rows;
    b.square_m = so.square_m;
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("axcam_render_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir);
    ChartRenderOptions o;
    o.seed = 9;
    std::vector<std::string> written;
    const auto t0 = std::chrono::steady_clock::now();
    render_session(s, b, o, dir.string(), &written, true);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("  render_session: 3 images of %dx%d in %.2f s\n", s.truth.lens.image_width,
                s.truth.lens.image_height, secs);
    assert_int_equal(int(written.size()), 3);
    assert_string_equal(written[0].c_str(), (dir / "images" / (s.observations.views[0].name + ".png")).c_str());
    assert_string_equal(written[2].c_str(), (dir / "images" / (s.truth.heldout_views[0].name + ".png")).c_str());
    const Image back = read_image(written[1], true);
    assert_int_equal(int(back.width), s.truth.lens.image_width);
    assert_int_equal(int(back.height), s.truth.lens.image_height);
    ChartRenderOptions o1 = o;
    o1.seed = 9 ^ 1;  // view 1's seed
    const Image direct = ChartRenderer(chart_camera(s.truth.lens), b).render(s.truth.poses[1], o1);
    assert_true(direct.pixels == back.pixels);
    std::filesystem::remove_all(dir);
}

// AXCAM_RENDER_BENCH=1: the default 36-view session at 2448 x 2048.
void test_bench(void**)
{
    if (!std::getenv("AXCAM_RENDER_BENCH")) {
        std::printf("  (AXCAM_RENDER_BENCH=1 times a 36-view session)\n");
        return;
    }
    SynthOptions so;
    const SynthResult s = synthesize(so);
    BoardSpec b;
    b.cols = so.board_cols;
    b.rows = so.board_rows;
    b.square_m = so.square_m;
    const char* kind = std::getenv("AXCAM_RENDER_BENCH");
    if (std::string(kind) == "charuco") b = parse_board("charuco:14x10:0.04");
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("axcam_render_bench_" + std::to_string(::getpid()));
    const auto t0 = std::chrono::steady_clock::now();
    render_session(s, b, ChartRenderOptions(), dir.string());
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("  bench: %zu views in %.1f s\n", s.truth.poses.size(), secs);
    std::filesystem::remove_all(dir);
}

}  // namespace

int main()
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_charuco_labelling),
        cmocka_unit_test(test_checkerboard_labelling),
        cmocka_unit_test(test_checkerboard_layout),
        cmocka_unit_test(test_fisheye_session_corners),
        cmocka_unit_test(test_determinism),
        cmocka_unit_test(test_noise_blur_vignetting),
        cmocka_unit_test(test_bad_options),
        cmocka_unit_test(test_render_session),
        cmocka_unit_test(test_bench),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
