// rig_start.cpp — the start of a rig calibration: the cameras' relative
// poses from the sets they share (robust consensus per pair), composed along
// a spanning tree from the rig-frame camera (rig_calibration.hpp).
#include "calib/rig_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include <Eigen/Dense>

namespace axcam {

namespace {

using Mat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
using Vec3 = Eigen::Vector3d;

Mat3 rotation_of(const Pose& p) { return Eigen::Map<const Mat3>(p.R.data()); }
Vec3 translation_of(const Pose& p) { return Eigen::Map<const Vec3>(p.t.data()); }

Pose pose_of(const Mat3& R, const Vec3& t)
{
    Pose p;
    Eigen::Map<Mat3>(p.R.data()) = R;
    Eigen::Map<Vec3>(p.t.data()) = t;
    return p;
}

// Angle of R_a^T R_b, degrees.
double angle_between_deg(const Mat3& a, const Mat3& b)
{
    const double c = std::clamp(((a.transpose() * b).trace() - 1.0) / 2.0, -1.0, 1.0);
    return std::acos(c) * 180.0 / 3.14159265358979323846;
}

// The rotation nearest (Frobenius) to M: U diag(1, 1, det) V^T.
Mat3 nearest_rotation(const Mat3& M)
{
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
    return svd.matrixU() * D * svd.matrixV().transpose();
}

// Connected groups of cameras under the links, each in increasing order.
std::vector<std::vector<int>> groups_of(int cameras, const std::vector<RigLink>& links)
{
    std::vector<int> group(cameras);
    std::iota(group.begin(), group.end(), 0);
    for (bool changed = true; changed;) {  // propagate the smallest index
        changed = false;
        for (const RigLink& l : links) {
            const int g = std::min(group[l.a], group[l.b]);
            if (group[l.a] != g || group[l.b] != g) group[l.a] = group[l.b] = g, changed = true;
        }
    }
    std::vector<std::vector<int>> out;
    for (int k = 0; k < cameras; ++k) {
        auto it = std::find_if(out.begin(), out.end(), [&](const auto& g) { return group[g[0]] == group[k]; });
        if (it == out.end()) out.push_back({k});
        else it->push_back(k);
    }
    return out;
}

[[noreturn]] void refuse_groups(const std::vector<std::vector<int>>& groups, const std::vector<std::string>& labels)
{
    std::string list;
    for (size_t g = 0; g < groups.size(); ++g) {
        list += g == 0 ? "" : g + 1 == groups.size() ? " and " : ", ";
        list += "{";
        for (size_t i = 0; i < groups[g].size(); ++i) list += (i ? ", " : "") + labels[groups[g][i]];
        list += "}";
    }
    throw std::runtime_error("the rig falls into " + std::to_string(groups.size()) +
                             " groups of cameras that share no set with each other: " + list +
                             "; every camera must see some sets with another camera of the rig");
}

}  // namespace

Pose relative_pose(const Pose& chart_to_a, const Pose& chart_to_b)
{
    const Mat3 R = rotation_of(chart_to_a) * rotation_of(chart_to_b).transpose();
    return pose_of(R, translation_of(chart_to_a) - R * translation_of(chart_to_b));
}

Pose pose_consensus(const std::vector<Pose>& estimates, double max_deg, double max_m, size_t* agreeing)
{
    if (estimates.empty()) throw std::invalid_argument("pose_consensus: no estimate");
    const size_t n = estimates.size();
    auto agree = [&](size_t i, size_t j, double* distance) {
        const double deg = angle_between_deg(rotation_of(estimates[i]), rotation_of(estimates[j]));
        const double m = (translation_of(estimates[i]) - translation_of(estimates[j])).norm();
        *distance = deg / max_deg + m / max_m;
        return deg <= max_deg && m <= max_m;
    };
    size_t best = 0, best_count = 0;
    double best_sum = INFINITY;
    for (size_t i = 0; i < n; ++i) {
        size_t count = 0;
        double sum = 0, d = 0;
        for (size_t j = 0; j < n; ++j) count += agree(i, j, &d), sum += d;
        if (count > best_count || (count == best_count && sum < best_sum)) best = i, best_count = count, best_sum = sum;
    }
    Mat3 M = Mat3::Zero();
    Vec3 t = Vec3::Zero();
    size_t used = 0;
    for (size_t j = 0; j < n; ++j) {
        double d = 0;
        if (!agree(best, j, &d)) continue;
        M += rotation_of(estimates[j]);
        t += translation_of(estimates[j]);
        ++used;
    }
    if (agreeing) *agreeing = used;
    return pose_of(nearest_rotation(M), t / double(used));
}

std::vector<Pose> compose_rig(int cameras, int root, const std::vector<RigLink>& links,
                              const std::vector<std::string>& labels)
{
    std::vector<Pose> to_rig(cameras);
    std::vector<bool> placed(cameras, false);
    placed[root] = true;
    for (int done = 1; done < cameras; ++done) {
        const RigLink* next = nullptr;  // the link into the tree with the most shared sets
        for (const RigLink& l : links)
            if (placed[l.a] != placed[l.b] && (!next || l.shared > next->shared)) next = &l;
        if (!next) refuse_groups(groups_of(cameras, links), labels);
        // X_a = R X_b + t; camera -> rig of the new one from the placed one.
        const Mat3 R = rotation_of(next->b_in_a);
        const Vec3 t = translation_of(next->b_in_a);
        const bool a_placed = placed[next->a];
        const int from = a_placed ? next->a : next->b, to = a_placed ? next->b : next->a;
        const Mat3 R_to_from = a_placed ? R : Mat3(R.transpose());
        const Vec3 t_to_from = a_placed ? t : Vec3(-(R.transpose() * t));
        const Mat3 R_from = rotation_of(to_rig[from]);
        to_rig[to] = pose_of(R_from * R_to_from, R_from * t_to_from + translation_of(to_rig[from]));
        placed[to] = true;
    }
    return to_rig;
}

}  // namespace axcam
