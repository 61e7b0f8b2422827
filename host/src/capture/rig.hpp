// rig.hpp — the cameras of one capture session, opened and configured
// alike, and the frames that belong together: for a trigger edge (our pulse,
// an external strobe or a button press) each camera's first frame stamped at
// or after the edge, checked for a common exposure time.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "capture/session_store.hpp"
#include "capture/v4l2_camera.hpp"

namespace axcam::capture {

struct CameraSettings {
    uint32_t fourcc = 0;               // 0: the first of GREY, YUYV, NV12, MJPG the camera offers
    uint32_t width = 0, height = 0;    // 0: the largest size of that format
    double fps = 0;                    // 0: leave the camera's rate
    unsigned buffers = 4;
    int exposure_100us = -1;           // manual exposure in the V4L2 unit (100 us); -1: leave auto
    int gain = -1;                     // -1: leave
    int focus = -1;                    // -1: keep the current focus (autofocus is turned off unless keep_autofocus)
    bool keep_autofocus = false;
};

struct RigFrame {
    int camera = 0;
    cv::Mat grey;
    uint32_t sequence = 0;
    int64_t timestamp_ns = 0;
};

// What collect() found.
struct FrameSet {
    int64_t edge_ns = 0;
    std::vector<RigFrame> frames;      // the cameras that delivered, by camera index
    std::vector<std::string> missing;  // one reason per camera that did not
    double spread_ms = 0;              // largest timestamp difference among the frames
};

class Rig {
public:
    using Log = std::function<void(const std::string&)>;

    // Opens every device and negotiates the same format on each (the driver
    // may adjust it: what it chose is logged and used). Throws CameraError.
    Rig(const std::vector<std::string>& devices, const CameraSettings& settings, const V4l2Io& io, Log log);

    size_t size() const { return cameras_.size(); }
    V4l2Camera& camera(size_t k) { return *cameras_[k]; }
    SessionCamera description(size_t k) const;
    double frame_rate(size_t k) const { return fps_[k]; }

    void start();
    void stop();

    // Each camera's first frame stamped at or after edge_ns - slack_ns (older
    // ones belong to earlier edges: given back unused), waiting until
    // deadline_ns (CLOCK_MONOTONIC). Frames are copied out as grey images and
    // their buffers queued again at once. `keep_going` is polled between
    // waits (Ctrl-C). Throws CameraError when a device is lost.
    FrameSet collect(int64_t edge_ns, int64_t slack_ns, int64_t deadline_ns, const std::function<bool()>& keep_going);

    // Gives every filled buffer back unread (frames nobody will use).
    void flush();

    uint64_t dropped(size_t k) const { return cameras_[k]->dropped(); }

private:
    void configure(V4l2Camera& cam, const CameraSettings& s, size_t k);

    std::vector<std::unique_ptr<V4l2Camera>> cameras_;
    std::vector<double> fps_;
    const V4l2Io* io_;
    Log log_;
};

int64_t monotonic_now_ns();

}  // namespace axcam::capture
