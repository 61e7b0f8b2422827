// calibrate.cpp — linear initialisation, then Levenberg-Marquardt (Ceres) over
// all intrinsics and every used view's pose (angle-axis + translation).
//
// Problem layout: one intrinsics block (IntrinsicLayout, padded to a
// compile-time size, the padding held constant), one 6-vector per view; one
// residual block of 2 per corner touching (intrinsics, pose). DENSE_SCHUR
// eliminates the poses, leaving a system the size of the intrinsics.
// The valid radius (first turning point of the incidence angle) is
// recomputed from the current f before every evaluation (an
// EvaluationCallback) and bounds the solver of (11) in every residual.
#include "calib/calibrate.hpp"
#include "core/errors.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>
#include <thread>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "calib/chart_costs.hpp"
#include "calib/distortion_centre.hpp"
#include "calib/gross_errors.hpp"
#include "calib/hb_calibration.hpp"
#include "calib/linear_init.hpp"
#include "calib/rcc_calibration.hpp"
#include "core/format.hpp"
#include "core/model_math.hpp"
#include "core/stats.hpp"

namespace axcam {

namespace {

IntrinsicLayout layout_for(const CalibrationOptions& o)
{
    check_options(o);
    auto bad = [](const std::string& why) { throw std::invalid_argument("calibrate: " + why); };
    IntrinsicLayout L;
    L.distortion_powers.clear();
    L.shift_powers.clear();
    if (o.model == ModelKind::ocam) {
        L.sensor_kind = AXC_SENSOR_AFFINE;
        L.distortion_powers = {0, 2, 3, 4};
        return L;
    }
    if (o.dist_params < 1 || 2 * (o.dist_params - 1) > AXC_POLY_MAX_DEGREE)
        bad("dist_params must be 1.." + std::to_string(AXC_POLY_MAX_DEGREE / 2 + 1));
    const int shift = o.model == ModelKind::noncentral ? o.shift_params : 0;
    if (shift < 0 || 2 * shift > AXC_POLY_MAX_DEGREE)
        bad("shift_params must be 0.." + std::to_string(AXC_POLY_MAX_DEGREE / 2));
    L.sensor_kind = o.sensor == SensorKind::affine ? AXC_SENSOR_AFFINE : AXC_SENSOR_HOMOGRAPHY;
    for (int k = 0; k < o.dist_params; ++k) L.distortion_powers.push_back(2 * k);
    for (int m = 1; m <= shift; ++m) L.shift_powers.push_back(2 * m);
    return L;
}

// p without what layout L lacks: the projective part for an affine sensor,
// the powers of f and g that L has not (their coefficients then read as 0).
axc_params restricted_to(axc_params p, const IntrinsicLayout& L)
{
    if (L.sensor_kind != AXC_SENSOR_HOMOGRAPHY) p.projective[0] = p.projective[1] = 0.0;
    auto keep = [](axc_radial_params& r, const std::vector<int>& powers) {
        uint32_t mask = 0;
        for (int k : powers) mask |= 1u << k;
        r.power_mask &= mask;
    };
    keep(p.distortion, L.distortion_powers);
    keep(p.viewpoint_shift, L.shift_powers);
    return p;
}

void check_observations(const Observations& obs)
{
    auto bad = [](const std::string& why) { throw std::runtime_error("calibrate: " + why); };
    if (obs.image_width < 1 || obs.image_width > AXC_MAX_IMAGE_SIZE || obs.image_height < 1 ||
        obs.image_height > AXC_MAX_IMAGE_SIZE)
        bad("image size " + std::to_string(obs.image_width) + "x" + std::to_string(obs.image_height) +
            " is not usable");
    size_t total = 0;
    double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    for (const View& v : obs.views)
        for (size_t i = 0; i < v.corners.size(); ++i) {
            const Corner& k = v.corners[i];
            if (!std::isfinite(k.X) || !std::isfinite(k.Y) || !std::isfinite(k.u) || !std::isfinite(k.v))
                bad("view '" + v.name + "' corner " + std::to_string(i) + " has a non-finite value");
            ++total;
            sx += k.X, sy += k.Y, sxx += k.X * k.X, syy += k.Y * k.Y, sxy += k.X * k.Y;
        }
    if (obs.views.size() < 3) bad(std::to_string(obs.views.size()) + " views, at least 3 needed");
    if (total < 6) bad(std::to_string(total) + " corners in all, at least 6 needed");
    // Chart points on one line: the 2x2 scatter matrix is singular.
    const double n = (double)total, cxx = sxx / n - sx * sx / (n * n), cyy = syy / n - sy * sy / (n * n),
                 cxy = sxy / n - sx * sy / (n * n);
    if (!(cxx * cyy - cxy * cxy > 1e-8 * (cxx + cyy) * (cxx + cyy)))
        bad("all corners are collinear on the chart");
}

class Progress : public ceres::IterationCallback {
public:
    Progress(size_t corners, const char* unit) : corners_(corners), unit_(unit) {}
    ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override
    {
        std::fprintf(stderr, "  iteration %3d  cost %.6e  rms %.4f %s  %s  %.2f s\n", s.iteration, s.cost,
                     std::sqrt(2 * s.cost / (double)corners_), unit_,
                     s.step_is_successful ? "step accepted" : "step rejected", s.cumulative_time_in_seconds);
        return ceres::SOLVER_CONTINUE;
    }

private:
    size_t corners_;
    const char* unit_;
};


// One calibration run: the parameters, the Ceres problem and which corners
// are in it.
class Calibrator {
public:
    Calibrator(const Observations& obs, const CalibrationOptions& options)
        : obs_(obs), options_(options), layout_(layout_for(options)),
          spatial_(options.cost == CostKind::spatial || options.spatial_first_stage),
          callback_({&state_})
    {
    }
    // initialise, solve (again while the set of corners changes), covariance, finish
    CalibrationResult run();

private:
    // the linear start, then the problem at it
    void initialise();
    HbOptions hb_options() const;
    void choose_centre();
    LinearInit linear_start() const;
    void start_from(const LinearInit& init);
    std::vector<bool> start_warm(const WarmStart& w);
    void set_start(const std::vector<double>& x, const std::vector<Pose>& poses);
    double spatial_scale(const std::vector<bool>& view_used, const double centre[2]) const;
    void make_problem();
    void add_views(const std::vector<bool>& view_used);
    // which corners and views are in the problem
    bool evaluates(size_t j, size_t i, double* reprojection_px, double residual[2] = nullptr);
    void set_active(size_t j, size_t i, bool on);
    const double* spatial_weight(size_t j, size_t i);
    double spatial_rounds();
    void drop_view(size_t j);
    size_t active_corners() const;
    size_t used_views() const { return (size_t)std::count(res_.view_used.begin(), res_.view_used.end(), true); }
    // the solves and the result
    ceres::Solver::Options solver_options();
    double solve(const char* what);
    bool robust() const { return !(options_.outlier_px > 0) && options_.drop_gross_errors; }
    std::vector<std::vector<double>> drop_scores(bool isolated, double* spacing_px);
    double drop_limit(const std::vector<std::vector<double>>& scores, double spacing_px);
    int select_corners();
    void covariance(double final_cost);
    void finish();

    const Observations& obs_;
    const CalibrationOptions& options_;
    IntrinsicLayout layout_;
    bool spatial_;                            // (25) in the problem; false after a spatial first stage
    int n_ = 0, block_ = 0;                   // free intrinsics, block size
    std::vector<double> x_;                   // intrinsics block
    std::vector<std::array<double, 6>> pose_; // angle-axis, translation
    SolverState state_;
    ValidRadiusCallback callback_;
    double spatial_scale_ = 1.0;
    std::vector<std::vector<std::array<double, 4>>> weight_;  // per corner: W of SpatialCost
    double stage_tolerance_ = 0, stage_radius_ = 0;           // > 0: a stage's own (spatial_rounds)
    double centre_[2] = {0, 0};               // distortion centre of the linear start
    std::unique_ptr<ceres::LossFunction> loss_;
    std::unique_ptr<ceres::Problem> problem_;
    std::vector<std::vector<ceres::ResidualBlockId>> active_;  // per corner; null: not in the problem
    size_t rejected_ = 0;                     // corners dropped at the last selection
    CalibrationResult res_;
};

// Tardif et al.'s HB, polynomial form, with the layout's powers.
HbOptions Calibrator::hb_options() const
{
    HbOptions o;
    o.noncentral = !layout_.shift_powers.empty();
    o.form = HbOptions::Form::polynomial;
    o.f_powers = layout_.distortion_powers;
    o.shift_powers = layout_.shift_powers;
    o.centre[0] = centre_[0];
    o.centre[1] = centre_[1];
    return o;
}

// The distortion centre of the linear start: given, searched, or the image's.
void Calibrator::choose_centre()
{
    centre_[0] = std::isfinite(options_.centre[0]) ? options_.centre[0] : 0.5 * (obs_.image_width - 1);
    centre_[1] = std::isfinite(options_.centre[1]) ? options_.centre[1] : 0.5 * (obs_.image_height - 1);
    if (!options_.search_centre) return;
    const Observations thin = thin_for_centre_search(obs_);
    CentreSearchOptions co;
    co.start[0] = centre_[0];
    co.start[1] = centre_[1];
    const CentreSearchResult r = find_distortion_centre(thin, hb_options(), co);
    centre_[0] = r.centre[0];
    centre_[1] = r.centre[1];
    res_.centre_search_seconds = r.seconds;
}

LinearInit Calibrator::linear_start() const
{
    if (options_.init == InitMethod::hb) return hb_to_linear_init(hb_calibrate(obs_, hb_options()));
    if (options_.init == InitMethod::rcc) {
        RccOptions o;
        o.centre[0] = centre_[0];
        o.centre[1] = centre_[1];
        return hb_to_linear_init(rcc_calibrate(obs_, o).circles, layout_.distortion_powers, layout_.shift_powers);
    }
    return linear_init(obs_, layout_.distortion_powers, layout_.shift_powers, 0, centre_);
}

// Linear init (or the warm start) -> starting parameters, the problem with
// every corner that can be evaluated there.
void Calibrator::initialise()
{
    std::vector<bool> view_used;
    if (options_.warm_start) {
        view_used = start_warm(*options_.warm_start);
    } else {
        choose_centre();
        const LinearInit init = linear_start();
        res_.warnings = init.warnings;
        start_from(init);
        view_used = init.view_used;
    }
    res_.linear_centre[0] = centre_[0];
    res_.linear_centre[1] = centre_[1];
    if (spatial_) spatial_scale_ = spatial_scale(view_used, centre_);
    make_problem();
    add_views(view_used);
}

// Intrinsics: c from the init, S = I, q = 0, f and g from the init; the
// poses from the init.
void Calibrator::start_from(const LinearInit& init)
{
    layout_.rho_ref = init.rho_ref;
    std::vector<double> x(layout_.size(), 0.0);
    x[0] = init.centre[0];
    x[1] = init.centre[1];
    if (layout_.sensor_kind != AXC_SENSOR_IDENTITY) x[2] = 1.0;
    std::copy(init.distortion.begin(), init.distortion.end(), x.begin() + layout_.sensor_size());
    std::copy(init.viewpoint_shift.begin(), init.viewpoint_shift.end(),
              x.begin() + layout_.sensor_size() + init.distortion.size());
    centre_[0] = init.centre[0];
    centre_[1] = init.centre[1];
    set_start(x, init.poses);
}

// The warm start mapped into this layout (at its rho_ref, so the shared
// coefficients are kept exactly); returns the views to use.
std::vector<bool> Calibrator::start_warm(const WarmStart& w)
{
    const size_t J = obs_.views.size();
    if (w.poses.size() != J || w.view_used.size() != J)
        throw std::invalid_argument("calibrate: the warm start has " + std::to_string(w.poses.size()) +
                                    " poses for " + std::to_string(J) + " views");
    layout_.rho_ref = w.params.rho_ref;
    centre_[0] = w.params.centre[0];
    centre_[1] = w.params.centre[1];
    set_start(layout_.pack(restricted_to(w.params, layout_)), w.poses);
    return w.view_used;
}

// The intrinsics block from x (this layout's free parameters), each view's
// pose as angle-axis and translation.
void Calibrator::set_start(const std::vector<double>& x, const std::vector<Pose>& poses)
{
    n_ = layout_.size();
    block_ = block_size_for(n_);
    x_.assign(block_, 0.0);
    std::copy(x.begin(), x.end(), x_.begin());
    pose_.resize(obs_.views.size());
    for (size_t j = 0; j < pose_.size(); ++j) {
        ceres::RotationMatrixToAngleAxis(ceres::RowMajorAdapter3x3(poses[j].R.data()), pose_[j].data());
        std::copy(poses[j].t.begin(), poses[j].t.end(), pose_[j].begin() + 3);
    }
    state_.layout = &layout_;
    state_.intrinsics = x_.data();
    state_.rho_limit = 2.0 * layout_.rho_ref;
    state_.update();
}

// The global px per metre, 1/d of (13), over the corners of the views the
// init used: the spatial weight's stand-in where it cannot be had.
double Calibrator::spatial_scale(const std::vector<bool>& view_used, const double centre[2]) const
{
    return axcam::spatial_scale(obs_, view_used, centre, [&](size_t j, const Corner& c, double P[3]) {
        chart_to_camera(pose_[j].data(), c.X, c.Y, P);
    });
}

// The problem with its valid-radius callback, the loss, and the intrinsics
// block (its padding held constant); no residuals yet.
void Calibrator::make_problem()
{
    ceres::Problem::Options po;
    po.evaluation_callback = &callback_;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.enable_fast_removal = true;
    problem_.reset(new ceres::Problem(po));
    if (options_.loss == LossKind::huber) loss_.reset(new ceres::HuberLoss(options_.loss_scale));
    if (options_.loss == LossKind::cauchy) loss_.reset(new ceres::CauchyLoss(options_.loss_scale));
    hold_padding(*problem_, x_.data(), n_, block_);
}

// Each view the init used, with every corner that can be evaluated at the
// start, if it has at least 4 of them.
void Calibrator::add_views(const std::vector<bool>& view_used)
{
    const size_t J = obs_.views.size();
    res_.view_used.assign(J, false);
    active_.resize(J);
    size_t left_out = 0;
    for (size_t j = 0; j < J; ++j) {
        active_[j].assign(obs_.views[j].corners.size(), nullptr);
        if (!view_used[j]) continue;
        std::vector<size_t> good;
        for (size_t i = 0; i < obs_.views[j].corners.size(); ++i)
            if (evaluates(j, i, nullptr)) good.push_back(i);
        left_out += obs_.views[j].corners.size() - good.size();
        if (good.size() < 4) {
            res_.warnings.push_back("view '" + obs_.views[j].name + "' skipped: fewer than 4 corners usable");
            continue;
        }
        problem_->AddParameterBlock(pose_[j].data(), 6);
        res_.view_used[j] = true;
        for (size_t i : good) set_active(j, i, true);
    }
    if (left_out)
        res_.warnings.push_back(std::to_string(left_out) +
                                " corners outside the initial model's valid radius left out at the start");
    if (used_views() < 3)
        throw std::runtime_error("calibrate: " + std::to_string(used_views()) + " usable views, at least 3 needed");
}

// Can corner i of view j be evaluated (by the chosen cost) at the current
// parameters? reprojection_px: its reprojection error, if it can be projected.
bool Calibrator::evaluates(size_t j, size_t i, double* reprojection_px, double residual[2])
{
    const Corner& c = obs_.views[j].corners[i];
    double r[2];
    if (spatial_) {
        const double identity[4] = {1, 0, 0, 1};
        const double* p[2] = {x_.data(), pose_[j].data()};
        if (!SpatialCost(&state_, c, identity, block_).Evaluate(p, r, nullptr)) return false;
        // the projection (a solve of (11) per corner) only where its error is asked for
        if (!reprojection_px) return std::isfinite(r[0]) && std::isfinite(r[1]);
    }
    if (!ReprojectionCost{&state_, c, -1.0}(x_.data(), pose_[j].data(), r)) return false;
    if (!std::isfinite(r[0]) || !std::isfinite(r[1])) return false;
    if (reprojection_px) *reprojection_px = std::hypot(r[0], r[1]);
    if (residual) residual[0] = r[0], residual[1] = r[1];
    return true;
}

void Calibrator::set_active(size_t j, size_t i, bool on)
{
    ceres::ResidualBlockId& id = active_[j][i];
    if (on == (id != nullptr)) return;
    if (!on) {
        problem_->RemoveResidualBlock(id);
        id = nullptr;
        return;
    }
    const Corner& c = obs_.views[j].corners[i];
    ceres::CostFunction* f =
        spatial_ ? new SpatialCost(&state_, c, spatial_weight(j, i), block_)
                 : make_cost<6>(block_, ReprojectionCost{&state_, c, std::hypot(c.u - x_[0], c.v - x_[1])});
    id = problem_->AddResidualBlock(f, loss_.get(), x_.data(), pose_[j].data());
}

// Corner i of view j's weight W at the current parameters (spatial_weight,
// chart_costs.hpp); where it cannot be had, the global px-per-metre factor.
const double* Calibrator::spatial_weight(size_t j, size_t i)
{
    if (weight_.empty()) {  // sized once: the costs keep pointers into it
        weight_.resize(obs_.views.size());
        for (size_t k = 0; k < weight_.size(); ++k) weight_[k].resize(obs_.views[k].corners.size());
    }
    std::array<double, 4>& W = weight_[j][i];
    if (!axcam::spatial_weight(&state_, obs_.views[j].corners[i], x_.data(), pose_[j].data(), block_, W.data()))
        W = {spatial_scale_, 0, 0, spatial_scale_};
    return W.data();
}

// The spatial cost (25), weighted: solved, then solved again with the
// weights at its solution. With spatial_first_stage: solved to a loose
// tolerance instead, then (24) from there.
double Calibrator::spatial_rounds()
{
    const bool first_stage = options_.spatial_first_stage;
    if (first_stage) stage_tolerance_ = 1e-6;  // the polish finishes it
    double cost = solve(first_stage ? "spatial first stage" : "Levenberg-Marquardt, spatial cost");
    stage_tolerance_ = 0;
    if (!first_stage) {
        for (size_t j = 0; j < active_.size(); ++j)
            for (size_t i = 0; i < active_[j].size(); ++i)
                if (active_[j][i]) spatial_weight(j, i);
        stage_radius_ = 1e8;  // from near the minimum: Gauss-Newton steps at once
        cost = solve("spatial cost, weights refreshed");
        stage_radius_ = 0;
        return cost;
    }
    std::vector<std::vector<bool>> was(active_.size());
    for (size_t j = 0; j < active_.size(); ++j)
        for (size_t i = 0; i < active_[j].size(); ++i) {
            was[j].push_back(active_[j][i] != nullptr);
            set_active(j, i, false);
        }
    spatial_ = false;
    for (size_t j = 0; j < active_.size(); ++j)
        for (size_t i = 0; i < active_[j].size(); ++i)
            if (was[j][i] && evaluates(j, i, nullptr)) set_active(j, i, true);
    stage_radius_ = 1e8;
    cost = solve("reprojection polish");
    stage_radius_ = 0;
    return cost;
}

void Calibrator::drop_view(size_t j)
{
    for (size_t i = 0; i < active_[j].size(); ++i) set_active(j, i, false);
    problem_->RemoveParameterBlock(pose_[j].data());
    res_.view_used[j] = false;
}

size_t Calibrator::active_corners() const
{
    size_t n = 0;
    for (const auto& v : active_) n += (size_t)std::count_if(v.begin(), v.end(), [](auto id) { return id != nullptr; });
    return n;
}

// Levenberg-Marquardt; DENSE_SCHUR with the used views' poses eliminated
// first (group 0), leaving the intrinsics (group 1).
ceres::Solver::Options Calibrator::solver_options()
{
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_SCHUR;
    so.linear_solver_ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (size_t j = 0; j < pose_.size(); ++j)
        if (res_.view_used[j]) so.linear_solver_ordering->AddElementToGroup(pose_[j].data(), 0);
    so.linear_solver_ordering->AddElementToGroup(x_.data(), 1);
    set_levenberg_marquardt(so);
    if (options_.threads > 0) so.num_threads = options_.threads;
    // Near the minimum (a warm start) or on request, the first step is
    // Gauss-Newton's: Ceres's default radius (1e4) takes ~10 growing steps
    // to get there (measured: the same minima, half the time).
    if (options_.warm_start || options_.gauss_newton_start) so.initial_trust_region_radius = 1e8;
    if (stage_tolerance_ > 0) so.function_tolerance = stage_tolerance_;  // spatial first stage
    if (stage_radius_ > 0) so.initial_trust_region_radius = stage_radius_;
    return so;
}

// One solve of the current problem; its final cost.
double Calibrator::solve(const char* what)
{
    ceres::Solver::Options so = solver_options();
    Progress progress(active_corners(), spatial_ ? "px-equivalent" : "px");
    if (options_.progress) {
        so.callbacks.push_back(&progress);
        std::fprintf(stderr, "calibrate: %s, %zu corners in %zu views, %d intrinsics\n", what, active_corners(),
                     used_views(), n_);
    }
    ceres::Solver::Summary summary;
    ceres::Solve(so, problem_.get(), &summary);
    res_.iterations += (int)summary.iterations.size() - 1;
    if (!summary.IsSolutionUsable()) throw std::runtime_error("calibrate: the solver failed: " + summary.message);
    if (summary.termination_type == ceres::NO_CONVERGENCE)
        res_.warnings.push_back(std::string(what) + ": no convergence in " + std::to_string(so.max_num_iterations) +
                                " iterations");
    state_.update();  // the last evaluation may have been a rejected step
    return summary.final_cost;
}

// Per used view and corner, what is compared with the drop limit: the
// reprojection error, or with `isolated` its part not shared with the
// neighbours (gross_errors.hpp); NaN where the corner cannot be evaluated.
// spacing_px: with `isolated`, the median grid spacing of the views.
std::vector<std::vector<double>> Calibrator::drop_scores(bool isolated, double* spacing_px)
{
    std::vector<std::vector<double>> scores(pose_.size());
    std::vector<double> spacing;
    for (size_t j = 0; j < pose_.size(); ++j) {
        if (!res_.view_used[j]) continue;
        std::vector<ChartResidual> view;
        std::vector<size_t> index;
        scores[j].assign(active_[j].size(), std::nan(""));
        for (size_t i = 0; i < active_[j].size(); ++i) {
            double e = 0, r[2];
            if (!evaluates(j, i, &e, r)) continue;
            scores[j][i] = e;
            const Corner& c = obs_.views[j].corners[i];
            view.push_back({c.X, c.Y, r[0], r[1], c.u, c.v});
            index.push_back(i);
        }
        if (!isolated) continue;
        if (view.size() >= 2) spacing.push_back(grid_spacing_px(view));
        const std::vector<double> d = isolated_residuals(view);
        for (size_t k = 0; k < d.size(); ++k) scores[j][index[k]] = d[k];
    }
    *spacing_px = quantile(spacing, 0.5);
    return scores;
}

// The score above which a corner is dropped: outlier_px if given; else, with
// drop_gross_errors, k sigma of the isolated residuals at the current fit
// (gross_errors.hpp, over every corner of the used views that can be
// evaluated, those already dropped included, so the scale does not shrink
// round by round); infinity for none. Throws if most corners are wrong
// (mostly_wrong): they are not to be dropped wholesale.
double Calibrator::drop_limit(const std::vector<std::vector<double>>& scores, double spacing_px)
{
    if (options_.outlier_px > 0) return res_.dropped_above_px = options_.outlier_px;
    if (!robust()) return std::numeric_limits<double>::infinity();
    std::vector<double> norms;
    for (const auto& view : scores)
        for (double d : view)
            if (std::isfinite(d)) norms.push_back(d);
    const GrossErrorThreshold t = gross_error_threshold(norms);
    res_.residual_sigma_px = t.sigma_px;
    res_.dropped_above_px = t.threshold_px;
    const std::string why = mostly_wrong(t, spacing_px);
    if (!why.empty())
        throw std::runtime_error("calibrate: " + why +
                                 "; --outliers PX drops the corners above PX px, --outliers none fits every corner");
    return t.threshold_px;
}

// After a solve: every corner of a used view that can be evaluated and
// scores within drop_limit() is in the problem, the others are not.
// Returns how many corners changed.
int Calibrator::select_corners()
{
    double spacing_px = 0;
    const std::vector<std::vector<double>> scores = drop_scores(robust(), &spacing_px);
    const double limit = drop_limit(scores, spacing_px);
    int changed = 0;
    size_t rejected = 0;
    res_.corner_dropped.assign(pose_.size(), {});
    for (size_t j = 0; j < pose_.size(); ++j) {
        res_.corner_dropped[j].assign(active_[j].size(), false);
        if (!res_.view_used[j]) continue;
        std::vector<bool> want(active_[j].size());
        size_t kept = 0;
        for (size_t i = 0; i < want.size(); ++i) {
            const bool evaluated = std::isfinite(scores[j][i]);
            res_.corner_dropped[j][i] = evaluated && scores[j][i] > limit;
            want[i] = evaluated && !res_.corner_dropped[j][i];
            rejected += res_.corner_dropped[j][i];
            kept += want[i];
        }
        if (kept < 4) {
            drop_view(j);
            res_.corner_dropped[j].assign(active_[j].size(), false);
            res_.warnings.push_back("view '" + obs_.views[j].name + "' dropped: fewer than 4 usable corners");
            ++changed;
            continue;
        }
        for (size_t i = 0; i < want.size(); ++i) {
            if (want[i] == (active_[j][i] != nullptr)) continue;
            set_active(j, i, want[i]);
            ++changed;
        }
    }
    if (used_views() < 3) throw std::runtime_error("calibrate: fewer than 3 usable views left");
    rejected_ = rejected;
    return changed;
}

// Uncertainty of the intrinsics: Ceres's covariance (which assumes residuals
// of unit variance) times the residual variance 2 cost / (m - n). SPARSE_QR
// first (fast); DENSE_SVD if it fails: it works on the Jacobian itself, so it
// resolves the wide spread of column scales (p1 ~ 1e-6 next to c1 ~ 1e3) down
// to a reciprocal condition number of 1e-24 on J^T J.
void Calibrator::covariance(double final_cost)
{
    res_.parameter_stddev.assign(n_, std::nan(""));
    const double dof = 2.0 * (double)active_corners() - n_ - 6.0 * (double)used_views();
    const std::vector<std::pair<const double*, const double*>> pairs{{x_.data(), x_.data()}};
    std::vector<double> C((size_t)block_ * block_);
    bool ok = false;
    for (ceres::CovarianceAlgorithmType algorithm : {ceres::SPARSE_QR, ceres::DENSE_SVD}) {
        if (ok || !(dof > 0)) break;
        ceres::Covariance::Options co;
        co.algorithm_type = algorithm;
        if (algorithm == ceres::DENSE_SVD) co.min_reciprocal_condition_number = 1e-24;
        co.num_threads = options_.threads > 0 ? options_.threads : std::max(1, (int)std::thread::hardware_concurrency());
        ceres::Covariance cov(co);
        ok = cov.Compute(pairs, problem_.get()) && cov.GetCovarianceBlock(x_.data(), x_.data(), C.data());
    }
    if (ok) {
        const double variance = 2.0 * final_cost / dof;
        for (int i = 0; i < n_; ++i)
            res_.parameter_stddev[i] = std::sqrt(std::max(0.0, C[(size_t)i * block_ + i] * variance));
        res_.parameter_covariance.assign((size_t)n_ * n_, 0.0);
        for (int i = 0; i < n_; ++i)
            for (int k = 0; k < n_; ++k)
                res_.parameter_covariance[(size_t)i * n_ + k] = C[(size_t)i * block_ + k] * variance;
    } else {
        res_.warnings.push_back("covariance of the intrinsics not computed: the problem is (nearly) singular");
    }
    state_.update();
}

// Poses, errors and the parameter file.
void Calibrator::finish()
{
    const size_t J = pose_.size();
    res_.layout = layout_;
    res_.parameter_names = layout_.names();
    res_.parameter_values.assign(x_.begin(), x_.begin() + n_);
    res_.poses.assign(J, Pose());
    res_.view_rms_px.assign(J, 0.0);
    double sum = 0, rho_data = 0;
    size_t count = 0;
    const Intrinsics<double> model = layout_.unpack(x_.data(), state_.rho_valid);
    for (size_t j = 0; j < J; ++j) {
        if (!res_.view_used[j]) continue;
        ceres::AngleAxisToRotationMatrix(pose_[j].data(), ceres::RowMajorAdapter3x3(res_.poses[j].R.data()));
        std::copy(pose_[j].begin() + 3, pose_[j].end(), res_.poses[j].t.begin());
        double view_sum = 0;
        size_t view_count = 0;
        for (size_t i = 0; i < active_[j].size(); ++i) {
            if (!active_[j][i]) continue;
            const Corner& c = obs_.views[j].corners[i];
            double e, xy[2];
            const double uv[2] = {c.u, c.v};
            if (pixel_to_ideal(model, uv, xy)) rho_data = std::max(rho_data, std::hypot(xy[0], xy[1]));
            if (!evaluates(j, i, &e)) continue;
            view_sum += e * e;
            ++view_count;
        }
        if (view_count) res_.view_rms_px[j] = std::sqrt(view_sum / (double)view_count);
        sum += view_sum;
        count += view_count;
    }
    res_.rms_px = count ? std::sqrt(sum / (double)count) : 0.0;

    // rho_max: 1.02 x the largest ideal-plane radius of any corner used; the
    // fitted polynomials are not trusted further out.
    res_.params = layout_.to_params(x_.data(), (uint32_t)obs_.image_width, (uint32_t)obs_.image_height,
                                    1.02 * rho_data);
    if (!res_.parameter_covariance.empty())
        res_.projection_uncertainty =
            projection_uncertainty(layout_, std::vector<double>(x_.begin(), x_.begin() + n_), state_.rho_valid,
                                   res_.parameter_covariance, obs_.image_width, obs_.image_height, rho_data);
    axc_model m;
    check_axc(axc_model_init(&m, &res_.params), "calibrate: the result is not a valid model");
    if (m.rho_valid < rho_data)
        res_.warnings.push_back("the fitted f turns back at rho = " + fmt("%.1f", m.rho_valid) +
                                " px, inside the data (" + fmt("%.1f", rho_data) +
                                " px): the runtime refuses pixels beyond it");
}

CalibrationResult Calibrator::run()
{
    const auto start = std::chrono::steady_clock::now();
    auto stage = [&](const char* what) {
        if (options_.progress)
            std::fprintf(stderr, "calibrate: %s done at %.3f s\n", what,
                         std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    };
    check_observations(obs_);
    initialise();
    stage("linear initialisation");
    if (!options_.refine) {  // the linear start as it is: no optimisation, no covariance
        res_.parameter_stddev.assign(n_, std::nan(""));
        finish();
        return res_;
    }
    double cost = spatial_ ? spatial_rounds() : solve("Levenberg-Marquardt");
    // Bring back corners that were outside the initial valid radius, drop
    // gross errors (or those above outlier_px); re-solve until the set of
    // corners settles.
    const bool outliers = options_.outlier_px > 0;
    for (int round = 0; round < 8 && select_corners() > 0; ++round)
        cost = solve(rejected_ ? "re-solve without gross errors" : "re-solve with every corner");
    if (outliers)
        res_.warnings.push_back(std::to_string(rejected_) + " corners with reprojection error above " +
                                fmt("%g", options_.outlier_px) + " px left out");
    stage("optimisation");
    if (options_.uncertainty) covariance(cost);  // model selection: folds skip it
    else res_.parameter_stddev.assign(n_, std::nan(""));
    stage("covariance");
    finish();
    return res_;
}

}  // namespace

WarmStart warm_start_of(const CalibrationResult& r) { return {r.params, r.poses, r.view_used}; }

CalibrationResult calibrate(const Observations& obs, const CalibrationOptions& options)
{
    const auto start = std::chrono::steady_clock::now();
    CalibrationResult res = Calibrator(obs, options).run();
    res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return res;
}

}  // namespace axcam
