// rig_calibration.hpp — joint calibration of a rig of cameras (docs/rig.md,
// docs/calibration.md "Rigs"): each camera calibrated alone (calibrate()),
// the cameras' relative poses from the sets they share (a robust consensus
// per pair, composed along a spanning tree from the rig-frame camera), then
// one Levenberg-Marquardt problem over every camera's intrinsics and pose
// (camera -> rig) and one chart pose per set (chart -> rig), shared by every
// camera that sees it.
#pragma once

#include <string>
#include <vector>

#include "calib/calibrate.hpp"
#include "core/session.hpp"

namespace axcam {

struct RigOptions {
    CalibrationOptions calibration;  // the model of every camera, as for one camera
    int rig_frame = 0;               // the camera whose frame is the rig frame
    // How many cameras are calibrated alone at once (0: one per hardware
    // thread; 1 with calibration.progress set, so its lines do not mix).
    // Each camera's result is its own: the count changes only the time.
    int threads = 0;
};

struct RigCameraResult {
    std::string file;              // the observations file, for messages and the report
    CalibrationResult alone;       // calibrate() on this camera's observations alone
    // In the array: params (has_pose = 1, rig_index, pose camera -> rig), the
    // views' poses (chart -> camera, composed), view_used, view_rms_px,
    // rms_px, layout, parameter_names/values; what the result gate reads.
    CalibrationResult array;
    Pose pose;                     // camera -> rig: X_rig = R X_camera + t
    double rotation_stddev_deg[3] = {0, 0, 0};     // of the angle-axis components; 0 for the rig frame
    double translation_stddev_mm[3] = {0, 0, 0};
    size_t views = 0, corners = 0;  // in the array
};

struct RigSetResult {
    std::string name;
    bool used = false;  // its chart pose is in the joint problem
    Pose pose;          // chart -> rig
    int cameras = 0;    // how many cameras' views of it are in the problem
    double rms_px = 0;  // over its corners in every camera
};

struct RigResult {
    int rig_frame = 0;
    std::vector<RigCameraResult> cameras;
    std::vector<RigSetResult> sets;  // in the order of their first appearance
    size_t outliers = 0;             // corners above outlier_px left out
    int iterations = 0;              // of the joint problem, all solves
    double solve_seconds = 0, covariance_seconds = 0, seconds = 0;
    std::vector<std::string> warnings;
};

// files[k] names observations[k] in messages. Throws std::invalid_argument
// for bad options (rig_frame out of range, fewer than 2 cameras) and
// std::runtime_error naming the camera's file for a set name given twice in
// one file or a camera that cannot be calibrated alone, and naming the
// cameras of each group for a rig that falls into groups sharing no set.
RigResult calibrate_rig(const std::vector<std::string>& files, const std::vector<Observations>& observations,
                        const RigOptions& options);

// ---- the pieces of the initialisation (tested on their own) ----------------

// One set's estimate of the pose of camera b in camera a (X_a = R X_b + t),
// from the chart's poses in both (chart -> camera): R = R_a R_b^T,
// t = t_a - R t_b.
Pose relative_pose(const Pose& chart_to_a, const Pose& chart_to_b);

// The robust consensus of estimates of one pose: the estimate with the most
// others within max_deg and max_m of it (ties: the smallest summed distance),
// averaged with those others (rotation: the chordal mean). *agreeing: how
// many estimates were averaged. Throws std::invalid_argument if empty.
Pose pose_consensus(const std::vector<Pose>& estimates, double max_deg = 1.0, double max_m = 0.005,
                    size_t* agreeing = nullptr);

// Two cameras that share sets, with the consensus pose of b in a.
struct RigLink {
    int a = 0, b = 0;
    size_t shared = 0;  // sets both cameras saw (and used alone)
    Pose b_in_a;
};

// Each camera's pose camera -> rig, composed along the spanning tree from
// `root` that prefers the links with the most shared sets. Throws
// std::runtime_error naming the cameras (labels) of each group if the links
// do not join every camera.
std::vector<Pose> compose_rig(int cameras, int root, const std::vector<RigLink>& links,
                              const std::vector<std::string>& labels);

}  // namespace axcam
