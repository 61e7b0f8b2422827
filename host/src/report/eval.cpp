// eval.cpp — compare a fitted model with the ground truth of a synthetic
// session. Projection goes through the runtime (float), whose error against
// exact projection (< 5e-4 px) is far below the errors measured here.
#include "core/errors.hpp"
#include "report/eval.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/model_math.hpp"
#include "core/pose_fit.hpp"
#include "sim/truth_lens.hpp"

namespace axcam {

ErrorStats error_stats(std::vector<double> v, int failed)
{
    ErrorStats s;
    s.failed = failed;
    s.count = static_cast<int>(v.size());
    if (v.empty()) return s;
    std::sort(v.begin(), v.end());
    double sum = 0;
    for (double x : v) sum += x;
    s.mean = sum / v.size();
    s.max = v.back();
    s.p90 = v[std::min(v.size() - 1, static_cast<size_t>(0.9 * v.size()))];
    return s;
}

namespace {

axc_model load_model(const axc_params& p)
{
    axc_model m;
    check_axc(axc_model_init(&m, &p), "fitted model");
    return m;
}

// The fitted model's largest incidence angle (at its valid radius), radians.
double field_of_view(const axc_model& m)
{
    float sin_max, cos_max;
    axc_field_of_view(&m, &sin_max, &cos_max);
    return std::atan2(sin_max, cos_max);
}

// Fitted minus true image radius along the incidence angle, from the axis to
// theta_max (azimuth 0; both are radially symmetric up to the sensor
// transform, whose effect shows in the principal point).
ErrorStats curve_error(const axc_model& m, const TruthLens& lens, double theta_max)
{
    std::vector<double> err;
    int failed = 0;
    for (int i = 0; i <= 400; ++i) {
        const double theta = theta_max * i / 400.0;
        for (int k = 0; k < 8; ++k) {  // a few azimuths: the sensor transform is not symmetric
            const double phi = k * M_PI / 4;
            const double d[3] = {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                                 std::cos(theta)};
            double uv_true[2];
            float df[3] = {float(d[0]), float(d[1]), float(d[2])}, uv[2];
            if (!truth_project(lens, d, true, uv_true) || axc_project_direction(&m, df, uv, nullptr)) {
                ++failed;
                continue;
            }
            err.push_back(std::hypot(uv[0] - uv_true[0], uv[1] - uv_true[1]));
        }
    }
    return error_stats(err, failed);
}

double rotation_angle_deg(const Pose& a, const Pose& b)
{
    // angle of R_a^T R_b from its trace
    double tr = 0;
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) tr += a.R[3 * k + i] * b.R[3 * k + i];
    return std::acos(std::max(-1.0, std::min(1.0, (tr - 1) / 2))) * 180 / M_PI;
}

// Per held-out view: pose fitted to the noisy corners (from the true pose),
// then the distance of each predicted corner from its exact pixel. posed:
// the views whose pose could be fitted.
ErrorStats heldout_error(const Projector& project, const Truth& truth, int& posed)
{
    std::vector<double> err;
    int failed = 0;
    posed = 0;
    for (const HeldOutView& h : truth.heldout_views) {
        Pose pose;
        if (!fit_pose(h.observed, project, h.pose, pose)) {
            failed += int(h.exact.size());
            continue;
        }
        ++posed;
        for (const Corner& c : h.exact) {
            double P[3], uv[2];
            pose.chart_to_camera(c.X, c.Y, P);
            if (!project(P, uv)) ++failed;
            else err.push_back(std::hypot(uv[0] - c.u, uv[1] - c.v));
        }
    }
    return error_stats(err, failed);
}

// The fitted poses against the true ones, the reprojection error at the
// fitted poses, and the fitted model's error at the true poses.
void pose_errors(const axc_model& m, const Truth& truth, const Observations& observations,
                 const std::vector<Pose>& fitted_poses, const std::vector<bool>* fitted_used, Evaluation& e)
{
    std::vector<double> rot, trans, pose_px, reproj;
    int pose_failed = 0, reproj_failed = 0, unposed = 0;
    for (size_t j = 0; j < truth.poses.size() && j < observations.views.size(); ++j) {
        const bool has_pose = j < fitted_poses.size() && (!fitted_used || (j < fitted_used->size() && (*fitted_used)[j]));
        if (has_pose) {
            rot.push_back(rotation_angle_deg(fitted_poses[j], truth.poses[j]));
            double dt = 0;
            for (int i = 0; i < 3; ++i) dt += std::pow(fitted_poses[j].t[i] - truth.poses[j].t[i], 2);
            trans.push_back(1000 * std::sqrt(dt));
        } else {
            ++unposed;
        }
        for (const Corner& c : observations.views[j].corners) {
            double P[3], uv_true[2];
            if (has_pose) {
                fitted_poses[j].chart_to_camera(c.X, c.Y, P);
                const float Pf[3] = {float(P[0]), float(P[1]), float(P[2])};
                float uv[2];
                if (axc_project(&m, Pf, uv, nullptr)) ++reproj_failed;
                else reproj.push_back(std::hypot(uv[0] - c.u, uv[1] - c.v));
            }
            truth.poses[j].chart_to_camera(c.X, c.Y, P);
            const float Pf[3] = {float(P[0]), float(P[1]), float(P[2])};
            float uv[2];
            if (!truth_project(truth.lens, P, false, uv_true) || axc_project(&m, Pf, uv, nullptr)) {
                ++pose_failed;
                continue;
            }
            pose_px.push_back(std::hypot(uv[0] - uv_true[0], uv[1] - uv_true[1]));
        }
    }
    if (!fitted_poses.empty()) {
        e.reprojection_px = error_stats(reproj, reproj_failed);
        e.rotation_deg = error_stats(rot, unposed);
        e.translation_mm = error_stats(trans, unposed);
    }
    e.true_pose_px = error_stats(pose_px, pose_failed);
}

// Held-out directions up to 85 degrees off the axis.
ErrorStats directions_85deg_error(const axc_model& m, const Truth& truth)
{
    std::vector<double> within85;
    int failed85 = 0;
    for (const TestPoint& t : truth.test_points) {
        if (!t.at_infinity || std::atan2(std::hypot(t.X, t.Y), t.Z) > 85 * M_PI / 180) continue;
        const float P[3] = {float(t.X), float(t.Y), float(t.Z)};
        float uv[2];
        if (axc_project_direction(&m, P, uv, nullptr)) ++failed85;
        else within85.push_back(std::hypot(uv[0] - t.u, uv[1] - t.v));
    }
    return error_stats(within85, failed85);
}

// Held-out points per depth class.
std::vector<DepthStats> prediction_errors(const axc_model& m, const Truth& truth)
{
    std::vector<DepthStats> out;
    const char* names[] = {"0.3", "0.5", "1", "3", "inf"};
    const double depths[] = {0.3, 0.5, 1, 3, 0};
    for (int k = 0; k < 5; ++k) {
        std::vector<double> err;
        int failed = 0;
        for (const TestPoint& t : truth.test_points) {
            if (t.at_infinity != (depths[k] == 0) || (!t.at_infinity && std::fabs(t.depth_m - depths[k]) > 1e-9))
                continue;
            const float P[3] = {float(t.X), float(t.Y), float(t.Z)};
            float uv[2];
            const int rc = t.at_infinity ? axc_project_direction(&m, P, uv, nullptr)
                                         : axc_project(&m, P, uv, nullptr);
            if (rc) {
                ++failed;
                continue;
            }
            err.push_back(std::hypot(uv[0] - t.u, uv[1] - t.v));
        }
        out.push_back({names[k], error_stats(err, failed)});
    }
    return out;
}

}  // namespace

std::vector<const ErrorStats*> projection_stats(const Evaluation& e, bool with_poses)
{
    std::vector<const ErrorStats*> out = {&e.true_pose_px, &e.directions_85deg_px, &e.heldout_refit_px};
    if (with_poses) out.push_back(&e.reprojection_px);
    for (const DepthStats& d : e.prediction) out.push_back(&d.error_px);
    return out;
}

bool measured_nothing(const Evaluation& e, bool with_poses)
{
    for (const ErrorStats* s : projection_stats(e, with_poses))
        if (s->count) return false;
    return true;
}

Evaluation evaluate(const axc_params& fitted, const Truth& truth, const Observations& observations,
                    const std::vector<Pose>& fitted_poses, const std::vector<bool>* fitted_used)
{
    const axc_model m = load_model(fitted);
    Evaluation e;
    const double field = field_of_view(m);
    e.rho_valid_px = m.rho_valid;
    e.field_deg = field * 180 / M_PI;
    e.truth_field_deg = truth.lens.theta_rad.back() * 180 / M_PI;
    e.principal_point_px = std::hypot(fitted.centre[0] - truth.lens.cx, fitted.centre[1] - truth.lens.cy);
    const double curve_to = std::min(field, truth.lens.theta_rad.back());
    e.curve_to_deg = curve_to * 180 / M_PI;
    e.distortion_curve_px = curve_error(m, truth.lens, curve_to);
    pose_errors(m, truth, observations, fitted_poses, fitted_used, e);
    e.directions_85deg_px = directions_85deg_error(m, truth);
    e.heldout_refit_px = heldout_error(
        [im = intrinsics_from_params(fitted)](const double P[3], double uv[2]) { return project_point(im, P, uv); },
        truth, e.heldout_posed);
    const TruthModel true_model(truth.lens);
    e.heldout_refit_truth_px = heldout_error(
        [&true_model](const double P[3], double uv[2]) { return true_model.project(P, false, uv); }, truth,
        e.heldout_truth_posed);
    e.prediction = prediction_errors(m, truth);
    return e;
}

}  // namespace axcam
