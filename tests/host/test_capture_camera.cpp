// test_capture_camera.cpp — axcam's V4L2 camera code (host/src/capture/
// v4l2_camera, frame_convert) against the emulated device through the I/O
// seam: format negotiation the driver changes, fewer buffers than asked,
// sequence gaps, EAGAIN, EIO, corrupt buffers, an unplug mid-stream, the
// controls a session fixes, and frames in every format back as the grey
// image the camera saw.
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <linux/videodev2.h>
#include <opencv2/imgcodecs.hpp>

#include "capture/frame_convert.hpp"
#include "capture/v4l2_camera.hpp"
#include "emul/fake_rig.hpp"

// CMocka last: its macros (fail, ...) clash with the C++ library.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}

namespace fs = std::filesystem;
using nlohmann::json;
using namespace axcam::capture;

namespace {

const fs::path dir = fs::temp_directory_path() / ("axcam-capture-camera-" + std::to_string(getpid()));

// Frame i: a pattern with detail at every scale, different per file.
cv::Mat frame_image(int i, int w, int h)
{
    cv::Mat m(h, w, CV_8UC1);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) m.at<uint8_t>(y, x) = uint8_t((x * (i + 1) + y * 3 + ((x / 8 + y / 8) % 2) * 60) & 0xff);
    return m;
}

std::vector<cv::Mat> frames;

int setup(void**)
{
    fs::create_directories(dir / "frames");
    for (int i = 0; i < 3; ++i) {
        frames.push_back(frame_image(i, 320, 240));
        cv::imwrite((dir / "frames" / ("f" + std::to_string(i) + ".png")).string(), frames.back());
    }
    return 0;
}

int teardown(void**)
{
    fake_rig::load_json(json::object());
    fs::remove_all(dir);
    return 0;
}

json camera(const std::string& path, json extra = json::object())
{
    json c = {{"path", path},
              {"frames", (dir / "frames").string()},
              {"formats", {"YUYV", "GREY", "NV12", "MJPG"}},
              {"sizes", {{320, 240}, {160, 120}}},
              {"fps", {60}}};
    for (auto& [k, v] : extra.items()) c[k] = v;
    return c;
}

void load(std::vector<json> cameras) { fake_rig::load_json({{"cameras", cameras}}); }

const V4l2Io& io() { return fake_rig::v4l2_io(); }

// The next frame within a second, skipping EAGAIN/EIO wake-ups.
Frame next_frame(V4l2Camera& cam)
{
    Frame f;
    for (int i = 0; i < 100; ++i) {
        const Wait w = cam.next(1000, f);
        if (w == Wait::frame) return f;
        assert_true(w == Wait::again);
    }
    fail_msg("no frame");
    return f;
}

void test_open_errors(void**)
{
    load({camera("/dev/video0")});
    try {
        V4l2Camera cam("/dev/video5", io());
        fail_msg("opened a missing device");
    } catch (const CameraError& e) {
        assert_int_equal(e.error, ENOENT);
        assert_non_null(std::strstr(e.what(), "/dev/video5"));
        assert_false(e.device_lost());
    }
    const std::vector<std::string> found = discover_cameras(io());
    assert_int_equal(found.size(), 1);
    assert_string_equal(found[0].c_str(), "/dev/video0");
}

void test_format_negotiation(void**)
{
    load({camera("/dev/video0")});
    V4l2Camera cam("/dev/video0", io());
    const DeviceInfo d = cam.info();
    assert_string_equal(d.driver.c_str(), "axcam-fake");
    assert_int_equal(d.formats.size(), 4);
    assert_true(d.formats[3].compressed);
    assert_int_equal(d.formats[0].sizes.size(), 2);
    assert_int_equal(d.formats[0].sizes[0].fps.size(), 1);
    assert_true(std::fabs(d.formats[0].sizes[0].fps[0] - 60) < 1e-9);
    // The driver snaps an unsupported size to one it has.
    Format f = cam.set_format(V4L2_PIX_FMT_YUYV, 1000, 700);
    assert_int_equal(f.width, 320);
    assert_int_equal(f.height, 240);
    assert_int_equal(f.bytesperline, 640);
    f = cam.set_format(V4L2_PIX_FMT_GREY, 170, 110);
    assert_int_equal(f.fourcc, V4L2_PIX_FMT_GREY);
    assert_int_equal(f.width, 160);
    // ... and an unsupported format to its first.
    f = cam.set_format(v4l2_fourcc('R', 'G', 'B', '3'), 320, 240);
    assert_int_equal(f.fourcc, V4L2_PIX_FMT_YUYV);
    assert_string_equal(fourcc_name(f.fourcc).c_str(), "YUYV");
    assert_int_equal(fourcc_from_name("MJPG"), V4L2_PIX_FMT_MJPEG);
    assert_int_equal(fourcc_from_name("Y16"), v4l2_fourcc('Y', '1', '6', ' '));
    assert_true(std::fabs(cam.set_frame_rate(25) - 60) < 1e-9);  // the only rate it has
    // No format change while buffers exist.
    cam.start(2);
    try {
        cam.set_format(V4L2_PIX_FMT_GREY, 320, 240);
        fail_msg("format changed while streaming");
    } catch (const CameraError& e) {
        assert_int_equal(e.error, EBUSY);
    }
}

void test_fewer_buffers_and_frames_in_every_format(void**)
{
    load({camera("/dev/video0", {{"max_buffers", 2}})});
    for (uint32_t fourcc : {V4L2_PIX_FMT_GREY, V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_NV12, V4L2_PIX_FMT_MJPEG}) {
        V4l2Camera cam("/dev/video0", io());
        const Format f = cam.set_format(fourcc, 320, 240);
        cam.start(8);
        assert_int_equal(cam.buffer_count(), 2);  // what the driver granted
        for (int i = 0; i < 4; ++i) {
            const Frame fr = next_frame(cam);
            assert_false(fr.corrupt);
            assert_true(fr.driver_timestamp);
            cv::Mat grey;
            std::string reason;
            assert_true(frame_to_grey(f, fr.data, fr.bytesused, grey, reason));
            cam.release(fr);
            // Which file it was: the best match among the three.
            double best = 1e9;
            for (const cv::Mat& m : frames) best = std::min(best, cv::norm(grey, m, cv::NORM_L1) / double(m.total()));
            if (fourcc == V4L2_PIX_FMT_MJPEG)
                assert_true(best < 6);  // JPEG is lossy
            else
                assert_true(best == 0);  // luma exactly
        }
        cam.stop();
        cam.stop();  // twice is fine
    }
}

void test_short_and_bad_frames_are_refused(void**)
{
    Format f{V4L2_PIX_FMT_YUYV, 320, 240, 640, 640 * 240};
    std::vector<uint8_t> bytes(640 * 100);
    cv::Mat grey;
    std::string reason;
    assert_false(frame_to_grey(f, bytes.data(), bytes.size(), grey, reason));
    assert_non_null(std::strstr(reason.c_str(), "short frame"));
    f.fourcc = V4L2_PIX_FMT_MJPEG;
    assert_false(frame_to_grey(f, bytes.data(), bytes.size(), grey, reason));
    assert_non_null(std::strstr(reason.c_str(), "JPEG"));
    f.fourcc = v4l2_fourcc('B', 'G', 'R', '3');
    assert_false(frame_to_grey(f, bytes.data(), bytes.size(), grey, reason));
    // A JPEG of another size than the format says.
    std::vector<uint8_t> jpg;
    cv::imencode(".jpg", frames[0], jpg);
    f = {V4L2_PIX_FMT_MJPEG, 640, 480, 0, 0};
    assert_false(frame_to_grey(f, jpg.data(), jpg.size(), grey, reason));
    assert_non_null(std::strstr(reason.c_str(), "320x240"));
}

void test_sequence_gaps_are_counted(void**)
{
    load({camera("/dev/video0", {{"faults", {{"drop", {2, 3, 6}}}}})});
    V4l2Camera cam("/dev/video0", io());
    cam.set_format(V4L2_PIX_FMT_GREY, 160, 120);
    cam.start(4);
    uint32_t last = 0, gaps = 0;
    for (int i = 0; i < 6; ++i) {
        const Frame f = next_frame(cam);
        if (i > 0) assert_int_equal(f.sequence - last - 1, f.dropped_before);
        gaps += f.dropped_before;
        last = f.sequence;
        cam.release(f);
    }
    assert_int_equal(gaps, 3);
    assert_int_equal(cam.dropped(), 3);
}

void test_eagain_eio_and_error_flag(void**)
{
    load({camera("/dev/video0", {{"faults", {{"eagain_every", 2}, {"eio", {1}}, {"error_flag", {3}}}}})});
    V4l2Camera cam("/dev/video0", io());
    cam.set_format(V4L2_PIX_FMT_GREY, 160, 120);
    cam.start(4);
    int again = 0, good = 0, corrupt = 0;
    for (int i = 0; i < 200 && good < 5; ++i) {
        Frame f;
        const Wait w = cam.next(1000, f);
        assert_true(w != Wait::timeout);
        if (w == Wait::again) {
            ++again;
            continue;
        }
        (f.corrupt ? corrupt : good)++;
        cam.release(f);
    }
    assert_int_equal(good, 5);
    assert_int_equal(corrupt, 1);
    assert_true(again >= 3);            // the spurious wake-ups and the EIO
    assert_int_equal(cam.io_errors(), 2);  // the EIO and the corrupt buffer
}

void test_unplug_mid_stream(void**)
{
    load({camera("/dev/video0", {{"faults", {{"enodev_after", 3}}}})});
    V4l2Camera cam("/dev/video0", io());
    cam.set_format(V4L2_PIX_FMT_YUYV, 160, 120);
    cam.start(4);
    int frames_seen = 0;
    try {
        for (int i = 0; i < 100; ++i) {
            Frame f;
            const Wait w = cam.next(1000, f);
            assert_true(w != Wait::timeout);
            if (w != Wait::frame) continue;
            ++frames_seen;
            cam.release(f);
        }
        fail_msg("no error after the unplug");
    } catch (const CameraError& e) {
        assert_true(e.device_lost());
        assert_non_null(std::strstr(e.what(), "gone"));
    }
    assert_true(frames_seen <= 3);
    cam.stop();  // after loss: no throw
}

void test_controls(void**)
{
    load({camera("/dev/video0"), camera("/dev/video1", {{"controls", false}})});
    V4l2Camera cam("/dev/video0", io());
    std::string note;
    assert_true(cam.set_control(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL, note));
    assert_true(cam.set_control(V4L2_CID_EXPOSURE_ABSOLUTE, 50, note));
    assert_true(cam.set_control(V4L2_CID_GAIN, 100000, note));  // clamped
    assert_non_null(std::strstr(note.c_str(), "clamped"));
    int32_t v = 0;
    assert_true(fake_rig::camera_control("/dev/video0", V4L2_CID_EXPOSURE_ABSOLUTE, v));
    assert_int_equal(v, 50);
    assert_true(fake_rig::camera_control("/dev/video0", V4L2_CID_GAIN, v));
    assert_int_equal(v, 255);
    assert_true(cam.get_control(V4L2_CID_EXPOSURE_AUTO, v));
    assert_int_equal(v, V4L2_EXPOSURE_MANUAL);
    assert_int_equal(cam.info().controls.size(), 5);
    V4l2Camera bare("/dev/video1", io());
    assert_false(bare.set_control(V4L2_CID_FOCUS_AUTO, 0, note));
    assert_non_null(std::strstr(note.c_str(), "no such control"));
    assert_int_equal(bare.info().controls.size(), 0);
}

void test_triggered_camera_waits_for_edges(void**)
{
    fake_rig::load_json({{"cameras", {camera("/dev/video0", {{"trigger", "gpiochip0:3"}})}}});
    V4l2Camera cam("/dev/video0", io());
    cam.set_format(V4L2_PIX_FMT_GREY, 160, 120);
    cam.start(4);
    Frame f;
    assert_true(cam.next(150, f) == Wait::timeout);  // no edge, no frame
    const int64_t edge = fake_rig::now_ns();
    fake_rig::line_edge("gpiochip0", 3, true, edge);
    const Frame got = next_frame(cam);
    assert_true(got.timestamp_ns >= edge);
    assert_int_equal(got.sequence, 0);
    cam.release(got);
    assert_true(cam.next(100, f) == Wait::timeout);  // one edge, one frame
}

}  // namespace

int main()
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_open_errors),
        cmocka_unit_test(test_format_negotiation),
        cmocka_unit_test(test_fewer_buffers_and_frames_in_every_format),
        cmocka_unit_test(test_short_and_bad_frames_are_refused),
        cmocka_unit_test(test_sequence_gaps_are_counted),
        cmocka_unit_test(test_eagain_eio_and_error_flag),
        cmocka_unit_test(test_unplug_mid_stream),
        cmocka_unit_test(test_controls),
        cmocka_unit_test(test_triggered_camera_waits_for_edges),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
