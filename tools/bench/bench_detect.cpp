// tools/bench/bench_detect.cpp — chart detection time per image at 2448x2048:
// axcam::detect_view (findChessboardCornersSB, orientation rule, cornerSubPix
// refinement, second-board search, validation; docs/detection.md) against a
// plain cv::findChessboardCornersSB call with the same first flags
// (NORMALIZE_IMAGE | EXHAUSTIVE | ACCURACY). Built and run by `make bench`
// (tools/bench/bench.mk), alone by `make bench-detect`.
//
// Images: the 185 deg fisheye of axcam synth ("fisheye185", 2448x2048),
// rendered with axcam::ChartRenderer (render_chart.hpp: supersampled, blurred,
// noisy) at the poses of a synthetic session (14x10 inner corners, 40 mm
// squares, seed 1), the first kViews views that see the whole board (plain
// checkerboards are only detected whole). Accuracy: corners against the true
// lens's projection of the chart points at the true pose.
//
// Single thread (cv::setNumThreads(1)); best of kReps per image. Timings are
// printed, never checked: the program exits 0 whatever they are.
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <vector>

#include "vision/board.hpp"
#include "vision/detect.hpp"
#include "sim/render_chart.hpp"
#include "sim/synth.hpp"
#include "sim/truth_lens.hpp"

namespace {

using Clock = std::chrono::steady_clock;
constexpr int kViews = 6;
constexpr int kReps = 2;

double ms_since(Clock::time_point t0)
{
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

}  // namespace

int main()
{
    std::setvbuf(stdout, nullptr, _IOLBF, 0);  // a line per image as it comes
    try {
        cv::setNumThreads(1);
        axcam::SynthOptions so;
        so.lens = "fisheye185";
        so.views = 36;
        so.noise_px = 0;
        so.seed = 1;
        const axcam::SynthResult s = axcam::synthesize(so);
        const axcam::BoardSpec board =
            axcam::parse_board("checkerboard:" + std::to_string(so.board_cols) + "x" + std::to_string(so.board_rows) +
                               ":" + std::to_string(so.square_m));
        const axcam::TruthModel truth(s.truth.lens);
        axcam::ChartRenderer renderer(axcam::chart_camera(s.truth.lens), board);
        axcam::ChartRenderOptions ro;

        std::printf("bench_detect: %s %dx%d, board %dx%d inner corners, best of %d, 1 thread\n",
                    s.truth.lens.name.c_str(), s.truth.lens.image_width, s.truth.lens.image_height, board.cols,
                    board.rows, kReps);
        std::printf("%-10s %12s %12s %8s %14s %12s\n", "view", "axcam ms", "plain SB ms", "ratio", "corners", "err med/max");
        double sum_ax = 0, sum_cv = 0;
        int n = 0;
        for (size_t v = 0; v < s.observations.views.size() && n < kViews; ++v) {
            if (int(s.observations.views[v].corners.size()) != board.corner_count()) continue;  // partial view
            const axcam::Image img = renderer.render(s.truth.poses[v], ro);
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
            // accuracy against the truth: the labelling may be the board's
            // half-turn (symmetric 14x10 board), so compare with both
            std::vector<double> err;
            if (ok) {
                for (int flip = 0; flip < 2; ++flip) {
                    std::vector<double> e;
                    for (const axcam::Corner& c : corners) {
                        const double X = flip ? (board.cols - 1) * board.square_m - c.X : c.X;
                        const double Y = flip ? (board.rows - 1) * board.square_m - c.Y : c.Y;
                        const axcam::Pose& p = s.truth.poses[v];
                        double P[3], uv[2];
                        for (int k = 0; k < 3; ++k) P[k] = p.R[3 * k] * X + p.R[3 * k + 1] * Y + p.t[k];
                        if (truth.project(P, false, uv)) e.push_back(std::hypot(uv[0] - c.u, uv[1] - c.v));
                    }
                    std::sort(e.begin(), e.end());
                    if (err.empty() || (!e.empty() && e[e.size() / 2] < err[err.size() / 2])) err = e;
                }
            }
            char acc[64] = "-";
            if (!err.empty()) std::snprintf(acc, sizeof acc, "%.3f/%.3f", err[err.size() / 2], err.back());
            char cnt[64];
            std::snprintf(cnt, sizeof cnt, "%d / %d", ok ? int(corners.size()) : 0, int(cv_found));
            std::printf("%-10s %12.1f %12.1f %8.2f %14s %12s%s%s\n", s.observations.views[v].name.c_str(), t_ax, t_cv,
                        t_ax / t_cv, cnt, acc, ok ? "" : "  rejected: ", ok ? "" : reason.c_str());
            sum_ax += t_ax;
            sum_cv += t_cv;
            ++n;
        }
        if (n) std::printf("mean over %d images: axcam %.1f ms, plain SB %.1f ms, ratio %.2f\n", n, sum_ax / n,
                           sum_cv / n, sum_ax / sum_cv);
        std::printf("(corners: axcam / plain SB; err: axcam's corners vs the true projection, px)\n");
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_detect: %s\n", e.what());
        return 1;
    }
    return 0;
}
