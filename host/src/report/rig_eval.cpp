// rig_eval.cpp — see rig_eval.hpp. Triangulation goes through the runtime
// (axc_triangulate, float), for the true cameras as for the calibrated ones,
// so that the floor and the calibrated row differ by the cameras alone.
#include "report/rig_eval.hpp"

#include <array>
#include <map>
#include <stdexcept>

#include <Eigen/Geometry>

#include "core/errors.hpp"

namespace axcam {

// ---- the cameras ---------------------------------------------------------------------

CalibratedCamera::CalibratedCamera(const axc_params& params)
{
    check_axc(axc_model_init(&model_, &params), "camera");
}

bool CalibratedCamera::unproject(const double uv[2], float origin[3], float direction[3]) const
{
    const float pixel[2] = {float(uv[0]), float(uv[1])};
    return axc_unproject_rig(&model_, pixel, origin, direction) == AXC_OK;
}

bool CalibratedCamera::project(const float point[3], double uv[2]) const
{
    float pixel[2];
    if (axc_project_rig(&model_, point, pixel, nullptr) != AXC_OK) return false;
    uv[0] = pixel[0], uv[1] = pixel[1];
    return true;
}

TrueCamera::TrueCamera(const TruthLens& lens, const Pose& camera_to_rig) : lens_(lens), pose_(camera_to_rig) {}

bool TrueCamera::unproject(const double uv[2], float origin[3], float direction[3]) const
{
    double o[3], d[3];
    if (!lens_.unproject(uv, o, d)) return false;
    for (int i = 0; i < 3; ++i) {
        const double* row = &pose_.R[3 * i];
        origin[i] = float(row[0] * o[0] + row[1] * o[1] + row[2] * o[2] + pose_.t[i]);
        direction[i] = float(row[0] * d[0] + row[1] * d[1] + row[2] * d[2]);
    }
    return true;
}

bool TrueCamera::project(const float point[3], double uv[2]) const
{
    // X_camera = R^T (X_rig - t)
    const double x[3] = {point[0] - pose_.t[0], point[1] - pose_.t[1], point[2] - pose_.t[2]};
    double P[3];
    for (int i = 0; i < 3; ++i) P[i] = pose_.R[i] * x[0] + pose_.R[3 + i] * x[1] + pose_.R[6 + i] * x[2];
    return lens_.project(P, false, uv);
}

Pose camera_to_rig(const axc_params& params)
{
    Pose p;
    if (!params.has_pose) return p;
    for (int i = 0; i < 9; ++i) p.R[i] = params.pose.rotation[i];
    for (int i = 0; i < 3; ++i) p.t[i] = params.pose.translation[i];
    return p;
}

// ---- the array test --------------------------------------------------------------------

namespace {

// A chart corner's place on the chart, in micrometres: the same corner in two
// cameras' files has the same X, Y up to the digits written.
using ChartPoint = std::pair<long long, long long>;

ChartPoint chart_point(const Corner& c) { return {std::llround(c.X * 1e6), std::llround(c.Y * 1e6)}; }

// One chart corner of one set: its pixel in each camera (nullptr: not detected).
using Sightings = std::vector<const Corner*>;

int detected_by(const Sightings& s)
{
    int n = 0;
    for (const Corner* c : s) n += c != nullptr;
    return n;
}

// The errors of one row (all pairs, or one) while they are collected.
struct Tally {
    std::vector<double> px;
    PredictionErrors counts;
};

PredictionErrors finish(Tally& t)
{
    PredictionErrors e = t.counts;
    e.px = error_stats(t.px, e.lost());
    if (t.px.empty()) return e;
    int under = 0, over = 0;
    for (double x : t.px) under += x < 1, over += x > 5;
    e.under_1px_pct = 100.0 * under / double(t.px.size());
    e.over_5px_pct = 100.0 * over / double(t.px.size());
    return e;
}

// The corner triangulated by pair (a, b) and predicted in every other camera
// that detected it: errors and losses into both tallies.
void predict(const std::vector<const ArrayCamera*>& cameras, const Sightings& s, const CameraPair& pair,
             Tally& all, Tally& of_pair)
{
    const int others = detected_by(s) - 2;
    auto lose = [&](int PredictionErrors::*cause, int n) { all.counts.*cause += n, of_pair.counts.*cause += n; };
    float origins[2][3], directions[2][3];
    for (int i = 0; i < 2; ++i) {
        const Corner* c = s[size_t(pair[i])];
        const double uv[2] = {c->u, c->v};
        if (!cameras[size_t(pair[i])]->unproject(uv, origins[i], directions[i]))
            return lose(&PredictionErrors::unprojected, others);
    }
    float point[3];
    uint32_t flags = 0;
    if (axc_triangulate(origins, directions, 2, point, &flags) != AXC_OK)
        return lose(&PredictionErrors::degenerate, others);
    if (flags & AXC_TRIANGULATION_NEAR_PARALLEL) return lose(&PredictionErrors::near_parallel, others);
    if (flags & AXC_TRIANGULATION_BEHIND) return lose(&PredictionErrors::behind, others);
    for (size_t k = 0; k < s.size(); ++k) {
        if (!s[k] || int(k) == pair[0] || int(k) == pair[1]) continue;
        double uv[2];
        if (!cameras[k]->project(point, uv)) {
            lose(&PredictionErrors::unprojectable, 1);
            continue;
        }
        const double e = std::hypot(uv[0] - s[k]->u, uv[1] - s[k]->v);
        all.px.push_back(e);
        of_pair.px.push_back(e);
    }
}

// Each set's views by name: views[k] is camera k's view of it (nullptr: none).
std::map<std::string, std::vector<const View*>> sets_by_name(const std::vector<Observations>& test)
{
    std::map<std::string, std::vector<const View*>> sets;
    for (size_t k = 0; k < test.size(); ++k)
        for (const View& v : test[k].views) {
            auto& views = sets.emplace(v.name, std::vector<const View*>(test.size(), nullptr)).first->second;
            if (views[k])
                throw std::runtime_error("camera " + std::to_string(k) + "'s test observations name two views '" +
                                         v.name + "': a set is one view in each camera");
            views[k] = &v;
        }
    return sets;
}

// The corners of one set, matched across the cameras by chart coordinates.
std::map<ChartPoint, Sightings> corners_of(const std::vector<const View*>& views)
{
    std::map<ChartPoint, Sightings> corners;
    for (size_t k = 0; k < views.size(); ++k) {
        if (!views[k]) continue;
        for (const Corner& c : views[k]->corners)
            corners.emplace(chart_point(c), Sightings(views.size(), nullptr)).first->second[k] = &c;
    }
    return corners;
}

void check_sizes(size_t cameras, size_t test, const std::vector<CameraPair>& neighbours)
{
    if (test != cameras)
        throw std::invalid_argument("array test: " + std::to_string(test) + " test observations for " +
                                    std::to_string(cameras) + " cameras");
    for (const CameraPair& p : neighbours)
        for (int k : p)
            if (k < 0 || size_t(k) >= cameras)
                throw std::invalid_argument("array test: camera " + std::to_string(k) + " of a neighbour pair is not one of the " +
                                            std::to_string(cameras) + " cameras");
}

}  // namespace

ArrayTest array_test(const std::vector<const ArrayCamera*>& cameras, const std::vector<Observations>& test,
                     const std::vector<CameraPair>& neighbours)
{
    check_sizes(cameras.size(), test.size(), neighbours);
    ArrayTest out;
    Tally all;
    std::vector<Tally> of_pair(neighbours.size());
    for (const auto& set : sets_by_name(test)) {
        int seen_by = 0;
        for (const View* v : set.second) seen_by += v != nullptr;
        if (seen_by < 3) continue;
        ++out.sets;
        for (const auto& corner : corners_of(set.second)) {
            const Sightings& s = corner.second;
            if (detected_by(s) < 3) continue;
            ++out.corners;
            bool predicted = false;
            for (size_t p = 0; p < neighbours.size(); ++p) {
                if (!s[size_t(neighbours[p][0])] || !s[size_t(neighbours[p][1])]) continue;
                predict(cameras, s, neighbours[p], all, of_pair[p]);
                predicted = true;
            }
            out.corners_without_pair += !predicted;
        }
    }
    out.all = finish(all);
    for (size_t p = 0; p < neighbours.size(); ++p) out.pairs.push_back({neighbours[p], finish(of_pair[p])});
    return out;
}

// ---- the poses against the truth ---------------------------------------------------------

namespace {

Eigen::Isometry3d isometry(const Pose& p)
{
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(p.R.data());
    T.translation() = Eigen::Map<const Eigen::Vector3d>(p.t.data());
    return T;
}

}  // namespace

RigPoseErrors rig_pose_errors(const std::vector<Pose>& fitted, const std::vector<Pose>& truth, int rig_frame)
{
    if (fitted.size() != truth.size() || rig_frame < 0 || size_t(rig_frame) >= fitted.size())
        throw std::invalid_argument("rig poses: " + std::to_string(fitted.size()) + " fitted, " +
                                    std::to_string(truth.size()) + " true, rig frame " + std::to_string(rig_frame));
    const Eigen::Isometry3d fitted_frame = isometry(fitted[size_t(rig_frame)]).inverse();
    const Eigen::Isometry3d true_frame = isometry(truth[size_t(rig_frame)]).inverse();
    RigPoseErrors e;
    for (size_t k = 0; k < fitted.size(); ++k) {
        const Eigen::Isometry3d f = fitted_frame * isometry(fitted[k]), t = true_frame * isometry(truth[k]);
        const Eigen::AngleAxisd d(Eigen::Matrix3d(f.linear().transpose() * t.linear()));
        e.rotation_deg.push_back(d.angle() * 180 / M_PI);
        e.translation_mm.push_back(1000 * (f.translation() - t.translation()).norm());
    }
    e.rotation = error_stats(e.rotation_deg);
    e.translation = error_stats(e.translation_mm);
    return e;
}

}  // namespace axcam
