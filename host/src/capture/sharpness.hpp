// sharpness.hpp — is a captured chart frame sharp enough to calibrate from?
// The measure is the width of the chart's black/white edges in pixels, which
// motion blur and defocus both widen: an ideal step is 1.4-1.9 px wide (the
// pixel grid itself), a Gaussian blur of sigma s makes it about 2.5 s wide
// (widths add roughly in quadrature).
//
// Method: in a window around each corner (half-size 0.5 x the distance to
// the nearest other corner, 4..20 px) the contrast C = p95 - p5 of the grey
// levels and the Sobel gradient magnitude g (scaled so a ramp of slope 1
// gives 1) over the pixels with g >= 10 % of the window's largest, summed per
// gradient direction (4 bins of 45 deg); the edge width is the largest of
// C * sum(g) / (sqrt 2 * sum(g^2)) over the directions that hold >= 25 % of
// the gradient. For an edge of Gaussian profile (sigma s) this is
// s * sqrt(2 pi) = C / peak gradient, the usual "edge width", but it uses
// every edge pixel instead of the single steepest one, so noise hardly moves
// it and it does not depend on how many edges the window holds; per
// direction, because motion blur widens only the edges across the motion.
// The frame's value is the median over the corners.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "core/session.hpp"

namespace axcam::capture {

// Frames whose chart edges are wider than this are rejected as blurred.
// Measured on rendered fisheye185 ChArUco views (render_chart.hpp: optical
// blur 0.6 px, noise 2 grey levels; at half resolution in
// tests/host/test_coverage.cpp, at full resolution once when choosing this):
// sharp 2.2-2.4 px; with a further Gaussian blur of sigma 1 / 1.5 / 2 / 3 px
// 3.0-3.4 / 3.9-4.3 / 4.3-5.2 / 5.4-7.2 px; horizontal motion smears of
// 4 / 6 / 8 px 3.3-3.6 / 4.3-4.9 / 4.5-6.3 px. 3.8 px lies between sigma 1
// (a slight defocus) and sigma 2, about 0.45 px from either, so it rejects a
// defocus of sigma 1.5-2 px or more and a motion smear of about 6 px or more.
constexpr double kMaxEdgeWidthPx = 3.8;

// The median edge width around the corners, px; NaN if it cannot be measured
// (empty image, no corners, every corner's window off the image or without
// contrast). `grey`: 8-bit single channel (std::invalid_argument otherwise).
double chart_edge_width(const cv::Mat& grey, const std::vector<Corner>& corners);

}  // namespace axcam::capture
