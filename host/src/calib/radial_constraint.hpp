// radial_constraint.hpp — the radial constraint of a planar chart view about
// a known distortion centre, shared by the linear starts (Tezaur et al. §4.1
// (18)-(22): linear_init.hpp; Tardif et al. "HB" (11)-(12):
// hb_calibration.hpp) and the distortion-centre search (distortion_centre.hpp).
// A chart point's camera position P = R (X, Y, 0) + t lies on the ray of its
// image point q = (x, y) (relative to the centre), so (P1, P2) = s q, s > 0:
//     x (R21 X + R22 Y + t2) - y (R11 X + R12 Y + t1) = 0,
// homogeneous in M̄ = [R11 R12 t1; R21 R22 t2]. Neither the distortion f nor
// the viewpoint shift g enters it, so it holds for central and axial cameras
// alike. Also here: the distortion centre and rho_ref that the methods on
// correspondences (HB, RCC) share. Derivation: docs/hb-calibration.md.
#pragma once

#include <Eigen/Core>

#include "core/errors.hpp"
#include "core/session.hpp"

namespace axcam {

// The radial constraint of one view as a homogeneous system A h = 0 in
// h = (R11 R12 t1 R21 R22 t2), with the chart points centred on (X0, Y0) and
// divided by s (their RMS distance from (X0, Y0): point_spread.hpp), the image
// points relative to `centre` divided by scale_px (only scaled: the
// constraint needs its origin at the distortion centre).
struct RadialSystem {
    Eigen::MatrixXd A;
    double X0 = 0, Y0 = 0, s = 1;
};
// Rejected for collinear chart points. The view needs at least 6 corners (the
// caller's check, with its own minimum; fewer: std::invalid_argument).
Rejection radial_system(const View& view, const double centre[2], double scale_px, RadialSystem& system);

// h of A h = 0: the right singular vector of the smallest singular value.
// False when the next smallest is also ~0 (rank of A below 5).
bool radial_null_vector(const Eigen::MatrixXd& A, Eigen::VectorXd& h);

// What the radial constraint gives of a view's pose: all but t3 and the sign
// of (r31, r32). M̄ is scaled so that its block B is the upper-left block of a
// rotation (lambda = +-1/sigma1, Tardif (12), Tezaur's corrected (21)), with
// the sign for which most chart points lie in front along their rays
// ((P1, P2) . q > 0); c = sqrt(1 - (sigma2/sigma1)^2) v2 is (r31, r32) up to
// that sign, which the mirror pose flips.
struct RadialPose {
    Eigen::Matrix2d B = Eigen::Matrix2d::Identity();  // R11 R12; R21 R22
    Eigen::Vector2d t12 = Eigen::Vector2d::Zero();    // t1 t2, m
    Eigen::Vector2d c = Eigen::Vector2d::Zero();      // (r31, r32) for sign +1
    double sigma1 = 0, sigma2 = 0;                    // singular values of M̄'s block before scaling
    double votes = 0;                                 // over the corners: +1 in front, -1 not (>= 0)

    // The pose with (r31, r32) = sign c, r3 = r1 x r2, and the given t3.
    Pose pose(int sign, double t3) const;
};
// Rejected for collinear chart points, rank below 5 or no rotation block.
// Needs at least 6 corners (as radial_system).
Rejection radial_pose(const View& view, const double centre[2], double scale_px, RadialPose& out);

// The distortion centre (`given_centre`, or the image centre where NaN) into
// centre_out, and rho_ref (`given_rho_ref` if > 0, else the largest radius of
// a correspondence). Throws std::runtime_error naming `who` for a non-finite
// correspondence or none away from the centre.
double correspondence_radius(const Observations& obs, const double given_centre[2], double given_rho_ref,
                             const char* who, double centre_out[2]);

}  // namespace axcam
