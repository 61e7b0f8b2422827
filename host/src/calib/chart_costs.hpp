// chart_costs.hpp — the pieces of a chart calibration's Ceres problem that
// the single-camera solver (calibrate.cpp) and the rig solver
// (rig_calibration.cpp) share: the solver state a residual reads, the
// valid-radius callback, the cost kernels (24) and (25), and the block sizes
// of the intrinsics. docs/calibration.md, "Refinement" and "Rigs".
#pragma once

#include <algorithm>
#include <cmath>
#include <thread>
#include <stdexcept>
#include <string>
#include <vector>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "core/model_math.hpp"
#include "core/session.hpp"
#include "core/stats.hpp"

namespace axcam {

// What every residual of one camera reads: the layout and the current valid radius.
struct SolverState {
    const IntrinsicLayout* layout = nullptr;
    const double* intrinsics = nullptr;  // the optimiser's block
    double rho_limit = 0;                // the valid radius is searched in [0, rho_limit]
    double rho_valid = 0;
    void update() { rho_valid = valid_radius(layout->unpack(intrinsics, rho_limit), rho_limit); }
};

// Recomputes the valid radius of every camera of the problem from its
// current intrinsics before each evaluation.
class ValidRadiusCallback : public ceres::EvaluationCallback {
public:
    explicit ValidRadiusCallback(std::vector<SolverState*> states) : states_(std::move(states)) {}
    void add(SolverState* state) { states_.push_back(state); }
    void PrepareForEvaluation(bool, bool new_evaluation_point) override
    {
        if (!new_evaluation_point) return;
        for (SolverState* s : states_) s->update();
    }

private:
    std::vector<SolverState*> states_;
};

// Chart point -> camera frame: P = R(pose[0..2]) (X, Y, 0) + pose[3..5].
template <typename T>
void chart_to_camera(const T* pose, double X, double Y, T P[3])
{
    const T chart[3] = {T(X), T(Y), T(0.0)};
    ceres::AngleAxisRotatePoint(pose, chart, P);
    for (int i = 0; i < 3; ++i) P[i] += pose[3 + i];
}

// (24) at the camera-frame point P: P projected minus the detected pixel,
// px. The one copy of the reprojection residual: the single-camera cost
// below and the rig's (rig_calibration.cpp) put the corner into the camera
// frame and call it.
struct PointReprojection {
    const SolverState* state;
    Corner corner;
    double hint;  // starting radius for the solver of (11)

    template <typename T>
    bool operator()(const T* intrinsics, const T* P, T* residual) const
    {
        const Intrinsics<T> m = state->layout->unpack(intrinsics, state->rho_valid);
        T uv[2];
        if (!project_point(m, P, uv, true, hint)) return false;
        residual[0] = uv[0] - corner.u;
        residual[1] = uv[1] - corner.v;
        return true;
    }
};

// (24) over (intrinsics, chart -> camera pose).
struct ReprojectionCost {
    const SolverState* state;
    Corner corner;
    double hint;

    template <typename T>
    bool operator()(const T* intrinsics, const T* pose, T* residual) const
    {
        T P[3];
        chart_to_camera(pose, corner.X, corner.Y, P);
        return PointReprojection{state, corner, hint}(intrinsics, P, residual);
    }
};

// (25): the detected pixel's ray meets the chart plane at (X', Y'); residual
// scale * (X' - X, Y' - Y), scale a fixed px-per-metre factor (docs).
// to_chart(origin, direction, q, e) carries the ray from the camera frame
// into the chart frame (q the origin, e the direction).
template <typename T, typename ToChart>
bool spatial_residual(const SolverState* state, const Corner& corner, double scale, const T* intrinsics,
                      const ToChart& to_chart, T* residual)
{
    const Intrinsics<T> m = state->layout->unpack(intrinsics, state->rho_valid);
    const T uv[2] = {T(corner.u), T(corner.v)};
    T origin[3], direction[3];
    if (!unproject(m, uv, origin, direction)) return false;
    T q[3], e[3];
    to_chart(origin, direction, q, e);
    if (!(std::fabs(scalar(e[2])) > 1e-12)) return false;  // ray parallel to the chart
    const T lambda = -q[2] / e[2];
    if (!(scalar(lambda) > 0.0)) return false;             // chart behind the ray
    residual[0] = scale * (q[0] + lambda * e[0] - corner.X);
    residual[1] = scale * (q[1] + lambda * e[1] - corner.Y);
    return true;
}

// (25) over (intrinsics, chart -> camera pose).
struct SpatialCost {
    const SolverState* state;
    Corner corner;
    double scale;

    template <typename T>
    bool operator()(const T* intrinsics, const T* pose, T* residual) const
    {
        // Into the chart frame: q = R^T (origin - t), e = R^T direction.
        auto to_chart = [pose](const T* origin, const T* direction, T* q, T* e) {
            const T inverse[3] = {-pose[0], -pose[1], -pose[2]};
            const T shifted[3] = {origin[0] - pose[3], origin[1] - pose[4], origin[2] - pose[5]};
            ceres::AngleAxisRotatePoint(inverse, shifted, q);
            ceres::AngleAxisRotatePoint(inverse, direction, e);
        };
        return spatial_residual(state, corner, scale, intrinsics, to_chart, residual);
    }
};

// The spatial residuals' px-per-metre factor: the median over the used
// views' corners of 1/d of (13), the corner's distance from `centre` (px)
// over its lateral distance from the axis (m). to_camera(j, corner, P) puts
// a corner of view j into the camera frame.
template <typename ToCamera>
double spatial_scale(const Observations& obs, const std::vector<bool>& view_used, const double centre[2],
                     const ToCamera& to_camera)
{
    std::vector<double> k;
    for (size_t j = 0; j < obs.views.size(); ++j) {
        if (!view_used[j]) continue;
        for (const Corner& c : obs.views[j].corners) {
            double P[3];
            to_camera(j, c, P);
            const double lateral = std::hypot(P[0], P[1]);
            if (lateral > 0) k.push_back(std::hypot(c.u - centre[0], c.v - centre[1]) / lateral);
        }
    }
    return k.empty() ? 1.0 : quantile_nearest(k, 0.5);
}

// The intrinsics block has one of these sizes (AutoDiffCostFunction needs it
// at compile time); entries past IntrinsicLayout::size() are held constant.
constexpr int kBlockSizes[] = {10, 16, kMaxIntrinsics};

inline int block_size_for(int n)
{
    for (int s : kBlockSizes)
        if (n <= s) return s;
    throw std::invalid_argument("calibrate: too many intrinsic parameters (" + std::to_string(n) + ")");
}

// A residual of 2 over (intrinsics of block_size, then blocks of the sizes
// Poses...): make_cost<6>(...) for (intrinsics, pose).
template <int... Poses, typename Cost>
ceres::CostFunction* make_cost(int block_size, const Cost& cost)
{
    if (block_size == kBlockSizes[0])
        return new ceres::AutoDiffCostFunction<Cost, 2, kBlockSizes[0], Poses...>(new Cost(cost));
    if (block_size == kBlockSizes[1])
        return new ceres::AutoDiffCostFunction<Cost, 2, kBlockSizes[1], Poses...>(new Cost(cost));
    return new ceres::AutoDiffCostFunction<Cost, 2, kBlockSizes[2], Poses...>(new Cost(cost));
}

// Levenberg-Marquardt with the tolerances of docs/calibration.md, all
// hardware threads, silent.
inline void set_levenberg_marquardt(ceres::Solver::Options& so)
{
    so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    so.max_num_iterations = 200;
    so.function_tolerance = 1e-12;
    so.gradient_tolerance = 1e-14;
    so.parameter_tolerance = 1e-12;
    so.num_threads = std::max(1, (int)std::thread::hardware_concurrency());
    so.logging_type = ceres::SILENT;
}

// The constant padding of an intrinsics block of n free parameters.
inline void hold_padding(ceres::Problem& problem, double* block, int n, int block_size)
{
    std::vector<int> padding;
    for (int i = n; i < block_size; ++i) padding.push_back(i);
    problem.AddParameterBlock(block, block_size);
    if (!padding.empty()) problem.SetManifold(block, new ceres::SubsetManifold(block_size, padding));
}

}  // namespace axcam
