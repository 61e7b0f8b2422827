// point_spread.cpp — see point_spread.hpp.
#include "core/point_spread.hpp"

#include <cmath>

namespace axcam {

namespace {

Eigen::Vector2d plane_point(const Eigen::Vector2d& p) { return p; }
Eigen::Vector2d plane_point(const Corner& k) { return Eigen::Vector2d(k.X, k.Y); }

template <class Point>
PointSpread spread_of(const std::vector<Point>& points)
{
    PointSpread out;
    const size_t n = points.size();
    if (n == 0) return out;
    for (const Point& p : points) out.centroid += plane_point(p);
    out.centroid /= (double)n;
    for (const Point& p : points) {
        const Eigen::Vector2d e = plane_point(p) - out.centroid;
        out.scatter += e * e.transpose();
    }
    out.rms_radius = std::sqrt(out.scatter.trace() / (double)n);
    return out;
}

}  // namespace

PointSpread point_spread(const std::vector<Eigen::Vector2d>& points) { return spread_of(points); }
PointSpread point_spread(const std::vector<Corner>& corners) { return spread_of(corners); }

}  // namespace axcam
