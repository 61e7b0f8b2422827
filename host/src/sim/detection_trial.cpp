// detection_trial.cpp — see detection_trial.hpp.
#include "sim/detection_trial.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>

#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>

#include "sim/chart_camera.hpp"
#include "sim/truth_lens.hpp"

namespace axcam {

DetectionCase detection_case(const std::string& lens, const std::string& kind, int views)
{
    DetectionCase c;
    c.synth.lens = lens;
    c.synth.views = views;
    c.synth.noise_px = 0;
    c.synth.heldout_views = 0;
    c.synth.test_points_per_depth = 0;
    std::string markers;  // ChArUco: the default markers (0.7 square, DICT_5X5_1000)
    if (lens == "fisheye190-vga") {
        const bool charuco = kind == "charuco";
        c.synth.board_cols = 6;
        c.synth.board_rows = 7;
        c.synth.square_m = charuco ? 0.117 : 0.06;
        if (charuco) markers = ":0.088:DICT_4X4_50";
        c.formation.blur_max_sigma_px = 1.5;
        c.formation.noise_sigma = 3;
        c.formation.jpeg_quality = 70;
    }
    c.board = parse_board(kind + ":" + std::to_string(c.synth.board_cols) + "x" + std::to_string(c.synth.board_rows) +
                          ":" + std::to_string(c.synth.square_m) + markers);
    return c;
}

namespace {

std::vector<Image> render_views(const DetectionCase& c, const SynthResult& s)
{
    const ChartRenderer renderer(chart_camera(s.truth.lens), c.board);
    std::vector<Image> images;
    for (size_t v = 0; v < s.truth.poses.size(); ++v) {
        ChartRenderOptions ro = c.formation;
        ro.seed = c.formation.seed ^ uint64_t(v);  // as render_session does
        images.push_back(renderer.render(s.truth.poses[v], ro));
    }
    return images;
}

bool must_be_found(const BoardSpec& board, int in_view)
{
    const int n = board.corner_count();
    return board.kind == BoardSpec::Checkerboard ? in_view == n : 10 * in_view >= 6 * n;
}

double quantile(std::vector<double> v, double q)
{
    if (v.empty()) return NAN;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, size_t(q * double(v.size())))];
}

}  // namespace

std::vector<ViewOutcome> run_detection_trial(const DetectionCase& c, const DetectOptions& options, int threads)
{
    const SynthResult s = synthesize(c.synth);
    const std::vector<Image> images = render_views(c, s);
    const TruthModel truth(s.truth.lens);
    std::vector<ViewOutcome> out(images.size());
    std::atomic<size_t> next{0};
    auto work = [&] {
        for (size_t v; (v = next++) < images.size();) {
            const Image& img = images[v];
            ViewOutcome& o = out[v];
            o.name = s.observations.views[v].name;
            o.in_view = int(s.observations.views[v].corners.size());
            o.target = must_be_found(c.board, o.in_view);
            o.in_view60 = 10 * o.in_view >= 6 * c.board.corner_count();
            const cv::Mat grey(int(img.height), int(img.width), CV_8UC1, const_cast<uint8_t*>(img.pixels.data()));
            std::vector<Corner> corners;
            o.found = detect_view(grey, c.board, options, corners, o.reason);
            if (o.found) o.errors = corner_errors(truth, s.truth.poses[v], c.board, corners);
        }
    };
    const int saved = cv::getNumThreads();
    cv::setNumThreads(1);
    const unsigned n = threads > 0 ? unsigned(threads) : std::max(1u, std::thread::hardware_concurrency());
    std::vector<std::thread> pool;
    for (unsigned t = 0; t < n; ++t) pool.emplace_back(work);
    for (std::thread& t : pool) t.join();
    cv::setNumThreads(saved);
    return out;
}

TrialSummary summarize(const std::vector<ViewOutcome>& outcomes)
{
    TrialSummary t;
    std::vector<double> du, dv, len;
    for (const ViewOutcome& o : outcomes) {
        ++t.views;
        t.in_view60 += o.in_view60;
        t.targets += o.target;
        (o.target ? t.targets_found : t.others_found) += o.found;
        for (const CornerError& e : o.errors) {
            du.push_back(std::fabs(e.du));
            dv.push_back(std::fabs(e.dv));
            len.push_back(e.norm());
            t.over_half_px += e.norm() > 0.5;
        }
    }
    t.corners = len.size();
    t.median_du = quantile(du, 0.5);
    t.median_dv = quantile(dv, 0.5);
    t.p99 = quantile(len, 0.99);
    t.max = quantile(len, 1.0);
    return t;
}

}  // namespace axcam
