// pose_fit.hpp — the pose of one chart view for a fixed camera model, by
// least squares on the reprojection error (used by the evaluation to predict
// held-out views, mrcal-style: the pose absorbs what a model's frame differs
// by, so the remaining error is the model's own).
#pragma once

#include <functional>
#include <vector>

#include "core/session.hpp"

namespace axcam {

// Camera-frame point -> pixel; false when the model cannot project it.
using Projector = std::function<bool(const double P[3], double uv[2])>;

// Refines `start` (chart -> camera) to minimise the squared pixel error of
// the corners under `project`. Returns false if the solve fails or no corner
// can be projected at the start.
bool fit_pose(const std::vector<Corner>& corners, const Projector& project, const Pose& start, Pose& out);

}  // namespace axcam
