// corner_truth.cpp — see corner_truth.hpp.
#include "sim/corner_truth.hpp"

#include <algorithm>
#include <cmath>

#include "sim/truth_lens.hpp"

namespace axcam {

double CornerError::norm() const { return std::hypot(du, dv); }

namespace {

std::vector<CornerError> errors_labelled(const TruthModel& truth, const Pose& pose, const BoardSpec& board,
                                         const std::vector<Corner>& corners, bool half_turn)
{
    std::vector<CornerError> out;
    const double W = (board.cols - 1) * board.square_m, H = (board.rows - 1) * board.square_m;
    for (const Corner& c : corners) {
        const double X = half_turn ? W - c.X : c.X, Y = half_turn ? H - c.Y : c.Y;
        double P[3], uv[2];
        pose.chart_to_camera(X, Y, P);
        if (!truth.project(P, false, uv)) continue;
        CornerError e;
        e.id = int(std::lround(c.Y / board.square_m)) * board.cols + int(std::lround(c.X / board.square_m));
        e.du = c.u - uv[0];
        e.dv = c.v - uv[1];
        out.push_back(e);
    }
    return out;
}

double median_norm(const std::vector<CornerError>& e)
{
    if (e.empty()) return INFINITY;
    std::vector<double> n;
    for (const CornerError& x : e) n.push_back(x.norm());
    std::nth_element(n.begin(), n.begin() + long(n.size() / 2), n.end());
    return n[n.size() / 2];
}

}  // namespace

std::vector<CornerError> corner_errors(const TruthModel& truth, const Pose& pose, const BoardSpec& board,
                                       const std::vector<Corner>& corners, bool* half_turn)
{
    std::vector<CornerError> best = errors_labelled(truth, pose, board, corners, false);
    bool turned = false;
    if (board.kind == BoardSpec::Checkerboard) {
        std::vector<CornerError> other = errors_labelled(truth, pose, board, corners, true);
        if (median_norm(other) < median_norm(best)) best.swap(other), turned = true;
    }
    if (half_turn) *half_turn = turned;
    return best;
}

}  // namespace axcam
