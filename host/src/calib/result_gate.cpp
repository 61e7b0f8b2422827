// result_gate.cpp — the four tests of a finished calibration (result_gate.hpp).
#include "calib/result_gate.hpp"

#include <algorithm>
#include <cmath>

#include "core/errors.hpp"
#include "core/format.hpp"
#include "core/model_math.hpp"

namespace axcam {

namespace {

// A length or ratio for a message: one decimal from 10 up, else 2 or 3 significant digits.
std::string num(double v)
{
    const double a = std::fabs(v);
    return fmt(a >= 10 ? "%.1f" : a >= 0.1 ? "%.2f" : "%.3f", v);
}

// Test 1: the RMS against the corners' noise level.
void judge_rms(double rms_px, const GateLimits& limits, GateVerdict& v)
{
    if (!v.noise.estimated()) {
        v.notes.push_back("RMS not judged against the corners' noise level, which could not be estimated: " +
                          v.noise.why_not);
        return;
    }
    const double ratio = rms_px / v.noise.sigma_px;
    if (!(rms_px > limits.rms_floor_px && ratio > limits.rms_ratio)) return;
    v.reasons.push_back("RMS " + num(rms_px) + " px is " + num(ratio) + " times the corners' noise level " +
                        num(v.noise.sigma_px) + " px (a fit that explains the corners comes near 1.4 times; " +
                        "allowed: up to " + fmt("%g", limits.rms_ratio) + " times, or " +
                        fmt("%g", limits.rms_floor_px) + " px)");
}

// Test 2: the principal point inside the image (pixel centres 0 .. W-1, edges half a pixel out).
void judge_principal_point(const axc_params& p, GateVerdict& v)
{
    const double u = p.centre[0], w = p.centre[1];
    if (u >= -0.5 && u <= p.image_width - 0.5 && w >= -0.5 && w <= p.image_height - 0.5) return;
    v.reasons.push_back("principal point (" + fmt("%.1f", u) + ", " + fmt("%.1f", w) + ") lies outside the " +
                        std::to_string(p.image_width) + "x" + std::to_string(p.image_height) + " image");
}

// The largest ideal-plane radius of the corners (0 for none).
double data_radius(const Intrinsics<double>& m, const Observations& used)
{
    double rho = 0;
    for (const View& view : used.views)
        for (const Corner& c : view.corners) {
            const double uv[2] = {c.u, c.v};
            double xy[2];
            if (pixel_to_ideal(m, uv, xy)) rho = std::max(rho, std::hypot(xy[0], xy[1]));
        }
    return rho;
}

// Tests 3 and 4: the turning point of f and the valid radius against the data.
void judge_radii(const axc_params& p, const Intrinsics<double>& m, GateVerdict& v)
{
    const double data = v.data_radius_px;
    if (!(data > 0)) return;
    const double turn = valid_radius(m, data);  // the first turning point, or `data` if none before
    if (turn < data) {
        v.reasons.push_back("the distortion function turns back at rho = " + num(turn) +
                            " px, inside the data (up to " + num(data) + " px)");
        return;
    }
    axc_model model;
    check_axc(axc_model_init(&model, &p), "result gate: the model");
    if (model.rho_valid < data)
        v.reasons.push_back("valid radius " + num(model.rho_valid) + " px is smaller than the data's extent " +
                            num(data) + " px");
}

}  // namespace

GateLimits gate_limits(const CalibrationOptions& options)
{
    GateLimits g;
    if (!options.refine) g.rms_floor_px = 5;
    return g;
}

GateVerdict judge_calibration(const axc_params& params, const Observations& used, double rms_px,
                              const GateLimits& limits)
{
    GateVerdict v;
    const Intrinsics<double> m = intrinsics_from_params(params);
    v.noise = estimate_corner_noise(used);
    v.data_radius_px = data_radius(m, used);
    judge_rms(rms_px, limits, v);
    judge_principal_point(params, v);
    judge_radii(params, m, v);
    return v;
}

Observations used_observations(const Observations& obs, const CalibrationResult& r, double outlier_px)
{
    Observations used;
    used.image_width = obs.image_width;
    used.image_height = obs.image_height;
    const Intrinsics<double> m = intrinsics_from_params(r.params);
    for (size_t j = 0; j < obs.views.size(); ++j) {
        if (j >= r.view_used.size() || !r.view_used[j]) continue;
        View view{obs.views[j].name, {}};
        const std::vector<Corner>& corners = obs.views[j].corners;
        const bool marked = j < r.corner_dropped.size() && r.corner_dropped[j].size() == corners.size();
        for (size_t i = 0; i < corners.size(); ++i) {
            const Corner& c = corners[i];
            if (marked) {
                if (!r.corner_dropped[j][i]) view.corners.push_back(c);
                continue;
            }
            double P[3], uv[2];
            r.poses[j].chart_to_camera(c.X, c.Y, P);
            const bool projects = project_point(m, P, uv);
            if (outlier_px > 0 && projects && std::hypot(uv[0] - c.u, uv[1] - c.v) > outlier_px) continue;
            view.corners.push_back(c);
        }
        used.views.push_back(std::move(view));
    }
    return used;
}

}  // namespace axcam
