// corner_noise.hpp — the corners' noise level of a session, estimated from the
// observations alone (no camera model, so that a bad model cannot hide it or
// inflate it): within a few squares of the chart the map chart point -> pixel
// is smooth (perspective and lens distortion are), the noise of each corner
// is not. Each corner is predicted by a local quadratic fit to its
// neighbours on the chart; the fit's residual at the corner, scaled by its
// degrees of freedom, has the corners' noise as its spread. Derivation:
// docs/calibration.md, "The result gate".
#pragma once

#include <cstddef>
#include <string>

#include "core/session.hpp"

namespace axcam {

struct NoiseOptions {
    double radius = 1.5;          // neighbourhood: chart points within radius x the view's pitch (3 x 3 corners)
    size_t max_fits_per_view = 400;  // larger views: about this many corners, evenly spread, are tested
    size_t min_fits = 30;         // fewer local fits in all: no estimate
};

struct NoiseEstimate {
    double sigma_px = 0;          // per pixel coordinate, 1 sigma; NaN when not estimated
    size_t fits = 0;              // local fits it is the spread of
    std::string why_not;          // when sigma_px is NaN: the reason
    bool estimated() const { return why_not.empty(); }
};

// sigma_px = 1.4826 x the median of the standardised residuals (u and v
// pooled) of the local fits of every view: a corner whose neighbours on the
// chart (within the radius: its 3 x 3 corners) span a quadratic and leave 3
// or more degrees of freedom gives one fit. A view whose chart points are not
// on a lattice (dense correspondences: exact pixels, measured screen points)
// is not used. No estimate (NaN and why_not) below min_fits fits.
NoiseEstimate estimate_corner_noise(const Observations& obs, const NoiseOptions& options = NoiseOptions());

}  // namespace axcam
