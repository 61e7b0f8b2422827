// gross_errors.hpp — which corners are gross errors: a robust scale of the
// reprojection residuals (the Rayleigh median of their norms) and a
// threshold k sigma above which a 2-D Gaussian residual is all but
// impossible, P(|r| > k sigma) = exp(-k^2/2). Derivation and limits:
// docs/calibration.md, "Gross errors".
#pragma once

#include <cstddef>
#include <vector>

namespace axcam {

struct GrossErrorRule {
    double k_sigma = 5.0;        // exp(-12.5) = 3.7e-6 per corner: 0.01 false drops in 3000 corners
    double floor_px = 0.5;       // never below: a corner this close is not a gross error
    double max_fraction = 0.05;  // more above the threshold than this: none are gross errors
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
