// compare.cpp — see compare.hpp.
#include "calib/compare.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "core/model_math.hpp"
#include "core/pose_fit.hpp"
#include "core/pose_start.hpp"

namespace axcam {

std::vector<ModelRow> default_model_rows(SensorKind sensor)
{
    auto row = [&](const std::string& label, ModelKind model, int dist, int shift) {
        ModelRow r;
        r.label = label;
        r.options.model = model;
        r.options.dist_params = dist;
        r.options.shift_params = shift;
        r.options.sensor = model == ModelKind::ocam ? SensorKind::affine : sensor;
        return r;
    };
    return {row("ocam (Scaramuzza)", ModelKind::ocam, 4, 0), row("central 6", ModelKind::central, 6, 0),
            row("noncentral 4+2", ModelKind::noncentral, 4, 2), row("noncentral 6+2", ModelKind::noncentral, 6, 2)};
}

namespace {

// Squared residuals of a view's corners under `params` at a pose re-fitted
// from `start`; false if the pose cannot be fitted.
bool heldout_residuals(const axc_params& params, const View& view, const Pose& start, double& sum_sq, int& count)
{
    const Intrinsics<double> m = intrinsics_from_params(params);
    const Projector project = [&m](const double P[3], double uv[2]) { return project_point(m, P, uv); };
    Pose pose;
    if (!fit_pose(view.corners, project, start, pose)) return false;
    for (const Corner& c : view.corners) {
        double P[3], uv[2];
        pose.chart_to_camera(c.X, c.Y, P);
        if (!project(P, uv)) continue;  // outside this model's field of view: not counted
        sum_sq += (uv[0] - c.u) * (uv[0] - c.u) + (uv[1] - c.v) * (uv[1] - c.v);
        ++count;
    }
    return true;
}

// The held-out part of r: each fold's views predicted by the model fitted to
// the other views, their poses re-fitted from the full-data fit's.
void cross_validate(const Observations& obs, const CalibrationOptions& options, const CalibrationResult& full,
                    int folds, RowResult& r)
{
    double sum_sq = 0;
    for (int k = 0; k < folds; ++k) {
        Observations train = obs, test = obs;
        train.views.clear();
        test.views.clear();
        std::vector<size_t> test_index;
        for (size_t j = 0; j < obs.views.size(); ++j) {
            if (int(j % folds) == k) {
                test.views.push_back(obs.views[j]);
                test_index.push_back(j);
            } else {
                train.views.push_back(obs.views[j]);
            }
        }
        CalibrationResult fold;
        try {
            fold = calibrate(train, options);
        } catch (const std::exception&) {
            ++r.folds_failed;
            continue;
        }
        for (size_t i = 0; i < test.views.size(); ++i) {
            const size_t j = test_index[i];
            if (!full.view_used[j]) continue;  // no starting pose: the full fit skipped it too
            heldout_residuals(fold.params, test.views[i], full.poses[j], sum_sq, r.heldout_corners);
        }
    }
    r.heldout_rms_px = r.heldout_corners ? std::sqrt(sum_sq / r.heldout_corners) : NAN;
}

}  // namespace

std::vector<RowResult> compare_models(const Observations& obs, const std::vector<ModelRow>& rows, int folds)
{
    if (folds < 2) throw std::invalid_argument("compare: at least 2 folds");
    if (int(obs.views.size()) < folds + 2)
        throw std::runtime_error("compare: " + std::to_string(obs.views.size()) + " views are too few for " +
                                 std::to_string(folds) + "-fold cross-validation");
    std::vector<RowResult> out;
    for (const ModelRow& row : rows) {
        RowResult r;
        r.label = row.label;
        std::fprintf(stderr, "compare: %s\n", row.label.c_str());
        CalibrationResult full;
        try {
            full = calibrate(obs, row.options);
        } catch (const std::exception& e) {
            r.error = e.what();
            out.push_back(r);
            continue;
        }
        r.parameters = int(full.parameter_names.size());
        r.fit_rms_px = full.rms_px;
        cross_validate(obs, row.options, full, folds, r);
        out.push_back(r);
    }
    return out;
}

RowResult fixed_camera_row(const Observations& obs, const axc_params& camera, const std::string& label)
{
    RowResult r;
    r.label = label;
    double sum_sq = 0;
    for (const View& v : obs.views) {
        Pose start;
        if (!initial_pose(camera, v.corners, start) ||
            !heldout_residuals(camera, v, start, sum_sq, r.heldout_corners))
            ++r.folds_failed;  // here: views whose pose could not be fitted
    }
    r.heldout_rms_px = r.fit_rms_px = r.heldout_corners ? std::sqrt(sum_sq / r.heldout_corners) : NAN;
    return r;
}

}  // namespace axcam
