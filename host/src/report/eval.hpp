// eval.hpp — a calibration against ground truth: the columns of Tezaur et
// al.'s Table 1 and point-prediction errors on the held-out test set.
#pragma once

#include <string>
#include <vector>

#include "axcam.h"
#include "core/session.hpp"

namespace axcam {

struct ErrorStats {
    double mean = 0, max = 0, p90 = 0;
    int count = 0, failed = 0;  // failed: points the model could not project
};

struct DepthStats {
    std::string depth;  // "0.3", "0.5", "1", "3", "inf"
    ErrorStats error_px;
};

struct Evaluation {
    ErrorStats reprojection_px;     // observed corners vs fitted model at fitted poses
    double principal_point_px = 0;  // |fitted centre - true principal point|
    ErrorStats distortion_curve_px; // |fitted - true image radius| over incidence angles
    ErrorStats rotation_deg;        // chart poses (when fitted poses are given)
    ErrorStats translation_mm;
    ErrorStats true_pose_px;        // true chart corners at true poses, fitted model
    std::vector<DepthStats> prediction;  // held-out points per depth class
    ErrorStats directions_85deg_px;      // held-out directions up to 85 deg incidence
    // Held-out views (truth.heldout_views), each view's pose re-fitted to its
    // noisy corners with the model, then its exact pixels predicted: with the
    // fitted model and, as the reference, with the true lens.
    ErrorStats heldout_refit_px, heldout_refit_truth_px;
};

ErrorStats error_stats(std::vector<double> values, int failed = 0);

// fitted_poses may be empty (pose columns are then left at zero counts);
// observations are the calibration's, for the true-pose prediction error.
// fitted_used (optional, same length as fitted_poses): views without a
// fitted pose (not used by the calibration) are left out of the pose columns.
Evaluation evaluate(const axc_params& fitted, const Truth& truth, const Observations& observations,
                    const std::vector<Pose>& fitted_poses, const std::vector<bool>* fitted_used = nullptr);

}  // namespace axcam
