// capture_advice.hpp — what to capture next, from a calibration's covariance
// (docs/report.md, "Capture advice").
//
// The intrinsics' covariance C (poses marginalised) says how well the corners
// seen so far fix the model. A hypothetical next view (the chart placed so
// that it appears in a region of the image, at a distance, with a tilt) would
// add the information
//     I_view = (A - B D^-1 B^T) / sigma^2,
//     A = sum Jk^T Jk, B = sum Jk^T Jp, D = sum Jp^T Jp
// over its corners, Jk (2 x n) and Jp (2 x 6) the derivatives of the
// projection by the intrinsics and by the view's own pose (its pose is
// unknown, so it is marginalised: the Schur complement), sigma^2 the corners'
// noise variance the fit measured. The covariance after it is
// (C^-1 + I_view)^-1. Its score: the mean projection variance trace(J C J^T)
// over evaluation points across the image field, each pushed along its ray to
// 0.3 m, 1 m and infinity (the depths calibrate() reports), the three depths
// weighted alike: one number that rewards the viewpoint shift (near) as much
// as the directions (infinity). Suggestions are chosen greedily: the second
// is the best view given the first, and so on.
#pragma once

#include <string>
#include <vector>

#include "calib/calibrate.hpp"
#include "calib/uncertainty.hpp"
#include "core/model_math.hpp"
#include "core/session.hpp"

namespace axcam {

struct AdviceOptions {
    int cells_x = 8;                  // regions across the image; down: in proportion
    std::vector<double> distances{0.5, 1.0, 2.0};  // x the board's diagonal: close, mid, far
    double tilt_deg = 45;             // the tilted placements
    int suggestions = 3;
    double near_ratio = 2.0;          // flag: 0.3 m uncertainty > this x that at infinity
    int board_samples = 6;            // chart points along the board's longer side
    int eval_step_px = 0;             // evaluation grid; 0: the image's longer side / 24
};

// What the advice needs of a calibration; advice_input() fills it from a result.
struct AdviceInput {
    IntrinsicLayout layout;
    std::vector<double> x;            // the free intrinsics
    std::vector<double> covariance;   // n x n, row-major
    double noise_variance = 0;        // per pixel coordinate, px^2
    double board_min[2] = {0, 0}, board_max[2] = {0, 0};  // chart extent, m
    int board_corners = 0;            // corners of a whole board
    int width = 0, height = 0;
    double rho_data = 0;              // outermost corner's ideal-plane radius, px
};

// The input from a calibration of these observations. The noise variance is
// the one that scaled the covariance: rms^2 N / (2N - n - 6V) (N corners of
// the V used views). Throws std::invalid_argument without a covariance.
AdviceInput advice_input(const CalibrationResult& r, const Observations& obs);

// Closeness of a hypothetical view: close, mid-range, far (AdviceOptions::distances).
enum class AdviceDistance { close, mid, far };
// Its chart orientation: facing the camera, turned towards the image centre,
// away from it, or sideways (about the line to the centre).
enum class AdviceTilt { facing, towards_centre, away_from_centre, sideways };

struct ViewSuggestion {
    int cell_x = 0, cell_y = 0;       // the region
    double u = 0, v = 0;              // where the board's centre appears, px
    double incidence_deg = 0, azimuth_deg = 0;  // azimuth from +u towards +v (down)
    double field_deg = 90;            // the image field's edge (its words are relative to it)
    AdviceDistance distance = AdviceDistance::mid;
    double distance_m = 0;
    AdviceTilt tilt = AdviceTilt::facing;
    Pose pose;                        // the chart (observations' chart coordinates) -> camera
    double before_px = 0, after_px = 0;  // RMS projection sigma over the field, all depths
    std::string text;
};

struct AdviceCell {
    int x = 0, y = 0;
    bool in_field = false;            // the cell's centre is inside the image field
    double reduction = 0;             // best single view here: 1 - after / before (RMS)
    double after_px = 0;
};

struct CaptureAdvice {
    double noise_sigma_px = 0;
    double rho_field = 0;             // ideal-plane radius of the image field, px
    std::vector<DepthUncertainty> current;  // over the field, per depth
    double current_px = 0;            // RMS over every point of the three depths
    bool near_flag = false;           // current 0.3 m RMS > near_ratio x infinity's
    double near_ratio = 0;            // that ratio
    int cells_x = 0, cells_y = 0;
    std::vector<AdviceCell> cells;    // row-major
    std::vector<ViewSuggestion> suggestions;  // greedy: each given the ones before
    std::vector<std::string> lines;   // the advice in words
    int candidates = 0;               // hypothetical views scored
    double seconds = 0;
};

// Throws std::invalid_argument for an input that cannot be scored (no
// covariance, no board, no image).
CaptureAdvice capture_advice(const AdviceInput& in, const AdviceOptions& options = {});

// The RMS projection sigma (as CaptureAdvice::current_px) after adding the
// chart at this pose (chart -> camera); NaN if too little of it is seen.
double predicted_uncertainty(const AdviceInput& in, const Pose& pose, const AdviceOptions& options = {});

// "a close view (~0.32 m) with the board near the image's upper-left edge,
// ~80 deg off axis, facing the camera" (the place relative to the field's angle)
std::string describe(const ViewSuggestion& s);

}  // namespace axcam
