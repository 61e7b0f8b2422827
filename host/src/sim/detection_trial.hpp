// detection_trial.hpp — chart detection judged on rendered sessions with
// exact ground truth: synthesize a session (no pixel noise, so its
// observations are the exact pixels of the corners in view), render every
// view, run detect_view and compare each corner found with its exact pixel
// (corner_truth.hpp). Shared by tools/detect_accuracy (`make
// detect-accuracy`, the figures of docs/detection.md) and the detection
// accuracy test (tests/host/test_detect_accuracy.cpp), so that both judge the
// same way.
#pragma once

#include <string>
#include <vector>

#include "sim/corner_truth.hpp"
#include "sim/render_chart.hpp"
#include "sim/synth.hpp"
#include "vision/board.hpp"
#include "vision/detect.hpp"

namespace axcam {

// A session to render: its synthesis, its board and its image formation.
struct DetectionCase {
    SynthOptions synth;
    BoardSpec board;
    ChartRenderOptions formation;
};

// The case of a lens and a board kind ("checkerboard" or "charuco"), seed 1:
// 14x10 at 40 mm and the default image formation, except fisheye190-vga
// (752x480), which needs a coarse board — 6x7 at 60 mm; ChArUco 117 mm with
// DICT_4X4_50 markers of 88 mm, whose bits stay above 2 px — and gets the hard
// image formation: blur 0.6..1.5 px drawn per image, noise 3 grey levels,
// JPEG quality 70.
DetectionCase detection_case(const std::string& lens, const std::string& kind, int views);

struct ViewOutcome {
    std::string name;
    int in_view = 0;       // corners of the board in the image (exact pixels)
    bool in_view60 = false;  // >= 60 % of the board's corners in view
    bool target = false;   // must be found: a plain board wholly in view, a ChArUco board >= 60 % in view
    bool found = false;
    std::string reason;    // detect_view's, when not found
    std::vector<CornerError> errors;
};

struct TrialSummary {
    int views = 0, in_view60 = 0, targets = 0, targets_found = 0, others_found = 0;
    size_t corners = 0;
    double median_du = 0, median_dv = 0;  // of |du|, |dv|, px
    double p99 = 0, max = 0;              // of the error's length, px
    int over_half_px = 0;                 // corners more than 0.5 px off
};

// Renders and detects every view of the case (detection on `threads`
// threads, one view each, OpenCV single-threaded; 0: all cores).
std::vector<ViewOutcome> run_detection_trial(const DetectionCase& c, const DetectOptions& options = {},
                                             int threads = 0);

TrialSummary summarize(const std::vector<ViewOutcome>& outcomes);

}  // namespace axcam
