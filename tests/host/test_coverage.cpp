// test_coverage.cpp — the live-capture helpers capture/coverage.* (progress
// bars of a fisheye calibration session) and capture/sharpness.* (chart edge
// width): synthetic corner sets in known parts of the image, degenerate
// views, a whole synthetic fisheye session, and rendered fisheye ChArUco
// views, sharp and blurred.
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "vision/board.hpp"
#include "capture/coverage.hpp"
#include "capture/sharpness.hpp"
#include "vision/detect.hpp"
#include "io/image_io.hpp"
#include "sim/render_chart.hpp"
#include "sim/synth.hpp"
#include "sim/truth_lens.hpp"

// CMocka last: its macros (fail, ...) clash with the C++ library.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}
#include "support/host_asserts.hpp"

using namespace axcam;
using namespace axcam::capture;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kSquare = 0.04;  // chart square, m


// ---- synthetic corner sets --------------------------------------------------------
// Image 1000 x 800: circle centre (499.5, 399.5), R = 400 by default.
constexpr int kW = 1000, kH = 800;
constexpr double kCx = 499.5, kCy = 399.5, kR = 400;

// An n x n grid of chart corners (kSquare apart) centred on pixel (u0, v0):
// pixel = centre + M * (i, j), M in px per square (row-major 2 x 2).
std::vector<Corner> grid(double u0, double v0, int n, const double M[4])
{
    std::vector<Corner> c;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const double a = i - (n - 1) / 2.0, b = j - (n - 1) / 2.0;
            c.push_back({i * kSquare, j * kSquare, u0 + M[0] * a + M[1] * b, v0 + M[2] * a + M[3] * b});
        }
    return c;
}

// Frontal grid of `px` pixels per square.
std::vector<Corner> frontal(double u0, double v0, int n, double px)
{
    const double M[4] = {px, 0, 0, px};
    return grid(u0, v0, n, M);
}

// A grid foreshortened by cos(tilt) along a direction at `axis` rad: what a
// chart tilted by `tilt` looks like near the image centre (locally pinhole).
std::vector<Corner> tilted(double u0, double v0, int n, double px, double tilt_deg, double axis = 0.3)
{
    const double c = std::cos(axis), s = std::sin(axis), k = std::cos(tilt_deg * kPi / 180);
    // M = px * Rot(axis) diag(1, k) Rot(-axis), times a rotation (roll) for generality
    const double D[4] = {c * c + k * s * s, c * s - k * s * c, s * c - k * c * s, s * s + k * c * c};
    const double roll = 0.5, cr = std::cos(roll), sr = std::sin(roll);
    const double M[4] = {px * (cr * D[0] - sr * D[2]), px * (cr * D[1] - sr * D[3]),
                         px * (sr * D[0] + cr * D[2]), px * (sr * D[1] + cr * D[3])};
    return grid(u0, v0, n, M);
}

// The middle of periphery sector k at radius frac * R.
void sector_point(int k, double frac, double& u, double& v)
{
    const double phi = -kPi + (k + 0.5) * 2 * kPi / kCoverageSectors;
    u = kCx + frac * kR * std::cos(phi);
    v = kCy + frac * kR * std::sin(phi);
}

std::vector<Corner> sector_view(int k, int n = 3)
{
    double u, v;
    sector_point(k, 0.82, u, v);
    return frontal(u, v, n, 12);
}

// The distance the local fit should see for a frontal grid of `px` per square
// at the image centre: the equidistant lens has f = R / (pi / 2) px/rad.
double frontal_distance(double px) { return kSquare / (px / (kR / (kPi / 2))); }

void test_defaults(void**)
{
    const CoverageOptions d = default_coverage_options(kW, kH);
    assert_near(d.circle_cx, kCx, 0);
    assert_near(d.circle_cy, kCy, 0);
    assert_near(d.circle_radius, kR, 0);
    const Coverage c(kW, kH);
    assert_near(c.options().circle_radius, kR, 0);
    const CoverageProgress p = c.progress();
    assert_int_equal(p.views, 0);
    assert_int_equal(p.sectors_reachable, 12);
    assert_true(p.periphery == 0 && p.centre == 0 && p.tilt == 0 && p.distance == 0 && !p.enough);

    for (const auto& bad : {std::make_pair(0, 10), std::make_pair(10, -1)}) {
        bool threw = false;
        try {
            Coverage(bad.first, bad.second);
        } catch (const std::invalid_argument& e) {
            threw = std::string(e.what()).find("size") != std::string::npos;
        }
        assert_true(threw);
    }
    CoverageOptions o;
    o.fov_deg = 0;
    bool threw = false;
    try {
        Coverage(kW, kH, o);
    } catch (const std::invalid_argument& e) {
        threw = std::string(e.what()).find("field of view") != std::string::npos;
    }
    assert_true(threw);
}

void test_periphery(void**)
{
    Coverage c(kW, kH);
    // 3 corners in a sector are not enough; 9 are
    std::vector<Corner> three = sector_view(4);
    three.resize(3);
    assert_int_equal(int(c.add(three).sectors), 0);
    assert_near(c.progress().periphery, 0, 0);
    const ViewCoverage vc = c.add(sector_view(4));
    assert_int_equal(int(vc.sectors), 1 << 4);
    assert_int_equal(vc.new_sectors, 1);
    assert_int_equal(vc.centre_corners, 0);
    CoverageProgress p = c.progress();
    assert_near(p.periphery, 1.0 / 12, 1e-12);
    assert_int_equal(int(p.sectors), 1 << 4);
    assert_int_equal(p.views, 2);
    assert_near(p.centre, 0, 0);
    // the same sector again adds nothing new
    assert_int_equal(c.add(sector_view(4)).new_sectors, 0);
    assert_near(c.progress().periphery, 1.0 / 12, 1e-12);
    // inside the ring (0.5 R) is no periphery
    double u, v;
    sector_point(7, 0.5, u, v);
    assert_int_equal(int(c.add(frontal(u, v, 3, 12)).sectors), 0);
    for (int k = 0; k < 12; ++k) c.add(sector_view(k));
    p = c.progress();
    assert_near(p.periphery, 1, 0);
    assert_int_equal(p.sectors_covered, 12);
    // a view spanning two sectors covers both
    Coverage two(kW, kH);
    sector_point(0, 0.85, u, v);
    const double phi = -kPi + 2 * kPi / 12;  // the border of sectors 0 and 1
    const double M[4] = {-std::sin(phi) * 10, 0, std::cos(phi) * 10, 0};
    std::vector<Corner> along;
    for (int i = -4; i <= 4; ++i)
        for (int j = 0; j < 2; ++j) {
            const double r = (0.85 + 0.03 * j) * kR;
            along.push_back({i * kSquare, j * kSquare, kCx + r * std::cos(phi) + M[0] * i, kCy + r * std::sin(phi) + M[2] * i});
        }
    assert_int_equal(int(two.add(along).sectors), 3);
    assert_near(two.progress().periphery, 2.0 / 12, 1e-12);
}

// A wide-angle sensor whose image circle (the half diagonal) overhangs the
// top and bottom: those sectors cannot be reached and do not count.
void test_reachable(void**)
{
    CoverageOptions o;
    o.circle_radius = std::hypot(3000, 2000) / 2;
    Coverage c(3000, 2000, o);
    CoverageProgress p = c.progress();
    assert_int_equal(p.sectors_reachable, 8);  // the 4 sectors within 30 deg of vertical are off the sensor
    const double R = o.circle_radius, cx = 1499.5, cy = 999.5;
    for (int k = 0; k < 12; ++k) {
        const double phi = -kPi + (k + 0.5) * 2 * kPi / 12;
        // as far out as the sensor allows, at least 0.7 R
        double r = 0.98 * R;
        while (r > 0.7 * R && (std::fabs(r * std::cos(phi)) > 1480 || std::fabs(r * std::sin(phi)) > 980)) r -= 5;
        c.add(frontal(cx + r * std::cos(phi), cy + r * std::sin(phi), 3, 8));
    }
    p = c.progress();
    assert_int_equal(p.sectors_covered, 8);
    assert_near(p.periphery, 1, 0);
}

void test_centre(void**)
{
    Coverage c(kW, kH);
    // 7 corners in the disc are not enough
    std::vector<Corner> seven = frontal(kCx, kCy, 4, 20);
    seven.resize(7);
    c.add(seven);
    assert_near(c.progress().centre, 0, 0);
    const ViewCoverage vc = c.add(frontal(kCx + 30, kCy - 20, 4, 20));
    assert_int_equal(vc.centre_corners, 16);
    assert_near(c.progress().centre, 0.5, 1e-12);
    // a chart beside the disc (0.5 R out) does not count
    c.add(frontal(kCx + 0.5 * kR, kCy, 4, 10));
    assert_near(c.progress().centre, 0.5, 1e-12);
    c.add(frontal(kCx, kCy, 7, 20));
    assert_near(c.progress().centre, 1, 0);
    c.add(frontal(kCx, kCy, 7, 20));
    assert_near(c.progress().centre, 1, 0);  // capped
    assert_int_equal(c.progress().centre_views, 3);
}

void test_tilt(void**)
{
    Coverage c(kW, kH);
    ViewCoverage vc = c.add(frontal(kCx, kCy, 7, 20));
    std::printf("  frontal: tilt %.2f deg, distance %.4f m (expected %.4f)\n", vc.tilt_deg, vc.distance_m,
                frontal_distance(20));
    assert_near(vc.tilt_deg, 0, 1);
    assert_near(vc.distance_m, frontal_distance(20), 0.02 * frontal_distance(20));
    assert_near(c.progress().tilt, 0, 0.03);
    for (double t : {20.0, 30.0, 45.0, 60.0}) {
        const ViewCoverage m = c.measure(tilted(kCx + 40, kCy + 30, 7, 20, t));
        std::printf("  tilted %.0f deg: measured %.2f deg, distance %.4f m\n", t, m.tilt_deg, m.distance_m);
        assert_near(m.tilt_deg, t, 1.5);
        // the foreshortening leaves the tilt axis at full scale: distance unchanged
        assert_near(m.distance_m, frontal_distance(20), 0.03 * frontal_distance(20));
    }
    assert_int_equal(c.progress().views, 1);  // measure() adds nothing
    c.add(tilted(kCx, kCy, 7, 20, 30));
    const double tilt_30 = c.progress().tilt;
    assert_near(tilt_30, 30.0 / 40, 0.05);
    assert_near(c.progress().tilt_max_deg, 30, 1.5);
    c.add(tilted(kCx - 50, kCy + 20, 7, 20, 45));
    assert_near(c.progress().tilt, 1, 0);
    // in the periphery ring (0.7 R) a view's tilt is not judged
    vc = c.measure(tilted(kCx + 0.7 * kR, kCy, 5, 12, 50));
    assert_true(std::isnan(vc.tilt_deg));
    assert_true(std::isfinite(vc.distance_m));
    assert_near(vc.radius, 0.7, 0.01);
    // ... nor, beyond 0.8 R, its distance
    vc = c.measure(sector_view(2));
    assert_true(std::isnan(vc.tilt_deg) && std::isnan(vc.distance_m));
}

void test_distance(void**)
{
    Coverage c(kW, kH);
    c.add(frontal(kCx, kCy, 7, 20));
    assert_near(c.progress().distance, 0, 1e-9);
    c.add(frontal(kCx, kCy, 7, 20 * std::sqrt(2.0)));  // sqrt 2 nearer
    assert_near(c.progress().distance, 0.5, 0.03);
    c.add(frontal(kCx, kCy, 5, 40));  // twice as near
    assert_near(c.progress().distance, 1, 0);
    const CoverageProgress p = c.progress();
    assert_near(p.distance_max_m / p.distance_min_m, 2, 0.1);
}

// Every bar full with 15 views; enough only once views >= min_views (20).
void test_enough(void**)
{
    CoverageOptions o;
    o.min_views = 20;
    Coverage c(kW, kH, o);
    for (int k = 0; k < 12; ++k) c.add(sector_view(k));
    c.add(frontal(kCx, kCy, 7, 20));
    c.add(tilted(kCx, kCy, 7, 40, 45));
    assert_false(c.progress().enough);
    c.add(frontal(kCx + 20, kCy, 7, 14));
    CoverageProgress p = c.progress();
    std::printf("%s", format_bars(p, 20).c_str());
    assert_true(p.periphery >= 1 && p.centre >= 1 && p.tilt >= 1 && p.distance >= 0.99);
    assert_int_equal(p.views, 15);
    assert_false(p.enough);
    for (int n = 15; n < 19; ++n) c.add(sector_view(n % 12));
    assert_int_equal(c.progress().views, 19);
    assert_false(c.progress().enough);
    c.add(sector_view(3));
    p = c.progress();
    assert_int_equal(p.views, 20);
    assert_true(p.enough);
    assert_true(format_bars(p).find("enough data") != std::string::npos);
    assert_true(format_line(p).find("views 20/20 enough") != std::string::npos);
}

void test_degenerate(void**)
{
    const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
    Coverage c(kW, kH);
    c.add(frontal(kCx, kCy, 7, 20));
    c.add(tilted(kCx, kCy, 7, 30, 25));
    const CoverageProgress before = c.progress();
    auto same_pose_bars = [&](const CoverageProgress& p) {
        assert_near(p.tilt, before.tilt, 0);
        assert_near(p.distance, before.distance, 0);
        assert_near(p.tilt_min_deg, before.tilt_min_deg, 0);
        assert_near(p.distance_max_m, before.distance_max_m, 0);
    };

    // nothing usable: nothing changes, not even the view count
    std::vector<Corner> all_nan = frontal(kCx, kCy, 5, 20);
    for (Corner& k : all_nan) k.u = nan;
    std::vector<Corner> infs = frontal(kCx, kCy, 5, 20);
    for (Corner& k : infs) k.X = inf;
    std::vector<Corner> far = frontal(1e300, -1e300, 4, 1e290);  // off the image
    for (const auto& v : {std::vector<Corner>{}, all_nan, infs, far}) {
        const ViewCoverage vc = c.add(v);
        assert_int_equal(vc.corners, 0);
        assert_int_equal(c.progress().views, before.views);
        same_pose_bars(c.progress());
        assert_near(c.progress().centre, before.centre, 0);
    }

    // usable corners but no pose: collinear, one point, all on one pixel,
    // all at one chart point
    std::vector<Corner> line;
    for (int i = 0; i < 12; ++i) line.push_back({i * kSquare, 0, kCx + 15.0 * i, kCy + 5.0 * i});
    std::vector<Corner> one_pixel = frontal(kCx, kCy, 4, 20), one_chart = frontal(kCx, kCy, 4, 20);
    for (Corner& k : one_pixel) k.u = kCx, k.v = kCy;
    for (Corner& k : one_chart) k.X = k.Y = 0.1;
    std::vector<Corner> some_nan = frontal(kCx, kCy, 5, 20);
    for (size_t n = 0; n < some_nan.size(); ++n)
        if ((n % 5 + n / 5) % 2) some_nan[n].v = nan;  // 13 left, in a checker pattern
    int views = before.views;
    for (const auto& v : {line, std::vector<Corner>{{0, 0, kCx, kCy}}, one_pixel, one_chart}) {
        const ViewCoverage vc = c.add(v);
        assert_true(std::isnan(vc.tilt_deg) && std::isnan(vc.distance_m));
        assert_int_equal(c.progress().views, ++views);
        same_pose_bars(c.progress());
    }
    // a view with some NaN corners uses the others
    const ViewCoverage vc = c.measure(some_nan);
    assert_int_equal(vc.corners, 13);
    assert_near(vc.tilt_deg, 0, 1.5);
    assert_near(vc.distance_m, frontal_distance(20), 0.02 * frontal_distance(20));
    const CoverageProgress p = c.progress();
    assert_true(p.periphery >= 0 && p.periphery <= 1 && p.centre >= 0 && p.centre <= 1);
    assert_true(format_bars(p, 0).find("periphery [") == 0);  // width clamped to 1
}

void test_format(void**)
{
    Coverage c(kW, kH);
    std::string s = format_bars(c.progress(), 10);
    assert_true(s.find("periphery [----------]   0%  0/12 sectors\n") == 0);
    assert_true(s.find("tilt      [----------]   0%  none measured") != std::string::npos);
    c.add(sector_view(0));
    c.add(frontal(kCx, kCy, 7, 20));
    c.add(tilted(kCx, kCy, 7, 20, 20));
    s = format_bars(c.progress(), 12);
    std::printf("%s%s\n", s.c_str(), format_line(c.progress()).c_str());
    assert_true(s.find("periphery [#-----------]   8%  1/12 sectors") != std::string::npos);
    assert_true(s.find("centre    [############] 100%  2/2 views") != std::string::npos);
    assert_true(s.find("tilt      [######------]  ") != std::string::npos);
    assert_true(s.find("views     3/15\n") != std::string::npos);
    assert_true(format_line(c.progress()).find("periphery 8% centre 100% tilt ") == 0);
}

// ---- a synthetic fisheye session --------------------------------------------------

SynthResult session(int views, uint64_t seed = 1, double max_tilt_deg = 60)
{
    SynthOptions so;  // fisheye185, 14 x 10 corners of 40 mm, 0.3-1 m, tilts up to 60 deg
    so.views = views;
    so.seed = seed;
    so.max_tilt_deg = max_tilt_deg;
    so.heldout_views = 0;
    so.test_points_per_depth = 0;
    return synthesize(so);
}

// The true tilt and distance at a view's anchor corner (the one nearest the
// corners' centroid, as coverage.cpp picks it).
void true_pose_at_anchor(const Pose& pose, const std::vector<Corner>& corners, double& tilt_deg, double& dist_m)
{
    double mu = 0, mv = 0;
    for (const Corner& c : corners) mu += c.u / corners.size(), mv += c.v / corners.size();
    const Corner* a = &corners[0];
    for (const Corner& c : corners)
        if (std::hypot(c.u - mu, c.v - mv) < std::hypot(a->u - mu, a->v - mv)) a = &c;
    double P[3];
    for (int i = 0; i < 3; ++i) P[i] = pose.R[3 * i] * a->X + pose.R[3 * i + 1] * a->Y + pose.t[i];
    dist_m = std::sqrt(P[0] * P[0] + P[1] * P[1] + P[2] * P[2]);
    const double cos_t = std::fabs(pose.R[2] * P[0] + pose.R[5] * P[1] + pose.R[8] * P[2]) / dist_m;
    tilt_deg = std::acos(std::min(1.0, cos_t)) * 180 / kPi;
}

void test_synthetic_session(void**)
{
    const SynthResult s = session(36);
    const Observations& obs = s.observations;
    Coverage c(obs.image_width, obs.image_height);
    double tilt_err = 0, tilt_worst = 0, dist_err = 0, dist_worst = 0;
    int tilts = 0, dists = 0;
    for (size_t k = 0; k < obs.views.size(); ++k) {
        const ViewCoverage vc = c.add(obs.views[k].corners);
        double t, d;
        true_pose_at_anchor(s.truth.poses[k], obs.views[k].corners, t, d);
        if (std::isfinite(vc.tilt_deg)) {
            ++tilts;
            tilt_err += std::fabs(vc.tilt_deg - t);
            tilt_worst = std::max(tilt_worst, std::fabs(vc.tilt_deg - t));
        }
        if (std::isfinite(vc.distance_m)) {
            ++dists;
            dist_err += std::fabs(vc.distance_m / d - 1);
            dist_worst = std::max(dist_worst, std::fabs(vc.distance_m / d - 1));
        }
        if (k == 14 || k == 35) {
            const CoverageProgress p = c.progress();
            std::printf("  after %zu views: %s\n", k + 1, format_line(p).c_str());
        }
    }
    std::printf("  tilt measured in %d views: mean error %.1f deg, worst %.1f deg\n", tilts, tilt_err / tilts, tilt_worst);
    std::printf("  distance measured in %d views: mean error %.1f %%, worst %.1f %%\n", dists, 100 * dist_err / dists,
                100 * dist_worst);
    const CoverageProgress p = c.progress();
    std::printf("%s", format_bars(p).c_str());
    assert_near(p.periphery, 1, 0);
    assert_near(p.centre, 1, 0);
    assert_near(p.tilt, 1, 0);
    assert_near(p.distance, 1, 0);
    assert_int_equal(p.views, 36);
    assert_true(p.enough);
    assert_above(tilts, 8);
    // measured: tilt 0.6 deg mean, 1.3 deg worst; distance 2.9 % mean, 5.7 % worst
    assert_below(tilt_err / tilts, 2);
    assert_below(tilt_worst, 4);
    assert_above(dists, 15);
    assert_below(dist_err / dists, 0.05);
    assert_below(dist_worst, 0.1);
}

// Charts that all face the camera, anywhere in the image: the rough lens
// model reads some tilt away from the centre, but far from a full bar.
void test_frontal_session(void**)
{
    const SynthResult s = session(36, 1, 0);
    Coverage c(s.observations.image_width, s.observations.image_height);
    for (const View& v : s.observations.views) c.add(v.corners);
    const CoverageProgress p = c.progress();
    std::printf("  frontal charts: %s, tilts %.1f-%.1f deg\n", format_line(p).c_str(), p.tilt_min_deg, p.tilt_max_deg);
    assert_below(p.tilt, 0.6);
    assert_false(p.enough);
}

// ---- sharpness -----------------------------------------------------------------------

cv::Mat as_mat(const Image& img)
{
    return cv::Mat(int(img.height), int(img.width), CV_8UC1, const_cast<uint8_t*>(img.pixels.data())).clone();
}

// The fisheye185 truth lens at half its resolution (1224 x 1024): the same
// rays per unit of image, a quarter of the pixels to render.
TruthLens half_lens(const TruthLens& l)
{
    TruthLens h = l;
    h.image_width = l.image_width / 2;
    h.image_height = l.image_height / 2;
    h.cx = (l.cx + 0.5) / 2 - 0.5;
    h.cy = (l.cy + 0.5) / 2 - 0.5;
    for (double& r : h.radius_px) r /= 2;
    h.image_circle_px /= 2;
    return h;
}

std::vector<Corner> halved(const std::vector<Corner>& corners)
{
    std::vector<Corner> out;
    for (Corner c : corners) {
        c.u = (c.u + 0.5) / 2 - 0.5;
        c.v = (c.v + 0.5) / 2 - 0.5;
        out.push_back(c);
    }
    return out;
}

void test_sharpness(void**)
{
    const SynthResult s = session(6, 3);
    const BoardSpec board = parse_board("charuco:14x10:0.04");
    const TruthLens lens = half_lens(s.truth.lens);
    const ChartRenderer renderer(chart_camera(lens), board);
    ChartRenderOptions ro;  // optical blur 0.6 px, noise 2 grey levels, vignetting
    const double sigmas[] = {1, 2, 3};
    double worst_sharp = 0, worst_sigma1 = 0, best_sigma2 = 1e9, best_motion = 1e9;
    int rendered = 0;
    for (size_t k = 0; k < s.observations.views.size() && rendered < 3; ++k) {
        const std::vector<Corner> truth = halved(s.observations.views[k].corners);
        if (truth.size() < 40) continue;
        ++rendered;
        ro.seed = k;
        const cv::Mat img = as_mat(renderer.render(s.truth.poses[k], ro));
        const double sharp = chart_edge_width(img, truth);
        std::vector<Corner> found;
        std::string reason;
        const bool detected = detect_view(img, board, DetectOptions(), found, reason);
        const double sharp_detected = detected ? chart_edge_width(img, found) : NAN;
        std::printf("  view %zu: sharp %.2f px (%zu true corners), %.2f px (%zu detected)", k, sharp, truth.size(),
                    sharp_detected, found.size());
        assert_true(detected);
        assert_near(sharp_detected, sharp, 0.2);
        worst_sharp = std::max(worst_sharp, sharp);
        double previous = sharp;
        for (int i = 0; i < 3; ++i) {
            cv::Mat blurred;
            cv::GaussianBlur(img, blurred, cv::Size(0, 0), sigmas[i]);
            const double w = chart_edge_width(blurred, truth);
            std::printf(", sigma %.0f %.2f px", sigmas[i], w);
            assert_above(w, previous + 0.5);  // monotonic in the blur
            previous = w;
            if (i == 0) worst_sigma1 = std::max(worst_sigma1, w);
            if (i == 1) best_sigma2 = std::min(best_sigma2, w);
        }
        // motion blur: an 8 px horizontal smear; and a diagonal one (printed
        // only: a smear along a view's edges rightly leaves them sharp)
        cv::Mat smeared, diagonal;
        cv::blur(img, smeared, cv::Size(8, 1));
        cv::filter2D(img, diagonal, -1, cv::Mat::eye(6, 6, CV_32F) / 6.0);
        const double motion = chart_edge_width(smeared, truth);
        std::printf(", motion 8 px %.2f px, diagonal 8.5 px %.2f px\n", motion, chart_edge_width(diagonal, truth));
        best_motion = std::min(best_motion, motion);
    }
    assert_int_equal(rendered, 3);
    // the threshold between them, with margin (measured: sharp <= 2.3 px,
    // sigma 1 <= 3.2 px, sigma 2 >= 4.3 px, motion 8 px >= 4.5 px)
    assert_below(worst_sharp, kMaxEdgeWidthPx - 1.0);
    assert_below(worst_sigma1, kMaxEdgeWidthPx - 0.4);
    assert_above(best_sigma2, kMaxEdgeWidthPx + 0.4);
    assert_above(best_motion, kMaxEdgeWidthPx + 0.4);
}

void test_sharpness_degenerate(void**)
{
    const double nan = std::numeric_limits<double>::quiet_NaN();
    // a synthetic checker corner, sharp: about the pixel grid's own width
    cv::Mat img(64, 64, CV_8UC1);
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) img.at<uint8_t>(y, x) = ((x < 32) != (y < 32)) ? 220 : 30;
    const std::vector<Corner> one{{0, 0, 31.5, 31.5}};
    const double w = chart_edge_width(img, one);
    std::printf("  ideal step edge: %.2f px\n", w);
    assert_near(w, 1.41, 0.15);
    cv::Mat blurred;
    cv::GaussianBlur(img, blurred, cv::Size(0, 0), 2.0);
    const double wb = chart_edge_width(blurred, one);
    std::printf("  step edge, sigma 2: %.2f px (sigma sqrt(2 pi) = %.2f)\n", wb, 2 * std::sqrt(2 * kPi));
    assert_near(wb, 2 * std::sqrt(2 * kPi), 0.6);

    assert_true(std::isnan(chart_edge_width(img, {})));
    assert_true(std::isnan(chart_edge_width(cv::Mat(), one)));
    assert_true(std::isnan(chart_edge_width(cv::Mat(64, 64, CV_8UC1, cv::Scalar(128)), one)));  // no contrast
    assert_true(std::isnan(chart_edge_width(img, {{0, 0, nan, 31.5}})));
    assert_true(std::isnan(chart_edge_width(img, {{0, 0, 2, 2}, {0, 0, 1e300, -1e300}})));  // windows off the image
    bool threw = false;
    try {
        chart_edge_width(cv::Mat(64, 64, CV_8UC3, cv::Scalar(0, 0, 0)), one);
    } catch (const std::invalid_argument& e) {
        threw = std::string(e.what()).find("grey") != std::string::npos;
    }
    assert_true(threw);
}

}  // namespace

int main()
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults),
        cmocka_unit_test(test_periphery),
        cmocka_unit_test(test_reachable),
        cmocka_unit_test(test_centre),
        cmocka_unit_test(test_tilt),
        cmocka_unit_test(test_distance),
        cmocka_unit_test(test_enough),
        cmocka_unit_test(test_degenerate),
        cmocka_unit_test(test_format),
        cmocka_unit_test(test_synthetic_session),
        cmocka_unit_test(test_frontal_session),
        cmocka_unit_test(test_sharpness),
        cmocka_unit_test(test_sharpness_degenerate),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
