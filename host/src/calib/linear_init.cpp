// linear_init.cpp — Tezaur et al. §4.1 with the viewpoint-shift terms.
//
// Per view: (18), homogeneous in (r11 r12 r21 r22 t1 t2), by SVD; completion
// of the rotation (19)-(22) with the corrected (21), |c| = sqrt(1 - (s2/s1)^2);
// alpha's sign from d > 0 in (13). Then one linear system (23) for f, g and
// every view's t3, with d from the first two rows of (13); the sign of c per
// view from f(0) > 0 and consistency with (23). See docs/calibration.md.
#include "calib/linear_init.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

// GCC 12 reports false -Wmaybe-uninitialized inside Eigen's triangular products.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Dense>
#pragma GCC diagnostic pop

namespace axcam {

namespace {

// What (18)-(22) give for one view: everything of the pose but t3 and the
// sign of c = (r31, r32).
struct ViewGeometry {
    double r[4] = {0, 0, 0, 0};  // r11 r12 r21 r22
    double t[2] = {0, 0};        // t1 t2, m
    double c[2] = {0, 0};        // |c| v2; the pose's (r31, r32) = sign * c
    int sign = 1;
    std::vector<double> X, Y, d, rho;  // per corner: chart point, d of (13), ideal radius
};

double power(double t, int k) { return std::pow(t, k); }

// Least squares A x = b after scaling A's columns to unit norm; false if
// rank-deficient.
bool solve_scaled(Eigen::MatrixXd A, const Eigen::VectorXd& b, Eigen::VectorXd& x, double* rms = nullptr)
{
    Eigen::VectorXd scale(A.cols());
    for (int j = 0; j < A.cols(); ++j) {
        scale(j) = A.col(j).norm();
        if (!(scale(j) > 0)) return false;
        A.col(j) /= scale(j);
    }
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
    qr.setThreshold(1e-10);
    if (qr.rank() < A.cols()) return false;
    x = qr.solve(b);
    if (rms) *rms = std::sqrt((A * x - b).squaredNorm() / (double)A.rows());
    x = x.cwiseQuotient(scale);
    return x.allFinite();
}

// (18)-(22) for one view. Returns an empty string or why the view is unusable.
std::string view_geometry(const View& view, const double centre[2], double rho_ref, ViewGeometry& g)
{
    const size_t n = view.corners.size();
    if (n < 6) return "too few corners (" + std::to_string(n) + " < 6)";
    // Chart coordinates centred and scaled for conditioning: X = X0 + s Xh.
    double X0 = 0, Y0 = 0;
    for (const Corner& k : view.corners) X0 += k.X, Y0 += k.Y;
    X0 /= n;
    Y0 /= n;
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (const Corner& k : view.corners) {
        const Eigen::Vector2d e(k.X - X0, k.Y - Y0);
        cov += e * e.transpose();
    }
    // Collinear iff the scatter matrix is singular (det / trace^2 ~ lambda_min / lambda_max).
    if (!(cov.determinant() > 1e-8 * cov.trace() * cov.trace())) return "chart points are collinear";
    const double s = std::sqrt(cov.trace() / n);

    // (18): (r11 X + r12 Y + t1) y - (r21 X + r22 Y + t2) x = 0, in Xh and x / rho_ref.
    Eigen::MatrixXd M(n, 6);
    for (size_t i = 0; i < n; ++i) {
        const Corner& k = view.corners[i];
        const double Xh = (k.X - X0) / s, Yh = (k.Y - Y0) / s;
        const double x = (k.u - centre[0]) / rho_ref, y = (k.v - centre[1]) / rho_ref;
        M.row(i) << Xh * y, Yh * y, -Xh * x, -Yh * x, y, -x;
    }
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(M, Eigen::ComputeFullV);
    const Eigen::VectorXd sv = svd.singularValues();
    if (!(sv(4) > 1e-8 * sv(0))) return "equations (18) are rank-deficient (two or more null vectors)";
    const Eigen::VectorXd h = svd.matrixV().col(5);

    // (19)-(21): alpha A is the upper-left block of a rotation iff
    // alpha = +-1/s1 and c = +-sqrt(1 - (s2/s1)^2) v2.
    Eigen::Matrix2d A;
    A << h(0), h(1), h(2), h(3);
    Eigen::JacobiSVD<Eigen::Matrix2d> svd2(A, Eigen::ComputeFullV);
    const double s1 = svd2.singularValues()(0), s2 = svd2.singularValues()(1);
    if (!(s1 > 0)) return "no rotation block in the solution of (18)";
    double alpha = 1.0 / s1;
    const double c_norm = std::sqrt(std::max(0.0, 1.0 - (s2 / s1) * (s2 / s1)));
    const Eigen::Vector2d v2 = svd2.matrixV().col(1);

    // The sign of alpha: d > 0 in (13), d = (P1 x + P2 y) / rho^2 with
    // (P1, P2) the chart point's lateral position (linear in alpha).
    auto lateral = [&](const Corner& k, double a, double out[2]) {
        const double Xh = (k.X - X0) / s, Yh = (k.Y - Y0) / s;
        out[0] = a * s * (h(0) * Xh + h(1) * Yh + h(4));
        out[1] = a * s * (h(2) * Xh + h(3) * Yh + h(5));
    };
    double votes = 0;
    for (const Corner& k : view.corners) {
        double P[2];
        lateral(k, alpha, P);
        votes += P[0] * (k.u - centre[0]) + P[1] * (k.v - centre[1]) > 0 ? 1 : -1;
    }
    if (votes < 0) alpha = -alpha;
    for (int i = 0; i < 4; ++i) g.r[i] = alpha * h(i);
    // (22), back in the chart's own frame: (R X0 + t)_i = s alpha h_(4+i).
    g.t[0] = s * alpha * h(4) - (g.r[0] * X0 + g.r[1] * Y0);
    g.t[1] = s * alpha * h(5) - (g.r[2] * X0 + g.r[3] * Y0);
    g.c[0] = c_norm * v2(0);
    g.c[1] = c_norm * v2(1);

    int positive = 0;
    for (const Corner& k : view.corners) {
        double P[2];
        lateral(k, alpha, P);
        const double x = k.u - centre[0], y = k.v - centre[1], rho2 = x * x + y * y;
        if (!(rho2 > 0)) continue;
        const double d = (P[0] * x + P[1] * y) / rho2;
        if (d > 0) ++positive;
        if (!(rho2 > 1e-6 * rho_ref * rho_ref)) continue;  // d is unreliable at the centre
        g.X.push_back(k.X);
        g.Y.push_back(k.Y);
        g.d.push_back(d);
        g.rho.push_back(std::sqrt(rho2));
    }
    if (positive < 0.9 * n) return "no sign of alpha gives d > 0 in (13) for the corners";
    if (g.d.size() < 6) return "too few corners away from the image centre";
    return "";
}

// Sign of c for one view on its own: (23) with f = f0 + f2 t^2 (+ f4 t^4)
// and no shift; the sign whose f0 > 0, the better fit if both.
std::string choose_sign(ViewGeometry& g, double rho_ref)
{
    const int n = (int)g.d.size(), nf = n >= 10 ? 3 : 2;
    double f0[2], rms[2];
    bool ok[2];
    for (int s = 0; s < 2; ++s) {
        const double sign = s == 0 ? 1.0 : -1.0;
        Eigen::MatrixXd A(n, nf + 1);
        Eigen::VectorXd b(n), x;
        for (int i = 0; i < n; ++i) {
            const double t2 = power(g.rho[i] / rho_ref, 2);
            for (int k = 0; k < nf; ++k) A(i, k) = g.d[i] * std::pow(t2, k);
            A(i, nf) = -1.0;
            b(i) = sign * (g.c[0] * g.X[i] + g.c[1] * g.Y[i]);
        }
        ok[s] = solve_scaled(A, b, x, &rms[s]);
        f0[s] = ok[s] ? x(0) : 0.0;
        ok[s] = ok[s] && f0[s] > 0;
    }
    if (!ok[0] && !ok[1]) return "no sign of (r31, r32) gives f(0) > 0";
    g.sign = (ok[0] && (!ok[1] || rms[0] <= rms[1])) ? 1 : -1;
    return "";
}

}  // namespace

LinearInit linear_init(const Observations& obs, const std::vector<int>& distortion_powers,
                       const std::vector<int>& shift_powers, double rho_ref, const double* centre)
{
    if (std::find(distortion_powers.begin(), distortion_powers.end(), 0) == distortion_powers.end())
        throw std::invalid_argument("linear_init: the distortion needs the constant term f0");
    LinearInit out;
    out.centre[0] = centre ? centre[0] : 0.5 * (obs.image_width - 1);
    out.centre[1] = centre ? centre[1] : 0.5 * (obs.image_height - 1);
    out.distortion_powers = distortion_powers;
    out.shift_powers = shift_powers;
    if (!(rho_ref > 0)) {
        for (const View& v : obs.views)
            for (const Corner& k : v.corners)
                rho_ref = std::max(rho_ref, std::hypot(k.u - out.centre[0], k.v - out.centre[1]));
    }
    if (!(rho_ref > 0)) throw std::runtime_error("linear initialisation: no corners away from the image centre");
    out.rho_ref = rho_ref;

    const size_t J = obs.views.size();
    std::vector<ViewGeometry> geometry(J);
    std::vector<size_t> used;
    out.view_used.assign(J, false);
    out.poses.assign(J, Pose());
    std::string reasons;
    for (size_t j = 0; j < J; ++j) {
        std::string why = view_geometry(obs.views[j], out.centre, rho_ref, geometry[j]);
        if (why.empty()) why = choose_sign(geometry[j], rho_ref);
        if (!why.empty()) {
            out.warnings.push_back("view '" + obs.views[j].name + "' skipped: " + why);
            reasons += "\n  " + out.warnings.back();
            continue;
        }
        used.push_back(j);
        out.view_used[j] = true;
    }
    if (used.size() < 3)
        throw std::runtime_error("linear initialisation: " + std::to_string(used.size()) +
                                 " usable views, at least 3 needed" + reasons);

    // (23): sum_m g_m t^m + d sum_k f_k t^k - t3_j = r31 X + r32 Y, one row per corner.
    const int nf = (int)distortion_powers.size(), ng = (int)shift_powers.size();
    const int cols = nf + ng + (int)used.size();
    size_t rows = 0;
    for (size_t j : used) rows += geometry[j].d.size();
    Eigen::VectorXd x;
    auto solve = [&]() {
        Eigen::MatrixXd A = Eigen::MatrixXd::Zero((Eigen::Index)rows, cols);
        Eigen::VectorXd b((Eigen::Index)rows);
        Eigen::Index row = 0;
        for (size_t u = 0; u < used.size(); ++u) {
            const ViewGeometry& g = geometry[used[u]];
            for (size_t i = 0; i < g.d.size(); ++i, ++row) {
                const double t = g.rho[i] / rho_ref;
                for (int k = 0; k < nf; ++k) A(row, k) = g.d[i] * power(t, distortion_powers[k]);
                for (int m = 0; m < ng; ++m) A(row, nf + m) = power(t, shift_powers[m]);
                A(row, nf + ng + (Eigen::Index)u) = -1.0;
                b(row) = g.sign * (g.c[0] * g.X[i] + g.c[1] * g.Y[i]);
            }
        }
        if (!solve_scaled(A, b, x))
            throw std::runtime_error("linear initialisation: the system (23) for f, g and t3 is singular");
    };
    // With f and g from all views, each view's sign of c is the one for which
    // a single t3 explains its rows of (23) best; re-solve until none changes.
    auto update_signs = [&]() {
        int changed = 0;
        for (size_t u = 0; u < used.size(); ++u) {
            ViewGeometry& g = geometry[used[u]];
            double cost[2];
            for (int s = 0; s < 2; ++s) {
                const double sign = s == 0 ? 1.0 : -1.0;
                std::vector<double> e(g.d.size());
                double mean = 0;
                for (size_t i = 0; i < g.d.size(); ++i) {
                    const double t = g.rho[i] / rho_ref;
                    double value = 0;
                    for (int k = 0; k < nf; ++k) value += g.d[i] * x(k) * power(t, distortion_powers[k]);
                    for (int m = 0; m < ng; ++m) value += x(nf + m) * power(t, shift_powers[m]);
                    e[i] = value - sign * (g.c[0] * g.X[i] + g.c[1] * g.Y[i]);
                    mean += e[i] / (double)e.size();
                }
                cost[s] = 0;
                for (double v : e) cost[s] += (v - mean) * (v - mean);
            }
            const int best = cost[0] <= cost[1] ? 1 : -1;
            if (best != g.sign) ++changed;
            g.sign = best;
        }
        return changed;
    };
    solve();
    for (int round = 0; round < 5 && update_signs() > 0; ++round) solve();
    const int f0_index = (int)(std::find(distortion_powers.begin(), distortion_powers.end(), 0) -
                               distortion_powers.begin());
    if (!(x(f0_index) > 0)) {
        std::ostringstream msg;
        msg << "linear initialisation: f(0) = " << x(f0_index) << " px is not positive";
        throw std::runtime_error(msg.str());
    }
    out.distortion.assign(x.data(), x.data() + nf);
    out.viewpoint_shift.assign(x.data() + nf, x.data() + nf + ng);
    for (size_t u = 0; u < used.size(); ++u) {
        const ViewGeometry& g = geometry[used[u]];
        const Eigen::Vector3d r1(g.r[0], g.r[2], g.sign * g.c[0]);
        const Eigen::Vector3d r2(g.r[1], g.r[3], g.sign * g.c[1]);
        const Eigen::Vector3d r3 = r1.cross(r2);
        Pose& p = out.poses[used[u]];
        for (int i = 0; i < 3; ++i) {
            p.R[3 * i + 0] = r1(i);
            p.R[3 * i + 1] = r2(i);
            p.R[3 * i + 2] = r3(i);
        }
        p.t = {g.t[0], g.t[1], x(nf + ng + (Eigen::Index)u)};
    }
    return out;
}

}  // namespace axcam
