// test_corner_refine.cpp — sub-pixel corner refinement (corner_refine.hpp):
// synthetic blurred saddles of known sub-pixel position (orthogonal and
// non-orthogonal edges, noise), bad input (flat patch, window at the image
// border, non-finite position, empty or colour image), and the accuracy on
// rendered chart views with exact ground truth (render_chart.hpp; the three
// truth lenses, checkerboard and ChArUco, grazing views), against
// cv::cornerSubPix from the same starting points, and end to end through
// detect_view for ChArUco.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include <stdlib.h>
#include <unistd.h>

#include <fstream>
#include <stdexcept>

#include "core/rng.hpp"
#include "io/json_io.hpp"
#include "sim/render_chart.hpp"
#include "sim/synth.hpp"
#include "sim/truth_lens.hpp"
#include "vision/board.hpp"
#include "vision/corner_refine.hpp"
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

constexpr double kPi = 3.14159265358979323846;

// A blurred saddle: the corner at c, edge normals at angles th1, th2, dark
// and light levels, blur sigma (px), Gaussian noise; the area of each pixel
// integrated (8 x 8 anti-aliased samples), pixel (0, 0) centred on the top-left pixel.
cv::Mat saddle(int size, cv::Point2d c, double th1, double th2, double blur, double noise = 0, uint64_t seed = 1,
               double dark = 40, double light = 210)
{
    const int F = 8;
    cv::Mat hi(size * F, size * F, CV_32F);
    for (int y = 0; y < hi.rows; ++y)
        for (int x = 0; x < hi.cols; ++x) {
            const double px = (x + 0.5) / F - 0.5 - c.x, py = (y + 0.5) / F - 0.5 - c.y;
            const double d1 = std::cos(th1) * px + std::sin(th1) * py, d2 = std::cos(th2) * px + std::sin(th2) * py;
            // each edge anti-aliased over the sample's width (exact for a
            // straight edge along a sample row), so that the edges are not
            // rounded to the sample grid
            const double s1 = std::clamp(2 * F * d1, -1.0, 1.0), s2 = std::clamp(2 * F * d2, -1.0, 1.0);
            hi.at<float>(y, x) = float(0.5 * (light + dark) + 0.5 * (light - dark) * s1 * s2);
        }
    if (blur > 0) cv::GaussianBlur(hi, hi, cv::Size(0, 0), blur * F);
    cv::Mat lo;
    cv::resize(hi, lo, cv::Size(size, size), 0, 0, cv::INTER_AREA);
    Rng rng(seed);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) lo.at<float>(y, x) += float(noise * rng.normal());
    cv::Mat out;
    lo.convertTo(out, CV_8U);
    return out;
}

void test_saddles(void**)
{
    struct Case {
        double th1_deg, th2_deg, blur, noise;
    };
    // orthogonal, rotated, strongly non-orthogonal (perspective), heavy blur, noise
    const Case cases[] = {{0, 90, 0.7, 0}, {20, 110, 1.0, 0}, {10, 55, 0.8, 0}, {-30, 100, 1.5, 0},
                          {35, 150, 0.6, 2}, {5, 40, 1.2, 3}};
    Rng rng(7);
    for (const Case& k : cases)
        for (int rep = 0; rep < 4; ++rep) {
            const cv::Point2d truth(20 + rng.uniform(-0.5, 0.5), 20 + rng.uniform(-0.5, 0.5));
            const cv::Mat img = saddle(41, truth, k.th1_deg * kPi / 180, k.th2_deg * kPi / 180, k.blur, k.noise,
                                       uint64_t(rep + 1));
            const cv::Point2d start = truth + cv::Point2d(rng.uniform(-1, 1), rng.uniform(-1, 1));
            CornerRefineOptions o;
            o.half_window = 6;
            CornerFit fit;
            const bool ok = refine_corner(img, start, o, fit);
            if (!ok) std::printf("saddle %g/%g: rejected: %s\n", k.th1_deg, k.th2_deg, fit.reason.c_str());
            assert_true(ok);
            const double err = cv::norm(fit.p - truth);
            // noise-free: the model is exact but for the pixel's area (a box,
            // not a Gaussian) and the 8-bit levels
            // with noise: within 4 of its stated standard deviations
            const double limit = 0.01 + (k.noise > 0 ? 4 * fit.sigma_px : 0);
            if (err > limit)
                std::printf("saddle %g/%g blur %g noise %g: error %.4f px\n", k.th1_deg, k.th2_deg, k.blur, k.noise,
                            err);
            assert_true(err <= limit);
            double expect = std::fabs(k.th1_deg - k.th2_deg);
            expect = std::min(std::fmod(expect, 180.0), 180 - std::fmod(expect, 180.0));
            const double tol = k.noise > 0 ? 3 : 0.5;
            if (std::fabs(fit.edge_angle_deg - expect) >= tol)
                std::printf("saddle %g/%g: edge angle %.2f, expected %.2f\n", k.th1_deg, k.th2_deg, fit.edge_angle_deg,
                            expect);
            assert_true(std::fabs(fit.edge_angle_deg - expect) < tol);
            const double ctol = k.noise > 0 ? 10 : 5;
            if (std::fabs(fit.contrast - 170) >= ctol)
                std::printf("saddle %g/%g: contrast %.1f\n", k.th1_deg, k.th2_deg, fit.contrast);
            assert_true(std::fabs(fit.contrast - 170) < ctol);
            // the quality: small, and larger with noise
            if (rep == 0)
                std::printf("saddle %g/%g blur %g noise %g: error %.4f px, sigma_px %.4f, rms %.2f\n", k.th1_deg,
                            k.th2_deg, k.blur, k.noise, err, fit.sigma_px, fit.rms);
            assert_true(fit.sigma_px > 0);
            assert_true(fit.sigma_px < (k.noise > 0 ? 0.05 : 0.01));
        }
}

// The stated sigma_px agrees with the scatter of the position over noise draws.
void test_sigma_matches_scatter(void**)
{
    const cv::Point2d truth(20.3, 19.8);
    std::vector<double> dx, dy, sig;
    for (int seed = 1; seed <= 60; ++seed) {
        const cv::Mat img = saddle(41, truth, 0.3, 1.6, 0.9, 6, uint64_t(seed));
        CornerRefineOptions o;
        o.half_window = 5;
        CornerFit fit;
        assert_true(refine_corner(img, truth + cv::Point2d(0.6, -0.7), o, fit));
        dx.push_back(fit.p.x - truth.x);
        dy.push_back(fit.p.y - truth.y);
        sig.push_back(fit.sigma_px);
    }
    double ss = 0, sm = 0;
    for (size_t k = 0; k < dx.size(); ++k) {
        ss += dx[k] * dx[k] + dy[k] * dy[k];
        sm += sig[k];
    }
    const double scatter = std::sqrt(ss / (2 * dx.size())), stated = sm / sig.size();
    std::printf("sigma_px: stated %.4f px, scatter %.4f px\n", stated, scatter);
    assert_true(stated > 0.6 * scatter && stated < 1.6 * scatter);
}

void test_bad_input(void**)
{
    CornerRefineOptions o;
    CornerFit fit;
    // flat patch (noise only): no corner
    cv::Mat flat(41, 41, CV_8U, cv::Scalar(128));
    cv::randn(flat, 128, 3);
    assert_false(refine_corner(flat, {20, 20}, o, fit));
    assert_false(fit.reason.empty());
    // a single straight edge: no corner either
    const cv::Mat edge = saddle(41, {20, 500}, 0, kPi / 2, 0.8);
    assert_false(refine_corner(edge, {20, 20}, o, fit));
    // window at the image border
    const cv::Mat img = saddle(41, {20.2, 20.4}, 0.1, 1.7, 0.8);
    assert_false(refine_corner(img, {0.5, 20}, o, fit));
    assert_string_equal(fit.reason.c_str(), "window not inside the image");
    assert_false(refine_corner(img, {20, 40.4}, o, fit));
    assert_false(refine_corner(img, {-100, 1e9}, o, fit));
    // non-finite position
    assert_false(refine_corner(img, {NAN, 20}, o, fit));
    assert_string_equal(fit.reason.c_str(), "position not finite");
    assert_false(refine_corner(img, {20, INFINITY}, o, fit));
    // empty, colour, 16-bit image
    assert_false(refine_corner(cv::Mat(), {20, 20}, o, fit));
    assert_string_equal(fit.reason.c_str(), "not an 8-bit grey image");
    cv::Mat colour;
    cv::cvtColor(img, colour, cv::COLOR_GRAY2BGR);
    assert_false(refine_corner(colour, {20, 20}, o, fit));
    cv::Mat wide;
    img.convertTo(wide, CV_16U);
    assert_false(refine_corner(wide, {20, 20}, o, fit));
    // window too small; a start far from any corner walks too far or fails
    o.half_window = 1;
    assert_false(refine_corner(img, {20, 20}, o, fit));
    o.half_window = 5;
    assert_true(refine_corner(img, {20.7, 19.5}, o, fit));
    assert_true(cv::norm(fit.p - cv::Point2d(20.2, 20.4)) < 0.01);
    // low contrast: rejected by min_contrast
    const cv::Mat faint = saddle(41, {20.2, 20.4}, 0.1, 1.7, 0.8, 0, 1, 120, 126);
    assert_false(refine_corner(faint, {20, 20}, o, fit));
    assert_string_equal(fit.reason.c_str(), "contrast too low");
}

// ---- rendered views ------------------------------------------------------------

struct Errors {
    std::vector<double> axis;  // |du|, |dv|
    double max = 0;
    int rejected = 0, corners = 0;
    void add(cv::Point2d e)
    {
        axis.push_back(std::fabs(e.x));
        axis.push_back(std::fabs(e.y));
        max = std::max(max, cv::norm(e));
        ++corners;
    }
    double median()
    {
        if (axis.empty()) return 0;
        std::nth_element(axis.begin(), axis.begin() + axis.size() / 2, axis.end());
        return axis[axis.size() / 2];
    }
};

// Board normal against the line of sight to the board's centre, deg.
double tilt_deg(const Pose& p, const BoardSpec& b)
{
    const double cX = 0.5 * (b.cols - 1) * b.square_m, cY = 0.5 * (b.rows - 1) * b.square_m;
    double c[3], n[3] = {p.R[2], p.R[5], p.R[8]};
    for (int k = 0; k < 3; ++k) c[k] = p.R[3 * k] * cX + p.R[3 * k + 1] * cY + p.t[k];
    const double cn = std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    return std::acos(std::fabs(c[0] * n[0] + c[1] * n[1] + c[2] * n[2]) / cn) * 180 / kPi;
}

// The views of a session to render: the n most tilted with >= 40 corners.
std::vector<size_t> grazing_views(const SynthResult& s, const BoardSpec& b, size_t n)
{
    std::vector<std::pair<double, size_t>> t;
    for (size_t v = 0; v < s.observations.views.size(); ++v)
        if (s.observations.views[v].corners.size() >= 40) t.push_back({-tilt_deg(s.truth.poses[v], b), v});
    std::sort(t.begin(), t.end());
    std::vector<size_t> out;
    for (size_t k = 0; k < std::min(n, t.size()); ++k) out.push_back(t[k].second);
    return out;
}

struct Figures {
    Errors model, subpix, detect;
};

// The exact corners of view v by id.
std::map<int, cv::Point2d> exact_corners(const View& view, const BoardSpec& b)
{
    std::map<int, cv::Point2d> m;
    for (const Corner& c : view.corners) {
        const int id = int(std::lround(c.Y / b.square_m)) * b.cols + int(std::lround(c.X / b.square_m));
        m[id] = {c.u, c.v};
    }
    return m;
}

// Every exact corner with its four neighbours in view, started 1 px off in
// a random direction, refined by refine_corner and by cornerSubPix with the
// window rule of detect.cpp (min(5, 0.4 local square)); the grid steps from
// the exact neighbours moved by up to 0.5 px (interpolated ChArUco corners
// are that far off).
void refine_view(const cv::Mat& grey, const std::map<int, cv::Point2d>& exact, const BoardSpec& b, Rng& rng,
                 Figures& f)
{
    auto jitter = [&](cv::Point2d p, double r) {
        const double a = rng.uniform(0, 2 * kPi);
        return p + r * cv::Point2d(std::cos(a), std::sin(a));
    };
    for (const auto& [id, p] : exact) {
        const int i = id % b.cols;
        auto at = [&](int di, int dj) {
            const auto it = (i + di >= 0 && i + di < b.cols) ? exact.find(id + dj * b.cols + di) : exact.end();
            return it == exact.end() ? cv::Point2d(NAN, NAN) : it->second;
        };
        const cv::Point2d l = at(-1, 0), r = at(1, 0), u = at(0, -1), d = at(0, 1);
        if (!(std::isfinite(l.x) && std::isfinite(r.x) && std::isfinite(u.x) && std::isfinite(d.x))) continue;
        const double square = 0.25 * (cv::norm(l - p) + cv::norm(r - p) + cv::norm(u - p) + cv::norm(d - p));
        const int half = std::min(5, int(0.4 * square));
        if (half < 2) continue;
        const cv::Point2d start = jitter(p, 1.0);
        CornerRefineOptions o;
        o.half_window = half;
        o.step_i = 0.5 * (jitter(r, 0.5) - jitter(l, 0.5));
        o.step_j = 0.5 * (jitter(d, 0.5) - jitter(u, 0.5));
        if (b.kind == BoardSpec::Charuco) o.marker_clearance = 0.5 * (1 - b.marker_m / b.square_m);
        CornerFit fit;
        if (refine_corner(grey, start, o, fit)) {
            f.model.add(fit.p - p);
            if (cv::norm(fit.p - p) > 0.15)
                std::printf("  corner %d: error %.3f px, sigma_px %.3f, rms %.1f, blur %.2f, angle %.1f, contrast %.0f, half %d, pixels %d\n", id,
                            cv::norm(fit.p - p), fit.sigma_px, fit.rms, fit.blur_px, fit.edge_angle_deg, fit.contrast, half, fit.pixels);
        }
        else ++f.model.rejected;
        std::vector<cv::Point2f> one{cv::Point2f(start)};
        cv::cornerSubPix(grey, one, cv::Size(half, half), cv::Size(-1, -1),
                         cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 0.001));
        f.subpix.add(cv::Point2d(one[0]) - p);
    }
}

// detect_view on a ChArUco view: its corners against the exact ones.
void detect_charuco_view(const cv::Mat& grey, const std::map<int, cv::Point2d>& exact, const BoardSpec& b,
                         Figures& f)
{
    std::vector<Corner> corners;
    std::string reason;
    if (!detect_view(grey, b, DetectOptions{}, corners, reason)) {
        std::printf("  detect_view: %s\n", reason.c_str());
        ++f.detect.rejected;
        return;
    }
    for (const Corner& c : corners) {
        const int id = int(std::lround(c.Y / b.square_m)) * b.cols + int(std::lround(c.X / b.square_m));
        const auto it = exact.find(id);
        if (it != exact.end()) f.detect.add(cv::Point2d(c.u, c.v) - it->second);
    }
}

void test_rendered_views(void**)
{
    Figures all;
    Rng rng(3);
    for (const std::string lens : {"fisheye185", "fisheye185-central", "fullframe16mm"})
        for (const std::string kind : {"checkerboard", "charuco"}) {
            SynthOptions so;
            so.lens = lens;
            so.views = 24;
            so.noise_px = 0;  // the observations are the exact projections
            so.max_tilt_deg = 72;
            so.seed = 5;
            so.heldout_views = 0;
            so.test_points_per_depth = 1;
            const SynthResult s = synthesize(so);
            const BoardSpec b = parse_board(kind + ":14x10:0.04");
            ChartRenderer renderer(chart_camera(s.truth.lens), b, 2);
            Figures f;
            for (size_t v : grazing_views(s, b, 1)) {
                ChartRenderOptions ro;
                ro.seed = 11 + v;
                const Image img = renderer.render(s.truth.poses[v], ro);
                const cv::Mat grey(int(img.height), int(img.width), CV_8UC1, const_cast<uint8_t*>(img.pixels.data()));
                const std::map<int, cv::Point2d> exact = exact_corners(s.observations.views[v], b);
                refine_view(grey, exact, b, rng, f);
                if (b.kind == BoardSpec::Charuco) detect_charuco_view(grey, exact, b, f);
                std::printf("  %s %s view %zu: tilt %.0f deg\n", lens.c_str(), kind.c_str(), v,
                            tilt_deg(s.truth.poses[v], b));
            }
            std::printf("%-18s %-12s model: %4d corners, median %.3f max %.3f px, %d rejected | cornerSubPix: median "
                        "%.3f max %.3f px | detect_view: %d corners, median %.3f max %.3f px\n",
                        lens.c_str(), kind.c_str(), f.model.corners, f.model.median(), f.model.max, f.model.rejected,
                        f.subpix.median(), f.subpix.max, f.detect.corners, f.detect.median(), f.detect.max);
            for (Errors* e : {&f.model, &f.subpix, &f.detect}) {
                Errors& a = e == &f.model ? all.model : e == &f.subpix ? all.subpix : all.detect;
                a.axis.insert(a.axis.end(), e->axis.begin(), e->axis.end());
                a.max = std::max(a.max, e->max);
                a.corners += e->corners;
                a.rejected += e->rejected;
            }
        }
    std::printf("all: model median %.3f max %.3f px (%d corners, %d rejected); cornerSubPix median %.3f max %.3f px; "
                "detect_view (ChArUco) median %.3f max %.3f px (%d corners)\n",
                all.model.median(), all.model.max, all.model.corners, all.model.rejected, all.subpix.median(),
                all.subpix.max, all.detect.median(), all.detect.max, all.detect.corners);
    // the bar is a 0.05 px median and no corner above 0.5 px; measured
    // 0.018 / 0.21 px (model) and 0.014 / 0.13 px (detect_view), against
    // cornerSubPix's 0.033 / 5.7 px
    assert_true(all.model.median() <= 0.03);
    assert_true(all.model.max <= 0.3);
    assert_true(all.model.rejected <= all.model.corners / 50);
    assert_true(all.detect.corners >= 100);
    assert_true(all.detect.median() <= 0.03);
    assert_true(all.detect.max <= 0.3);
}

// Corner::sigma_px in observations.json: a fifth element when known, read
// back; four elements read as 0 (unknown); a negative one refused.
void test_sigma_in_observations(void**)
{
    char tmpl[] = "/tmp/axcam-corner-refine-XXXXXX";
    assert_non_null(mkdtemp(tmpl));
    const std::string dir = tmpl, f = dir + "/obs.json";
    Observations o;
    o.image_width = 100;
    o.image_height = 80;
    o.views.push_back({"a", {{0, 0, 10.5, 20.25, 0.0125}, {0.04, 0, 30.5, 20.5}}});
    write_observations(f, o);
    const Observations r = read_observations(f);
    assert_int_equal(r.views.size(), 1);
    assert_int_equal(r.views[0].corners.size(), 2);
    assert_true(std::fabs(r.views[0].corners[0].sigma_px - 0.0125) < 1e-12);
    assert_true(r.views[0].corners[1].sigma_px == 0);
    assert_true(r.views[0].corners[0].u == 10.5 && r.views[0].corners[1].X == 0.04);
    auto message = [&](const std::string& corners) {
        std::ofstream(f) << "{\"image_width\": 4, \"image_height\": 2, \"views\": [{\"name\": \"a\", \"corners\": ["
                         << corners << "]}]}";
        try {
            read_observations(f);
        } catch (const std::exception& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    assert_true(message("[0, 0, 1, 2, -0.1]").find("corners[0][4]: expected sigma_px, a number >= 0") !=
                std::string::npos);
    assert_true(message("[0, 0, 1, 2, \"x\"]").find("corners[0][4]: expected a number, got string") !=
                std::string::npos);
    assert_true(message("[0, 0, 1, 2, 0.1, 7]").find("expected [X, Y, u, v], got 6 elements") != std::string::npos);
    assert_true(message("[0, 0, 1, 2, 0.1]").empty());
    unlink(f.c_str());
    rmdir(dir.c_str());
}

// detect_view fills sigma_px: positive, small on a clean image.
void test_detect_fills_sigma(void**)
{
    const BoardSpec b = parse_board("checkerboard:5x4:0.04");
    cv::Mat img(300, 360, CV_8U, cv::Scalar(225));
    for (int j = 0; j < 5; ++j)  // 6 x 5 squares: 5 x 4 inner corners
        for (int i = 0; i < 6; ++i)
            if ((i + j) % 2 == 0) cv::rectangle(img, cv::Rect(40 + 40 * i, 30 + 40 * j, 40, 40), cv::Scalar(25), cv::FILLED);
    cv::GaussianBlur(img, img, cv::Size(0, 0), 1.0);
    std::vector<Corner> corners;
    std::string reason;
    const bool found = detect_view(img, b, DetectOptions{}, corners, reason);
    if (!found) std::printf("detect_view: %s\n", reason.c_str());
    assert_true(found);
    assert_int_equal(corners.size(), 20);
    for (const Corner& c : corners) {
        assert_true(c.sigma_px > 0 && c.sigma_px < 0.02);
        // the corners lie on the drawn grid (pixel edges at 40 k - 0.5)
        const double fu = std::fmod(c.u + 0.5, 40.0), fv = std::fmod(c.v + 0.5 - 30, 40.0);
        assert_true(std::min(fu, 40 - fu) < 0.02 && std::min(fv, 40 - fv) < 0.02);
    }
}

}  // namespace

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_saddles),
        cmocka_unit_test(test_sigma_matches_scatter),
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_sigma_in_observations),
        cmocka_unit_test(test_detect_fills_sigma),
        cmocka_unit_test(test_rendered_views),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
