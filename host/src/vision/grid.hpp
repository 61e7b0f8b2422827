// grid.hpp — a labelled (possibly partial) grid of chart corners and its
// checks: the handedness of its cells, and each corner against its
// neighbours along the two grid lines through it (docs/detection.md,
// "Validation"). Shared by the checkerboard and ChArUco paths of detect.cpp.
#pragma once

#include <algorithm>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace axcam {

// Pixel of corner (i, j) or absent.
struct Grid {
    int cols = 0, rows = 0;
    std::vector<cv::Point2f> p;
    std::vector<char> has;
    std::vector<double> sigma;  // the refinement's sigma_px (0: unknown)
    Grid(int c, int r) : cols(c), rows(r), p(size_t(c) * r), has(size_t(c) * r, 0), sigma(size_t(c) * r, 0) {}
    bool in(int i, int j) const { return i >= 0 && j >= 0 && i < cols && j < rows && has[size_t(j) * cols + i]; }
    const cv::Point2f& at(int i, int j) const { return p[size_t(j) * cols + i]; }
    void set(int i, int j, cv::Point2f q)
    {
        p[size_t(j) * cols + i] = q;
        has[size_t(j) * cols + i] = 1;
    }
    int count() const { return int(std::count(has.begin(), has.end(), 1)); }
};

// Mean distance from (i, j) to its present 4-neighbours, px (0 if none).
double local_square(const Grid& g, int i, int j);

// Where the neighbours of (i, j) along the grid line of `axis` (0: its row,
// 1: its column) put it, without using (i, j) itself: each prediction the
// validation compares the corner with (the line's bending from the parallel
// lines, interpolation or extrapolation along the line). Empty if too few
// neighbours are present.
std::vector<cv::Point2f> predict_on_line(const Grid& g, int i, int j, int axis);

// Lines of (i, j) that end there (0, 1 or 2): a neighbour missing on that
// axis. The validation's tolerance doubles per such line.
int line_ends(const Grid& g, int i, int j);

// cross(X step, Y step) summed over the cells with three corners present
// (> 0: the chart seen from its front, image y down); *minority: the number
// of cells of the other sign.
double orientation(const Grid& g, int* minority = nullptr);

// The labelling turned by `rot` quarter turns, after mirroring j first.
Grid transform(const Grid& g, int rot, bool mirror);

// Every cell turns the same way and the right way; every corner lies where
// its neighbours along each grid line through it put it (within `tolerance`
// local squares; twice that where the line ends at the corner). False with
// `reason` ("validation: ...", naming the corner furthest over its limit).
// *worst: the largest deviation over its limit's unit (tolerance-relative, in
// squares / (1 or 2)); *worst_corner: that named corner's index j * cols + i
// (-1 if the cells failed, not a corner).
bool validate_grid(const Grid& g, double tolerance, std::string& reason, double* worst = nullptr,
                   int* worst_corner = nullptr);

}  // namespace axcam
