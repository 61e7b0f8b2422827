// linear_init.hpp — Tezaur et al. §4.1: linear initial estimate of the chart
// poses and of the distortion f and viewpoint shift g, from planar chart
// observations, with the sensor approximated by a translation to the image
// centre. Derivation: docs/calibration.md.
//
// How to add an initialisation method (a linear start for calibrate()):
//   1. A value for it in the start-method option of CalibrationOptions
//      (calibrate.hpp), with a line saying what it is and where it lives, and
//      the name the command line accepts for it (cli/).
//   2. A start function in its own calib/ file that returns a LinearInit (the
//      struct below: f and g coefficients with their powers, the centre,
//      rho_ref and one pose per view, view_used and warnings), as
//      linear_init() does here; a method with its own result type converts
//      it, as hb_to_linear_init() does for HB and RCC. Reuse what fits:
//      radial_constraint.hpp (the radial constraint, the correspondences'
//      centre and rho_ref), core/point_spread.hpp, core/pose_start.hpp.
//   3. Its case in Calibrator::linear_start() (calibrate.cpp), which
//      dispatches on the option; everything after the start is shared.
//   4. A test in tests/host (the start alone against the truth of a
//      synthetic session, as test_hb.cpp and test_rcc.cpp do, and through
//      calibrate()).
//   5. A docs page (as docs/hb-calibration.md): the equations in Axcam's
//      conventions and the measured accuracy; the method's name in
//      docs/axcam.md (calibrate --method).
#pragma once

#include <string>
#include <vector>

#include "core/session.hpp"

namespace axcam {

struct LinearInit {
    double centre[2] = {0, 0};            // image centre, px ((0, 0): centre of the top-left pixel)
    double rho_ref = 0;                   // normalisation radius of f and g, px
    std::vector<int> distortion_powers;   // powers of t = rho / rho_ref
    std::vector<int> shift_powers;
    std::vector<double> distortion;       // f: coefficient of each power, px
    std::vector<double> viewpoint_shift;  // g: coefficient of each power, m
    std::vector<Pose> poses;              // one per view; identity where unused
    std::vector<bool> view_used;
    std::vector<std::string> warnings;    // one per skipped view, with the reason
};

// rho_ref <= 0: the largest radius of any corner from the image centre.
// A view whose equations are degenerate (fewer than 6 corners, collinear
// chart points, rank-deficient (18), no consistent sign) is skipped with a
// warning. Throws std::runtime_error when fewer than 3 views remain or the
// joint system (23) is singular or gives f(0) <= 0.
// centre: the distortion centre assumed, px; null: the image centre.
LinearInit linear_init(const Observations& obs, const std::vector<int>& distortion_powers,
                       const std::vector<int>& shift_powers, double rho_ref = 0, const double* centre = nullptr);

}  // namespace axcam
