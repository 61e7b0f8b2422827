// linear_init.hpp — Tezaur et al. §4.1: linear initial estimate of the chart
// poses and of the distortion f and viewpoint shift g, from planar chart
// observations, with the sensor approximated by a translation to the image
// centre. Derivation: docs/calibration.md.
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
