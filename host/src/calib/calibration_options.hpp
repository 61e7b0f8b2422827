// calibration_options.hpp — what calibrate() can be asked: the model, sensor,
// cost, loss and linear start as enums, their names (the one place that spells
// them: the command line reads them, report.json writes them), and the
// options themselves.
#pragma once

#include <limits>
#include <string>

namespace axcam {

struct WarmStart;  // calibrate.hpp

// Tezaur et al.'s non-central model (even f and viewpoint shift g), its central
// case (g = 0), or Scaramuzza's OCamCalib polynomial f0 + f2 t^2 + f3 t^3 + f4 t^4.
enum class ModelKind { ocam, central, noncentral };
// The sensor map from the ideal plane to pixels: Tezaur's eq. 5, or its affine part.
enum class SensorKind { homography, affine };
// Reprojection error (24) or the spatial error on the chart plane (25).
enum class CostKind { reprojection, spatial };
// Robust loss on each corner's residual (Ceres's HuberLoss, CauchyLoss).
enum class LossKind { none, huber, cauchy };
// The linear start: Tezaur et al. 4.1 (linear_init.hpp), Tardif et al.'s
// homography-based HB (hb_calibration.hpp) or their right-cone constraint
// RCC (rcc_calibration.hpp; central, dense correspondences).
enum class InitMethod { tezaur, hb, rcc };

// The name of a value ("noncentral", "homography", ...); "unknown" for a value
// outside its enum.
const char* to_string(ModelKind k);
const char* to_string(SensorKind k);
const char* to_string(CostKind k);
const char* to_string(LossKind k);
const char* to_string(InitMethod k);

// The value of a name; false (and *k untouched) for a name that is none of them.
bool parse(const std::string& name, ModelKind* k);
bool parse(const std::string& name, SensorKind* k);
bool parse(const std::string& name, CostKind* k);
bool parse(const std::string& name, LossKind* k);
bool parse(const std::string& name, InitMethod* k);

// The accepted names for help and error texts: "ocam, central or noncentral".
// Defined for the five enums above.
template <typename Kind>
std::string accepted_names();

struct CalibrationOptions {
    ModelKind model = ModelKind::noncentral;
    int dist_params = 6;               // even distortion terms f0, f2, ... (paper: 4, 6, 8);
                                       // ocam: ignored, f = f0 + f2 t^2 + f3 t^3 + f4 t^4
    int shift_params = 2;              // g2, g4, ...; forced 0 for central/ocam
    SensorKind sensor = SensorKind::homography;  // ocam: always affine
    CostKind cost = CostKind::reprojection;
    LossKind loss = LossKind::none;
    double loss_scale = 1.0;           // px (spatial cost: px-equivalent, see docs)
    double outlier_px = 0;             // > 0: after a first solve drop corners with
                                       // reprojection error > outlier_px and re-solve
    bool progress = false;             // per-iteration progress on stderr
    InitMethod init = InitMethod::tezaur;  // rcc: the shift starts at 0
    // Distortion centre the linear start assumes, px; NaN: the image centre.
    double centre[2] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
    bool search_centre = false;        // find it first (distortion_centre.hpp; HB's criterion)
    bool refine = true;                // false: the linear start as the result (no Levenberg-Marquardt)
    // spatial first stage: with the reprojection cost, solve the weighted
    // spatial cost (25) first (cheap iterations from the linear start), then
    // polish with (24); docs/calibration.md, section 2.
    bool spatial_first_stage = false;
    // model selection
    const WarmStart* warm_start = nullptr;  // non-null: start there instead of the linear start
    bool uncertainty = true;           // false: no covariance, no projection uncertainty (folds)
    int threads = 0;                   // Ceres's threads; 0: all cores
    bool gauss_newton_start = false;   // first step with a large trust region (warm starts: always)
    // robust by default
    // Drop gross corner errors found by a robust scale estimate of the
    // residuals, iterated (docs/calibration.md, "Gross errors"); ignored when
    // outlier_px > 0 (the fixed threshold wins).
    bool drop_gross_errors = true;
};

// Throws std::invalid_argument("calibrate: ...") for options calibrate()
// cannot use: a value outside its enum, a non-positive loss scale, a
// negative outlier_px, a centre with one coordinate.
void check_options(const CalibrationOptions& o);

}  // namespace axcam
