// dropped_corners.hpp — the corners a calibration left out as gross errors
// (CalibrationResult::corner_dropped), counted by view and said in one line
// for the summary of axcam calibrate and the reports.
#pragma once

#include <string>
#include <vector>

#include "calib/calibrate.hpp"
#include "core/session.hpp"

namespace axcam {

struct ViewDrops {
    size_t view = 0;              // index into the observations' views
    std::vector<size_t> corners;  // indices of the dropped corners in that view
};

// The views with dropped corners, in view order.
std::vector<ViewDrops> drops_by_view(const CalibrationResult& r);
size_t dropped_count(const CalibrationResult& r);

// "7 corners dropped as gross errors (> 1.65 px = 5.5 sigma, sigma 0.300 px):
// view_03 (4), view_17 (3)" (a fixed outlier_px: "(> 1.00 px, the fixed
// threshold)"); at most `names` views named, the rest counted. Empty if none
// was dropped.
std::string dropped_summary(const Observations& obs, const CalibrationResult& r, size_t names = 12);

}  // namespace axcam
