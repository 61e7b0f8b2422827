// tools/bench/bench_calibrate.cpp — chart calibration, Axcam vs OpenCV's
// cv::fisheye::calibrate (Kannala-Brandt), on one synthetic session. Built and
// run by `make bench` (tools/bench/bench.mk) after tools/bench/bench.cpp.
//
// Data: axcam::synthesize, lens "fisheye185" (185 deg, 1000 px image circle),
// 36 views of a 14x10 inner-corner board with 0.04 m squares, 0.3 px noise,
// seed 1 (about 4000 corners, half of the views partial).
//
// Axcam: axcam::calibrate, model "noncentral" (6 distortion terms, 2 shift
// terms, sensor homography), from its own linear initialisation, on every
// corner. Time: the whole call, best of 3.
//
// OpenCV: cv::fisheye::calibrate (single thread) on the same observations,
// restricted to corners within 88 deg incidence (Kannala-Brandt cannot map
// incidence >= 90 deg; the angle of each corner is that of its observed pixel
// under the true lens, axcam::truth_unproject), views with at least
// kMinCvCorners such corners; flags RECOMPUTE_EXTRINSIC | FIX_SKEW |
// USE_INTRINSIC_GUESS with K = [f 0 cx; 0 f cy] at the image centre,
// f = image circle radius / half field of view (equidistant guess), D = 0.
// Views OpenCV rejects (cv::Exception naming an input array, with
// CALIB_CHECK_COND) are dropped and the call repeated; the timed call (best
// of 3) is the final one on the accepted views.
//
// Accuracy, both on the same subsets (true lens = reference):
//   true corners  every observed corner's chart point at its TRUE pose,
//                 projected by the fitted model vs axcam::truth_project;
//   0.3 m, inf    held-out test points (synth) at 0.3 m and at infinity.
// "<=88" columns: points within 88 deg incidence (what OpenCV can represent),
// "all": every point (Axcam only; from axcam::evaluate).
//
// Then the spatial cost (25) against the reprojection cost (24) on the same
// session (bench_spatial_cost): the time of one residual's evaluation with its
// Jacobian (every used corner, at the reprojection fit, one thread, best of
// kReps), the whole calibrate() with each cost and with the spatial first
// stage (best of kReps, interleaved), and the accuracy of each (true corners
// at true poses, held-out views with re-fitted poses; axcam::evaluate).
//
// Timings are printed, never checked: the program exits 0 whatever they are.
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "axcam.h"
#include "calib/calibrate.hpp"
#include "calib/chart_costs.hpp"
#include "calib/model_selection.hpp"
#include "report/eval.hpp"
#include "core/session.hpp"
#include "sim/synth.hpp"
#include "sim/truth_lens.hpp"

namespace {

using Clock = std::chrono::steady_clock;

constexpr double kPi = 3.14159265358979323846;
constexpr double kMaxCvDeg = 88;   // incidence limit for OpenCV's corners / points
constexpr int kMinCvCorners = 15;  // views with fewer corners within the limit: dropped
constexpr int kReps = 3;

double seconds_since(Clock::time_point t0)
{
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

void apply_pose(const axcam::Pose& p, double X, double Y, double P[3])
{
    for (int i = 0; i < 3; ++i) P[i] = p.R[3 * i] * X + p.R[3 * i + 1] * Y + p.t[i];
}

double incidence_deg(double X, double Y, double Z) { return std::atan2(std::hypot(X, Y), Z) * 180 / kPi; }

struct Stats {
    double mean = 0, max = 0;
    int count = 0, failed = 0;
};

Stats stats(const std::vector<double>& v, int failed)
{
    Stats s;
    s.count = (int)v.size();
    s.failed = failed;
    for (double x : v) {
        s.mean += x;
        s.max = std::max(s.max, x);
    }
    if (!v.empty()) s.mean /= (double)v.size();
    return s;
}

// A fitted model as a function: 3D point (or direction) in the camera frame -> pixel.
struct Projector {
    virtual ~Projector() = default;
    virtual bool project(const double P[3], bool direction, double uv[2]) const = 0;
};

struct AxcProjector : Projector {
    axc_model m;
    explicit AxcProjector(const axc_params& p)
    {
        const int err = axc_model_init(&m, &p);
        if (err) {
            std::fprintf(stderr, "axc_model_init: %s\n", axc_strerror(err));
            std::exit(1);
        }
    }
    bool project(const double P[3], bool direction, double uv[2]) const override
    {
        const float Pf[3] = {(float)P[0], (float)P[1], (float)P[2]};
        float u[2];
        const int rc = direction ? axc_project_direction(&m, Pf, u, nullptr) : axc_project(&m, Pf, u, nullptr);
        uv[0] = u[0];
        uv[1] = u[1];
        return rc == AXC_OK;
    }
};

struct CvProjector : Projector {
    cv::Matx33d K;
    cv::Vec4d D;
    bool project(const double P[3], bool /*direction: central model, same*/, double uv[2]) const override
    {
        std::vector<cv::Point3d> in{cv::Point3d(P[0], P[1], P[2])};
        std::vector<cv::Point2d> out;
        cv::fisheye::projectPoints(in, out, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D);
        uv[0] = out[0].x;
        uv[1] = out[0].y;
        return std::isfinite(uv[0]) && std::isfinite(uv[1]);
    }
};

struct Accuracy {
    Stats corners, near, inf;  // true corners at true poses; held-out at 0.3 m; at infinity
};

// Errors against the true lens on points within max_deg incidence.
Accuracy accuracy(const Projector& f, const axcam::SynthResult& s, const std::vector<std::vector<double>>& theta_deg,
                  double max_deg)
{
    Accuracy a;
    std::vector<double> e;
    int failed = 0;
    for (size_t j = 0; j < s.observations.views.size(); ++j) {
        const auto& corners = s.observations.views[j].corners;
        for (size_t i = 0; i < corners.size(); ++i) {
            if (!(theta_deg[j][i] <= max_deg)) continue;
            double P[3], uv_true[2], uv[2];
            apply_pose(s.truth.poses[j], corners[i].X, corners[i].Y, P);
            if (!axcam::truth_project(s.truth.lens, P, false, uv_true)) continue;
            if (!f.project(P, false, uv)) ++failed;
            else e.push_back(std::hypot(uv[0] - uv_true[0], uv[1] - uv_true[1]));
        }
    }
    a.corners = stats(e, failed);
    for (int pass = 0; pass < 2; ++pass) {
        const bool inf = pass == 1;
        e.clear();
        failed = 0;
        for (const axcam::TestPoint& t : s.truth.test_points) {
            if (t.at_infinity != inf || (!inf && std::fabs(t.depth_m - 0.3) > 1e-9)) continue;
            if (!(incidence_deg(t.X, t.Y, t.Z) <= max_deg)) continue;
            const double P[3] = {t.X, t.Y, t.Z};
            double uv[2];
            if (!f.project(P, inf, uv)) ++failed;
            else e.push_back(std::hypot(uv[0] - t.u, uv[1] - t.v));
        }
        (inf ? a.inf : a.near) = stats(e, failed);
    }
    return a;
}

Stats from_eval(const axcam::ErrorStats& e) { return Stats{e.mean, e.max, e.count, e.failed}; }

std::string cell(const Stats& s)
{
    char b[64];
    if (s.count == 0) return "-";
    std::snprintf(b, sizeof b, "%.3f / %.3f", s.mean, s.max);
    std::string r = b;
    if (s.failed) r += " (" + std::to_string(s.failed) + " failed)";
    return r;
}

struct CvData {
    std::vector<int> view;  // index into observations.views
    std::vector<std::vector<cv::Point3d>> object;
    std::vector<std::vector<cv::Point2d>> image;
    size_t corners() const
    {
        size_t n = 0;
        for (const auto& v : image) n += v.size();
        return n;
    }
    void erase(size_t k)
    {
        view.erase(view.begin() + (long)k);
        object.erase(object.begin() + (long)k);
        image.erase(image.begin() + (long)k);
    }
};

struct CvRun {
    cv::Matx33d K;
    cv::Vec4d D;
    double rms = 0;
    std::vector<cv::Vec3d> rvecs, tvecs;
};

// sqrt(mean |pixel error|^2) of a fit at its own poses, recomputed here (checks
// the conventions used for the accuracy numbers).
double cv_rms(const CvData& d, const CvRun& r)
{
    double sum = 0;
    size_t n = 0;
    for (size_t k = 0; k < d.view.size(); ++k) {
        std::vector<cv::Point2d> uv;
        cv::fisheye::projectPoints(d.object[k], uv, r.rvecs[k], r.tvecs[k], r.K, r.D);
        for (size_t i = 0; i < uv.size(); ++i, ++n)
            sum += std::pow(uv[i].x - d.image[k][i].x, 2) + std::pow(uv[i].y - d.image[k][i].y, 2);
    }
    return n ? std::sqrt(sum / (double)n) : 0;
}

CvRun cv_calibrate(const CvData& d, const cv::Matx33d& K0, int flags)
{
    CvRun r;
    r.K = K0;
    r.D = cv::Vec4d(0, 0, 0, 0);
    const cv::TermCriteria term(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-12);
    r.rms = cv::fisheye::calibrate(d.object, d.image, cv::Size(0, 0), r.K, r.D, r.rvecs, r.tvecs, flags, term);
    return r;
}

// The view index OpenCV names in "... for input array N" (CALIB_CHECK_COND), or -1.
int rejected_array(const cv::Exception& e)
{
    const std::string m = e.what();
    const std::string key = "input array ";
    const size_t p = m.find(key);
    if (p == std::string::npos) return -1;
    return std::atoi(m.c_str() + p + key.size());
}

// Incidence of each observed corner under the true lens, deg (1e9: none).
std::vector<std::vector<double>> corner_incidence(const axcam::Observations& obs, const axcam::TruthLens& lens)
{
    std::vector<std::vector<double>> theta(obs.views.size());
    for (size_t j = 0; j < obs.views.size(); ++j)
        for (const axcam::Corner& c : obs.views[j].corners) {
            const double uv[2] = {c.u, c.v};
            double o[3], dir[3];
            theta[j].push_back(axcam::truth_unproject(lens, uv, o, dir) ? std::acos(std::min(1.0, dir[2])) * 180 / kPi
                                                                        : 1e9);
        }
    return theta;
}

struct AxcamRun {
    axcam::CalibrationOptions options;
    axcam::CalibrationResult result;
    double best_s = 1e300;
    size_t views = 0, corners = 0;
    axcam::Evaluation eval;
    Accuracy within;  // within kMaxCvDeg
    Stats near_all, inf_all;
};

// axcam::calibrate, best time of kReps, and its accuracy; false if it throws.
bool run_axcam(const axcam::SynthResult& s, const std::vector<std::vector<double>>& theta, AxcamRun& a)
{
    const axcam::Observations& obs = s.observations;
    a.options.model = axcam::ModelKind::noncentral;
    a.options.dist_params = 6;
    a.options.shift_params = 2;
    a.options.sensor = axcam::SensorKind::homography;
    for (int r = 0; r < kReps; ++r) {
        const auto t0 = Clock::now();
        try {
            a.result = axcam::calibrate(obs, a.options);
        } catch (const std::exception& e) {
            std::printf("axcam::calibrate failed: %s\n", e.what());
            return false;
        }
        a.best_s = std::min(a.best_s, seconds_since(t0));
    }
    for (size_t j = 0; j < obs.views.size(); ++j)
        if (j < a.result.view_used.size() && a.result.view_used[j]) {
            ++a.views;
            a.corners += obs.views[j].corners.size();
        }
    a.eval = axcam::evaluate(a.result.params, s.truth, obs, a.result.poses);
    a.within = accuracy(AxcProjector(a.result.params), s, theta, kMaxCvDeg);
    for (const axcam::DepthStats& d : a.eval.prediction) {
        if (d.depth == "0.3") a.near_all = from_eval(d.error_px);
        if (d.depth == "inf") a.inf_all = from_eval(d.error_px);
    }
    return true;
}

struct OpenCvRun {
    CvData data;
    size_t dropped_views = 0, dropped_corners = 0;  // beyond kMaxCvDeg
    double f0 = 0;
    cv::Matx33d K0;
    int flags = cv::fisheye::CALIB_RECOMPUTE_EXTRINSIC | cv::fisheye::CALIB_FIX_SKEW |
                cv::fisheye::CALIB_USE_INTRINSIC_GUESS;
    std::vector<int> rejected;  // views OpenCV named as unusable
    CvRun fit;
    bool ok = false;
    std::string error;
    double best_s = 1e300;
    Accuracy within;
};

// OpenCV's input: the corners within kMaxCvDeg, views with at least kMinCvCorners of them.
void cv_input(const axcam::Observations& obs, const std::vector<std::vector<double>>& theta, OpenCvRun& c)
{
    for (size_t j = 0; j < obs.views.size(); ++j) {
        std::vector<cv::Point3d> op;
        std::vector<cv::Point2d> ip;
        for (size_t i = 0; i < obs.views[j].corners.size(); ++i) {
            const axcam::Corner& k = obs.views[j].corners[i];
            if (!(theta[j][i] <= kMaxCvDeg)) continue;
            op.emplace_back(k.X, k.Y, 0.0);
            ip.emplace_back(k.u, k.v);
        }
        c.dropped_corners += obs.views[j].corners.size() - ip.size();
        if ((int)ip.size() < kMinCvCorners) {
            ++c.dropped_views;
            c.dropped_corners += ip.size();
            continue;
        }
        c.data.view.push_back((int)j);
        c.data.object.push_back(op);
        c.data.image.push_back(ip);
    }
}

// cv::fisheye::calibrate, dropping the views it names as unusable, then best
// time of kReps and its accuracy.
void run_opencv(const axcam::SynthResult& s, const std::vector<std::vector<double>>& theta, OpenCvRun& c)
{
    const axcam::Observations& obs = s.observations;
    const axcam::TruthLens& lens = s.truth.lens;
    cv_input(obs, theta, c);
    c.f0 = lens.image_circle_px / lens.theta_rad.back();
    c.K0 = cv::Matx33d(c.f0, 0, (obs.image_width - 1) / 2.0, 0, c.f0, (obs.image_height - 1) / 2.0, 0, 0, 1);
    while (c.data.view.size() >= 3) {
        try {
            c.fit = cv_calibrate(c.data, c.K0, c.flags);
            c.ok = true;
            break;
        } catch (const cv::Exception& e) {
            const int k = rejected_array(e);
            if (k >= 0 && k < (int)c.data.view.size()) {
                c.rejected.push_back(c.data.view[(size_t)k]);
                c.data.erase((size_t)k);
            } else if (!(c.flags & cv::fisheye::CALIB_CHECK_COND)) {
                c.flags |= cv::fisheye::CALIB_CHECK_COND;  // let OpenCV name the view it cannot use
            } else {
                c.error = e.what();
                break;
            }
        }
    }
    if (!c.ok) return;
    for (int r = 0; r < kReps; ++r) {
        const auto t0 = Clock::now();
        c.fit = cv_calibrate(c.data, c.K0, c.flags);
        c.best_s = std::min(c.best_s, seconds_since(t0));
    }
    CvProjector cvp;
    cvp.K = c.fit.K;
    cvp.D = c.fit.D;
    c.within = accuracy(cvp, s, theta, kMaxCvDeg);
}

// What each calibration used and fitted.
void print_runs(const axcam::SynthResult& s, const AxcamRun& a, const OpenCvRun& c)
{
    const axcam::Observations& obs = s.observations;
    std::printf("\nAxcam : axcam::calibrate model %s (dist %d, shift %d, sensor %s), linear init + Ceres LM, "
                "%d Ceres thread(s); used %zu/%zu views, %zu corners; %d iterations\n",
                axcam::to_string(a.options.model), a.options.dist_params, a.options.shift_params,
                axcam::to_string(a.options.sensor), std::max(1, (int)std::thread::hardware_concurrency()), a.views,
                obs.views.size(), a.corners, a.result.iterations);
    for (const std::string& w : a.result.warnings) std::printf("        warning: %s\n", w.c_str());
    if (!c.ok) {
        std::printf("OpenCV: cv::fisheye::calibrate failed: %s\n", c.error.c_str());
        return;
    }
    std::printf("OpenCV: cv::fisheye::calibrate %s (1 thread), flags RECOMPUTE_EXTRINSIC|FIX_SKEW|"
                "USE_INTRINSIC_GUESS%s, K0 f=%.1f c=(%.1f, %.1f); used %zu/%zu views, %zu corners "
                "(incidence <= %.0f deg; dropped %zu corners, %zu views with < %d such corners, "
                "%zu views rejected by OpenCV",
                CV_VERSION, (c.flags & cv::fisheye::CALIB_CHECK_COND) ? "|CHECK_COND" : "", c.f0, c.K0(0, 2),
                c.K0(1, 2), c.data.view.size(), obs.views.size(), c.data.corners(), kMaxCvDeg, c.dropped_corners,
                c.dropped_views, kMinCvCorners, c.rejected.size());
    for (size_t k = 0; k < c.rejected.size(); ++k) std::printf("%s%d", k ? "," : ": ", c.rejected[k]);
    const CvRun& f = c.fit;
    std::printf(")\n        fitted f=(%.2f, %.2f) c=(%.2f, %.2f) D=(%.5f, %.5f, %.5f, %.5f); RMS recomputed %.3f px "
                "(true principal point (%.2f, %.2f))\n",
                f.K(0, 0), f.K(1, 1), f.K(0, 2), f.K(1, 2), f.D[0], f.D[1], f.D[2], f.D[3], cv_rms(c.data, f),
                s.truth.lens.cx, s.truth.lens.cy);
}

// The side-by-side table: time, RMS, accuracy within kMaxCvDeg and over all.
void print_table(const AxcamRun& a, const OpenCvRun& c)
{
    std::printf("\n%-34s %-24s %-24s\n", "", "Axcam", "OpenCV");
    char time_cv[32] = "-";
    if (c.ok) std::snprintf(time_cv, sizeof time_cv, "%.3f", c.best_s);
    std::printf("%-34s %-24.3f %-24s\n", "time, best of 3 (s)", a.best_s, time_cv);
    if (c.ok) std::printf("%-34s %-24.2f %-24s\n", "ratio Axcam/OpenCV (target <= 1)", a.best_s / c.best_s, "");
    char rms_cv[32] = "-";
    if (c.ok) std::snprintf(rms_cv, sizeof rms_cv, "%.3f", c.fit.rms);
    std::printf("%-34s %-24.3f %-24s\n", "RMS reprojection, own fit (px)", a.result.rms_px, rms_cv);
    std::printf("%-34s %-24s %-24s\n", "true corners <=88 mean/max (px)", cell(a.within.corners).c_str(),
                c.ok ? cell(c.within.corners).c_str() : "-");
    std::printf("%-34s %-24s %-24s\n", "true corners all mean/max (px)", cell(from_eval(a.eval.true_pose_px)).c_str(),
                "n/a (> 90 deg)");
    std::printf("%-34s %-24s %-24s\n", "held-out 0.3 m <=88 mean/max (px)", cell(a.within.near).c_str(),
                c.ok ? cell(c.within.near).c_str() : "-");
    std::printf("%-34s %-24s %-24s\n", "held-out 0.3 m all mean/max (px)", cell(a.near_all).c_str(), "n/a");
    std::printf("%-34s %-24s %-24s\n", "infinity <=88 mean/max (px)", cell(a.within.inf).c_str(),
                c.ok ? cell(c.within.inf).c_str() : "-");
    std::printf("%-34s %-24s %-24s\n", "infinity all mean/max (px)", cell(a.inf_all).c_str(), "n/a");
    std::printf("(points: true corners <=88: %d, all: %d; 0.3 m <=88: %d, all: %d; infinity <=88: %d, all: %d)\n",
                a.within.corners.count + a.within.corners.failed,
                a.eval.true_pose_px.count + a.eval.true_pose_px.failed, a.within.near.count + a.within.near.failed,
                a.near_all.count + a.near_all.failed, a.within.inf.count + a.within.inf.failed,
                a.inf_all.count + a.inf_all.failed);
}

// Seconds per residual evaluation (value and Jacobians) of the costs made by
// make(corner, j) over every used corner, at intrinsics x and poses; best of kReps.
template <typename Make>
double seconds_per_residual(const axcam::Observations& obs, const axcam::CalibrationResult& r, std::vector<double>& x,
                            const std::vector<std::array<double, 6>>& poses, const Make& make)
{
    std::vector<std::unique_ptr<ceres::CostFunction>> costs;
    std::vector<size_t> view;
    for (size_t j = 0; j < obs.views.size(); ++j)
        if (r.view_used[j])
            for (const axcam::Corner& c : obs.views[j].corners) {
                costs.emplace_back(make(c));
                view.push_back(j);
            }
    std::vector<double> J0(2 * x.size()), J1(12);
    double best = 1e300, res[2];
    for (int rep = 0; rep < kReps; ++rep) {
        const auto t0 = Clock::now();
        for (size_t k = 0; k < costs.size(); ++k) {
            const double* p[2] = {x.data(), poses[view[k]].data()};
            double* J[2] = {J0.data(), J1.data()};
            costs[k]->Evaluate(p, res, J);
        }
        best = std::min(best, seconds_since(t0) / (double)costs.size());
    }
    return best;
}

// The per-residual time of (24) and (25), at the reprojection fit r.
void residual_times(const axcam::Observations& obs, const axcam::CalibrationResult& r, double& reprojection_s,
                    double& spatial_s)
{
    const axcam::IntrinsicLayout layout = r.layout;
    const int block = axcam::block_size_for(layout.size());
    std::vector<double> x(block, 0.0);
    std::copy(r.parameter_values.begin(), r.parameter_values.end(), x.begin());
    axcam::SolverState state;
    state.layout = &layout;
    state.intrinsics = x.data();
    state.rho_limit = 2 * layout.rho_ref;
    state.update();
    std::vector<std::array<double, 6>> poses(obs.views.size());
    for (size_t j = 0; j < obs.views.size(); ++j) {
        ceres::RotationMatrixToAngleAxis(ceres::RowMajorAdapter3x3((const double*)r.poses[j].R.data()),
                                         poses[j].data());
        std::copy(r.poses[j].t.begin(), r.poses[j].t.end(), poses[j].begin() + 3);
    }
    static const double identity[4] = {1, 0, 0, 1};
    reprojection_s = seconds_per_residual(obs, r, x, poses, [&](const axcam::Corner& c) {
        return axcam::make_cost<6>(block, axcam::ReprojectionCost{&state, c, std::hypot(c.u - x[0], c.v - x[1])});
    });
    spatial_s = seconds_per_residual(obs, r, x, poses, [&](const axcam::Corner& c) {
        return new axcam::SpatialCost(&state, c, identity, block);
    });
}

// (25) against (24) on the session s: per-residual and whole-solve times, accuracy.
void bench_spatial_cost(const axcam::SynthResult& s)
{
    const axcam::Observations& obs = s.observations;
    const char* names[3] = {"reprojection (24)", "spatial (25)", "spatial first stage"};
    axcam::CalibrationResult fit[3];
    double best[3] = {1e300, 1e300, 1e300};
    for (int rep = 0; rep < kReps; ++rep)
        for (int k = 0; k < 3; ++k) {
            axcam::CalibrationOptions o;
            o.cost = k == 1 ? axcam::CostKind::spatial : axcam::CostKind::reprojection;
            o.spatial_first_stage = k == 2;
            try {
                fit[k] = axcam::calibrate(obs, o);
            } catch (const std::exception& e) {
                std::printf("spatial cost bench: %s: %s\n", names[k], e.what());
                return;
            }
            best[k] = std::min(best[k], fit[k].seconds);
        }
    double reprojection_s = 0, spatial_s = 0;
    residual_times(obs, fit[0], reprojection_s, spatial_s);
    std::printf("\nSpatial cost (25) vs reprojection cost (24), same session, defaults (noncentral 6+2, "
                "homography), %d Ceres thread(s)\n",
                std::max(1, (int)std::thread::hardware_concurrency()));
    std::printf("per residual with Jacobians (1 thread): (24) %.3f us, (25) %.3f us, ratio (24)/(25) %.2f\n",
                reprojection_s * 1e6, spatial_s * 1e6, reprojection_s / spatial_s);
    std::printf("%-22s %-10s %-8s %-10s %-12s %-18s %-18s\n", "cost", "time (s)", "ratio", "iterations", "RMS (px)",
                "true corners", "held-out views");
    for (int k = 0; k < 3; ++k) {
        const axcam::Evaluation e = axcam::evaluate(fit[k].params, s.truth, obs, fit[k].poses, &fit[k].view_used);
        std::printf("%-22s %-10.3f %-8.2f %-10d %-12.4f %-18s %-18s\n", names[k], best[k], best[k] / best[0],
                    fit[k].iterations, fit[k].rms_px, cell(from_eval(e.true_pose_px)).c_str(),
                    cell(from_eval(e.heldout_refit_px)).c_str());
    }
    std::printf("(time: calibrate(), best of %d; ratio to (24); true corners at true poses and held-out views "
                "(poses re-fitted) mean / max px against the true lens)\n",
                kReps);
}

}  // namespace

// The whole default run of `axcam calibrate OBS.json -o CAM.axc`: the model
// search (all cores) and the chosen model's fit with its uncertainty, once
// (it takes seconds), against OpenCV's best-of-3 single fit above.
void print_default_run(const axcam::SynthResult& s, const OpenCvRun& c)
{
    const Clock::time_point t0 = Clock::now();
    axcam::ModelSelection m;
    axcam::CalibrationResult r;
    try {
        m = axcam::select_model(s.observations, axcam::SelectionOptions());
        axcam::WarmStart warm;
        r = axcam::calibrate(s.observations, axcam::chosen_options(m, axcam::CalibrationOptions(), &warm));
    } catch (const std::exception& e) {
        std::printf("\ndefault run (model search + final fit): failed: %s\n", e.what());
        return;
    }
    const double seconds = seconds_since(t0);
    const axcam::Evaluation e = axcam::evaluate(r.params, s.truth, s.observations, r.poses);
    std::printf("\ndefault run (model search + final fit, %u thread(s)): %s chosen of %zu candidates, "
                "%.2f s (search %.2f s); true corners mean/max %.3f / %.3f px\n",
                std::max(1u, std::thread::hardware_concurrency()), m.table[m.chosen].label.c_str(), m.table.size(),
                seconds, m.seconds, e.true_pose_px.mean, e.true_pose_px.max);
    if (c.ok)
        std::printf("ratio default run / OpenCV single fit (target <= 10): %.1f\n", seconds / c.best_s);
}

int main()
{
    cv::setNumThreads(1);

    axcam::SynthOptions so;  // defaults: fisheye185, 36 views, 0.3 px, seed 1, 14x10, 0.04 m
    so.lens = "fisheye185";
    so.views = 36;
    so.noise_px = 0.3;
    so.seed = 1;
    const axcam::SynthResult s = axcam::synthesize(so);
    const axcam::Observations& obs = s.observations;
    const std::vector<std::vector<double>> theta = corner_incidence(obs, s.truth.lens);

    size_t total_corners = 0, full_views = 0;
    const size_t board = (size_t)so.board_cols * (size_t)so.board_rows;
    for (const axcam::View& v : obs.views) {
        total_corners += v.corners.size();
        full_views += v.corners.size() == board;
    }
    std::printf("calibration benchmark: synth lens %s, %dx%d px, %zu views (%zu full, %zu partial), %zu corners, "
                "noise %.1f px, seed %llu\n",
                s.truth.lens.name.c_str(), obs.image_width, obs.image_height, obs.views.size(), full_views,
                obs.views.size() - full_views, total_corners, so.noise_px, (unsigned long long)so.seed);

    AxcamRun a;
    if (!run_axcam(s, theta, a)) return 0;
    OpenCvRun c;
    run_opencv(s, theta, c);
    print_runs(s, a, c);
    print_table(a, c);
    bench_spatial_cost(s);
    print_default_run(s, c);
    return 0;
}
