// test_fake_v4l2.cpp — the emulated V4L2 camera (tests/emul/fake_v4l2.cpp)
// behaves as the V4L2 specification says a capture driver does: format
// negotiation, enumeration, controls, buffer allocation and streaming,
// frame content in every format, triggered frames, and the configured faults.
#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <stdlib.h>
#include <sys/mman.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "emul/fake_rig.hpp"

// CMocka last: it defines macros (fail, ...) that clash with the C++ library.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const axcam::capture::V4l2Io& io() { return fake_rig::v4l2_io(); }

// errno of a failed call, 0 for success.
int error_of(int r) { return r == 0 ? 0 : errno; }

// The frame every test camera serves as file i: a smooth gradient (JPEG keeps
// it well) whose level says which file it is.
cv::Mat frame_image(int i, int w, int h)
{
    cv::Mat m(h, w, CV_8UC1);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) m.at<uint8_t>(y, x) = uint8_t(40 * i + x + y);
    return m;
}

// A directory of n PNG frames, removed afterwards.
struct FrameDir {
    fs::path path;
    std::vector<cv::Mat> images;
    FrameDir(int n, int w, int h)
    {
        std::string t = (fs::temp_directory_path() / "axcam_fake_v4l2_XXXXXX").string();
        if (!mkdtemp(t.data())) fail_msg("mkdtemp failed");
        path = t;
        for (int i = 0; i < n; ++i) {
            images.push_back(frame_image(i, w, h));
            cv::imwrite((path / ("frame_" + std::to_string(i) + ".png")).string(), images.back());
        }
    }
    ~FrameDir() { fs::remove_all(path); }
};

bool same_bytes(const uint8_t* data, const cv::Mat& m)
{
    for (int y = 0; y < m.rows; ++y)
        if (std::memcmp(data + size_t(y) * size_t(m.cols), m.ptr<uint8_t>(y), size_t(m.cols)) != 0) return false;
    return true;
}

void load(const json& camera) { fake_rig::load_json({{"cameras", json::array({camera})}}); }

// One open handle, with the usual streaming sequence around it.
struct Device {
    int fd = -1;
    std::vector<std::pair<void*, size_t>> maps;

    explicit Device(const char* path = "/dev/video0", int flags = O_RDWR | O_NONBLOCK)
    {
        fd = io().open(path, flags);
        if (fd < 0) fail_msg("open %s: %s", path, std::strerror(errno));
    }
    ~Device()
    {
        unmap();
        if (fd >= 0) io().close(fd);
    }
    int ioctl(unsigned long request, void* arg) { return error_of(io().ioctl(fd, request, arg)); }

    v4l2_pix_format set_format(uint32_t fourcc, uint32_t w, uint32_t h)
    {
        v4l2_format f{};
        f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        f.fmt.pix.pixelformat = fourcc;
        f.fmt.pix.width = w;
        f.fmt.pix.height = h;
        assert_int_equal(ioctl(VIDIOC_S_FMT, &f), 0);
        return f.fmt.pix;
    }
    unsigned request(unsigned count)
    {
        v4l2_requestbuffers rb{};
        rb.count = count;
        rb.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        rb.memory = V4L2_MEMORY_MMAP;
        assert_int_equal(ioctl(VIDIOC_REQBUFS, &rb), 0);
        return rb.count;
    }
    v4l2_buffer query(unsigned index)
    {
        v4l2_buffer b{};
        b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        b.memory = V4L2_MEMORY_MMAP;
        b.index = index;
        assert_int_equal(ioctl(VIDIOC_QUERYBUF, &b), 0);
        return b;
    }
    int queue(unsigned index)
    {
        v4l2_buffer b{};
        b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        b.memory = V4L2_MEMORY_MMAP;
        b.index = index;
        return ioctl(VIDIOC_QBUF, &b);
    }
    int streamon()
    {
        int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        return ioctl(VIDIOC_STREAMON, &type);
    }
    int streamoff()
    {
        int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        return ioctl(VIDIOC_STREAMOFF, &type);
    }
    // REQBUFS, mmap and queue every buffer, STREAMON: the buffers granted.
    unsigned start(unsigned count)
    {
        const unsigned n = request(count);
        for (unsigned i = 0; i < n; ++i) {
            const v4l2_buffer b = query(i);
            void* p = io().mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd, off_t(b.m.offset));
            assert_true(p != MAP_FAILED);
            maps.emplace_back(p, b.length);
            assert_int_equal(queue(i), 0);
        }
        assert_int_equal(streamon(), 0);
        return n;
    }
    void unmap()
    {
        for (auto& m : maps) io().munmap(m.first, m.second);
        maps.clear();
    }
    void stop()
    {
        assert_int_equal(streamoff(), 0);
        unmap();
        request(0);
    }
    // poll, then DQBUF: 0 with b filled, or the errno (ETIMEDOUT if poll timed out).
    int next(v4l2_buffer& b, int timeout_ms = 2000, short* revents = nullptr)
    {
        pollfd p{fd, POLLIN, 0};
        const int r = io().poll(&p, 1, timeout_ms);
        if (revents) *revents = p.revents;
        if (r == 0) return ETIMEDOUT;
        assert_int_equal(r, 1);
        b = v4l2_buffer{};
        b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        b.memory = V4L2_MEMORY_MMAP;
        return ioctl(VIDIOC_DQBUF, &b);
    }
    // The next frame, skipping spurious wake-ups; requeue it with queue().
    v4l2_buffer frame()
    {
        v4l2_buffer b{};
        for (int tries = 0; tries < 100; ++tries) {
            const int e = next(b);
            if (e == 0) return b;
            if (e != EAGAIN) fail_msg("waiting for a frame: %s", std::strerror(e));
        }
        fail_msg("no frame");
        return b;
    }
    const uint8_t* data(unsigned index) const { return static_cast<const uint8_t*>(maps.at(index).first); }
};

int64_t timestamp_ns(const v4l2_buffer& b)
{
    return int64_t(b.timestamp.tv_sec) * 1000000000 + int64_t(b.timestamp.tv_usec) * 1000;
}

std::string text(const uint8_t* s) { return reinterpret_cast<const char*>(s); }

void sleep_ms(int ms) { std::this_thread::sleep_for(std::chrono::milliseconds(ms)); }

// --- tests -----------------------------------------------------------------

void test_open_and_querycap(void**)
{
    load({{"path", "/dev/video0"}, {"card", "Left camera"}, {"bus_info", "usb-0000:00:14.0-1"}});
    assert_int_equal(io().open("/dev/video9", O_RDWR), -1);
    assert_int_equal(errno, ENOENT);

    Device dev;
    v4l2_capability cap{};
    assert_int_equal(dev.ioctl(VIDIOC_QUERYCAP, &cap), 0);
    assert_string_equal(text(cap.driver).c_str(), "axcam-fake");
    assert_string_equal(text(cap.card).c_str(), "Left camera");
    assert_string_equal(text(cap.bus_info).c_str(), "usb-0000:00:14.0-1");
    assert_true(cap.capabilities & V4L2_CAP_DEVICE_CAPS);
    assert_int_equal(cap.device_caps & (V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING),
                     V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING);
    assert_false(cap.device_caps & (V4L2_CAP_READWRITE | V4L2_CAP_VIDEO_CAPTURE_MPLANE));

    v4l2_std_id std = 0;
    assert_int_equal(dev.ioctl(VIDIOC_G_STD, &std), ENOTTY);  // what a driver lacks
    v4l2_format f{};
    f.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    assert_int_equal(dev.ioctl(VIDIOC_G_FMT, &f), EINVAL);

    // Another handle on the same camera; closing twice is EBADF.
    const int second = io().open("/dev/video0", O_RDWR);
    assert_true(second >= 0 && second != dev.fd);
    assert_int_equal(io().close(second), 0);
    assert_int_equal(io().close(second), -1);
    assert_int_equal(errno, EBADF);
}

void test_enumeration(void**)
{
    load({{"path", "/dev/video0"}, {"formats", {"GREY", "MJPG", "YUYV"}}, {"sizes", {{64, 48}, {32, 24}}},
          {"fps", {60, 30}}});
    Device dev;
    const uint32_t want[] = {V4L2_PIX_FMT_GREY, V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_YUYV};
    for (uint32_t i = 0;; ++i) {
        v4l2_fmtdesc d{};
        d.index = i;
        d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        const int e = dev.ioctl(VIDIOC_ENUM_FMT, &d);
        if (i == 3) {
            assert_int_equal(e, EINVAL);  // the end of the list
            break;
        }
        assert_int_equal(e, 0);
        assert_int_equal(d.pixelformat, want[i]);
        assert_int_equal(bool(d.flags & V4L2_FMT_FLAG_COMPRESSED), want[i] == V4L2_PIX_FMT_MJPEG);
        if (want[i] == V4L2_PIX_FMT_MJPEG) assert_string_equal(text(d.description).c_str(), "Motion-JPEG");
        if (want[i] == V4L2_PIX_FMT_GREY) assert_string_equal(text(d.description).c_str(), "8-bit Greyscale");
    }
    v4l2_fmtdesc out{};
    out.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    assert_int_equal(dev.ioctl(VIDIOC_ENUM_FMT, &out), EINVAL);

    v4l2_frmsizeenum s{};
    s.pixel_format = V4L2_PIX_FMT_GREY;
    assert_int_equal(dev.ioctl(VIDIOC_ENUM_FRAMESIZES, &s), 0);
    assert_int_equal(s.type, V4L2_FRMSIZE_TYPE_DISCRETE);
    assert_int_equal(s.discrete.width, 64);
    assert_int_equal(s.discrete.height, 48);
    s.index = 1;
    assert_int_equal(dev.ioctl(VIDIOC_ENUM_FRAMESIZES, &s), 0);
    assert_int_equal(s.discrete.width, 32);
    s.index = 2;
    assert_int_equal(dev.ioctl(VIDIOC_ENUM_FRAMESIZES, &s), EINVAL);
    s = v4l2_frmsizeenum{};
    s.pixel_format = V4L2_PIX_FMT_NV12;  // not offered by this camera
    assert_int_equal(dev.ioctl(VIDIOC_ENUM_FRAMESIZES, &s), EINVAL);

    v4l2_frmivalenum fi{};
    fi.pixel_format = V4L2_PIX_FMT_MJPEG;
    fi.width = 32;
    fi.height = 24;
    assert_int_equal(dev.ioctl(VIDIOC_ENUM_FRAMEINTERVALS, &fi), 0);
    assert_int_equal(fi.type, V4L2_FRMIVAL_TYPE_DISCRETE);
    assert_int_equal(fi.discrete.numerator, 1);
    assert_int_equal(fi.discrete.denominator, 60);
    fi.index = 1;
    assert_int_equal(dev.ioctl(VIDIOC_ENUM_FRAMEINTERVALS, &fi), 0);
    assert_int_equal(fi.discrete.denominator, 30);
    fi.index = 2;
    assert_int_equal(dev.ioctl(VIDIOC_ENUM_FRAMEINTERVALS, &fi), EINVAL);
    fi.index = 0;
    fi.width = 50;  // not a size of the camera
    assert_int_equal(dev.ioctl(VIDIOC_ENUM_FRAMEINTERVALS, &fi), EINVAL);
}

void test_format_negotiation(void**)
{
    load({{"path", "/dev/video0"}, {"sizes", {{64, 48}, {32, 24}}}, {"fps", {60, 30}}});
    Device dev;
    v4l2_format f{};
    f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    assert_int_equal(dev.ioctl(VIDIOC_G_FMT, &f), 0);  // the first format and size
    assert_int_equal(f.fmt.pix.pixelformat, V4L2_PIX_FMT_YUYV);
    assert_int_equal(f.fmt.pix.width, 64);
    assert_int_equal(f.fmt.pix.bytesperline, 128);
    assert_int_equal(f.fmt.pix.sizeimage, 64 * 48 * 2);
    assert_int_equal(f.fmt.pix.field, V4L2_FIELD_NONE);
    assert_int_equal(f.fmt.pix.colorspace, V4L2_COLORSPACE_SRGB);

    // The driver adjusts: an unsupported size becomes the nearest supported one.
    v4l2_pix_format p = dev.set_format(V4L2_PIX_FMT_GREY, 30, 20);
    assert_int_equal(p.pixelformat, V4L2_PIX_FMT_GREY);
    assert_int_equal(p.width, 32);
    assert_int_equal(p.height, 24);
    assert_int_equal(p.bytesperline, 32);
    assert_int_equal(p.sizeimage, 32 * 24);
    assert_int_equal(dev.ioctl(VIDIOC_G_FMT, &f), 0);
    assert_int_equal(f.fmt.pix.width, 32);

    // ... and an unsupported pixel format the first supported one.
    p = dev.set_format(V4L2_PIX_FMT_RGB24, 1000, 1000);
    assert_int_equal(p.pixelformat, V4L2_PIX_FMT_YUYV);
    assert_int_equal(p.width, 64);
    assert_int_equal(p.height, 48);

    // TRY_FMT answers without changing the format.
    f = v4l2_format{};
    f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    f.fmt.pix.pixelformat = V4L2_PIX_FMT_NV12;
    f.fmt.pix.width = 64;
    f.fmt.pix.height = 48;
    assert_int_equal(dev.ioctl(VIDIOC_TRY_FMT, &f), 0);
    assert_int_equal(f.fmt.pix.bytesperline, 64);
    assert_int_equal(f.fmt.pix.sizeimage, 64 * 48 * 3 / 2);
    f.fmt.pix.pixelformat = V4L2_PIX_FMT_MJPEG;
    assert_int_equal(dev.ioctl(VIDIOC_TRY_FMT, &f), 0);
    assert_int_equal(f.fmt.pix.bytesperline, 0);
    assert_true(f.fmt.pix.sizeimage >= 64 * 48);
    assert_int_equal(dev.ioctl(VIDIOC_G_FMT, &f), 0);
    assert_int_equal(f.fmt.pix.pixelformat, V4L2_PIX_FMT_YUYV);

    f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE;  // a single-planar device
    assert_int_equal(dev.ioctl(VIDIOC_S_FMT, &f), EINVAL);

    // No format change while buffers exist.
    dev.request(2);
    f = v4l2_format{};
    f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    f.fmt.pix.pixelformat = V4L2_PIX_FMT_GREY;
    assert_int_equal(dev.ioctl(VIDIOC_S_FMT, &f), EBUSY);
    assert_int_equal(dev.ioctl(VIDIOC_TRY_FMT, &f), 0);
    dev.request(0);
    assert_int_equal(dev.ioctl(VIDIOC_S_FMT, &f), 0);

    // Frame intervals snap to the nearest supported rate.
    v4l2_streamparm parm{};
    parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    assert_int_equal(dev.ioctl(VIDIOC_G_PARM, &parm), 0);
    assert_true(parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME);
    assert_int_equal(parm.parm.capture.timeperframe.numerator, 1);
    assert_int_equal(parm.parm.capture.timeperframe.denominator, 60);
    parm.parm.capture.timeperframe = {1, 20};
    assert_int_equal(dev.ioctl(VIDIOC_S_PARM, &parm), 0);
    assert_int_equal(parm.parm.capture.timeperframe.denominator, 30);
    parm.parm.capture.timeperframe = {0, 0};  // the nominal rate
    assert_int_equal(dev.ioctl(VIDIOC_S_PARM, &parm), 0);
    assert_int_equal(parm.parm.capture.timeperframe.denominator, 60);
    parm.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    assert_int_equal(dev.ioctl(VIDIOC_G_PARM, &parm), EINVAL);
}

v4l2_queryctrl query_control(Device& dev, uint32_t id, int expect = 0)
{
    v4l2_queryctrl q{};
    q.id = id;
    assert_int_equal(dev.ioctl(VIDIOC_QUERYCTRL, &q), expect);
    return q;
}

int set_control(Device& dev, uint32_t id, int32_t value)
{
    v4l2_control c{id, value};
    return dev.ioctl(VIDIOC_S_CTRL, &c);
}

void test_controls(void**)
{
    fake_rig::load_json({{"cameras",
                          {{{"path", "/dev/video0"}}, {{"path", "/dev/video1"}, {"controls", false}}}}});
    Device dev;
    v4l2_queryctrl q = query_control(dev, V4L2_CID_EXPOSURE_AUTO);
    assert_int_equal(q.type, V4L2_CTRL_TYPE_MENU);
    assert_int_equal(q.minimum, V4L2_EXPOSURE_MANUAL);
    assert_int_equal(q.maximum, V4L2_EXPOSURE_APERTURE_PRIORITY);
    q = query_control(dev, V4L2_CID_EXPOSURE_ABSOLUTE);
    assert_int_equal(q.minimum, 1);
    assert_int_equal(q.maximum, 10000);
    assert_true(q.flags & V4L2_CTRL_FLAG_INACTIVE);  // automatic exposure is on
    q = query_control(dev, V4L2_CID_GAIN);
    assert_int_equal(q.maximum, 255);
    v4l2_query_ext_ctrl qe{};
    qe.id = V4L2_CID_GAIN;
    assert_int_equal(dev.ioctl(VIDIOC_QUERY_EXT_CTRL, &qe), 0);
    assert_int_equal(qe.maximum, 255);
    assert_int_equal(qe.elems, 1);
    assert_int_equal(query_control(dev, V4L2_CID_FOCUS_AUTO).type, V4L2_CTRL_TYPE_BOOLEAN);
    assert_int_equal(query_control(dev, V4L2_CID_FOCUS_ABSOLUTE).maximum, 1023);
    query_control(dev, V4L2_CID_BRIGHTNESS, EINVAL);

    // Enumeration with V4L2_CTRL_FLAG_NEXT_CTRL ends with EINVAL.
    unsigned count = 0;
    for (uint32_t id = 0;; ++count) {
        v4l2_queryctrl n{};
        n.id = id | V4L2_CTRL_FLAG_NEXT_CTRL;
        if (dev.ioctl(VIDIOC_QUERYCTRL, &n) != 0) break;
        assert_true(n.id > id);
        id = n.id;
    }
    assert_int_equal(count, 5);

    v4l2_querymenu m{};
    m.id = V4L2_CID_EXPOSURE_AUTO;
    m.index = V4L2_EXPOSURE_MANUAL;
    assert_int_equal(dev.ioctl(VIDIOC_QUERYMENU, &m), 0);
    assert_string_equal(reinterpret_cast<const char*>(m.name), "Manual Mode");
    m.index = V4L2_EXPOSURE_SHUTTER_PRIORITY;  // skipped: the camera lacks it
    assert_int_equal(dev.ioctl(VIDIOC_QUERYMENU, &m), EINVAL);
    m.index = V4L2_EXPOSURE_APERTURE_PRIORITY;
    assert_int_equal(dev.ioctl(VIDIOC_QUERYMENU, &m), 0);
    m.index = 4;
    assert_int_equal(dev.ioctl(VIDIOC_QUERYMENU, &m), EINVAL);

    int32_t value = 0;
    assert_int_equal(set_control(dev, V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL), 0);
    assert_true(fake_rig::camera_control("/dev/video0", V4L2_CID_EXPOSURE_AUTO, value));
    assert_int_equal(value, V4L2_EXPOSURE_MANUAL);
    assert_false(query_control(dev, V4L2_CID_EXPOSURE_ABSOLUTE).flags & V4L2_CTRL_FLAG_INACTIVE);
    assert_int_equal(set_control(dev, V4L2_CID_EXPOSURE_ABSOLUTE, 333), 0);
    v4l2_control c{V4L2_CID_EXPOSURE_ABSOLUTE, 0};
    assert_int_equal(dev.ioctl(VIDIOC_G_CTRL, &c), 0);
    assert_int_equal(c.value, 333);
    assert_true(fake_rig::camera_control("/dev/video0", V4L2_CID_EXPOSURE_ABSOLUTE, value));
    assert_int_equal(value, 333);

    assert_int_equal(set_control(dev, V4L2_CID_GAIN, 256), ERANGE);
    assert_int_equal(set_control(dev, V4L2_CID_EXPOSURE_ABSOLUTE, 0), ERANGE);
    assert_int_equal(set_control(dev, V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_SHUTTER_PRIORITY), EINVAL);
    assert_int_equal(set_control(dev, V4L2_CID_BRIGHTNESS, 1), EINVAL);
    c.id = V4L2_CID_BRIGHTNESS;
    assert_int_equal(dev.ioctl(VIDIOC_G_CTRL, &c), EINVAL);
    assert_true(fake_rig::camera_control("/dev/video0", V4L2_CID_GAIN, value));
    assert_int_equal(value, 32);  // unchanged by the failed set

    // Extended controls: all or nothing for S_EXT_CTRLS.
    v4l2_ext_control xs[2]{};
    xs[0].id = V4L2_CID_GAIN;
    xs[0].value = 10;
    xs[1].id = V4L2_CID_FOCUS_AUTO;
    xs[1].value = 0;
    v4l2_ext_controls cs{};
    cs.count = 2;
    cs.controls = xs;
    assert_int_equal(dev.ioctl(VIDIOC_S_EXT_CTRLS, &cs), 0);
    assert_true(fake_rig::camera_control("/dev/video0", V4L2_CID_FOCUS_AUTO, value));
    assert_int_equal(value, 0);
    xs[0].value = 5;
    xs[1].id = V4L2_CID_FOCUS_ABSOLUTE;
    xs[1].value = 5000;
    assert_int_equal(dev.ioctl(VIDIOC_S_EXT_CTRLS, &cs), ERANGE);
    assert_int_equal(cs.error_idx, 2);  // count: nothing was written
    assert_true(fake_rig::camera_control("/dev/video0", V4L2_CID_GAIN, value));
    assert_int_equal(value, 10);
    assert_int_equal(dev.ioctl(VIDIOC_TRY_EXT_CTRLS, &cs), ERANGE);
    assert_int_equal(cs.error_idx, 1);
    xs[1].id = V4L2_CID_BRIGHTNESS;
    assert_int_equal(dev.ioctl(VIDIOC_G_EXT_CTRLS, &cs), EINVAL);
    assert_int_equal(cs.error_idx, 1);
    xs[1].id = V4L2_CID_FOCUS_ABSOLUTE;
    cs.which = V4L2_CTRL_WHICH_DEF_VAL;
    assert_int_equal(dev.ioctl(VIDIOC_G_EXT_CTRLS, &cs), 0);
    assert_int_equal(xs[0].value, 32);
    cs.which = V4L2_CTRL_CLASS_CAMERA;  // gain is a user-class control
    assert_int_equal(dev.ioctl(VIDIOC_G_EXT_CTRLS, &cs), EINVAL);
    assert_int_equal(cs.error_idx, 0);

    assert_false(fake_rig::camera_control("/dev/video7", V4L2_CID_GAIN, value));
    Device bare("/dev/video1");
    query_control(bare, V4L2_CTRL_FLAG_NEXT_CTRL, EINVAL);
    query_control(bare, V4L2_CID_GAIN, EINVAL);
    assert_int_equal(set_control(bare, V4L2_CID_GAIN, 1), EINVAL);
    assert_false(fake_rig::camera_control("/dev/video1", V4L2_CID_GAIN, value));
}

void test_buffers(void**)
{
    load({{"path", "/dev/video0"}, {"sizes", {{64, 48}}}, {"fps", {50}}, {"max_buffers", 3}});
    Device dev;
    const v4l2_pix_format pix = dev.set_format(V4L2_PIX_FMT_GREY, 64, 48);

    v4l2_requestbuffers rb{};
    rb.count = 8;
    rb.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    rb.memory = V4L2_MEMORY_USERPTR;
    assert_int_equal(dev.ioctl(VIDIOC_REQBUFS, &rb), EINVAL);
    rb.memory = V4L2_MEMORY_MMAP;
    assert_int_equal(dev.ioctl(VIDIOC_REQBUFS, &rb), 0);
    assert_int_equal(rb.count, 3);  // fewer than asked
    assert_true(rb.capabilities & V4L2_BUF_CAP_SUPPORTS_MMAP);

    const long page = sysconf(_SC_PAGESIZE);
    std::vector<uint32_t> offsets;
    for (unsigned i = 0; i < 3; ++i) {
        const v4l2_buffer b = dev.query(i);
        assert_int_equal(b.length, pix.sizeimage);
        assert_int_equal(b.m.offset % page, 0);
        assert_int_equal(b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK, V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC);
        assert_false(b.flags & (V4L2_BUF_FLAG_QUEUED | V4L2_BUF_FLAG_DONE | V4L2_BUF_FLAG_MAPPED));
        for (uint32_t o : offsets) assert_true(o != b.m.offset);
        offsets.push_back(b.m.offset);
    }
    v4l2_buffer bad{};
    bad.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    bad.index = 3;
    assert_int_equal(dev.ioctl(VIDIOC_QUERYBUF, &bad), EINVAL);

    // mmap: a real shared mapping at a buffer's offset, nothing else.
    void* p = io().mmap(nullptr, pix.sizeimage, PROT_READ | PROT_WRITE, MAP_SHARED, dev.fd, off_t(offsets[1]));
    assert_true(p != MAP_FAILED);
    assert_true(dev.query(1).flags & V4L2_BUF_FLAG_MAPPED);
    assert_true(io().mmap(nullptr, pix.sizeimage, PROT_READ, MAP_SHARED, dev.fd, off_t(offsets[1] + 1)) == MAP_FAILED);
    assert_int_equal(errno, EINVAL);
    assert_true(io().mmap(nullptr, pix.sizeimage, PROT_READ, MAP_PRIVATE, dev.fd, off_t(offsets[1])) == MAP_FAILED);
    assert_int_equal(errno, EINVAL);
    rb.count = 2;
    assert_int_equal(dev.ioctl(VIDIOC_REQBUFS, &rb), EBUSY);  // still mapped
    assert_int_equal(io().munmap(p, pix.sizeimage), 0);
    assert_false(dev.query(1).flags & V4L2_BUF_FLAG_MAPPED);
    assert_int_equal(dev.request(2), 2);

    // The queue belongs to the handle that allocated it.
    {
        Device other;
        v4l2_requestbuffers o{};
        o.count = 1;
        o.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        o.memory = V4L2_MEMORY_MMAP;
        assert_int_equal(other.ioctl(VIDIOC_REQBUFS, &o), EBUSY);
        assert_int_equal(other.queue(0), EBUSY);
    }

    assert_int_equal(dev.queue(5), EINVAL);
    assert_int_equal(dev.queue(0), 0);
    assert_true(dev.query(0).flags & V4L2_BUF_FLAG_QUEUED);
    assert_int_equal(dev.queue(0), EINVAL);  // already queued
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    assert_int_equal(dev.ioctl(VIDIOC_DQBUF, &b), EINVAL);  // not streaming
    pollfd pfd{dev.fd, POLLIN, 0};
    assert_int_equal(io().poll(&pfd, 1, 1000), 1);  // nothing to wait for: POLLERR at once
    assert_int_equal(pfd.revents, POLLERR);

    assert_int_equal(dev.streamon(), 0);
    assert_int_equal(dev.streamon(), 0);  // again: no effect
    rb.count = 1;
    assert_int_equal(dev.ioctl(VIDIOC_REQBUFS, &rb), EBUSY);
    v4l2_streamparm parm{};
    parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    parm.parm.capture.timeperframe = {1, 50};
    assert_int_equal(dev.ioctl(VIDIOC_S_PARM, &parm), EBUSY);
    sleep_ms(30);  // a frame or so is done by now
    assert_int_equal(dev.streamoff(), 0);
    for (unsigned i = 0; i < 2; ++i)  // STREAMOFF returns every buffer, filled ones discarded
        assert_false(dev.query(i).flags & (V4L2_BUF_FLAG_QUEUED | V4L2_BUF_FLAG_DONE));
    assert_int_equal(dev.request(0), 0);
    assert_int_equal(dev.streamon(), EINVAL);  // no buffers
}

void test_streaming(void**)
{
    FrameDir dir(3, 64, 48);
    load({{"path", "/dev/video0"}, {"frames", dir.path.string()}, {"formats", {"GREY"}}, {"fps", {100}},
          {"latency_us", 1000}});
    Device dev;
    const v4l2_pix_format pix = dev.set_format(V4L2_PIX_FMT_GREY, 640, 480);
    assert_int_equal(pix.width, 64);  // the frames' size is the default and only size
    const int64_t before = fake_rig::now_ns();
    const unsigned n = dev.start(4);
    int64_t last_ts = 0;
    for (uint32_t k = 0; k < 7; ++k) {
        const v4l2_buffer b = dev.frame();
        assert_int_equal(b.sequence, k);
        assert_int_equal(b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK, V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC);
        assert_true(b.flags & V4L2_BUF_FLAG_DONE);
        assert_false(b.flags & V4L2_BUF_FLAG_ERROR);
        assert_int_equal(b.field, V4L2_FIELD_NONE);
        assert_int_equal(b.bytesused, 64 * 48);
        const int64_t ts = timestamp_ns(b);
        assert_true(ts > before && ts <= fake_rig::now_ns());
        if (k == 0) assert_true(ts - before >= 1000000);  // the latency
        if (k > 0) assert_true(std::llabs(ts - last_ts - 10000000) <= 1000);  // 1/fps apart
        last_ts = ts;
        assert_true(same_bytes(dev.data(b.index), dir.images[k % 3]));  // the files, looping
        assert_int_equal(dev.queue(b.index), 0);
    }
    // A new stream counts from 0 again.
    assert_int_equal(dev.streamoff(), 0);
    for (unsigned i = 0; i < n; ++i) assert_int_equal(dev.queue(i), 0);
    assert_int_equal(dev.streamon(), 0);
    assert_int_equal(dev.frame().sequence, 0);
    dev.stop();
}

void test_frame_formats(void**)
{
    FrameDir dir(1, 64, 48);
    load({{"path", "/dev/video0"}, {"frames", dir.path.string()}, {"sizes", {{64, 48}, {32, 24}}}, {"fps", {100}}});
    const cv::Mat& image = dir.images[0];
    Device dev;

    dev.set_format(V4L2_PIX_FMT_YUYV, 64, 48);
    dev.start(2);
    v4l2_buffer b = dev.frame();
    assert_int_equal(b.bytesused, 64 * 48 * 2);
    const uint8_t* d = dev.data(b.index);
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 64; ++x) {
            const size_t i = 2 * (size_t(y) * 64 + size_t(x));
            assert_int_equal(d[i], image.at<uint8_t>(y, x));
            assert_int_equal(d[i + 1], 128);
        }
    dev.stop();

    dev.set_format(V4L2_PIX_FMT_NV12, 64, 48);
    dev.start(2);
    b = dev.frame();
    assert_int_equal(b.bytesused, 64 * 48 * 3 / 2);
    d = dev.data(b.index);
    assert_true(same_bytes(d, image));
    for (size_t i = 64 * 48; i < 64 * 48 * 3 / 2; ++i) assert_int_equal(d[i], 128);
    dev.stop();

    const v4l2_pix_format mj = dev.set_format(V4L2_PIX_FMT_MJPEG, 64, 48);
    dev.start(2);
    b = dev.frame();
    assert_true(b.bytesused > 0 && b.bytesused <= mj.sizeimage);
    const cv::Mat jpeg(1, int(b.bytesused), CV_8UC1, const_cast<uint8_t*>(dev.data(b.index)));
    const cv::Mat decoded = cv::imdecode(jpeg, cv::IMREAD_GRAYSCALE);
    assert_int_equal(decoded.cols, 64);
    assert_int_equal(decoded.rows, 48);
    cv::Mat diff;
    cv::absdiff(decoded, image, diff);
    assert_true(cv::mean(diff)[0] < 2.0);
    dev.stop();

    // Another size: the frames are resized.
    dev.set_format(V4L2_PIX_FMT_GREY, 32, 24);
    dev.start(2);
    b = dev.frame();
    assert_int_equal(b.bytesused, 32 * 24);
    cv::Mat small;
    cv::resize(image, small, cv::Size(32, 24), 0, 0, cv::INTER_AREA);
    assert_true(same_bytes(dev.data(b.index), small));
    dev.stop();
}

void test_test_pattern(void**)
{
    load({{"path", "/dev/video0"}, {"formats", {"GREY"}}, {"sizes", {{32, 16}}}, {"fps", {100}}});
    Device dev;
    dev.start(3);
    for (int k = 0; k < 3; ++k) {
        const v4l2_buffer b = dev.frame();
        const uint8_t* d = dev.data(b.index);
        for (int y = 0; y < 16; ++y)
            for (int x = 0; x < 32; ++x) assert_int_equal(d[y * 32 + x], uint8_t(x + y + 4 * int(b.sequence)));
        assert_int_equal(dev.queue(b.index), 0);
    }
    dev.stop();
}

void test_drops(void**)
{
    load({{"path", "/dev/video0"}, {"formats", {"GREY"}}, {"sizes", {{32, 24}}}, {"fps", {100}},
          {"faults", {{"drop", {2, 3}}}}});
    Device dev;
    dev.start(4);
    for (uint32_t want : {0u, 1u, 4u, 5u}) {  // the sensor dropped frames 2 and 3
        const v4l2_buffer b = dev.frame();
        assert_int_equal(b.sequence, want);
        assert_int_equal(dev.queue(b.index), 0);
    }
    dev.stop();

    // No buffer queued when a frame is ready: it is lost, its number too.
    dev.start(2);
    const v4l2_buffer a = dev.frame(), b = dev.frame();
    assert_int_equal(b.sequence, a.sequence + 1);
    sleep_ms(60);
    assert_int_equal(dev.queue(a.index), 0);
    assert_int_equal(dev.queue(b.index), 0);
    assert_true(dev.frame().sequence >= b.sequence + 3);
    dev.stop();
}

void test_spurious_wakeup(void**)
{
    load({{"path", "/dev/video0"}, {"formats", {"GREY"}}, {"sizes", {{32, 24}}}, {"fps", {50}},
          {"faults", {{"eagain_every", 2}}}});
    Device dev;
    dev.start(4);
    unsigned frames = 0, spurious = 0;
    for (int tries = 0; frames < 4 && tries < 50; ++tries) {
        v4l2_buffer b{};
        short revents = 0;
        const int e = dev.next(b, 2000, &revents);
        assert_true(revents & POLLIN);  // poll said ready every time
        if (e == EAGAIN) {
            ++spurious;
            continue;
        }
        assert_int_equal(e, 0);
        assert_int_equal(b.sequence, frames++);
        assert_int_equal(dev.queue(b.index), 0);
    }
    assert_int_equal(frames, 4);
    assert_int_equal(spurious, 2);  // the 2nd and the 4th ready signal
    dev.stop();
}

void test_eio_and_error_flag(void**)
{
    load({{"path", "/dev/video0"}, {"formats", {"GREY"}}, {"sizes", {{32, 24}}}, {"fps", {50}},
          {"faults", {{"eio", {1}}, {"error_flag", {3}}}}});
    Device dev;
    const unsigned n = dev.start(2);
    v4l2_buffer b = dev.frame();
    assert_int_equal(b.sequence, 0);
    assert_int_equal(dev.queue(b.index), 0);

    assert_int_equal(dev.next(b), EIO);
    // The driver took the buffer back: every buffer is with the driver again.
    for (unsigned i = 0; i < n; ++i) assert_true(dev.query(i).flags & (V4L2_BUF_FLAG_QUEUED | V4L2_BUF_FLAG_DONE));

    b = dev.frame();
    assert_int_equal(b.sequence, 2);
    assert_false(b.flags & V4L2_BUF_FLAG_ERROR);
    assert_int_equal(dev.queue(b.index), 0);
    b = dev.frame();
    assert_int_equal(b.sequence, 3);
    assert_true(b.flags & V4L2_BUF_FLAG_ERROR);
    assert_int_equal(b.bytesused, 0);
    assert_int_equal(dev.queue(b.index), 0);
    b = dev.frame();
    assert_int_equal(b.sequence, 4);
    assert_int_equal(b.bytesused, 32 * 24);
    dev.stop();
}

void test_unplug(void**)
{
    load({{"path", "/dev/video0"}, {"formats", {"GREY"}}, {"sizes", {{32, 24}}}, {"fps", {50}},
          {"faults", {{"enodev_after", 3}}}});
    Device dev;
    dev.start(4);
    for (uint32_t k = 0; k < 3; ++k) {
        const v4l2_buffer b = dev.frame();
        assert_int_equal(b.sequence, k);
        assert_int_equal(dev.queue(b.index), 0);
    }
    v4l2_buffer b{};
    short revents = 0;
    assert_int_equal(dev.next(b, 2000, &revents), ENODEV);
    assert_true((revents & (POLLERR | POLLHUP)) == (POLLERR | POLLHUP));
    v4l2_capability cap{};
    assert_int_equal(dev.ioctl(VIDIOC_QUERYCAP, &cap), ENODEV);
    assert_int_equal(dev.streamoff(), ENODEV);
    assert_true(io().mmap(nullptr, 32 * 24, PROT_READ, MAP_SHARED, dev.fd, 0) == MAP_FAILED);
    assert_int_equal(errno, ENODEV);
    volatile uint8_t first = dev.data(0)[0];  // existing mappings stay valid
    (void)first;
    dev.unmap();
    assert_int_equal(io().close(dev.fd), 0);
    dev.fd = -1;
    assert_int_equal(io().open("/dev/video0", O_RDWR), -1);  // the device node is gone
    assert_int_equal(errno, ENOENT);
}

void test_triggered(void**)
{
    load({{"path", "/dev/video0"}, {"formats", {"GREY"}}, {"sizes", {{32, 24}}}, {"trigger", "gpiochip0:3"},
          {"latency_us", 1500}});
    fake_rig::line_edge("gpiochip0", 3, true, fake_rig::now_ns());  // nothing is open: ignored
    Device dev;
    dev.start(4);
    v4l2_buffer b{};
    assert_int_equal(dev.next(b, 80), ETIMEDOUT);  // no edge, no frame

    const int64_t t0 = fake_rig::now_ns();
    fake_rig::line_edge("gpiochip0", 3, true, t0);
    b = dev.frame();
    assert_int_equal(b.sequence, 0);
    assert_true(std::llabs(timestamp_ns(b) - (t0 + 1500000)) < 1000);  // edge + latency
    assert_int_equal(dev.queue(b.index), 0);

    fake_rig::line_edge("gpiochip0", 3, false, fake_rig::now_ns());  // falling edges do not trigger
    fake_rig::line_edge("gpiochip0", 4, true, fake_rig::now_ns());   // nor other lines
    fake_rig::line_edge("gpiochip1", 3, true, fake_rig::now_ns());
    assert_int_equal(dev.next(b, 50), ETIMEDOUT);

    for (int i = 0; i < 3; ++i) {
        fake_rig::line_edge("gpiochip0", 3, true, fake_rig::now_ns());
        sleep_ms(5);
    }
    for (uint32_t k = 1; k <= 3; ++k) {
        b = dev.frame();
        assert_int_equal(b.sequence, k);
        assert_int_equal(dev.queue(b.index), 0);
    }
    assert_int_equal(dev.next(b, 50), ETIMEDOUT);  // exactly one frame per edge
    dev.stop();
}

void test_blocking_dqbuf(void**)
{
    load({{"path", "/dev/video0"}, {"formats", {"GREY"}}, {"sizes", {{32, 24}}}, {"trigger", "gpiochip0:1"},
          {"latency_us", 0}});
    Device dev("/dev/video0", O_RDWR);  // blocking
    dev.start(2);
    std::thread edge([] {
        sleep_ms(30);
        fake_rig::line_edge("gpiochip0", 1, true, fake_rig::now_ns());
    });
    const int64_t t0 = fake_rig::now_ns();
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    assert_int_equal(dev.ioctl(VIDIOC_DQBUF, &b), 0);  // waits for the frame
    edge.join();
    assert_true(fake_rig::now_ns() - t0 >= 25000000);
    assert_int_equal(b.sequence, 0);
    assert_int_equal(dev.queue(b.index), 0);

    // STREAMOFF from another thread ends a waiting DQBUF.
    std::thread off([&dev] {
        sleep_ms(30);
        dev.streamoff();
    });
    assert_int_equal(dev.ioctl(VIDIOC_DQBUF, &b), EINVAL);
    off.join();

    // O_NONBLOCK set later with fcntl counts too.
    for (unsigned i = 0; i < 2; ++i) assert_int_equal(dev.queue(i), 0);
    assert_int_equal(dev.streamon(), 0);
    assert_int_equal(fcntl(dev.fd, F_SETFL, fcntl(dev.fd, F_GETFL) | O_NONBLOCK), 0);
    assert_int_equal(dev.ioctl(VIDIOC_DQBUF, &b), EAGAIN);
    dev.stop();
}

void test_two_cameras(void**)
{
    fake_rig::load_json(
        {{"cameras",
          {{{"path", "/dev/video0"}, {"formats", {"GREY"}}, {"sizes", {{32, 24}}}, {"fps", {100}}},
           {{"path", "/dev/video2"}, {"formats", {"YUYV"}}, {"sizes", {{16, 8}}}, {"fps", {50}}}}}});
    Device left("/dev/video0"), right("/dev/video2");
    left.start(3);
    right.start(3);
    Device* devs[2] = {&left, &right};
    uint32_t frames[2] = {0, 0};
    for (int tries = 0; (frames[0] < 6 || frames[1] < 4) && tries < 200; ++tries) {
        pollfd p[2] = {{left.fd, POLLIN, 0}, {right.fd, POLLIN, 0}};
        assert_true(io().poll(p, 2, 2000) >= 1);
        for (int i = 0; i < 2; ++i) {
            if (!(p[i].revents & POLLIN)) continue;
            assert_false(p[i].revents & (POLLERR | POLLOUT));
            v4l2_buffer b{};
            b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
            b.memory = V4L2_MEMORY_MMAP;
            assert_int_equal(devs[i]->ioctl(VIDIOC_DQBUF, &b), 0);
            assert_int_equal(b.sequence, frames[i]++);
            assert_int_equal(b.bytesused, i == 0 ? 32 * 24 : 16 * 8 * 2);
            assert_int_equal(devs[i]->queue(b.index), 0);
        }
    }
    assert_true(frames[0] >= 6 && frames[1] >= 4);
    left.stop();
    right.stop();
}

void test_reset_closes_everything(void**)
{
    load({{"path", "/dev/video0"}, {"formats", {"GREY"}}, {"sizes", {{32, 24}}}, {"fps", {100}}});
    Device dev;
    dev.start(2);
    const v4l2_buffer b = dev.frame();
    const int old_fd = dev.fd;

    // A new configuration: every handle closed, every stream stopped.
    load({{"path", "/dev/video1"}, {"formats", {"GREY"}}, {"sizes", {{32, 24}}}});
    v4l2_capability cap{};
    assert_int_equal(io().ioctl(old_fd, VIDIOC_QUERYCAP, &cap), -1);
    assert_int_equal(errno, EBADF);
    dev.fd = -1;
    volatile uint8_t first = dev.data(b.index)[0];  // the program's mapping is still there
    (void)first;
    dev.unmap();
    assert_int_equal(io().open("/dev/video0", O_RDWR), -1);
    assert_int_equal(errno, ENOENT);
    Device fresh("/dev/video1");
    assert_int_equal(fresh.ioctl(VIDIOC_QUERYCAP, &cap), 0);
}

}  // namespace

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_open_and_querycap),
        cmocka_unit_test(test_enumeration),
        cmocka_unit_test(test_format_negotiation),
        cmocka_unit_test(test_controls),
        cmocka_unit_test(test_buffers),
        cmocka_unit_test(test_streaming),
        cmocka_unit_test(test_frame_formats),
        cmocka_unit_test(test_test_pattern),
        cmocka_unit_test(test_drops),
        cmocka_unit_test(test_spurious_wakeup),
        cmocka_unit_test(test_eio_and_error_flag),
        cmocka_unit_test(test_unplug),
        cmocka_unit_test(test_triggered),
        cmocka_unit_test(test_blocking_dqbuf),
        cmocka_unit_test(test_two_cameras),
        cmocka_unit_test(test_reset_closes_everything),
    };
    const int failed = cmocka_run_group_tests(tests, nullptr, nullptr);
    fake_rig::load_json(json::object());  // nothing left open or running
    return failed;
}
