// compare.cpp — see compare.hpp.
#include "calib/compare.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <thread>

#include "core/model_math.hpp"
#include "core/pose_fit.hpp"
#include "core/pose_start.hpp"

namespace axcam {

int HeldOut::corners() const
{
    int n = 0;
    for (int c : count) n += c;
    return n;
}

int HeldOut::views() const { return (int)std::count_if(count.begin(), count.end(), [](int c) { return c > 0; }); }

double HeldOut::rms_px(const std::vector<char>* only) const
{
    double s = 0;
    int n = 0;
    for (size_t j = 0; j < count.size(); ++j)
        if (!only || (*only)[j]) s += sum_sq[j], n += count[j];
    return n ? std::sqrt(s / n) : NAN;
}

double HeldOut::se_px() const
{
    const int m = views(), n = corners();
    if (m < 2) return NAN;
    const double R = std::pow(rms_px(), 2);  // mean squared error per corner
    double dev = 0;
    for (size_t j = 0; j < count.size(); ++j)
        if (count[j]) dev += std::pow(sum_sq[j] - R * count[j], 2);
    const double var_R = (double)m / (m - 1) * dev / ((double)n * n);
    return std::sqrt(var_R) / (2 * std::sqrt(R));
}

double HeldOut::difference_px(const HeldOut& other, double* se_px) const
{
    std::vector<char> both(count.size());
    int m = 0;
    double n = 0;
    for (size_t j = 0; j < count.size(); ++j) {
        both[j] = count[j] > 0 && other.count[j] > 0;
        m += both[j];
        n += both[j] ? other.count[j] : 0;
    }
    *se_px = NAN;
    if (m < 2) return NAN;
    // d_j: view j's excess sum of squares (this model's scaled to other's
    // corners), D = sum d / n the excess mean square, its ratio-estimator
    // variance over the views; the RMS difference is ~ D / (a + b).
    std::vector<double> d(count.size(), 0.0);
    double D = 0;
    for (size_t j = 0; j < count.size(); ++j)
        if (both[j]) D += d[j] = sum_sq[j] / count[j] * other.count[j] - other.sum_sq[j];
    D /= n;
    double dev = 0;
    for (size_t j = 0; j < count.size(); ++j)
        if (both[j]) dev += std::pow(d[j] - D * other.count[j], 2);
    const double a = rms_px(&both), b = other.rms_px(&both);
    *se_px = std::sqrt((double)m / (m - 1) * dev) / n / (a + b);
    return a - b;
}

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

// The fold's training fit: from the warm start, then from the linear start
// if that throws; throws if both do.
CalibrationResult fold_fit(const Observations& train, CalibrationOptions o, const WarmStart& warm)
{
    o.uncertainty = false;
    o.progress = false;
    o.threads = 1;  // the folds themselves run on all cores
    o.warm_start = &warm;
    try {
        return calibrate(train, o);
    } catch (const std::runtime_error&) {
        o.warm_start = nullptr;
        return calibrate(train, o);
    }
}

}  // namespace

bool run_fold(const Observations& obs, const CalibrationOptions& options, const CalibrationResult& full,
              int folds, int k, HeldOut& h)
{
    Observations train = obs;
    train.views.clear();
    WarmStart warm{full.params, {}, {}};
    std::vector<size_t> test;
    for (size_t j = 0; j < obs.views.size(); ++j) {
        if (int(j % folds) == k) {
            test.push_back(j);
            continue;
        }
        train.views.push_back(obs.views[j]);
        warm.poses.push_back(full.poses[j]);
        warm.view_used.push_back(full.view_used[j]);
    }
    CalibrationResult fold;
    try {
        fold = fold_fit(train, options, warm);
    } catch (const std::runtime_error&) {
        return false;
    }
    for (size_t j : test) {
        if (!full.view_used[j]) continue;  // no starting pose: the full fit skipped it too
        double s = 0;
        int n = 0;
        if (heldout_residuals(fold.params, obs.views[j], full.poses[j], s, n)) h.sum_sq[j] = s, h.count[j] = n;
    }
    return true;
}

void parallel_for(size_t n, const std::function<void(size_t)>& task)
{
    std::atomic<size_t> next{0};
    auto work = [&] {
        for (size_t i; (i = next++) < n;) task(i);
    };
    const size_t threads = std::min<size_t>(n, std::max(1u, std::thread::hardware_concurrency()));
    std::vector<std::thread> pool;
    for (size_t t = 1; t < threads; ++t) pool.emplace_back(work);
    work();
    for (std::thread& t : pool) t.join();
}

void check_folds(const Observations& obs, int folds, const char* what)
{
    if (folds < 2) throw std::invalid_argument(std::string(what) + ": at least 2 folds");
    if (int(obs.views.size()) < folds + 2)
        throw std::runtime_error(std::string(what) + ": " + std::to_string(obs.views.size()) +
                                 " views are too few for " + std::to_string(folds) + "-fold cross-validation");
}

std::vector<RowResult> compare_models(const Observations& obs, const std::vector<ModelRow>& rows, int folds)
{
    check_folds(obs, folds, "compare");
    std::vector<RowResult> out;
    for (const ModelRow& row : rows) {
        RowResult r;
        r.label = row.label;
        std::fprintf(stderr, "compare: %s\n", row.label.c_str());
        CalibrationResult full;
        try {
            CalibrationOptions o = row.options;
            o.uncertainty = false;
            full = calibrate(obs, o);
        } catch (const std::exception& e) {
            r.error = e.what();
            out.push_back(r);
            continue;
        }
        r.parameters = int(full.parameter_names.size());
        r.fit_rms_px = full.rms_px;
        HeldOut h(obs.views.size());
        std::vector<char> ok(folds);
        parallel_for(folds, [&](size_t k) { ok[k] = run_fold(obs, row.options, full, folds, int(k), h); });
        r.folds_failed = (int)std::count(ok.begin(), ok.end(), 0);
        r.heldout_rms_px = h.rms_px();
        r.heldout_se_px = h.se_px();
        r.heldout_corners = h.corners();
        out.push_back(r);
    }
    return out;
}

RowResult fixed_camera_row(const Observations& obs, const axc_params& camera, const std::string& label)
{
    RowResult r;
    r.label = label;
    HeldOut h(obs.views.size());
    for (size_t j = 0; j < obs.views.size(); ++j) {
        Pose start;
        if (!initial_pose(camera, obs.views[j].corners, start) ||
            !heldout_residuals(camera, obs.views[j], start, h.sum_sq[j], h.count[j]))
            ++r.folds_failed;  // here: views whose pose could not be fitted
    }
    r.heldout_rms_px = r.fit_rms_px = h.rms_px();
    r.heldout_se_px = h.se_px();
    r.heldout_corners = h.corners();
    return r;
}

}  // namespace axcam
