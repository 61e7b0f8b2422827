// hb_calibration.hpp — "HB", the homography-based linear calibration of
// Tardif, Sturm, Trudeau, Roy, "Calibration of Cameras with Radially Symmetric
// Distortion", §II-C and §III-B (Fig. 4), for central (SVP) and axial
// non-central (NSVP) cameras, with the focal length per distortion circle f_d
// and the optical-centre offset t_d either per radius bin (DISCRETE, dense
// data) or as polynomials of the radius (POLYNOMIAL, sparse chart corners).
// Identity sensor, known distortion centre. Derivation: docs/hb-calibration.md.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "axcam.h"
#include "calib/linear_init.hpp"
#include "core/session.hpp"

namespace axcam {

struct HbOptions {
    enum class Form { discrete, polynomial };
    bool noncentral = true;                // NSVP: estimate t_d (the viewpoint shift g)
    Form form = Form::polynomial;
    // POLYNOMIAL: powers of t = rho / rho_ref. The shift has no t^0 term: that
    // is the gauge (g(0) = 0, the runtime's convention).
    std::vector<int> f_powers = {0, 2, 4, 6, 8, 10};
    std::vector<int> shift_powers = {2, 4};
    // DISCRETE: f_d (and t_d) at the knots rho = k bin_px, linear in between;
    // intervals [k, k+1) bin_px with fewer than min_bin_points
    // correspondences are left out. Gauge: t_d = 0 at the knot with the most
    // correspondences (HbResult::gauge_rho).
    double bin_px = 4;
    int min_bin_points = 3;
    // Distortion centre, px; NaN: the image centre ((w - 1) / 2, (h - 1) / 2).
    double centre[2] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
    double rho_ref = 0;                    // <= 0: the largest corner radius
    // false: the first two rows of (14c) per correspondence (the paper);
    // true: their radial combination only (drops the tangential part, which
    // carries no information on f_d, only noise).
    bool radial_rows = false;
};

struct HbResult {
    HbOptions::Form form = HbOptions::Form::polynomial;
    bool noncentral = false;
    double centre[2] = {0, 0};
    double rho_ref = 0;                  // px
    double rho_data = 0;                 // largest radius of a correspondence used, px
    std::vector<Pose> poses;             // per view; identity where unused
    std::vector<bool> view_used;
    std::vector<double> mu;              // per view: displacement mu_v of (13), m (NaN: unused,
                                         // or the optical axis parallel to the chart)
    std::vector<std::string> warnings;   // one per skipped view or dropped bin
    // POLYNOMIAL: coefficients of t^p, f in px, shift (g = t_d) in m.
    std::vector<int> f_powers, shift_powers;
    std::vector<double> f_coeffs, shift_coeffs;
    // DISCRETE: per knot, its radius, f_d, t_d (0 if central) and the number
    // of correspondences in its two intervals.
    std::vector<double> bin_rho, bin_f, bin_shift;
    std::vector<int> bin_count;
    double gauge_rho = 0;                // radius where t_d = 0 (POLYNOMIAL: 0)
    double rms = 0;                      // RMS residual of the joint system (14c), px m

    // f(rho) (px) and g(rho) (m): the polynomial, or linear interpolation
    // between bins (constant beyond the first and last).
    double focal_length(double rho) const;
    double shift(double rho) const;
};

// Throws std::invalid_argument for bad options, std::runtime_error when fewer
// than 3 views are usable or the joint system is singular. Views that are
// degenerate (fewer than 8 correspondences, collinear chart points, rank of
// (11) below 5, no clear choice among the 4 rotations) are skipped with a warning.
HbResult hb_calibrate(const Observations& obs, const HbOptions& options);

// The result as the starting point that calibrate.cpp builds from
// linear_init() (same fields, same conventions). POLYNOMIAL: as it is.
// DISCRETE (HB's or RCC's circles): f fitted over the knots, weighted by
// their counts, as a polynomial in t = rho / rho_ref with `f_powers`, the
// shift likewise with `shift_powers` (zero for a central result). Throws
// std::invalid_argument for fewer knots than coefficients.
LinearInit hb_to_linear_init(const HbResult& hb, const std::vector<int>& f_powers = {0, 2, 4, 6, 8, 10},
                             const std::vector<int>& shift_powers = {2, 4});

// The result as runtime parameters: identity sensor at the centre; POLYNOMIAL:
// AXC_RADIAL_POLY f and g; DISCRETE: AXC_RADIAL_TABLE f and g with `samples`
// uniform samples on [0, rho_max] (rho_max = 1.02 rho_data), interpolated
// from the bins (f at rho = 0 extrapolated as an even function). Returns the
// axc_model_init() code of the result.
int hb_to_params(const HbResult& hb, int image_width, int image_height, axc_params* out, int samples = 64);

}  // namespace axcam
