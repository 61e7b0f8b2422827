// corner_refine.hpp — sub-pixel position of one checkerboard (or ChArUco)
// corner by fitting a model of the blurred corner to the pixels around it:
//
//   I(p) = a + g . (p - w) + b * erf(d1 / (sqrt2 s)) * erf(d2 / (sqrt2 s)),
//   d_k  = n_k . (p - c),   n_k = (cos th_k, sin th_k),
//
// two edge lines through the corner c with independent angles (perspective
// and distortion make them non-orthogonal), blur s (Gaussian optics plus the
// pixel's area), levels a +- b and a linear shading g (vignetting, light
// falloff). Weighted least squares (Gaussian window about the estimate) by
// Levenberg-Marquardt; the window is re-centred on the estimate and the fit
// repeated until it stays. The corner's quality: its position's standard
// deviation from the fit's covariance and residual. Pixels have (0, 0) at the
// centre of the top-left pixel. Method and measured accuracy:
// docs/detection.md, "Sub-pixel refinement".
#pragma once

#include <string>

#include <opencv2/core.hpp>

namespace axcam {

struct CornerRefineOptions {
    // Half window, px: pixels within it (and, with the steps below, within
    // 0.4 squares along each grid axis) take part. The caller keeps it below
    // about 0.4 of the local square so the window never reaches a neighbour.
    int half_window = 5;
    // The local grid steps, px: from this corner to its neighbours along the
    // board's two axes (grid differences). Both zero: unknown (the edge
    // directions then come from the image alone).
    cv::Point2d step_i{0, 0}, step_j{0, 0};
    // ChArUco: the white margin between a square's edge and its marker, in
    // squares ((square - marker) / 2 / square). Pixels of the white squares
    // farther than that from both edges may be a marker's and are left out.
    // 0: a plain checkerboard. Needs the steps.
    double marker_clearance = 0;
    double min_contrast = 10;  // |white - black| below this (grey levels): rejected
};

struct CornerFit {
    cv::Point2d p{0, 0};   // the refined corner, px
    double sigma_px = 0;   // its estimated standard deviation per axis, px
    double blur_px = 0;    // fitted s
    double contrast = 0;   // fitted |2 b|, grey levels
    double rms = 0;        // weighted RMS residual, grey levels
    double edge_angle_deg = 0;  // angle between the two edge lines, 0..90
    int pixels = 0;        // pixels in the fit
    int iterations = 0;    // Levenberg-Marquardt iterations, all windows
    std::string reason;    // why rejected; empty when accepted
};

// Refines `initial` (a corner within about a pixel) in an 8-bit grey image.
// False, with fit.reason set, for an unusable input (empty or not 8-bit
// image, non-finite position, window below 2 px or not inside the image) or
// a rejected fit (no convergence, walked more than half the window, contrast
// below min_contrast, residual above 10 % of the contrast, edges nearly
// parallel, blur as wide as the window).
bool refine_corner(const cv::Mat& grey, cv::Point2d initial, const CornerRefineOptions& options, CornerFit& fit);

}  // namespace axcam
