// capture_advice.cpp — see capture_advice.hpp.
#include "calib/capture_advice.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>
#include <stdexcept>
#include <utility>

#include <Eigen/Dense>
#include <ceres/jet.h>

#include "core/format.hpp"

namespace axcam {

namespace {

using Mat = Eigen::MatrixXd;
constexpr int kPoseParams = 6;
using PoseJet = ceres::Jet<double, kMaxIntrinsics + kPoseParams>;
constexpr double kPi = 3.14159265358979323846;
const double kDepths[] = {0.3, 1.0, 0.0};  // 0: a direction
const char* const kDepthNames[] = {"0.3", "1", "inf"};

// The model with its own valid radius (the first turning point, searched to
// twice the reference radius as the solver does), not the result's rho_max:
// advice looks beyond the data.
Intrinsics<double> advice_model(const AdviceInput& in)
{
    const Intrinsics<double> m = in.layout.unpack(in.x.data(), 2.0 * in.layout.rho_ref);
    Intrinsics<double> out = m;
    out.rho_valid = valid_radius(m, 2.0 * in.layout.rho_ref);
    return out;
}

bool in_image(const AdviceInput& in, const double uv[2])
{
    return uv[0] >= -0.5 && uv[1] >= -0.5 && uv[0] <= in.width - 0.5 && uv[1] <= in.height - 0.5;
}

// Largest ideal-plane circle about the axis whose pixels all lie in the image.
double inscribed_radius(const Intrinsics<double>& m, const AdviceInput& in)
{
    double r_min = m.rho_valid;
    for (int k = 0; k < 72; ++k) {
        const double a = 2 * kPi * k / 72;
        double lo = 0, hi = r_min;
        for (int i = 0; i < 40; ++i) {
            const double mid = 0.5 * (lo + hi), xy[2] = {mid * std::cos(a), mid * std::sin(a)};
            double uv[2];
            ideal_to_pixel(m, xy, uv);
            (in_image(in, uv) ? lo : hi) = mid;
        }
        r_min = std::min(r_min, lo);
    }
    return r_min;
}

// The image field: the data's radius or the inscribed circle, whichever is
// larger (what the image offers at least), within the valid radius.
double field_radius(const Intrinsics<double>& m, const AdviceInput& in)
{
    return std::min(m.rho_valid, std::max(in.rho_data, inscribed_radius(m, in)));
}

// Ideal-plane radius of a pixel, or infinity if it does not map back.
double pixel_rho(const Intrinsics<double>& m, const double uv[2])
{
    double xy[2];
    return pixel_to_ideal(m, uv, xy) ? std::hypot(xy[0], xy[1]) : INFINITY;
}

// Evaluation points: mean J^T J per depth over a pixel grid of the field.
struct Evaluation {
    std::vector<Mat> per_depth;  // M_d, n x n
    Mat all;                     // mean of the three
    std::vector<int> points;
};

Evaluation evaluation(const AdviceInput& in, const Intrinsics<double>& m, double rho_field, int step)
{
    const int n = (int)in.x.size();
    Evaluation e;
    e.per_depth.assign(3, Mat::Zero(n, n));
    e.points.assign(3, 0);
    std::vector<double> J;
    for (int v = step / 2; v < in.height; v += step)
        for (int c = step / 2; c < in.width; c += step) {
            const double uv[2] = {double(c), double(v)};
            double origin[3], dir[3];
            if (pixel_rho(m, uv) > rho_field || !unproject(m, uv, origin, dir)) continue;
            for (int d = 0; d < 3; ++d) {
                double P[3];
                for (int i = 0; i < 3; ++i) P[i] = kDepths[d] > 0 ? origin[i] + kDepths[d] * dir[i] : dir[i];
                if (!projection_jacobian(in.layout, in.x, m.rho_valid, P, kDepths[d] == 0, J)) continue;
                const Eigen::Map<const Eigen::Matrix<double, 2, Eigen::Dynamic, Eigen::RowMajor>> Jm(J.data(), 2, n);
                e.per_depth[d] += Jm.transpose() * Jm;
                ++e.points[d];
            }
        }
    e.all = Mat::Zero(n, n);
    for (int d = 0; d < 3; ++d) {
        if (!e.points[d]) throw std::invalid_argument("capture advice: no evaluation point in the image field");
        e.per_depth[d] /= e.points[d];
        e.all += e.per_depth[d] / 3.0;
    }
    return e;
}

// A hypothetical view and the information it adds (scaled coordinates).
struct Candidate {
    ViewSuggestion s;
    Mat H;
};

// Unit vectors.
using Vec3 = Eigen::Vector3d;

Vec3 rotate(const Vec3& v, const Vec3& axis, double angle)
{
    return v * std::cos(angle) + axis.cross(v) * std::sin(angle) + axis * axis.dot(v) * (1 - std::cos(angle));
}

// The chart's rotation (columns: its X, Y, Z axes in the camera frame) for a
// sight line s and a tilt: Z along s (the camera sees the chart's front), Y
// roughly along the image's +v, then turned by the tilt.
Eigen::Matrix3d chart_rotation(const Vec3& s, AdviceTilt tilt, double tilt_rad)
{
    Vec3 radial = Vec3::UnitZ().cross(s);  // axis of turns towards / away from the centre
    radial = radial.norm() < 1e-6 ? Vec3::UnitX() : radial.normalized();
    Vec3 ez = s;
    if (tilt == AdviceTilt::towards_centre) ez = rotate(s, radial, -tilt_rad);
    if (tilt == AdviceTilt::away_from_centre) ez = rotate(s, radial, tilt_rad);
    if (tilt == AdviceTilt::sideways) ez = rotate(s, s.cross(radial).normalized(), tilt_rad);
    Vec3 ey = Vec3::UnitY() - ez * ez.dot(Vec3::UnitY());
    if (ey.norm() < 1e-6) ey = Vec3::UnitX() - ez * ez.dot(Vec3::UnitX());
    ey.normalize();
    Eigen::Matrix3d R;
    R.col(0) = ey.cross(ez);
    R.col(1) = ey;
    R.col(2) = ez;
    return R;
}

// Information of the chart at (R, t) on the intrinsics, pose marginalised,
// in the scaled coordinates (x_k / D_k). False if too little of it is seen.
bool view_information(const AdviceInput& in, const Intrinsics<double>& m, double rho_field,
                      const Eigen::Matrix3d& R, const Vec3& t, const std::vector<std::pair<double, double>>& board,
                      const Eigen::VectorXd& D, Mat& H, double centroid[2])
{
    const int n = (int)in.x.size();
    std::vector<PoseJet> xj(kMaxIntrinsics, PoseJet(0.0));
    for (int k = 0; k < n; ++k) xj[k] = PoseJet(in.x[k], k);
    const Intrinsics<PoseJet> mj = in.layout.unpack(xj.data(), m.rho_valid);
    Mat A = Mat::Zero(n, n), B = Mat::Zero(n, kPoseParams);
    Eigen::Matrix<double, kPoseParams, kPoseParams> Dp = Eigen::Matrix<double, kPoseParams, kPoseParams>::Zero();
    int seen = 0;
    centroid[0] = centroid[1] = 0;
    for (const auto& [X, Y] : board) {
        const Vec3 Pc = R * Vec3(X, Y, 0) + t;
        if (Pc.norm() < 0.05) continue;
        // P = Pc + w x Pc + dt: the pose's six directions at this pose
        PoseJet P[3];
        for (int i = 0; i < 3; ++i) P[i] = PoseJet(Pc[i]);
        const PoseJet w[3] = {PoseJet(0.0, kMaxIntrinsics), PoseJet(0.0, kMaxIntrinsics + 1),
                              PoseJet(0.0, kMaxIntrinsics + 2)};
        const PoseJet Pq[3] = {P[0] + w[1] * Pc[2] - w[2] * Pc[1] + PoseJet(0.0, kMaxIntrinsics + 3),
                               P[1] + w[2] * Pc[0] - w[0] * Pc[2] + PoseJet(0.0, kMaxIntrinsics + 4),
                               P[2] + w[0] * Pc[1] - w[1] * Pc[0] + PoseJet(0.0, kMaxIntrinsics + 5)};
        PoseJet uv[2];
        if (!project_point(mj, Pq, uv, true)) continue;
        const double p[2] = {uv[0].a, uv[1].a};
        if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !in_image(in, p) || pixel_rho(m, p) > rho_field) continue;
        Eigen::Matrix<double, 2, Eigen::Dynamic> Jk(2, n);
        Eigen::Matrix<double, 2, kPoseParams> Jp;
        for (int c = 0; c < 2; ++c) {
            for (int k = 0; k < n; ++k) Jk(c, k) = uv[c].v[k] * D[k];
            for (int k = 0; k < kPoseParams; ++k) Jp(c, k) = uv[c].v[kMaxIntrinsics + k];
        }
        A += Jk.transpose() * Jk;
        B += Jk.transpose() * Jp;
        Dp += Jp.transpose() * Jp;
        centroid[0] += p[0], centroid[1] += p[1];
        ++seen;
    }
    if (seen < std::max(6, (int)board.size() / 4)) return false;
    centroid[0] /= seen, centroid[1] /= seen;
    Eigen::LDLT<Eigen::Matrix<double, kPoseParams, kPoseParams>> ldlt(Dp);
    if (ldlt.info() != Eigen::Success) return false;
    const double weight = double(in.board_corners) / double(board.size()) / in.noise_variance;
    H = (A - B * ldlt.solve(B.transpose())) * weight;
    H = 0.5 * (H + H.transpose());
    return H.allFinite();
}

// Chart points sampled over the board's extent, `samples` along its longer side.
std::vector<std::pair<double, double>> board_samples(const AdviceInput& in, int samples)
{
    const double w = in.board_max[0] - in.board_min[0], h = in.board_max[1] - in.board_min[1];
    const int nx = std::max(2, (int)std::lround(samples * w / std::max(w, h)));
    const int ny = std::max(2, (int)std::lround(samples * h / std::max(w, h)));
    std::vector<std::pair<double, double>> pts;
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i)
            pts.emplace_back(in.board_min[0] + w * i / (nx - 1), in.board_min[1] + h * j / (ny - 1));
    return pts;
}

// Covariance after adding H, both scaled: (I + C H)^-1 C.
Mat updated(const Mat& C, const Mat& H)
{
    const Mat I = Mat::Identity(C.rows(), C.cols());
    Mat out = (I + C * H).partialPivLu().solve(C);
    return 0.5 * (out + out.transpose());
}

double rms_of(const Mat& C, const Mat& M) { return std::sqrt(std::max(0.0, (C * M).trace())); }

// Where the seen part of the board appears: its centroid, incidence, azimuth.
void describe_place(const Intrinsics<double>& m, double rho_field, const double centroid[2], ViewSuggestion& s)
{
    s.u = centroid[0];
    s.v = centroid[1];
    double origin[3], dir[3];
    s.incidence_deg = unproject(m, centroid, origin, dir) ? std::acos(std::clamp(dir[2], -1.0, 1.0)) * 180 / kPi : NAN;
    s.azimuth_deg = std::atan2(centroid[1] - m.centre[1], centroid[0] - m.centre[0]) * 180 / kPi;
    s.field_deg = std::atan2(rho_field, distortion(m, rho_field)) * 180 / kPi;
}

// Every placement: each region's centre, each distance and tilt.
std::vector<Candidate> candidates(const AdviceInput& in, const AdviceOptions& o, const Intrinsics<double>& m,
                                  double rho_field, int cells_y, const Eigen::VectorXd& D)
{
    const auto board = board_samples(in, std::max(2, o.board_samples));
    const double bx = in.board_max[0] - in.board_min[0], by = in.board_max[1] - in.board_min[1];
    const double diagonal = std::hypot(bx, by);
    const Vec3 board_centre(0.5 * (in.board_min[0] + in.board_max[0]), 0.5 * (in.board_min[1] + in.board_max[1]), 0);
    const AdviceTilt tilts[] = {AdviceTilt::facing, AdviceTilt::towards_centre, AdviceTilt::away_from_centre,
                                AdviceTilt::sideways};
    std::vector<Candidate> out;
    for (int cy = 0; cy < cells_y; ++cy)
        for (int cx = 0; cx < o.cells_x; ++cx) {
            const double uv[2] = {(cx + 0.5) * in.width / o.cells_x - 0.5, (cy + 0.5) * in.height / cells_y - 0.5};
            double origin[3], dir[3];
            if (pixel_rho(m, uv) > rho_field || !unproject(m, uv, origin, dir)) continue;
            const Vec3 s(dir[0], dir[1], dir[2]), o3(origin[0], origin[1], origin[2]);
            double seen[2];
            for (size_t di = 0; di < o.distances.size() && di < 3; ++di)
                for (AdviceTilt tilt : tilts) {
                    const double dist = o.distances[di] * diagonal;
                    const Eigen::Matrix3d R = chart_rotation(s, tilt, o.tilt_deg * kPi / 180);
                    const Vec3 t = o3 + dist * s - R * board_centre;
                    Candidate c;
                    if (!view_information(in, m, rho_field, R, t, board, D, c.H, seen)) continue;
                    c.s.cell_x = cx;
                    c.s.cell_y = cy;
                    describe_place(m, rho_field, seen, c.s);
                    c.s.distance = AdviceDistance(di);
                    c.s.distance_m = dist;
                    c.s.tilt = tilt;
                    for (int r = 0; r < 3; ++r) {
                        for (int k = 0; k < 3; ++k) c.s.pose.R[3 * r + k] = R(r, k);
                        c.s.pose.t[r] = t[r];
                    }
                    out.push_back(std::move(c));
                }
        }
    return out;
}

// The per-region map: each region's best single view from the current covariance.
void region_map(CaptureAdvice& a, const std::vector<Candidate>& cands, const Mat& C, const Mat& M)
{
    const double before = rms_of(C, M);
    for (const Candidate& c : cands) {
        AdviceCell& cell = a.cells[(size_t)c.s.cell_y * a.cells_x + c.s.cell_x];
        const double after = rms_of(updated(C, c.H), M);
        if (!cell.in_field || after < cell.after_px) {
            cell.in_field = true;
            cell.after_px = after;
            cell.reduction = before > 0 ? 1 - after / before : 0;
        }
    }
}

// Greedy suggestions: the best view, then the best given it, ...
void suggest(CaptureAdvice& a, const std::vector<Candidate>& cands, Mat C, const Mat& M, int count)
{
    for (int k = 0; k < count && !cands.empty(); ++k) {
        double best = INFINITY;
        size_t pick = 0;
        Mat best_C;
        for (size_t i = 0; i < cands.size(); ++i) {
            Mat Ci = updated(C, cands[i].H);
            const double r = rms_of(Ci, M);
            if (r < best) best = r, pick = i, best_C = std::move(Ci);
        }
        if (!std::isfinite(best)) break;
        ViewSuggestion s = cands[pick].s;
        s.before_px = rms_of(C, M);
        s.after_px = best;
        s.text = describe(s) + ": projection uncertainty " + fmt("%.3f", s.before_px) + " -> " +
                 fmt("%.3f", s.after_px) + " px";
        a.suggestions.push_back(s);
        C = std::move(best_C);
    }
}

// The best close view alone, for the near-range flag's advice.
std::string best_close(const std::vector<Candidate>& cands, const Mat& C, const Mat& M)
{
    double best = INFINITY;
    const Candidate* pick = nullptr;
    for (const Candidate& c : cands) {
        if (c.s.distance != AdviceDistance::close) continue;
        const double r = rms_of(updated(C, c.H), M);
        if (r < best) best = r, pick = &c;
    }
    return pick ? describe(pick->s) + ": " + fmt("%.3f", rms_of(C, M)) + " -> " + fmt("%.3f", best) + " px" : "";
}

void advice_lines(CaptureAdvice& a, const AdviceOptions& o, const std::string& close)
{
    std::string u;
    for (const DepthUncertainty& d : a.current)
        u += (u.empty() ? "" : ", ") + (d.depth == "inf" ? std::string("infinity") : d.depth + " m") + " " +
             fmt("%.3f", d.rms_px);
    a.lines.push_back("projection uncertainty over the image field (rms): " + u + " px; corner noise " +
                      fmt("%.3f", a.noise_sigma_px) + " px");
    if (a.near_flag)
        a.lines.push_back("near-range uncertainty (0.3 m) is " + fmt("%.1f", a.near_ratio) +
                          " x that at infinity (flag above " + fmt("%g", o.near_ratio) + " x): add close views" +
                          (close.empty() ? "" : "; the best: " + close));
    for (size_t k = 0; k < a.suggestions.size(); ++k)
        a.lines.push_back(std::to_string(k + 1) + ". " + a.suggestions[k].text +
                          (k ? " (after the views above)" : ""));
}

}  // namespace

AdviceInput advice_input(const CalibrationResult& r, const Observations& obs)
{
    const size_t n = r.parameter_values.size();
    if (n == 0 || r.parameter_covariance.size() != n * n)
        throw std::invalid_argument("capture advice: the calibration has no covariance of its intrinsics");
    AdviceInput in;
    in.layout = r.layout;
    in.x = r.parameter_values;
    in.covariance = r.parameter_covariance;
    in.width = obs.image_width;
    in.height = obs.image_height;
    in.board_min[0] = in.board_min[1] = INFINITY;
    in.board_max[0] = in.board_max[1] = -INFINITY;
    std::set<std::pair<double, double>> distinct;
    double corners = 0, views = 0;
    const Intrinsics<double> m = r.layout.unpack(r.parameter_values.data(), 2.0 * r.layout.rho_ref);
    for (size_t j = 0; j < obs.views.size(); ++j) {
        const bool used = j < r.view_used.size() && r.view_used[j];
        views += used;
        for (const Corner& c : obs.views[j].corners) {
            in.board_min[0] = std::min(in.board_min[0], c.X), in.board_max[0] = std::max(in.board_max[0], c.X);
            in.board_min[1] = std::min(in.board_min[1], c.Y), in.board_max[1] = std::max(in.board_max[1], c.Y);
            distinct.emplace(c.X, c.Y);
            if (!used) continue;
            ++corners;
            const double uv[2] = {c.u, c.v};
            const double rho = pixel_rho(m, uv);
            if (std::isfinite(rho)) in.rho_data = std::max(in.rho_data, rho);
        }
    }
    in.board_corners = (int)distinct.size();
    const double dof = 2 * corners - double(n) - 6 * views;
    in.noise_variance = dof > 0 ? r.rms_px * r.rms_px * corners / dof : 0;
    return in;
}

namespace {

void check_input(const AdviceInput& in, const AdviceOptions& o)
{
    const size_t n = in.x.size();
    if (n == 0 || in.covariance.size() != n * n || !(in.noise_variance > 0) || in.width < 1 || in.height < 1 ||
        !(in.board_max[0] > in.board_min[0]) || !(in.board_max[1] > in.board_min[1]) || in.board_corners < 4 ||
        o.cells_x < 1 || o.distances.empty() ||
        !std::all_of(in.covariance.begin(), in.covariance.end(), [](double c) { return std::isfinite(c); }))
        throw std::invalid_argument("capture advice: needs a covariance, the corners' noise, a board and an image");
}

// What every score reads: the model, the field, the scaled covariance and
// the evaluation points' mean J^T J (scaled coordinates x_k / D_k, D_k the
// parameter's stddev: C becomes a correlation matrix, which the updates
// handle well).
struct Scoring {
    Intrinsics<double> m;
    double rho_field = 0;
    Eigen::VectorXd D;
    Mat C, M;
    std::vector<Mat> per_depth;
    std::vector<int> points;
};

Scoring scoring(const AdviceInput& in, const AdviceOptions& o)
{
    check_input(in, o);
    const int n = (int)in.x.size();
    Scoring sc;
    sc.m = advice_model(in);
    sc.rho_field = field_radius(sc.m, in);
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> C0(
        in.covariance.data(), n, n);
    sc.D.resize(n);
    for (int k = 0; k < n; ++k) sc.D[k] = std::sqrt(std::max(C0(k, k), 1e-300));
    sc.C = sc.D.asDiagonal().inverse() * Mat(C0) * sc.D.asDiagonal().inverse();
    const int step = o.eval_step_px > 0 ? o.eval_step_px : std::max(4, std::max(in.width, in.height) / 24);
    Evaluation e = evaluation(in, sc.m, sc.rho_field, step);
    for (Mat& Md : e.per_depth) sc.per_depth.push_back(sc.D.asDiagonal() * Md * sc.D.asDiagonal());
    sc.M = sc.D.asDiagonal() * e.all * sc.D.asDiagonal();
    sc.points = e.points;
    return sc;
}

// The current uncertainty per depth and overall, and the near-range flag.
void current_uncertainty(CaptureAdvice& a, const Scoring& sc, const AdviceOptions& o)
{
    for (int d = 0; d < 3; ++d) {
        DepthUncertainty u;
        u.depth = kDepthNames[d];
        u.rms_px = rms_of(sc.C, sc.per_depth[d]);
        u.points = sc.points[d];
        u.max_px = NAN;  // a mean, not a maximum
        a.current.push_back(u);
    }
    a.current_px = rms_of(sc.C, sc.M);
    a.near_ratio = a.current[2].rms_px > 0 ? a.current[0].rms_px / a.current[2].rms_px : 0;
    a.near_flag = a.near_ratio > o.near_ratio;
}

}  // namespace

CaptureAdvice capture_advice(const AdviceInput& in, const AdviceOptions& o)
{
    const auto start = std::chrono::steady_clock::now();
    const Scoring sc = scoring(in, o);
    CaptureAdvice a;
    a.noise_sigma_px = std::sqrt(in.noise_variance);
    a.rho_field = sc.rho_field;
    a.cells_x = o.cells_x;
    a.cells_y = std::max(1, (int)std::lround(o.cells_x * double(in.height) / in.width));
    a.cells.resize((size_t)a.cells_x * a.cells_y);
    for (size_t k = 0; k < a.cells.size(); ++k) a.cells[k].x = int(k % a.cells_x), a.cells[k].y = int(k / a.cells_x);
    current_uncertainty(a, sc, o);
    const std::vector<Candidate> cands = candidates(in, o, sc.m, sc.rho_field, a.cells_y, sc.D);
    a.candidates = (int)cands.size();
    region_map(a, cands, sc.C, sc.M);
    suggest(a, cands, sc.C, sc.M, o.suggestions);
    advice_lines(a, o, a.near_flag ? best_close(cands, sc.C, sc.M) : std::string());
    a.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return a;
}

double predicted_uncertainty(const AdviceInput& in, const Pose& pose, const AdviceOptions& o)
{
    const Scoring sc = scoring(in, o);
    Eigen::Matrix3d R;
    for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k) R(r, k) = pose.R[3 * r + k];
    const Vec3 t(pose.t[0], pose.t[1], pose.t[2]);
    Mat H;
    double seen[2];
    if (!view_information(in, sc.m, sc.rho_field, R, t, board_samples(in, std::max(2, o.board_samples)), sc.D, H,
                          seen))
        return NAN;
    return rms_of(updated(sc.C, H), sc.M);
}

std::string describe(const ViewSuggestion& s)
{
    static const char* const edge[] = {"right", "lower-right", "bottom", "lower-left",
                                       "left",  "upper-left",  "top",    "upper-right"};
    static const char* const part[] = {"right", "lower right", "lower", "lower left",
                                       "left",  "upper left",  "upper", "upper right"};
    const int sector = ((int)std::lround(s.azimuth_deg / 45.0) % 8 + 8) % 8;
    const char* const distance[] = {"a close", "a mid-range", "a far"};
    std::string where;
    if (s.incidence_deg < 0.22 * s.field_deg) where = "near the image centre";
    else if (s.incidence_deg < 0.65 * s.field_deg) where = std::string("in the ") + part[sector] + " part of the image";
    else where = std::string("near the image's ") + edge[sector] + " edge";
    const char* tilt = s.tilt == AdviceTilt::facing ? "facing the camera"
                       : s.tilt == AdviceTilt::towards_centre ? "tilted, its edge nearer the image centre towards the camera"
                       : s.tilt == AdviceTilt::away_from_centre ? "tilted, its edge nearer the image centre away from the camera"
                                                                : "tilted sideways";
    return std::string(distance[int(s.distance)]) + " view (~" + fmt("%.2f", s.distance_m) + " m) with the board " +
           where + ", ~" + fmt("%.0f", s.incidence_deg) + " deg off axis, " + tilt;
}

}  // namespace axcam
