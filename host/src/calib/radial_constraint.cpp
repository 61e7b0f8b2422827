// radial_constraint.cpp — see radial_constraint.hpp.
#include "calib/radial_constraint.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

// GCC 12 reports false -Wmaybe-uninitialized inside Eigen's triangular products.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Dense>
#pragma GCC diagnostic pop

#include "core/point_spread.hpp"

namespace axcam {

Rejection radial_system(const View& view, const double centre[2], double scale_px, RadialSystem& sys)
{
    const size_t n = view.corners.size();
    if (n < 6) throw std::invalid_argument("radial_system: " + std::to_string(n) + " corners, at least 6 needed");
    const PointSpread spread = point_spread(view.corners);
    const Eigen::Matrix2d& cov = spread.scatter;
    // Collinear iff the scatter matrix is singular (det / trace^2 ~ lambda_min / lambda_max).
    if (!(cov.determinant() > 1e-8 * cov.trace() * cov.trace())) return "chart points are collinear";
    const double X0 = spread.centroid.x(), Y0 = spread.centroid.y(), s = spread.rms_radius;

    sys.A.resize((Eigen::Index)n, 6);
    for (size_t i = 0; i < n; ++i) {
        const Corner& k = view.corners[i];
        const double Xh = (k.X - X0) / s, Yh = (k.Y - Y0) / s;
        const double x = (k.u - centre[0]) / scale_px, y = (k.v - centre[1]) / scale_px;
        sys.A.row((Eigen::Index)i) << -y * Xh, -y * Yh, -y, x * Xh, x * Yh, x;
    }
    sys.X0 = X0;
    sys.Y0 = Y0;
    sys.s = s;
    return "";
}

bool radial_null_vector(const Eigen::MatrixXd& A, Eigen::VectorXd& h)
{
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
    const Eigen::VectorXd sv = svd.singularValues();
    if (!(sv(4) > 1e-8 * sv(0))) return false;
    h = svd.matrixV().col(5);
    return true;
}

Rejection radial_pose(const View& view, const double centre[2], double scale_px, RadialPose& out)
{
    RadialSystem sys;
    const Rejection why = radial_system(view, centre, scale_px, sys);
    if (rejected(why)) return why;
    Eigen::VectorXd h;
    if (!radial_null_vector(sys.A, h)) return "the radial constraint has rank < 5";
    // Back to the chart's own coordinates (a common factor 1/s is dropped).
    const double X0 = sys.X0, Y0 = sys.Y0, s = sys.s;
    Eigen::Matrix2d M2;
    M2 << h(0), h(1), h(3), h(4);
    const Eigen::Vector2d m3(s * h(2) - h(0) * X0 - h(1) * Y0, s * h(5) - h(3) * X0 - h(4) * Y0);

    // lambda M2 is the block of a rotation iff lambda = +-1/s1, and then
    // (r31, r32) = +-sqrt(1 - (s2/s1)^2) v2 (I - B^T B = c c^T).
    Eigen::JacobiSVD<Eigen::Matrix2d> svd2(M2, Eigen::ComputeFullV);
    const double s1 = svd2.singularValues()(0), s2 = svd2.singularValues()(1);
    if (!(s1 > 0)) return "no rotation block in the solution of the radial constraint";
    double lambda = 1.0 / s1;
    // Sign of the first two rows (R vs DR): s > 0 along the rays.
    double votes = 0;
    for (const Corner& k : view.corners) {
        const double P1 = M2(0, 0) * k.X + M2(0, 1) * k.Y + m3(0);
        const double P2 = M2(1, 0) * k.X + M2(1, 1) * k.Y + m3(1);
        votes += P1 * (k.u - centre[0]) + P2 * (k.v - centre[1]) > 0 ? 1 : -1;
    }
    if (votes < 0) lambda = -lambda;
    out.B = lambda * M2;
    out.t12 = lambda * m3;
    const double c_norm = std::sqrt(std::max(0.0, 1.0 - (s2 / s1) * (s2 / s1)));
    out.c = c_norm * svd2.matrixV().col(1);
    out.sigma1 = s1;
    out.sigma2 = s2;
    out.votes = std::fabs(votes);
    return "";
}

Pose RadialPose::pose(int sign, double t3) const
{
    const Eigen::Vector3d r1(B(0, 0), B(1, 0), sign * c(0));
    const Eigen::Vector3d r2(B(0, 1), B(1, 1), sign * c(1));
    const Eigen::Vector3d r3 = r1.cross(r2);
    Pose p;
    for (int i = 0; i < 3; ++i) {
        p.R[3 * i + 0] = r1(i);
        p.R[3 * i + 1] = r2(i);
        p.R[3 * i + 2] = r3(i);
    }
    p.t = {t12(0), t12(1), t3};
    return p;
}

double correspondence_radius(const Observations& obs, const double given_centre[2], double given_rho_ref,
                             const char* who, double centre[2])
{
    centre[0] = std::isfinite(given_centre[0]) ? given_centre[0] : 0.5 * (obs.image_width - 1);
    centre[1] = std::isfinite(given_centre[1]) ? given_centre[1] : 0.5 * (obs.image_height - 1);
    double rho_ref = given_rho_ref > 0 ? given_rho_ref : 0.0;
    for (const View& v : obs.views)
        for (const Corner& k : v.corners) {
            if (!std::isfinite(k.X) || !std::isfinite(k.Y) || !std::isfinite(k.u) || !std::isfinite(k.v))
                throw std::runtime_error(std::string(who) + ": non-finite correspondence in view '" + v.name + "'");
            if (!(given_rho_ref > 0)) rho_ref = std::max(rho_ref, std::hypot(k.u - centre[0], k.v - centre[1]));
        }
    if (!(rho_ref > 0)) throw std::runtime_error(std::string(who) + ": no correspondences away from the centre");
    return rho_ref;
}

}  // namespace axcam
