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

}  // namespace axcam
