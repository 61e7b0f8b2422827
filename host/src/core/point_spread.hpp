// point_spread.hpp — where plane points lie and how far they spread: the
// centroid, the scatter matrix and the RMS distance from the centroid. The
// linear methods on chart points normalise with it (X = centroid + rms_radius
// Xh) and test it for collinearity; unlike hartley_normalisation
// (pose_start.hpp), which scales the mean distance to sqrt(2).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "core/session.hpp"

namespace axcam {

struct PointSpread {
    Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
    Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();  // sum of (p - centroid)(p - centroid)^T
    double rms_radius = 0;                               // sqrt(trace(scatter) / n); 0 for no points
};

PointSpread point_spread(const std::vector<Eigen::Vector2d>& points);
// Of the corners' chart points (X, Y).
PointSpread point_spread(const std::vector<Corner>& corners);

}  // namespace axcam
