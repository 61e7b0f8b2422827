// tools/detect_accuracy/detect_accuracy.cpp — how well axcam::detect_view
// finds rendered charts, against the exact pixels. `make detect-accuracy`
// (tools/detect_accuracy/detect_accuracy.mk) builds and runs it.
//
// For every synthetic lens and both board kinds (plain checkerboard, ChArUco)
// it synthesizes a session (axcam::synthesize, seed 1, no pixel noise: its
// observations are the exact pixels of the corners in view), renders each
// view (axcam::ChartRenderer; fisheye190-vga with a 6x7 board, 60 mm squares,
// ChArUco 117 mm with DICT_4X4_50 markers of 88 mm, and the hard image
// formation: blur 0.6..1.5 px per image, noise 3 grey levels, JPEG 70), runs
// detect_view with its default options and prints per lens and board:
//   in view   views with >= 60 % of the board's corners in view
//   target    the boards that must be found: a plain checkerboard wholly in
//             view (it is only detected whole), a ChArUco board >= 60 % in view
//   found     targets found (and, after +, other views found)
//   corners   corners of the found boards
//   |du| |dv| median absolute error per axis against the exact pixels (the
//             truth lens's projection of the corner's chart point at the
//             view's true pose; a plain board's half-turn labelling is judged
//             the way round that fits, sim/corner_truth.hpp)
//   p99 max   of the error's length
//   >0.5      corners more than 0.5 px off
// The targets: |du|, |dv| <= 0.05 px, none above 0.5 px, every target
// found. Figures are printed, never checked: it exits 0 whatever they are.
//
//   detect_accuracy [--views N] [--lens NAME] [--kind checkerboard|charuco] [-v]
// --views: views per session (default 36); -v: a line per target missed.
// Detection runs on all cores, one view per thread (OpenCV single-threaded).
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <thread>
#include <vector>

#include "sim/corner_truth.hpp"
#include "sim/render_chart.hpp"
#include "sim/synth.hpp"
#include "sim/truth_lens.hpp"
#include "vision/board.hpp"
#include "vision/detect.hpp"

namespace {

struct Args {
    int views = 36;
    std::string lens, kind;  // empty: all
    bool verbose = false;
};

// Board and image formation of a lens: fisheye190-vga's 752x480 pixels need
// a coarse board, and it gets the hard image formation.
struct Case {
    axcam::SynthOptions synth;
    axcam::BoardSpec board;
    axcam::ChartRenderOptions formation;
};

Case make_case(const std::string& lens, const std::string& kind, int views)
{
    Case c;
    c.synth.lens = lens;
    c.synth.views = views;
    c.synth.noise_px = 0;
    c.synth.heldout_views = 0;
    c.synth.test_points_per_depth = 0;
    std::string markers;  // ChArUco: the default markers (0.7 square, DICT_5X5_1000)
    if (lens == "fisheye190-vga") {
        // 6x7 at 60 mm; ChArUco's marker bits need more: 117 mm squares with
        // 4x4 markers (bits of about 2.5 px at 1 m on the axis)
        const bool charuco = kind == "charuco";
        c.synth.board_cols = 6;
        c.synth.board_rows = 7;
        c.synth.square_m = charuco ? 0.117 : 0.06;
        if (charuco) markers = ":0.088:DICT_4X4_50";
        c.formation.blur_max_sigma_px = 1.5;
        c.formation.noise_sigma = 3;
        c.formation.jpeg_quality = 70;
    }
    c.board = axcam::parse_board(kind + ":" + std::to_string(c.synth.board_cols) + "x" +
                                 std::to_string(c.synth.board_rows) + ":" + std::to_string(c.synth.square_m) + markers);
    return c;
}

struct ViewResult {
    bool found = false;
    std::string reason;
    std::vector<axcam::CornerError> errors;
};

// detect_view on every image, one view per thread.
std::vector<ViewResult> detect_all(const std::vector<axcam::Image>& images, const Case& c,
                                   const axcam::SynthResult& s)
{
    const axcam::TruthModel truth(s.truth.lens);
    std::vector<ViewResult> out(images.size());
    std::atomic<size_t> next{0};
    auto work = [&] {
        for (size_t v; (v = next++) < images.size();) {
            const axcam::Image& img = images[v];
            const cv::Mat grey(int(img.height), int(img.width), CV_8UC1, const_cast<uint8_t*>(img.pixels.data()));
            std::vector<axcam::Corner> corners;
            out[v].found = axcam::detect_view(grey, c.board, axcam::DetectOptions{}, corners, out[v].reason);
            if (out[v].found) out[v].errors = axcam::corner_errors(truth, s.truth.poses[v], c.board, corners);
        }
    };
    std::vector<std::thread> pool;
    for (unsigned t = 0; t < std::max(1u, std::thread::hardware_concurrency()); ++t) pool.emplace_back(work);
    for (std::thread& t : pool) t.join();
    return out;
}

double quantile(std::vector<double> v, double q)
{
    if (v.empty()) return NAN;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, size_t(q * double(v.size())))];
}

void report(const std::string& lens, const Case& c, const axcam::SynthResult& s, const std::vector<ViewResult>& r,
            bool verbose)
{
    const int n = c.board.corner_count();
    int in_view = 0, target = 0, found = 0, other = 0, over = 0;
    std::vector<double> du, dv, len;
    for (size_t v = 0; v < r.size(); ++v) {
        const int seen = int(s.observations.views[v].corners.size());
        const bool sixty = 10 * seen >= 6 * n;
        const bool must = c.board.kind == axcam::BoardSpec::Charuco ? sixty : seen == n;
        in_view += sixty;
        target += must;
        (must ? found : other) += r[v].found;
        if (must && !r[v].found && verbose)
            std::printf("  missed %s (%d of %d corners in view): %s\n", s.observations.views[v].name.c_str(), seen, n,
                        r[v].reason.c_str());
        for (const axcam::CornerError& e : r[v].errors) {
            du.push_back(std::fabs(e.du));
            dv.push_back(std::fabs(e.dv));
            len.push_back(e.norm());
            over += e.norm() > 0.5;
        }
    }
    const char* kind = c.board.kind == axcam::BoardSpec::Charuco ? "charuco" : "checkerboard";
    std::printf("%-19s %-12s %5zu %7d %6d %5d+%-3d %7zu %6.3f %6.3f %6.3f %6.3f %5d\n", lens.c_str(), kind, r.size(),
                in_view, target, found, other, len.size(), quantile(du, 0.5), quantile(dv, 0.5), quantile(len, 0.99),
                quantile(len, 1.0), over);
}

Args parse_args(int argc, char** argv)
{
    Args a;
    for (int i = 1; i < argc; ++i) {
        const std::string s = argv[i];
        const bool has_value = i + 1 < argc;
        if (s == "--views" && has_value) a.views = std::atoi(argv[++i]);
        else if (s == "--lens" && has_value) a.lens = argv[++i];
        else if (s == "--kind" && has_value) a.kind = argv[++i];
        else if (s == "-v") a.verbose = true;
        else throw std::invalid_argument("usage: detect_accuracy [--views N] [--lens NAME] [--kind KIND] [-v]");
    }
    if (a.views < 1) throw std::invalid_argument("--views must be >= 1");
    if (!a.kind.empty() && a.kind != "checkerboard" && a.kind != "charuco")
        throw std::invalid_argument("--kind: checkerboard or charuco");
    return a;
}

}  // namespace

int main(int argc, char** argv)
{
    std::setvbuf(stdout, nullptr, _IOLBF, 0);
    try {
        const Args a = parse_args(argc, argv);
        std::printf("detect_accuracy: detect_view, default options, %d views per session, seed 1\n", a.views);
        std::printf("%-19s %-12s %5s %7s %6s %9s %7s %6s %6s %6s %6s %5s\n", "lens", "board", "views", "in view",
                    "target", "found", "corners", "|du|", "|dv|", "p99", "max", ">0.5");
        for (const std::string& lens : axcam::truth_lens_names()) {
            if (!a.lens.empty() && lens != a.lens) continue;
            for (const char* kind : {"checkerboard", "charuco"}) {
                if (!a.kind.empty() && a.kind != kind) continue;
                const Case c = make_case(lens, kind, a.views);
                const axcam::SynthResult s = axcam::synthesize(c.synth);
                std::vector<axcam::Image> images;
                {
                    const axcam::ChartRenderer renderer(axcam::chart_camera(s.truth.lens), c.board);
                    for (size_t v = 0; v < s.truth.poses.size(); ++v) {
                        axcam::ChartRenderOptions ro = c.formation;
                        ro.seed = c.formation.seed ^ uint64_t(v);  // as render_session does
                        images.push_back(renderer.render(s.truth.poses[v], ro));
                    }
                }
                cv::setNumThreads(1);
                const std::vector<ViewResult> r = detect_all(images, c, s);
                report(lens, c, s, r, a.verbose);
            }
        }
        std::printf("(in view: >= 60 %% of the corners; target: checkerboards wholly in view, ChArUco >= 60 %%; "
                    "found: targets + others; errors in px against the exact pixels)\n");
    } catch (const std::exception& e) {
        std::fprintf(stderr, "detect_accuracy: %s\n", e.what());
        return 1;
    }
    return 0;
}
