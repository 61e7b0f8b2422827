// v4l2_camera.hpp — one V4L2 video-capture device driven with plain ioctls
// (<linux/videodev2.h>): capabilities, formats, frame sizes and rates, the
// controls that must stay fixed during a calibration, and mmap streaming with
// poll timeouts, sequence numbers, timestamps and dropped-frame counting.
// Every system call goes through a V4l2Io table (the test seam).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "capture/v4l2_io.hpp"

namespace axcam::capture {

// A failed device operation. `error` is the errno; device_lost() when the
// device has gone (unplugged: ENODEV, or ENXIO/EPIPE from some drivers).
class CameraError : public std::runtime_error {
public:
    CameraError(const std::string& message, int error) : std::runtime_error(message), error(error) {}
    bool device_lost() const;
    int error;
};

// "YUYV", "MJPG", ...; and back (throws std::invalid_argument for a name that
// is not four characters).
std::string fourcc_name(uint32_t fourcc);
uint32_t fourcc_from_name(const std::string& name);

struct FrameSize {
    uint32_t width = 0, height = 0;
    std::vector<double> fps;  // discrete rates, or {min, max} of a range
};

struct FormatInfo {
    uint32_t fourcc = 0;
    std::string description;
    bool compressed = false;
    std::vector<FrameSize> sizes;  // discrete sizes; a stepwise range as {min, max}
};

struct ControlInfo {
    uint32_t id = 0;
    std::string name;
    int32_t minimum = 0, maximum = 0, step = 1, default_value = 0, value = 0;
    bool is_menu = false, is_bool = false;
};

struct DeviceInfo {
    std::string path, driver, card, bus_info;
    uint32_t capabilities = 0;  // the device's own (device_caps when given)
    std::vector<FormatInfo> formats;
    std::vector<ControlInfo> controls;  // the ones axcam sets (exposure, gain, focus)
};

// The negotiated format: what the driver chose, which may differ from what
// was asked.
struct Format {
    uint32_t fourcc = 0, width = 0, height = 0, bytesperline = 0, sizeimage = 0;
};

// A dequeued buffer, valid until release(). `data` points into the mmap.
struct Frame {
    int index = -1;
    const uint8_t* data = nullptr;
    uint32_t bytesused = 0;
    uint32_t sequence = 0;
    int64_t timestamp_ns = 0;   // CLOCK_MONOTONIC (the driver's, or the dequeue time)
    bool driver_timestamp = false;  // false: the driver gave no monotonic timestamp
    uint32_t dropped_before = 0;    // sequence numbers skipped since the previous frame
    bool corrupt = false;       // V4L2_BUF_FLAG_ERROR: the data must not be used
};

enum class Wait { frame, timeout, again };

class V4l2Camera {
public:
    // Opens non-blocking and checks that the device captures video by
    // streaming. Throws CameraError naming the path.
    explicit V4l2Camera(const std::string& path, const V4l2Io& io = system_io());
    ~V4l2Camera();
    V4l2Camera(const V4l2Camera&) = delete;
    V4l2Camera& operator=(const V4l2Camera&) = delete;

    const std::string& path() const { return path_; }
    int fd() const { return fd_; }
    DeviceInfo info() const;

    // S_FMT; the driver may change any of it: the result is what it chose.
    Format set_format(uint32_t fourcc, uint32_t width, uint32_t height);
    Format format() const { return format_; }
    // S_PARM; returns the rate the driver chose (0 if it cannot set one).
    double set_frame_rate(double fps);

    // A control by id: false (and `note` says why) when the device lacks it;
    // the value is clamped to the control's range and stepped.
    bool set_control(uint32_t id, int32_t value, std::string& note);
    bool get_control(uint32_t id, int32_t& value) const;

    // REQBUFS (the driver may grant fewer), mmap, queue all, STREAMON.
    void start(unsigned buffers);
    void stop();  // STREAMOFF, unmap, free: safe to call twice, and after loss
    unsigned buffer_count() const { return unsigned(buffers_.size()); }
    bool streaming() const { return streaming_; }

    // Waits up to timeout_ms for a filled buffer and dequeues it. `again`
    // when the device woke the poll without a buffer (EAGAIN) or a transient
    // error (EIO) dropped one: call again. Throws CameraError when the
    // device is lost or fails otherwise.
    Wait next(int timeout_ms, Frame& frame);
    // Gives the buffer back to the driver.
    void release(const Frame& frame);

    uint64_t frames() const { return frames_; }          // dequeued, including corrupt ones
    uint64_t dropped() const { return dropped_; }        // sequence gaps
    uint64_t io_errors() const { return io_errors_; }    // EIO from DQBUF and corrupt buffers

private:
    int xioctl(unsigned long request, void* arg) const;
    [[noreturn]] void fail(const std::string& what, int error) const;
    void unmap_all();
    // unmap_all(), then fail(). error: the failed call's errno, passed as
    // fail_unmapped("CALL", errno): a literal allocates nothing that could change it.
    [[noreturn]] void fail_unmapped(const char* what, int error);

    std::string path_;
    const V4l2Io* io_;
    int fd_ = -1;
    std::string driver_, card_, bus_info_;
    uint32_t capabilities_ = 0;
    Format format_;
    struct Buffer {
        void* start = nullptr;
        size_t length = 0;
    };
    std::vector<Buffer> buffers_;
    bool streaming_ = false;
    bool have_sequence_ = false;
    uint32_t last_sequence_ = 0;
    uint64_t frames_ = 0, dropped_ = 0, io_errors_ = 0;
};

// Paths /dev/video0 ... /dev/video63 that open as video-capture devices.
std::vector<std::string> discover_cameras(const V4l2Io& io = system_io());

}  // namespace axcam::capture
