// truth_lens.hpp — ground-truth lenses for synthetic sessions: exact (double)
// projection and back-projection through the sampled curves of a TruthLens
// (session.hpp), interpolated with natural cubic splines.
//
// These lenses are deliberately NOT members of the fitted model family: their
// radius and shift curves are smooth functions of the incidence angle, not
// polynomials of the image radius, so a fit leaves a real model error, as it
// does on a real lens.
#pragma once

#include <string>
#include <vector>

#include "core/session.hpp"

namespace axcam {

// Names accepted by make_truth_lens().
std::vector<std::string> truth_lens_names();

// "fisheye185", "fisheye185-central", "fullframe16mm" or "fisheye190-vga"
// (docs/host-files.md gives their curves). Throws std::invalid_argument for other names.
TruthLens make_truth_lens(const std::string& name);

// validate_truth_lens(): core/session.hpp (io/json_io checks truth.json with it).

// Natural cubic spline y(x) through (x_i, y_i), x strictly increasing.
// Outside [x_0, x_n] it continues with the end value and slope.
class Spline {
public:
    Spline() = default;
    Spline(std::vector<double> x, std::vector<double> y);
    double value(double x) const;
    double slope(double x) const;

private:
    size_t interval(double x) const;
    std::vector<double> x_, y_, m_;  // m_: second derivatives at the knots
};

// A TruthLens with its splines built once; the free functions below build one
// per call, which is fine for a few thousand calls.
class TruthModel {
public:
    explicit TruthModel(const TruthLens& lens);  // validates (std::invalid_argument)

    // P: a point (camera frame, metres) or, if direction, a direction / point
    // at infinity. False beyond the image circle's angle or for degenerate
    // points (the lens centre, points on the axis behind the lens).
    bool project(const double P[3], bool direction, double uv[2]) const;
    // The ray of a pixel: origin (0, 0, shift(theta)), unit direction.
    // False outside the image circle.
    bool unproject(const double uv[2], double origin[3], double dir[3]) const;

    double radius_px(double theta) const { return radius_.value(theta); }
    double shift_m(double theta) const { return shift_.value(theta); }
    double theta_of_radius(double radius_px) const;  // inverse of radius_px(theta)
    double theta_max() const { return theta_max_; }  // angle of the image circle
    const TruthLens& lens() const { return lens_; }

private:
    TruthLens lens_;
    Spline radius_, shift_;
    double theta_max_ = 0, circle_px_ = 0;
};

bool truth_project(const TruthLens& lens, const double P[3], bool direction, double uv[2]);
bool truth_unproject(const TruthLens& lens, const double uv[2], double origin[3], double dir[3]);

}  // namespace axcam
