// sharpness.cpp — see sharpness.hpp.
#include "capture/sharpness.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

#include "core/stats.hpp"

namespace axcam::capture {

namespace {

constexpr double kWindowFraction = 0.5;  // of the nearest-corner distance: reaches the squares' middles
constexpr int kMinHalf = 4, kMaxHalf = 20;  // 20 px holds an edge blurred by sigma 6
constexpr int kDefaultHalf = 8;          // a lone corner
constexpr double kMinContrast = 10;      // grey levels; below it the edge is lost in noise
// Gradients below this fraction of the window's largest are left out: noise in
// the flat squares would otherwise add to sum(g) and widen the edges. Cutting
// a Gaussian edge's tails there changes its width by only 3 %, the same at
// every blur.
constexpr double kGradientFloor = 0.1;
constexpr int kBins = 4;              // gradient directions, 45 deg apart (a power of 2)
// A direction bin needs this share of the window's gradient to be judged: an
// edge's flanks, whose noisy directions stray into the next bin, are not an
// edge of their own.
constexpr double kMinBinShare = 0.25;
constexpr double kPi = 3.14159265358979323846;

bool finite(const Corner& c) { return std::isfinite(c.u) && std::isfinite(c.v); }

// Distance from each corner to its nearest other corner, px (NaN if alone).
std::vector<double> nearest_distances(const std::vector<Corner>& pts)
{
    std::vector<double> d(pts.size(), std::numeric_limits<double>::infinity());
    for (size_t i = 0; i < pts.size(); ++i)
        for (size_t j = i + 1; j < pts.size(); ++j) {
            const double e = std::hypot(pts[i].u - pts[j].u, pts[i].v - pts[j].v);
            if (e > 0.5) {  // a duplicate corner is no neighbour
                d[i] = std::min(d[i], e);
                d[j] = std::min(d[j], e);
            }
        }
    for (double& x : d)
        if (std::isinf(x)) x = NAN;
    return d;
}

// The edge width in the window of half-size h about pixel (x0, y0), which
// lies with a 1-px frame inside the image. NaN without contrast.
double window_edge_width(const cv::Mat& img, int x0, int y0, int h)
{
    std::vector<double> level, grad, dir;
    for (int y = y0 - h; y <= y0 + h; ++y) {
        const uint8_t* up = img.ptr<uint8_t>(y - 1);
        const uint8_t* row = img.ptr<uint8_t>(y);
        const uint8_t* dn = img.ptr<uint8_t>(y + 1);
        for (int x = x0 - h; x <= x0 + h; ++x) {
            level.push_back(row[x]);
            // Sobel / 8: a ramp of slope 1 gives 1
            const double gx = ((up[x + 1] - up[x - 1]) + 2 * (row[x + 1] - row[x - 1]) + (dn[x + 1] - dn[x - 1])) / 8.0;
            const double gy = ((dn[x - 1] - up[x - 1]) + 2 * (dn[x] - up[x]) + (dn[x + 1] - up[x + 1])) / 8.0;
            grad.push_back(std::hypot(gx, gy));
            dir.push_back(std::atan2(gy, gx));
        }
    }
    const double contrast = quantile_nearest(level, 0.95) - quantile_nearest(level, 0.05);
    if (!(contrast >= kMinContrast)) return NAN;
    const double floor = kGradientFloor * *std::max_element(grad.begin(), grad.end());
    // Per gradient direction (4 bins of 45 deg): motion blur widens only the
    // edges across the motion, and the widest direction is the one that hurts.
    double s1[kBins] = {}, s2[kBins] = {}, total = 0;
    for (size_t i = 0; i < grad.size(); ++i) {
        const double g = grad[i];
        if (g < floor) continue;
        const int b = int(std::lround(dir[i] / (kPi / kBins))) & (kBins - 1);
        s1[b] += g;
        s2[b] += g * g;
        total += g;
    }
    double width = NAN;
    for (int b = 0; b < kBins; ++b)
        if (s1[b] >= kMinBinShare * total && s2[b] > 0) {
            const double w = contrast * s1[b] / (std::sqrt(2.0) * s2[b]);
            if (!(width >= w)) width = w;
        }
    return width;
}

}  // namespace

double chart_edge_width(const cv::Mat& grey, const std::vector<Corner>& corners)
{
    if (grey.empty()) return NAN;
    if (grey.type() != CV_8UC1) throw std::invalid_argument("chart_edge_width: need an 8-bit grey image");
    std::vector<Corner> pts;
    for (const Corner& c : corners)
        if (finite(c)) pts.push_back(c);
    const std::vector<double> nearest = nearest_distances(pts);
    std::vector<double> widths;
    for (size_t i = 0; i < pts.size(); ++i) {
        const int h = std::isnan(nearest[i])
                          ? kDefaultHalf
                          : std::min(kMaxHalf, std::max(kMinHalf, int(std::lround(kWindowFraction * nearest[i]))));
        const double x = std::round(pts[i].u), y = std::round(pts[i].v);
        // whole windows only (a cut one would see less of the edges), 1 px frame for Sobel
        if (x - h < 1 || y - h < 1 || x + h > grey.cols - 2 || y + h > grey.rows - 2) continue;
        const double w = window_edge_width(grey, int(x), int(y), h);
        if (std::isfinite(w)) widths.push_back(w);
    }
    if (widths.empty()) return NAN;
    return quantile_nearest(widths, 0.5);
}

}  // namespace axcam::capture
