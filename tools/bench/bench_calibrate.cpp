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
// Timings are printed, never checked: the program exits 0 whatever they are.
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <thread>
#include <vector>

#include "axcam.h"
#include "calib/calibrate.hpp"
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

}  // namespace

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
    const axcam::TruthLens& lens = s.truth.lens;

    size_t total_corners = 0, full_views = 0;
    const size_t board = (size_t)so.board_cols * (size_t)so.board_rows;
    std::vector<std::vector<double>> theta(obs.views.size());  // incidence of each observed pixel, deg
    for (size_t j = 0; j < obs.views.size(); ++j) {
        total_corners += obs.views[j].corners.size();
        full_views += obs.views[j].corners.size() == board;
        for (const axcam::Corner& c : obs.views[j].corners) {
            const double uv[2] = {c.u, c.v};
            double o[3], dir[3];
            theta[j].push_back(axcam::truth_unproject(lens, uv, o, dir) ? std::acos(std::min(1.0, dir[2])) * 180 / kPi
                                                                        : 1e9);
        }
    }
    std::printf("calibration benchmark: synth lens %s, %dx%d px, %zu views (%zu full, %zu partial), %zu corners, "
                "noise %.1f px, seed %llu\n",
                lens.name.c_str(), obs.image_width, obs.image_height, obs.views.size(), full_views,
                obs.views.size() - full_views, total_corners, so.noise_px, (unsigned long long)so.seed);

    // ---- Axcam ----
    axcam::CalibrationOptions co;
    co.model = "noncentral";
    co.dist_params = 6;
    co.shift_params = 2;
    co.sensor = "homography";
    axcam::CalibrationResult ax;
    double ax_best = 1e300;
    for (int r = 0; r < kReps; ++r) {
        const auto t0 = Clock::now();
        try {
            ax = axcam::calibrate(obs, co);
        } catch (const std::exception& e) {
            std::printf("axcam::calibrate failed: %s\n", e.what());
            return 0;
        }
        ax_best = std::min(ax_best, seconds_since(t0));
    }
    size_t ax_views = 0, ax_corners = 0;
    for (size_t j = 0; j < obs.views.size(); ++j)
        if (j < ax.view_used.size() && ax.view_used[j]) {
            ++ax_views;
            ax_corners += obs.views[j].corners.size();
        }
    const axcam::Evaluation ev = axcam::evaluate(ax.params, s.truth, obs, ax.poses);
    const AxcProjector axp(ax.params);
    const Accuracy ax88 = accuracy(axp, s, theta, kMaxCvDeg);
    Stats ax_near_all, ax_inf_all;
    for (const axcam::DepthStats& d : ev.prediction) {
        if (d.depth == "0.3") ax_near_all = from_eval(d.error_px);
        if (d.depth == "inf") ax_inf_all = from_eval(d.error_px);
    }

    // ---- OpenCV ----
    CvData cd;
    size_t dropped_angle_views = 0, dropped_angle_corners = 0;
    for (size_t j = 0; j < obs.views.size(); ++j) {
        std::vector<cv::Point3d> op;
        std::vector<cv::Point2d> ip;
        for (size_t i = 0; i < obs.views[j].corners.size(); ++i) {
            const axcam::Corner& c = obs.views[j].corners[i];
            if (!(theta[j][i] <= kMaxCvDeg)) continue;
            op.emplace_back(c.X, c.Y, 0.0);
            ip.emplace_back(c.u, c.v);
        }
        dropped_angle_corners += obs.views[j].corners.size() - ip.size();
        if ((int)ip.size() < kMinCvCorners) {
            ++dropped_angle_views;
            dropped_angle_corners += ip.size();
            continue;
        }
        cd.view.push_back((int)j);
        cd.object.push_back(op);
        cd.image.push_back(ip);
    }
    const double theta_max = lens.theta_rad.back();
    const double f0 = lens.image_circle_px / theta_max;
    const cv::Matx33d K0(f0, 0, (obs.image_width - 1) / 2.0, 0, f0, (obs.image_height - 1) / 2.0, 0, 0, 1);
    int flags = cv::fisheye::CALIB_RECOMPUTE_EXTRINSIC | cv::fisheye::CALIB_FIX_SKEW |
                cv::fisheye::CALIB_USE_INTRINSIC_GUESS;
    std::vector<int> rejected;
    CvRun cvr;
    bool cv_ok = false;
    std::string cv_error;
    while (cd.view.size() >= 3) {
        try {
            cvr = cv_calibrate(cd, K0, flags);
            cv_ok = true;
            break;
        } catch (const cv::Exception& e) {
            const int k = rejected_array(e);
            if (k >= 0 && k < (int)cd.view.size()) {
                rejected.push_back(cd.view[(size_t)k]);
                cd.erase((size_t)k);
            } else if (!(flags & cv::fisheye::CALIB_CHECK_COND)) {
                flags |= cv::fisheye::CALIB_CHECK_COND;  // let OpenCV name the view it cannot use
            } else {
                cv_error = e.what();
                break;
            }
        }
    }
    double cv_best = 1e300;
    Accuracy cv88;
    if (cv_ok) {
        for (int r = 0; r < kReps; ++r) {
            const auto t0 = Clock::now();
            cvr = cv_calibrate(cd, K0, flags);
            cv_best = std::min(cv_best, seconds_since(t0));
        }
        CvProjector cvp;
        cvp.K = cvr.K;
        cvp.D = cvr.D;
        cv88 = accuracy(cvp, s, theta, kMaxCvDeg);
    }

    // ---- report ----
    std::printf("\nAxcam : axcam::calibrate model %s (dist %d, shift %d, sensor %s), linear init + Ceres LM, "
                "%d Ceres thread(s); used %zu/%zu views, %zu corners; %d iterations\n",
                co.model.c_str(), co.dist_params, co.shift_params, co.sensor.c_str(),
                std::max(1, (int)std::thread::hardware_concurrency()), ax_views, obs.views.size(), ax_corners,
                ax.iterations);
    for (const std::string& w : ax.warnings) std::printf("        warning: %s\n", w.c_str());
    if (cv_ok) {
        std::printf("OpenCV: cv::fisheye::calibrate %s (1 thread), flags RECOMPUTE_EXTRINSIC|FIX_SKEW|"
                    "USE_INTRINSIC_GUESS%s, K0 f=%.1f c=(%.1f, %.1f); used %zu/%zu views, %zu corners "
                    "(incidence <= %.0f deg; dropped %zu corners, %zu views with < %d such corners, "
                    "%zu views rejected by OpenCV",
                    CV_VERSION, (flags & cv::fisheye::CALIB_CHECK_COND) ? "|CHECK_COND" : "", f0, K0(0, 2),
                    K0(1, 2), cd.view.size(), obs.views.size(), cd.corners(), kMaxCvDeg, dropped_angle_corners,
                    dropped_angle_views, kMinCvCorners, rejected.size());
        for (size_t k = 0; k < rejected.size(); ++k) std::printf("%s%d", k ? "," : ": ", rejected[k]);
        std::printf(")\n        fitted f=(%.2f, %.2f) c=(%.2f, %.2f) D=(%.5f, %.5f, %.5f, %.5f); RMS recomputed %.3f px "
                    "(true principal point (%.2f, %.2f))\n",
                    cvr.K(0, 0), cvr.K(1, 1), cvr.K(0, 2), cvr.K(1, 2), cvr.D[0], cvr.D[1], cvr.D[2], cvr.D[3],
                    cv_rms(cd, cvr), lens.cx, lens.cy);
    } else {
        std::printf("OpenCV: cv::fisheye::calibrate failed: %s\n", cv_error.c_str());
    }

    std::printf("\n%-34s %-24s %-24s\n", "", "Axcam", "OpenCV");
    char time_cv[32] = "-";
    if (cv_ok) std::snprintf(time_cv, sizeof time_cv, "%.3f", cv_best);
    std::printf("%-34s %-24.3f %-24s\n", "time, best of 3 (s)", ax_best, time_cv);
    if (cv_ok) std::printf("%-34s %-24.2f %-24s\n", "ratio Axcam/OpenCV (target <= 1)", ax_best / cv_best, "");
    char rms_cv[32] = "-";
    if (cv_ok) std::snprintf(rms_cv, sizeof rms_cv, "%.3f", cvr.rms);
    std::printf("%-34s %-24.3f %-24s\n", "RMS reprojection, own fit (px)", ax.rms_px, rms_cv);
    std::printf("%-34s %-24s %-24s\n", "true corners <=88 mean/max (px)", cell(ax88.corners).c_str(),
                cv_ok ? cell(cv88.corners).c_str() : "-");
    std::printf("%-34s %-24s %-24s\n", "true corners all mean/max (px)", cell(from_eval(ev.true_pose_px)).c_str(),
                "n/a (> 90 deg)");
    std::printf("%-34s %-24s %-24s\n", "held-out 0.3 m <=88 mean/max (px)", cell(ax88.near).c_str(),
                cv_ok ? cell(cv88.near).c_str() : "-");
    std::printf("%-34s %-24s %-24s\n", "held-out 0.3 m all mean/max (px)", cell(ax_near_all).c_str(), "n/a");
    std::printf("%-34s %-24s %-24s\n", "infinity <=88 mean/max (px)", cell(ax88.inf).c_str(),
                cv_ok ? cell(cv88.inf).c_str() : "-");
    std::printf("%-34s %-24s %-24s\n", "infinity all mean/max (px)", cell(ax_inf_all).c_str(), "n/a");
    std::printf("(points: true corners <=88: %d, all: %d; 0.3 m <=88: %d, all: %d; infinity <=88: %d, all: %d)\n",
                ax88.corners.count + ax88.corners.failed, ev.true_pose_px.count + ev.true_pose_px.failed,
                ax88.near.count + ax88.near.failed, ax_near_all.count + ax_near_all.failed,
                ax88.inf.count + ax88.inf.failed, ax_inf_all.count + ax_inf_all.failed);
    return 0;
}
