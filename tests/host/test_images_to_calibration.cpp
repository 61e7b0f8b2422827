// test_images_to_calibration.cpp — the whole path a user takes, on rendered
// images with ground truth: render a session through the true (non-central)
// lens, detect the ChArUco corners, calibrate, evaluate. The result must be
// within 2x of a calibration from exact corner positions with noise of the
// size the detector itself makes.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <utility>

#include "vision/board.hpp"
#include "calib/calibrate.hpp"
#include "vision/detect.hpp"
#include "report/eval.hpp"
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

using namespace axcam;

namespace {

void test_rendered_session(void**)
{
    const std::string dir = "/tmp/axcam-images-test-" + std::to_string(getpid());
    std::filesystem::remove_all(dir);
    SynthOptions so;
    so.seed = 1;
    so.noise_px = 0;  // exact corner pixels of every view, to measure the detector
    const SynthResult exact = synthesize(so);
    const BoardSpec board = parse_board("charuco:14x10:0.04");
    std::vector<std::string> images;
    render_session(exact, board, ChartRenderOptions{}, dir, &images);
    assert_int_equal(images.size(), 36);

    const Detection d = detect_images(images, board);
    int used = 0;
    for (const auto& s : d.status) used += s.used;
    std::printf("  detection: %d of %zu images\n", used, images.size());
    assert_true(used >= 34);  // measured 35 of 36

    // detector error: detected corner against the exact pixel of the same corner
    double sum_sq = 0;
    int n = 0;
    for (const View& v : d.observations.views) {
        const View* truth = nullptr;
        for (const View& t : exact.observations.views)
            if (t.name == v.name) truth = &t;
        assert_non_null(truth);
        std::map<std::pair<long, long>, const Corner*> by_xy;
        for (const Corner& c : truth->corners) by_xy[{std::lround(c.X * 1e6), std::lround(c.Y * 1e6)}] = &c;
        for (const Corner& c : v.corners) {
            const auto it = by_xy.find({std::lround(c.X * 1e6), std::lround(c.Y * 1e6)});
            if (it == by_xy.end()) continue;  // a corner the truth dropped (noise-free visibility rule)
            sum_sq += std::pow(c.u - it->second->u, 2) + std::pow(c.v - it->second->v, 2);
            ++n;
        }
    }
    const double sigma = std::sqrt(sum_sq / (2.0 * n));
    std::printf("  detector error: %.4f px per axis over %d corners\n", sigma, n);
    assert_true(n > 3000);
    assert_true(sigma < 0.15);

    // poses of the detected views, in the detection's view order, for evaluate()
    Truth truth = exact.truth;
    truth.poses.clear();
    for (const View& v : d.observations.views)
        for (size_t j = 0; j < exact.observations.views.size(); ++j)
            if (exact.observations.views[j].name == v.name) truth.poses.push_back(exact.truth.poses[j]);

    // No outlier removal: the corner model leaves no corner of a grazing view
    // a pixel or two off (cornerSubPix did; this test needed --outliers 0.6).
    CalibrationOptions co;
    co.outlier_px = 0;
    const CalibrationResult from_images = calibrate(d.observations, co);
    const Evaluation e_images = evaluate(from_images.params, truth, d.observations, from_images.poses);

    so.noise_px = sigma;
    const SynthResult noisy = synthesize(so);
    const CalibrationResult from_corners = calibrate(noisy.observations, co);
    const Evaluation e_corners = evaluate(from_corners.params, noisy.truth, noisy.observations, from_corners.poses);

    std::printf("  from images : rms %.3f px, true corners %.3f / %.3f px, directions <= 85 deg %.3f / %.3f px\n",
                from_images.rms_px, e_images.true_pose_px.mean, e_images.true_pose_px.max,
                e_images.directions_85deg_px.mean, e_images.directions_85deg_px.max);
    std::printf("  from corners: rms %.3f px, true corners %.3f / %.3f px, directions <= 85 deg %.3f / %.3f px\n",
                from_corners.rms_px, e_corners.true_pose_px.mean, e_corners.true_pose_px.max,
                e_corners.directions_85deg_px.mean, e_corners.directions_85deg_px.max);
    assert_true(e_images.true_pose_px.mean < 2 * e_corners.true_pose_px.mean);
    assert_true(e_images.directions_85deg_px.mean < 2 * e_corners.directions_85deg_px.mean);
    assert_true(e_images.directions_85deg_px.max < 2 * e_corners.directions_85deg_px.max);
    std::filesystem::remove_all(dir);
}

}  // namespace

int main()
{
    const CMUnitTest tests[] = {cmocka_unit_test(test_rendered_session)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
