// calibrate.hpp — chart calibration: Tezaur et al. §4.1 linear initialisation
// (linear_init.hpp), then Levenberg-Marquardt in Ceres over the intrinsics and
// every used view's pose with the reprojection cost (24) or the spatial cost
// (25). Derivation and problem layout: docs/calibration.md.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "axcam.h"
#include "calib/uncertainty.hpp"
#include "core/session.hpp"

namespace axcam {

struct CalibrationOptions {
    std::string model = "noncentral";  // "ocam" | "central" | "noncentral"
    int dist_params = 6;               // even distortion terms f0, f2, ... (paper: 4, 6, 8);
                                       // "ocam": ignored, f = f0 + f2 t^2 + f3 t^3 + f4 t^4
    int shift_params = 2;              // g2, g4, ...; forced 0 for central/ocam
    std::string sensor = "homography"; // or "affine" ("ocam": always affine)
    std::string cost = "reprojection"; // or "spatial": the paper's (25)
    std::string loss = "none";         // "huber" | "cauchy"
    double loss_scale = 1.0;           // px (spatial cost: px-equivalent, see docs)
    double outlier_px = 0;             // > 0: after a first solve drop corners with
                                       // reprojection error > outlier_px and re-solve
    bool progress = false;             // per-iteration progress on stderr
    std::string init = "tezaur";       // linear start: Tezaur et al. 4.1 (linear_init.hpp),
                                       // "hb": Tardif et al.'s homography-based HB (hb_calibration.hpp),
                                       // "rcc": their right-cone constraint (rcc_calibration.hpp; central,
                                       // dense correspondences; the shift starts at 0)
    // Distortion centre the linear start assumes, px; NaN: the image centre.
    double centre[2] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
    bool search_centre = false;        // find it first (distortion_centre.hpp; HB's criterion)
    bool refine = true;                // false: the linear start as the result (no Levenberg-Marquardt)
};

struct CalibrationResult {
    axc_params params;                 // passes axc_model_init
    std::vector<Pose> poses;           // one per view; identity where unused
    std::vector<bool> view_used;
    std::vector<double> view_rms_px;   // RMS reprojection error per view; 0 where unused
    double rms_px = 0;                 // sqrt(mean over corners of |pixel error|^2)
    int iterations = 0;                // Levenberg-Marquardt iterations, all solves
    double seconds = 0;                // wall time of calibrate()
    IntrinsicLayout layout;                    // what parameter_values are
    std::vector<std::string> parameter_names;  // free intrinsics, IntrinsicLayout::names()
    std::vector<double> parameter_values, parameter_stddev;  // stddev: NaN if unknown
    // n x n row-major covariance of the free intrinsics (the poses marginalised
    // out), in the units of parameter_values; empty if it could not be computed.
    std::vector<double> parameter_covariance;
    // That covariance propagated to pixels at 0.3 m, 1 m and infinity over the
    // data's part of the image (uncertainty.hpp); empty without a covariance.
    std::vector<DepthUncertainty> projection_uncertainty;
    std::vector<std::string> warnings;
    double linear_centre[2] = {0, 0};  // the distortion centre the linear start used, px
    double centre_search_seconds = 0;  // search_centre: time of the search
};

// Throws std::invalid_argument for bad options and std::runtime_error for
// unusable observations (non-finite values, fewer than 6 corners, fewer than
// 3 usable views, all corners collinear) or a failed solve.
CalibrationResult calibrate(const Observations& obs, const CalibrationOptions& options);

}  // namespace axcam
