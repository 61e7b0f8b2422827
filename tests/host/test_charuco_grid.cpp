// test_charuco_grid.cpp — ChArUco corners from the saddle grid, labelled by
// the read markers (vision/charuco_labels.hpp, detect.cpp's detect_charuco):
// rendered 752x480 views through the 190-degree lens whose markers are too
// small to read, judged against the exact pixels; and drawn boards: a single
// legible marker, a mirrored arrangement, two pieces of the board that label
// one grid differently.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "sim/detection_trial.hpp"
#include "sim/chart_camera.hpp"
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

using namespace axcam;

namespace {

// ---- rendered 752x480 views (as tools/detect_accuracy's fisheye190-vga case)

struct Rendered {
    SynthResult session;
    BoardSpec board;
    std::vector<Image> images;
};

Rendered render_vga(const std::vector<int>& views)
{
    const DetectionCase c = detection_case("fisheye190-vga", "charuco", 36);  // the detection trial's session
    Rendered r;
    r.board = c.board;
    r.session = synthesize(c.synth);
    const ChartRenderer renderer(chart_camera(r.session.truth.lens), r.board, 2);
    for (int v : views) {
        ChartRenderOptions o = c.formation;
        o.seed = c.formation.seed ^ uint64_t(v);
        r.images.push_back(renderer.render(r.session.truth.poses[size_t(v)], o));
    }
    return r;
}

cv::Mat as_mat(const Image& img)
{
    return cv::Mat(int(img.height), int(img.width), CV_8UC1, const_cast<uint8_t*>(img.pixels.data()));
}

// Views 1, 13 and 18 of the session: 42, 38 and 42 of 42 corners in view,
// and the markers-only path (interpolateCornersCharuco) found 11, 5 and 10
// corners in them ("too few corners"). Now each is found, every corner at
// its own label's exact pixel (a wrong label is a square, 10-40 px, off).
void test_vga_views_found(void**)
{
    const std::vector<int> views = {1, 13, 18};
    const Rendered r = render_vga(views);
    const TruthModel truth(r.session.truth.lens);
    for (size_t k = 0; k < views.size(); ++k) {
        std::vector<Corner> corners;
        std::string reason;
        const bool found = detect_view(as_mat(r.images[k]), r.board, DetectOptions{}, corners, reason);
        std::printf("  view %d: %s, %zu corners %s\n", views[k], found ? "found" : "rejected", corners.size(),
                    reason.c_str());
        assert_true(found);
        assert_true(corners.size() >= 25);
        double worst = 0;
        for (const CornerError& e : corner_errors(truth, r.session.truth.poses[size_t(views[k])], r.board, corners))
            worst = std::max(worst, e.norm());
        std::printf("  view %d: largest error %.3f px\n", views[k], worst);
        assert_true(worst < 0.5);
    }
}

// ---- drawn boards -----------------------------------------------------------

constexpr int kSquarePx = 100, kMarginPx = 50;
const BoardSpec kBoard = parse_board("charuco:8x6:0.04");

const cv::Ptr<cv::aruco::CharucoBoard>& charuco_board()
{
    static const cv::Ptr<cv::aruco::CharucoBoard> b = cv::aruco::CharucoBoard::create(
        kBoard.cols + 1, kBoard.rows + 1, float(kBoard.square_m), float(kBoard.marker_m),
        cv::aruco::getPredefinedDictionary(aruco_dictionary_id(kBoard.dictionary)));
    return b;
}

cv::Mat draw()
{
    cv::Mat img;
    charuco_board()->draw(cv::Size((kBoard.cols + 1) * kSquarePx + 2 * kMarginPx,
                                   (kBoard.rows + 1) * kSquarePx + 2 * kMarginPx),
                          img, kMarginPx, 1);
    return img;
}

// Marker k's pixels in the drawing.
cv::Rect marker_rect(int k)
{
    const std::vector<cv::Point3f>& q = charuco_board()->objPoints[size_t(k)];
    const double s = kSquarePx / kBoard.square_m;
    const int x0 = int(std::lround(q[0].x * s)) + kMarginPx, y0 = int(std::lround(q[0].y * s)) + kMarginPx;
    const int x1 = int(std::lround(q[2].x * s)) + kMarginPx, y1 = int(std::lround(q[2].y * s)) + kMarginPx;
    return cv::Rect(std::min(x0, x1), std::min(y0, y1), std::abs(x1 - x0), std::abs(y1 - y0));
}

const cv::Size kImage(1280, 960);

// Seen through a homography, blurred, a little contrast loss.
cv::Mat warp(const cv::Mat& drawn)
{
    const cv::Matx33d H(0.62, 0.07, 170, -0.05, 0.58, 150, 1.2e-4, 6e-5, 1);
    cv::Mat blurred, out;
    cv::GaussianBlur(drawn, blurred, cv::Size(0, 0), 0.8);
    cv::warpPerspective(blurred, out, cv::Mat(H), kImage, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(128));
    out.convertTo(out, CV_8U, 0.8, 20);
    return out;
}

// Every marker but `keep` painted white: the checkerboard remains.
cv::Mat only_markers(const std::vector<int>& keep)
{
    cv::Mat img = draw();
    for (int k = 0; k < int(charuco_board()->ids.size()); ++k)
        if (std::find(keep.begin(), keep.end(), k) == keep.end()) img(marker_rect(k)).setTo(255);
    return img;
}

// One legible marker cannot label the grid: a misread id would put every
// corner under a wrong label. Two that agree label all of it.
void test_single_marker(void**)
{
    std::vector<Corner> corners;
    std::string reason;
    assert_false(detect_view(warp(only_markers({10})), kBoard, DetectOptions{}, corners, reason));
    std::printf("  one marker: %s\n", reason.c_str());
    assert_true(reason.find("1 marker read") != std::string::npos);
    // markers 10 and 20, not neighbours: the whole grid, labelled as drawn
    assert_true(detect_view(warp(only_markers({10, 20})), kBoard, DetectOptions{}, corners, reason));
    std::printf("  two markers: %zu corners\n", corners.size());
    assert_true(int(corners.size()) >= kBoard.corner_count() - 4);
    const cv::Matx33d H(0.62, 0.07, 170, -0.05, 0.58, 150, 1.2e-4, 6e-5, 1);
    for (const Corner& c : corners) {
        const int i = int(std::lround(c.X / kBoard.square_m)), j = int(std::lround(c.Y / kBoard.square_m));
        const cv::Vec3d q = H * cv::Vec3d((i + 1) * kSquarePx + kMarginPx - 0.5, (j + 1) * kSquarePx + kMarginPx - 0.5, 1);
        assert_true(std::hypot(c.u - q[0] / q[2], c.v - q[1] / q[2]) < 0.2);
    }
}

// The board seen from behind: the checkerboard mirrored, each marker where
// the mirror puts it but drawn readable (the hardest case: a mirrored marker
// itself is not read). Its grid cannot be labelled the right way round.
void test_mirrored_rejected(void**)
{
    const cv::Mat drawn = draw();
    cv::Mat mirrored;
    cv::flip(drawn, mirrored, 1);
    for (int k = 0; k < int(charuco_board()->ids.size()); ++k) {
        const cv::Rect r = marker_rect(k);
        drawn(r).copyTo(mirrored(cv::Rect(drawn.cols - r.x - r.width, r.y, r.width, r.height)));
    }
    std::vector<Corner> corners;
    std::string reason;
    assert_false(detect_view(warp(mirrored), kBoard, DetectOptions{}, corners, reason));
    std::printf("  mirrored arrangement: %s\n", reason.c_str());
    // plainly mirrored (markers too): rejected as well
    cv::Mat flipped;
    cv::flip(drawn, flipped, 1);
    assert_false(detect_view(warp(flipped), kBoard, DetectOptions{}, corners, reason));
    std::printf("  mirrored picture: %s\n", reason.c_str());
}

// Two pieces of the board joined so that the checkerboard runs on (square
// columns 0-3, then 6-8: a shift of two keeps the colours): one grid, whose
// left markers and right markers label it two columns apart. Each piece's
// ids are unique, so only the grid tells: rejected.
void test_conflicting_markers_rejected(void**)
{
    const cv::Mat drawn = draw();
    const int cut = kMarginPx + 4 * kSquarePx, shift = 2 * kSquarePx;
    cv::Mat joined(drawn.rows, drawn.cols - shift, CV_8U);
    drawn(cv::Rect(0, 0, cut, drawn.rows)).copyTo(joined(cv::Rect(0, 0, cut, drawn.rows)));
    drawn(cv::Rect(cut + shift, 0, drawn.cols - cut - shift, drawn.rows))
        .copyTo(joined(cv::Rect(cut, 0, drawn.cols - cut - shift, drawn.rows)));
    cv::Mat canvas(drawn.size(), CV_8U, cv::Scalar(255));
    joined.copyTo(canvas(cv::Rect(0, 0, joined.cols, joined.rows)));
    std::vector<Corner> corners;
    std::string reason;
    const bool found = detect_view(warp(canvas), kBoard, DetectOptions{}, corners, reason);
    std::printf("  two pieces joined: %s %s\n", found ? "found" : "rejected", reason.c_str());
    assert_false(found);
    assert_true(reason.find("differently") != std::string::npos || reason.find("validation") != std::string::npos);
}

}  // namespace

int main(void)
{
    cv::setNumThreads(1);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_vga_views_found),
        cmocka_unit_test(test_single_marker),
        cmocka_unit_test(test_mirrored_rejected),
        cmocka_unit_test(test_conflicting_markers_rejected),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
