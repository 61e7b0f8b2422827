// corner_truth.hpp — detected chart corners judged against the exact pixels:
// the truth lens's projection of each corner's chart point at the view's true
// pose. The detection tests, `make bench-detect` and tools/detect_accuracy
// share it.
#pragma once

#include <vector>

#include "core/session.hpp"
#include "vision/board.hpp"

namespace axcam {

class TruthModel;

// One detected corner's error: detected minus exact, px.
struct CornerError {
    int id = -1;
    double du = 0, dv = 0;
    double norm() const;
};

// The errors of the corners a detector found at the true pose (corners the
// truth cannot project are left out). A plain checkerboard with a half-turn
// symmetry can be labelled either way round by any detector (its corners
// carry no identity): the labelling with the smaller median error is judged.
// *half_turn (optional) tells which one it was.
std::vector<CornerError> corner_errors(const TruthModel& truth, const Pose& pose, const BoardSpec& board,
                                       const std::vector<Corner>& corners, bool* half_turn = nullptr);

}  // namespace axcam
