// test_saddle_grid.cpp — Axcam's own checkerboard detector (saddle_points,
// grid_growth, detect.hpp's default) and the validation along grid lines
// (grid.hpp): views rendered through the synthetic lenses against their exact
// projection; a strongly curved board that the one-quadratic check of
// earlier versions rejected; displaced, mirrored and folded grids; bad images
// (blank, saturated, tiny, huge, not 8-bit) each with its reason; two boards;
// the OpenCV path kept as Detector::opencv.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "sim/corner_truth.hpp"
#include "sim/detection_trial.hpp"
#include "sim/render_chart.hpp"
#include "sim/synth.hpp"
#include "sim/truth_lens.hpp"
#include "vision/board.hpp"
#include "vision/detect.hpp"
#include "vision/grid.hpp"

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

bool contains(const std::string& s, const char* what) { return s.find(what) != std::string::npos; }

// ---- rendered views ---------------------------------------------------------

// Board 9x6 (cols + rows odd: the labels follow the physical board, so they
// must match the truth's exactly, no half turn allowed).
void rendered_lens(const char* lens, double* median_out, double* max_out)
{
    SynthOptions so;
    so.lens = lens;
    so.views = 12;
    so.noise_px = 0;
    so.seed = 3;
    so.board_cols = 9;
    so.board_rows = 6;
    so.square_m = 0.05;
    const SynthResult s = synthesize(so);
    const BoardSpec board = parse_board("checkerboard:9x6:0.05");
    const TruthModel truth(s.truth.lens);
    ChartRenderer renderer(chart_camera(s.truth.lens), board, 2);
    std::vector<double> err;
    int views = 0;
    for (size_t v = 0; v < s.observations.views.size() && views < 3; ++v) {
        if (int(s.observations.views[v].corners.size()) != board.corner_count()) continue;  // whole boards only
        const Image img = renderer.render(s.truth.poses[v], ChartRenderOptions{});
        const cv::Mat grey(int(img.height), int(img.width), CV_8UC1, const_cast<uint8_t*>(img.pixels.data()));
        std::vector<Corner> corners;
        std::string reason;
        const bool ok = detect_view(grey, board, DetectOptions{}, corners, reason);
        if (!ok) std::printf("  %s %s: %s\n", lens, s.observations.views[v].name.c_str(), reason.c_str());
        assert_true(ok);
        assert_int_equal(int(corners.size()), board.corner_count());
        for (const Corner& c : corners) {
            const Pose& p = s.truth.poses[v];
            double P[3], uv[2];
            for (int k = 0; k < 3; ++k) P[k] = p.R[3 * k] * c.X + p.R[3 * k + 1] * c.Y + p.t[k];
            assert_true(truth.project(P, false, uv));
            err.push_back(std::hypot(uv[0] - c.u, uv[1] - c.v));
        }
        ++views;
    }
    assert_true(views == 3);
    std::sort(err.begin(), err.end());
    *median_out = err[err.size() / 2];
    *max_out = err.back();
}

void test_rendered_views(void**)
{
    for (const char* lens : {"fisheye185", "fisheye185-central", "fullframe16mm"}) {
        double med = 0, mx = 0;
        rendered_lens(lens, &med, &mx);
        std::printf("  %-20s 3 views, 54 corners each: error median %.3f px, max %.3f px\n", lens, med, mx);
        assert_true(med < 0.1);
        assert_true(mx < 0.5);  // a wrong label would be a whole square off
    }
}

// ---- validation along grid lines ----------------------------------------------

// A 6x7 board seen through an equisolid 190 deg lens on a 752x480 sensor
// (r = 2 f sin(theta / 2), 95 deg at 240 px), 6 cm squares, 5 cm in front of
// the lens and turned away: its lines bend strongly and its squares shrink
// fast towards the rim.
Grid curved_board(double depth = 0.05)
{
    const double f = 240 / (2 * std::sin(95 * CV_PI / 180 / 2)), yaw = 1.1, pitch = 0.2;
    Grid g(6, 7);
    for (int j = 0; j < 7; ++j)
        for (int i = 0; i < 6; ++i) {
            const double X = (i - 2.5) * 0.06, Y = (j - 3) * 0.06;
            const double x1 = std::cos(yaw) * X, z1 = -std::sin(yaw) * X;
            const double P[3] = {x1 + 0.05, std::cos(pitch) * Y - std::sin(pitch) * z1 + 0.05,
                                 std::sin(pitch) * Y + std::cos(pitch) * z1 + depth};
            const double th = std::atan2(std::hypot(P[0], P[1]), P[2]), ph = std::atan2(P[1], P[0]);
            const double r = 2 * f * std::sin(th / 2);
            g.set(i, j, cv::Point2f(float(376 + r * std::cos(ph)), float(240 + r * std::sin(ph))));
        }
    return orientation(g) > 0 ? g : transform(g, 0, true);
}

// Regression: the one-quadratic check (u, v quadratic in i, j over the 3x3
// window, 0.15 squares) rejected this board, "corner (3, 2) is 20.36 px (0.16
// squares) off its neighbours' grid"; the check along the grid lines follows
// it.
void test_curved_board_accepted(void**)
{
    const Grid g = curved_board();
    for (const cv::Point2f& p : g.p) assert_true(p.x >= 0 && p.x < 752 && p.y >= 0 && p.y < 480);
    std::string reason;
    double worst = 0;
    const bool ok = validate_grid(g, 0.15, reason, &worst);
    std::printf("  curved 6x7 board (190 deg lens, 752x480): %s, worst %.3f of 0.15 squares %s\n",
                ok ? "accepted" : "rejected", worst, reason.c_str());
    assert_true(ok);
}

cv::Point2f dir8(int k) { return {float(std::cos(k * CV_PI / 4)), float(std::sin(k * CV_PI / 4))}; }

// Every interior corner moved by 0.3 squares in 8 directions, on the same
// board 15 cm in front of the lens (still bent, the smooth part of the
// grid then uses 0.05 of the 0.15 tolerance); on the extreme board above
// (0.12 of it) one of the 160 goes through (printed, not asserted).
int displaced_rejected(const Grid& g, int* tried, bool print)
{
    int rejected = 0;
    *tried = 0;
    for (int j = 1; j + 1 < g.rows; ++j)
        for (int i = 1; i + 1 < g.cols; ++i)
            for (int k = 0; k < 8; ++k) {
                Grid d = g;
                d.set(i, j, g.at(i, j) + dir8(k) * float(0.3 * local_square(g, i, j)));
                std::string reason;
                const bool ok = validate_grid(d, 0.15, reason);
                if (ok && print) std::printf("  interior (%d, %d) moved 0.3 squares towards %d x 45 deg: accepted\n", i, j, k);
                rejected += !ok && (contains(reason, "validation: corner") || contains(reason, "folded"));
                ++*tried;
            }
    return rejected;
}

void test_displaced_corner_rejected(void**)
{
    const Grid g = curved_board(0.15);
    std::string reason;
    double worst = 0;
    assert_true(validate_grid(g, 0.15, reason, &worst));
    int tried = 0;
    const int rejected = displaced_rejected(g, &tried, true);
    std::printf("  an interior corner moved by 0.3 squares (board at 15 cm, worst %.3f undisplaced): %d of %d "
                "rejected\n", worst, rejected, tried);
    assert_int_equal(rejected, tried);
    const int extreme = displaced_rejected(curved_board(), &tried, false);
    std::printf("  the same on the board at 5 cm: %d of %d rejected\n", extreme, tried);
    // an edge corner moved off the board by 0.6 squares (edge tolerance 0.3)
    Grid d = g;
    d.set(0, 3, g.at(0, 3) + (g.at(0, 3) - g.at(1, 3)) * 0.6f);
    assert_false(validate_grid(d, 0.15, reason));
    assert_true(contains(reason, "corner (0, 3)"));
}

void test_mirrored_and_folded(void**)
{
    const Grid g = curved_board();
    std::string reason;
    assert_false(validate_grid(transform(g, 0, true), 0.15, reason));
    std::printf("  mirrored labelling: %s\n", reason.c_str());
    assert_true(contains(reason, "mirrored"));
    // a row's labels shifted by one (a mislabelled grid: whole squares off)
    Grid m = g;
    for (int i = 0; i + 1 < g.cols; ++i) m.set(i, 3, g.at(i + 1, 3));
    assert_false(validate_grid(m, 0.15, reason));
    std::printf("  one row shifted by a square: %s\n", reason.c_str());
    // two neighbours swapped: a fold
    Grid f = g;
    f.set(2, 2, g.at(3, 2));
    f.set(3, 2, g.at(2, 2));
    assert_false(validate_grid(f, 0.15, reason));
    std::printf("  two corners swapped: %s\n", reason.c_str());
    assert_true(contains(reason, "folded") || contains(reason, "validation: corner"));
}

// ---- images -------------------------------------------------------------------

// A plain board drawn with `px` pixels per square and a white margin of one
// square, blurred a little, at (x0, y0) in a mid-grey image of size `size`.
void draw_board(cv::Mat& img, const BoardSpec& b, int px, int x0, int y0)
{
    cv::Mat drawn((b.rows + 3) * px, (b.cols + 3) * px, CV_8U, cv::Scalar(230));
    for (int j = 0; j <= b.rows; ++j)
        for (int i = 0; i <= b.cols; ++i)
            if ((i + j) % 2 == 0) drawn(cv::Rect((i + 1) * px, (j + 1) * px, px, px)).setTo(25);
    cv::GaussianBlur(drawn, drawn, cv::Size(0, 0), 0.8);
    drawn.copyTo(img(cv::Rect(x0, y0, drawn.cols, drawn.rows)));
}

std::string detect_reason(const cv::Mat& img, const BoardSpec& b, bool* found = nullptr,
                          const DetectOptions& o = DetectOptions{})
{
    std::vector<Corner> corners;
    std::string reason;
    const bool ok = detect_view(img, b, o, corners, reason);
    if (found) *found = ok;
    return ok ? "found" : reason;
}

void test_bad_images(void**)
{
    const BoardSpec b = parse_board("checkerboard:7x5:0.03");
    struct Case {
        const char* name;
        cv::Mat img;
        const char* expect;
    };
    cv::Mat noise(480, 640, CV_8U);
    cv::randu(noise, 0, 256);
    cv::Mat tiny(40, 60, CV_8U, cv::Scalar(128));
    draw_board(tiny, b, 4, 10, 2);
    cv::Mat huge(3000, 4000, CV_8U, cv::Scalar(120));
    draw_board(huge, b, 150, 1200, 1000);
    // a repeated pattern filling a large image (tiles, a fence): one huge
    // grid, larger than the spec; its growth must stay cheap (cell index)
    cv::Mat tiles(2048, 2448, CV_8U);
    for (int y = 0; y < tiles.rows; ++y)
        for (int x = 0; x < tiles.cols; ++x) tiles.at<uint8_t>(y, x) = (x / 7 + y / 7) % 2 ? 220 : 30;
    cv::GaussianBlur(tiles, tiles, cv::Size(0, 0), 0.8);
    cv::Mat colour(480, 640, CV_8UC3, cv::Scalar(128, 128, 128));
    cv::Mat deep(480, 640, CV_16U, cv::Scalar(30000));
    const Case cases[] = {
        {"blank", cv::Mat(480, 640, CV_8U, cv::Scalar(128)), "board not found"},
        {"saturated", cv::Mat(480, 640, CV_8U, cv::Scalar(255)), "board not found"},
        {"black", cv::Mat(480, 640, CV_8U, cv::Scalar(0)), "board not found"},
        {"noise", noise, "board not found"},
        {"tiny 60x40", tiny, "board not found"},
        {"huge 4000x3000", huge, "found"},
        {"tiled 2448x2048", tiles, "board found twice"},
        {"colour", colour, "not an 8-bit grey image"},
        {"16-bit", deep, "not an 8-bit grey image"},
    };
    for (const Case& c : cases) {
        const std::string r = detect_reason(c.img, b);
        std::printf("  %-16s %s\n", c.name, r.c_str());
        assert_true(contains(r, c.expect));
    }
}

void test_two_boards_and_larger(void**)
{
    const BoardSpec b = parse_board("checkerboard:5x4:0.03");
    cv::Mat img(600, 1000, CV_8U, cv::Scalar(120));
    draw_board(img, b, 40, 20, 100);
    draw_board(img, b, 36, 560, 150);
    std::string r = detect_reason(img, b);
    std::printf("  two 5x4 boards: %s\n", r.c_str());
    assert_true(contains(r, "board found twice"));
    cv::Mat big(600, 1000, CV_8U, cv::Scalar(120));
    draw_board(big, parse_board("checkerboard:9x7:0.03"), 40, 100, 100);
    r = detect_reason(big, b);
    std::printf("  9x7 board searched as 5x4: %s\n", r.c_str());
    assert_true(contains(r, "board found twice"));
    // a partial plain board cannot be labelled: not found, saying why
    cv::Mat part(600, 1000, CV_8U, cv::Scalar(120));
    draw_board(part, b, 40, 20, 100);
    part(cv::Rect(0, 0, 160, 600)).setTo(120);
    r = detect_reason(part, b);
    std::printf("  5x4 board, its left part hidden: %s\n", r.c_str());
    assert_true(contains(r, "must be seen whole"));
}

// A board seen from behind (mirror image): a plain board still has a
// labelling that turns like the chart, the rule picks it; for cols + rows
// odd corner (0, 0) keeps the dark square inside it.
void test_mirrored_image(void**)
{
    const BoardSpec b = parse_board("checkerboard:7x4:0.03");
    cv::Mat img(500, 700, CV_8U, cv::Scalar(120));
    draw_board(img, b, 50, 60, 80);
    cv::Mat flipped;
    cv::flip(img, flipped, 1);
    std::vector<Corner> corners;
    std::string reason;
    assert_true(detect_view(flipped, b, DetectOptions{}, corners, reason));
    // the square between corners 0, 1, cols, cols + 1 is dark
    const cv::Point2f c((corners[0].u + corners[1].u + corners[7].u + corners[8].u) / 4,
                        (corners[0].v + corners[1].v + corners[7].v + corners[8].v) / 4);
    assert_true(flipped.at<uint8_t>(int(std::lround(c.y)), int(std::lround(c.x))) < 80);
    std::printf("  7x4 board mirrored: found, corner 0 at %.1f %.1f\n", corners[0].u, corners[0].v);
}

// Detector::opencv (findChessboardCornersSB) is kept; both give the same
// labels and, after the same refinement, the same corners.
void test_opencv_detector_kept(void**)
{
    const BoardSpec b = parse_board("checkerboard:9x6:0.03");
    cv::Mat img(700, 900, CV_8U, cv::Scalar(120));
    draw_board(img, b, 60, 80, 60);
    std::vector<Corner> ax, cvc;
    std::string reason;
    assert_true(detect_view(img, b, DetectOptions{}, ax, reason));
    DetectOptions o;
    o.detector = Detector::opencv;
    assert_true(detect_view(img, b, o, cvc, reason));
    assert_int_equal(int(ax.size()), int(cvc.size()));
    double worst = 0;
    for (size_t k = 0; k < ax.size(); ++k) worst = std::max(worst, std::hypot(ax[k].u - cvc[k].u, ax[k].v - cvc[k].v));
    std::printf("  axcam against opencv: largest difference %.3f px\n", worst);
    assert_true(worst < 0.05);
    assert_true(parse_detector("opencv") == Detector::opencv);
    assert_true(parse_detector("axcam") == Detector::axcam);
    bool threw = false;
    try {
        parse_detector("sb");
    } catch (const std::invalid_argument& e) {
        threw = contains(e.what(), "'sb'");
    }
    assert_true(threw);
}


// ---- a board with a corner the candidates miss --------------------------------

// Views of fisheye190-vga sessions through the hard image
// formation (blur up to 1.5 px, noise 3, JPEG 70), 6x7 at 60 mm, as
// tools/detect_accuracy renders them.
struct VgaView {
    SynthResult s;
    BoardSpec board = parse_board("checkerboard:6x7:0.06");
    Image img;
};

VgaView vga_view(int seed, int view)
{
    DetectionCase c = detection_case("fisheye190-vga", "checkerboard", 36);  // the detection trial's session
    c.synth.seed = uint64_t(seed);
    VgaView v;
    v.s = synthesize(c.synth);
    ChartRenderOptions ro = c.formation;
    ro.seed ^= uint64_t(view);  // as render_session does
    const ChartRenderer renderer(chart_camera(v.s.truth.lens), v.board, 2);
    v.img = renderer.render(v.s.truth.poses[size_t(view)], ro);
    return v;
}

// Detects the view, whole and labelled like the truth; its largest corner
// error, px.
double whole_view_error(VgaView& v, int view)
{
    assert_int_equal(int(v.s.observations.views[size_t(view)].corners.size()), 42);  // wholly in view
    const cv::Mat grey(int(v.img.height), int(v.img.width), CV_8UC1, v.img.pixels.data());
    std::vector<Corner> corners;
    std::string reason;
    const bool ok = detect_view(grey, v.board, DetectOptions{}, corners, reason);
    if (!ok) std::printf("  %s\n", reason.c_str());
    assert_true(ok);
    assert_int_equal(int(corners.size()), 42);
    // 6 + 7 odd: the labels follow the physical board, no half turn allowed
    bool half_turn = true;
    const TruthModel truth(v.s.truth.lens);
    double worst = 0;
    for (const CornerError& e : corner_errors(truth, v.s.truth.poses[size_t(view)], v.board, corners, &half_turn))
        worst = std::max(worst, e.norm());
    assert_false(half_turn);
    return worst;
}

// View 21 of seed 4, wholly in view: the grid grows with 41 of its 42
// corners (one candidate fails the ring test). Missed before ("the largest
// grid seen is 6x7 with 41 corners"); the missing corner is now fitted by the
// corner model where its grid lines put it.
void test_missing_corner_completed(void**)
{
    VgaView v = vga_view(4, 21);
    const double worst = whole_view_error(v, 21);
    std::printf("  fisheye190-vga seed 4 view 21: 42 corners, largest error %.3f px\n", worst);
    assert_true(worst < 0.5);  // a wrong label would be a whole square (20+ px) off
}

// View 32 of seed 2: the corner model rejects corners (0, 0) and (0, 1) at
// the rim (squares of 10 px, too few pixels in the window); cornerSubPix's
// fallback moved them 3.4 and 4.0 px towards the dark surround (4.13 px off
// the truth, inside the doubled tolerance of a board corner). Axcam's
// detector keeps the candidate's saddle for such corners.
void test_rejected_corner_keeps_saddle(void**)
{
    VgaView v = vga_view(2, 32);
    const double worst = whole_view_error(v, 32);
    std::printf("  fisheye190-vga seed 2 view 32: 42 corners, largest error %.3f px\n", worst);
    assert_true(worst < 0.5);
}

// The same view with one corner genuinely hidden (a grey disc of 0.45
// squares over it, so that no pyramid level sees its X): the grid lacks it,
// the corner model finds no corner there, and the board is used without it:
// the hidden corner is left out, not guessed, and the others keep their labels.
void test_hidden_corner_not_guessed(void**)
{
    VgaView v = vga_view(4, 21);
    cv::Mat grey(int(v.img.height), int(v.img.width), CV_8UC1, v.img.pixels.data());
    const Corner& c = v.s.observations.views[21].corners[15];  // corner (3, 2)
    const Corner& n = v.s.observations.views[21].corners[16];
    const double square = std::hypot(n.u - c.u, n.v - c.v);
    cv::circle(grey, cv::Point(int(std::lround(c.u)), int(std::lround(c.v))), int(0.45 * square), cv::Scalar(128),
               cv::FILLED);
    std::vector<Corner> corners;
    std::string reason;
    assert_true(detect_view(grey, v.board, DetectOptions{}, corners, reason));
    assert_int_equal(int(corners.size()), v.board.corner_count() - 1);
    for (const Corner& k : corners) assert_false(k.X == c.X && k.Y == c.Y);  // (3, 2) is not among them
    bool half_turn = true;
    const std::vector<CornerError> e = corner_errors(TruthModel(v.s.truth.lens), v.s.truth.poses[21], v.board,
                                                     corners, &half_turn);
    double worst = 0;
    for (const CornerError& k : e) worst = std::max(worst, k.norm());
    std::printf("  corner (3, 2) hidden: %zu corners, largest error %.3f px%s\n", corners.size(), worst,
                half_turn ? " (half turn)" : "");
    assert_int_equal(int(e.size()), v.board.corner_count() - 1);
    assert_false(half_turn);
    assert_true(worst < 0.5);
}

}  // namespace

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_curved_board_accepted),
        cmocka_unit_test(test_displaced_corner_rejected),
        cmocka_unit_test(test_mirrored_and_folded),
        cmocka_unit_test(test_bad_images),
        cmocka_unit_test(test_two_boards_and_larger),
        cmocka_unit_test(test_mirrored_image),
        cmocka_unit_test(test_opencv_detector_kept),
        cmocka_unit_test(test_rendered_views),
        cmocka_unit_test(test_missing_corner_completed),
        cmocka_unit_test(test_rejected_corner_keeps_saddle),
        cmocka_unit_test(test_hidden_corner_not_guessed),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
