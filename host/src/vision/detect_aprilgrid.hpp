// detect_aprilgrid.hpp — Kalibr's AprilGrid (board.hpp): AprilTag 36h11 tags
// found with OpenCV's ArUco detector, each tag's four outer corners labelled by
// its id, checked against the neighbouring tags and refined to sub-pixel.
// Method, tolerances and the mapping to Kalibr's point ids: docs/detection.md.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/session.hpp"
#include "vision/board.hpp"
#include "vision/detect.hpp"

namespace axcam {

// One tag in the image: its place on the board (c-th column from the left,
// r-th row from the top) and its corners in the chart's order: top-left,
// top-right, bottom-right, bottom-left of the printed tag, i.e. corners
// (2c, 2r), (2c+1, 2r), (2c+1, 2r+1), (2c, 2r+1) of board.hpp's corner grid.
struct TagSeen {
    int id = -1;
    int c = 0, r = 0;
    std::array<cv::Point2f, 4> p;
    // The corners that refined to an X-junction; only these are returned.
    std::array<bool, 4> refined{{true, true, true, true}};
    // Its code could not be read: labelled by its place next to read tags.
    bool by_place = false;
};

// detect_view for an AprilGrid: true with the validated corners ordered by id;
// false with `reason` (corners then holds what was found, if anything).
bool detect_aprilgrid(const cv::Mat& grey, const BoardSpec& board, const DetectOptions& options,
                      std::vector<Corner>& corners, std::string& reason);

// The validation on its own (exposed for tests): every tag a convex quad that
// turns like the chart seen from its front, and every tag where its
// neighbouring tags put it. `tolerance`: a fraction of the tag's edge in px.
bool validate_tags(const std::vector<TagSeen>& tags, const BoardSpec& board, double tolerance, std::string& reason);

}  // namespace axcam
