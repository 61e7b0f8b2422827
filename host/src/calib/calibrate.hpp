// calibrate.hpp — chart calibration: Tezaur et al. §4.1 linear initialisation
// (linear_init.hpp), then Levenberg-Marquardt in Ceres over the intrinsics and
// every used view's pose with the reprojection cost (24) or the spatial cost
// (25). Derivation and problem layout: docs/calibration.md.
//
// To add a model kind:
//   1. a ModelKind value (calib/calibration_options.hpp) and its name in the
//      table of calibration_options.cpp: to_string, parse and the accepted
//      names (help, error texts, report.json) follow from it;
//   2. its IntrinsicLayout in layout_for() (calibrate.cpp): sensor kind, the
//      powers of f and g (core/model_math.hpp; at most kMaxIntrinsics);
//   3. the cost functors (ReprojectionCost, and pixel_ray's closed-form ray
//      for SpatialCost, in chart_costs.hpp), if IntrinsicLayout::unpack does
//      not already give its Intrinsics;
//   4. the command line: calibrate_help (cli/cmd_calibrate.cpp), the default
//      rows of --compare (compare.cpp) if it is worth comparing;
//   5. tests: tests/host/test_calibrate.cpp, test_end_to_end.cpp, test_cli.cpp;
//   6. docs/calibration.md (the table of models) and docs/axcam.md (the help).
#pragma once

#include <string>
#include <vector>

#include "axcam.h"
#include "calib/calibration_options.hpp"
#include "calib/uncertainty.hpp"
#include "core/session.hpp"

namespace axcam {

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
    // robust by default
    // Per view, per corner: true where the corner was left out of the final
    // solve as a gross error (drop_gross_errors or outlier_px); empty rows
    // (or all false) where nothing was dropped.
    std::vector<std::vector<bool>> corner_dropped;
    // The threshold they were dropped above (px; 0: no gross-error selection
    // ran) and, for the robust default, the residuals' robust sigma it was
    // derived from (0 for a fixed outlier_px).
    double dropped_above_px = 0, residual_sigma_px = 0;
};

// A start for calibrate() instead of the linear initialisation: a previous
// fit's camera (of any layout calibrate() builds: its centre, sensor and the
// powers the new layout shares are kept, the others start at 0) and one pose
// per view of the observations (used where view_used).
struct WarmStart {
    axc_params params;
    std::vector<Pose> poses;
    std::vector<bool> view_used;
};

// The warm start of a result, for the same observations.
WarmStart warm_start_of(const CalibrationResult& r);

// Throws std::invalid_argument for bad options and std::runtime_error for
// unusable observations (non-finite values, fewer than 6 corners, fewer than
// 3 usable views, all corners collinear) or a failed solve.
CalibrationResult calibrate(const Observations& obs, const CalibrationOptions& options);

}  // namespace axcam
