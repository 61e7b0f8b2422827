// cmd_capture.cpp — axcam capture: list V4L2 cameras, or run a live
// calibration capture session (host/src/capture/).
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>
#include <stdexcept>

#include <linux/videodev2.h>

#include "capture/capture_session.hpp"
#include "capture/frame_convert.hpp"
#include "capture/v4l2_camera.hpp"
#include "calib/live_advice.hpp"

#include "cli/cli.hpp"

namespace axcam::cli {

const char* const capture_help =
    "usage: axcam capture --list [--device PATHS]\n"
    "       axcam capture --device PATHS --board SPEC -o DIR [options]\n"
    "  Captures chart frames from one or several V4L2 cameras for a calibration:\n"
    "  each frame is searched for the chart, and only sharp frames with the chart in a\n"
    "  new place are kept. Coverage bars (image-circle periphery, centre, tilt,\n"
    "  distance) show progress per camera and say when there is enough data. Frames\n"
    "  are saved as DIR/camK/NNNNNN.png with DIR/manifest.json and\n"
    "  DIR/camK/observations.json (what axcam calibrate reads); Ctrl-C, a lost camera\n"
    "  or a full disk lose no frame already reported saved. docs/capture.md.\n"
    "  --list             the cameras (/dev/video*) with formats, sizes, rates, controls\n"
    "  --device PATHS     camera device(s), comma-separated: /dev/video0,/dev/video2\n"
    "  --board SPEC       the chart, as for axcam detect (e.g. charuco:14x10:0.04 or Kalibr's\n"
    "                     AprilGrid aprilgrid:6x6:0.088:0.3)\n"
    "  -o DIR             the session folder     --resume  continue the session in DIR\n"
    "  --format F         GREY, YUYV, NV12 or MJPG (default: the first of these offered)\n"
    "  --size WxH         frame size (default: the largest); the driver may adjust it\n"
    "  --fps F            frame rate (default: the camera's)\n"
    "  --exposure US      manual exposure, microseconds   --gain G   sensor gain\n"
    "  --focus F          focus position; autofocus is turned off unless --keep-autofocus\n"
    "  --trigger CHIP:LINE   pulse this GPIO output to expose every camera at once\n"
    "  --trigger-rate HZ  pulses per second (2)    --trigger-width US  pulse width (1000)\n"
    "  --strobe CHIP:LINE    wait for this input's rising edges (an external trigger)\n"
    "  --button CHIP:LINE    capture one set per press of a button on this input\n"
    "  --max-sets N       stop after N saved sets   --stop-when-enough  stop when coverage is full\n"
    "  --max-attempts N   stop after looking at N frame sets\n"
    "  --max-blur PX      reject frames whose chart edges are wider (default 4)\n"
    "  --min-move PX      a kept view must differ from every saved one by this mean\n"
    "                     corner movement (20)\n"
    "  --sync-ms MS       frames of one trigger must be stamped within this (5)\n"
    "  --timeout-ms MS    a camera with no frame for this long misses the set (2000)\n"
    "  --image-circle R   image-circle radius for the coverage bars, px (min(W, H) / 2)\n"
    "  --no-detect        keep every frame set (no chart search)\n"
    "  --no-advice        no capture advice: from 6 saved views on, each camera is re-calibrated\n"
    "                     now and then in the background and the regions, distances and tilts\n"
    "                     that would most reduce its projection uncertainty are shown under its\n"
    "                     bars (and \"add close views\" when near range is much less certain)\n"
    "  --calibrate MODEL  when done, calibrate each camera: DIR/camK.axc (ocam, central, noncentral)\n"
    "  --calibrate rig[:MODEL]  when done, calibrate the cameras together as one rig (model\n"
    "                     noncentral unless given): DIR/rig/cam<k>.axc with each camera's\n"
    "                     pose, DIR/rig/rig.json, DIR/rig/rig_report.json (docs/rig.md)\n"
    "  --force            with --calibrate: write a calibration that fails the result gate\n"
    "                     (as axcam calibrate --force)\n"
    "Exit status: 0 done, 1 stopped by an error (frames saved before are kept), 130 Ctrl-C.\n";

namespace {

std::vector<std::string> split_commas(const std::string& s)
{
    std::vector<std::string> out;
    std::stringstream in(s);
    for (std::string item; std::getline(in, item, ',');)
        if (!item.empty()) out.push_back(item);
    return out;
}

void list_cameras(const std::vector<std::string>& paths)
{
    const std::vector<std::string> found = paths.empty() ? capture::discover_cameras() : paths;
    if (found.empty()) {
        std::printf("no V4L2 capture device found (/dev/video0 ... /dev/video63)\n");
        return;
    }
    for (const std::string& p : found) {
        try {
            capture::V4l2Camera cam(p);
            const capture::DeviceInfo d = cam.info();
            const capture::Format f = cam.format();
            std::printf("%s: %s (driver %s, %s)\n", p.c_str(), d.card.c_str(), d.driver.c_str(), d.bus_info.c_str());
            std::printf("  current: %s %ux%u\n", capture::fourcc_name(f.fourcc).c_str(), f.width, f.height);
            for (const capture::FormatInfo& fi : d.formats) {
                std::printf("  %-4s %s%s%s\n", capture::fourcc_name(fi.fourcc).c_str(), fi.description.c_str(),
                            fi.compressed ? " (compressed)" : "",
                            capture::format_supported(fi.fourcc) ? "" : "  [axcam cannot convert it]");
                for (const capture::FrameSize& s : fi.sizes) {
                    std::printf("       %ux%u", s.width, s.height);
                    for (double r : s.fps) std::printf(" %.3g", r);
                    std::printf(s.fps.empty() ? "\n" : " fps\n");
                }
            }
            for (const capture::ControlInfo& c : d.controls)
                std::printf("  control %-28s %d (range %d..%d, default %d)\n", c.name.c_str(), c.value, c.minimum,
                            c.maximum, c.default_value);
        } catch (const capture::CameraError& e) {
            std::printf("%s\n", e.what());
        }
    }
}

}  // namespace

// Each camera alone: DIR/camK.axc and DIR/camK.report.json.
static int calibrate_captured_cameras(const Args& a, const capture::CaptureOptions& o, ModelKind model)
{
    int status = 0;
    for (size_t k = 0; k < o.devices.size(); ++k) {
        Args c;
        c.positional.push_back(o.dir + "/cam" + std::to_string(k) + "/observations.json");
        c.options["model"] = to_string(model);
        c.options["output"] = o.dir + "/cam" + std::to_string(k) + ".axc";
        c.options["report"] = o.dir + "/cam" + std::to_string(k) + ".report.json";
        if (a.has("force")) c.options["force"] = "";
        std::printf("== calibrating camera %zu\n", k);
        try {
            if (cmd_calibrate(c) != 0) status = 1;
        } catch (const std::exception& e) {
            std::fprintf(stderr, "axcam capture: camera %zu: %s\n", k, e.what());
            status = 1;
        }
    }
    return status;
}

// The cameras together: axcam calibrate --rig DIR -o DIR/rig.
static int calibrate_captured_rig(const Args& a, const std::string& dir, ModelKind model)
{
    Args c;
    c.positional.push_back(dir);
    c.options["rig"] = "";
    c.options["model"] = to_string(model);
    c.options["output"] = dir + "/rig";
    if (a.has("force")) c.options["force"] = "";
    std::printf("== calibrating the rig\n");
    try {
        return cmd_calibrate_rig(c);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "axcam capture: the rig: %s\n", e.what());
        return 1;
    }
}

int cmd_capture(const Args& a)
{
    if (a.has("list")) {
        list_cameras(split_commas(a.get("device")));
        return 0;
    }
    capture::CaptureOptions o;
    o.devices = split_commas(a.get("device"));
    if (o.devices.empty()) throw std::invalid_argument("capture: --device PATH is required (axcam capture --list)");
    o.board = a.get("board");
    o.dir = a.get("output");
    o.resume = a.has("resume");
    if (a.has("format")) o.camera.fourcc = capture::fourcc_from_name(a.get("format"));
    if (a.has("size")) size_option(a, "size", AXC_MAX_IMAGE_SIZE, &o.camera.width, &o.camera.height);
    o.camera.fps = a.number("fps", 0);
    if (o.camera.fps < 0) throw std::invalid_argument("--fps must be positive");
    if (a.has("exposure")) o.camera.exposure_100us = std::max(1, integer(a, "exposure", 0, 1, 100000000) / 100);
    if (a.has("gain")) o.camera.gain = integer(a, "gain", 0, 0, 1 << 30);
    if (a.has("focus")) o.camera.focus = integer(a, "focus", 0, 0, 1 << 30);
    o.camera.keep_autofocus = a.has("keep-autofocus");
    o.trigger = a.get("trigger");
    o.strobe = a.get("strobe");
    o.button = a.get("button");
    o.trigger_rate_hz = a.number("trigger-rate", o.trigger_rate_hz);
    o.trigger_width_us = integer(a, "trigger-width", o.trigger_width_us, 1, 1000000);
    o.max_sets = integer(a, "max-sets", 0, 0, 1000000);
    o.max_attempts = integer(a, "max-attempts", 0, 0, 100000000);
    o.stop_when_enough = a.has("stop-when-enough");
    o.max_edge_width_px = a.number("max-blur", 0);
    o.min_move_px = a.number("min-move", o.min_move_px);
    o.sync_tolerance_ms = a.number("sync-ms", -1);
    o.frame_timeout_ms = integer(a, "timeout-ms", o.frame_timeout_ms, 1, 3600000);
    o.circle_radius_px = a.number("image-circle", 0);
    o.detect = !a.has("no-detect");
    // --calibrate MODEL (each camera alone) or rig[:MODEL] (together); checked before capturing
    const std::string calibrate = a.get("calibrate");
    const bool rig = calibrate == "rig" || calibrate.rfind("rig:", 0) == 0;
    Args model_option;
    if (a.has("calibrate")) model_option.options["calibrate"] = rig ? (calibrate.size() > 4 ? calibrate.substr(4) : "noncentral") : calibrate;
    ModelKind model = ModelKind::noncentral;
    try {
        model = kind_option(model_option, "calibrate", model);
    } catch (const std::invalid_argument&) {
        throw std::invalid_argument("--calibrate expects a model (ocam, central, noncentral) or rig[:MODEL], not '" +
                                    calibrate + "'");
    }
    if (rig && o.devices.size() < 2)
        throw std::invalid_argument("capture: --calibrate rig needs two or more cameras (--device A,B,...)");

    capture::install_interrupt_handler();
    capture::CaptureResult r;
    {
        // the advice's worker thread ends (after a calibration in hand) before the final calibration
        std::unique_ptr<BackgroundAdvice> advice;
        if (o.detect && !a.has("no-advice")) advice = std::make_unique<BackgroundAdvice>();
        o.advice = advice.get();
        r = capture::run_capture(o, capture::system_io(), stderr);
        o.advice = nullptr;
    }
    if (r.exit_code != 0 || !a.has("calibrate")) return r.exit_code;
    return rig ? calibrate_captured_rig(a, o.dir, model) : calibrate_captured_cameras(a, o, model);
}

const Command capture_command = {
    "capture", capture_help, cmd_capture, {"list", "resume", "keep-autofocus", "stop-when-enough", "no-detect", "no-advice", "force"},
    {"board", "button", "calibrate", "device", "exposure", "focus", "format", "fps", "gain", "image-circle",
     "max-attempts", "max-blur", "max-sets", "min-move", "output", "size", "strobe", "sync-ms", "timeout-ms", "trigger",
     "trigger-rate", "trigger-width"}};

}  // namespace axcam::cli
