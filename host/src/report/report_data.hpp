// report_data.hpp — the numbers of the calibration report (report.hpp),
// computed without writing anything: the poses, every corner's residual and
// place in the image, per-view RMS and outliers, the coverage of the image
// circle, the parameters' uncertainty and the flags. The figures
// (report_figures.hpp) and the files (report_files.hpp) only present them.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/model_math.hpp"
#include "report/report.hpp"

namespace axcam {

constexpr double kDegPerRad = 180.0 / M_PI;

// Incidence angle at ideal-plane radius rho: atan2(rho, f(rho)), radians.
inline double incidence(const Intrinsics<double>& m, double rho) { return std::atan2(rho, distortion(m, rho)); }

// A posed corner: detected pixel (u, v) and projected - detected (du, dv).
struct CornerResidual {
    int view = 0, index = 0;
    double u = 0, v = 0, du = 0, dv = 0, err = 0;
};

// Where a corner's observed pixel lies on the ideal plane; NaN if it does not
// back-project. theta_deg: its incidence angle (beyond the valid radius, that
// of the chart point, if the view is posed).
struct CornerPlace {
    double rho = NAN, azimuth = NAN, theta_deg = NAN;
};

struct ViewResiduals {
    bool posed = false;
    Pose pose;
    int count = 0;  // residuals; 0: no pose or nothing projectable
    double rms = 0, max = 0;
    bool outlier = false;
};

// A ring of incidence angle, [from_deg, to_deg], with the grid cells of the
// valid image circle inside it and those some chart covers.
struct CoverageRing {
    double from_deg = 0, to_deg = 0;
    long cells = 0, covered = 0;
    int corners = 0;
};

struct Coverage {
    double rho_inscribed = 0;   // largest ideal-plane circle about the axis the image holds
    double rho_reference = 0;   // max(valid, inscribed)
    double rho_periphery = 0;   // periphery_radius x reference
    double periphery_fraction = 0;
    // Azimuth sectors of the outer ring [rho_periphery, rho_reference]:
    std::vector<int> sector_corners;
    std::vector<double> sector_inside;  // fraction of the sector inside the image
    int sectors_counted = 0, sectors_empty = 0;
    // A coarse grid over the image: inside some view's hull of corners, and
    // outside the valid image circle.
    cv::Mat covered, outside;
    std::vector<CoverageRing> rings;  // 15 degrees wide
};

// The residual magnitudes binned as residual_histogram.png and report.json show them.
struct ResidualHistogram {
    double xmax = 1, bin = 0;
    std::vector<double> centres, counts;
    int beyond = 0;  // residuals >= xmax
};

struct ParameterRow {
    std::string name;
    double value = NAN, stddev = NAN, relative_stddev = NAN, share = 0;
    bool meaningful = false, uncertain = false;
};

struct Flag {
    std::string id, message;  // ids: docs/report.md
    double value = 0, threshold = 0;
};

struct ReportData {
    // The input (not owned; it must outlive the data).
    const axc_params* camera = nullptr;
    const Observations* observations = nullptr;
    const CalibrationResult* result = nullptr;
    ReportThresholds thresholds;

    // The model.
    Intrinsics<double> model;
    bool central = true;
    std::string sensor;  // "homography", "affine" or "identity"
    std::vector<int> distortion_powers, shift_powers;
    double rho_valid = 0, theta_valid = 0;  // valid radius (px) and its incidence angle (rad)
    int width = 0, height = 0;              // image size, px

    // Poses and residuals.
    bool refit = false;  // poses re-fitted for the camera (none given)
    std::vector<ViewResiduals> views;
    std::vector<CornerResidual> residuals;
    std::vector<double> errors;      // residuals[k].err
    std::vector<CornerPlace> places;  // every corner of every view, in order
    int total_corners = 0, unprojected = 0;
    double rms = 0;
    double sigma = 0;  // robust per-axis sigma
    int beyond_sigma = 0;
    double rho_data = 0;  // outermost corner's ideal-plane radius
    ResidualHistogram histogram;

    // Per-view outliers.
    double median_view_rms = 0, max_view_rms = 0, view_limit = 0;
    std::vector<std::string> outlier_names;

    Coverage coverage;
    std::vector<ParameterRow> parameters;  // with a result only
    std::vector<Flag> flags;
};

// Throws std::invalid_argument for missing inputs, a pose count that does not
// match the views, a result of other observations or a camera with table
// radial functions, and std::runtime_error if the camera is invalid.
ReportData report_data(const ReportInput& input);

// Why the data give no residual at all, "" if they give some: no corner, no
// view that could be posed (re-fitted poses: how many corners lie inside the
// valid radius), or a camera that projects none of the posed views' corners.
// Every statistic of such a report would be over nothing.
std::string nothing_measured(const ReportData& d);

}  // namespace axcam
