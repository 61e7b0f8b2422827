// rig_eval.hpp — a rig of cameras judged by the array test (Tezaur et al.
// §5.2, Table 2; docs/rig.md "The array test"): chart corners triangulated
// by neighbouring cameras and predicted in the other cameras that detected
// them; and the cameras' poses against a synthetic rig's truth.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "axcam.h"
#include "core/rig.hpp"
#include "core/session.hpp"
#include "report/eval.hpp"
#include "sim/truth_lens.hpp"

namespace axcam {

// One camera of a rig, in the rig frame (metres): a pixel's ray, a point's
// pixel. False where the camera cannot (outside its valid radius, a point
// it does not see).
class ArrayCamera {
public:
    virtual ~ArrayCamera() = default;
    virtual bool unproject(const double uv[2], float origin[3], float direction[3]) const = 0;
    virtual bool project(const float point[3], double uv[2]) const = 0;
};

// A calibrated camera: its parameter file's model and pose, through the
// runtime (axc_unproject_rig, axc_project_rig). Throws std::runtime_error
// (check_axc) for parameters the runtime refuses.
class CalibratedCamera final : public ArrayCamera {
public:
    explicit CalibratedCamera(const axc_params& params);
    bool unproject(const double uv[2], float origin[3], float direction[3]) const override;
    bool project(const float point[3], double uv[2]) const override;

private:
    axc_model model_;
};

// A synthetic rig's true camera: its lens (double, exact) and its pose
// camera -> rig (X_rig = R X_camera + t).
class TrueCamera final : public ArrayCamera {
public:
    TrueCamera(const TruthLens& lens, const Pose& camera_to_rig);
    bool unproject(const double uv[2], float origin[3], float direction[3]) const override;
    bool project(const float point[3], double uv[2]) const override;

private:
    TruthModel lens_;
    Pose pose_;
};

// Prediction errors (px) of the array test and the predictions that could not
// be made ("lost"), by cause.
struct PredictionErrors {
    ErrorStats px;  // count: predictions made; failed: lost (the sum below)
    double under_1px_pct = NAN, over_5px_pct = NAN;  // of px.count; NaN over none
    int unprojected = 0;    // a pair's corner outside a camera's valid radius
    int near_parallel = 0;  // the pair's rays less than AXC_TRIANGULATION_MIN_ANGLE apart
    int behind = 0;         // the closest point lies behind a ray's origin
    int degenerate = 0;     // no closest point: rays parallel to float precision (under ~0.05 deg)
    int unprojectable = 0;  // a triangulated point the predicting camera does not project
    int lost() const { return unprojected + near_parallel + behind + degenerate + unprojectable; }
};

struct PairErrors {
    CameraPair pair;
    PredictionErrors errors;
};

struct ArrayTest {
    PredictionErrors all;
    std::vector<PairErrors> pairs;  // one per neighbouring pair, in the order given
    int sets = 0;                   // set names seen by three or more cameras
    int corners = 0;                // chart corners detected by three or more cameras
    int corners_without_pair = 0;   // of those, detected by no neighbouring pair: no prediction
};

// The array test: test[k] are camera k's detections (views matched across
// cameras by name, corners by their chart coordinates X, Y); neighbours index
// cameras. Throws std::invalid_argument if the sizes differ or a pair's index
// is out of range.
ArrayTest array_test(const std::vector<const ArrayCamera*>& cameras, const std::vector<Observations>& test,
                     const std::vector<CameraPair>& neighbours);

// Each camera's pose (camera -> rig) against the truth's, both expressed in
// the frame of camera rig_frame (so that a rig calibrated in another camera's
// frame than the truth's compares).
struct RigPoseErrors {
    std::vector<double> rotation_deg, translation_mm;  // per camera
    ErrorStats rotation, translation;                  // over the cameras
};

RigPoseErrors rig_pose_errors(const std::vector<Pose>& fitted, const std::vector<Pose>& truth, int rig_frame);

// A calibrated camera's pose camera -> rig from its parameters (identity
// without a RIG_POSE record).
Pose camera_to_rig(const axc_params& params);

}  // namespace axcam
