// pose_start.hpp — a chart view's pose without a previous estimate: the
// linear start that fit_pose (pose_fit.hpp) then refines, and the point
// normalisation every direct linear transform of the tool uses.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "axcam.h"
#include "core/session.hpp"

namespace axcam {

// Hartley's normalisation of plane points: T maps them to centroid 0 and mean
// distance sqrt(2) from it, which keeps a DLT's matrix well conditioned.
// False for no points or all points equal.
bool hartley_normalisation(const std::vector<Eigen::Vector2d>& points, Eigen::Matrix3d& T);

// The chart-to-camera pose whose homography best maps the chart corners onto
// the back-projected ray directions of their pixels (direct linear transform
// on d x (H p) = 0, central approximation: the viewpoint shift is ignored).
// False with fewer than 4 usable corners.
bool initial_pose(const axc_params& camera, const std::vector<Corner>& corners, Pose& out);

}  // namespace axcam
