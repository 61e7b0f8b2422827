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

// Gauss-Legendre nodes and weights on [0, 1], n points (Newton on P_n).
struct GaussLegendre {
    static constexpr int n = 10;
    double x[n], w[n];
    GaussLegendre()
    {
        for (int i = 0; i < n; ++i) {
            double z = std::cos(kPi * (i + 0.75) / (n + 0.5)), dp = 1;
            for (int it = 0; it < 100; ++it) {
                double p0 = 1, p1 = z;
                for (int k = 2; k <= n; ++k) {
                    const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
                    p0 = p1;
                    p1 = p2;
                }
                dp = n * (z * p1 - p0) / (z * z - 1);
                const double dz = p1 / dp;
                z -= dz;
                if (std::fabs(dz) < 1e-15) break;
            }
            x[i] = 0.5 * (1 - z);
            w[i] = 1 / ((1 - z * z) * dp * dp);  // 2 / ((1 - z^2) P_n'^2), halved for [0, 1]
        }
    }
};

// The parts of the model that do not depend on the pixel: the edge normals,
// rho = n1 . n2 and the quadrature nodes of the integral below.
struct Saddle {
    double c1, s1, c2, s2, rho, alpha, sd;  // sd = sin(th1 - th2)
    double sin_t[GaussLegendre::n], inv_2cos2[GaussLegendre::n], w[GaussLegendre::n];
    explicit Saddle(const Vec& q)
    {
        static const GaussLegendre gl;
        c1 = std::cos(q[TH1]), s1 = std::sin(q[TH1]), c2 = std::cos(q[TH2]), s2 = std::sin(q[TH2]);
        rho = std::cos(q[TH1] - q[TH2]);
        sd = std::sin(q[TH1] - q[TH2]);
        alpha = std::asin(std::clamp(rho, -1.0, 1.0));
        for (int i = 0; i < GaussLegendre::n; ++i) {
            const double t = alpha * gl.x[i], ct = std::cos(t);
            sin_t[i] = std::sin(t);
            inv_2cos2[i] = 1 / (2 * ct * ct);
            w[i] = alpha * gl.w[i];
        }
    }

    // E(h, k, rho) = E[sgn(h + Z1) sgn(k + Z2)], (Z1, Z2) standard normal
    // with correlation rho: 1 - 2 Phi(h) - 2 Phi(k) + 4 Phi2(h, k; rho), i.e.
    // erf(h/sqrt2) erf(k/sqrt2) plus (2/pi) times the integral over t in
    // [0, asin rho] of exp(-(h^2 - 2 h k sin t + k^2) / (2 cos^2 t)) (Phi2 by
    // the arcsine substitution of its rho-derivative, the bivariate normal
    // density). Its partial derivatives are closed-form (dE).
    double E(double h, double k, double dE[3]) const
    {
        double integral = 0;
        for (int i = 0; i < GaussLegendre::n; ++i)
            integral += w[i] * std::exp(-(h * h - 2 * h * k * sin_t[i] + k * k) * inv_2cos2[i]);
        const double e = std::erf(h / std::sqrt(2.0)) * std::erf(k / std::sqrt(2.0)) + 2 / kPi * integral;
        if (dE) {
            const double q = std::max(1e-12, 1 - rho * rho), sq = std::sqrt(2 * q);
            const double phi_h = std::exp(-0.5 * h * h) / std::sqrt(2 * kPi);
            const double phi_k = std::exp(-0.5 * k * k) / std::sqrt(2 * kPi);
            dE[0] = 2 * phi_h * std::erf((k - rho * h) / sq);
            dE[1] = 2 * phi_k * std::erf((h - rho * k) / sq);
            dE[2] = 2 / (kPi * std::sqrt(q)) * std::exp(-(h * h - 2 * rho * h * k + k * k) / (2 * q));
        }
        return e;
    }
};

// The model at (x, y) and, if J is given, its derivatives by the parameters:
// a + b E(d1 / s, d2 / s, n1 . n2) + g . (x, y), d_k = n_k . (p - c).
double model(const Vec& q, const Saddle& m, double x, double y, double* J)
{
    const double dx = x - q[X0], dy = y - q[Y0];
    const double h = (m.c1 * dx + m.s1 * dy) / q[S], k = (m.c2 * dx + m.s2 * dy) / q[S];
    double dE[3];
    const double E = m.E(h, k, J ? dE : nullptr);
    const double value = q[A] + q[B] * E + q[GX] * x + q[GY] * y;
    if (!J) return value;
    // dh / dc = -n1 / s, dh / dth1 = n1-perp . (p - c) / s, dh / ds = -h / s
    // (k likewise), drho / dth1 = -sin(th1 - th2) = -drho / dth2.
    const double bh = q[B] * dE[0] / q[S], bk = q[B] * dE[1] / q[S], br = q[B] * dE[2];
    J[X0] = -bh * m.c1 - bk * m.c2;
    J[Y0] = -bh * m.s1 - bk * m.s2;
    J[TH1] = bh * (-m.s1 * dx + m.c1 * dy) - br * m.sd;
    J[TH2] = bk * (-m.s2 * dx + m.c2 * dy) + br * m.sd;
    J[A] = 1;
    J[B] = E;
    J[S] = -(bh * h + bk * k);
    J[GX] = x;
    J[GY] = y;
    return value;
}

double cost(const std::vector<Sample>& px, const Vec& q)
{
    double c = 0;
    const Saddle m(q);
    for (const Sample& s : px) {
        const double r = s.level - model(q, m, s.x, s.y, nullptr);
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
    const Saddle m(q);
    for (const Sample& s : px) {
        const double r = s.level - model(q, m, s.x, s.y, J);
        const Eigen::Map<const Vec> j(J);
        H.noalias() += s.w * j * j.transpose();
        g += s.w * r * j;
    }
}

// Levenberg-Marquardt from q; the iterations used. The blur is kept above
// 0.15 px and the edges apart by 6 deg (a step beyond is refused like one
// that raises the cost).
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
            const bool usable = step.allFinite() && next[S] > 0.15 && std::fabs(std::cos(next[TH1] - next[TH2])) < 0.995;
            const double cn = usable ? cost(px, next) : INFINITY;
            if (cn < c) {
                accepted = true;
                const bool small = std::hypot(step[X0], step[Y0]) < 1e-4 && c - cn < 1e-8 * c;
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
    const Saddle m(q);
    for (const Sample& s : px) {
        const double f = model(q, m, s.x, s.y, nullptr);  // E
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
    const Saddle m(q);
    for (const Sample& s : px) {
        const double r = s.level - model(q, m, s.x, s.y, J);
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
    cv::Point2d moved_by(0, 0);  // the window origin's last move
    for (int round = 0; round < 4; ++round) {
        if (!gather(grey, o, opt, px)) return reject(fit, "window not inside the image");
        mask_markers(px, opt);
        if (int(px.size()) < 3 * kParams) return reject(fit, "too few pixels in the window");
        if (round == 0) {
            q = start(px, opt);
        } else {  // the last fit, moved to the new window's origin
            q[A] += q[GX] * moved_by.x + q[GY] * moved_by.y;
            q[X0] -= moved_by.x;
            q[Y0] -= moved_by.y;
        }
        fit.iterations += levenberg_marquardt(px, q);
        if (!q.allFinite()) return reject(fit, "fit diverged");
        const cv::Point2d moved(q[X0], q[Y0]);
        o += moved;
        moved_by = moved;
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
    // a residual above a tenth of the contrast: the window does not hold the
    // model's corner (a marker's edge, a strongly bent edge, a second corner)
    if (!(fit.rms <= 0.1 * fit.contrast)) return reject(fit, "the corner model does not fit (residual above 10 % of the contrast)");
    if (!(fit.edge_angle_deg >= 12)) return reject(fit, "edges nearly parallel");
    if (!(fit.blur_px <= 0.5 * opt.half_window)) return reject(fit, "blur as wide as the window");
    if (!std::isfinite(fit.sigma_px)) return reject(fit, "position undetermined");
    return true;
}

}  // namespace axcam
