// live_advice.hpp — the capture advice as the live capture display takes it
// (capture/coverage.hpp format_advice) and the source it polls: plain data,
// so that capture/ shows what calib/ computes (calib/live_advice.hpp) without
// depending on it.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "core/session.hpp"

namespace axcam {

struct LiveAdvice {
    int views = 0;                  // views of the calibration behind it
    double uncertainty_px = NAN;    // RMS projection sigma over the image field, 0.3 m / 1 m / infinity
    bool near_flag = false;         // 0.3 m much less certain than infinity: add close views
    double near_ratio = 0;
    int cells_x = 0, cells_y = 0;   // regions of the image, row-major below
    std::vector<double> reduction;  // best fraction of the RMS one view there removes; NaN: outside the field
    std::vector<std::string> suggestions;  // the next views, best first, in words
};

// Where the capture loop hands its saved views and polls the newest advice.
// Both calls run on the frame loop: they must return at once.
class AdviceSource {
public:
    virtual ~AdviceSource() = default;
    virtual void add_view(int camera, int width, int height, const std::vector<Corner>& corners) = 0;
    // False while there is none yet for this camera.
    virtual bool latest(int camera, LiveAdvice* out) = 0;
};

}  // namespace axcam
