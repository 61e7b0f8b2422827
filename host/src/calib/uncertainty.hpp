// uncertainty.hpp — projection uncertainty of a calibration: the covariance of
// the intrinsics (chart poses marginalised out) propagated to pixels, as
// mrcal does, in the model's own camera frame.
//
// sigma(P) = sqrt(trace(J C J^T)), J = d pixel / d intrinsics at the point P
// (exact, by automatic differentiation through the projection), C the
// intrinsics' covariance: the RMS pixel error that the noise of the chart
// corners alone leaves in the projection of P. It is the error of projecting
// points given in this camera's frame (a rig, a known scene); it includes the
// weakly determined parts of that frame (the axial position of the entrance
// pupil, the tilt of the axis), which a pose re-fitted with the model would
// absorb. Model error (a lens the polynomials cannot follow) is not in it.
#pragma once

#include <string>
#include <vector>

#include "core/model_math.hpp"

namespace axcam {

// d pixel / d intrinsics at P (camera frame, m; with direction = true the
// direction P): J, 2 x x.size() row-major. False if P does not project or
// there are more than kMaxIntrinsics parameters.
bool projection_jacobian(const IntrinsicLayout& layout, const std::vector<double>& x, double rho_valid,
                         const double P[3], bool direction, std::vector<double>& J);

// sigma for a point P (camera frame, m) or, with direction = true, for the
// direction P; NaN if it does not project or C is not n x n (n = x.size()).
double projection_sigma(const IntrinsicLayout& layout, const std::vector<double>& x, double rho_valid,
                        const std::vector<double>& covariance, const double P[3], bool direction = false);

struct DepthUncertainty {
    std::string depth;  // "0.3", "1", "inf"
    double rms_px = 0, max_px = 0;
    int points = 0;
};

// sigma over a grid of pixels (every step_px) whose ideal-plane radius is at
// most rho_data (where the calibration has corners), each pushed out along its
// ray to 0.3 m, 1 m and infinity. Empty if the covariance is missing.
std::vector<DepthUncertainty> projection_uncertainty(const IntrinsicLayout& layout, const std::vector<double>& x,
                                                     double rho_valid, const std::vector<double>& covariance,
                                                     int width, int height, double rho_data, int step_px = 48);

// "0.3 m 0.248 / 0.302, 1 m 0.135 / 0.146, infinity 0.120 / 0.138 px (rms / max)";
// empty for an empty list.
std::string format_uncertainty(const std::vector<DepthUncertainty>& u);

}  // namespace axcam
