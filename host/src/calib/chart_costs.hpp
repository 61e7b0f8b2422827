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

// The rig's (25) (rig_calibration.cpp; the single camera's is SpatialCost
// below): the detected pixel's unit ray meets the chart plane at (X', Y');
// residual scale * (X' - X, Y' - Y), scale a fixed px-per-metre factor
// (spatial_scale), derivatives by Jets. to_chart(origin, direction, q, e)
// carries the ray from the camera frame into the chart frame (q the origin,
// e the direction).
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

// The ray of pixel (u, v) under the intrinsics x (layout L), in closed form:
// the sensor's inverse (pixel_to_ideal), then the polynomials f and g; no
// solve. ray = (g(rho), x, y, f(rho)): origin (0, 0, g), direction (x, y, f),
// not normalised (the plane intersection does not need the norm). jac (4 x
// L.size() row-major, or null): d ray / d x. False beyond the valid radius
// or the homography's horizon.
inline bool pixel_ray(const IntrinsicLayout& L, const double* x, double rho_valid, double u, double v,
                      double ray[4], double* jac)
{
    const int ns = L.sensor_size(), nd = (int)L.distortion_powers.size(), n = L.size();
    const double a1 = ns >= 4 ? x[2] : 1.0, a2 = ns >= 4 ? x[3] : 0.0;
    const double p1 = ns == 6 ? x[4] : 0.0, p2 = ns == 6 ? x[5] : 0.0;
    if (!(a1 != 0.0)) return false;
    // S = [[a1, a2], [0, 1]], q = (p1 a1, p1 a2 + p2): w = 1 - q . S^-1 (du, dv) = 1 - p1 du - p2 dv
    const double du = u - x[0], dv = v - x[1];
    const double xs = (du - a2 * dv) / a1, ys = dv, w = 1.0 - p1 * du - p2 * dv;
    if (!(w > 0.0)) return false;
    const double px = xs / w, py = ys / w, rho = std::hypot(px, py);
    if (!(rho <= rho_valid)) return false;
    double tp[AXC_POLY_MAX_DEGREE + 1];  // t^k
    tp[0] = 1.0;
    for (int k = 1; k <= AXC_POLY_MAX_DEGREE; ++k) tp[k] = tp[k - 1] * (rho / L.rho_ref);
    double f = 0, g = 0, df = 0, dg = 0;  // and d/drho
    const double* c = x + ns;
    for (int i = 0; i < nd; ++i) {
        const int k = L.distortion_powers[i];
        f += c[i] * tp[k];
        if (k > 0) df += k * c[i] * tp[k - 1] / L.rho_ref;
    }
    for (size_t i = 0; i < L.shift_powers.size(); ++i) {
        const int k = L.shift_powers[i];
        g += c[nd + i] * tp[k];
        if (k > 0) dg += k * c[nd + i] * tp[k - 1] / L.rho_ref;
    }
    ray[0] = g, ray[1] = px, ray[2] = py, ray[3] = f;
    if (!jac) return true;
    std::fill(jac, jac + 4 * n, 0.0);
    // the sensor's columns: d(xs, ys, w) / d(c1, c2, a1, a2, p1, p2)
    const double dxs[6] = {-1.0 / a1, a2 / a1, -xs / a1, -dv / a1, 0, 0}, dys[6] = {0, -1.0, 0, 0, 0, 0};
    const double dw[6] = {p1, p2, 0, 0, -du, -dv};
    for (int s = 0; s < ns; ++s) {
        const double dx = (dxs[s] - px * dw[s]) / w, dy = (dys[s] - py * dw[s]) / w;
        const double drho = rho > 0 ? (px * dx + py * dy) / rho : 0.0;  // f', g' vanish at 0
        jac[s] = dg * drho, jac[n + s] = dx, jac[2 * n + s] = dy, jac[3 * n + s] = df * drho;
    }
    for (int i = 0; i < nd; ++i) jac[3 * n + ns + i] = tp[L.distortion_powers[i]];
    for (size_t i = 0; i < L.shift_powers.size(); ++i) jac[ns + nd + i] = tp[L.shift_powers[i]];
    return true;
}

// The ray (origin (0, 0, ray[0]), direction ray[1..3], camera frame) meets
// the chart plane of pose (chart -> camera) at Q; r = Q - (X, Y). With
// B = R^T, a = B (origin - t), b = B direction: Q = a + lambda b, lambda =
// -a_z / b_z > 0. If dpose is given, the derivatives in closed form too:
// dr/dpose (2 x 6) and dr/dray (2 x 4), row-major. With M = [I | -b_xy / b_z],
// dr = M (da + lambda db); the rotation enters as d(B v)/domega = [B v]x
// J_l(-omega) at v = P - t, B v = (Q, 0), J_l the left Jacobian of SO(3).
inline bool meet_chart(const double* pose, const double* ray, double X, double Y, double r[2],
                       double* dpose = nullptr, double* dray = nullptr)
{
    const double minus[3] = {-pose[0], -pose[1], -pose[2]};
    double B[9];
    ceres::AngleAxisToRotationMatrix(minus, ceres::RowMajorAdapter3x3(B));
    const double o[3] = {-pose[3], -pose[4], ray[0] - pose[5]}, *d = ray + 1;
    double a[3], b[3];
    for (int i = 0; i < 3; ++i) {
        a[i] = B[3 * i] * o[0] + B[3 * i + 1] * o[1] + B[3 * i + 2] * o[2];
        b[i] = B[3 * i] * d[0] + B[3 * i + 1] * d[1] + B[3 * i + 2] * d[2];
    }
    const double norm = std::sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
    if (!(std::fabs(b[2]) > 1e-12 * norm)) return false;  // ray parallel to the chart
    const double lambda = -a[2] / b[2];
    if (!(lambda > 0.0)) return false;                    // chart behind the ray
    const double Q[2] = {a[0] + lambda * b[0], a[1] + lambda * b[1]};
    r[0] = Q[0] - X;
    r[1] = Q[1] - Y;
    if (!dpose) return true;
    // MB = M B (2 x 3): how a change of the camera-frame point moves Q
    const double m[2] = {-b[0] / b[2], -b[1] / b[2]};
    double MB[6];
    for (int k = 0; k < 2; ++k)
        for (int c = 0; c < 3; ++c) MB[3 * k + c] = B[3 * k + c] + m[k] * B[6 + c];
    // J_l(phi), phi = -omega: I + (1 - cos)/th^2 [phi]x + (th - sin)/th^3 [phi]x^2
    const double th2 = minus[0] * minus[0] + minus[1] * minus[1] + minus[2] * minus[2], th = std::sqrt(th2);
    const double half = std::sin(0.5 * th);
    const double c1 = th > 1e-4 ? 2 * half * half / th2 : 0.5 - th2 / 24;
    const double c2 = th > 1e-4 ? (th - std::sin(th)) / (th2 * th) : 1.0 / 6 - th2 / 120;
    const double* f = minus;
    const double K[9] = {0, -f[2], f[1], f[2], 0, -f[0], -f[1], f[0], 0};
    double Jl[9];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            double K2 = 0;
            for (int k = 0; k < 3; ++k) K2 += K[3 * i + k] * K[3 * k + j];
            Jl[3 * i + j] = (i == j) + c1 * K[3 * i + j] + c2 * K2;
        }
    // [Bv]x with Bv = (Q0, Q1, 0); M [Bv]x (2 x 3), then times J_l
    const double S[9] = {0, 0, Q[1], 0, 0, -Q[0], -Q[1], Q[0], 0};
    for (int k = 0; k < 2; ++k) {
        double MS[3];  // row k of M [Bv]x, M's row k = (e_k, m_k)
        for (int c = 0; c < 3; ++c) MS[c] = S[3 * k + c] + m[k] * S[6 + c];
        for (int c = 0; c < 3; ++c) {
            dpose[6 * k + c] = MS[0] * Jl[c] + MS[1] * Jl[3 + c] + MS[2] * Jl[6 + c];
            dpose[6 * k + 3 + c] = -MB[3 * k + c];
            dray[4 * k + 1 + c] = lambda * MB[3 * k + c];
        }
        dray[4 * k] = MB[3 * k + 2];  // the origin moves along the camera's z
    }
    return true;
}

// (25) over (intrinsics, chart -> camera pose), weighted: residual W (Q - X)
// with W a fixed 2x2 (row-major; the caller keeps it, and may refresh it
// between solves: spatial_weight). Derivatives in closed form: the ray's
// (pixel_ray) chained with the intersection's (meet_chart); no Jets.
class SpatialCost : public ceres::CostFunction {
public:
    SpatialCost(const SolverState* state, const Corner& corner, const double* weight, int block_size)
        : state_(state), corner_(corner), weight_(weight)
    {
        set_num_residuals(2);
        mutable_parameter_block_sizes()->assign({block_size, 6});
    }

    bool Evaluate(double const* const* p, double* residual, double** jacobians) const override
    {
        const int n = state_->layout->size(), block = parameter_block_sizes()[0];
        double ray[4], dray[4 * kMaxIntrinsics];
        const bool intrinsics_jac = jacobians && jacobians[0];
        if (!pixel_ray(*state_->layout, p[0], state_->rho_valid, corner_.u, corner_.v, ray,
                       intrinsics_jac ? dray : nullptr))
            return false;
        const double* W = weight_;
        if (!jacobians) {
            double r[2];
            if (!meet_chart(p[1], ray, corner_.X, corner_.Y, r)) return false;
            residual[0] = W[0] * r[0] + W[1] * r[1];
            residual[1] = W[2] * r[0] + W[3] * r[1];
            return true;
        }
        double r[2], dr_pose[12], dr_ray[8];
        if (!meet_chart(p[1], ray, corner_.X, corner_.Y, r, dr_pose, dr_ray)) return false;
        for (int k = 0; k < 2; ++k) {
            residual[k] = W[2 * k] * r[0] + W[2 * k + 1] * r[1];
            if (jacobians[1])
                for (int i = 0; i < 6; ++i)
                    jacobians[1][6 * k + i] = W[2 * k] * dr_pose[i] + W[2 * k + 1] * dr_pose[6 + i];
            if (!intrinsics_jac) continue;
            double wray[4];  // d(W r)_k / d ray
            for (int i = 0; i < 4; ++i) wray[i] = W[2 * k] * dr_ray[i] + W[2 * k + 1] * dr_ray[4 + i];
            double* row = jacobians[0] + (size_t)block * k;
            for (int i = 0; i < block; ++i)
                row[i] = i < n ? wray[0] * dray[i] + wray[1] * dray[n + i] + wray[2] * dray[2 * n + i] +
                                     wray[3] * dray[3 * n + i]
                               : 0.0;
        }
        return true;
    }

private:
    const SolverState* state_;
    Corner corner_;
    const double* weight_;
};

// The weight that makes the spatial residual the first-order pixel error:
// Q depends on the pixel only through (u - c1, v - c2), so dQ/d(u, v) =
// -dQ/dc, and W = (dQ/dc)^-1 maps Q - X to (projected - detected) pixel to
// first order, as (24) measures it. False where (25) cannot be evaluated or
// dQ/dc is singular.
inline bool spatial_weight(const SolverState* state, const Corner& corner, const double* intrinsics,
                           const double* pose, int block_size, double W[4])
{
    const double identity[4] = {1, 0, 0, 1};
    const SpatialCost cost(state, corner, identity, block_size);
    double r[2], J0[2 * kMaxIntrinsics], J1[12];
    double* jacobians[2] = {J0, J1};
    const double* p[2] = {intrinsics, pose};
    if (!cost.Evaluate(p, r, jacobians)) return false;
    const double a = J0[0], b = J0[1], c = J0[block_size], d = J0[block_size + 1], det = a * d - b * c;
    if (!(std::fabs(det) > 1e-300) || !std::isfinite(det)) return false;
    W[0] = d / det, W[1] = -b / det, W[2] = -c / det, W[3] = a / det;
    return true;
}

// The rig's spatial residuals' px-per-metre factor (the single camera's
// stand-in where spatial_weight fails): the median over the used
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
