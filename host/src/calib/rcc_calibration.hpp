// rcc_calibration.hpp — "RCC", the right-cone-constraint calibration of
// Tardif, Sturm, Trudeau, Roy, "Calibration of Cameras with Radially Symmetric
// Distortion", §II and §IV-B (Fig. 6): central (SVP) cameras, dense
// plane-image correspondences, known distortion centre. Each distortion
// circle's correspondences on the chart plane lie on a calibration conic
// (ellipse or hyperbola); a view's conics are all sections of right cones
// with one apex and one axis, which gives the view's pose in closed form; the
// opening angle of each cone then comes from every view at once.
// Derivation (ours; the paper's (18)-(25) are not used): docs/rcc-calibration.md.
#pragma once

#include <limits>
#include <vector>

#include "calib/hb_calibration.hpp"
#include "core/session.hpp"

namespace axcam {

struct RccOptions {
    // Distortion centre, px; NaN: the image centre ((w - 1) / 2, (h - 1) / 2).
    double centre[2] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
    double circle_spacing_px = 8;  // distortion circles at rho = k spacing, k >= 1 (at least
                                   // the grid step of the correspondences)
    int min_circle_points = 20;    // per view, for its conic to be fitted
    double min_arc_deg = 30;       // azimuth a circle's points must span in a view
    int min_view_conics = 5;       // conics a view needs for its pose
    double rho_ref = 0;            // <= 0: the largest correspondence radius
};

struct RccResult {
    // Per circle (knot) and per view, in HB's DISCRETE form: bin_rho = circle
    // radius, bin_f = f_d (negative past 90 deg), bin_shift = 0, bin_count =
    // correspondences on it over all views; poses, view_used, warnings. So
    // hb_to_params() and hb_to_linear_init() take it as it is.
    HbResult circles;
    std::vector<double> circle_theta;  // opening half-angle per circle, rad
    int ellipses = 0, hyperbolas = 0;  // calibration conics used for poses
};

// Throws std::invalid_argument for bad options, std::runtime_error when fewer
// than 3 views give a pose (sparse corners: "RCC needs dense correspondences").
// A view is skipped with a warning when it has fewer than min_view_conics
// usable conics, its conics share no axis, its optical centre does not come
// out in front of the plane, or its azimuths do not fit one roll angle.
RccResult rcc_calibrate(const Observations& obs, const RccOptions& options);

}  // namespace axcam
