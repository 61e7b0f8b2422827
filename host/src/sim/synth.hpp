// synth.hpp — synthetic calibration sessions: chart views through a
// ground-truth lens (truth_lens.hpp), with pixel noise, partly visible charts
// and held-out test points at several depths. Deterministic from the seed on
// every platform (mt19937_64 and our own uniform/normal transforms; the
// std:: distributions differ between standard libraries).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/rng.hpp"
#include "core/session.hpp"

namespace axcam {

struct SynthOptions {
    std::string lens = "fisheye185";  // see truth_lens_names()
    int views = 36;
    double noise_px = 0.3;            // Gaussian sigma per pixel coordinate
    uint64_t seed = 1;
    int board_cols = 14, board_rows = 10;  // inner corners
    double square_m = 0.04;
    // > 0: the chart is an AprilGrid (board.hpp): board_cols x board_rows
    // corners (even counts, two per tag), tags of edge square_m, tag_spacing
    // x square_m apart. 0: a plain grid of squares.
    double tag_spacing = 0;
    double min_distance_m = 0.3, max_distance_m = 1.0;  // camera to board centre
    double max_tilt_deg = 60;         // board normal away from the line of sight
    int min_corners = 15;             // views with fewer visible corners are redrawn
    int test_points_per_depth = 500;  // for each of 0.3, 0.5, 1, 3 m and infinity
    int heldout_views = 12;           // chart views kept out of observations.json
};

struct SynthResult {
    Observations observations;
    Truth truth;  // lens, one pose per view, view names, test points
};

// Throws std::invalid_argument for bad options or an unknown lens, and
// std::runtime_error if the charts cannot be placed (board far too large).
SynthResult synthesize(const SynthOptions& options);

// Dense plane-image correspondences of the same session, as `axcam decode`
// gives them from Gray-code pictures of a flat screen held where each chart
// was (docs/dense-correspondences.md): for every pixel on a grid of step
// step_px inside the image circle whose true ray meets the screen (the
// board's inner-corner area, width_m x height_m from its origin corner;
// <= 0: that area), the screen point, with Gaussian noise of sigma_m (metres)
// on X and Y; the pixel is exact unless pixel_sigma_px > 0 (then Gaussian
// noise on u and v as well, a stand-in for noise stated in pixels). Same
// views, names and order as session.observations. Deterministic from the seed.
Observations synthesize_dense(const SynthResult& session, const SynthOptions& options, double step_px,
                              double sigma_m, double width_m = 0, double height_m = 0, double pixel_sigma_px = 0);

// ---- the pieces of a session, shared with the rigs (rig_synth.hpp) ------------
class TruthModel;

// std::invalid_argument naming what is wrong with o (synthesize() checks it).
void check_synth_options(const SynthOptions& o);

// A chart facing the viewer at the origin: its centre (board_centre in chart
// coordinates) at distance dist along the unit vector sight, its rows roughly
// along +y, rolled by up to 45 deg and tilted by up to max_tilt_deg about a
// random in-plane axis; the viewer sees its front (the chart's -Z side).
Pose chart_facing(Rng& rng, const std::array<double, 3>& sight, double dist, double max_tilt_deg,
                  const std::array<double, 3>& board_centre);

// The board corners (o's board) a lens sees at pose (chart -> camera), exact
// pixels: in front of the lens by at least 0.1 m, projected, on the sensor.
std::vector<Corner> visible_corners(const TruthModel& truth, const Pose& pose, const SynthOptions& o);

// noisy = exact with Gaussian pixel noise; a corner whose noisy pixel leaves
// the sensor is dropped from both.
void add_corner_noise(const TruthLens& lens, double noise_px, Rng& rng, View& exact, View& noisy);

// o.test_points_per_depth held-out points at each of 0.3, 0.5, 1, 3 m and
// infinity, in the lens's frame, with their true pixels.
std::vector<TestPoint> synth_test_points(const TruthModel& truth, const SynthOptions& o, Rng& rng);

}  // namespace axcam
