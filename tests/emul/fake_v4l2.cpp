// fake_v4l2.cpp — emulated V4L2 capture devices (tests/emul/fake_rig.hpp):
// single-planar VIDEO_CAPTURE with mmap streaming, driven through the
// capture code's I/O seam (fake_rig::v4l2_io()) or, preloaded, through the
// real system calls (fake_v4l2_preload.cpp).
//
// Each open() is an eventfd, readable while a filled buffer can be dequeued,
// so real poll/select/epoll work on it. Buffers live in one memfd per
// allocation, so mmap of a buffer is a real mmap of that memfd. A producer
// thread per streaming camera fills queued buffers, free running at the
// current frame rate or once per trigger edge (line_edge), and applies the
// configured faults. The behaviour follows the V4L2 specification and, where
// it leaves a choice, videobuf2 and uvcvideo.
#include "fake_rig.hpp"
#include "fake_v4l2_internal.hpp"

#include <linux/videodev2.h>
#include <sys/eventfd.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <set>
#include <thread>
#include <tuple>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace fake_rig {
namespace {

using json = nlohmann::json;
using Bytes = std::vector<uint8_t>;

// ---------------------------------------------------------------------------
// Re-entry guard: the fake's own system calls (eventfd, memfd, OpenCV's file
// reads) must not be routed back into the fake by the preload shim.

thread_local int inside_depth = 0;

struct Inside {
    Inside() { ++inside_depth; }
    ~Inside() { --inside_depth; }
    Inside(const Inside&) = delete;
    Inside& operator=(const Inside&) = delete;
};

// ---------------------------------------------------------------------------
// Pixel formats

struct FormatInfo {
    uint32_t fourcc;
    const char* name;         // as in the configuration
    const char* description;  // as the kernel describes it
    uint32_t flags;
};

const FormatInfo kFormats[] = {
    {V4L2_PIX_FMT_YUYV, "YUYV", "YUYV 4:2:2", 0},
    {V4L2_PIX_FMT_GREY, "GREY", "8-bit Greyscale", 0},
    {V4L2_PIX_FMT_NV12, "NV12", "Y/UV 4:2:0", 0},
    {V4L2_PIX_FMT_MJPEG, "MJPG", "Motion-JPEG", V4L2_FMT_FLAG_COMPRESSED},
};

const FormatInfo* format_info(uint32_t fourcc)
{
    for (const FormatInfo& f : kFormats)
        if (f.fourcc == fourcc) return &f;
    return nullptr;
}

struct Size {
    uint32_t w = 0, h = 0;
    bool operator==(const Size& o) const { return w == o.w && h == o.h; }
};

uint32_t bytes_per_line(uint32_t fourcc, uint32_t w)
{
    switch (fourcc) {
    case V4L2_PIX_FMT_YUYV: return 2 * w;
    case V4L2_PIX_FMT_MJPEG: return 0;  // compressed: no lines
    default: return w;                  // GREY; NV12 (both planes share the stride)
    }
}

uint32_t image_size(uint32_t fourcc, Size s)
{
    switch (fourcc) {
    case V4L2_PIX_FMT_YUYV: return 2 * s.w * s.h;
    case V4L2_PIX_FMT_NV12: return s.w * s.h + s.w * ((s.h + 1) / 2);
    // An upper bound, as drivers report for compressed formats: far above what
    // a JPEG of a grey image needs, headers included.
    case V4L2_PIX_FMT_MJPEG: return 2 * s.w * s.h + 8192;
    default: return s.w * s.h;
    }
}

// ---------------------------------------------------------------------------
// Controls: the camera-class controls a UVC camera typically has, plus gain.

struct ControlInfo {
    uint32_t id;
    uint32_t type;
    const char* name;
    int32_t minimum, maximum, step, default_value;
    uint32_t flags;
    uint64_t menu_skip;  // menu items in [minimum, maximum] the device lacks
};

const ControlInfo kControls[] = {  // sorted by id (V4L2_CTRL_FLAG_NEXT_CTRL walks them in order)
    {V4L2_CID_GAIN, V4L2_CTRL_TYPE_INTEGER, "Gain", 0, 255, 1, 32, 0, 0},
    {V4L2_CID_EXPOSURE_AUTO, V4L2_CTRL_TYPE_MENU, "Auto Exposure", V4L2_EXPOSURE_MANUAL,
     V4L2_EXPOSURE_APERTURE_PRIORITY, 1, V4L2_EXPOSURE_APERTURE_PRIORITY, V4L2_CTRL_FLAG_UPDATE,
     uint64_t(1) << V4L2_EXPOSURE_SHUTTER_PRIORITY},
    {V4L2_CID_EXPOSURE_ABSOLUTE, V4L2_CTRL_TYPE_INTEGER, "Exposure Time, Absolute", 1, 10000, 1, 156, 0, 0},
    {V4L2_CID_FOCUS_ABSOLUTE, V4L2_CTRL_TYPE_INTEGER, "Focus, Absolute", 0, 1023, 1, 0, 0, 0},
    {V4L2_CID_FOCUS_AUTO, V4L2_CTRL_TYPE_BOOLEAN, "Focus, Automatic Continuous", 0, 1, 1, 1,
     V4L2_CTRL_FLAG_UPDATE, 0},
};

const ControlInfo* control_info(uint32_t id)
{
    for (const ControlInfo& c : kControls)
        if (c.id == id) return &c;
    return nullptr;
}

const char* menu_name(uint32_t id, int64_t index)
{
    if (id != V4L2_CID_EXPOSURE_AUTO) return nullptr;
    switch (index) {
    case V4L2_EXPOSURE_MANUAL: return "Manual Mode";
    case V4L2_EXPOSURE_APERTURE_PRIORITY: return "Aperture Priority Mode";
    default: return nullptr;
    }
}

// 0, or the errno a driver gives for setting c to v. The specification allows
// ERANGE for out-of-range values (uvcvideo and the control framework clamp
// integers instead; the fake is strict so that tests see the error).
int validate_control(const ControlInfo& c, int32_t v)
{
    if (v < c.minimum || v > c.maximum) return ERANGE;
    if (c.type == V4L2_CTRL_TYPE_MENU && v < 64 && (c.menu_skip >> v) & 1) return EINVAL;
    return 0;
}

// ---------------------------------------------------------------------------
// Configuration of one camera (fake_rig.hpp documents the JSON)

struct Faults {
    unsigned eagain_every = 0;
    std::set<uint64_t> drop, eio, error_flag;
    int64_t enodev_after = -1;  // none
};

struct CameraConfig {
    std::string path, card, bus_info;
    std::vector<std::string> frame_files;  // sorted PNG files, empty: test pattern
    std::vector<uint32_t> formats;
    std::vector<Size> sizes;
    std::vector<unsigned> fps;
    bool triggered = false;
    std::string trigger_chip;
    unsigned trigger_line = 0;
    int64_t latency_ns = 2000000;
    int64_t jitter_ns = 0;
    unsigned max_buffers = 32;
    bool controls = true;
    Faults faults;
};

double number_or(const json& j, const char* key, double fallback)
{
    const auto it = j.find(key);
    return it != j.end() && it->is_number() ? it->get<double>() : fallback;
}

std::string string_or(const json& j, const char* key, const std::string& fallback)
{
    const auto it = j.find(key);
    return it != j.end() && it->is_string() ? it->get<std::string>() : fallback;
}

std::set<uint64_t> frame_numbers(const json& faults, const char* key)
{
    std::set<uint64_t> out;
    const auto it = faults.find(key);
    if (it == faults.end() || !it->is_array()) return out;
    for (const json& v : *it)
        if (v.is_number() && v.get<double>() >= 0) out.insert(uint64_t(v.get<double>()));
    return out;
}

// "/dev/gpiochip0" and "gpiochip0" name the same chip.
std::string chip_name(const std::string& s) { return s.rfind("/dev/", 0) == 0 ? s.substr(5) : s; }

std::vector<std::string> png_files(const std::string& dir)
{
    std::vector<std::string> files;
    std::error_code ec;
    for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
        std::string ext = it->path().extension().string();
        std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
        if (ext == ".png") files.push_back(it->path().string());
    }
    std::sort(files.begin(), files.end());
    return files;
}

Faults parse_faults(const json& cam)
{
    Faults f;
    const auto it = cam.find("faults");
    if (it == cam.end() || !it->is_object()) return f;
    f.eagain_every = unsigned(std::max(0.0, number_or(*it, "eagain_every", 0)));
    f.drop = frame_numbers(*it, "drop");
    f.eio = frame_numbers(*it, "eio");
    f.error_flag = frame_numbers(*it, "error_flag");
    const double after = number_or(*it, "enodev_after", -1);
    f.enodev_after = after >= 0 ? int64_t(after) : -1;
    return f;
}

// A camera entry; false if it has no path. Bad fields fall back to defaults:
// a driver has no way to reject its hardware.
bool parse_camera(const json& cam, size_t number, CameraConfig& c)
{
    if (!cam.is_object()) return false;
    c.path = string_or(cam, "path", "");
    if (c.path.empty()) return false;
    c.card = string_or(cam, "card", "Fake camera " + std::to_string(number));
    c.bus_info = string_or(cam, "bus_info", "fake:" + std::to_string(number));
    const std::string frames = string_or(cam, "frames", "");
    if (!frames.empty()) c.frame_files = png_files(frames);

    if (const auto it = cam.find("formats"); it != cam.end() && it->is_array())
        for (const json& f : *it)
            for (const FormatInfo& info : kFormats)
                if (f.is_string() && f.get<std::string>() == info.name &&
                    std::find(c.formats.begin(), c.formats.end(), info.fourcc) == c.formats.end())
                    c.formats.push_back(info.fourcc);
    if (c.formats.empty())
        for (const FormatInfo& info : kFormats) c.formats.push_back(info.fourcc);

    if (const auto it = cam.find("sizes"); it != cam.end() && it->is_array())
        for (const json& s : *it)
            if (s.is_array() && s.size() == 2 && s[0].is_number() && s[1].is_number() && s[0].get<double>() >= 1 &&
                s[1].get<double>() >= 1 && s[0].get<double>() <= 16384 && s[1].get<double>() <= 16384)
                c.sizes.push_back({uint32_t(s[0].get<double>()), uint32_t(s[1].get<double>())});

    if (const auto it = cam.find("fps"); it != cam.end() && it->is_array())
        for (const json& f : *it)
            if (f.is_number() && f.get<double>() >= 1 && f.get<double>() <= 10000) c.fps.push_back(unsigned(f.get<double>()));
    if (c.fps.empty()) c.fps = {30, 15};

    const std::string trigger = string_or(cam, "trigger", "");
    const size_t colon = trigger.rfind(':');
    if (colon != std::string::npos && colon > 0 && colon + 1 < trigger.size()) {
        char* end = nullptr;
        const unsigned long line = std::strtoul(trigger.c_str() + colon + 1, &end, 10);
        if (end && *end == '\0') {
            c.triggered = true;
            c.trigger_chip = chip_name(trigger.substr(0, colon));
            c.trigger_line = unsigned(line);
        }
    }
    c.latency_ns = int64_t(std::max(0.0, number_or(cam, "latency_us", 2000)) * 1000);
    c.jitter_ns = int64_t(std::max(0.0, number_or(cam, "timestamp_jitter_us", 0)) * 1000);
    // videobuf2 never holds more than VIDEO_MAX_FRAME buffers.
    c.max_buffers = unsigned(std::clamp(number_or(cam, "max_buffers", VIDEO_MAX_FRAME), 1.0, double(VIDEO_MAX_FRAME)));
    if (const auto it = cam.find("controls"); it != cam.end() && it->is_boolean()) c.controls = it->get<bool>();
    c.faults = parse_faults(cam);
    return true;
}

// ---------------------------------------------------------------------------
// Frame content: the configured PNGs (decoded once, converted once per
// format and size) or a moving test pattern.

cv::Mat test_pattern(uint64_t frame_no, Size s)
{
    cv::Mat m(int(s.h), int(s.w), CV_8UC1);
    const unsigned shift = unsigned(frame_no * 4);
    for (int y = 0; y < m.rows; ++y)
        for (int x = 0; x < m.cols; ++x) m.at<uint8_t>(y, x) = uint8_t(unsigned(x + y) + shift);
    return m;
}

// The grey image as the bytes of a buffer in fourcc; empty if it cannot be
// encoded within max_bytes (the buffer size).
Bytes convert(const cv::Mat& grey, uint32_t fourcc, size_t max_bytes)
{
    const size_t w = size_t(grey.cols), h = size_t(grey.rows);
    Bytes out;
    switch (fourcc) {
    case V4L2_PIX_FMT_YUYV:
        out.resize(2 * w * h, 128);  // U = V = 128: no colour
        for (size_t y = 0; y < h; ++y)
            for (size_t x = 0; x < w; ++x) out[2 * (y * w + x)] = grey.at<uint8_t>(int(y), int(x));
        break;
    case V4L2_PIX_FMT_NV12:
        out.resize(w * h + w * ((h + 1) / 2), 128);  // the UV plane stays 128
        for (size_t y = 0; y < h; ++y) std::memcpy(&out[y * w], grey.ptr<uint8_t>(int(y)), w);
        break;
    case V4L2_PIX_FMT_MJPEG:
        // Lower the quality if a frame would not fit the buffer (it never
        // should with the bound image_size gives).
        for (int quality : {90, 50, 10}) {
            out.clear();
            if (cv::imencode(".jpg", grey, out, {cv::IMWRITE_JPEG_QUALITY, quality}) && out.size() <= max_bytes) break;
            out.clear();
        }
        break;
    default:  // GREY
        out.resize(w * h);
        for (size_t y = 0; y < h; ++y) std::memcpy(&out[y * w], grey.ptr<uint8_t>(int(y)), w);
        break;
    }
    if (out.size() > max_bytes) out.clear();
    return out;
}

class FrameSource {
public:
    explicit FrameSource(std::vector<std::string> files) : files_(std::move(files)) {}

    bool has_files() const { return !files_.empty(); }

    // The size of the first frame (0x0 if there is none or it cannot be read).
    Size first_size()
    {
        std::lock_guard<std::mutex> lock(mutex_);
        const cv::Mat& m = decoded(0);
        return {uint32_t(m.cols), uint32_t(m.rows)};
    }

    // Frame frame_no (files loop) as buffer bytes; null if it cannot be made.
    std::shared_ptr<const Bytes> frame(uint64_t frame_no, uint32_t fourcc, Size size, size_t max_bytes)
    {
        try {
            return make_frame(frame_no, fourcc, size, max_bytes);
        } catch (const std::exception&) {  // OpenCV or memory: this frame comes out broken
            return nullptr;
        }
    }

private:
    static constexpr size_t kCacheLimit = size_t(512) << 20;

    std::shared_ptr<const Bytes> make_frame(uint64_t frame_no, uint32_t fourcc, Size size, size_t max_bytes)
    {
        if (files_.empty()) return std::make_shared<const Bytes>(convert(test_pattern(frame_no, size), fourcc, max_bytes));
        const size_t file = size_t(frame_no % files_.size());
        std::lock_guard<std::mutex> lock(mutex_);
        const auto key = std::make_tuple(file, fourcc, size.w, size.h);
        if (const auto it = converted_.find(key); it != converted_.end()) return it->second;
        cv::Mat grey = decoded(file);
        if (grey.empty()) {
            grey = test_pattern(frame_no, size);  // an unreadable file: the sensor still delivers something
        } else if (grey.cols != int(size.w) || grey.rows != int(size.h)) {
            cv::Mat resized;
            const bool shrink = size.w < uint32_t(grey.cols) && size.h < uint32_t(grey.rows);
            cv::resize(grey, resized, cv::Size(int(size.w), int(size.h)), 0, 0, shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
            grey = resized;
        }
        auto bytes = std::make_shared<const Bytes>(convert(grey, fourcc, max_bytes));
        if (cached_bytes_ > kCacheLimit) {  // many large frames in many formats: start over
            converted_.clear();
            cached_bytes_ = 0;
        }
        cached_bytes_ += bytes->size();
        converted_[key] = bytes;
        return bytes;
    }

    const cv::Mat& decoded(size_t file)  // with mutex_ held
    {
        auto it = grey_.find(file);
        if (it == grey_.end()) {
            cv::Mat m;
            try {
                if (file < files_.size()) m = cv::imread(files_[file], cv::IMREAD_GRAYSCALE);
            } catch (const cv::Exception&) {
                m = cv::Mat();  // unreadable: served as a test pattern
            }
            it = grey_.emplace(file, m).first;
        }
        return it->second;
    }

    std::vector<std::string> files_;
    std::mutex mutex_;
    std::map<size_t, cv::Mat> grey_;
    std::map<std::tuple<size_t, uint32_t, uint32_t, uint32_t>, std::shared_ptr<const Bytes>> converted_;
    size_t cached_bytes_ = 0;
};

// ---------------------------------------------------------------------------
// Buffers: one memfd per REQBUFS, each buffer at a page-aligned offset. Kept
// alive by the camera and by every user mapping of it, so a mapping outlives
// a close or a reset the way a real one does.

struct BufferSet {
    int memfd = -1;
    uint8_t* base = nullptr;  // the fake's own mapping, for filling frames
    size_t stride = 0;        // offset between buffers
    uint32_t length = 0;      // of each buffer: sizeimage at REQBUFS
    uint32_t count = 0;
    std::unique_ptr<std::atomic<int>[]> maps;  // user mappings per buffer

    ~BufferSet()
    {
        Inside in;
        if (base) ::munmap(base, stride * count);
        if (memfd >= 0) ::close(memfd);
    }
    bool mapped() const
    {
        for (uint32_t i = 0; i < count; ++i)
            if (maps[i].load() > 0) return true;
        return false;
    }
};

std::shared_ptr<BufferSet> allocate_buffers(uint32_t count, uint32_t length)
{
    const size_t page = size_t(sysconf(_SC_PAGESIZE));
    auto b = std::make_shared<BufferSet>();
    b->length = length;
    b->stride = (size_t(length) + page - 1) / page * page;
    b->count = count;
    b->maps.reset(new std::atomic<int>[count]);
    for (uint32_t i = 0; i < count; ++i) b->maps[i] = 0;
    b->memfd = memfd_create("axcam-fake-v4l2", MFD_CLOEXEC);
    if (b->memfd < 0 || ftruncate(b->memfd, off_t(b->stride * count)) != 0) return nullptr;
    void* p = ::mmap(nullptr, b->stride * count, PROT_READ | PROT_WRITE, MAP_SHARED, b->memfd, 0);
    if (p == MAP_FAILED) return nullptr;
    b->base = static_cast<uint8_t*>(p);
    return b;
}

enum class BufState { dequeued, queued, done };

struct BufferInfo {
    BufState state = BufState::dequeued;
    uint32_t bytesused = 0;
    uint32_t sequence = 0;
    int64_t timestamp_ns = 0;
    bool error = false;  // dequeued with V4L2_BUF_FLAG_ERROR
    bool eio = false;    // DQBUF fails with EIO and requeues it
};

// ---------------------------------------------------------------------------
// A camera: device state (format, rate, controls) persists across opens, as
// on real hardware; the buffer queue belongs to the handle that allocated it.

struct Camera {
    Camera(CameraConfig c, size_t number)
        : cfg(std::move(c)), frames(cfg.frame_files), rng(uint32_t(0x5eed + number))
    {
    }

    const CameraConfig cfg;
    FrameSource frames;

    std::mutex mutex;
    std::condition_variable done_cv;      // blocking DQBUF waits here
    std::condition_variable producer_cv;  // the producer waits for edges, frame times, stop

    uint32_t pixelformat = 0;
    Size size;
    unsigned fps = 30;
    std::map<uint32_t, int32_t> controls;
    std::vector<Size> sizes;  // cfg.sizes, or the frames' size

    bool unplugged = false;
    bool removed = false;          // reset: every waiter leaves
    uint64_t frames_produced = 0;  // since load: the faults' frame numbers
    uint64_t ready_signals = 0;

    std::map<int, bool> handles;  // open eventfds -> whether signalled now
    int owner = -1;               // the handle whose REQBUFS allocated the queue
    std::shared_ptr<BufferSet> buffers;
    std::vector<BufferInfo> info;
    std::deque<uint32_t> queued, done;
    bool streaming = false;
    bool waiting_for_buffers = true;  // no QBUF since REQBUFS/STREAMOFF: poll says POLLERR
    uint32_t sequence = 0;
    uint64_t generation = 0;  // of the stream; a producer of an older one stops
    unsigned spurious = 0;    // pending wake-ups without a frame (eagain_every)
    std::deque<int64_t> edges;
    std::thread producer;
    std::mt19937 rng;
};

// Whether a filled buffer (or a spurious wake-up, or an unplug) is pending:
// made visible on every handle's eventfd.
void sync_ready(Camera& cam)
{
    const bool ready = cam.unplugged || (cam.streaming && (!cam.done.empty() || cam.spurious > 0));
    for (auto& [fd, signalled] : cam.handles) {
        if (signalled == ready) continue;
        if (ready) {
            const uint64_t one = 1;
            if (::write(fd, &one, sizeof one) != sizeof one) continue;
        } else {
            pollfd p{fd, POLLIN, 0};
            uint64_t value = 0;
            if (::poll(&p, 1, 0) == 1 && (p.revents & POLLIN) && ::read(fd, &value, sizeof value) != sizeof value)
                continue;
        }
        signalled = ready;
    }
}

void join(std::thread& t)
{
    if (t.joinable()) t.join();
}

// Stops streaming (the producer ends; the caller joins the returned thread
// after unlocking) and returns every buffer to the dequeued state, filled
// ones discarded, as STREAMOFF does.
std::thread stop_streaming(Camera& cam)
{
    cam.streaming = false;
    ++cam.generation;
    for (BufferInfo& b : cam.info) b.state = BufState::dequeued;
    cam.queued.clear();
    cam.done.clear();
    cam.spurious = 0;
    cam.edges.clear();
    cam.waiting_for_buffers = true;
    sync_ready(cam);
    cam.producer_cv.notify_all();
    cam.done_cv.notify_all();
    return std::move(cam.producer);
}

void free_buffers(Camera& cam)
{
    cam.buffers.reset();  // user mappings keep their own reference
    cam.info.clear();
    cam.queued.clear();
    cam.done.clear();
    cam.owner = -1;
}

void unplug(Camera& cam)
{
    cam.unplugged = true;
    sync_ready(cam);  // every handle readable, so poll wakes and sees POLLERR
    cam.producer_cv.notify_all();
    cam.done_cv.notify_all();
}

std::shared_ptr<Camera> make_camera(CameraConfig cfg, size_t number)
{
    auto cam = std::make_shared<Camera>(std::move(cfg), number);
    cam->sizes = cam->cfg.sizes;
    if (cam->sizes.empty()) {
        const Size first = cam->frames.has_files() ? cam->frames.first_size() : Size{};
        cam->sizes.push_back(first.w && first.h ? first : Size{640, 480});
    }
    cam->pixelformat = cam->cfg.formats.front();
    cam->size = cam->sizes.front();
    cam->fps = cam->cfg.fps.front();
    if (cam->cfg.controls)
        for (const ControlInfo& c : kControls) cam->controls[c.id] = c.default_value;
    return cam;
}

// ---------------------------------------------------------------------------
// The table of cameras and handles, and the registry of user mappings.
// Lock order: table, then a camera, then the mappings.

struct Table {
    std::mutex mutex;
    bool built = false;
    std::vector<std::shared_ptr<Camera>> cameras;
    std::map<int, std::shared_ptr<Camera>> handles;
    std::atomic<int> open_handles{0};
};

// Never destroyed: the preloaded program may exit with cameras streaming.
Table& table()
{
    static Table* t = new Table;
    return *t;
}

struct Mapping {
    std::shared_ptr<BufferSet> buffers;
    uint32_t index;
};

struct Mappings {
    std::mutex mutex;
    std::map<uintptr_t, Mapping> by_address;
    std::atomic<int> count{0};
};

Mappings& mappings()
{
    static Mappings* m = new Mappings;
    return *m;
}

// The cameras of the configuration, into the locked table.
void build_cameras(Table& t)
{
    const json& conf = config();
    const auto it = conf.find("cameras");
    if (it == conf.end() || !it->is_array()) return;
    for (size_t i = 0; i < it->size(); ++i) {
        CameraConfig c;
        if (!parse_camera((*it)[i], i, c)) continue;
        const bool duplicate = std::any_of(t.cameras.begin(), t.cameras.end(),
                                           [&](const std::shared_ptr<Camera>& o) { return o->cfg.path == c.path; });
        if (!duplicate) t.cameras.push_back(make_camera(std::move(c), i));
    }
}

// With the table locked: the cameras of the current configuration.
void ensure_built(Table& t)
{
    if (t.built) return;
    t.built = true;
    try {
        build_cameras(t);
    } catch (const std::exception&) {
        // Out of memory (or OpenCV failing on the first frame): the cameras built so far.
    }
}

std::shared_ptr<Camera> camera_of_fd(int fd)
{
    Table& t = table();
    if (t.open_handles.load() == 0) return nullptr;
    std::lock_guard<std::mutex> lock(t.mutex);
    const auto it = t.handles.find(fd);
    return it == t.handles.end() ? nullptr : it->second;
}

std::shared_ptr<Camera> camera_of_path(Table& t, const std::string& path)  // table locked
{
    ensure_built(t);
    for (const auto& cam : t.cameras)
        if (cam->cfg.path == path) return cam;
    return nullptr;
}

// ---------------------------------------------------------------------------
// Frame production

bool stream_ended(const Camera& cam, uint64_t generation)
{
    return cam.removed || cam.unplugged || !cam.streaming || cam.generation != generation;
}

// Waits until CLOCK_MONOTONIC reaches t_ns; false if the stream ended first.
bool wait_until(Camera& cam, std::unique_lock<std::mutex>& lock, uint64_t generation, int64_t t_ns)
{
    const auto deadline = std::chrono::steady_clock::time_point(std::chrono::nanoseconds(t_ns));
    while (!stream_ended(cam, generation) && now_ns() < t_ns) cam.producer_cv.wait_until(lock, deadline);
    return !stream_ended(cam, generation);
}

// The sensor delivers one frame with timestamp ts_ns; false if the stream
// ended (or the camera is unplugged now).
bool produce_frame(const std::shared_ptr<Camera>& camp, std::unique_lock<std::mutex>& lock, uint64_t generation,
                   int64_t ts_ns)
{
    Camera& cam = *camp;
    const Faults& faults = cam.cfg.faults;
    const uint64_t frame_no = cam.frames_produced;
    if (faults.enodev_after >= 0 && frame_no >= uint64_t(faults.enodev_after)) {
        unplug(cam);
        return false;
    }
    ++cam.frames_produced;
    const uint32_t sequence = cam.sequence++;  // a lost frame still takes its number
    if (faults.drop.count(frame_no) || cam.queued.empty()) return true;

    const bool eio = faults.eio.count(frame_no) > 0;
    const bool error = faults.error_flag.count(frame_no) > 0;
    std::shared_ptr<const Bytes> content;
    if (!eio && !error) {
        // Render without the lock: decoding and encoding may take a while,
        // and the format cannot change while buffers exist.
        const uint32_t fourcc = cam.pixelformat;
        const Size size = cam.size;
        const size_t length = cam.buffers->length;
        lock.unlock();
        content = cam.frames.frame(frame_no, fourcc, size, length);
        lock.lock();
        if (stream_ended(cam, generation)) return false;
    }
    const uint32_t index = cam.queued.front();
    cam.queued.pop_front();
    BufferInfo& b = cam.info[index];
    b = BufferInfo{};
    b.state = BufState::done;
    b.sequence = sequence;
    // A free-running sensor exposes when the emulation can make the frame:
    // one that came more than a frame period late (a slow first decode) is
    // stamped when it is ready, not when it was due.
    const int64_t now = now_ns();
    const bool late = !cam.cfg.triggered && now - ts_ns > 1000000000 / int64_t(std::max(1u, cam.fps));
    b.timestamp_ns = late ? now : ts_ns;
    b.eio = eio;
    b.error = error || (!eio && (!content || content->empty()));
    if (!b.error && !eio) {
        std::memcpy(cam.buffers->base + size_t(index) * cam.buffers->stride, content->data(), content->size());
        b.bytesused = uint32_t(content->size());
    }
    cam.done.push_back(index);
    ++cam.ready_signals;
    if (faults.eagain_every && cam.ready_signals % faults.eagain_every == 0) ++cam.spurious;
    sync_ready(cam);
    cam.done_cv.notify_all();
    return true;
}

int64_t jitter(Camera& cam)
{
    if (cam.cfg.jitter_ns <= 0) return 0;
    return std::uniform_int_distribution<int64_t>(-cam.cfg.jitter_ns, cam.cfg.jitter_ns)(cam.rng);
}

// The producer of one stream: free running from start_ns at the current
// rate, or one frame per trigger edge; each frame ready latency after its
// start (or edge) and stamped then.
void produce_stream(const std::shared_ptr<Camera>& camp, uint64_t generation, int64_t start_ns)
{
    Camera& cam = *camp;
    std::unique_lock<std::mutex> lock(cam.mutex);
    int64_t frame_start = start_ns;
    for (;;) {
        int64_t ready_ns;
        if (cam.cfg.triggered) {
            while (!stream_ended(cam, generation) && cam.edges.empty()) cam.producer_cv.wait(lock);
            if (stream_ended(cam, generation)) return;
            ready_ns = cam.edges.front() + cam.cfg.latency_ns;
            if (!wait_until(cam, lock, generation, ready_ns)) return;
            cam.edges.pop_front();
        } else {
            ready_ns = frame_start + cam.cfg.latency_ns;
            if (!wait_until(cam, lock, generation, ready_ns)) return;
            frame_start += 1000000000 / int64_t(std::max(1u, cam.fps));
        }
        if (!produce_frame(camp, lock, generation, ready_ns + jitter(cam))) return;
        if (!cam.cfg.triggered) {
            // A sensor keeps its rate: if producing fell behind (a frame's
            // first decode), the frames it had no time for are lost, their
            // sequence numbers skipped, and stamps stay on the real clock.
            const int64_t period = 1000000000 / int64_t(std::max(1u, cam.fps));
            for (const int64_t now = now_ns(); frame_start + period < now; frame_start += period) ++cam.sequence;
        }
    }
}

void run_producer(std::shared_ptr<Camera> camp, uint64_t generation, int64_t start_ns)
{
    Inside in;  // for the whole thread
    try {
        produce_stream(camp, generation, start_ns);
    } catch (const std::exception&) {
        // Out of memory: the sensor stops delivering, as a wedged one would.
    }
}

// ---------------------------------------------------------------------------
// ioctl handlers: 0 or an errno. Called with the camera locked.

struct Call {
    const std::shared_ptr<Camera>& camp;
    Camera& cam;
    int fd;
    std::unique_lock<std::mutex>& lock;
};

template <size_t N>
void copy_string(uint8_t (&dst)[N], const std::string& s)
{
    std::memset(dst, 0, N);
    std::memcpy(dst, s.data(), std::min(s.size(), N - 1));
}

template <size_t N>
void copy_string(char (&dst)[N], const std::string& s)
{
    std::memset(dst, 0, N);
    std::memcpy(dst, s.data(), std::min(s.size(), N - 1));
}

int querycap(Call& c, v4l2_capability* cap)
{
    std::memset(cap, 0, sizeof *cap);
    copy_string(cap->driver, "axcam-fake");
    copy_string(cap->card, c.cam.cfg.card);
    copy_string(cap->bus_info, c.cam.cfg.bus_info);
    cap->version = (6u << 16) | (1u << 8);  // the kernel version, as drivers report it
    // The V4L2 core adds EXT_PIX_FORMAT for every driver.
    cap->device_caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING | V4L2_CAP_EXT_PIX_FORMAT;
    cap->capabilities = cap->device_caps | V4L2_CAP_DEVICE_CAPS;
    return 0;
}

int enum_fmt(Call& c, v4l2_fmtdesc* f)
{
    if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || f->index >= c.cam.cfg.formats.size()) return EINVAL;
    const uint32_t index = f->index;
    const FormatInfo* info = format_info(c.cam.cfg.formats[index]);
    std::memset(f, 0, sizeof *f);
    f->index = index;
    f->type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    f->flags = info->flags;
    copy_string(f->description, info->description);
    f->pixelformat = info->fourcc;
    return 0;
}

bool supports_format(const Camera& cam, uint32_t fourcc)
{
    return std::find(cam.cfg.formats.begin(), cam.cfg.formats.end(), fourcc) != cam.cfg.formats.end();
}

int enum_framesizes(Call& c, v4l2_frmsizeenum* s)
{
    if (!supports_format(c.cam, s->pixel_format) || s->index >= c.cam.sizes.size()) return EINVAL;
    const Size size = c.cam.sizes[s->index];
    s->type = V4L2_FRMSIZE_TYPE_DISCRETE;
    s->discrete.width = size.w;
    s->discrete.height = size.h;
    s->reserved[0] = s->reserved[1] = 0;
    return 0;
}

int enum_frameintervals(Call& c, v4l2_frmivalenum* f)
{
    const Size size{f->width, f->height};
    if (!supports_format(c.cam, f->pixel_format) || f->index >= c.cam.cfg.fps.size() ||
        std::find(c.cam.sizes.begin(), c.cam.sizes.end(), size) == c.cam.sizes.end())
        return EINVAL;
    f->type = V4L2_FRMIVAL_TYPE_DISCRETE;
    f->discrete.numerator = 1;
    f->discrete.denominator = c.cam.cfg.fps[f->index];
    f->reserved[0] = f->reserved[1] = 0;
    return 0;
}

// The supported size nearest to the one asked for, by the measure uvcvideo
// uses (the area the two do not share).
Size nearest_size(const std::vector<Size>& sizes, uint32_t w, uint32_t h)
{
    Size best = sizes.front();
    uint64_t best_d = UINT64_MAX;
    for (const Size& s : sizes) {
        const uint64_t common = uint64_t(std::min(s.w, w)) * std::min(s.h, h);
        const uint64_t d = uint64_t(s.w) * s.h + uint64_t(w) * h - 2 * common;
        if (d < best_d) {
            best_d = d;
            best = s;
        }
    }
    return best;
}

void fill_pix(v4l2_pix_format& pix, uint32_t fourcc, Size size)
{
    std::memset(&pix, 0, sizeof pix);
    pix.width = size.w;
    pix.height = size.h;
    pix.pixelformat = fourcc;
    pix.field = V4L2_FIELD_NONE;
    pix.bytesperline = bytes_per_line(fourcc, size.w);
    pix.sizeimage = image_size(fourcc, size);
    pix.colorspace = fourcc == V4L2_PIX_FMT_MJPEG ? V4L2_COLORSPACE_JPEG : V4L2_COLORSPACE_SRGB;
    pix.priv = V4L2_PIX_FMT_PRIV_MAGIC;  // the core sets it: the extended fields are valid
}

int g_fmt(Call& c, v4l2_format* f)
{
    if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return EINVAL;
    fill_pix(f->fmt.pix, c.cam.pixelformat, c.cam.size);
    return 0;
}

// TRY_FMT, and S_FMT when set: the driver adjusts what it cannot do.
int try_fmt(Call& c, v4l2_format* f, bool set)
{
    if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return EINVAL;
    if (set && c.cam.buffers) return EBUSY;
    const uint32_t fourcc = supports_format(c.cam, f->fmt.pix.pixelformat) ? f->fmt.pix.pixelformat
                                                                            : c.cam.cfg.formats.front();
    const Size size = nearest_size(c.cam.sizes, f->fmt.pix.width, f->fmt.pix.height);
    fill_pix(f->fmt.pix, fourcc, size);
    if (set) {
        c.cam.pixelformat = fourcc;
        c.cam.size = size;
    }
    return 0;
}

int g_parm(Call& c, v4l2_streamparm* p)
{
    if (p->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return EINVAL;
    std::memset(&p->parm.capture, 0, sizeof p->parm.capture);
    p->parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
    p->parm.capture.timeperframe = {1, c.cam.fps};
    return 0;
}

int s_parm(Call& c, v4l2_streamparm* p)
{
    if (p->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return EINVAL;
    if (c.cam.streaming) return EBUSY;  // as uvcvideo
    const v4l2_fract t = p->parm.capture.timeperframe;
    unsigned fps = c.cam.cfg.fps.front();  // zero asks for the nominal rate
    if (t.numerator && t.denominator) {
        const double want = double(t.numerator) / t.denominator;  // seconds per frame
        double best = 1e300;
        for (unsigned f : c.cam.cfg.fps)
            if (std::abs(1.0 / f - want) < best) {
                best = std::abs(1.0 / f - want);
                fps = f;
            }
    }
    c.cam.fps = fps;
    return g_parm(c, p);
}

// The flags of a control now: a manual value is inactive while its automatic
// counterpart is on.
uint32_t control_flags(const Camera& cam, const ControlInfo& info)
{
    uint32_t flags = info.flags;
    if (info.id == V4L2_CID_EXPOSURE_ABSOLUTE && cam.controls.at(V4L2_CID_EXPOSURE_AUTO) != V4L2_EXPOSURE_MANUAL)
        flags |= V4L2_CTRL_FLAG_INACTIVE;
    if (info.id == V4L2_CID_FOCUS_ABSOLUTE && cam.controls.at(V4L2_CID_FOCUS_AUTO) != 0) flags |= V4L2_CTRL_FLAG_INACTIVE;
    return flags;
}

// The control id names, or with V4L2_CTRL_FLAG_NEXT_CTRL the next one after it.
const ControlInfo* find_control(const Camera& cam, uint32_t id)
{
    if (!cam.cfg.controls) return nullptr;
    const uint32_t next_flags = V4L2_CTRL_FLAG_NEXT_CTRL | V4L2_CTRL_FLAG_NEXT_COMPOUND;
    if (!(id & next_flags)) return control_info(id);
    const uint32_t after = id & ~next_flags;
    for (const ControlInfo& c : kControls)
        if (c.id > after) return &c;
    return nullptr;
}

int queryctrl(Call& c, v4l2_queryctrl* q)
{
    const ControlInfo* info = find_control(c.cam, q->id);
    if (!info) return EINVAL;
    std::memset(q, 0, sizeof *q);
    q->id = info->id;
    q->type = info->type;
    copy_string(q->name, info->name);
    q->minimum = info->minimum;
    q->maximum = info->maximum;
    q->step = info->step;
    q->default_value = info->default_value;
    q->flags = control_flags(c.cam, *info);
    return 0;
}

int query_ext_ctrl(Call& c, v4l2_query_ext_ctrl* q)
{
    const ControlInfo* info = find_control(c.cam, q->id);
    if (!info) return EINVAL;
    std::memset(q, 0, sizeof *q);
    q->id = info->id;
    q->type = info->type;
    copy_string(q->name, info->name);
    q->minimum = info->minimum;
    q->maximum = info->maximum;
    q->step = uint64_t(info->step);
    q->default_value = info->default_value;
    q->flags = control_flags(c.cam, *info);
    q->elem_size = sizeof(int32_t);
    q->elems = 1;
    return 0;
}

int querymenu(Call& c, v4l2_querymenu* m)
{
    const ControlInfo* info = c.cam.cfg.controls ? control_info(m->id) : nullptr;
    if (!info || info->type != V4L2_CTRL_TYPE_MENU || int64_t(m->index) < info->minimum ||
        int64_t(m->index) > info->maximum)
        return EINVAL;
    const char* name = menu_name(m->id, m->index);
    if (!name) return EINVAL;  // an item the device skips
    // v4l2_querymenu is packed: no reference to its name.
    uint8_t text[sizeof m->name];
    copy_string(text, name);
    std::memcpy(m->name, text, sizeof text);
    m->reserved = 0;
    return 0;
}

int g_ctrl(Call& c, v4l2_control* ctl)
{
    if (!c.cam.cfg.controls || !control_info(ctl->id)) return EINVAL;
    ctl->value = c.cam.controls.at(ctl->id);
    return 0;
}

int s_ctrl(Call& c, v4l2_control* ctl)
{
    const ControlInfo* info = c.cam.cfg.controls ? control_info(ctl->id) : nullptr;
    if (!info) return EINVAL;
    if (const int e = validate_control(*info, ctl->value)) return e;
    c.cam.controls[ctl->id] = ctl->value;
    return 0;
}

enum class ExtCtrls { get, try_, set };

// G/TRY/S_EXT_CTRLS: each control checked first (error_idx names the bad
// one; for S_EXT_CTRLS a value error reports count, meaning nothing was set),
// then all read or written.
int ext_ctrls(Call& c, v4l2_ext_controls* cs, ExtCtrls op)
{
    const uint32_t which = cs->which;
    const bool defaults = which == V4L2_CTRL_WHICH_DEF_VAL;
    if (which == V4L2_CTRL_WHICH_REQUEST_VAL || (defaults && op != ExtCtrls::get)) return EINVAL;
    if (cs->count && !cs->controls) return EFAULT;
    cs->error_idx = cs->count;
    for (uint32_t i = 0; i < cs->count; ++i) {
        const v4l2_ext_control& x = cs->controls[i];
        const ControlInfo* info = c.cam.cfg.controls ? control_info(x.id) : nullptr;
        if (!info || (which && !defaults && V4L2_CTRL_ID2WHICH(x.id) != which)) {
            cs->error_idx = i;
            return EINVAL;
        }
        if (op != ExtCtrls::get)
            if (const int e = validate_control(*info, x.value)) {
                cs->error_idx = op == ExtCtrls::set ? cs->count : i;
                return e;
            }
    }
    for (uint32_t i = 0; i < cs->count; ++i) {
        v4l2_ext_control& x = cs->controls[i];
        if (op == ExtCtrls::get)
            x.value = defaults ? control_info(x.id)->default_value : c.cam.controls.at(x.id);
        else if (op == ExtCtrls::set)
            c.cam.controls[x.id] = x.value;
    }
    return 0;
}

// EBUSY if another handle owns the queue; EINVAL if nobody allocated one.
int check_owner(const Call& c)
{
    if (c.cam.owner == c.fd) return 0;
    return c.cam.owner >= 0 ? EBUSY : EINVAL;
}

int reqbufs(Call& c, v4l2_requestbuffers* rb)
{
    Camera& cam = c.cam;
    if (rb->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || rb->memory != V4L2_MEMORY_MMAP) return EINVAL;
    if (cam.owner >= 0 && cam.owner != c.fd) return EBUSY;
    if (cam.streaming) return EBUSY;
    rb->capabilities = V4L2_BUF_CAP_SUPPORTS_MMAP;
    rb->flags = 0;
    if (cam.buffers) {
        if (cam.buffers->mapped()) return EBUSY;  // the spec allows refusing while buffers are mapped
        free_buffers(cam);
    }
    cam.waiting_for_buffers = true;
    if (rb->count == 0) return 0;  // freed; the queue has no owner now
    const uint32_t count = std::min(rb->count, cam.cfg.max_buffers);
    auto buffers = allocate_buffers(count, image_size(cam.pixelformat, cam.size));
    if (!buffers) return ENOMEM;
    cam.buffers = std::move(buffers);
    cam.info.assign(count, BufferInfo{});
    cam.owner = c.fd;
    rb->count = count;
    return 0;
}

void fill_buffer(const Camera& cam, uint32_t index, v4l2_buffer* b)
{
    const BufferInfo& info = cam.info[index];
    std::memset(b, 0, sizeof *b);
    b->index = index;
    b->type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b->memory = V4L2_MEMORY_MMAP;
    b->bytesused = info.bytesused;
    b->flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_EOF;
    if (info.state == BufState::queued) b->flags |= V4L2_BUF_FLAG_QUEUED;
    if (info.state == BufState::done) b->flags |= V4L2_BUF_FLAG_DONE;
    if (info.state == BufState::done && info.error) b->flags |= V4L2_BUF_FLAG_ERROR;
    if (cam.buffers->maps[index].load() > 0) b->flags |= V4L2_BUF_FLAG_MAPPED;
    b->field = V4L2_FIELD_NONE;
    b->timestamp.tv_sec = info.timestamp_ns / 1000000000;
    b->timestamp.tv_usec = (info.timestamp_ns % 1000000000) / 1000;
    b->sequence = info.sequence;
    b->m.offset = uint32_t(index * cam.buffers->stride);
    b->length = cam.buffers->length;
}

int querybuf(Call& c, v4l2_buffer* b)
{
    if (b->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || !c.cam.buffers || b->index >= c.cam.info.size()) return EINVAL;
    fill_buffer(c.cam, b->index, b);
    return 0;
}

int qbuf(Call& c, v4l2_buffer* b)
{
    Camera& cam = c.cam;
    if (b->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || b->memory != V4L2_MEMORY_MMAP) return EINVAL;
    if (const int e = check_owner(c)) return e;
    if (b->flags & V4L2_BUF_FLAG_REQUEST_FD) return EBADR;  // no request API
    if (b->index >= cam.info.size() || cam.info[b->index].state != BufState::dequeued) return EINVAL;
    cam.info[b->index].state = BufState::queued;
    cam.queued.push_back(b->index);
    cam.waiting_for_buffers = false;
    fill_buffer(cam, b->index, b);
    return 0;
}

bool nonblocking(int fd)
{
    const int fl = fcntl(fd, F_GETFL);  // O_NONBLOCK from open, or set later with fcntl
    return fl >= 0 && (fl & O_NONBLOCK);
}

int dqbuf(Call& c, v4l2_buffer* b)
{
    Camera& cam = c.cam;
    if (b->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || b->memory != V4L2_MEMORY_MMAP) return EINVAL;
    if (const int e = check_owner(c)) return e;
    const bool nonblock = nonblocking(c.fd);
    for (;;) {
        if (cam.removed || !cam.handles.count(c.fd)) return EBADF;
        if (cam.unplugged) return ENODEV;
        if (!cam.streaming) return EINVAL;
        if (cam.spurious > 0) {  // a wake-up without a frame
            cam.spurious = 0;
            sync_ready(cam);
            if (nonblock) return EAGAIN;
        }
        if (!cam.done.empty()) break;
        if (nonblock) return EAGAIN;
        cam.done_cv.wait(c.lock);
    }
    const uint32_t index = cam.done.front();
    cam.done.pop_front();
    BufferInfo& info = cam.info[index];
    if (info.eio) {  // the frame is lost; the driver takes the buffer back
        info = BufferInfo{};
        info.state = BufState::queued;
        cam.queued.push_back(index);
        sync_ready(cam);
        return EIO;
    }
    fill_buffer(cam, index, b);  // while still done: DONE (and ERROR) flags, as videobuf2
    info.state = BufState::dequeued;
    sync_ready(cam);
    return 0;
}

int streamon(Call& c, const int* type)
{
    Camera& cam = c.cam;
    if (*type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return EINVAL;
    if (const int e = check_owner(c)) return e;
    if (cam.streaming) return 0;
    std::thread old = std::move(cam.producer);  // one that ended on its own
    cam.streaming = true;
    cam.sequence = 0;
    cam.spurious = 0;
    cam.edges.clear();
    const uint64_t generation = ++cam.generation;
    cam.producer = std::thread(run_producer, c.camp, generation, now_ns());
    if (old.joinable()) {
        c.lock.unlock();
        old.join();
        c.lock.lock();
    }
    return 0;
}

int streamoff(Call& c, const int* type)
{
    if (*type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return EINVAL;
    if (c.cam.owner >= 0 && c.cam.owner != c.fd) return EBUSY;
    std::thread producer = stop_streaming(c.cam);
    c.lock.unlock();
    join(producer);
    c.lock.lock();
    return 0;
}

int enuminput(v4l2_input* in)
{
    if (in->index != 0) return EINVAL;
    std::memset(in, 0, sizeof *in);
    copy_string(in->name, "Camera 1");
    in->type = V4L2_INPUT_TYPE_CAMERA;
    return 0;
}

int dispatch(Call& c, unsigned long request, void* arg)
{
    switch (request) {
    case VIDIOC_QUERYCAP: return querycap(c, static_cast<v4l2_capability*>(arg));
    case VIDIOC_ENUM_FMT: return enum_fmt(c, static_cast<v4l2_fmtdesc*>(arg));
    case VIDIOC_ENUM_FRAMESIZES: return enum_framesizes(c, static_cast<v4l2_frmsizeenum*>(arg));
    case VIDIOC_ENUM_FRAMEINTERVALS: return enum_frameintervals(c, static_cast<v4l2_frmivalenum*>(arg));
    case VIDIOC_G_FMT: return g_fmt(c, static_cast<v4l2_format*>(arg));
    case VIDIOC_S_FMT: return try_fmt(c, static_cast<v4l2_format*>(arg), true);
    case VIDIOC_TRY_FMT: return try_fmt(c, static_cast<v4l2_format*>(arg), false);
    case VIDIOC_G_PARM: return g_parm(c, static_cast<v4l2_streamparm*>(arg));
    case VIDIOC_S_PARM: return s_parm(c, static_cast<v4l2_streamparm*>(arg));
    case VIDIOC_QUERYCTRL: return queryctrl(c, static_cast<v4l2_queryctrl*>(arg));
    case VIDIOC_QUERY_EXT_CTRL: return query_ext_ctrl(c, static_cast<v4l2_query_ext_ctrl*>(arg));
    case VIDIOC_QUERYMENU: return querymenu(c, static_cast<v4l2_querymenu*>(arg));
    case VIDIOC_G_CTRL: return g_ctrl(c, static_cast<v4l2_control*>(arg));
    case VIDIOC_S_CTRL: return s_ctrl(c, static_cast<v4l2_control*>(arg));
    case VIDIOC_G_EXT_CTRLS: return ext_ctrls(c, static_cast<v4l2_ext_controls*>(arg), ExtCtrls::get);
    case VIDIOC_TRY_EXT_CTRLS: return ext_ctrls(c, static_cast<v4l2_ext_controls*>(arg), ExtCtrls::try_);
    case VIDIOC_S_EXT_CTRLS: return ext_ctrls(c, static_cast<v4l2_ext_controls*>(arg), ExtCtrls::set);
    case VIDIOC_REQBUFS: return reqbufs(c, static_cast<v4l2_requestbuffers*>(arg));
    case VIDIOC_QUERYBUF: return querybuf(c, static_cast<v4l2_buffer*>(arg));
    case VIDIOC_QBUF: return qbuf(c, static_cast<v4l2_buffer*>(arg));
    case VIDIOC_DQBUF: return dqbuf(c, static_cast<v4l2_buffer*>(arg));
    case VIDIOC_STREAMON: return streamon(c, static_cast<const int*>(arg));
    case VIDIOC_STREAMOFF: return streamoff(c, static_cast<const int*>(arg));
    case VIDIOC_ENUMINPUT: return enuminput(static_cast<v4l2_input*>(arg));
    case VIDIOC_G_INPUT: *static_cast<int*>(arg) = 0; return 0;
    case VIDIOC_S_INPUT: return *static_cast<const int*>(arg) == 0 ? 0 : EINVAL;
    default: return ENOTTY;  // what the V4L2 core answers for an ioctl a driver lacks
    }
}

// Requests the VFS answers for any file before a driver sees them: passed to
// the eventfd, which has the same file flags.
bool generic_file_request(unsigned long request)
{
    return request == FIONBIO || request == FIOASYNC || request == FIOCLEX || request == FIONCLEX;
}

int fail(int e)
{
    errno = e;
    return -1;
}

// How poll sees a fake handle before waiting.
enum class PollState { not_fake, normal, error, unplugged };

PollState poll_state(int fd, short events)
{
    const std::shared_ptr<Camera> cam = camera_of_fd(fd);
    if (!cam) return PollState::not_fake;
    std::lock_guard<std::mutex> lock(cam->mutex);
    if (!cam->handles.count(fd)) return PollState::not_fake;
    if (cam->unplugged) return PollState::unplugged;
    if (!(events & (POLLIN | POLLRDNORM))) return PollState::normal;
    // Nothing to wait for: not streaming, or no buffer queued since STREAMON.
    if (!cam->streaming || cam->waiting_for_buffers) return PollState::error;
    return PollState::normal;
}

}  // namespace

// ---------------------------------------------------------------------------
// The fake as system calls

bool fake_v4l2_reentered() { return inside_depth > 0; }

bool fake_v4l2_owns_path(const char* path)
{
    if (!path) return false;
    Inside in;
    Table& t = table();
    std::lock_guard<std::mutex> lock(t.mutex);
    return camera_of_path(t, path) != nullptr;
}

bool fake_v4l2_owns_fd(int fd)
{
    Inside in;
    return camera_of_fd(fd) != nullptr;
}

bool fake_v4l2_has_mappings() { return mappings().count.load() > 0; }

namespace {

int open_camera(const char* path, int flags)
{
    Table& t = table();
    std::lock_guard<std::mutex> table_lock(t.mutex);
    const std::shared_ptr<Camera> cam = camera_of_path(t, path);
    if (!cam) return fail(ENOENT);
    std::lock_guard<std::mutex> lock(cam->mutex);
    if (cam->unplugged) return fail(ENOENT);  // the device node went with the device
    const int efd = eventfd(0, ((flags & O_NONBLOCK) ? EFD_NONBLOCK : 0) | ((flags & O_CLOEXEC) ? EFD_CLOEXEC : 0));
    if (efd < 0) return -1;
    cam->handles[efd] = false;
    sync_ready(*cam);
    t.handles[efd] = cam;
    ++t.open_handles;
    return efd;
}

}  // namespace

int fake_v4l2_open(const char* path, int flags)
{
    Inside in;
    if (!path) return fail(EFAULT);
    try {
        return open_camera(path, flags);
    } catch (const std::exception&) {
        return fail(ENOMEM);
    }
}

int fake_v4l2_close(int fd)
{
    Inside in;
    Table& t = table();
    std::shared_ptr<Camera> cam;
    std::thread producer;
    {
        std::lock_guard<std::mutex> table_lock(t.mutex);
        const auto it = t.handles.find(fd);
        if (it == t.handles.end()) return fail(EBADF);
        cam = it->second;
        t.handles.erase(it);
        --t.open_handles;
        std::lock_guard<std::mutex> lock(cam->mutex);
        cam->handles.erase(fd);
        if (cam->owner == fd) {  // the queue goes with its owner: stream off, buffers freed
            producer = stop_streaming(*cam);
            free_buffers(*cam);
        }
        cam->done_cv.notify_all();
    }
    join(producer);
    return ::close(fd);
}

int fake_v4l2_ioctl(int fd, unsigned long request, void* arg)
{
    Inside in;
    const std::shared_ptr<Camera> camp = camera_of_fd(fd);
    if (!camp) return fail(EBADF);
    if (generic_file_request(request)) return ::ioctl(fd, request, arg);
    if (!arg) return fail(EFAULT);
    std::unique_lock<std::mutex> lock(camp->mutex);
    if (!camp->handles.count(fd)) return fail(EBADF);
    if (camp->unplugged) return fail(ENODEV);
    Call c{camp, *camp, fd, lock};
    int e;
    try {
        e = dispatch(c, request, arg);
    } catch (const std::exception&) {  // allocation or thread creation failed
        e = ENOMEM;
    }
    return e ? fail(e) : 0;
}

void* fake_v4l2_mmap(void* addr, size_t length, int prot, int flags, int fd, off_t offset)
{
    Inside in;
    const std::shared_ptr<Camera> cam = camera_of_fd(fd);
    if (!cam) return ::mmap(addr, length, prot, flags, fd, offset);
    std::lock_guard<std::mutex> lock(cam->mutex);
    const auto failed = [](int e) {
        errno = e;
        return MAP_FAILED;
    };
    if (!cam->handles.count(fd)) return failed(EBADF);
    if (cam->unplugged) return failed(ENODEV);
    const std::shared_ptr<BufferSet>& b = cam->buffers;
    // As videobuf2: a shared, readable mapping of exactly one buffer's offset.
    if (!b || !(flags & MAP_SHARED) || !(prot & PROT_READ) || length == 0 || length > b->stride || offset < 0 ||
        size_t(offset) % b->stride != 0 || size_t(offset) / b->stride >= b->count)
        return failed(EINVAL);
    const uint32_t index = uint32_t(size_t(offset) / b->stride);
    void* p = ::mmap(addr, length, prot, flags, b->memfd, offset);
    if (p == MAP_FAILED) return p;
    Mappings& m = mappings();
    std::lock_guard<std::mutex> map_lock(m.mutex);
    try {
        m.by_address[reinterpret_cast<uintptr_t>(p)] = Mapping{b, index};
    } catch (const std::exception&) {
        ::munmap(p, length);
        return failed(ENOMEM);
    }
    ++b->maps[index];
    ++m.count;
    return p;
}

int fake_v4l2_munmap(void* addr, size_t length)
{
    Inside in;
    std::vector<Mapping> gone;  // released after unmapping: may free a buffer set
    if (fake_v4l2_has_mappings()) {
        Mappings& m = mappings();
        std::lock_guard<std::mutex> lock(m.mutex);
        const uintptr_t start = reinterpret_cast<uintptr_t>(addr);
        auto it = m.by_address.lower_bound(start);
        while (it != m.by_address.end() && it->first < start + length) {
            --it->second.buffers->maps[it->second.index];
            gone.push_back(std::move(it->second));
            it = m.by_address.erase(it);
            --m.count;
        }
    }
    return ::munmap(addr, length);
}

namespace {

int poll_fakes(struct pollfd* fds, nfds_t nfds, int timeout_ms)
{
    std::vector<PollState> state(nfds);
    std::vector<pollfd> polled(fds, fds + nfds);
    bool any_fake = false, error_now = false;
    for (nfds_t i = 0; i < nfds; ++i) {
        state[i] = poll_state(fds[i].fd, fds[i].events);
        if (state[i] == PollState::not_fake) continue;
        any_fake = true;
        error_now = error_now || state[i] != PollState::normal;
        // The eventfd says POLLIN for a filled buffer; its POLLOUT means nothing here.
        polled[i].events = (fds[i].events & (POLLIN | POLLRDNORM)) ? POLLIN : 0;
    }
    if (!any_fake) return ::poll(fds, nfds, timeout_ms);
    const int r = ::poll(polled.data(), nfds, error_now ? 0 : timeout_ms);
    if (r < 0) return r;
    int ready = 0;
    for (nfds_t i = 0; i < nfds; ++i) {
        short revents = polled[i].revents;
        if (state[i] != PollState::not_fake) {
            // Look again: the camera may have gone while poll waited.
            const PollState now = poll_state(fds[i].fd, fds[i].events);
            const short wanted_in = fds[i].events & (POLLIN | POLLRDNORM);
            revents &= POLLIN | POLLNVAL;
            if (revents & POLLIN) revents = short((revents & ~POLLIN) | wanted_in);
            if (now == PollState::unplugged) revents |= POLLERR | POLLHUP;
            if (now == PollState::error) revents = POLLERR;
        }
        fds[i].revents = revents;
        if (revents) ++ready;
    }
    return ready;
}

}  // namespace

int fake_v4l2_poll(struct pollfd* fds, nfds_t nfds, int timeout_ms)
{
    Inside in;
    if (table().open_handles.load() == 0) return ::poll(fds, nfds, timeout_ms);
    try {
        return poll_fakes(fds, nfds, timeout_ms);
    } catch (const std::exception&) {
        return fail(ENOMEM);
    }
}

// ---------------------------------------------------------------------------
// fake_rig.hpp

void line_edge(const std::string& chip, unsigned line, bool rising, int64_t ts_ns)
{
    if (!rising) return;
    Inside in;
    std::vector<std::shared_ptr<Camera>> fired;
    {
        Table& t = table();
        std::lock_guard<std::mutex> lock(t.mutex);
        if (!t.built) return;  // nothing was opened: nothing streams
        for (const auto& cam : t.cameras)
            if (cam->cfg.triggered && cam->cfg.trigger_line == line && cam->cfg.trigger_chip == chip_name(chip))
                fired.push_back(cam);
    }
    for (const auto& cam : fired) {
        std::lock_guard<std::mutex> lock(cam->mutex);
        if (!cam->streaming || cam->unplugged) continue;  // a sensor that is not running ignores triggers
        cam->edges.push_back(ts_ns);
        cam->producer_cv.notify_all();
    }
}

bool camera_control(const std::string& path, uint32_t id, int32_t& value)
{
    Inside in;
    Table& t = table();
    std::lock_guard<std::mutex> table_lock(t.mutex);
    const std::shared_ptr<Camera> cam = camera_of_path(t, path);
    if (!cam) return false;
    std::lock_guard<std::mutex> lock(cam->mutex);
    const auto it = cam->controls.find(id);
    if (it == cam->controls.end()) return false;
    value = it->second;
    return true;
}

const axcam::capture::V4l2Io& v4l2_io()
{
    static const axcam::capture::V4l2Io io{fake_v4l2_open, fake_v4l2_close, fake_v4l2_ioctl,
                                           fake_v4l2_mmap, fake_v4l2_munmap, fake_v4l2_poll};
    return io;
}

namespace detail {

void v4l2_reset()
{
    Inside in;
    Table& t = table();
    std::lock_guard<std::mutex> table_lock(t.mutex);
    std::vector<int> fds;
    for (const auto& cam : t.cameras) {
        std::thread producer;
        {
            std::lock_guard<std::mutex> lock(cam->mutex);
            cam->removed = true;
            producer = stop_streaming(*cam);
            free_buffers(*cam);
            for (const auto& h : cam->handles) fds.push_back(h.first);
            cam->handles.clear();
        }
        join(producer);  // producers never take the table lock
    }
    for (int fd : fds) ::close(fd);
    t.handles.clear();
    t.open_handles = 0;
    t.cameras.clear();
    t.built = false;  // the next use reads the configuration again
    // Mappings the program still holds stay valid; munmap of them is plain.
    Mappings& m = mappings();
    std::map<uintptr_t, Mapping> forgotten;
    {
        std::lock_guard<std::mutex> lock(m.mutex);
        forgotten.swap(m.by_address);
        m.count = 0;
    }
}

}  // namespace detail
}  // namespace fake_rig
