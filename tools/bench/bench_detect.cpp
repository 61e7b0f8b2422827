// tools/bench/bench_detect.cpp — chart detection time per image, and of a
// whole session. Built and run by `make bench` (tools/bench/bench.mk), alone
// by `make bench-detect`.
//
// Per image, single thread (cv::setNumThreads(1)), best of kReps, the same
// images in the same run: axcam::detect_view with its default options (the
// default detector, orientation rule, refinement, second-board search,
// validation; docs/detection.md) against a plain cv::findChessboardCornersSB
// call with the same first flags (NORMALIZE_IMAGE | EXHAUSTIVE | ACCURACY).
// Two cameras of axcam synth, rendered with axcam::ChartRenderer at the poses
// of a synthetic session (seed 1), the first kViews views that see the whole
// board (plain checkerboards are only detected whole):
//   - "fisheye185" at 2448x2048, 14x10 inner corners, 40 mm squares, the
//     renderer's default image formation;
//   - "fisheye190-vga" at 752x480, 6x7 inner corners, 60 mm squares, blur
//     drawn from 0.6..1.5 px per image, noise 3 grey levels, JPEG quality 70.
// Accuracy: axcam's corners against the true lens's projection of the chart
// points at the true pose (sim/corner_truth.hpp).
//
// Whole session: axcam::detect_images over the views of each session (PNG
// files in a temporary folder; fisheye185: its first 8 views, fisheye190-vga:
// all 36), wall time with one image at a time (threads = 1) and with all
// cores (threads = 0).
//
// Timings are printed, never checked: the program exits 0 whatever they are.
#include <stdlib.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "io/image_io.hpp"
#include "sim/corner_truth.hpp"
#include "sim/render_chart.hpp"
#include "sim/synth.hpp"
#include "sim/truth_lens.hpp"
#include "vision/board.hpp"
#include "vision/detect.hpp"

namespace {

using Clock = std::chrono::steady_clock;
constexpr int kViews = 6;
constexpr int kReps = 2;

double ms_since(Clock::time_point t0)
{
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// View v of a session, rendered on first use.
using ViewImage = std::function<const axcam::Image&(size_t v)>;

// One camera's session and how its pictures are taken.
struct Case {
    axcam::SynthOptions synth;
    axcam::ChartRenderOptions formation;
    std::string note;
};

std::vector<Case> cases()
{
    Case big;
    big.synth.lens = "fisheye185";
    big.note = "default image formation";
    Case vga;
    vga.synth.lens = "fisheye190-vga";
    vga.synth.board_cols = 6;
    vga.synth.board_rows = 7;
    vga.synth.square_m = 0.06;
    vga.formation.blur_max_sigma_px = 1.5;
    vga.formation.noise_sigma = 3;
    vga.formation.jpeg_quality = 70;
    vga.note = "blur 0.6..1.5 px, noise 3, JPEG 70";
    for (Case* c : {&big, &vga}) {
        c->synth.views = 36;
        c->synth.noise_px = 0;
        c->synth.seed = 1;
    }
    return {big, vga};
}

axcam::BoardSpec board_of(const axcam::SynthOptions& so)
{
    return axcam::parse_board("checkerboard:" + std::to_string(so.board_cols) + "x" + std::to_string(so.board_rows) +
                              ":" + std::to_string(so.square_m));
}

// "median/max" of the corners' errors against the truth, or "-".
std::string accuracy(const axcam::TruthModel& truth, const axcam::Pose& pose, const axcam::BoardSpec& board,
                     const std::vector<axcam::Corner>& corners)
{
    std::vector<double> e;
    for (const axcam::CornerError& c : axcam::corner_errors(truth, pose, board, corners)) e.push_back(c.norm());
    if (e.empty()) return "-";
    std::sort(e.begin(), e.end());
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.3f/%.3f", e[e.size() / 2], e.back());
    return buf;
}

// Per image: detect_view against plain SB on the first kViews whole views.
void per_image(const Case& c, const axcam::SynthResult& s, const ViewImage& image)
{
    const axcam::BoardSpec board = board_of(c.synth);
    const axcam::TruthModel truth(s.truth.lens);
    std::printf("\nbench_detect: %s %dx%d (%s), board %dx%d inner corners, best of %d, 1 thread\n",
                s.truth.lens.name.c_str(), s.truth.lens.image_width, s.truth.lens.image_height, c.note.c_str(),
                board.cols, board.rows, kReps);
    std::printf("%-10s %12s %12s %8s %14s %12s\n", "view", "axcam ms", "plain SB ms", "ratio", "corners", "err med/max");
    double sum_ax = 0, sum_cv = 0;
    int n = 0;
    for (size_t v = 0; v < s.observations.views.size() && n < kViews; ++v) {
        if (int(s.observations.views[v].corners.size()) != board.corner_count()) continue;  // partial view
        const axcam::Image& img = image(v);
        const cv::Mat grey(int(img.height), int(img.width), CV_8UC1, const_cast<uint8_t*>(img.pixels.data()));
        double t_ax = 1e300, t_cv = 1e300;
        std::vector<axcam::Corner> corners;
        std::string reason;
        bool ok = false;
        size_t cv_found = 0;
        for (int r = 0; r < kReps; ++r) {
            Clock::time_point t0 = Clock::now();
            ok = axcam::detect_view(grey, board, axcam::DetectOptions{}, corners, reason);
            t_ax = std::min(t_ax, ms_since(t0));
            std::vector<cv::Point2f> pts;
            t0 = Clock::now();
            const bool found = cv::findChessboardCornersSB(
                grey, cv::Size(board.cols, board.rows), pts,
                cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY);
            t_cv = std::min(t_cv, ms_since(t0));
            cv_found = found ? pts.size() : 0;
        }
        const std::string acc = ok ? accuracy(truth, s.truth.poses[v], board, corners) : "-";
        char cnt[64];
        std::snprintf(cnt, sizeof cnt, "%d / %d", ok ? int(corners.size()) : 0, int(cv_found));
        std::printf("%-10s %12.1f %12.1f %8.2f %14s %12s%s%s\n", s.observations.views[v].name.c_str(), t_ax, t_cv,
                    t_ax / t_cv, cnt, acc.c_str(), ok ? "" : "  rejected: ", ok ? "" : reason.c_str());
        sum_ax += t_ax;
        sum_cv += t_cv;
        ++n;
    }
    if (n)
        std::printf("mean over %d images: axcam %.1f ms, plain SB %.1f ms, ratio %.2f\n", n, sum_ax / n, sum_cv / n,
                    sum_ax / sum_cv);
    std::printf("(corners: axcam / plain SB; err: axcam's corners vs the true projection, px)\n");
}

// The whole session through detect_images from PNG files, one image at a
// time and all cores at once.
void whole_session(const Case& c, const axcam::SynthResult& s, size_t views, const ViewImage& image)
{
    std::string tmpl = (std::filesystem::temp_directory_path() / "axcam-bench-detect-XXXXXX").string();
    if (!mkdtemp(tmpl.data())) throw std::runtime_error("cannot make a temporary folder");
    const std::filesystem::path dir = tmpl;
    std::vector<std::string> paths;
    for (size_t v = 0; v < views; ++v) {
        paths.push_back((dir / (s.observations.views[v].name + ".png")).string());
        axcam::write_png(paths.back(), image(v));
    }
    const axcam::BoardSpec board = board_of(c.synth);
    double ms[2];
    size_t used[2];
    const int threads[2] = {1, 0};
    for (int k = 0; k < 2; ++k) {
        axcam::DetectOptions o;
        o.threads = threads[k];
        const Clock::time_point t0 = Clock::now();
        const axcam::Detection d = axcam::detect_images(paths, board, o);
        ms[k] = ms_since(t0);
        used[k] = d.observations.views.size();
    }
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
    std::printf("session %s: %zu images, detect_images -j 1: %.2f s (%zu used), -j all (%u cores): %.2f s (%zu used), "
                "speed-up %.2f\n",
                s.truth.lens.name.c_str(), paths.size(), ms[0] / 1000, used[0],
                std::max(1u, std::thread::hardware_concurrency()), ms[1] / 1000, used[1], ms[0] / ms[1]);
}

}  // namespace

int main()
{
    std::setvbuf(stdout, nullptr, _IOLBF, 0);  // a line per image as it comes
    try {
        cv::setNumThreads(1);
        for (const Case& c : cases()) {
            const axcam::SynthResult s = axcam::synthesize(c.synth);
            axcam::ChartRenderer renderer(axcam::chart_camera(s.truth.lens), board_of(c.synth));
            std::vector<axcam::Image> images(s.truth.poses.size());
            const ViewImage image = [&](size_t v) -> const axcam::Image& {
                if (images[v].pixels.empty()) {
                    axcam::ChartRenderOptions ro = c.formation;
                    ro.seed = c.formation.seed ^ uint64_t(v);  // as render_session does
                    images[v] = renderer.render(s.truth.poses[v], ro);
                }
                return images[v];
            };
            per_image(c, s, image);
            // at 2448x2048 the first 8 views: enough to see the speed-up
            whole_session(c, s, c.synth.lens == "fisheye185" ? 8 : images.size(), image);
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_detect: %s\n", e.what());
        return 1;
    }
    return 0;
}
