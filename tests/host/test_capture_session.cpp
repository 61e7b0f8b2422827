// test_capture_session.cpp — axcam capture on an emulated two-camera rig
// serving rendered chart views: frames of one trigger paired across cameras,
// a dropped frame, external strobe and button edges, GPIO errors, blurred
// frames rejected, an unplug mid-stream that loses no saved frame and a
// resumed session, a full disk, and — as a user runs it, the program under
// the preloaded emulation — capture, an unplug, resume and calibration of
// both cameras, and Ctrl-C.
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "vision/board.hpp"
#include "axcam.h"
#include "capture/capture_session.hpp"
#include "capture/session_store.hpp"
#include "emul/fake_rig.hpp"
#include "io/json_io.hpp"
#include "sim/render_chart.hpp"
#include "sim/synth.hpp"

// CMocka last: its macros (fail, ...) clash with the C++ library.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}

extern char** environ;

namespace fs = std::filesystem;
using nlohmann::json;
using namespace axcam;
using namespace axcam::capture;

namespace {

const fs::path root = fs::temp_directory_path() / ("axcam-capture-session-" + std::to_string(getpid()));
const char* const kBoard = "charuco:14x10:0.04";
SynthResult session;  // the rendered views' truth

// Camera 0 sees the rendered session; camera 1 the same views rolled by 180
// degrees (a second, differently mounted camera: still a true perspective of
// the chart, so detection and calibration work on it alike).
int setup(void**)
{
    fs::create_directories(root);
    SynthOptions so;
    so.views = 16;
    so.seed = 5;
    so.heldout_views = 0;
    so.test_points_per_depth = 1;
    session = synthesize(so);
    std::vector<std::string> images;
    render_session(session, parse_board(kBoard), ChartRenderOptions{}, (root / "cam0").string(), &images);
    fs::create_directories(root / "cam1" / "images");
    fs::create_directories(root / "blurred");
    for (const std::string& p : images) {
        const cv::Mat m = cv::imread(p, cv::IMREAD_GRAYSCALE);
        cv::Mat r, b;
        cv::rotate(m, r, cv::ROTATE_180);
        cv::imwrite((root / "cam1" / "images" / fs::path(p).filename()).string(), r);
        cv::GaussianBlur(m, b, cv::Size(0, 0), 3.0);
        cv::imwrite((root / "blurred" / fs::path(p).filename()).string(), b);
    }
    return 0;
}

int teardown(void**)
{
    fake_rig::load_json(json::object());
    fs::remove_all(root);
    return 0;
}

json camera(int k, json extra = json::object())
{
    json c = {{"path", "/dev/video" + std::to_string(k)},
              {"card", "Emulated camera " + std::to_string(k)},
              {"frames", (root / ("cam" + std::to_string(k)) / "images").string()},
              {"formats", k == 0 ? json{"YUYV", "MJPG"} : json{"NV12"}},
              {"fps", {30}}};
    for (auto& [key, v] : extra.items()) c[key] = v;
    return c;
}

json rig(std::vector<json> cameras, json generators = json::array())
{
    return {{"cameras", cameras},
            {"gpio",
             {{"chips", {{{"name", "gpiochip0"}, {"label", "rig-gpio"}, {"lines", 32}, {"busy", {{"7", "other-program"}}}}}},
              {"generators", generators}}}};
}

CaptureOptions options(const std::string& name, int cameras)
{
    CaptureOptions o;
    for (int k = 0; k < cameras; ++k) o.devices.push_back("/dev/video" + std::to_string(k));
    o.board = kBoard;
    o.dir = (root / name).string();
    o.frame_timeout_ms = 1500;  // generous: the sanitizer builds decode the first frames slowly
    return o;
}

struct Log {
    std::FILE* f = std::tmpfile();
    ~Log() { std::fclose(f); }
    std::string text() const
    {
        std::string s;
        std::rewind(f);
        char buf[4096];
        size_t n;
        while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) s.append(buf, n);
        return s;
    }
};

json manifest(const std::string& dir) { return json::parse(read_text_file(dir + "/manifest.json")); }

// Every frame the manifest lists is on disk, whole, at the camera's size.
void assert_frames_intact(const std::string& dir)
{
    const json m = manifest(dir);
    for (const auto& f : m["frames"]) {
        const cv::Mat img = cv::imread(dir + "/" + f["file"].get<std::string>(), cv::IMREAD_GRAYSCALE);
        assert_false(img.empty());
        const auto& cam = m["cameras"][f["camera"].get<size_t>()];
        assert_int_equal(img.cols, cam["width"].get<int>());
        assert_int_equal(img.rows, cam["height"].get<int>());
        assert_true(f["corners"].size() >= 15);
    }
}

void test_trigger_pairs_frames_and_reports_drops(void**)
{
    // Camera 0 loses frame 4 to an EIO, camera 1 drops frame 2 and wakes
    // the poll without a frame every third time.
    fake_rig::load_json(
        rig({camera(0, {{"trigger", "gpiochip0:3"}, {"timestamp_jitter_us", 300}, {"faults", {{"eio", {4}}}}}),
             camera(1, {{"trigger", "gpiochip0:3"}, {"faults", {{"drop", {2}}, {"eagain_every", 3}}}})}));
    CaptureOptions o = options("trigger", 2);
    o.trigger = "gpiochip0:3";
    o.trigger_rate_hz = 10;
    o.max_sets = 6;
    Log log;
    const CaptureResult r = run_capture(o, fake_rig::v4l2_io(), log.f);
    const std::string text = log.text();
    assert_int_equal(r.exit_code, 0);
    assert_int_equal(r.sets_saved, 6);
    assert_true(fake_rig::output_pulses("gpiochip0", 3) >= 6);
    assert_non_null(std::strstr(text.c_str(), "camera 1: no frame for this trigger"));
    assert_non_null(std::strstr(text.c_str(), "dropped before sequence"));
    // the sets both cameras saw (4 of 6), for the rig's calibration
    assert_non_null(std::strstr(text.c_str(), "sets seen by both neighbours: 0-1 4"));
    assert_non_null(std::strstr(text.c_str(), "calibrate the cameras together: axcam calibrate --rig"));
    // Frames of one set: the same trigger edge, exposures within the tolerance.
    const json m = manifest(o.dir);
    std::map<int, std::vector<json>> sets;
    for (const auto& f : m["frames"]) sets[f["set"].get<int>()].push_back(f);
    assert_int_equal(sets.size(), 6);
    int pairs = 0, singles = 0;
    for (const auto& [set, frames] : sets) {
        for (const auto& f : frames) {
            const double after_ms = double(f["timestamp_ns"].get<int64_t>() - f["trigger_ns"].get<int64_t>()) / 1e6;
            assert_true(after_ms >= -1 && after_ms < 5);
        }
        if (frames.size() == 2) {
            ++pairs;
            assert_true(frames[0]["trigger_ns"] == frames[1]["trigger_ns"]);
        } else {
            ++singles;
        }
    }
    assert_int_equal(singles, 2);  // the triggers one camera lost: the other's frame alone
    assert_int_equal(pairs, 4);
    assert_frames_intact(o.dir);
    // Each camera's observations are ready for axcam calibrate.
    const Observations obs = read_observations(o.dir + "/cam1/observations.json");
    assert_int_equal(obs.views.size(), 5);
    assert_int_equal(read_observations(o.dir + "/cam0/observations.json").views.size(), 5);
    assert_int_equal(obs.image_width, 2448);
}

void test_unplug_loses_no_saved_frame_and_resume_continues(void**)
{
    fake_rig::load_json(rig({camera(0, {{"trigger", "gpiochip0:3"}}),
                             camera(1, {{"trigger", "gpiochip0:3"}, {"faults", {{"enodev_after", 4}}}})}));
    CaptureOptions o = options("unplug", 2);
    o.trigger = "gpiochip0:3";
    o.trigger_rate_hz = 10;
    o.max_sets = 10;
    Log log;
    CaptureResult r = run_capture(o, fake_rig::v4l2_io(), log.f);
    assert_int_equal(r.exit_code, 1);
    assert_non_null(std::strstr(r.stopped_by.c_str(), "/dev/video1"));
    assert_non_null(std::strstr(r.stopped_by.c_str(), "gone"));
    assert_true(r.sets_saved >= 3 && r.sets_saved <= 4);
    json m = manifest(o.dir);
    assert_int_equal(m["frames"].size(), 2 * r.sets_saved);  // exactly what was reported saved
    assert_frames_intact(o.dir);
    // Without --resume the folder is refused; with it the session goes on.
    fake_rig::load_json(rig({camera(0, {{"trigger", "gpiochip0:3"}}), camera(1, {{"trigger", "gpiochip0:3"}})}));
    try {
        run_capture(o, fake_rig::v4l2_io(), log.f);
        fail_msg("an existing session was overwritten");
    } catch (const std::runtime_error& e) {
        assert_non_null(std::strstr(e.what(), "--resume"));
    }
    const int before = r.sets_saved;
    o.resume = true;
    o.max_sets = 3;
    r = run_capture(o, fake_rig::v4l2_io(), log.f);
    assert_int_equal(r.exit_code, 0);
    assert_int_equal(r.sets_total, before + 3);
    m = manifest(o.dir);
    std::set<int> numbers;
    for (const auto& f : m["frames"]) numbers.insert(f["set"].get<int>());
    assert_int_equal(numbers.size(), before + 3);  // no set number reused
    assert_frames_intact(o.dir);
}

void test_strobe_and_button(void**)
{
    // An external trigger source on line 5 exposes both cameras; axcam
    // listens to the same line. The sources run far longer than the sets
    // need: on a loaded machine detection misses edges, and a strobe that
    // stops leaves capture waiting for the next edge (as it should).
    fake_rig::load_json(rig({camera(0, {{"trigger", "gpiochip0:5"}}), camera(1, {{"trigger", "gpiochip0:5"}})},
                            {{{"line", "gpiochip0:5"}, {"rate_hz", 8}, {"count", 4000}, {"start_ms", 100}}}));
    CaptureOptions o = options("strobe", 2);
    o.strobe = "gpiochip0:5";
    o.max_sets = 3;
    Log log;
    CaptureResult r = run_capture(o, fake_rig::v4l2_io(), log.f);
    if (r.exit_code) std::printf("%s\n", log.text().c_str());
    assert_int_equal(r.exit_code, 0);
    assert_int_equal(r.sets_saved, 3);
    const json strobe = manifest(o.dir);
    for (const auto& f : strobe["frames"]) assert_true(f["trigger_ns"].get<int64_t>() > 0);

    // A button on line 6 with free-running cameras: one set per press, from
    // frames exposed after it.
    fake_rig::load_json(rig({camera(0), camera(1)},
                            {{{"line", "gpiochip0:6"}, {"rate_hz", 3}, {"count", 2000}, {"start_ms", 100}}}));
    o = options("button", 2);
    o.button = "gpiochip0:6";
    o.max_sets = 2;
    o.min_move_px = 0;
    o.frame_timeout_ms = 5000;  // free-running cameras on a loaded machine can lag a press by seconds
    Log log2;
    r = run_capture(o, fake_rig::v4l2_io(), log2.f);
    if (r.exit_code) std::printf("%s\n", log2.text().c_str());
    assert_int_equal(r.exit_code, 0);
    assert_int_equal(r.sets_saved, 2);
    const json button = manifest(o.dir);
    for (const auto& f : button["frames"])
        assert_true(f["timestamp_ns"].get<int64_t>() >= f["trigger_ns"].get<int64_t>());
}

void test_gpio_errors_are_clear(void**)
{
    fake_rig::load_json(rig({camera(0)}));
    const std::pair<const char*, const char*> cases[] = {
        {"gpiochip9:1", "gpiochip9"}, {"gpiochip0:40", "no line 40"}, {"gpiochip0:7", "busy"}};
    for (const auto& [line, message] : cases) {
        CaptureOptions o = options(std::string("gpio-error-") + std::to_string(std::strlen(message)), 1);
        o.trigger = line;
        Log log;
        try {
            run_capture(o, fake_rig::v4l2_io(), log.f);
            fail_msg("no error for %s", line);
        } catch (const std::runtime_error& e) {
            assert_non_null(std::strstr(e.what(), message));
        }
    }
    CaptureOptions o = options("two-modes", 1);
    o.trigger = "gpiochip0:3";
    o.button = "gpiochip0:4";
    try {
        run_capture(o, fake_rig::v4l2_io(), stderr);
        fail_msg("two modes accepted");
    } catch (const std::invalid_argument& e) {
        assert_non_null(std::strstr(e.what(), "at most one"));
    }
}

void test_blurred_frames_are_not_kept(void**)
{
    fake_rig::load_json(rig({camera(0, {{"frames", (root / "blurred").string()}})}));
    CaptureOptions o = options("blurred", 1);
    o.max_attempts = 3;
    Log log;
    const CaptureResult r = run_capture(o, fake_rig::v4l2_io(), log.f);
    assert_int_equal(r.exit_code, 0);
    assert_int_equal(r.sets_saved, 0);
    assert_non_null(std::strstr(log.text().c_str(), "blurred"));
    assert_int_equal(manifest(o.dir)["frames"].size(), 0);
}

void test_full_disk_keeps_saved_frames(void**)
{
    const std::string dir = (root / "full").string();
    SessionCamera cam{"/dev/video0", "c", "b", "GREY", 320, 240, 30};
    SessionStore store(dir, false, kBoard, {cam}, "");
    cv::Mat img(240, 320, CV_8UC1);
    cv::randu(img, 0, 255);  // incompressible: the PNG is ~77 KB
    FrameToSave f;
    f.grey = img;
    for (int i = 0; i < 20; ++i) f.corners.push_back({0.04 * i, 0, 10.0 * i, 5});
    assert_int_equal(store.save({f}), 0);
    // A file-size limit makes writes fail part way, as a full disk does.
    rlimit old{};
    getrlimit(RLIMIT_FSIZE, &old);
    signal(SIGXFSZ, SIG_IGN);
    rlimit small = old;
    small.rlim_cur = 20000;
    setrlimit(RLIMIT_FSIZE, &small);
    bool failed = false;
    try {
        store.save({f});
    } catch (const std::runtime_error& e) {
        failed = true;
        assert_non_null(std::strstr(e.what(), "000001.png"));
    }
    setrlimit(RLIMIT_FSIZE, &old);
    signal(SIGXFSZ, SIG_DFL);
    assert_true(failed);
    // The manifest still lists the first frame only, and nothing half-written is left.
    assert_int_equal(manifest(dir)["frames"].size(), 1);
    for (const auto& e : fs::directory_iterator(fs::path(dir) / "cam0"))
        assert_true(e.path().filename().string()[0] != '.');
    assert_frames_intact(dir);
    // Space again: the next save works and takes a new number.
    assert_int_equal(store.save({f}), 2);
    // A resumed store continues after every number on disk.
    cv::imwrite(dir + "/cam0/000007.png", img);  // an image that never made the manifest
    SessionStore again(dir, true, kBoard, {cam}, "");
    assert_int_equal(again.frames().size(), 2);
    assert_int_equal(again.save({f}), 8);
    try {
        SessionCamera other = cam;
        other.width = 640;
        SessionStore wrong(dir, true, kBoard, {other}, "");
        fail_msg("resumed with another camera");
    } catch (const std::runtime_error& e) {
        assert_non_null(std::strstr(e.what(), "cannot resume"));
    }
}

// ---- as a user runs it: the axcam program over the preloaded emulation ------

std::string write_rig(const std::string& name, const json& config)
{
    const std::string path = (root / (name + ".json")).string();
    std::ofstream(path) << config.dump(1);
    return path;
}

// Starts axcam with the emulated rig preloaded; returns its pid.
pid_t spawn_axcam(const std::string& rig_path, const std::vector<std::string>& args, const std::string& log_path)
{
    std::vector<std::string> env;
    for (char** e = environ; *e; ++e)
        if (std::strncmp(*e, "LD_PRELOAD=", 11) && std::strncmp(*e, "AXCAM_FAKE_RIG=", 15) &&
            std::strncmp(*e, "ASAN_OPTIONS=", 13))
            env.push_back(*e);
    env.push_back(std::string("LD_PRELOAD=") + AXCAM_FAKE_RIG_LIB);
    env.push_back("AXCAM_FAKE_RIG=" + rig_path);
    env.push_back("ASAN_OPTIONS=verify_asan_link_order=0:detect_leaks=1");
    std::vector<std::string> argv{AXCAM_BIN};
    argv.insert(argv.end(), args.begin(), args.end());
    std::vector<char*> a, e;
    for (auto& s : argv) a.push_back(s.data());
    a.push_back(nullptr);
    for (auto& s : env) e.push_back(s.data());
    e.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    pid_t pid = -1;
    assert_int_equal(posix_spawn(&pid, AXCAM_BIN, &fa, nullptr, a.data(), e.data()), 0);
    posix_spawn_file_actions_destroy(&fa);
    return pid;
}

int wait_exit(pid_t pid)
{
    int st = 0;
    assert_int_equal(waitpid(pid, &st, 0), pid);
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

void test_program_captures_and_calibrates(void**)
{
    const std::string dir = (root / "program").string();
    const std::string log = (root / "program.log").string();
    const std::vector<std::string> args{"capture", "--device", "/dev/video0,/dev/video1", "--board", kBoard,
                                        "--trigger", "gpiochip0:3", "--trigger-rate", "10", "-o", dir};
    // Camera 1 is unplugged after 6 frames: the run stops with a message,
    // the sets saved so far intact.
    const json faulty = rig({camera(0, {{"trigger", "gpiochip0:3"}}),
                             camera(1, {{"trigger", "gpiochip0:3"}, {"faults", {{"enodev_after", 6}}}})});
    std::vector<std::string> first = args;
    first.insert(first.end(), {"--max-sets", "16"});
    int status = wait_exit(spawn_axcam(write_rig("program-unplug", faulty), first, log));
    std::string out = read_text_file(log);
    assert_int_equal(status, 1);
    assert_non_null(std::strstr(out.c_str(), "/dev/video1: the device is gone"));
    assert_non_null(std::strstr(out.c_str(), "--resume"));
    const size_t saved = manifest(dir)["frames"].size();
    assert_int_equal(saved, 12);  // 6 sets of 2
    assert_frames_intact(dir);
    // Plugged in again: the session resumes (the views it already has are
    // recognised and skipped), completes and calibrates both cameras.
    const json good = rig({camera(0, {{"trigger", "gpiochip0:3"}}), camera(1, {{"trigger", "gpiochip0:3"}})});
    std::vector<std::string> second = args;
    second.insert(second.end(), {"--resume", "--max-sets", "10", "--calibrate", "noncentral"});
    status = wait_exit(spawn_axcam(write_rig("program", good), second, log));
    out = read_text_file(log);
    if (status != 0) std::printf("%s\n", out.c_str());
    assert_int_equal(status, 0);
    assert_non_null(std::strstr(out.c_str(), "resuming"));
    assert_non_null(std::strstr(out.c_str(), "too close to a saved view"));
    assert_non_null(std::strstr(out.c_str(), "10 set(s) saved in this run, 16 in"));
    assert_non_null(std::strstr(out.c_str(), "periphery"));
    assert_frames_intact(dir);
    // Each camera calibrated from what was captured: a sub-pixel fit, and the
    // principal point where the truth has it (camera 1 is rolled by 180 deg).
    const double truth_c[2][2] = {{session.truth.lens.cx, session.truth.lens.cy},
                                  {2447 - session.truth.lens.cx, 2047 - session.truth.lens.cy}};
    for (int k = 0; k < 2; ++k) {
        const std::string base = dir + "/cam" + std::to_string(k);
        assert_true(fs::exists(base + ".axc"));
        const json rep = json::parse(read_text_file(base + ".report.json"));
        const double rms = rep["rms_px"].get<double>();
        std::printf("  camera %d: %zu views, calibration RMS %.3f px\n", k, rep["views"].size(), rms);
        assert_true(rms < 0.3);
        FILE* p = popen((std::string(AXCAM_BIN) + " info --json " + base + ".axc").c_str(), "r");
        std::string info;
        char buf[4096];
        size_t n;
        while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) info.append(buf, n);
        pclose(p);
        const json j = json::parse(info);
        const double cx = j["sensor"]["centre"][0].get<double>(), cy = j["sensor"]["centre"][1].get<double>();
        std::printf("  camera %d: centre (%.2f, %.2f), truth (%.2f, %.2f)\n", k, cx, cy, truth_c[k][0], truth_c[k][1]);
        assert_true(std::hypot(cx - truth_c[k][0], cy - truth_c[k][1]) < 2.0);
    }
}

// --calibrate rig: the two cameras calibrated together. Camera 1 sees the
// same views rolled by 180 degrees about the image centre: the same place,
// turned 180 degrees about its optical axis, so its pose in the rig (camera
// 0's frame) is that rotation and no translation.
void test_program_calibrates_the_rig(void**)
{
    const std::string dir = (root / "program-rig").string();
    const std::string log = (root / "program-rig.log").string();
    const json good = rig({camera(0, {{"trigger", "gpiochip0:3"}}), camera(1, {{"trigger", "gpiochip0:3"}})});
    const std::vector<std::string> args{"capture", "--device", "/dev/video0,/dev/video1", "--board", kBoard,
                                        "--trigger", "gpiochip0:3", "--trigger-rate", "10", "--max-sets", "12",
                                        "--calibrate", "rig", "-o", dir};
    const int status = wait_exit(spawn_axcam(write_rig("program-rig", good), args, log));
    const std::string out = read_text_file(log);
    if (status != 0) std::printf("%s\n", out.c_str());
    assert_int_equal(status, 0);
    assert_non_null(std::strstr(out.c_str(), "sets seen by both neighbours: 0-1 12"));
    assert_non_null(std::strstr(out.c_str(), "== calibrating the rig"));
    assert_true(fs::exists(dir + "/rig/rig.json"));
    axc_params p0, p1;
    assert_int_equal(axc_params_read_file(&p0, (dir + "/rig/cam0.axc").c_str()), AXC_OK);
    assert_int_equal(axc_params_read_file(&p1, (dir + "/rig/cam1.axc").c_str()), AXC_OK);
    assert_true(p0.has_pose && p1.has_pose);
    assert_true(p0.pose.rotation[0] == 1 && p0.pose.translation[0] == 0);  // the rig frame
    const double* R = p1.pose.rotation;
    const double angle = std::acos(std::max(-1.0, std::min(1.0, (R[0] + R[4] + R[8] - 1) / 2))) * 180 / M_PI;
    const double t = std::sqrt(p1.pose.translation[0] * p1.pose.translation[0] +
                               p1.pose.translation[1] * p1.pose.translation[1] +
                               p1.pose.translation[2] * p1.pose.translation[2]);
    std::printf("  rig: camera 1 rotated %.4f deg (axis z: R[8] = %.6f), %.3f mm from camera 0\n", angle, R[8],
                1e3 * t);
    assert_true(std::fabs(angle - 180) < 0.1);
    assert_true(R[8] > 0.99999);  // about the optical axis
    assert_true(t < 0.002);
}

void test_program_ctrl_c_keeps_saved_frames(void**)
{
    const json config = rig({camera(0, {{"trigger", "gpiochip0:3"}})});
    const std::string dir = (root / "interrupted").string();
    const std::string log = (root / "interrupted.log").string();
    const pid_t pid = spawn_axcam(write_rig("interrupted", config),
                                  {"capture", "--device", "/dev/video0", "--board", kBoard, "--trigger", "gpiochip0:3",
                                   "--trigger-rate", "20", "-o", dir},
                                  log);
    // Interrupt once a few sets are saved.
    for (int i = 0; i < 600; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        try {
            if (manifest(dir)["frames"].size() >= 3) break;
        } catch (const std::exception&) {  // not written yet
        }
    }
    kill(pid, SIGINT);
    assert_int_equal(wait_exit(pid), 130);
    const std::string out = read_text_file(log);
    assert_non_null(std::strstr(out.c_str(), "interrupted"));
    assert_true(manifest(dir)["frames"].size() >= 3);
    assert_frames_intact(dir);
}

}  // namespace

int main()
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_trigger_pairs_frames_and_reports_drops),
        cmocka_unit_test(test_unplug_loses_no_saved_frame_and_resume_continues),
        cmocka_unit_test(test_strobe_and_button),
        cmocka_unit_test(test_gpio_errors_are_clear),
        cmocka_unit_test(test_blurred_frames_are_not_kept),
        cmocka_unit_test(test_full_disk_keeps_saved_frames),
        cmocka_unit_test(test_program_captures_and_calibrates),
        cmocka_unit_test(test_program_calibrates_the_rig),
        cmocka_unit_test(test_program_ctrl_c_keeps_saved_frames),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
