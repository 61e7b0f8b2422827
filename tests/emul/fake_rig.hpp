// fake_rig.hpp — an emulated camera rig for tests: V4L2 cameras
// (fake_v4l2.cpp) and libgpiod 1.6 chips (fake_gpiod.cpp) that share one
// configuration and are wired together the way a real rig is: an edge on a
// GPIO line triggers every camera whose trigger input is on that line, and
// pulse generators stand for external triggers and buttons.
//
// Two ways in:
//  - preloaded over the axcam program (LD_PRELOAD=libaxcam_fake_rig.so with
//    AXCAM_FAKE_RIG=rig.json): the real syscalls and gpiod_* calls are
//    answered for the configured devices, everything else passes through;
//  - linked into a unit test, which calls fake_rig::load() and reaches the
//    cameras through the capture code's I/O seam (fake_rig::v4l2_io()).
//
// Configuration (JSON; every field optional unless marked):
// {
//   "cameras": [{
//     "path": "/dev/video0",                    (required)
//     "card": "Fake camera 0", "bus_info": "fake:0",
//     "frames": "DIR",          PNG files served in name order, looping; none: a moving test pattern
//     "formats": ["YUYV", "GREY", "NV12", "MJPG"],   the order ENUM_FMT reports
//     "sizes": [[W, H], ...],   discrete frame sizes (default: the frames' size)
//     "fps": [30, 15],          discrete frame intervals 1/fps for every size
//     "trigger": "gpiochip0:3", external trigger input: one frame per rising
//                               edge on that line, none without (default: free running)
//     "latency_us": 2000,       trigger edge (or frame start) to the frame being ready
//     "timestamp_jitter_us": 0, added to each frame's timestamp, uniform +-
//     "max_buffers": 32,        REQBUFS grants at most this many
//     "faults": {
//       "eagain_every": 0,      every Nth ready signal is spurious (poll says
//                               ready, DQBUF gives EAGAIN)
//       "drop": [10, 11],       frame numbers (0-based, counting produced
//                               frames) the sensor drops: sequence numbers skip
//       "eio": [20],            frame numbers whose DQBUF fails with EIO
//       "error_flag": [25],     frame numbers dequeued with V4L2_BUF_FLAG_ERROR
//       "enodev_after": 30      the device is unplugged after this many frames
//     }
//   }],
//   "gpio": {
//     "chips": [{"name": "gpiochip0", "label": "fake-gpio", "lines": 32,
//                "busy": {"7": "other-program"}}],
//     "generators": [{"line": "gpiochip0:5", "rate_hz": 10, "count": 100,
//                     "start_ms": 50, "width_us": 1000}]
//   }
// }
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "capture/v4l2_io.hpp"

namespace fake_rig {

// Loads (or replaces) the configuration; throws std::runtime_error on a bad
// file. Cameras and chips come back to their initial state (closed, no faults
// consumed). The preload library loads AXCAM_FAKE_RIG on first use.
void load(const std::string& path);
void load_json(const nlohmann::json& config);
const nlohmann::json& config();  // the loaded configuration ({} if none)

// CLOCK_MONOTONIC in nanoseconds: the clock of V4L2 timestamps
// (V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) and of gpiod line events.
int64_t now_ns();

// An edge on chip:line at ts_ns. Implemented by fake_v4l2.cpp: fires every
// camera whose "trigger" is that line (rising edges only). Called by
// fake_gpiod.cpp when a requested output changes value and for generator
// pulses.
void line_edge(const std::string& chip, unsigned line, bool rising, int64_t ts_ns);

// Delivers an edge on chip:line to the program if it has requested events on
// that line. Implemented by fake_gpiod.cpp (generators call it).
void gpio_input_edge(const std::string& chip, unsigned line, bool rising, int64_t ts_ns);

// Test inspection: the current value of a V4L2 control on a camera (by path),
// or false if the camera or control does not exist.
bool camera_control(const std::string& path, uint32_t id, int32_t& value);
// Number of rising edges the program has driven on an output line so far.
unsigned output_pulses(const std::string& chip, unsigned line);

// The emulated cameras behind the capture code's I/O seam: open() answers the
// configured paths (anything else: ENOENT), the other calls their handles.
const axcam::capture::V4l2Io& v4l2_io();

namespace detail {
// Called by load(): back to the initial state (closing every handle).
void v4l2_reset();
void gpiod_reset();
}  // namespace detail

}  // namespace fake_rig
