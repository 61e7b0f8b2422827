// rig.cpp — opening, configuring and reading the cameras of a session.
#include "capture/rig.hpp"

#include <algorithm>
#include <cerrno>
#include <ctime>

#include <linux/videodev2.h>

#include "capture/frame_convert.hpp"

namespace axcam::capture {

int64_t monotonic_now_ns()
{
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return int64_t(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

namespace {

// The format to ask for: the one given, else the first the camera offers in
// axcam's order of preference.
uint32_t choose_format(const DeviceInfo& d, uint32_t wanted)
{
    auto offers = [&](uint32_t f) {
        return std::any_of(d.formats.begin(), d.formats.end(), [&](const FormatInfo& fi) { return fi.fourcc == f; });
    };
    if (wanted) {
        if (!offers(wanted))
            throw CameraError(d.path + " (" + d.card + ") does not offer " + fourcc_name(wanted) +
                                  " (axcam capture --list shows what it does)",
                              EINVAL);
        return wanted;
    }
    for (uint32_t f : kPreferredFormats)
        if (offers(f)) return f;
    throw CameraError(d.path + " (" + d.card + ") offers none of GREY, YUYV, NV12, MJPG", EINVAL);
}

void largest_size(const DeviceInfo& d, uint32_t fourcc, uint32_t& w, uint32_t& h)
{
    for (const FormatInfo& fi : d.formats) {
        if (fi.fourcc != fourcc) continue;
        for (const FrameSize& s : fi.sizes)
            if (uint64_t(s.width) * s.height > uint64_t(w) * h) {
                w = s.width;
                h = s.height;
            }
    }
}

}  // namespace

Rig::Rig(const std::vector<std::string>& devices, const CameraSettings& settings, const V4l2Io& io, Log log)
    : io_(&io), log_(std::move(log))
{
    if (devices.empty()) throw CameraError("capture: no camera given (--device PATH; axcam capture --list)", EINVAL);
    for (size_t k = 0; k < devices.size(); ++k) {
        cameras_.push_back(std::make_unique<V4l2Camera>(devices[k], io));
        fps_.push_back(0);
        configure(*cameras_.back(), settings, k);
    }
}

void Rig::configure(V4l2Camera& cam, const CameraSettings& s, size_t k)
{
    const DeviceInfo d = cam.info();
    const uint32_t fourcc = choose_format(d, s.fourcc);
    uint32_t w = s.width, h = s.height;
    if (!w || !h) largest_size(d, fourcc, w, h);
    const Format f = cam.set_format(fourcc, w, h);
    if (!format_supported(f.fourcc))
        throw CameraError(cam.path() + ": the driver chose " + fourcc_name(f.fourcc) + ", which axcam cannot convert",
                          EINVAL);
    std::string msg = "camera " + std::to_string(k) + ": " + cam.path() + " (" + d.card + ") " + fourcc_name(f.fourcc) +
                      " " + std::to_string(f.width) + "x" + std::to_string(f.height);
    if (f.fourcc != fourcc || (s.width && (f.width != w || f.height != h)))
        msg += " (asked for " + fourcc_name(fourcc) + " " + std::to_string(w) + "x" + std::to_string(h) +
               "; the driver chose this)";
    if (k > 0) {
        const Format f0 = cameras_[0]->format();
        if (f0.width != f.width || f0.height != f.height)
            log_("note: camera " + std::to_string(k) + " runs at another size than camera 0");
    }
    fps_[k] = cam.set_frame_rate(s.fps);
    if (fps_[k] > 0) {
        char rate[32];
        std::snprintf(rate, sizeof rate, " at %.3g fps", fps_[k]);
        msg += rate;
    }
    log_(msg);
    // A calibration holds for one focus setting: focus must not move during
    // the session, so autofocus goes off (where the camera has it).
    std::string note;
    auto set = [&](uint32_t id, int32_t v, const char* what) {
        if (cam.set_control(id, v, note)) {
            if (!note.empty()) log_("camera " + std::to_string(k) + ": " + what + ": " + note);
        } else {
            log_("camera " + std::to_string(k) + ": " + what + " left as it is: " + note);
        }
    };
    if (!s.keep_autofocus) set(V4L2_CID_FOCUS_AUTO, 0, "autofocus off");
    if (s.focus >= 0) set(V4L2_CID_FOCUS_ABSOLUTE, s.focus, "focus");
    if (s.exposure_100us >= 0) {
        set(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL, "manual exposure");
        set(V4L2_CID_EXPOSURE_ABSOLUTE, s.exposure_100us, "exposure");
    }
    if (s.gain >= 0) set(V4L2_CID_GAIN, s.gain, "gain");
}

SessionCamera Rig::description(size_t k) const
{
    const V4l2Camera& cam = *cameras_[k];
    const DeviceInfo d = cam.info();
    const Format f = cam.format();
    return {cam.path(), d.card, d.bus_info, fourcc_name(f.fourcc), f.width, f.height, fps_[k]};
}

void Rig::start()
{
    for (size_t k = 0; k < cameras_.size(); ++k) {
        cameras_[k]->start(4);
        const unsigned got = cameras_[k]->buffer_count();
        if (got < 2) log_("note: camera " + std::to_string(k) + " granted only " + std::to_string(got) + " buffer(s)");
    }
}

void Rig::stop()
{
    for (auto& c : cameras_) c->stop();
}

void Rig::flush()
{
    for (auto& c : cameras_) {
        Frame f;
        for (int i = 0; i < 64; ++i) {
            const Wait w = c->next(0, f);
            if (w == Wait::timeout) break;
            if (w == Wait::frame) c->release(f);
        }
    }
}

FrameSet Rig::collect(int64_t edge_ns, int64_t slack_ns, int64_t deadline_ns, const std::function<bool()>& keep_going)
{
    FrameSet set;
    set.edge_ns = edge_ns;
    std::vector<bool> done(cameras_.size(), false);
    std::vector<std::string> why(cameras_.size());
    size_t remaining = cameras_.size();
    while (remaining > 0 && keep_going()) {
        const int64_t now = monotonic_now_ns();
        if (now >= deadline_ns) break;
        std::vector<pollfd> fds;
        std::vector<size_t> which;
        for (size_t k = 0; k < cameras_.size(); ++k)
            if (!done[k]) {
                fds.push_back({cameras_[k]->fd(), POLLIN, 0});
                which.push_back(k);
            }
        // Short waits so that Ctrl-C is seen promptly.
        const int wait_ms = int(std::min<int64_t>((deadline_ns - now) / 1000000 + 1, 100));
        if (io_->poll(fds.data(), nfds_t(fds.size()), wait_ms) <= 0) continue;
        for (size_t i = 0; i < fds.size(); ++i) {
            if (!fds[i].revents) continue;
            const size_t k = which[i];
            V4l2Camera& cam = *cameras_[k];
            Frame fr;
            if (cam.next(0, fr) != Wait::frame) continue;
            if (fr.dropped_before)
                log_("camera " + std::to_string(k) + ": " + std::to_string(fr.dropped_before) +
                     " frame(s) dropped before sequence " + std::to_string(fr.sequence));
            if (fr.corrupt) {
                why[k] = "the driver flagged the frame as corrupt";
                cam.release(fr);
                continue;
            }
            if (fr.timestamp_ns < edge_ns - slack_ns) {  // an earlier edge's frame
                cam.release(fr);
                continue;
            }
            RigFrame out;
            out.camera = int(k);
            out.sequence = fr.sequence;
            out.timestamp_ns = fr.timestamp_ns;
            std::string reason;
            const bool ok = frame_to_grey(cam.format(), fr.data, fr.bytesused, out.grey, reason);
            cam.release(fr);
            if (!ok) {
                why[k] = reason;
                continue;
            }
            set.frames.push_back(std::move(out));
            done[k] = true;
            --remaining;
        }
    }
    for (size_t k = 0; k < cameras_.size(); ++k)
        if (!done[k])
            set.missing.push_back("camera " + std::to_string(k) + ": " +
                                  (why[k].empty() ? "no frame for this trigger (dropped or not triggered)" : why[k]));
    std::sort(set.frames.begin(), set.frames.end(), [](const RigFrame& a, const RigFrame& b) { return a.camera < b.camera; });
    int64_t lo = INT64_MAX, hi = INT64_MIN;
    for (const RigFrame& f : set.frames) {
        lo = std::min(lo, f.timestamp_ns);
        hi = std::max(hi, f.timestamp_ns);
    }
    set.spread_ms = set.frames.size() > 1 ? double(hi - lo) / 1e6 : 0;
    return set;
}

}  // namespace axcam::capture
