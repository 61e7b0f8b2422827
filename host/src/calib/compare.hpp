// compare.hpp — leave-views-out cross-validation of a model on a set of
// observations, and `axcam calibrate --compare`: several model rows fitted to
// the same observations and judged by it, so a user sees whether the
// viewpoint shift (or more distortion terms) predicts unseen views better or
// only fits the seen ones better. The model search (model_selection.hpp)
// scores its candidates with the same kernel.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "calib/calibrate.hpp"
#include "core/session.hpp"

namespace axcam {

// The held-out squared errors of one model, per view of the observations:
// the views are the independent units (a view's corners share its pose).
struct HeldOut {
    std::vector<double> sum_sq;   // per view: sum of squared pixel errors of its corners
    std::vector<int> count;       // per view: corners counted (0: not measured)
    int folds_run = 0, folds_failed = 0;

    explicit HeldOut(size_t views = 0) : sum_sq(views, 0.0), count(views, 0) {}
    int corners() const;
    int views() const;            // views measured
    // sqrt(sum of squares / corners) over the measured views (of `only`, if
    // given); NaN without any
    double rms_px(const std::vector<char>* only = nullptr) const;
    // Its standard error over views: the ratio estimator's (views as the
    // sample), through d sqrt(x) = dx / (2 sqrt(x)); NaN below 2 views.
    double se_px() const;
    // This RMS minus other's over the views both measured, and the standard
    // error of that difference over those views (paired: the corner noise
    // both models share cancels). NaN below 2 common views.
    double difference_px(const HeldOut& other, double* se_px) const;
};

// Views in `folds` groups (view j in group j % folds). run_fold(k): group k
// predicted by the model fitted to the other views (no uncertainty; started
// from `full`'s intrinsics and poses, then from the linear start if that
// throws), each of its views' pose re-fitted to its corners from full's pose.
// Writes only group k's views of h; false if both fits threw.
bool run_fold(const Observations& obs, const CalibrationOptions& options, const CalibrationResult& full,
              int folds, int k, HeldOut& h);

// task(0) .. task(n - 1) on all cores (tasks must not throw).
void parallel_for(size_t n, const std::function<void(size_t)>& task);

struct ModelRow {
    std::string label;           // e.g. "noncentral 6+2"
    CalibrationOptions options;
};

// The default rows: Scaramuzza's model, central 6, non-central 4+2 and 6+2.
std::vector<ModelRow> default_model_rows(SensorKind sensor = SensorKind::homography);

struct RowResult {
    std::string label;
    int parameters = 0;          // free intrinsics
    double fit_rms_px = 0;       // all views, own fit
    double heldout_rms_px = 0;   // corners of views left out, poses re-fitted
    double heldout_se_px = 0;    // its standard error over the held-out views
    int heldout_corners = 0;
    int folds_failed = 0;        // folds whose calibration threw
    std::string error;           // the full-data fit failed: why
};

// folds >= 2: each row fitted to all views, then cross-validated (run_fold),
// the folds on all cores.
std::vector<RowResult> compare_models(const Observations& obs, const std::vector<ModelRow>& rows, int folds = 5);

// A row for a camera calibrated elsewhere (e.g. an imported OCamCalib file):
// nothing of it was fitted to these observations, so its error with each
// view's pose re-fitted is both its fit and its held-out error.
RowResult fixed_camera_row(const Observations& obs, const axc_params& camera, const std::string& label);

// The checks of compare_models: folds >= 2 (std::invalid_argument), at
// least folds + 2 views (std::runtime_error, named by `what`).
void check_folds(const Observations& obs, int folds, const char* what);

}  // namespace axcam
