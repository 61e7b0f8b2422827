// v4l2_camera.cpp — V4L2 capture by mmap streaming, as the V4L2 spec
// describes it (single-planar video capture only).
#include "capture/v4l2_camera.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/mman.h>

namespace axcam::capture {
namespace {

std::string c_string(const uint8_t* s, size_t n)
{
    size_t len = 0;
    while (len < n && s[len]) ++len;
    return std::string(reinterpret_cast<const char*>(s), len);
}

int64_t monotonic_ns()
{
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return int64_t(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

// The descriptor of mmap capture buffer `index`, as QUERYBUF, QBUF and DQBUF take it.
v4l2_buffer mmap_buffer(uint32_t index)
{
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = index;
    return b;
}

std::string open_advice(int error)
{
    switch (error) {
    case ENOENT: return " (no such device: see axcam capture --list)";
    case EACCES: return " (permission denied: is the user in the 'video' group?)";
    case EBUSY: return " (busy: another program has it open)";
    default: return "";
    }
}

// The controls a calibration session fixes (docs/capture.md).
const uint32_t kSessionControls[] = {V4L2_CID_EXPOSURE_AUTO, V4L2_CID_EXPOSURE_ABSOLUTE, V4L2_CID_GAIN,
                                     V4L2_CID_FOCUS_AUTO, V4L2_CID_FOCUS_ABSOLUTE};

}  // namespace

bool CameraError::device_lost() const { return error == ENODEV || error == ENXIO || error == EPIPE; }

std::string fourcc_name(uint32_t f)
{
    std::string s;
    for (int i = 0; i < 4; ++i) {
        const char c = char((f >> (8 * i)) & 0xff);
        s += (c >= 32 && c < 127) ? c : '?';
    }
    while (!s.empty() && s.back() == ' ') s.pop_back();
    return s;
}

uint32_t fourcc_from_name(const std::string& name)
{
    if (name.empty() || name.size() > 4) throw std::invalid_argument("pixel format: four characters, e.g. YUYV, got '" + name + "'");
    std::string s = name;
    s.resize(4, ' ');
    return v4l2_fourcc(s[0], s[1], s[2], s[3]);
}

V4l2Camera::V4l2Camera(const std::string& path, const V4l2Io& io) : path_(path), io_(&io)
{
    fd_ = io_->open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (fd_ < 0) {
        const int e = errno;
        throw CameraError(path + ": cannot open: " + std::strerror(e) + open_advice(e), e);
    }
    v4l2_capability cap{};
    if (xioctl(VIDIOC_QUERYCAP, &cap) != 0) {
        const int e = errno;
        io_->close(fd_);
        fd_ = -1;
        throw CameraError(path + (e == ENOTTY ? ": not a V4L2 device" : ": VIDIOC_QUERYCAP: " + std::string(std::strerror(e))), e);
    }
    driver_ = c_string(cap.driver, sizeof cap.driver);
    card_ = c_string(cap.card, sizeof cap.card);
    bus_info_ = c_string(cap.bus_info, sizeof cap.bus_info);
    capabilities_ = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
    const char* missing = !(capabilities_ & V4L2_CAP_VIDEO_CAPTURE) ? "video capture"
                          : !(capabilities_ & V4L2_CAP_STREAMING)   ? "streaming I/O"
                                                                    : nullptr;
    v4l2_format f{};
    f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (!missing && xioctl(VIDIOC_G_FMT, &f) != 0) missing = "a readable capture format";
    if (missing) {
        io_->close(fd_);
        fd_ = -1;
        throw CameraError(path + " (" + card_ + "): the device has no " + missing +
                              " (a single-planar V4L2 capture device is needed)",
                          ENOTTY);
    }
    format_ = {f.fmt.pix.pixelformat, f.fmt.pix.width, f.fmt.pix.height, f.fmt.pix.bytesperline,
               f.fmt.pix.sizeimage};
}

V4l2Camera::~V4l2Camera()
{
    stop();
    if (fd_ >= 0) io_->close(fd_);
}

int V4l2Camera::xioctl(unsigned long request, void* arg) const
{
    int r;
    do r = io_->ioctl(fd_, request, arg);
    while (r < 0 && errno == EINTR);
    return r;
}

void V4l2Camera::fail(const std::string& what, int error) const
{
    if (error == ENODEV || error == ENXIO)
        throw CameraError(path_ + ": the device is gone (" + std::strerror(error) + ", unplugged?) during " + what,
                          error);
    throw CameraError(path_ + ": " + what + ": " + std::strerror(error), error);
}

DeviceInfo V4l2Camera::info() const
{
    DeviceInfo d;
    d.path = path_;
    d.driver = driver_;
    d.card = card_;
    d.bus_info = bus_info_;
    d.capabilities = capabilities_;
    for (uint32_t i = 0;; ++i) {
        v4l2_fmtdesc fd{};
        fd.index = i;
        fd.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        if (xioctl(VIDIOC_ENUM_FMT, &fd) != 0) break;  // EINVAL ends the list
        FormatInfo fi;
        fi.fourcc = fd.pixelformat;
        fi.description = c_string(fd.description, sizeof fd.description);
        fi.compressed = fd.flags & V4L2_FMT_FLAG_COMPRESSED;
        for (uint32_t j = 0;; ++j) {
            v4l2_frmsizeenum fs{};
            fs.index = j;
            fs.pixel_format = fd.pixelformat;
            if (xioctl(VIDIOC_ENUM_FRAMESIZES, &fs) != 0) break;
            if (fs.type != V4L2_FRMSIZE_TYPE_DISCRETE) {  // stepwise/continuous: one range
                fi.sizes.push_back({fs.stepwise.min_width, fs.stepwise.min_height, {}});
                fi.sizes.push_back({fs.stepwise.max_width, fs.stepwise.max_height, {}});
                break;
            }
            FrameSize s{fs.discrete.width, fs.discrete.height, {}};
            for (uint32_t k = 0;; ++k) {
                v4l2_frmivalenum fi_{};
                fi_.index = k;
                fi_.pixel_format = fd.pixelformat;
                fi_.width = s.width;
                fi_.height = s.height;
                if (xioctl(VIDIOC_ENUM_FRAMEINTERVALS, &fi_) != 0) break;
                const v4l2_fract& t = fi_.type == V4L2_FRMIVAL_TYPE_DISCRETE ? fi_.discrete : fi_.stepwise.min;
                if (t.numerator) s.fps.push_back(double(t.denominator) / t.numerator);
                if (fi_.type != V4L2_FRMIVAL_TYPE_DISCRETE) {
                    if (fi_.stepwise.max.numerator)
                        s.fps.push_back(double(fi_.stepwise.max.denominator) / fi_.stepwise.max.numerator);
                    break;
                }
            }
            fi.sizes.push_back(s);
        }
        d.formats.push_back(fi);
    }
    for (uint32_t id : kSessionControls) {
        v4l2_queryctrl q{};
        q.id = id;
        if (xioctl(VIDIOC_QUERYCTRL, &q) != 0 || (q.flags & V4L2_CTRL_FLAG_DISABLED)) continue;
        ControlInfo c;
        c.id = id;
        c.name = c_string(q.name, sizeof q.name);
        c.minimum = q.minimum;
        c.maximum = q.maximum;
        c.step = q.step;
        c.default_value = q.default_value;
        c.is_menu = q.type == V4L2_CTRL_TYPE_MENU;
        c.is_bool = q.type == V4L2_CTRL_TYPE_BOOLEAN;
        get_control(id, c.value);
        d.controls.push_back(c);
    }
    return d;
}

Format V4l2Camera::set_format(uint32_t fourcc, uint32_t width, uint32_t height)
{
    if (streaming_ || !buffers_.empty()) throw CameraError(path_ + ": cannot change the format while streaming", EBUSY);
    v4l2_format f{};
    f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    f.fmt.pix.pixelformat = fourcc;
    f.fmt.pix.width = width;
    f.fmt.pix.height = height;
    f.fmt.pix.field = V4L2_FIELD_NONE;
    if (xioctl(VIDIOC_S_FMT, &f) != 0) fail("VIDIOC_S_FMT " + fourcc_name(fourcc), errno);
    if (f.fmt.pix.field != V4L2_FIELD_NONE && f.fmt.pix.field != V4L2_FIELD_ANY)
        throw CameraError(path_ + ": the driver offers only interlaced frames", EINVAL);
    format_ = {f.fmt.pix.pixelformat, f.fmt.pix.width, f.fmt.pix.height, f.fmt.pix.bytesperline,
               f.fmt.pix.sizeimage};
    return format_;
}

double V4l2Camera::set_frame_rate(double fps)
{
    v4l2_streamparm p{};
    p.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(VIDIOC_G_PARM, &p) != 0 || !(p.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) return 0;
    if (fps > 0) {
        p.parm.capture.timeperframe.numerator = 1000;
        p.parm.capture.timeperframe.denominator = uint32_t(std::lround(fps * 1000));
        if (xioctl(VIDIOC_S_PARM, &p) != 0) fail("VIDIOC_S_PARM", errno);
    }
    const v4l2_fract& t = p.parm.capture.timeperframe;
    return t.numerator ? double(t.denominator) / t.numerator : 0;
}

bool V4l2Camera::set_control(uint32_t id, int32_t value, std::string& note)
{
    v4l2_queryctrl q{};
    q.id = id;
    if (xioctl(VIDIOC_QUERYCTRL, &q) != 0 || (q.flags & V4L2_CTRL_FLAG_DISABLED)) {
        note = "the camera has no such control";
        return false;
    }
    if (q.flags & V4L2_CTRL_FLAG_READ_ONLY) {
        note = "the control is read-only";
        return false;
    }
    int32_t v = value < q.minimum ? q.minimum : value > q.maximum ? q.maximum : value;
    if (q.step > 1) v = q.minimum + (v - q.minimum) / q.step * q.step;
    v4l2_control c{};
    c.id = id;
    c.value = v;
    if (xioctl(VIDIOC_S_CTRL, &c) != 0) {
        const int e = errno;
        if (e == ENODEV || e == ENXIO) fail("VIDIOC_S_CTRL", e);
        note = std::string("VIDIOC_S_CTRL failed: ") + std::strerror(e);
        return false;
    }
    note = v != value ? "clamped to " + std::to_string(v) : "";
    return true;
}

bool V4l2Camera::get_control(uint32_t id, int32_t& value) const
{
    v4l2_control c{};
    c.id = id;
    if (xioctl(VIDIOC_G_CTRL, &c) != 0) return false;
    value = c.value;
    return true;
}

void V4l2Camera::start(unsigned count)
{
    if (streaming_) return;
    v4l2_requestbuffers rb{};
    rb.count = count;
    rb.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    rb.memory = V4L2_MEMORY_MMAP;
    if (xioctl(VIDIOC_REQBUFS, &rb) != 0)
        fail(errno == EINVAL ? "VIDIOC_REQBUFS (the device does not support mmap streaming)" : "VIDIOC_REQBUFS",
             errno);
    if (rb.count == 0) throw CameraError(path_ + ": the driver granted no buffers", ENOMEM);
    // The driver may grant fewer (or more) buffers than asked: use what it gave.
    buffers_.assign(rb.count, Buffer{});
    for (uint32_t i = 0; i < rb.count; ++i) {
        v4l2_buffer b = mmap_buffer(i);
        if (xioctl(VIDIOC_QUERYBUF, &b) != 0) fail_unmapped("VIDIOC_QUERYBUF", errno);
        void* p = io_->mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, off_t(b.m.offset));
        if (p == MAP_FAILED) {
            const int e = errno;  // before the message's allocation
            fail_unmapped(("mmap of buffer " + std::to_string(i)).c_str(), e);
        }
        buffers_[i] = {p, b.length};
    }
    for (uint32_t i = 0; i < rb.count; ++i) {
        v4l2_buffer b = mmap_buffer(i);
        if (xioctl(VIDIOC_QBUF, &b) != 0) fail_unmapped("VIDIOC_QBUF", errno);
    }
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(VIDIOC_STREAMON, &type) != 0) fail_unmapped("VIDIOC_STREAMON", errno);
    streaming_ = true;
    have_sequence_ = false;
}

void V4l2Camera::fail_unmapped(const char* what, int error)
{
    unmap_all();
    fail(what, error);
}

void V4l2Camera::unmap_all()
{
    for (Buffer& b : buffers_)
        if (b.start) io_->munmap(b.start, b.length);
    const bool had = !buffers_.empty();
    buffers_.clear();
    if (had && fd_ >= 0) {  // free the driver's buffers; errors (a lost device) do not matter here
        v4l2_requestbuffers rb{};
        rb.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        rb.memory = V4L2_MEMORY_MMAP;
        xioctl(VIDIOC_REQBUFS, &rb);
    }
}

void V4l2Camera::stop()
{
    if (streaming_) {
        int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        xioctl(VIDIOC_STREAMOFF, &type);
        streaming_ = false;
    }
    unmap_all();
}

Wait V4l2Camera::next(int timeout_ms, Frame& frame)
{
    if (!streaming_) throw CameraError(path_ + ": not streaming", EINVAL);
    pollfd p{fd_, POLLIN, 0};
    const int r = io_->poll(&p, 1, timeout_ms);
    if (r < 0) {
        if (errno == EINTR) return Wait::again;
        fail("poll", errno);
    }
    if (r == 0) return Wait::timeout;
    v4l2_buffer b = mmap_buffer(0);  // the driver fills in the index
    if (xioctl(VIDIOC_DQBUF, &b) != 0) {
        const int e = errno;
        if (e == EAGAIN) return Wait::again;  // woken without a filled buffer
        if (e == EIO) {  // the spec's transient error: this frame is lost, streaming goes on
            ++io_errors_;
            return Wait::again;
        }
        fail("VIDIOC_DQBUF", e);
    }
    if (b.index >= buffers_.size()) throw CameraError(path_ + ": the driver returned an unknown buffer", EPROTO);
    frame = Frame{};
    frame.index = int(b.index);
    frame.data = static_cast<const uint8_t*>(buffers_[b.index].start);
    frame.bytesused = b.bytesused <= buffers_[b.index].length ? b.bytesused : uint32_t(buffers_[b.index].length);
    frame.sequence = b.sequence;
    frame.corrupt = b.flags & V4L2_BUF_FLAG_ERROR;
    if ((b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) {
        frame.timestamp_ns = int64_t(b.timestamp.tv_sec) * 1000000000 + int64_t(b.timestamp.tv_usec) * 1000;
        frame.driver_timestamp = true;
    } else {
        frame.timestamp_ns = monotonic_ns();
    }
    // A gap in the sequence numbers is frames the driver had no buffer for.
    if (have_sequence_ && b.sequence > last_sequence_ + 1) frame.dropped_before = b.sequence - last_sequence_ - 1;
    dropped_ += frame.dropped_before;
    have_sequence_ = true;
    last_sequence_ = b.sequence;
    ++frames_;
    if (frame.corrupt) ++io_errors_;
    return Wait::frame;
}

void V4l2Camera::release(const Frame& frame)
{
    if (!streaming_ || frame.index < 0 || size_t(frame.index) >= buffers_.size()) return;
    v4l2_buffer b = mmap_buffer(uint32_t(frame.index));
    if (xioctl(VIDIOC_QBUF, &b) != 0) fail("VIDIOC_QBUF", errno);
}

std::vector<std::string> discover_cameras(const V4l2Io& io)
{
    std::vector<std::string> found;
    for (int i = 0; i < 64; ++i) {
        const std::string path = "/dev/video" + std::to_string(i);
        const int fd = io.open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
        if (fd < 0) continue;
        v4l2_capability cap{};
        if (io.ioctl(fd, VIDIOC_QUERYCAP, &cap) == 0) {
            const uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
            // Metadata and output nodes of the same camera are not capture devices.
            if ((caps & V4L2_CAP_VIDEO_CAPTURE) && (caps & V4L2_CAP_STREAMING)) found.push_back(path);
        }
        io.close(fd);
    }
    return found;
}

}  // namespace axcam::capture
