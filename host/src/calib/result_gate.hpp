// result_gate.hpp — is a finished calibration fit to be written? A fit can
// converge to garbage (a wrong distortion centre, a local minimum) and still
// look like a result; the gate says why it is not one. It fails a calibration
// whose
//   1. RMS is far above the corners' noise level, estimated from the corners
//      alone (corner_noise.hpp): above rms_ratio times it and above
//      rms_floor_px (the floor keeps model error on near noise-free data, e.g.
//      Scaramuzza's polynomial on a 185-degree lens, from failing);
//   2. principal point lies outside the image;
//   3. distortion function turns back (the incidence angle stops growing)
//      inside the data;
//   4. valid radius is smaller than the data's extent (corners the model
//      refuses), when not already explained by 3.
// The data's extent: the largest ideal-plane radius of the corners used.
// docs/calibration.md, "The result gate".
#pragma once

#include <string>
#include <vector>

#include "axcam.h"
#include "calib/calibrate.hpp"
#include "calib/corner_noise.hpp"
#include "core/session.hpp"

namespace axcam {

struct GateLimits {
    double rms_ratio = 10;     // RMS / noise level above this ...
    double rms_floor_px = 2;   // ... and RMS above this fails (test 1)
};

// The limits for a calibration made with `options`: the linear start alone
// (refine = false) minimises an algebraic error, not the pixels', and gets a
// floor of 5 px.
GateLimits gate_limits(const CalibrationOptions& options);

struct GateVerdict {
    std::vector<std::string> reasons;  // why it fails, one sentence each with the numbers; empty: it passes
    std::vector<std::string> notes;    // a test that could not be made, and why
    NoiseEstimate noise;
    double data_radius_px = 0;         // the data's extent, ideal-plane px
    bool passed() const { return reasons.empty(); }
};

// Judges the model `params` (polynomial f and g, as calibrate() writes) with
// `used`, the observations the fit used (used_observations), and the fit's RMS.
GateVerdict judge_calibration(const axc_params& params, const Observations& used, double rms_px,
                              const GateLimits& limits = GateLimits());

// The observations calibrate() used for `r`: the views it used, without the
// corners it left out as gross errors (r.corner_dropped; for a result without
// it, those with a reprojection error above outlier_px > 0 with r's model and
// poses). Corners the model cannot project stay: they are data the model does
// not reach.
Observations used_observations(const Observations& obs, const CalibrationResult& r, double outlier_px);

}  // namespace axcam
