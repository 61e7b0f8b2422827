// linear_init.cpp — Tezaur et al. §4.1 with the viewpoint-shift terms.
//
// Per view: (18), homogeneous in (r11 r12 r21 r22 t1 t2), by SVD; completion
// of the rotation (19)-(22) with the corrected (21), |c| = sqrt(1 - (s2/s1)^2);
// alpha's sign from d > 0 in (13) (radial_constraint.hpp: the same radial
// constraint as HB's (11)-(12)). Then one linear system (23) for f, g and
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

#include "calib/radial_constraint.hpp"

namespace axcam {

namespace {

// What (18)-(22) give for one view: everything of the pose but t3 and the
// sign of c = (r31, r32).
struct ViewGeometry {
    RadialPose radial;
    int sign = 1;
    std::vector<double> X, Y, d, rho;  // per corner: chart point, d of (13), ideal radius

    // The right side of (23) for corner i: r31 X + r32 Y with (r31, r32) = sign c.
    double rhs(size_t i, double sign_of_c) const { return sign_of_c * (radial.c(0) * X[i] + radial.c(1) * Y[i]); }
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

// (18)-(22) for one view: the radial constraint (radial_constraint.hpp),
// then d of (13) per corner. Rejected for fewer than 6 corners, for what
// radial_pose() rejects, or when d > 0 fails for more than a tenth of them.
Rejection view_geometry(const View& view, const double centre[2], double rho_ref, ViewGeometry& g)
{
    const size_t n = view.corners.size();
    if (n < 6) return "too few corners (" + std::to_string(n) + " < 6)";
    const Rejection why = radial_pose(view, centre, rho_ref, g.radial);
    if (rejected(why)) return why;
    // d = (P1 x + P2 y) / rho^2 with (P1, P2) = B (X, Y) + (t1, t2), the chart
    // point's lateral position.
    const Eigen::Matrix2d& B = g.radial.B;
    const Eigen::Vector2d& t12 = g.radial.t12;
    int positive = 0;
    for (const Corner& k : view.corners) {
        const double P1 = B(0, 0) * k.X + B(0, 1) * k.Y + t12(0);
        const double P2 = B(1, 0) * k.X + B(1, 1) * k.Y + t12(1);
        const double x = k.u - centre[0], y = k.v - centre[1], rho2 = x * x + y * y;
        if (!(rho2 > 0)) continue;
        const double d = (P1 * x + P2 * y) / rho2;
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
Rejection choose_sign(ViewGeometry& g, double rho_ref)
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
            b(i) = g.rhs((size_t)i, sign);
        }
        ok[s] = solve_scaled(A, b, x, &rms[s]);
        f0[s] = ok[s] ? x(0) : 0.0;
        ok[s] = ok[s] && f0[s] > 0;
    }
    if (!ok[0] && !ok[1]) return "no sign of (r31, r32) gives f(0) > 0";
    g.sign = (ok[0] && (!ok[1] || rms[0] <= rms[1])) ? 1 : -1;
    return "";
}

// The distortion centre (`centre`, or the image centre) and rho_ref (the
// given one if > 0, else the largest radius of a corner).
void image_frame(const Observations& obs, const double* centre, double rho_ref, LinearInit& out)
{
    out.centre[0] = centre ? centre[0] : 0.5 * (obs.image_width - 1);
    out.centre[1] = centre ? centre[1] : 0.5 * (obs.image_height - 1);
    if (!(rho_ref > 0)) {
        for (const View& v : obs.views)
            for (const Corner& k : v.corners)
                rho_ref = std::max(rho_ref, std::hypot(k.u - out.centre[0], k.v - out.centre[1]));
    }
    if (!(rho_ref > 0)) throw std::runtime_error("linear initialisation: no corners away from the image centre");
    out.rho_ref = rho_ref;
}

// (18)-(22) and the sign of c for every view; the indices of the usable
// ones. Throws std::runtime_error for fewer than 3.
std::vector<size_t> view_geometries(const Observations& obs, LinearInit& out, std::vector<ViewGeometry>& geometry)
{
    const size_t J = obs.views.size();
    geometry.assign(J, ViewGeometry());
    out.view_used.assign(J, false);
    std::vector<size_t> used;
    std::string reasons;
    for (size_t j = 0; j < J; ++j) {
        Rejection why = view_geometry(obs.views[j], out.centre, out.rho_ref, geometry[j]);
        if (!rejected(why)) why = choose_sign(geometry[j], out.rho_ref);
        if (rejected(why)) {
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
    return used;
}

// (23): sum_m g_m t^m + d sum_k f_k t^k - t3_j = r31 X + r32 Y, one row per
// corner, in x = (f, g, one t3 per view in use).
struct System23 {
    std::vector<ViewGeometry>& geometry;
    const std::vector<size_t>& used;
    const std::vector<int>& distortion_powers;
    const std::vector<int>& shift_powers;
    double rho_ref;
    Eigen::VectorXd x;

    int nf() const { return (int)distortion_powers.size(); }
    int ng() const { return (int)shift_powers.size(); }

    void solve()
    {
        const int cols = nf() + ng() + (int)used.size();
        size_t rows = 0;
        for (size_t j : used) rows += geometry[j].d.size();
        Eigen::MatrixXd A = Eigen::MatrixXd::Zero((Eigen::Index)rows, cols);
        Eigen::VectorXd b((Eigen::Index)rows);
        Eigen::Index row = 0;
        for (size_t u = 0; u < used.size(); ++u) {
            const ViewGeometry& g = geometry[used[u]];
            for (size_t i = 0; i < g.d.size(); ++i, ++row) {
                const double t = g.rho[i] / rho_ref;
                for (int k = 0; k < nf(); ++k) A(row, k) = g.d[i] * power(t, distortion_powers[k]);
                for (int m = 0; m < ng(); ++m) A(row, nf() + m) = power(t, shift_powers[m]);
                A(row, nf() + ng() + (Eigen::Index)u) = -1.0;
                b(row) = g.rhs(i, g.sign);
            }
        }
        if (!solve_scaled(A, b, x))
            throw std::runtime_error("linear initialisation: the system (23) for f, g and t3 is singular");
    }

    // Cost of view g's rows of (23) for a sign of c, f and g fixed at x and
    // its t3 free.
    double sign_cost(const ViewGeometry& g, double sign) const
    {
        std::vector<double> e(g.d.size());
        double mean = 0;
        for (size_t i = 0; i < g.d.size(); ++i) {
            const double t = g.rho[i] / rho_ref;
            double value = 0;
            for (int k = 0; k < nf(); ++k) value += g.d[i] * x(k) * power(t, distortion_powers[k]);
            for (int m = 0; m < ng(); ++m) value += x(nf() + m) * power(t, shift_powers[m]);
            e[i] = value - g.rhs(i, sign);
            mean += e[i] / (double)e.size();
        }
        double cost = 0;
        for (double v : e) cost += (v - mean) * (v - mean);
        return cost;
    }

    // With f and g from all views, each view's sign of c is the one for which
    // a single t3 explains its rows of (23) best. Returns how many changed.
    int update_signs()
    {
        int changed = 0;
        for (size_t j : used) {
            ViewGeometry& g = geometry[j];
            const int best = sign_cost(g, 1.0) <= sign_cost(g, -1.0) ? 1 : -1;
            if (best != g.sign) ++changed;
            g.sign = best;
        }
        return changed;
    }
};

}  // namespace

LinearInit linear_init(const Observations& obs, const std::vector<int>& distortion_powers,
                       const std::vector<int>& shift_powers, double rho_ref, const double* centre)
{
    const auto f0_at = std::find(distortion_powers.begin(), distortion_powers.end(), 0);
    if (f0_at == distortion_powers.end())
        throw std::invalid_argument("linear_init: the distortion needs the constant term f0");
    LinearInit out;
    image_frame(obs, centre, rho_ref, out);
    out.distortion_powers = distortion_powers;
    out.shift_powers = shift_powers;
    out.poses.assign(obs.views.size(), Pose());
    std::vector<ViewGeometry> geometry;
    const std::vector<size_t> used = view_geometries(obs, out, geometry);

    // Re-solve until no view's sign of c changes.
    System23 system{geometry, used, distortion_powers, shift_powers, out.rho_ref, Eigen::VectorXd()};
    system.solve();
    for (int round = 0; round < 5 && system.update_signs() > 0; ++round) system.solve();
    const Eigen::VectorXd& x = system.x;
    const int nf = system.nf(), ng = system.ng();
    const double f0 = x(f0_at - distortion_powers.begin());
    if (!(f0 > 0)) {
        std::ostringstream msg;
        msg << "linear initialisation: f(0) = " << f0 << " px is not positive";
        throw std::runtime_error(msg.str());
    }
    out.distortion.assign(x.data(), x.data() + nf);
    out.viewpoint_shift.assign(x.data() + nf, x.data() + nf + ng);
    for (size_t u = 0; u < used.size(); ++u) {
        const ViewGeometry& g = geometry[used[u]];
        out.poses[used[u]] = g.radial.pose(g.sign, x(nf + ng + (Eigen::Index)u));
    }
    return out;
}

}  // namespace axcam
