// rig_calibration.cpp — the joint problem of a rig (docs/calibration.md,
// "Rigs"): every camera's intrinsics block (the layout of its calibration
// alone), every camera's pose camera -> rig (angle-axis + translation; the
// rig-frame camera's held constant) and one chart pose chart -> rig per set.
// A corner of set s seen by camera k is at R_k^T (R_s X + t_s - t_k) in
// camera k: the reprojection cost puts the corner there (two rotations) and
// hands P to the single-camera kernel (chart_costs.hpp), differentiated over
// (intrinsics, P) only; the poses' part is chained on outside.
#include "calib/rig_calibration.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <exception>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <stdexcept>
#include <thread>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "calib/chart_costs.hpp"
#include "core/errors.hpp"
#include "core/format.hpp"

namespace axcam {

namespace {

using Pose6 = std::array<double, 6>;  // angle-axis, translation

// Corner (X, Y) of a set in camera k: P = R_k^T (R_s (X, Y, 0) + t_s - t_k),
// two rotations of a point (no rotation matrix, no angle-axis recovered).
template <typename T>
void chart_to_rig_camera(const T* camera, const T* set, double X, double Y, T P[3])
{
    T in_rig[3];
    chart_to_camera(set, X, Y, in_rig);  // chart -> rig
    const T inverse[3] = {-camera[0], -camera[1], -camera[2]};
    const T d[3] = {in_rig[0] - camera[3], in_rig[1] - camera[4], in_rig[2] - camera[5]};
    ceres::AngleAxisRotatePoint(inverse, d, P);
}

// (24) over (intrinsics of N, camera -> rig, chart -> rig). The kernel
// (PointReprojection) is differentiated over (intrinsics, P) only, P over
// the two poses (12-dimensional Jets through two rotations), and the chain
// rule joins them: dr/dpose = dr/dP dP/dpose.
template <int N>
class RigReprojectionCost : public ceres::SizedCostFunction<2, N, 6, 6> {
public:
    explicit RigReprojectionCost(const PointReprojection& point) : point_(point) {}

    bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override
    {
        const double *intrinsics = parameters[0], *camera = parameters[1], *set = parameters[2];
        const Corner& c = point_.corner;
        if (!jacobians) {
            double P[3];
            chart_to_rig_camera(camera, set, c.X, c.Y, P);
            return point_(intrinsics, P, residuals);
        }
        using PoseJet = ceres::Jet<double, 12>;
        PoseJet camera_jet[6], set_jet[6], P_pose[3];
        for (int i = 0; i < 6; ++i) camera_jet[i] = PoseJet(camera[i], i), set_jet[i] = PoseJet(set[i], 6 + i);
        chart_to_rig_camera(camera_jet, set_jet, c.X, c.Y, P_pose);
        using KernelJet = ceres::Jet<double, N + 3>;
        KernelJet x[N], P[3], r[2];
        for (int i = 0; i < N; ++i) x[i] = KernelJet(intrinsics[i], i);
        for (int i = 0; i < 3; ++i) P[i] = KernelJet(P_pose[i].a, N + i);
        if (!point_(x, P, r)) return false;
        for (int i = 0; i < 2; ++i) {
            residuals[i] = r[i].a;
            if (jacobians[0])
                for (int j = 0; j < N; ++j) jacobians[0][i * N + j] = r[i].v[j];
            for (int b = 0; b < 2; ++b) {
                if (!jacobians[1 + b]) continue;
                for (int j = 0; j < 6; ++j)
                    jacobians[1 + b][i * 6 + j] = r[i].v[N] * P_pose[0].v[6 * b + j] +
                                                  r[i].v[N + 1] * P_pose[1].v[6 * b + j] +
                                                  r[i].v[N + 2] * P_pose[2].v[6 * b + j];
            }
        }
        return true;
    }

private:
    PointReprojection point_;
};

ceres::CostFunction* make_rig_reprojection(int block_size, const PointReprojection& point)
{
    if (block_size == kBlockSizes[0]) return new RigReprojectionCost<kBlockSizes[0]>(point);
    if (block_size == kBlockSizes[1]) return new RigReprojectionCost<kBlockSizes[1]>(point);
    return new RigReprojectionCost<kBlockSizes[2]>(point);
}

// (25) over (intrinsics, camera -> rig, chart -> rig): the ray into the
// chart frame, q = R_s^T (R_k origin + t_k - t_s), e = R_s^T R_k direction.
struct RigSpatialCost {
    const SolverState* state;
    Corner corner;
    double scale;

    template <typename T>
    bool operator()(const T* intrinsics, const T* camera, const T* set, T* residual) const
    {
        auto to_chart = [camera, set](const T* origin, const T* direction, T* q, T* e) {
            const T inverse[3] = {-set[0], -set[1], -set[2]};
            T o[3], d[3];
            ceres::AngleAxisRotatePoint(camera, origin, o);
            ceres::AngleAxisRotatePoint(camera, direction, d);
            for (int i = 0; i < 3; ++i) o[i] += camera[3 + i] - set[3 + i];
            ceres::AngleAxisRotatePoint(inverse, o, q);
            ceres::AngleAxisRotatePoint(inverse, d, e);
        };
        return spatial_residual(state, corner, scale, intrinsics, to_chart, residual);
    }
};

Pose6 pose6_of(const Pose& p)
{
    Pose6 x;
    ceres::RotationMatrixToAngleAxis(ceres::RowMajorAdapter3x3(p.R.data()), x.data());
    std::copy(p.t.begin(), p.t.end(), x.begin() + 3);
    return x;
}

Pose pose_of(const Pose6& x)
{
    Pose p;
    ceres::AngleAxisToRotationMatrix(x.data(), ceres::RowMajorAdapter3x3(p.R.data()));
    std::copy(x.begin() + 3, x.end(), p.t.begin());
    return p;
}

// a after b: X -> R_a (R_b X + t_b) + t_a.
Pose compose(const Pose& a, const Pose& b)
{
    Pose p;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j)
            p.R[3 * i + j] = a.R[3 * i] * b.R[j] + a.R[3 * i + 1] * b.R[3 + j] + a.R[3 * i + 2] * b.R[6 + j];
        p.t[i] = a.R[3 * i] * b.t[0] + a.R[3 * i + 1] * b.t[1] + a.R[3 * i + 2] * b.t[2] + a.t[i];
    }
    return p;
}

// X -> R^T (X - t).
Pose inverse(const Pose& p)
{
    Pose q;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) q.R[3 * i + j] = p.R[3 * j + i];
    for (int i = 0; i < 3; ++i) q.t[i] = -(q.R[3 * i] * p.t[0] + q.R[3 * i + 1] * p.t[1] + q.R[3 * i + 2] * p.t[2]);
    return q;
}

std::string label(const std::vector<std::string>& files, size_t k)
{
    return "camera " + std::to_string(k) + " (" + files[k] + ")";
}

class RigSolver {
public:
    RigSolver(const std::vector<std::string>& files, const std::vector<Observations>& obs, const RigOptions& o)
        : files_(files), obs_(obs), options_(o), spatial_(o.calibration.cost == CostKind::spatial), callback_({})
    {
    }
    RigResult run();

private:
    void check_input() const;
    void calibrate_alone();
    std::vector<RigLink> links();
    void start_set_poses();
    void make_problem();
    void add_views();
    bool evaluates(size_t k, size_t j, size_t i, double* reprojection_px);
    void set_active(size_t k, size_t j, size_t i, bool on);
    void add_view(size_t k, size_t j);
    void drop_view(size_t k, size_t j);
    size_t active_corners() const;
    ceres::Solver::Options solver_options();
    double solve();
    int select_corners(bool outliers);
    void covariance(double final_cost);
    void finish();
    void finish_camera(size_t k);

    const std::vector<std::string>& files_;
    const std::vector<Observations>& obs_;
    const RigOptions& options_;
    const bool spatial_;
    RigResult res_;
    std::map<std::string, size_t> set_index_;
    std::vector<std::vector<size_t>> view_set_;  // [camera][view] -> set
    // per camera: layout, intrinsics block, its state, spatial scale, pose
    std::vector<IntrinsicLayout> layout_;
    std::vector<int> n_, block_;
    std::vector<std::vector<double>> x_;
    std::vector<std::unique_ptr<SolverState>> state_;
    std::vector<double> scale_;
    std::vector<Pose6> camera_;
    std::vector<Pose6> set_;
    std::vector<bool> set_started_;   // has a start pose
    std::vector<int> set_views_;      // views of it in the problem
    std::vector<size_t> set_corners_; // its corners evaluated in finish()
    ValidRadiusCallback callback_;
    std::unique_ptr<ceres::LossFunction> loss_;
    std::unique_ptr<ceres::Problem> problem_;
    std::vector<std::vector<std::vector<ceres::ResidualBlockId>>> active_;  // [camera][view][corner]
    std::vector<std::vector<bool>> view_in_;
    size_t rejected_ = 0;
};

void RigSolver::check_input() const
{
    const size_t N = obs_.size();
    if (N < 2 || files_.size() != N)
        throw std::invalid_argument("calibrate --rig: at least 2 cameras' observations needed, " +
                                    std::to_string(N) + " given");
    if (options_.rig_frame < 0 || options_.rig_frame >= (int)N)
        throw std::invalid_argument("--rig-frame " + std::to_string(options_.rig_frame) + ": the rig has cameras 0.." +
                                    std::to_string(N - 1));
    for (size_t k = 0; k < N; ++k) {
        std::map<std::string, size_t> seen;
        for (const View& v : obs_[k].views)
            if (++seen[v.name] == 2)
                throw std::runtime_error(files_[k] + ": set '" + v.name +
                                         "' is named by two views; a set is one chart placement, seen once per camera");
    }
}

// Each camera alone, options_.threads at a time: each calibrate() is
// independent and writes only its own slot. The first camera (in order)
// that fails is the error, as if they ran one after the other; the cameras
// after a failed one are not started.
void RigSolver::calibrate_alone()
{
    const size_t N = obs_.size();
    res_.cameras.resize(N);
    std::vector<std::exception_ptr> failure(N);
    std::atomic<size_t> next{0}, first_failed{N};
    auto work = [&] {
        for (size_t k; (k = next++) < N && k < first_failed;) {
            try {
                res_.cameras[k].alone = calibrate(obs_[k], options_.calibration);
            } catch (...) {
                failure[k] = std::current_exception();
                // first_failed = min(first_failed, k)
                for (size_t f = first_failed; k < f && !first_failed.compare_exchange_weak(f, k);) {
                }
            }
        }
    };
    const int hardware = std::max(1, (int)std::thread::hardware_concurrency());
    const int wanted = options_.calibration.progress ? 1 : options_.threads > 0 ? options_.threads : hardware;
    std::vector<std::thread> pool;
    for (int t = 1; t < std::min<int>(wanted, (int)N); ++t) pool.emplace_back(work);
    work();
    for (std::thread& t : pool) t.join();
    for (size_t k = 0; k < N; ++k) {
        res_.cameras[k].file = files_[k];
        if (!failure[k]) continue;
        try {
            std::rethrow_exception(failure[k]);
        } catch (const std::runtime_error& e) {
            throw std::runtime_error(label(files_, k) + " cannot be calibrated alone: " + e.what());
        }
    }
}

// Every pair of cameras that share sets (both used the set alone), with the
// consensus of the sets' estimates of their relative pose.
std::vector<RigLink> RigSolver::links()
{
    std::vector<RigLink> out;
    for (size_t a = 0; a < obs_.size(); ++a)
        for (size_t b = a + 1; b < obs_.size(); ++b) {
            const CalibrationResult &A = res_.cameras[a].alone, &B = res_.cameras[b].alone;
            std::map<size_t, size_t> in_a;  // set -> view of a
            for (size_t j = 0; j < obs_[a].views.size(); ++j)
                if (A.view_used[j]) in_a[view_set_[a][j]] = j;
            std::vector<Pose> estimates;
            for (size_t j = 0; j < obs_[b].views.size(); ++j) {
                auto it = in_a.find(view_set_[b][j]);
                if (B.view_used[j] && it != in_a.end()) estimates.push_back(relative_pose(A.poses[it->second], B.poses[j]));
            }
            if (estimates.empty()) continue;
            RigLink l{(int)a, (int)b, estimates.size(), {}};
            size_t agreeing = 0;
            l.b_in_a = pose_consensus(estimates, 1.0, 0.005, &agreeing);
            if (2 * agreeing < estimates.size())
                res_.warnings.push_back("cameras " + std::to_string(a) + " and " + std::to_string(b) + ": only " +
                                        std::to_string(agreeing) + " of " + std::to_string(estimates.size()) +
                                        " shared sets agree on their relative pose");
            out.push_back(l);
        }
    return out;
}

// Each set's chart -> rig start: its pose in the camera that saw it with the
// most corners (and used it alone), carried into the rig frame.
void RigSolver::start_set_poses()
{
    const size_t S = res_.sets.size();
    set_.assign(S, Pose6{});
    set_started_.assign(S, false);
    set_views_.assign(S, 0);
    std::vector<size_t> most(S, 0);
    for (size_t k = 0; k < obs_.size(); ++k) {
        const CalibrationResult& alone = res_.cameras[k].alone;
        for (size_t j = 0; j < obs_[k].views.size(); ++j) {
            const size_t s = view_set_[k][j], corners = obs_[k].views[j].corners.size();
            if (!alone.view_used[j] || corners <= most[s]) continue;
            most[s] = corners;
            set_[s] = pose6_of(compose(pose_of(camera_[k]), alone.poses[j]));
            set_started_[s] = true;
        }
    }
}

// The problem, the loss, each camera's intrinsics (from its calibration
// alone, padding held constant) and pose (the rig frame's held constant).
void RigSolver::make_problem()
{
    const size_t N = obs_.size();
    ceres::Problem::Options po;
    po.evaluation_callback = &callback_;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.enable_fast_removal = true;
    problem_.reset(new ceres::Problem(po));
    const CalibrationOptions& o = options_.calibration;
    if (o.loss == LossKind::huber) loss_.reset(new ceres::HuberLoss(o.loss_scale));
    if (o.loss == LossKind::cauchy) loss_.reset(new ceres::CauchyLoss(o.loss_scale));
    layout_.resize(N), n_.resize(N), block_.resize(N), x_.resize(N), state_.resize(N), scale_.resize(N);
    for (size_t k = 0; k < N; ++k) {
        const CalibrationResult& alone = res_.cameras[k].alone;
        layout_[k] = alone.layout;
        n_[k] = layout_[k].size();
        block_[k] = block_size_for(n_[k]);
        x_[k].assign(block_[k], 0.0);
        std::copy(alone.parameter_values.begin(), alone.parameter_values.end(), x_[k].begin());
        state_[k].reset(new SolverState{&layout_[k], x_[k].data(), 2.0 * layout_[k].rho_ref, 0});
        state_[k]->update();
        callback_.add(state_[k].get());
        hold_padding(*problem_, x_[k].data(), n_[k], block_[k]);
        problem_->AddParameterBlock(camera_[k].data(), 6);
        if ((int)k == options_.rig_frame) problem_->SetParameterBlockConstant(camera_[k].data());
        if (spatial_)
            scale_[k] = spatial_scale(obs_[k], alone.view_used, x_[k].data(),
                                      [&](size_t j, const Corner& c, double P[3]) {
                                          alone.poses[j].chart_to_camera(c.X, c.Y, P);
                                      });
    }
}

// Each view of a set with a start pose, with every corner that can be
// evaluated at the start, if it has at least 4 of them.
void RigSolver::add_views()
{
    const size_t N = obs_.size();
    active_.resize(N);
    view_in_.resize(N);
    size_t left_out = 0;
    for (size_t k = 0; k < N; ++k) {
        const size_t J = obs_[k].views.size();
        active_[k].resize(J);
        view_in_[k].assign(J, false);
        for (size_t j = 0; j < J; ++j) {
            active_[k][j].assign(obs_[k].views[j].corners.size(), nullptr);
            if (!set_started_[view_set_[k][j]]) continue;
            std::vector<size_t> good;
            for (size_t i = 0; i < active_[k][j].size(); ++i)
                if (evaluates(k, j, i, nullptr)) good.push_back(i);
            left_out += active_[k][j].size() - good.size();
            if (good.size() < 4) continue;
            add_view(k, j);
            for (size_t i : good) set_active(k, j, i, true);
        }
        if (std::count(view_in_[k].begin(), view_in_[k].end(), true) == 0)
            throw std::runtime_error(label(files_, k) + ": none of its views can be placed in the rig");
    }
    if (left_out)
        res_.warnings.push_back(std::to_string(left_out) +
                                " corners outside the start's valid radius (or of views not placed) left out at first");
}

// Can corner i of camera k's view j be evaluated (by the chosen cost) at the
// current parameters? reprojection_px: its reprojection error.
bool RigSolver::evaluates(size_t k, size_t j, size_t i, double* reprojection_px)
{
    const Corner& c = obs_[k].views[j].corners[i];
    const double *camera = camera_[k].data(), *set = set_[view_set_[k][j]].data();
    double P[3], r[2];
    if (spatial_ && !RigSpatialCost{state_[k].get(), c, scale_[k]}(x_[k].data(), camera, set, r)) return false;
    chart_to_rig_camera(camera, set, c.X, c.Y, P);
    if (!PointReprojection{state_[k].get(), c, -1.0}(x_[k].data(), P, r)) return false;
    if (!std::isfinite(r[0]) || !std::isfinite(r[1])) return false;
    if (reprojection_px) *reprojection_px = std::hypot(r[0], r[1]);
    return true;
}

void RigSolver::set_active(size_t k, size_t j, size_t i, bool on)
{
    ceres::ResidualBlockId& id = active_[k][j][i];
    if (on == (id != nullptr)) return;
    if (!on) {
        problem_->RemoveResidualBlock(id);
        id = nullptr;
        return;
    }
    const Corner& c = obs_[k].views[j].corners[i];
    const SolverState* state = state_[k].get();
    ceres::CostFunction* f =
        spatial_ ? make_cost<6, 6>(block_[k], RigSpatialCost{state, c, scale_[k]})
                 : make_rig_reprojection(block_[k], {state, c, std::hypot(c.u - x_[k][0], c.v - x_[k][1])});
    id = problem_->AddResidualBlock(f, loss_.get(), x_[k].data(), camera_[k].data(), set_[view_set_[k][j]].data());
}

void RigSolver::add_view(size_t k, size_t j)
{
    const size_t s = view_set_[k][j];
    if (set_views_[s]++ == 0) problem_->AddParameterBlock(set_[s].data(), 6);
    view_in_[k][j] = true;
}

void RigSolver::drop_view(size_t k, size_t j)
{
    for (size_t i = 0; i < active_[k][j].size(); ++i) set_active(k, j, i, false);
    const size_t s = view_set_[k][j];
    if (--set_views_[s] == 0) problem_->RemoveParameterBlock(set_[s].data());
    view_in_[k][j] = false;
}

size_t RigSolver::active_corners() const
{
    size_t n = 0;
    for (const auto& camera : active_)
        for (const auto& v : camera)
            n += (size_t)std::count_if(v.begin(), v.end(), [](auto id) { return id != nullptr; });
    return n;
}

// Levenberg-Marquardt; the set poses eliminated first (group 0), leaving
// the cameras' poses and intrinsics (group 1): DENSE_SCHUR while that system
// is small, SPARSE_SCHUR beyond (on 16 cameras, 320 unknowns, the two take
// the same time; ITERATIVE_SCHUR with SCHUR_JACOBI takes 7x as long).
ceres::Solver::Options RigSolver::solver_options()
{
    ceres::Solver::Options so;
    so.linear_solver_ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (size_t s = 0; s < set_.size(); ++s)
        if (set_views_[s]) so.linear_solver_ordering->AddElementToGroup(set_[s].data(), 0);
    int reduced = 0;
    for (size_t k = 0; k < obs_.size(); ++k) {
        so.linear_solver_ordering->AddElementToGroup(x_[k].data(), 1);
        so.linear_solver_ordering->AddElementToGroup(camera_[k].data(), 1);
        reduced += n_[k] + 6;
    }
    const bool sparse = reduced > 400 && ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE);
    so.linear_solver_type = sparse ? ceres::SPARSE_SCHUR : ceres::DENSE_SCHUR;
    set_levenberg_marquardt(so);
    // The start is every camera's own optimum, near the joint one: nearly
    // Gauss-Newton steps from the first iteration (Ceres's default radius,
    // 1e4, grows 3x per step and took 10 iterations where 4 do).
    so.initial_trust_region_radius = 1e7;
    return so;
}

double RigSolver::solve()
{
    const ceres::Solver::Options so = solver_options();
    ceres::Solver::Summary summary;
    ceres::Solve(so, problem_.get(), &summary);
    res_.iterations += (int)summary.iterations.size() - 1;
    if (!summary.IsSolutionUsable())
        throw std::runtime_error("calibrate --rig: the solver failed: " + summary.message);
    if (summary.termination_type == ceres::NO_CONVERGENCE)
        res_.warnings.push_back("no convergence in " + std::to_string(so.max_num_iterations) + " iterations");
    for (auto& s : state_) s->update();  // the last evaluation may have been a rejected step
    return summary.final_cost;
}

// As calibrate(): every corner of a view in the problem that can be
// evaluated (and, with outlier rejection, reprojects within outlier_px) is
// in, the others out; a view left with fewer than 4 is dropped. Returns how
// many corners and views changed.
int RigSolver::select_corners(bool outliers)
{
    int changed = 0;
    size_t rejected = 0;
    const double limit = options_.calibration.outlier_px;
    for (size_t k = 0; k < obs_.size(); ++k) {
        for (size_t j = 0; j < obs_[k].views.size(); ++j) {
            if (!view_in_[k][j]) continue;
            std::vector<bool> want(active_[k][j].size());
            size_t kept = 0;
            for (size_t i = 0; i < want.size(); ++i) {
                double e = 0;
                want[i] = evaluates(k, j, i, &e) && !(outliers && e > limit);
                if (outliers && !want[i]) ++rejected;
                kept += want[i];
            }
            if (kept < 4) {
                drop_view(k, j);
                res_.warnings.push_back(label(files_, k) + ": view '" + obs_[k].views[j].name +
                                        "' dropped: fewer than 4 usable corners");
                ++changed;
                continue;
            }
            for (size_t i = 0; i < want.size(); ++i)
                if (want[i] != (active_[k][j][i] != nullptr)) set_active(k, j, i, want[i]), ++changed;
        }
        if (std::count(view_in_[k].begin(), view_in_[k].end(), true) == 0)
            throw std::runtime_error(label(files_, k) + ": no usable view left in the rig");
    }
    if (outliers) rejected_ = rejected;
    return changed;
}

// The normal matrix J^T J of the problem over `blocks` (tangent columns, in
// that order; the blocks left out held constant), with the loss applied as
// Ceres applies it.
Eigen::SparseMatrix<double> normal_matrix(ceres::Problem& problem, const std::vector<double*>& blocks)
{
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks = blocks;
    eo.num_threads = std::max(1, (int)std::thread::hardware_concurrency());
    ceres::CRSMatrix crs;
    if (!problem.Evaluate(eo, nullptr, nullptr, nullptr, &crs))
        throw std::runtime_error("calibrate --rig: the Jacobian could not be evaluated at the solution");
    // Ceres's compressed rows as they are (no copy): a row-major sparse matrix.
    const Eigen::Map<const Eigen::SparseMatrix<double, Eigen::RowMajor, int>> J(
        crs.num_rows, crs.num_cols, (int)crs.values.size(), crs.rows.data(), crs.cols.data(), crs.values.data());
    return Eigen::SparseMatrix<double>(J.transpose() * J);
}

// The camera poses' uncertainty: the inverse of the normal matrix over every
// free block (the intrinsics and set poses marginalised out) times the
// residual variance 2 cost / (m - n), as calibrate() does for the
// intrinsics. The matrix is scaled to unit diagonal first (its columns span
// p1 ~ 1e-6 to c1 ~ 1e3) and factored by a sparse LDL^T: the sets couple only
// the cameras that see them, so this stays fast for many sets (Ceres's
// SPARSE_QR covariance took seconds and declared 16 cameras rank-deficient).
void RigSolver::covariance(double final_cost)
{
    std::vector<double*> blocks;
    std::vector<int> column(obs_.size(), -1);  // first column of each camera's pose
    int columns = 0;
    for (size_t k = 0; k < obs_.size(); ++k) {
        blocks.push_back(x_[k].data()), columns += n_[k];
        if ((int)k == options_.rig_frame) continue;
        blocks.push_back(camera_[k].data()), column[k] = columns, columns += 6;
    }
    for (size_t s = 0; s < set_.size(); ++s)
        if (set_views_[s]) blocks.push_back(set_[s].data()), columns += 6;
    const double dof = 2.0 * (double)active_corners() - columns;
    Eigen::SparseMatrix<double> H = normal_matrix(*problem_, blocks);
    Eigen::VectorXd scale = H.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
    H = scale.asDiagonal() * H * scale.asDiagonal();
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(H);
    const bool ok = dof > 0 && ldlt.info() == Eigen::Success && (ldlt.vectorD().array() > 1e-14).all();
    const double variance = ok ? 2.0 * final_cost / dof : 0.0;
    for (size_t k = 0; k < obs_.size(); ++k) {
        RigCameraResult& c = res_.cameras[k];
        if (column[k] < 0) continue;
        if (!ok) {
            std::fill(c.rotation_stddev_deg, c.rotation_stddev_deg + 3, std::nan(""));
            std::fill(c.translation_stddev_mm, c.translation_stddev_mm + 3, std::nan(""));
            continue;
        }
        for (int i = 0; i < 6; ++i) {
            const int col = column[k] + i;
            const Eigen::VectorXd e = Eigen::VectorXd::Unit(columns, col);
            const double var = ldlt.solve(e)(col) * scale(col) * scale(col) * variance;
            const double sd = std::sqrt(std::max(0.0, var));
            if (i < 3) c.rotation_stddev_deg[i] = sd * 180.0 / M_PI;
            else c.translation_stddev_mm[i - 3] = sd * 1000.0;
        }
    }
    if (!ok) res_.warnings.push_back("covariance of the camera poses not computed: the problem is (nearly) singular");
    for (auto& s : state_) s->update();
}

// Camera k in the array: its views' poses, errors and parameter file.
void RigSolver::finish_camera(size_t k)
{
    RigCameraResult& c = res_.cameras[k];
    CalibrationResult& r = c.array;
    const size_t J = obs_[k].views.size();
    r.layout = layout_[k];
    r.parameter_names = layout_[k].names();
    r.parameter_values.assign(x_[k].begin(), x_[k].begin() + n_[k]);
    r.poses.assign(J, Pose());
    r.view_used = view_in_[k];
    r.view_rms_px.assign(J, 0.0);
    const Intrinsics<double> model = layout_[k].unpack(x_[k].data(), state_[k]->rho_valid);
    double sum = 0, rho_data = 0;
    size_t count = 0;
    for (size_t j = 0; j < J; ++j) {
        if (!view_in_[k][j]) continue;
        r.poses[j] = compose(inverse(pose_of(camera_[k])), pose_of(set_[view_set_[k][j]]));
        double view_sum = 0;
        size_t view_count = 0;
        for (size_t i = 0; i < active_[k][j].size(); ++i) {
            if (!active_[k][j][i]) continue;
            const Corner& p = obs_[k].views[j].corners[i];
            const double uv[2] = {p.u, p.v};
            double e, xy[2];
            if (pixel_to_ideal(model, uv, xy)) rho_data = std::max(rho_data, std::hypot(xy[0], xy[1]));
            if (!evaluates(k, j, i, &e)) continue;
            view_sum += e * e, ++view_count;
            res_.sets[view_set_[k][j]].rms_px += e * e;  // a sum until finish() divides
            ++set_corners_[view_set_[k][j]];
        }
        if (view_count) r.view_rms_px[j] = std::sqrt(view_sum / (double)view_count);
        sum += view_sum, count += view_count;
        ++c.views;
    }
    c.corners = count;
    r.rms_px = count ? std::sqrt(sum / (double)count) : 0.0;
    r.params = layout_[k].to_params(x_[k].data(), (uint32_t)obs_[k].image_width, (uint32_t)obs_[k].image_height,
                                    1.02 * rho_data);
    c.pose = pose_of(camera_[k]);
    r.params.has_pose = 1;
    r.params.rig_index = (uint32_t)k;
    std::copy(c.pose.R.begin(), c.pose.R.end(), r.params.pose.rotation);
    std::copy(c.pose.t.begin(), c.pose.t.end(), r.params.pose.translation);
    axc_model m;
    check_axc(axc_model_init(&m, &r.params), label(files_, k) + ": the result is not a valid model");
}

void RigSolver::finish()
{
    set_corners_.assign(res_.sets.size(), 0);
    for (size_t k = 0; k < obs_.size(); ++k) finish_camera(k);
    for (size_t s = 0; s < res_.sets.size(); ++s) {
        RigSetResult& set = res_.sets[s];
        set.used = set_views_[s] > 0;
        set.cameras = set_views_[s];
        set.rms_px = set_corners_[s] ? std::sqrt(set.rms_px / (double)set_corners_[s]) : 0.0;
        if (set.used) set.pose = pose_of(set_[s]);
    }
}

RigResult RigSolver::run()
{
    const auto start = std::chrono::steady_clock::now();
    auto since = [](std::chrono::steady_clock::time_point t) {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
    };
    check_input();
    res_.rig_frame = options_.rig_frame;
    view_set_.resize(obs_.size());
    for (size_t k = 0; k < obs_.size(); ++k)
        for (const View& v : obs_[k].views) {
            auto it = set_index_.emplace(v.name, res_.sets.size()).first;
            if (it->second == res_.sets.size()) {
                res_.sets.emplace_back();
                res_.sets.back().name = v.name;
            }
            view_set_[k].push_back(it->second);
        }
    calibrate_alone();
    std::vector<std::string> labels;
    for (size_t k = 0; k < obs_.size(); ++k) labels.push_back(label(files_, k));
    const std::vector<Pose> to_rig = compose_rig((int)obs_.size(), options_.rig_frame, links(), labels);
    camera_.clear();
    for (size_t k = 0; k < obs_.size(); ++k)
        camera_.push_back((int)k == options_.rig_frame ? Pose6{} : pose6_of(to_rig[k]));
    start_set_poses();
    make_problem();
    add_views();
    const auto solve_start = std::chrono::steady_clock::now();
    double cost = solve();
    const bool outliers = options_.calibration.outlier_px > 0;
    for (int round = 0; round < 5 && select_corners(outliers) > 0; ++round) cost = solve();
    if (outliers) res_.outliers = rejected_;
    res_.solve_seconds = since(solve_start);
    const auto covariance_start = std::chrono::steady_clock::now();
    covariance(cost);
    res_.covariance_seconds = since(covariance_start);
    finish();
    res_.seconds = since(start);
    return res_;
}

}  // namespace

RigResult calibrate_rig(const std::vector<std::string>& files, const std::vector<Observations>& observations,
                        const RigOptions& options)
{
    return RigSolver(files, observations, options).run();
}

}  // namespace axcam
