// pose_start.cpp — see pose_start.hpp.
#include "core/pose_start.hpp"

#include <cmath>

#include <Eigen/Dense>

#include "core/model_math.hpp"

namespace axcam {

bool hartley_normalisation(const std::vector<Eigen::Vector2d>& points, Eigen::Matrix3d& T)
{
    const size_t n = points.size();
    if (n == 0) return false;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& x : points) mean += x;
    mean /= double(n);
    double spread = 0;
    for (const auto& x : points) spread += (x - mean).norm();
    spread /= double(n);
    if (!(spread > 0)) return false;
    const double s = std::sqrt(2.0) / spread;
    T << s, 0, -s * mean.x(), 0, s, -s * mean.y(), 0, 0, 1;
    return true;
}

bool initial_pose(const axc_params& camera, const std::vector<Corner>& corners, Pose& out)
{
    const Intrinsics<double> m = intrinsics_from_params(camera);
    std::vector<Eigen::Vector3d> d;
    std::vector<Eigen::Vector2d> X;
    for (const Corner& c : corners) {
        const double uv[2] = {c.u, c.v};
        double o[3], dir[3];
        if (!unproject(m, uv, o, dir)) continue;
        d.emplace_back(dir[0], dir[1], dir[2]);
        X.emplace_back(c.X, c.Y);
    }
    const size_t n = d.size();
    if (n < 4) return false;
    Eigen::Matrix3d T;
    if (!hartley_normalisation(X, T)) return false;
    // d x (H p) = 0: three rows per corner (two independent), in h = vec(H) row-major.
    Eigen::MatrixXd A(3 * n, 9);
    for (size_t i = 0; i < n; ++i) {
        const Eigen::Vector3d p = T * Eigen::Vector3d(X[i].x(), X[i].y(), 1);
        const Eigen::Vector3d& e = d[i];
        // (d x Hp)_k = sum over rows r of H of epsilon terms
        Eigen::Matrix3d skew;
        skew << 0, -e.z(), e.y(), e.z(), 0, -e.x(), -e.y(), e.x(), 0;
        for (int k = 0; k < 3; ++k)
            for (int r = 0; r < 3; ++r)
                for (int c = 0; c < 3; ++c) A(3 * i + k, 3 * r + c) = skew(k, r) * p(c);
    }
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
    const Eigen::VectorXd h = svd.matrixV().col(8);
    Eigen::Matrix3d Hn;
    Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
    Eigen::Matrix3d H = Hn * T;  // chart (X, Y, 1) -> direction
    // Sign: the rays point at the chart (d . H p > 0 for most corners).
    double agree = 0;
    for (size_t i = 0; i < n; ++i) agree += d[i].dot(H * Eigen::Vector3d(X[i].x(), X[i].y(), 1)) > 0 ? 1 : -1;
    if (agree < 0) H = -H;
    const double norm = 0.5 * (H.col(0).norm() + H.col(1).norm());
    if (!(norm > 0)) return false;
    H /= norm;
    Eigen::Matrix3d R;
    R.col(0) = H.col(0);
    R.col(1) = H.col(1);
    R.col(2) = H.col(0).cross(H.col(1));
    Eigen::JacobiSVD<Eigen::Matrix3d> polar(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    R = polar.matrixU() * polar.matrixV().transpose();
    if (R.determinant() < 0) return false;
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) out.R[3 * i + k] = R(i, k);
    for (int i = 0; i < 3; ++i) out.t[i] = H(i, 2);
    return std::isfinite(R.sum()) && std::isfinite(H.col(2).sum());
}

}  // namespace axcam
