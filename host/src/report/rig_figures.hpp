// rig_figures.hpp — pictures of a rig for its reports: the rig from above
// (cameras with their axes, the chart positions) and the array test's error
// per neighbouring pair.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/session.hpp"

namespace axcam {

// The rig seen from above (looking along +y, which points down in the rig
// frame: x to the right, z up the picture), to scale: each camera's centre,
// its optical axis (z, blue) and x axis (orange); the chart centres (grey).
// camera_poses: camera -> rig; chart_centres: rig frame, metres.
cv::Mat rig_top_view(const std::vector<Pose>& camera_poses, const std::vector<std::array<double, 3>>& chart_centres);

// One neighbouring pair's predictions in the array test.
struct PairErrorBar {
    std::string label;  // "0-1"
    double mean_px = 0, p90_px = 0;
    int count = 0;
};

// Bars of the mean and the 90th percentile per pair (pairs without a
// prediction are shown empty, labelled n/a).
cv::Mat pair_error_figure(const std::vector<PairErrorBar>& pairs, const std::string& title);

}  // namespace axcam
