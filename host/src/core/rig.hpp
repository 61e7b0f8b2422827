// rig.hpp — a rig of cameras in memory (docs/rig.md): its description
// (rig.json: the cameras, their files, the rig frame, the neighbour pairs of
// the array test) and a synthetic rig's truth (rig_truth.json).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/session.hpp"

namespace axcam {

// Two cameras that triangulate together in the array test (indices).
using CameraPair = std::array<int, 2>;

// Neighbours when none are given: the ring (k, k+1 mod n) for n >= 3, (0, 1)
// for two cameras, none for one.
std::vector<CameraPair> ring_neighbours(int cameras);

struct RigCamera {
    std::string name;  // "cam0"
    std::string file;  // its parameter file, relative to rig.json's folder (or absolute)
};

struct RigDescription {
    int rig_frame = 0;                  // the camera whose frame is the rig frame
    std::vector<RigCamera> cameras;
    std::vector<CameraPair> neighbours; // never empty for two or more cameras
};

// A pose placed in the rig: a camera's (camera -> rig) or a chart set's
// (chart -> rig). Pose's R, t read X_rig = R X + t here.
struct NamedPose {
    std::string name;
    Pose pose;
};

struct RigTruth {
    std::vector<NamedPose> cameras;    // camera -> rig; cameras[k] is DIR/<name>/
    std::vector<NamedPose> sets;       // chart -> rig, the calibration sets
    std::vector<NamedPose> test_sets;  // chart -> rig, the held-out sets
    std::vector<CameraPair> neighbours;
};

}  // namespace axcam
