// rcc_calibration.cpp — Tardif et al.'s right-cone-constraint method in
// Axcam's conventions (P_cam = R P_chart + t, x right, y down, z forward).
//
// Per view, in a chart frame turned so that the conics' common symmetry axis
// is the x axis, the optical centre is C = (X0, 0, Z0) and the optical axis
// a = (s, 0, k). The right cone of half-angle theta, c = cos^2 theta, is
// ((P - C).a)^2 = c |P - C|^2; on z = 0 that is the conic
//     A x^2 + B y^2 + D x + F = 0  with, up to one factor lambda per conic,
//     A = s^2 - c,  B = -c,  D = -2 A X0 - 2 s k Z0,
//     F = A X0^2 + 2 s k Z0 X0 + (k^2 - c) Z0^2.
// With m = (k / s) Z0 and A - B = lambda s^2 this is, for every conic,
//     D + 2 X0 A + 2 m (A - B) = 0                                  (i)
//     B Z0^2 = F - A X0^2 - 2 (A - B) m X0 - (A - B) m^2             (ii)
// both linear: (i) gives X0, m from all of a view's conics, (ii) then Z0^2.
// The roll about the axis comes from the azimuths, the sign of Z0 (the mirror
// pose) from whether they turn the same way as the pixels'. With the poses
// fixed, c of each circle is the least-squares fit of its right cone over
// every view. See docs/rcc-calibration.md.
#include "calib/rcc_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <map>
#include <unordered_map>
#include <stdexcept>

// GCC 12 reports false -Wmaybe-uninitialized inside Eigen's triangular products.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Dense>
#include <ceres/ceres.h>
#pragma GCC diagnostic pop

#include "calib/radial_constraint.hpp"
#include "core/point_spread.hpp"

namespace axcam {

namespace {

constexpr double kPi = 3.14159265358979323846;

// A view's correspondences on one distortion circle: chart points in the
// view's normalised frame, and their pixels' azimuths about the centre.
struct CircleData {
    int knot = 0;
    std::vector<Eigen::Vector2d> chart;
    std::vector<double> azimuths;
};

// Largest gap between the sorted azimuths, rad.
double azimuth_span(std::vector<double> az)
{
    if (az.size() < 2) return 0;
    std::sort(az.begin(), az.end());
    double gap = az.front() + 2 * kPi - az.back();
    for (size_t i = 1; i < az.size(); ++i) gap = std::max(gap, az[i] - az[i - 1]);
    return 2 * kPi - gap;
}

// Algebraic conic fit: the unit coefficient vector that minimises |M c|,
// rows `row(point)`. Returns false when the points do not determine one
// (rank below n - 1: too few, or on a line).
template <int N, class Row>
bool fit_conic(const std::vector<Eigen::Vector2d>& pts, Row row, Eigen::Matrix<double, N, 1>& c)
{
    if (pts.size() < (size_t)N + 2) return false;
    Eigen::Matrix<double, N, N> M = Eigen::Matrix<double, N, N>::Zero();
    for (const Eigen::Vector2d& p : pts) {
        const Eigen::Matrix<double, N, 1> r = row(p);
        M += r * r.transpose();
    }
    // One dynamic-size solver for both conic sizes: each fixed-size Eigen
    // eigensolver costs seconds of compile time.
    const Eigen::MatrixXd Md = M;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Md);
    const Eigen::VectorXd ev = es.eigenvalues();  // ascending
    if (!(ev(1) > 1e-10 * ev(N - 1))) return false;
    c = es.eigenvectors().col(0);
    return true;
}

// Eigen-decomposition of a symmetric 2 x 2 matrix in closed form: the
// smaller eigenvalue and its unit eigenvector, and the larger eigenvalue.
void symmetric_2x2(const Eigen::Matrix2d& S, double& small, Eigen::Vector2d& v_small, double& large)
{
    const double a = S(0, 0), b = S(0, 1), c = S(1, 1);
    const double mid = 0.5 * (a + c), half = std::hypot(0.5 * (a - c), b);
    small = mid - half;
    large = mid + half;
    // (b, small - a) and (small - c, b) are both eigenvectors; take the longer.
    const Eigen::Vector2d u(b, small - a), w(small - c, b);
    v_small = u.squaredNorm() >= w.squaredNorm() ? u : w;
    const double n = v_small.norm();
    v_small = n > 0 ? Eigen::Vector2d(v_small / n) : Eigen::Vector2d(1, 0);
}

// Is the point set close to a line (a cone near 90 deg, or a short arc)?
bool near_collinear(const std::vector<Eigen::Vector2d>& pts)
{
    double small, large;
    Eigen::Vector2d v;
    symmetric_2x2(point_spread(pts).scatter, small, v, large);
    return !(small > 1e-6 * large);
}

// A view's correspondences on its distortion circles, each moved exactly
// onto its circle: the correspondences within half a grid step of circle k
// (dense data come on a pixel grid), their chart points re-estimated at the
// pixel's radial projection onto the circle by a local affine fit to the
// neighbours within 1.5 steps. Without this, a circle's points would spread
// over the width of an annulus, i.e. over a range of cone angles.
struct CirclePoint {
    Eigen::Vector2d chart;  // metres
    double azimuth;         // of the pixel about the centre, rad
};
using ViewCircles = std::map<int, std::vector<CirclePoint>>;

// Grid step of dense correspondences: the median nearest-neighbour distance
// of a sample of pixels (0 for fewer than 16 correspondences).
double grid_step(const View& view)
{
    const std::vector<Corner>& K = view.corners;
    const size_t n = K.size();
    if (n < 16) return 0;
    std::vector<double> nn;
    for (size_t i = 0; i < n; i += std::max<size_t>(1, n / 200)) {
        double best = 1e300;
        for (size_t j = 0; j < n; ++j)
            if (j != i) best = std::min(best, std::hypot(K[j].u - K[i].u, K[j].v - K[i].v));
        nn.push_back(best);
    }
    std::nth_element(nn.begin(), nn.begin() + (long)nn.size() / 2, nn.end());
    return nn[nn.size() / 2];
}

ViewCircles circle_points(const View& view, const double centre[2], double spacing, double step)
{
    ViewCircles out;
    const std::vector<Corner>& K = view.corners;
    const size_t n = K.size();
    if (!(step > 0)) return out;
    const double cell = 1.5 * step;
    std::unordered_map<long long, std::vector<size_t>> grid;
    auto key = [&](double u, double v) {
        return ((long long)std::floor(u / cell) << 32) ^ (long long)(unsigned)(int)std::floor(v / cell);
    };
    for (size_t i = 0; i < n; ++i) grid[key(K[i].u, K[i].v)].push_back(i);
    auto interpolate = [&](double u, double v, Eigen::Vector2d& XY) {
        Eigen::Matrix3d N = Eigen::Matrix3d::Zero();
        Eigen::Matrix<double, 3, 2> b = Eigen::Matrix<double, 3, 2>::Zero();
        int count = 0;
        const long long cx = (long long)std::floor(u / cell), cy = (long long)std::floor(v / cell);
        for (long long gx = cx - 1; gx <= cx + 1; ++gx)
            for (long long gy = cy - 1; gy <= cy + 1; ++gy) {
                const auto it = grid.find((gx << 32) ^ (long long)(unsigned)(int)gy);
                if (it == grid.end()) continue;
                for (size_t i : it->second) {
                    const double du = (K[i].u - u) / step, dv = (K[i].v - v) / step;
                    if (du * du + dv * dv > 2.25) continue;
                    const Eigen::Vector3d r(1, du, dv);
                    N += r * r.transpose();
                    b.col(0) += r * K[i].X;
                    b.col(1) += r * K[i].Y;
                    ++count;
                }
            }
        if (count < 4 || !(std::fabs(N.determinant()) > 1e-6 * std::pow(N.trace(), 3))) return false;
        const Eigen::Matrix<double, 3, 2> a = N.ldlt().solve(b);
        XY = a.row(0).transpose();
        return XY.allFinite();
    };
    for (const Corner& k : K) {
        const double x = k.u - centre[0], y = k.v - centre[1], rho = std::hypot(x, y);
        const int knot = (int)std::lround(rho / spacing);
        if (knot < 1 || std::fabs(rho - knot * spacing) > 0.5 * step) continue;
        const double d = knot * spacing;
        CirclePoint p;
        if (!interpolate(centre[0] + x * d / rho, centre[1] + y * d / rho, p.chart)) continue;
        p.azimuth = std::atan2(y, x);
        out[knot].push_back(p);
    }
    return out;
}

// Angle of the point q (on z = 0) seen from C against the axis a, minus the
// circle's opening angle.
struct ConeAngle {
    double qx, qy;
    template <class T>
    bool operator()(const T* C, const T* a, const T* theta, T* r) const
    {
        const T p[3] = {T(qx) - C[0], T(qy) - C[1], -C[2]};
        const T along = p[0] * a[0] + p[1] * a[1] + p[2] * a[2];
        const T c[3] = {p[1] * a[2] - p[2] * a[1], p[2] * a[0] - p[0] * a[2], p[0] * a[1] - p[1] * a[0]};
        r[0] = ceres::atan2(ceres::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2] + T(1e-30)), along) - theta[0];
        return true;
    }
};

// Gauss-Newton (Ceres LM) on C, a and one opening angle per circle, from the
// linear estimate; at most 200 points a circle. Returns the RMS residual
// (rad), NaN (C, a unchanged) if the solve fails.
template <class ToAxisFrame>
double refine_cones(const std::vector<const CircleData*>& circles, const ToAxisFrame& to_axis_frame,
                  Eigen::Vector3d& C, Eigen::Vector3d& a)
{
    double c[3] = {C.x(), C.y(), C.z()}, ax[3] = {a.x(), a.y(), a.z()};
    std::vector<double> theta(circles.size());
    ceres::Problem problem;
    problem.AddParameterBlock(c, 3);
    problem.AddParameterBlock(ax, 3, new ceres::SphereManifold<3>());
    for (size_t k = 0; k < circles.size(); ++k) {
        const std::vector<Eigen::Vector2d>& pts = circles[k]->chart;
        const size_t stride = std::max<size_t>(1, pts.size() / 200);
        double sum = 0;
        int n = 0;
        for (size_t i = 0; i < pts.size(); i += stride) {
            const Eigen::Vector2d q = to_axis_frame(pts[i]);
            const Eigen::Vector3d p = Eigen::Vector3d(q.x(), q.y(), 0) - C;
            sum += std::atan2(p.cross(a).norm(), p.dot(a));
            ++n;
            problem.AddResidualBlock(
                new ceres::AutoDiffCostFunction<ConeAngle, 1, 3, 3, 1>(new ConeAngle{q.x(), q.y()}), nullptr, c, ax,
                &theta[k]);
        }
        theta[k] = sum / n;
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_SCHUR;
    so.max_num_iterations = 50;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    if (!summary.IsSolutionUsable() || !std::isfinite(summary.final_cost) || summary.num_residuals == 0)
        return std::numeric_limits<double>::quiet_NaN();
    C = Eigen::Vector3d(c[0], c[1], c[2]);
    a = Eigen::Vector3d(ax[0], ax[1], ax[2]).normalized();
    return std::sqrt(2 * summary.final_cost / summary.num_residuals);
}

// One choice of the symmetry axis (x axis turned by phi, shifted by y0):
// the axis-aligned conics A x^2 + B y^2 + D x + F, the linear (i) and (ii),
// the axis turned towards the inner circles, then refine_cones(). cost: RMS
// angle residual, rad. Rejected: why this axis gives no pose.
Rejection axis_candidate(const std::vector<const CircleData*>& used, double phi, double y0, const RccOptions& o,
                           Eigen::Vector3d& C, Eigen::Vector3d& a, double& cost, int& ellipses, int& hyperbolas)
{
    const double cs = std::cos(phi), sn = std::sin(phi);
    auto to_axis_frame = [&](const Eigen::Vector2d& p) {
        return Eigen::Vector2d(p.x() * cs + p.y() * sn, -p.x() * sn + p.y() * cs - y0);
    };
    Eigen::Matrix2d N = Eigen::Matrix2d::Zero();
    Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
    std::vector<Eigen::Vector4d> aligned;
    ellipses = hyperbolas = 0;
    for (const CircleData* c : used) {
        std::vector<Eigen::Vector2d> pts;
        for (const auto& p : c->chart) pts.push_back(to_axis_frame(p));
        Eigen::Vector4d q;
        auto row = [](const Eigen::Vector2d& p) { return Eigen::Vector4d(p.x() * p.x(), p.y() * p.y(), p.x(), 1); };
        if (!fit_conic<4>(pts, row, q)) continue;
        aligned.push_back(q);
        (q(0) * q(1) > 0 ? ellipses : hyperbolas)++;
        const Eigen::Vector2d r(2 * q(0), 2 * (q(0) - q(1)));
        N += r * r.transpose();
        rhs += r * -q(2);
    }
    if ((int)aligned.size() < o.min_view_conics) return "too few axis-aligned conics";
    if (!(std::fabs(N.determinant()) > 1e-12 * N.trace() * N.trace()))
        return "the conics do not fix the optical centre (chart nearly fronto-parallel?)";
    const Eigen::Vector2d xm = N.ldlt().solve(rhs);
    const double X0 = xm(0), m = xm(1);
    double sbb = 0, sbr = 0;
    for (const Eigen::Vector4d& q : aligned) {
        const double A = q(0), B = q(1), F = q(3);
        const double r = F - A * X0 * X0 - 2 * (A - B) * m * X0 - (A - B) * m * m;
        sbb += B * B, sbr += B * r;
    }
    const double Z0sq = sbb > 0 ? sbr / sbb : -1;
    if (!(Z0sq > 0)) return "the conics put the optical centre on the chart plane";
    C = Eigen::Vector3d(X0, 0, std::sqrt(Z0sq));
    a = Eigen::Vector3d(C.z(), 0, m).normalized();
    // Forward: the innermost circle's points lie within 90 deg of the axis.
    const CircleData* inner = used.front();
    for (const CircleData* c : used)
        if (c->knot < inner->knot) inner = c;
    double along = 0;
    for (const auto& p : inner->chart) {
        const Eigen::Vector2d q = to_axis_frame(p);
        along += (Eigen::Vector3d(q.x(), q.y(), 0) - C).normalized().dot(a);
    }
    if (along < 0) a = -a;
    cost = refine_cones(used, to_axis_frame, C, a);
    return std::isfinite(cost) ? "" : "the cone fit failed";
}

using GeneralConic = Eigen::Matrix<double, 6, 1>;  // a x^2 + b xy + c y^2 + d x + e y + f

// The view's circles in its chart frame (centred on the chart points, unit
// RMS radius: `spread`), and the general conics of the usable ones: enough
// points over enough of an arc, not near a line. used[i] is general[i]'s circle.
void calibration_conics(const ViewCircles& view_circles, const PointSpread& spread, const RccOptions& o,
                        std::map<int, CircleData>& circles, std::vector<GeneralConic>& general,
                        std::vector<const CircleData*>& used)
{
    for (const auto& kv : view_circles)
        for (const CirclePoint& p : kv.second) {
            CircleData& c = circles[kv.first];
            c.knot = kv.first;
            c.chart.push_back((p.chart - spread.centroid) / spread.rms_radius);
            c.azimuths.push_back(p.azimuth);
        }
    for (const auto& kv : circles) {
        const CircleData& c = kv.second;
        if ((int)c.chart.size() < o.min_circle_points) continue;
        if (azimuth_span(c.azimuths) < o.min_arc_deg * kPi / 180) continue;
        if (near_collinear(c.chart)) continue;  // a cone near 90 deg: no conic to fit (paper §VI-B)
        GeneralConic q;
        auto row = [](const Eigen::Vector2d& p) {
            GeneralConic r;
            r << p.x() * p.x(), p.x() * p.y(), p.y() * p.y(), p.x(), p.y(), 1;
            return r;
        };
        if (!fit_conic<6>(c.chart, row, q)) continue;
        general.push_back(q);
        used.push_back(&c);
    }
}

// The conics' common symmetry axis (x axis turned by phi, shifted by y0) and
// the right cones' apex C and axis a in its frame (axis_candidate()).
struct ConeAxis {
    double phi = 0, y0 = 0, cost = 1e300;
    Eigen::Vector3d C = Eigen::Vector3d::Zero(), a = Eigen::Vector3d::Zero();
    int ellipses = 0, hyperbolas = 0;

    Eigen::Vector2d to_axis_frame(const Eigen::Vector2d& p) const
    {
        const double cs = std::cos(phi), sn = std::sin(phi);
        return Eigen::Vector2d(p.x() * cs + p.y() * sn, -p.x() * sn + p.y() * cs - y0);
    }
};

// The direction phi that zeroes every conic's xy term, b' = b cos 2phi +
// (c - a) sin 2phi, then the offset y0 that zeroes its y term, 2 c' y0 + e' =
// 0. Of phi and phi + 90 deg the axis is the one whose cones fit best.
Rejection common_axis(const std::vector<GeneralConic>& general, const std::vector<const CircleData*>& used,
                      const RccOptions& o, ConeAxis& best)
{
    Eigen::Matrix2d Mphi = Eigen::Matrix2d::Zero();
    for (const auto& q : general) {
        const Eigen::Vector2d w(q(1), q(2) - q(0));
        Mphi += w * w.transpose() / q.head<3>().squaredNorm();
    }
    double small_ev, large_ev;
    Eigen::Vector2d v;
    symmetric_2x2(Mphi, small_ev, v, large_ev);
    Rejection why = "its conics share no symmetry axis";
    for (int turn = 0; turn < 2; ++turn) {
        ConeAxis k;
        k.phi = 0.5 * std::atan2(v(1), v(0)) + turn * kPi / 2;
        const double cs = std::cos(k.phi), sn = std::sin(k.phi);
        double sce = 0, scc = 0;
        for (const auto& q : general) {
            const double nq = q.head<3>().norm();
            const double c2 = (q(0) * sn * sn - q(1) * sn * cs + q(2) * cs * cs) / nq;
            const double e2 = (-q(3) * sn + q(4) * cs) / nq;
            sce += c2 * e2, scc += c2 * c2;
        }
        if (!(scc > 0)) continue;
        k.y0 = -sce / (2 * scc);
        const Rejection w = axis_candidate(used, k.phi, k.y0, o, k.C, k.a, k.cost, k.ellipses, k.hyperbolas);
        if (rejected(w)) {
            if (turn == 0 || best.cost == 1e300) why = w;
            continue;
        }
        if (k.cost < best.cost) best = k;
    }
    return best.cost < 1e300 ? "" : why;
}

// The camera's rotation Rc (rows: x, y, optical axis, in the axis frame) and
// optical centre C: of the two mirror poses (z of C and a negated) the one
// whose azimuths about the axis turn the way the pixels' do, with the roll
// that matches them.
Rejection roll_and_mirror(const View& view, const PointSpread& spread, const ConeAxis& axis, const double centre[2],
                          Eigen::Matrix3d& Rc, Eigen::Vector3d& C_out)
{
    std::vector<Eigen::Vector3d> P3;  // every correspondence, axis frame, chart units
    std::vector<double> pixel_az, pixel_rho;
    for (const Corner& k : view.corners) {
        const Eigen::Vector2d p = axis.to_axis_frame((Eigen::Vector2d(k.X, k.Y) - spread.centroid) / spread.rms_radius);
        P3.emplace_back(p.x(), p.y(), 0.0);
        pixel_az.push_back(std::atan2(k.v - centre[1], k.u - centre[0]));
        pixel_rho.push_back(std::hypot(k.u - centre[0], k.v - centre[1]));
    }
    Eigen::Vector3d C = axis.C, a = axis.a;
    double best_resultant = -1;
    for (int mirror = 0; mirror < 2; ++mirror) {
        if (mirror) C.z() = -C.z(), a.z() = -a.z();
        Eigen::Vector3d e1 = std::fabs(a.y()) < 0.9 ? Eigen::Vector3d::UnitY().cross(a).normalized()
                                                     : Eigen::Vector3d::UnitX().cross(a).normalized();
        const Eigen::Vector3d e2 = a.cross(e1);  // e1 x e2 = a
        std::complex<double> sum = 0;
        double count = 0;
        for (size_t i = 0; i < P3.size(); ++i) {
            if (!(pixel_rho[i] > 1e-9)) continue;
            const Eigen::Vector3d p = P3[i] - C;
            const double az = std::atan2(p.dot(e2), p.dot(e1));
            sum += std::polar(1.0, az - pixel_az[i]);
            count += 1;
        }
        const double resultant = count > 0 ? std::abs(sum) / count : 0;
        if (resultant > best_resultant) {
            best_resultant = resultant;
            const double alpha = std::arg(sum);
            const Eigen::Vector3d xc = std::cos(alpha) * e1 + std::sin(alpha) * e2;
            const Eigen::Vector3d yc = -std::sin(alpha) * e1 + std::cos(alpha) * e2;
            Rc.row(0) = xc.transpose();
            Rc.row(1) = yc.transpose();
            Rc.row(2) = a.transpose();
            C_out = C;
        }
    }
    return best_resultant > 0.9 ? "" : "its azimuths fit no roll about the optical axis";
}

struct ViewPose {
    Pose pose;
    int ellipses = 0, hyperbolas = 0;
};

// The pose of one view from its circles' conics.
Rejection view_pose(const View& view, const ViewCircles& view_circles, const double centre[2], const RccOptions& o,
                    ViewPose& out)
{
    const PointSpread spread = point_spread(view.corners);
    const double scale = spread.rms_radius;
    if (!(scale > 0)) return "no spread of chart points";
    std::map<int, CircleData> circles;
    std::vector<GeneralConic> general;
    std::vector<const CircleData*> used;
    calibration_conics(view_circles, spread, o, circles, general, used);
    if ((int)general.size() < o.min_view_conics)
        return std::to_string(general.size()) + " usable calibration conics (at least " +
               std::to_string(o.min_view_conics) + "; RCC needs dense correspondences)";
    ConeAxis axis;
    Rejection why = common_axis(general, used, o, axis);
    if (rejected(why)) return why;
    out.ellipses = axis.ellipses;
    out.hyperbolas = axis.hyperbolas;
    Eigen::Matrix3d Rc;
    Eigen::Vector3d C;
    why = roll_and_mirror(view, spread, axis, centre, Rc, C);
    if (rejected(why)) return why;

    // Chart metres -> axis frame metres: P'' = Q (P - mean) - (0, scale y0, 0).
    const double cs = std::cos(axis.phi), sn = std::sin(axis.phi);
    Eigen::Matrix3d Q = Eigen::Matrix3d::Identity();
    Q(0, 0) = cs, Q(0, 1) = sn, Q(1, 0) = -sn, Q(1, 1) = cs;
    const Eigen::Matrix3d R = Rc * Q;
    const Eigen::Vector2d& mean = spread.centroid;
    const Eigen::Vector3d t =
        -Rc * (Q * Eigen::Vector3d(mean.x(), mean.y(), 0) + Eigen::Vector3d(0, scale * axis.y0, 0) + scale * C);
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) out.pose.R[3 * i + j] = R(i, j);
        out.pose.t[i] = t(i);
    }
    return "";
}

void check_options(const RccOptions& o)
{
    if (!(o.circle_spacing_px > 0)) throw std::invalid_argument("rcc_calibrate: need circle_spacing_px > 0");
    if (o.min_circle_points < 8 || o.min_view_conics < 2 || !(o.min_arc_deg >= 0 && o.min_arc_deg <= 360))
        throw std::invalid_argument("rcc_calibrate: min_circle_points >= 8, min_view_conics >= 2, "
                                    "min_arc_deg in [0, 360]");
}

// Every view's distortion circles and, where its conics give one, its pose.
// Returns how many views have a pose; spacing: the circles' radial spacing
// used, at least every view's grid step (so each correspondence is on one).
size_t view_poses(const Observations& obs, const RccOptions& o, RccResult& out, std::vector<ViewCircles>& circles,
                  double& spacing)
{
    HbResult& res = out.circles;
    const size_t V = obs.views.size();
    std::vector<double> step(V);
    spacing = o.circle_spacing_px;
    for (size_t j = 0; j < V; ++j) spacing = std::max(spacing, step[j] = grid_step(obs.views[j]));
    circles.assign(V, ViewCircles());
    size_t used = 0;
    for (size_t j = 0; j < V; ++j) {
        circles[j] = circle_points(obs.views[j], res.centre, spacing, step[j]);
        ViewPose vp;
        const Rejection why = view_pose(obs.views[j], circles[j], res.centre, o, vp);
        if (rejected(why)) {
            res.warnings.push_back("view '" + obs.views[j].name + "' skipped: " + why);
            continue;
        }
        res.poses[j] = vp.pose;
        res.view_used[j] = true;
        out.ellipses += vp.ellipses;
        out.hyperbolas += vp.hyperbolas;
        ++used;
    }
    return used;
}

// A circle point in the camera frame of its view.
Eigen::Vector3d camera_point(const Pose& p, const CirclePoint& q)
{
    Eigen::Vector3d P;
    p.chart_to_camera(q.chart.x(), q.chart.y(), P.data());
    return P;
}

// One circle's right cone over every view, poses fixed: c = cos^2 theta
// minimising sum ((p.z)^2 - c |p|^2)^2, the nappe from the sign of p.z.
struct Cone {
    double zr = 0, rr = 0, z = 0, theta = 0;
    int n = 0;
};

std::map<int, Cone> fit_cones(const HbResult& res, const std::vector<ViewCircles>& circles)
{
    std::map<int, Cone> cones;
    for (size_t j = 0; j < circles.size(); ++j) {
        if (!res.view_used[j]) continue;
        for (const auto& kv : circles[j])
            for (const CirclePoint& q : kv.second) {
                const Eigen::Vector3d P = camera_point(res.poses[j], q);
                const double r2 = P(0) * P(0) + P(1) * P(1) + P(2) * P(2);
                Cone& s = cones[kv.first];
                s.zr += P(2) * P(2) * r2;
                s.rr += r2 * r2;
                s.z += P(2) / std::sqrt(r2);
                ++s.n;
            }
    }
    for (auto& kv : cones) {
        Cone& s = kv.second;
        const double c = s.rr > 0 ? std::min(1.0, std::max(0.0, s.zr / s.rr)) : 1.0;
        s.theta = std::acos((s.z >= 0 ? 1 : -1) * std::sqrt(c));
    }
    return cones;
}

// RMS angle residual (rad) of a view's circle points about the cones.
double cone_rms(const Pose& pose, const ViewCircles& circles, const std::map<int, Cone>& cones)
{
    double ss = 0;
    int n = 0;
    for (const auto& kv : circles)
        for (const CirclePoint& q : kv.second) {
            const Eigen::Vector3d P = camera_point(pose, q);
            const double angle = std::atan2(std::hypot(P(0), P(1)), P(2));
            ss += std::pow(angle - cones.at(kv.first).theta, 2);
            ++n;
        }
    return n ? std::sqrt(ss / n) : 0.0;
}

// A view whose pose is wrong (its conics were consistent with another
// right-cone configuration) disagrees with the others on the cone angles:
// RMS angle residual above 5x the median (and 1 mrad) drops it, keeping 3.
std::map<int, Cone> drop_disagreeing_views(const Observations& obs, const std::vector<ViewCircles>& circles,
                                           size_t used, HbResult& res)
{
    std::map<int, Cone> cones = fit_cones(res, circles);
    for (int round = 0; round < 3; ++round) {
        std::vector<std::pair<double, size_t>> rms;
        for (size_t j = 0; j < circles.size(); ++j)
            if (res.view_used[j]) rms.emplace_back(cone_rms(res.poses[j], circles[j], cones), j);
        std::vector<std::pair<double, size_t>> sorted = rms;
        std::sort(sorted.begin(), sorted.end());
        const double limit = std::max(1e-3, 5 * sorted[sorted.size() / 2].first);
        int dropped = 0;
        for (const auto& r : rms)
            if (r.first > limit && used - dropped > 3) {
                res.view_used[r.second] = false;
                res.poses[r.second] = Pose();
                res.warnings.push_back("view '" + obs.views[r.second].name + "' dropped: its cone angles disagree " +
                                       "with the other views' (RMS " + std::to_string(1000 * r.first) + " mrad)");
                ++dropped;
            }
        if (!dropped) break;
        used -= (size_t)dropped;
        cones = fit_cones(res, circles);
    }
    return cones;
}

// The cones as HB's DISCRETE knots: f_d = rho / tan(theta).
void store_circles(const std::map<int, Cone>& cones, double spacing, const RccOptions& o, RccResult& out)
{
    HbResult& res = out.circles;
    for (const auto& kv : cones) {
        const Cone& s = kv.second;
        if (s.n < o.min_circle_points || !(s.rr > 0) || !(std::sin(s.theta) > 1e-9)) continue;
        const double rho = kv.first * spacing;
        res.bin_rho.push_back(rho);
        res.bin_f.push_back(rho / std::tan(s.theta));
        res.bin_shift.push_back(0);
        res.bin_count.push_back(s.n);
        res.rho_data = std::max(res.rho_data, rho);
        out.circle_theta.push_back(s.theta);
    }
}

}  // namespace

RccResult rcc_calibrate(const Observations& obs, const RccOptions& o)
{
    check_options(o);
    RccResult out;
    HbResult& res = out.circles;
    res.form = HbOptions::Form::discrete;
    res.noncentral = false;
    res.rho_ref = correspondence_radius(obs, o.centre, o.rho_ref, "rcc_calibrate", res.centre);
    const size_t V = obs.views.size();
    res.poses.assign(V, Pose());
    res.view_used.assign(V, false);
    res.mu.assign(V, std::numeric_limits<double>::quiet_NaN());

    std::vector<ViewCircles> circles;
    double spacing = 0;
    const size_t used = view_poses(obs, o, out, circles, spacing);
    if (used < 3) {
        std::string msg = "rcc_calibrate: " + std::to_string(used) + " views with a pose, at least 3 needed";
        for (const std::string& w : res.warnings) msg += "\n  " + w;
        throw std::runtime_error(msg);
    }
    store_circles(drop_disagreeing_views(obs, circles, used, res), spacing, o, out);
    if (res.bin_rho.size() < 2) throw std::runtime_error("rcc_calibrate: fewer than 2 circles with a cone");
    return out;
}

}  // namespace axcam
