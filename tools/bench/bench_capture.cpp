// tools/bench/bench_capture.cpp — the capture loop on 1920x1080 YUYV frames
// from an emulated V4L2 camera (`make bench-capture`; the program preloads
// the emulated rig itself): frames per second and CPU per frame of axcam's
// loop (dequeue, luma out of YUYV, requeue), with and without live chart
// detection, against OpenCV's V4L2 capture (cv::VideoCapture with CAP_V4L2,
// raw YUYV, cvtColor to grey) on the same device in the same run.
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <linux/videodev2.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "vision/board.hpp"
#include "capture/frame_convert.hpp"
#include "capture/v4l2_camera.hpp"
#include "vision/detect.hpp"
#include "sim/render_chart.hpp"
#include "sim/synth.hpp"

namespace fs = std::filesystem;

namespace {

const int kWidth = 1920, kHeight = 1080;

double wall_s()
{
    timespec t{};
    clock_gettime(CLOCK_MONOTONIC, &t);
    return double(t.tv_sec) + t.tv_nsec * 1e-9;
}

// CPU time of the calling thread (the capture loop, not the emulated
// camera's producer thread).
double thread_cpu_s()
{
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return double(t.tv_sec) + t.tv_nsec * 1e-9;
}

double process_cpu_s()
{
    rusage r{};
    getrusage(RUSAGE_SELF, &r);
    return double(r.ru_utime.tv_sec + r.ru_stime.tv_sec) + (r.ru_utime.tv_usec + r.ru_stime.tv_usec) * 1e-6;
}

struct Result {
    int frames = 0;
    double seconds = 0, thread_cpu = 0, process_cpu = 0;
    int charts = 0;
};

void print(const char* name, const Result& r)
{
    std::printf("  %-34s %6.1f frames/s  %6.2f ms CPU/frame (loop)  %6.2f ms CPU/frame (process)", name,
                r.frames / r.seconds, 1e3 * r.thread_cpu / r.frames, 1e3 * r.process_cpu / r.frames);
    if (r.charts >= 0) std::printf("  charts %d/%d", r.charts, r.frames);
    std::printf("\n");
}

Result run_axcam(const std::string& device, int frames, const axcam::BoardSpec* board)
{
    axcam::capture::V4l2Camera cam(device);
    cam.set_format(V4L2_PIX_FMT_YUYV, kWidth, kHeight);
    cam.start(4);
    Result r;
    r.charts = board ? 0 : -1;
    axcam::capture::Frame f;
    cv::Mat grey;
    std::string reason;
    // Warm-up: the emulation decodes its frames once.
    for (int i = 0; i < 8;)
        if (cam.next(2000, f) == axcam::capture::Wait::frame) {
            cam.release(f);
            ++i;
        }
    const double w0 = wall_s(), t0 = thread_cpu_s(), p0 = process_cpu_s();
    while (r.frames < frames) {
        if (cam.next(2000, f) != axcam::capture::Wait::frame) continue;
        const bool ok = axcam::capture::frame_to_grey(cam.format(), f.data, f.bytesused, grey, reason);
        cam.release(f);
        if (!ok) continue;
        ++r.frames;
        if (board) {
            std::vector<axcam::Corner> corners;
            r.charts += axcam::detect_view(grey, *board, axcam::DetectOptions{}, corners, reason);
        }
    }
    r.seconds = wall_s() - w0;
    r.thread_cpu = thread_cpu_s() - t0;
    r.process_cpu = process_cpu_s() - p0;
    return r;
}

Result run_opencv(const std::string& device, int frames)
{
    cv::VideoCapture cap(device, cv::CAP_V4L2);
    Result r;
    r.charts = -1;
    if (!cap.isOpened()) {
        std::printf("  OpenCV could not open %s\n", device.c_str());
        return r;
    }
    cap.set(cv::CAP_PROP_FOURCC, cv::VideoWriter::fourcc('Y', 'U', 'Y', 'V'));
    cap.set(cv::CAP_PROP_FRAME_WIDTH, kWidth);
    cap.set(cv::CAP_PROP_FRAME_HEIGHT, kHeight);
    cap.set(cv::CAP_PROP_CONVERT_RGB, 0);  // the raw YUYV buffer: the same work as axcam's loop
    cv::Mat raw, grey;
    for (int i = 0; i < 8; ++i) cap.read(raw);
    const double w0 = wall_s(), t0 = thread_cpu_s(), p0 = process_cpu_s();
    while (r.frames < frames) {
        if (!cap.read(raw) || raw.empty()) continue;
        const cv::Mat yuyv = raw.total() * raw.elemSize() == size_t(kWidth) * kHeight * 2
                                 ? raw.reshape(2, kHeight)
                                 : raw;
        cv::cvtColor(yuyv, grey, cv::COLOR_YUV2GRAY_YUY2);
        ++r.frames;
    }
    r.seconds = wall_s() - w0;
    r.thread_cpu = thread_cpu_s() - t0;
    r.process_cpu = process_cpu_s() - p0;
    return r;
}

// Renders the frames and writes the emulated rig's configuration into dir.
void prepare(const fs::path& dir)
{
    fs::create_directories(dir / "frames");
    // Chart views rendered through the 185 deg lens, scaled to 1920x1080 (a
    // stretched but valid picture of the chart, so detection has real work).
    axcam::SynthOptions so;
    so.views = 6;
    so.heldout_views = 0;
    so.test_points_per_depth = 1;
    so.noise_px = 0;
    const axcam::SynthResult s = axcam::synthesize(so);
    std::vector<std::string> images;
    axcam::render_session(s, axcam::parse_board("charuco:14x10:0.04"), axcam::ChartRenderOptions{},
                          (dir / "render").string(), &images);
    for (size_t i = 0; i < images.size(); ++i) {
        cv::Mat m = cv::imread(images[i], cv::IMREAD_GRAYSCALE), small;
        cv::resize(m, small, cv::Size(kWidth, kHeight), 0, 0, cv::INTER_AREA);
        cv::imwrite((dir / "frames" / ("f" + std::to_string(i) + ".png")).string(), small);
    }
    const nlohmann::json rig = {{"cameras",
                                 {{{"path", "/dev/video0"},
                                   {"frames", (dir / "frames").string()},
                                   {"formats", {"YUYV"}},
                                   {"sizes", {{kWidth, kHeight}}},
                                   {"fps", {1000}}}}}};
    std::ofstream((dir / "rig.json").string()) << rig.dump();
}

}  // namespace

// Without the emulation loaded, prepares the frames and runs itself again
// with the emulated rig preloaded.
int main(int argc, char** argv)
{
    const int frames = argc > 1 ? std::atoi(argv[1]) : 600;
    const char* rig = std::getenv("AXCAM_FAKE_RIG");
    if (!rig || !*rig) {
        const fs::path dir = fs::temp_directory_path() / ("axcam-bench-capture-" + std::to_string(getpid()));
        prepare(dir);
        const std::string self = fs::read_symlink("/proc/self/exe").string();
        const std::string cmd = "AXCAM_FAKE_RIG='" + (dir / "rig.json").string() + "' LD_PRELOAD='" +
                                AXCAM_FAKE_RIG_LIB + "' ASAN_OPTIONS=verify_asan_link_order=0 '" + self + "' " +
                                std::to_string(frames);
        const int status = std::system(cmd.c_str());
        fs::remove_all(dir);
        return status == 0 ? 0 : 1;
    }
    const axcam::BoardSpec board = axcam::parse_board("charuco:14x10:0.04");
    std::printf("capture loop: 1920x1080 YUYV from an emulated V4L2 camera offering up to 1000 fps "
                "(%d frames per run, single thread)\n",
                frames);
    const Result ours = run_axcam("/dev/video0", frames, nullptr);
    const Result cv_peer = run_opencv("/dev/video0", frames);
    const Result detecting = run_axcam("/dev/video0", std::max(12, frames / 25), &board);
    print("axcam (dequeue, luma, requeue)", ours);
    print("OpenCV VideoCapture + cvtColor", cv_peer);
    print("axcam with live chart detection", detecting);
    if (cv_peer.frames)
        std::printf("  ratio: axcam loop CPU per frame / OpenCV's = %.2f (below 1: axcam is cheaper)\n",
                    (ours.thread_cpu / ours.frames) / (cv_peer.thread_cpu / cv_peer.frames));
    return 0;
}
