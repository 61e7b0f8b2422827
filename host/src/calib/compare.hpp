// compare.hpp — `axcam calibrate --compare`: several model rows fitted to the
// same observations, each judged by leave-views-out cross-validation, so a
// user sees whether the viewpoint shift (or more distortion terms) predicts
// unseen views better or only fits the seen ones better.
#pragma once

#include <string>
#include <vector>

#include "calib/calibrate.hpp"
#include "core/session.hpp"

namespace axcam {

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
    int heldout_corners = 0;
    int folds_failed = 0;        // folds whose calibration threw
    std::string error;           // the full-data fit failed: why
};

// folds >= 2: views are split into `folds` groups (view j in group j % folds);
// each group is predicted by the model fitted to the others, its poses
// re-fitted to its corners (started from the full-data fit's poses).
std::vector<RowResult> compare_models(const Observations& obs, const std::vector<ModelRow>& rows, int folds = 5);

// A row for a camera calibrated elsewhere (e.g. an imported OCamCalib file):
// nothing of it was fitted to these observations, so its error with each
// view's pose re-fitted is both its fit and its held-out error.
RowResult fixed_camera_row(const Observations& obs, const axc_params& camera, const std::string& label);

}  // namespace axcam
