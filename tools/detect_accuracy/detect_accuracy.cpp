// tools/detect_accuracy/detect_accuracy.cpp — how well axcam::detect_view
// finds rendered charts, against the exact pixels. `make detect-accuracy`
// (tools/detect_accuracy/detect_accuracy.mk) builds and runs it.
//
// For every synthetic lens and both board kinds (plain checkerboard, ChArUco)
// it runs the detection trial of sim/detection_trial.hpp (a rendered session
// with exact ground truth, detect_view with its default options) and prints
// per lens and board:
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
//   detect_accuracy [--views N] [--seed S] [--lens NAME] [--kind checkerboard|charuco] [-v]
// --views: views per session (default 36); --seed: the sessions' seed (1);
// -v: a line per target missed.
// Detection runs on all cores, one view per thread (OpenCV single-threaded).
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/detection_trial.hpp"
#include "sim/truth_lens.hpp"

namespace {

struct Args {
    int views = 36;
    unsigned long long seed = 1;
    std::string lens, kind;  // empty: all
    bool verbose = false;
};

void report(const std::string& lens, const axcam::DetectionCase& c, const std::vector<axcam::ViewOutcome>& r,
            bool verbose)
{
    if (verbose)
        for (const axcam::ViewOutcome& o : r)
            if (o.target && !o.found)
                std::printf("  missed %s (%d of %d corners in view): %s\n", o.name.c_str(), o.in_view,
                            c.board.corner_count(), o.reason.c_str());
    const axcam::TrialSummary t = axcam::summarize(r);
    const char* kind = c.board.kind == axcam::BoardSpec::Charuco ? "charuco" : "checkerboard";
    std::printf("%-19s %-12s %5d %7d %6d %5d+%-3d %7zu %6.3f %6.3f %6.3f %6.3f %5d\n", lens.c_str(), kind, t.views,
                t.in_view60, t.targets, t.targets_found, t.others_found, t.corners, t.median_du, t.median_dv, t.p99,
                t.max, t.over_half_px);
}

Args parse_args(int argc, char** argv)
{
    Args a;
    for (int i = 1; i < argc; ++i) {
        const std::string s = argv[i];
        const bool has_value = i + 1 < argc;
        if (s == "--views" && has_value) a.views = std::atoi(argv[++i]);
        else if (s == "--lens" && has_value) a.lens = argv[++i];
        else if (s == "--seed" && has_value) a.seed = std::strtoull(argv[++i], nullptr, 10);
        else if (s == "--kind" && has_value) a.kind = argv[++i];
        else if (s == "-v") a.verbose = true;
        else throw std::invalid_argument("usage: detect_accuracy [--views N] [--seed S] [--lens NAME] [--kind KIND] [-v]");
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
        std::printf("detect_accuracy: detect_view, default options, %d views per session, seed %llu\n", a.views, a.seed);
        std::printf("%-19s %-12s %5s %7s %6s %9s %7s %6s %6s %6s %6s %5s\n", "lens", "board", "views", "in view",
                    "target", "found", "corners", "|du|", "|dv|", "p99", "max", ">0.5");
        for (const std::string& lens : axcam::truth_lens_names()) {
            if (!a.lens.empty() && lens != a.lens) continue;
            for (const char* kind : {"checkerboard", "charuco"}) {
                if (!a.kind.empty() && a.kind != kind) continue;
                axcam::DetectionCase c = axcam::detection_case(lens, kind, a.views);
                c.synth.seed = a.seed;
                report(lens, c, axcam::run_detection_trial(c), a.verbose);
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
