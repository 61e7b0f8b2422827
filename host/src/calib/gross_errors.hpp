// gross_errors.hpp — which corners are gross errors: a robust scale of the
// reprojection residuals (the Rayleigh median of their norms) and a
// threshold k sigma above which a 2-D Gaussian residual is all but
// impossible, P(|r| > k sigma) = exp(-k^2/2). Derivation and limits:
// docs/calibration.md, "Gross errors".
#pragma once

#include <cstddef>
#include <vector>

namespace axcam {

// One corner's reprojection residual (px) at its chart point (m), and its pixel.
struct ChartResidual {
    double X = 0, Y = 0;
    double du = 0, dv = 0;
    double u = 0, v = 0;
};

// The chart's grid in the image: the median over the view's corners of the
// pixel distance to the corner nearest on the chart; 0 for fewer than 2 corners.
double grid_spacing_px(const std::vector<ChartResidual>& view);

// For each corner of one view: the part of its residual its neighbours on the
// chart do not share, in units where every corner's noise counts alike. An
// affine function of the chart point is fitted to the residuals of the
// `neighbours` nearest corners (those the component-wise median of their own
// neighbours already marks as astray left out) and the corner's residual is
// compared with its value there, the difference divided by sqrt(1 + h), h the
// fit's variance factor at the corner. A model too simple for the lens errs
// smoothly across the image, and that cancels; a corner gone astray stands
// out alone. Views of fewer than 5 corners: the plain norms.
std::vector<double> isolated_residuals(const std::vector<ChartResidual>& view, size_t neighbours = 8);

struct GrossErrorRule {
    double k_sigma = 5.5;        // exp(-15.1) = 2.7e-7 per corner: 0.001 false drops in 4000 corners
    double floor_px = 0.5;       // never below: a corner this close is not a gross error
    double max_fraction = 0.05;  // more above the threshold than this: none are gross errors
    double max_sigma_of_spacing = 0.1;  // sigma above this x the grid spacing: the corners are
                                        // not the chart's (most of them wrong)
};

// Per-axis sigma of 2-D Gaussian residuals from the norms |r|: |r| is
// Rayleigh(sigma), whose median is sigma sqrt(2 ln 2). 0 for no norms.
double rayleigh_sigma(std::vector<double> norms);

struct GrossErrorThreshold {
    double sigma_px = 0;      // rayleigh_sigma of the norms
    double threshold_px = 0;  // max(k sigma, floor)
    size_t above = 0;         // norms above the threshold
    // above > max_fraction of the norms: too many to be gross errors (a model
    // too simple for the lens, or data mostly wrong): drop none of them.
    bool too_many = false;
};

GrossErrorThreshold gross_error_threshold(const std::vector<double>& norms, const GrossErrorRule& rule = {});

}  // namespace axcam
