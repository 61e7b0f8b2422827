// charuco_labels.hpp — ChArUco corners from Axcam's saddle candidates
// (saddle_points.hpp), labelled by the markers that are read. A ChArUco
// board's inner corners are checkerboard X-junctions (the markers sit inside
// the white squares, away from them), so they are found where the markers
// are too small to read; each read marker names its white square, and so the
// four corners around it; from those the labelled grid is grown corner by
// corner along the grid lines. docs/detection.md ("ChArUco").
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "vision/board.hpp"
#include "vision/grid.hpp"
#include "vision/saddle_points.hpp"

namespace axcam {

// A read marker: its board id and its four image corners in OpenCV's order.
struct ReadMarker {
    int id = -1;
    std::vector<cv::Point2f> corners;
};

// marker_squares[id]: the board square (column a, row b; the board has
// cols + 1 by rows + 1 squares, square (0, 0) black) marker id lies in, and
// marker_object[id] its four corners on the board (x along the columns, y
// down, the square's units: square (a, b) spans [a, a + 1] x [b, b + 1]).
struct CharucoLayout {
    std::vector<cv::Point2i> square;
    std::vector<std::vector<cv::Point2f>> object;
};

// The board's corners on the saddle grid. Each read marker labels a grid of
// its own: its square's corners (the candidates nearest to where the
// marker's homography puts them), then the grid grown from them breadth
// first (each corner the candidate nearest to where its labelled neighbours
// put it, with an edge along the step, its dark squares where the label puts
// them, and the step running along a black-white edge). Two markers agree
// when most candidates their grids share carry the same labels, and disagree
// when no more than half do. A group of two or more agreeing markers labels
// its corners; a lone marker is not trusted (a misread id would label the
// whole grid wrong). Returns false with `reason` when two markers that both
// label disagree (another board, a board put together otherwise); a corner
// on which the labelling markers give different candidates, or that only
// one of them reaches, is left out. An empty `grid` (and true) when no two
// markers agree.
bool label_charuco_grid(const std::vector<SaddlePoint>& points, const cv::Mat& smoothed, const BoardSpec& board,
                        const CharucoLayout& layout, const std::vector<ReadMarker>& markers, Grid& grid,
                        std::string& reason);

}  // namespace axcam
