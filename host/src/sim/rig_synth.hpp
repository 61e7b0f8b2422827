// rig_synth.hpp — synthetic camera rigs (docs/rig.md "Synthetic rigs"): a
// ring of N outward-looking fisheyes or a stereo pair, each camera with its own
// lens (fisheye185 varied per camera) and a slightly wrong mounting, chart sets
// placed around the rig and seen by whichever cameras see enough of them, and
// held-out test sets seen by several cameras. Built from the single-camera
// pieces of synth.hpp; deterministic from the seed on every platform.
#pragma once

#include <string>
#include <vector>

#include "core/rig.hpp"
#include "core/session.hpp"
#include "sim/synth.hpp"

namespace axcam {

enum class RigLayout { ring, stereo };

struct RigSynthOptions {
    RigLayout layout = RigLayout::ring;
    int cameras = 6;           // ring: 3..64; stereo: 2
    double radius_m = 0.06;    // ring: optical centres from the rig axis
    double baseline_m = 0.12;  // stereo: along x, camera 1 to the right
    int sets = 0;              // chart placements; 0: 8 per camera (ring), 36 (stereo)
    int test_sets = -1;        // held-out placements; -1: 2 per camera (ring), 12 (stereo)
    // Rig centre to board centre, metres; both negative: from the cameras'
    // distance r to the rig centre, r + 0.29 to r + 1.44 (0.35 to 1.5 m for
    // the default ring).
    double min_distance_m = -1, max_distance_m = -1;
    // The board, noise, seed, tilt, min_corners and test points per depth of
    // each camera's views (its lens, views, distances and held-out views are
    // not used).
    SynthOptions view;
};

// Resolved defaults of o (sets, test sets, distances), as synthesize_rig uses them.
RigSynthOptions resolved(const RigSynthOptions& o);

// The cameras a test set must be seen by: 3, or 2 for a stereo pair.
int test_set_cameras(const RigSynthOptions& o);

// One camera of the rig as a single-camera session: observations (views
// named for their sets, only the sets it sees), truth (its lens, chart ->
// camera poses of its views, test points in its frame, and the test sets it
// sees as held-out views), the test sets' noisy corners.
struct RigCameraSession {
    std::string name;  // "cam0"
    SynthResult session;
    Observations test_observations;  // views named test_000, ... (the held-out views' corners)
};

struct RigSynthResult {
    std::vector<RigCameraSession> cameras;
    RigTruth truth;  // camera -> rig, chart -> rig of sets and test sets, ring_neighbours
};

// Throws std::invalid_argument for bad options, std::runtime_error if the sets
// cannot be placed (e.g. test sets no three cameras see).
RigSynthResult synthesize_rig(const RigSynthOptions& options);

}  // namespace axcam
