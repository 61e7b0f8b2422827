// eval.hpp — a calibration against ground truth: the columns of Tezaur et
// al.'s Table 1 and point-prediction errors on the held-out test set.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "axcam.h"
#include "core/session.hpp"

namespace axcam {

// Over count samples; with none, mean, max and p90 are NaN ("n/a"), never 0.
struct ErrorStats {
    double mean = NAN, max = NAN, p90 = NAN;
    int count = 0, failed = 0;  // failed: samples that could not be measured (a point the
                                // model cannot project, a view without a pose)
    int given() const { return count + failed; }
    bool partial() const { return failed > 0; }
};

struct DepthStats {
    std::string depth;  // "0.3", "0.5", "1", "3", "inf"
    ErrorStats error_px;
};

struct Evaluation {
    // The fitted model's valid radius (px) and the incidence angle there (deg).
    double rho_valid_px = 0, field_deg = 0;
    ErrorStats reprojection_px;     // observed corners vs fitted model at fitted poses
    double principal_point_px = 0;  // |fitted centre - true principal point|
    ErrorStats distortion_curve_px; // |fitted - true image radius| over incidence angles
    // The curve is compared from the axis to curve_to_deg: the smaller of the
    // two fields of view (truth_field_deg, the true lens's).
    double curve_to_deg = 0, truth_field_deg = 0;
    ErrorStats rotation_deg;        // chart poses (when fitted poses are given); failed:
    ErrorStats translation_mm;      // the truth's views without a fitted pose
    ErrorStats true_pose_px;        // true chart corners at true poses, fitted model
    std::vector<DepthStats> prediction;  // held-out points per depth class
    ErrorStats directions_85deg_px;      // held-out directions up to 85 deg incidence
    // Held-out views (truth.heldout_views), each view's pose re-fitted to its
    // noisy corners with the model, then its exact pixels predicted: with the
    // fitted model and, as the reference, with the true lens.
    ErrorStats heldout_refit_px, heldout_refit_truth_px;
    int heldout_posed = 0, heldout_truth_posed = 0;  // views whose pose re-fit succeeded
};

ErrorStats error_stats(std::vector<double> values, int failed = 0);

// The statistics over the fitted model's projections of the truth's points:
// reprojection (with fitted poses), true corners, held-out directions, points
// and views. A run whose every one of them is empty measured nothing.
std::vector<const ErrorStats*> projection_stats(const Evaluation& e, bool with_poses);
bool measured_nothing(const Evaluation& e, bool with_poses);

// fitted_poses may be empty (pose columns are then left at zero counts);
// observations are the calibration's, for the true-pose prediction error.
// fitted_used (optional, same length as fitted_poses): views without a
// fitted pose (not used by the calibration) are left out of the pose columns.
Evaluation evaluate(const axc_params& fitted, const Truth& truth, const Observations& observations,
                    const std::vector<Pose>& fitted_poses, const std::vector<bool>* fitted_used = nullptr);

}  // namespace axcam
