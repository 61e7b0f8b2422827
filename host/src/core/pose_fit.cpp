// pose_fit.cpp — see pose_fit.hpp. Numeric central differences: the
// projectors are smooth double-precision functions (the model mirror, the
// truth lens), and six parameters make automatic differentiation not worth
// a templated projector.
#include "core/pose_fit.hpp"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

namespace axcam {

namespace {

struct CornerResidual {
    const Corner* corner;
    const Projector* project;
    bool operator()(const double* pose, double* residual) const
    {
        const double chart[3] = {corner->X, corner->Y, 0}, *t = pose + 3;
        double P[3], uv[2];
        ceres::AngleAxisRotatePoint(pose, chart, P);
        for (int i = 0; i < 3; ++i) P[i] += t[i];
        if (!(*project)(P, uv)) return false;
        residual[0] = uv[0] - corner->u;
        residual[1] = uv[1] - corner->v;
        return true;
    }
};

}  // namespace

bool fit_pose(const std::vector<Corner>& corners, const Projector& project, const Pose& start, Pose& out)
{
    double pose[6];
    // Pose::R is row-major; ceres wants column-major for RotationMatrixToAngleAxis
    double Rc[9];
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) Rc[3 * k + i] = start.R[3 * i + k];
    ceres::RotationMatrixToAngleAxis(Rc, pose);
    for (int i = 0; i < 3; ++i) pose[3 + i] = start.t[i];

    ceres::Problem problem;
    int used = 0;
    for (const Corner& c : corners) {
        double r[2];
        CornerResidual f{&c, &project};
        if (!f(pose, r)) continue;  // not projectable at the start: leave it out
        problem.AddResidualBlock(
            new ceres::NumericDiffCostFunction<CornerResidual, ceres::CENTRAL, 2, 6>(new CornerResidual(f)),
            nullptr, pose);
        ++used;
    }
    if (used < 4) return false;
    ceres::Solver::Options options;
    options.linear_solver_type = ceres::DENSE_QR;
    options.max_num_iterations = 50;
    options.function_tolerance = 1e-14;
    options.parameter_tolerance = 1e-14;
    options.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    if (!summary.IsSolutionUsable()) return false;
    ceres::AngleAxisToRotationMatrix(pose, Rc);
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) out.R[3 * i + k] = Rc[3 * k + i];
    for (int i = 0; i < 3; ++i) out.t[i] = pose[3 + i];
    return true;
}

}  // namespace axcam
