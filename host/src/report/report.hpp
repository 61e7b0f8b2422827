// report.hpp — the calibration report: pictures of the residuals, the
// coverage of the image, the fitted curves and the per-view errors, a JSON
// file with the numbers behind them, a short text summary and flags for the
// usual problems of a calibration session. What each file shows and every
// threshold: docs/report.md.
//
// Where the pieces live: report_data.hpp computes every number and flag
// without writing anything; report_figures.hpp draws the six pictures (on
// plot.hpp's chart layer); report_files.hpp gives the text of report.json and
// summary.txt; write_report (report.cpp) runs them in turn.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "axcam.h"
#include "calib/calibrate.hpp"
#include "calib/model_selection.hpp"
#include "core/session.hpp"
#include "io/output_set.hpp"

namespace axcam {

// The thresholds of the flags (docs/report.md explains each).
struct ReportThresholds {
    double periphery_radius = 0.7;       // the periphery: ideal-plane radius beyond this fraction
                                         // of the reference radius
    double periphery_min_fraction = 0.10;  // flag: fewer corners than this fraction there
    int sectors = 12;                    // azimuth sectors of the outer ring
    double sector_min_inside = 0.5;      // a sector counts if this much of it lies in the image
    int sector_min_corners = 1;          // flag: a counted sector with fewer corners
    double view_outlier_ratio = 3.0;     // flag: view RMS > ratio x median view RMS ...
    double view_outlier_px = 0.5;        // ... and > this
    double corner_outlier_sigma = 5.0;   // flag: |residual| > this x the per-axis sigma
    double parameter_relative_stddev = 0.5;  // flag: stddev > this x |value| (meaningful parameters)
    double parameter_min_share = 0.05;       // a radial term is meaningful if its share of its
                                             // function at the outermost corner is this large
    double unprojected_max_fraction = 0.005; // flag: more corners than this fraction not projectable
};

struct ReportInput {
    const axc_params* camera = nullptr;            // polynomial radial functions
    const Observations* observations = nullptr;
    const CalibrationResult* result = nullptr;     // may be null: no parameter stddev, no
                                                   // calibration RMS to compare with
    // One pose per view of *observations. With a result, views it did not use
    // are left out. Empty: every view's pose is re-fitted for the fixed camera
    // (a linear start from the back-projected rays, then fit_pose).
    std::vector<Pose> poses;
    ReportThresholds thresholds;
    const ModelSelection* model_selection = nullptr;  // the model search, if calibrate ran it: its table
};

struct ReportResult {
    nlohmann::json json;             // what DIR/report.json holds
    std::string summary;             // what DIR/summary.txt holds
    std::vector<std::string> files;  // the files written, full paths
    std::vector<std::string> flags;  // flag ids (docs/report.md), e.g. "outlier_views"
};

// Writes into dir (created if missing): residuals.png, residual_histogram.png,
// coverage.png, distortion.png, viewpoint_shift.png, views.png, report.json,
// summary.txt and, with a result that has a covariance, advice.png (the
// capture advice, advice_figure.hpp); all of them or, on failure, none. Throws std::invalid_argument
// for missing inputs, a pose count that does not match the views, or a camera
// whose radial functions are tables, and std::runtime_error if the camera is
// invalid, a file cannot be written, or nothing could be measured (no
// residual: nothing_measured() in report_data.hpp says why).
ReportResult write_report(const ReportInput& input, const std::string& dir);
// The same, the files staged in outputs (on disk at outputs.commit()), so
// that they land together with a command's other outputs.
ReportResult write_report(const ReportInput& input, const std::string& dir, OutputSet& outputs);

// {"0.3": {"rms_px", "max_px", "points"}, "1": ..., "inf": ...}: the calibration's
// projection uncertainty as report.json files carry it.
nlohmann::json projection_uncertainty_json(const std::vector<DepthUncertainty>& u);

// {"count", "threshold_px", "sigma_px", "views": [{"name", "count", "corners": [i, ...]}]}:
// the corners the calibration left out as gross errors (dropped_corners.hpp).
nlohmann::json dropped_corners_json(const Observations& obs, const CalibrationResult& r);

}  // namespace axcam
