// grid_growth.hpp — checkerboard grids grown from X-corner candidates
// (saddle_points.hpp) by local topology alone: each corner's neighbours lie
// along its two edge directions, and the next corner along a grid line is
// predicted from the steps already taken (the line's last two steps, or the
// parallelogram of the neighbouring row), so the grid follows the bending of
// a fisheye's lines without any homography, pinhole or lens model.
// docs/detection.md ("Axcam's detector").
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "vision/saddle_points.hpp"

namespace axcam {

// A grown grid: cols x rows nodes, row-major; `point` index into the
// candidates or -1 where no corner was found (a hole or the bounding box's
// empty part). Grid index i runs along one edge direction, j along the other;
// their handedness in the image is not fixed.
struct GrownGrid {
    int cols = 0, rows = 0;
    std::vector<int> point;
    std::vector<cv::Point2f> p;  // pixel of each node (undefined where point < 0)
    int count() const;
    bool complete() const { return count() == cols * rows; }
};

struct GrowOptions {
    int max_seeds = 400;    // candidates tried as seeds (best score first)
    int min_corners = 6;    // smaller grids are dropped
};

// Grids from several seeds, every candidate in at most one grid, largest
// first. `smoothed`: the blurred grey image (CV_32F) the colours are read from.
std::vector<GrownGrid> grow_grids(const std::vector<SaddlePoint>& points, const cv::Mat& smoothed,
                                  const GrowOptions& options = {});

// The next corner from grown corner (i, j) by the step (di, dj): along the
// line (linear from one step back, quadratic from two, to follow its
// curvature) and across it (the parallelograms with the neighbouring lines),
// averaged. at(i, j): a grown corner's position, or nullptr. False if
// nothing around predicts it. Shared by grid_growth.cpp and
// charuco_labels.cpp, which grow grids of different nodes.
template <class At>
bool predict_next_corner(const At& at, int i, int j, int di, int dj, cv::Point2f& pred)
{
    const cv::Point2f& n = *at(i, j);
    cv::Point2f sum(0, 0);
    int k = 0;
    if (const cv::Point2f* b1 = at(i - di, j - dj)) {
        const cv::Point2f* b2 = at(i - 2 * di, j - 2 * dj);
        sum += b2 ? 3 * n - 3 * *b1 + *b2 : 2 * n - *b1;
        ++k;
    }
    for (int s = -1; s <= 1; s += 2) {
        const cv::Point2f* side = at(i + s * dj, j + s * di);
        const cv::Point2f* diag = at(i + di + s * dj, j + dj + s * di);
        if (side && diag) {
            sum += n + *diag - *side;
            ++k;
        }
    }
    if (!k) return false;
    pred = sum * (1.0f / float(k));
    return true;
}

}  // namespace axcam
