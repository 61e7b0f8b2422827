// coverage.hpp — how far a live fisheye calibration session has got: progress
// bars in the spirit of ROS camera_calibration's X / Y / Size / Skew, made for
// a fisheye with an image circle. Each accepted view (its detected corners)
// moves four measures, each a progress in [0, 1]:
//
//   periphery  the outer ring of the image circle (r >= 0.65 R) in 12 azimuth
//              sectors; a sector is covered once one view has >= 4 corners in
//              it. Progress = covered / reachable sectors (a sector is
//              unreachable if less than 10 % of its ring lies on the sensor).
//              What a fisheye calibration needs most: the distortion curve
//              near the edge of the field of view.
//   centre     views with >= 8 corners in the disc r < 0.35 R; 2 such views
//              are full (the principal point and the curve's start).
//   tilt       the range of chart tilts (chart normal against the line of
//              sight) seen in views whose centre (the corner nearest their
//              corners' centroid) lies inside the periphery ring
//              (r < 0.65 R); a range of 40 deg is full (tilt makes focal
//              length and distance separable).
//   distance   the range of chart distances seen in views whose centre lies
//              within 0.8 R; a factor 2 is full.
//
// Tilt and distance are estimated without a calibration: the corners are
// turned into rays by an assumed equidistant lens (r = f theta, the image
// circle at fov_deg / 2), projected onto the plane perpendicular to the ray of
// the corner nearest the view's centroid, and an affine map chart -> plane is
// fitted to the corners within 2 squares of that corner on the chart (>= 6).
// Its singular values s_max >= s_min give distance = 1 / s_max (metres, chart
// in metres: the tilt axis keeps its scale) and tilt = acos(s_min / s_max).
// The assumed lens is rough towards the rim (a real fisheye compresses more
// than equidistant there, which reads as tilt), hence the zones. Measured on
// the fisheye185 truth lens (tests): tilted charts within 1.5 deg of their
// true tilt, but frontal ones read up to 10 deg at 0.5 R and 20 deg at
// 0.65 R (acos is steep near 0), so a session of frontal charts only fills
// about half of the tilt bar; distances within 6 % inside 0.8 R.
//
// Enough data: every bar >= 0.99 and at least min_views views. Pure: no I/O.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "core/live_advice.hpp"
#include "core/session.hpp"

namespace axcam::capture {

struct CoverageOptions {
    // Image circle, px ((0, 0) the centre of the top-left pixel). NaN centre:
    // the image centre; radius NaN or <= 0: min(width, height) / 2.
    double circle_cx = NAN, circle_cy = NAN, circle_radius = NAN;
    // Field of view across the image circle, deg (tilt and distance only).
    double fov_deg = 180;
    int min_views = 15;
};

// The options with the defaults filled in for an image of this size.
CoverageOptions default_coverage_options(int width, int height);

// What one view contributes (also for a view that is only measured).
struct ViewCoverage {
    int corners = 0;          // corners used: finite, on the image
    unsigned sectors = 0;     // bit k: >= 4 corners in periphery sector k
    int new_sectors = 0;      // of those, reachable sectors not covered before
    int centre_corners = 0;   // corners in the centre disc
    double radius = NAN;      // the view's anchor corner's radius / R
    double tilt_deg = NAN;    // NaN: not measured or outside the tilt zone (r >= 0.65 R)
    double distance_m = NAN;  // NaN: not measured or outside the distance zone (r >= 0.8 R)
};

struct CoverageProgress {
    double periphery = 0, centre = 0, tilt = 0, distance = 0;  // each in [0, 1]
    int views = 0;       // views with at least one usable corner
    int min_views = 0;
    bool enough = false;
    int sectors_covered = 0, sectors_reachable = 0;
    unsigned sectors = 0;  // bit k: sector k covered
    int centre_views = 0;
    double tilt_min_deg = NAN, tilt_max_deg = NAN;
    double distance_min_m = NAN, distance_max_m = NAN;
};

// Sector k spans image azimuths [-180 + 30 k, -150 + 30 k) deg, azimuth
// measured from +u towards +v (down) about the circle centre.
constexpr int kCoverageSectors = 12;

class Coverage {
public:
    // std::invalid_argument for a non-positive image size or non-finite,
    // non-positive options (after the defaults are filled in).
    Coverage(int width, int height, CoverageOptions options = {});

    // A view's contribution without adding it. Corners off the image or
    // not finite are ignored; too few or collinear corners leave tilt and
    // distance NaN.
    ViewCoverage measure(const std::vector<Corner>& corners) const;
    // Adds a view (a view without usable corners changes nothing).
    ViewCoverage add(const std::vector<Corner>& corners);

    CoverageProgress progress() const;
    const CoverageOptions& options() const { return options_; }

private:
    CoverageOptions options_;
    int width_, height_;
    unsigned reachable_ = 0, covered_ = 0;
    int views_ = 0, centre_views_ = 0;
    double tilt_min_ = NAN, tilt_max_ = NAN, dist_min_ = NAN, dist_max_ = NAN;
};

// One terminal line per measure, then a views line, e.g.
//   periphery [##########----------]  50%  6/12 sectors
// `width`: bar characters (at least 1). Percentages are rounded down, so
// 100% means full.
std::string format_bars(const CoverageProgress& progress, int width = 20);

// The same on one line, for a status line redrawn in place:
//   "periphery 50% centre 100% tilt 35% distance 50% views 12/15"
std::string format_line(const CoverageProgress& progress);

// The capture advice (core/live_advice.hpp) for the status display. On a
// terminal (`map`): a head line, the regions of the image as a grid of
// digits, 9 where one more view helps most, 0 least, '.' outside the image
// field, the next views and, when raised, "add close views". Else one line:
//   "advice (12 views): uncertainty 0.452 px; next: a close view ...; add close views (...)"
std::string format_advice(const LiveAdvice& advice, bool map);

}  // namespace axcam::capture
