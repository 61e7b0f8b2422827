// test_detect.cpp — chart detection (detect.hpp): the real fisheye images of
// ../shared/data/ocam-fisheye2 (skipped when absent) calibrated with every
// model and compared with OCamCalib's own calibration; synthetic ChArUco and
// checkerboard images warped by a known homography (positions and labels);
// and bad inputs, each with its status while the rest of the run goes on.
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "axcam.h"
#include "vision/board.hpp"
#include "calib/calibrate.hpp"
#include "vision/detect.hpp"
#include "core/model_math.hpp"
#include "core/pose_fit.hpp"

// CMocka last: its macros (fail, ...) clash with the C++ library.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}

using namespace axcam;

namespace {

const std::string data_dir = AXC_TEST_SOURCE_DIR "/../../shared/data/ocam-fisheye2";
// A folder of this process's own, so that parallel runs cannot collide.
const std::string tmp_dir = "/tmp/axcam-detect-test-" + std::to_string(getpid());

bool exists(const std::string& p)
{
    struct stat st;
    return stat(p.c_str(), &st) == 0;
}

struct Residuals {
    double rms = 0, worst_view_rms = 0, max_px = 0;
    int corners = 0, failed = 0;
    std::string worst;  // where max_px is
};

Residuals residuals(const Intrinsics<double>& m, const Observations& obs, const std::vector<Pose>& poses)
{
    Residuals r;
    double sum = 0;
    for (size_t v = 0; v < obs.views.size(); ++v) {
        double vsum = 0;
        for (const Corner& c : obs.views[v].corners) {
            const Pose& p = poses[v];
            double P[3], uv[2];
            for (int k = 0; k < 3; ++k) P[k] = p.R[3 * k] * c.X + p.R[3 * k + 1] * c.Y + p.t[k];
            if (!project_point(m, P, uv)) {
                ++r.failed;
                continue;
            }
            const double e2 = (uv[0] - c.u) * (uv[0] - c.u) + (uv[1] - c.v) * (uv[1] - c.v);
            vsum += e2;
            sum += e2;
            if (std::sqrt(e2) > r.max_px) {
                r.max_px = std::sqrt(e2);
                char buf[120];
                std::snprintf(buf, sizeof buf, "%s (%.3f, %.3f) at %.1f %.1f", obs.views[v].name.c_str(), c.X, c.Y,
                              c.u, c.v);
                r.worst = buf;
            }
            ++r.corners;
        }
        r.worst_view_rms = std::max(r.worst_view_rms, std::sqrt(vsum / double(obs.views[v].corners.size())));
    }
    r.rms = std::sqrt(sum / std::max(1, r.corners));
    return r;
}

std::vector<std::string> real_images()
{
    std::vector<std::string> paths;
    for (int k = 1; k <= 16; ++k) paths.push_back(data_dir + "/Fisheye2_" + std::to_string(k) + ".jpg");
    return paths;
}

// Real data: 6x8 inner corners, 117 mm squares (../shared/data/README.md).
// Measured: all 16 images found; RMS 0.086 / 0.087 / 0.116 px (noncentral /
// central / ocam), worst view 0.17 px, largest corner residual 0.46 px;
// OCamCalib's own calibration with refitted poses 0.27 px RMS.
void test_real_images(void**)
{
    if (!exists(data_dir + "/Fisheye2_1.jpg")) {
        std::printf("  SKIP: %s absent (real fisheye images are not part of a fresh clone)\n", data_dir.c_str());
        skip();
    }
    const BoardSpec board = parse_board("checkerboard:6x8:0.117");
    const Detection d = detect_images(real_images(), board);
    int used = 0;
    for (const ImageStatus& s : d.status) {
        std::printf("  %s: %s, %d corners %s\n", s.image.substr(s.image.rfind('/') + 1).c_str(),
                    s.used ? "used" : "rejected", s.corners, s.reason.c_str());
        used += s.used;
        if (s.used) assert_int_equal(s.corners, 48);
    }
    std::printf("  found in %d of %zu images\n", used, d.status.size());
    assert_true(used >= 14);
    assert_int_equal(d.observations.image_width, 748);
    assert_int_equal(d.observations.image_height, 480);
    assert_int_equal(int(d.observations.views.size()), used);
    assert_string_equal(d.observations.views[0].name.c_str(), "Fisheye2_1");

    // No mislabelled corner: a wrong label costs a whole square (~20-60 px).
    const ModelKind models[] = {ModelKind::noncentral, ModelKind::central, ModelKind::ocam};
    double rms[3] = {0, 0, 0};
    std::vector<Pose> start;
    for (int k = 0; k < 3; ++k) {
        CalibrationOptions o;
        o.model = models[k];
        if (o.model == ModelKind::noncentral) o.shift_params = 2;
        const CalibrationResult r = calibrate(d.observations, o);
        const Residuals res = residuals(intrinsics_from_params(r.params), d.observations, r.poses);
        std::printf("  %-10s rms %.3f px, worst view %.3f px, largest corner residual %.3f px (%s)\n",
                    to_string(models[k]), r.rms_px, res.worst_view_rms, res.max_px, res.worst.c_str());
        for (bool u : r.view_used) assert_true(u);
        assert_int_equal(res.failed, 0);
        assert_true(res.worst_view_rms < 0.5);
        assert_true(res.max_px < 1.5);
        rms[k] = r.rms_px;
        if (o.model == ModelKind::central) start = r.poses;
    }

    // OCamCalib's calibration of this camera, poses refitted on our corners.
    std::ifstream f(data_dir + "/ocamcalib_calib_results.txt");
    const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    axc_params p;
    assert_int_equal(axc_params_from_ocamcalib(&p, text.data(), text.size()), AXC_OK);
    const Intrinsics<double> m = intrinsics_from_params(p);
    const Projector project = [&](const double P[3], double uv[2]) { return project_point(m, P, uv); };
    std::vector<Pose> poses(d.observations.views.size());
    for (size_t v = 0; v < poses.size(); ++v)
        assert_true(fit_pose(d.observations.views[v].corners, project, start[v], poses[v]));
    const Residuals oc = residuals(m, d.observations, poses);
    std::printf("  OCamCalib  rms %.3f px, worst view %.3f px, largest corner residual %.3f px (its own "
                "calibration, poses refitted)\n", oc.rms, oc.worst_view_rms, oc.max_px);
    assert_int_equal(oc.failed, 0);
    assert_true(rms[0] < oc.rms);
    assert_true(rms[1] < oc.rms);
}

// ---- synthetic images -------------------------------------------------------

constexpr int kSquarePx = 100, kMarginPx = 50;

// A drawn board (kSquarePx per square, kMarginPx white margin) and the pixel
// of its inner corner (i, j), pixel centres at integers: the square edges of
// the drawing lie between pixels.
cv::Point2d drawn_corner(int i, int j)
{
    return {(i + 1) * kSquarePx + kMarginPx - 0.5, (j + 1) * kSquarePx + kMarginPx - 0.5};
}

cv::Mat draw_charuco(const BoardSpec& b)
{
    auto dict = cv::aruco::getPredefinedDictionary(aruco_dictionary_id(b.dictionary));
    auto cb = cv::aruco::CharucoBoard::create(b.cols + 1, b.rows + 1, float(b.square_m), float(b.marker_m), dict);
    cv::Mat img;
    cb->draw(cv::Size((b.cols + 1) * kSquarePx + 2 * kMarginPx, (b.rows + 1) * kSquarePx + 2 * kMarginPx), img,
             kMarginPx, 1);
    return img;
}

cv::Mat draw_checkerboard(const BoardSpec& b)
{
    cv::Mat img((b.rows + 1) * kSquarePx + 2 * kMarginPx, (b.cols + 1) * kSquarePx + 2 * kMarginPx, CV_8U,
                cv::Scalar(255));
    for (int j = 0; j <= b.rows; ++j)
        for (int i = 0; i <= b.cols; ++i)
            if ((i + j) % 2 == 0)
                img(cv::Rect(kMarginPx + i * kSquarePx, kMarginPx + j * kSquarePx, kSquarePx, kSquarePx)).setTo(0);
    return img;
}

const cv::Size kImage(1280, 960);

cv::Matx33d homography()
{
    return cv::Matx33d(0.62, 0.07, 170, -0.05, 0.58, 150, 1.2e-4, 6e-5, 1);
}

// The drawing seen through H: blurred first (the warp shrinks it), grey
// background, a little contrast loss as a camera would give.
cv::Mat warp(const cv::Mat& drawn, const cv::Matx33d& H)
{
    cv::Mat blurred, out;
    cv::GaussianBlur(drawn, blurred, cv::Size(0, 0), 0.8);
    cv::warpPerspective(blurred, out, cv::Mat(H), kImage, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(128));
    out.convertTo(out, CV_8U, 0.8, 20);
    return out;
}

cv::Point2d apply(const cv::Matx33d& H, const cv::Point2d& p)
{
    const cv::Vec3d q = H * cv::Vec3d(p.x, p.y, 1);
    return {q[0] / q[2], q[1] / q[2]};
}

// Every corner at its id's chart position and within tol_px of the truth
// (truth(i, j): its pixel); returns the largest error.
template <typename Truth>
double check_corners(const BoardSpec& b, const std::vector<Corner>& corners, Truth truth, double tol_px)
{
    double worst = 0;
    for (const Corner& c : corners) {
        const int i = int(std::lround(c.X / b.square_m)), j = int(std::lround(c.Y / b.square_m));
        assert_true(std::fabs(c.X - i * b.square_m) < 1e-12 && std::fabs(c.Y - j * b.square_m) < 1e-12);
        assert_true(i >= 0 && i < b.cols && j >= 0 && j < b.rows);
        const cv::Point2d t = truth(i, j);
        const double e = std::hypot(c.u - t.x, c.v - t.y);
        if (!(e < tol_px)) std::printf("  corner (%d, %d) at %.3f %.3f, truth %.3f %.3f\n", i, j, c.u, c.v, t.x, t.y);
        assert_true(e < tol_px);
        worst = std::max(worst, e);
    }
    return worst;
}

void test_charuco_warped(void**)
{
    const BoardSpec b = parse_board("charuco:8x6:0.04");
    const cv::Matx33d H = homography();
    const cv::Mat img = warp(draw_charuco(b), H);
    std::vector<Corner> corners;
    std::string reason;
    assert_true(detect_view(img, b, DetectOptions{}, corners, reason));
    assert_int_equal(int(corners.size()), b.corner_count());
    for (size_t k = 1; k < corners.size(); ++k)  // ordered by id
        assert_true(corners[k].Y > corners[k - 1].Y || (corners[k].Y == corners[k - 1].Y && corners[k].X > corners[k - 1].X));
    const double worst = check_corners(b, corners, [&](int i, int j) { return apply(H, drawn_corner(i, j)); }, 0.1);
    std::printf("  ChArUco 8x6 through a homography: %zu corners, largest error %.3f px\n", corners.size(), worst);
}

// One marker of the board printed a second time beside it (a misread marker
// looks the same to the detector): its id is dropped, the board is still
// found and every corner still right.
void test_charuco_one_repeated_marker(void**)
{
    const BoardSpec b = parse_board("charuco:8x6:0.04");
    const cv::Matx33d H = homography();
    cv::Mat img = warp(draw_charuco(b), H);
    auto dict = cv::aruco::getPredefinedDictionary(aruco_dictionary_id(b.dictionary));
    cv::Mat marker;
    cv::aruco::drawMarker(dict, 3, 60, marker, 1);
    cv::Mat framed(80, 80, CV_8U, cv::Scalar(255));
    marker.copyTo(framed(cv::Rect(10, 10, 60, 60)));
    framed.copyTo(img(cv::Rect(kImage.width - 100, kImage.height - 100, 80, 80)));
    std::vector<Corner> corners;
    std::string reason;
    assert_true(detect_view(img, b, DetectOptions{}, corners, reason));
    assert_true(int(corners.size()) >= b.corner_count() - 4);  // corners that needed marker 3 may go
    const double worst = check_corners(b, corners, [&](int i, int j) { return apply(H, drawn_corner(i, j)); }, 0.1);
    std::printf("  ChArUco 8x6 with marker 3 printed twice: %zu corners, largest error %.3f px\n", corners.size(),
                worst);
}

void test_charuco_partial(void**)
{
    const BoardSpec b = parse_board("charuco:8x6:0.04");
    cv::Mat drawn = draw_charuco(b);
    // cut off the right half of the board: from the middle of square column 5
    const int cut = kMarginPx + int(4.5 * kSquarePx);
    drawn(cv::Rect(cut, 0, drawn.cols - cut, drawn.rows)).setTo(255);
    const cv::Matx33d H = homography();
    const cv::Mat img = warp(drawn, H);
    std::vector<Corner> corners;
    std::string reason;
    assert_true(detect_view(img, b, DetectOptions{}, corners, reason));
    for (const Corner& c : corners) assert_true(c.X < 4 * b.square_m + 1e-9);  // none from the cut half
    assert_true(corners.size() >= 15);
    const double worst = check_corners(b, corners, [&](int i, int j) { return apply(H, drawn_corner(i, j)); }, 0.1);
    std::printf("  ChArUco, right half cut off: %zu corners, largest error %.3f px\n", corners.size(), worst);

    // fewer corners than asked for: rejected, saying so
    DetectOptions o;
    o.min_corners = 40;
    assert_false(detect_view(img, b, o, corners, reason));
    assert_true(reason.find("too few corners") != std::string::npos);
}

void test_checkerboard_warped(void**)
{
    // 8x6: symmetric under a half turn, labelled with X to the image's right
    const BoardSpec b = parse_board("checkerboard:8x6:0.03");
    const cv::Matx33d H = homography();
    std::vector<Corner> corners;
    std::string reason;
    assert_true(detect_view(warp(draw_checkerboard(b), H), b, DetectOptions{}, corners, reason));
    assert_int_equal(int(corners.size()), b.corner_count());
    double worst = check_corners(b, corners, [&](int i, int j) { return apply(H, drawn_corner(i, j)); }, 0.1);
    std::printf("  checkerboard 8x6 through a homography: largest error %.3f px\n", worst);
    // 9x6: not symmetric, the labels follow the board itself (the square
    // inside corner (0, 0) is black), also when it is upside down
    const BoardSpec a = parse_board("checkerboard:9x6:0.03");
    cv::Mat drawn = draw_checkerboard(a);
    assert_true(detect_view(warp(drawn, H), a, DetectOptions{}, corners, reason));
    worst = check_corners(a, corners, [&](int i, int j) { return apply(H, drawn_corner(i, j)); }, 0.1);
    cv::rotate(drawn, drawn, cv::ROTATE_180);
    assert_true(detect_view(warp(drawn, H), a, DetectOptions{}, corners, reason));
    const cv::Size s = drawn.size();
    worst = std::max(worst, check_corners(a, corners, [&](int i, int j) {
                         const cv::Point2d p = drawn_corner(i, j);
                         return apply(H, cv::Point2d(s.width - 1 - p.x, s.height - 1 - p.y));
                     }, 0.1));
    std::printf("  checkerboard 9x6 upright and upside down: largest error %.3f px\n", worst);

    // a board larger than the spec: the rest of it is found as a second board
    const BoardSpec small = parse_board("checkerboard:4x3:0.03");
    assert_false(detect_view(warp(draw_checkerboard(parse_board("checkerboard:9x7:0.03")), H), small,
                             DetectOptions{}, corners, reason));
    std::printf("  9x7 board searched as 4x3: %s\n", reason.c_str());
}

void write(const std::string& path, const cv::Mat& img) { assert_true(cv::imwrite(path, img)); }

void test_bad_inputs(void**)
{
    mkdir(tmp_dir.c_str(), 0700);
    const BoardSpec b = parse_board("charuco:8x6:0.04");
    const cv::Matx33d H = homography();
    const cv::Mat drawn = draw_charuco(b);
    write(tmp_dir + "/good.png", warp(drawn, H));
    std::ofstream(tmp_dir + "/broken.png") << "not an image";
    cv::Mat other;
    cv::resize(warp(drawn, H), other, cv::Size(640, 480));
    write(tmp_dir + "/other_size.png", other);
    write(tmp_dir + "/blank.png", cv::Mat(kImage, CV_8U, cv::Scalar(140)));
    cv::Mat twice(kImage, CV_8U, cv::Scalar(255)), half;
    cv::resize(drawn, half, cv::Size(), 0.6, 0.6, cv::INTER_AREA);
    half.copyTo(twice(cv::Rect(20, 200, half.cols, half.rows)));
    half.copyTo(twice(cv::Rect(40 + half.cols, 200, half.cols, half.rows)));
    write(tmp_dir + "/twice.png", twice);
    write(tmp_dir + "/good2.png", warp(drawn, cv::Matx33d(0.55, -0.06, 330, 0.04, 0.6, 170, -8e-5, 5e-5, 1)));

    const std::vector<std::string> names = {"good", "broken", "missing", "other_size", "blank", "twice", "good2"};
    std::vector<std::string> paths;
    for (const std::string& n : names) paths.push_back(tmp_dir + "/" + n + ".png");
    const Detection d = detect_images(paths, b);
    assert_int_equal(int(d.status.size()), int(names.size()));
    for (const ImageStatus& s : d.status) std::printf("  %s: %s %s\n", s.image.substr(tmp_dir.size() + 1).c_str(),
                                                       s.used ? "used" : "rejected", s.reason.c_str());
    const char* expect[] = {"", "unreadable", "unreadable", "image is 640x480", "not found", "found twice", ""};
    for (size_t k = 0; k < names.size(); ++k) {
        assert_true(d.status[k].used == (expect[k][0] == 0));
        assert_true(d.status[k].reason.find(expect[k]) != std::string::npos);
    }
    assert_int_equal(d.observations.image_width, kImage.width);
    assert_int_equal(d.observations.image_height, kImage.height);
    assert_int_equal(int(d.observations.views.size()), 2);
    assert_string_equal(d.observations.views[0].name.c_str(), "good");
    assert_string_equal(d.observations.views[1].name.c_str(), "good2");
    assert_int_equal(int(d.observations.views[1].corners.size()), b.corner_count());

    // nothing readable at all: an error, not an empty result
    bool threw = false;
    try {
        detect_images({tmp_dir + "/broken.png", tmp_dir + "/missing.png"}, b);
    } catch (const std::runtime_error&) {
        threw = true;
    }
    assert_true(threw);
    for (const std::string& n : names) unlink((tmp_dir + "/" + n + ".png").c_str());
    rmdir(tmp_dir.c_str());
}

}  // namespace

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_charuco_warped),
        cmocka_unit_test(test_charuco_one_repeated_marker),
        cmocka_unit_test(test_charuco_partial),
        cmocka_unit_test(test_checkerboard_warped),
        cmocka_unit_test(test_bad_inputs),
        cmocka_unit_test(test_real_images),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
