// corner_refine.cpp — see corner_refine.hpp and docs/detection.md.
#include "vision/corner_refine.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Dense>

namespace axcam {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kParams = 9;  // x0, y0, th1, th2, a, b, s, gx, gy
enum { X0, Y0, TH1, TH2, A, B, S, GX, GY };
using Vec = Eigen::Matrix<double, kParams, 1>;
using Mat = Eigen::Matrix<double, kParams, kParams>;

// One pixel of the window: its centre relative to the window's origin o
// (the estimate the window was built around), its level and weight.
struct Sample {
    double x, y, level, w;
};

// The model at (x, y) and, if J is given, its derivatives by the parameters.
double model(const Vec& q, double x, double y, double* J)
{
    const double c1 = std::cos(q[TH1]), s1 = std::sin(q[TH1]);
    const double c2 = std::cos(q[TH2]), s2 = std::sin(q[TH2]);
    const double dx = x - q[X0], dy = y - q[Y0];
    const double d1 = c1 * dx + s1 * dy, d2 = c2 * dx + s2 * dy;
    const double k = 1 / (std::sqrt(2.0) * q[S]);
    const double e1 = std::erf(d1 * k), e2 = std::erf(d2 * k);
    const double value = q[A] + q[B] * e1 * e2 + q[GX] * x + q[GY] * y;
    if (!J) return value;
    // d erf(d k) / d d = 2 k / sqrt(pi) exp(-(d k)^2); d d_k / d c = -n_k,
    // d d_k / d th_k = n_k-perp . (p - c), d (d k) / d s = -d k / s.
    const double g1 = 2 * k / std::sqrt(kPi) * std::exp(-d1 * d1 * k * k);
    const double g2 = 2 * k / std::sqrt(kPi) * std::exp(-d2 * d2 * k * k);
    const double b1 = q[B] * g1 * e2, b2 = q[B] * e1 * g2;  // d value / d d1, d d2
    J[X0] = -b1 * c1 - b2 * c2;
    J[Y0] = -b1 * s1 - b2 * s2;
    J[TH1] = b1 * (-s1 * dx + c1 * dy);
    J[TH2] = b2 * (-s2 * dx + c2 * dy);
    J[A] = 1;
    J[B] = e1 * e2;
    J[S] = -(b1 * d1 + b2 * d2) / q[S];
    J[GX] = x;
    J[GY] = y;
    return value;
}

double cost(const std::vector<Sample>& px, const Vec& q)
{
    double c = 0;
    for (const Sample& s : px) {
        const double r = s.level - model(q, s.x, s.y, nullptr);
        c += s.w * r * r;
    }
    return c;
}

// J^T W J and J^T W r at q.
void normal_equations(const std::vector<Sample>& px, const Vec& q, Mat& H, Vec& g)
{
    H.setZero();
    g.setZero();
    double J[kParams];
    for (const Sample& s : px) {
        const double r = s.level - model(q, s.x, s.y, J);
        const Eigen::Map<const Vec> j(J);
        H.noalias() += s.w * j * j.transpose();
        g += s.w * r * j;
    }
}

// Levenberg-Marquardt from q; the iterations used. The blur is kept above
// 0.15 px (a step below is refused like one that raises the cost).
int levenberg_marquardt(const std::vector<Sample>& px, Vec& q)
{
    double lambda = 1e-3, c = cost(px, q);
    Mat H;
    Vec g;
    int it = 0;
    for (; it < 60; ++it) {
        normal_equations(px, q, H, g);
        bool accepted = false;
        while (!accepted && lambda < 1e12) {
            Mat Hl = H;
            Hl.diagonal() += lambda * H.diagonal().cwiseMax(1e-12);
            const Vec step = Hl.ldlt().solve(g);
            const Vec next = q + step;
            const double cn = step.allFinite() && next[S] > 0.15 ? cost(px, next) : INFINITY;
            if (cn < c) {
                accepted = true;
                const bool small = std::hypot(step[X0], step[Y0]) < 1e-5 && c - cn < 1e-10 * c;
                q = next;
                c = cn;
                lambda = std::max(lambda / 3, 1e-9);
                if (small) return it + 1;
            } else {
                lambda *= 4;
            }
        }
        if (!accepted) break;  // no step lowers the cost: at the minimum
    }
    return it + 1;
}

// The window's pixels about o: within half_window, within 0.4 squares along
// each grid axis when the steps are known, Gaussian weights (sd half the
// window, in grid units when the steps are known). False if the window is
// not far enough inside the image.
bool gather(const cv::Mat& grey, cv::Point2d o, const CornerRefineOptions& opt, std::vector<Sample>& px)
{
    px.clear();
    const int h = opt.half_window;
    const int cx = int(std::lround(o.x)), cy = int(std::lround(o.y));
    const int need = std::max(2, (h + 1) / 2);
    if (cx - need < 0 || cy - need < 0 || cx + need >= grey.cols || cy + need >= grey.rows) return false;
    const cv::Matx22d A(opt.step_i.x, opt.step_j.x, opt.step_i.y, opt.step_j.y);
    const bool framed = std::fabs(cv::determinant(A)) > 1e-9;
    const cv::Matx22d Ai = framed ? A.inv() : cv::Matx22d::eye();
    const double sd = 0.5 * h;
    for (int y = std::max(0, cy - h); y <= std::min(grey.rows - 1, cy + h); ++y)
        for (int x = std::max(0, cx - h); x <= std::min(grey.cols - 1, cx + h); ++x) {
            const cv::Vec2d d(x - o.x, y - o.y);
            if (d.dot(d) > (h + 0.5) * (h + 0.5)) continue;
            double w = std::exp(-d.dot(d) / (2 * sd * sd));
            if (framed) {
                const cv::Vec2d st = Ai * d;
                if (std::fabs(st[0]) > 0.4 || std::fabs(st[1]) > 0.4) continue;
            }
            px.push_back({d[0], d[1], double(grey.at<uint8_t>(y, x)), w});
        }
    return true;
}

// ChArUco: drops the pixels of the white squares beyond the clear margin
// along both axes (a marker may be there). The white squares are the
// diagonal pair of the grid quadrants whose levels are higher.
void mask_markers(std::vector<Sample>& px, const CornerRefineOptions& opt)
{
    const cv::Matx22d A(opt.step_i.x, opt.step_j.x, opt.step_i.y, opt.step_j.y);
    if (!(opt.marker_clearance > 0) || std::fabs(cv::determinant(A)) < 1e-9) return;
    const cv::Matx22d Ai = A.inv();
    // blur: a marker's edge reaches ~1.5 px into the margin
    const double ci = opt.marker_clearance - 1.5 / cv::norm(opt.step_i);
    const double cj = opt.marker_clearance - 1.5 / cv::norm(opt.step_j);
    double corr = 0;
    for (const Sample& s : px) {
        const cv::Vec2d st = Ai * cv::Vec2d(s.x, s.y);
        corr += s.w * s.level * (st[0] * st[1] > 0 ? 1 : -1);
    }
    const int white = corr > 0 ? 1 : -1;  // sign of s * t in the white squares
    std::vector<Sample> kept;
    for (const Sample& s : px) {
        const cv::Vec2d st = Ai * cv::Vec2d(s.x, s.y);
        const bool in_white = (st[0] * st[1] > 0 ? 1 : -1) == white;
        if (!(in_white && std::fabs(st[0]) > ci && std::fabs(st[1]) > cj)) kept.push_back(s);
    }
    px.swap(kept);
}

// Edge directions from the image: the null directions of the Hessian of a
// quadratic fitted to the window (a saddle's level is ~ d1 * d2 near its
// centre). False if the window is not saddle-shaped.
bool edges_from_image(const std::vector<Sample>& px, double& th1, double& th2)
{
    Eigen::Matrix<double, 6, 6> N = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> rhs = Eigen::Matrix<double, 6, 1>::Zero();
    for (const Sample& s : px) {
        Eigen::Matrix<double, 6, 1> f;
        f << 1, s.x, s.y, s.x * s.x, s.x * s.y, s.y * s.y;
        N += s.w * f * f.transpose();
        rhs += s.w * s.level * f;
    }
    const Eigen::Matrix<double, 6, 1> c = N.ldlt().solve(rhs);
    Eigen::Matrix2d H;
    H << 2 * c[3], c[4], c[4], 2 * c[5];
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(H);
    const double l0 = es.eigenvalues()[0], l1 = es.eigenvalues()[1];  // ascending
    if (!(l0 < 0 && l1 > 0)) return false;
    const Eigen::Vector2d u = es.eigenvectors().col(1), v = es.eigenvectors().col(0);
    const double r = std::sqrt(l1 / -l0);
    const Eigen::Vector2d e1 = u + r * v, e2 = u - r * v;  // edge directions
    th1 = std::atan2(e1[0], -e1[1]);  // normals: the edges turned by 90 deg
    th2 = std::atan2(e2[0], -e2[1]);
    return true;
}

// Starting parameters at the window's origin: the edges along the grid
// steps if known, else from the image; a, b by least squares for blur 1 px.
Vec start(const std::vector<Sample>& px, const CornerRefineOptions& opt)
{
    Vec q = Vec::Zero();
    q[S] = 1.0;
    const bool framed = std::fabs(opt.step_i.cross(opt.step_j)) > 1e-9;
    if (framed) {
        q[TH1] = std::atan2(opt.step_i.x, -opt.step_i.y);
        q[TH2] = std::atan2(opt.step_j.x, -opt.step_j.y);
    } else if (!edges_from_image(px, q[TH1], q[TH2])) {
        q[TH1] = 0;
        q[TH2] = kPi / 2;
    }
    Eigen::Matrix2d N = Eigen::Matrix2d::Zero();
    Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
    q[A] = 0;
    q[B] = 1;
    for (const Sample& s : px) {
        const double f = model(q, s.x, s.y, nullptr);  // e1 * e2
        const Eigen::Vector2d v(1, f);
        N += s.w * v * v.transpose();
        rhs += s.w * s.level * v;
    }
    const Eigen::Vector2d ab = N.ldlt().solve(rhs);
    q[A] = ab[0];
    q[B] = ab[1];
    return q;
}

// Standard deviation of the position per axis: the weighted least squares'
// sandwich covariance s^2 H^-1 (J^T W^2 J) H^-1, H = J^T W J, with the noise
// variance s^2 from the residuals (effective sample count of the weights).
double position_sigma(const std::vector<Sample>& px, const Vec& q, double& rms)
{
    Mat H = Mat::Zero(), M = Mat::Zero();
    double J[kParams], sw = 0, sw2 = 0, swr2 = 0;
    for (const Sample& s : px) {
        const double r = s.level - model(q, s.x, s.y, J);
        const Eigen::Map<const Vec> j(J);
        H.noalias() += s.w * j * j.transpose();
        M.noalias() += s.w * s.w * j * j.transpose();
        sw += s.w;
        sw2 += s.w * s.w;
        swr2 += s.w * r * r;
    }
    const double n_eff = sw * sw / sw2;
    rms = std::sqrt(swr2 / sw);
    if (n_eff <= kParams + 1) return INFINITY;
    const double var = swr2 / sw * n_eff / (n_eff - kParams);
    const Eigen::LDLT<Mat> ldlt(H);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0)) return INFINITY;
    const Mat Hi = ldlt.solve(Mat::Identity());
    const Mat C = var * Hi * M * Hi;
    return std::sqrt(std::max(0.0, 0.5 * (C(X0, X0) + C(Y0, Y0))));
}

bool reject(CornerFit& fit, const std::string& why)
{
    fit.reason = why;
    return false;
}

}  // namespace

bool refine_corner(const cv::Mat& grey, cv::Point2d initial, const CornerRefineOptions& opt, CornerFit& fit)
{
    fit = CornerFit();
    fit.p = initial;
    if (grey.empty() || grey.type() != CV_8UC1) return reject(fit, "not an 8-bit grey image");
    if (!std::isfinite(initial.x) || !std::isfinite(initial.y)) return reject(fit, "position not finite");
    if (opt.half_window < 2) return reject(fit, "window below 2 px");
    cv::Point2d o = initial;
    std::vector<Sample> px;
    Vec q;
    for (int round = 0; round < 4; ++round) {
        if (!gather(grey, o, opt, px)) return reject(fit, "window not inside the image");
        mask_markers(px, opt);
        if (int(px.size()) < 3 * kParams) return reject(fit, "too few pixels in the window");
        q = start(px, opt);
        fit.iterations += levenberg_marquardt(px, q);
        if (!q.allFinite()) return reject(fit, "fit diverged");
        const cv::Point2d moved(q[X0], q[Y0]);
        o += moved;
        if (cv::norm(o - initial) > 0.5 * opt.half_window) return reject(fit, "walked more than half the window");
        if (cv::norm(moved) < 0.02) break;
    }
    fit.p = o;  // the last window's origin plus its fitted offset
    fit.pixels = int(px.size());
    fit.blur_px = q[S];
    fit.contrast = std::fabs(2 * q[B]);
    const double angle = std::acos(std::min(1.0, std::fabs(std::cos(q[TH1] - q[TH2]))));
    fit.edge_angle_deg = angle * 180 / kPi;
    fit.sigma_px = position_sigma(px, q, fit.rms);
    if (!(fit.contrast >= opt.min_contrast)) return reject(fit, "contrast too low");
    if (!(fit.contrast >= 4 * fit.rms)) return reject(fit, "contrast too low for the residual");
    if (!(fit.edge_angle_deg >= 12)) return reject(fit, "edges nearly parallel");
    if (!(fit.blur_px <= 0.5 * opt.half_window)) return reject(fit, "blur as wide as the window");
    if (!std::isfinite(fit.sigma_px)) return reject(fit, "position undetermined");
    return true;
}

}  // namespace axcam
