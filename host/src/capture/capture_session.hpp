// capture_session.hpp — a live calibration capture: frame sets from the rig
// (by our trigger pulses, an external strobe, button presses or free
// running), the chart detected in each frame, only sharp frames with a chart
// in a new place kept, saved durably, and the coverage shown as it grows.
#pragma once

#include <atomic>
#include <cstdio>
#include <string>
#include <vector>

#include "capture/rig.hpp"
#include "capture/v4l2_io.hpp"
#include "core/live_advice.hpp"

namespace axcam::capture {

struct CaptureOptions {
    std::vector<std::string> devices;
    CameraSettings camera;
    std::string board;          // chart spec (board.hpp)
    std::string dir;            // session folder
    bool resume = false;

    // At most one of these; none: free running.
    std::string trigger;        // CHIP:LINE output: we pulse it, every camera exposes
    std::string strobe;         // CHIP:LINE input: an external trigger source's edges
    std::string button;         // CHIP:LINE input: a push button, one set per press
    int trigger_width_us = 1000;
    double trigger_rate_hz = 2;  // pulse rate (upper bound: each set is processed first)

    int max_sets = 0;           // stop after this many saved sets (0: no limit)
    int max_attempts = 0;       // stop after this many frame sets looked at (0: no limit)
    bool stop_when_enough = false;
    double max_edge_width_px = 0;  // 0: the default threshold (sharpness.hpp)
    double min_move_px = 20;    // a kept view's corners moved this far (mean) from every saved one
    double sync_tolerance_ms = -1;  // frames of one set within this; < 0: automatic
    int frame_timeout_ms = 2000;    // no frame for this long: the camera is reported stalled
    double circle_radius_px = 0;    // coverage image circle; 0: min(W, H) / 2
    bool detect = true;         // false: keep every frame set (no chart check)
    // wip-advice: the capture advice (not owned; null: none). Each saved
    // view is handed to it; its newest advice is shown under the bars.
    AdviceSource* advice = nullptr;
};

struct CaptureResult {
    int sets_saved = 0;         // in this run
    int sets_total = 0;         // in the session, including resumed ones
    int attempts = 0;
    bool enough = false;
    bool interrupted = false;
    std::string stopped_by;     // why the run ended ("max sets", "interrupted", an error)
    int exit_code = 0;          // 0 done, 1 error (a lost device, a full disk), 130 interrupted
};

// Set by SIGINT/SIGTERM (install_interrupt_handler) or by a test: the run
// stops after the frame set in hand, saved or not, and returns.
extern std::atomic<bool> capture_interrupt;
void install_interrupt_handler();

// Runs the session; messages and progress go to `out` (redrawn in place when
// it is a terminal). Throws only for bad options and for cameras or GPIO
// lines that cannot be opened; failures once capturing (device lost, disk
// full, stalled camera) end the run with a message and exit_code 1, every
// frame saved before kept.
CaptureResult run_capture(const CaptureOptions& options, const V4l2Io& io, std::FILE* out);

}  // namespace axcam::capture
