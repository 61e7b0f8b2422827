// test_detect_accuracy.cpp — the detection figures, asserted on
// rendered sessions with exact ground truth (sim/detection_trial.hpp, the
// same trial `make detect-accuracy` prints): every board that must be found
// is found (a plain checkerboard wholly in view, a ChArUco board with >= 60 %
// of its corners in view; ChArUco at 752x480: 90 %, see below), the corners' error against the exact pixels is at
// most 0.05 px per axis at the median and no corner is more than 0.5 px off.
// Cases: the 190 deg lens on a 752x480 sensor with the hard image formation
// (blur 0.6..1.5 px, noise, JPEG 70), and the 185 deg 2448x2048 fisheye.
// More views than CI's: AXCAM_DETECT_VIEWS=N.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "sim/detection_trial.hpp"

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

int views(int ci_default)
{
    const char* e = std::getenv("AXCAM_DETECT_VIEWS");
    return e && std::atoi(e) > 0 ? std::atoi(e) : ci_default;
}

// found_fraction: the share of the targets that must be found (1: all).
void check(const std::string& lens, const std::string& kind, int n_views, double found_fraction = 1)
{
    const DetectionCase c = detection_case(lens, kind, n_views);
    const std::vector<ViewOutcome> r = run_detection_trial(c);
    const TrialSummary t = summarize(r);
    std::printf("  %s %s: %d views, %d targets, %d found (+%d others), %zu corners, |du| %.3f |dv| %.3f px median, "
                "p99 %.3f, max %.3f px, %d over 0.5 px\n",
                lens.c_str(), kind.c_str(), t.views, t.targets, t.targets_found, t.others_found, t.corners,
                t.median_du, t.median_dv, t.p99, t.max, t.over_half_px);
    for (const ViewOutcome& o : r)
        if (o.target && !o.found) std::printf("  missed %s (%d corners in view): %s\n", o.name.c_str(), o.in_view,
                                              o.reason.c_str());
    assert_true(t.targets >= n_views / 4);  // the trial has something to judge
    assert_true(t.targets_found >= found_fraction * t.targets);
    assert_true(t.corners > 0);
    assert_true(t.median_du <= 0.05);
    assert_true(t.median_dv <= 0.05);
    assert_int_equal(t.over_half_px, 0);
}

void test_vga190_checkerboard(void**) { check("fisheye190-vga", "checkerboard", views(36)); }
// Not all: on 2 of the 29 boards in view fewer than two markers can be read
// at 752x480 (bits of 2-3 px under 1.5 px blur and JPEG), and a corner's
// label needs two markers that agree (docs/detection.md); 27 are found.
void test_vga190_charuco(void**) { check("fisheye190-vga", "charuco", views(36), 0.9); }
void test_fisheye185_checkerboard(void**) { check("fisheye185", "checkerboard", views(6)); }
void test_fisheye185_charuco(void**) { check("fisheye185", "charuco", views(6)); }

}  // namespace

int main()
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_vga190_checkerboard),
        cmocka_unit_test(test_vga190_charuco),
        cmocka_unit_test(test_fisheye185_checkerboard),
        cmocka_unit_test(test_fisheye185_charuco),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
