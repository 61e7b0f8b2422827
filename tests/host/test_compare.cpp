// test_compare.cpp — `calibrate --compare`: leave-views-out cross-validation
// picks the non-central model on the shifted lens and finds nothing to gain
// from the shift on the central lens.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include <unistd.h>

#include <filesystem>

#include "axcam.h"
#include "vision/board.hpp"
#include "calib/compare.hpp"
#include "calib/model_selection.hpp"
#include "vision/detect.hpp"
#include "io/json_io.hpp"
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

std::vector<RowResult> compare_on(const std::string& lens)
{
    SynthOptions o;
    o.lens = lens;
    o.seed = 1;
    const SynthResult s = synthesize(o);
    const auto rows = compare_models(s.observations, default_model_rows(), 5);
    for (const auto& r : rows)
        std::printf("  %-8s %-20s %2d params  fit %.4f px  held-out %.4f px (%d corners)%s\n", lens.c_str(),
                    r.label.c_str(), r.parameters, r.fit_rms_px, r.heldout_rms_px, r.heldout_corners,
                    r.error.c_str());
    return rows;
}

const RowResult& row(const std::vector<RowResult>& rows, const char* label)
{
    for (const auto& r : rows)
        if (r.label == label) return r;
    std::printf("no row %s\n", label);
    std::abort();
}

void test_shifted_lens(void**)
{
    const auto rows = compare_on("fisheye185");
    for (const auto& r : rows) {
        assert_true(r.error.empty());
        assert_int_equal(r.folds_failed, 0);
        assert_true(r.heldout_corners > 3000);
        // held out is never better than fitted by more than noise allows
        assert_true(r.heldout_rms_px > 0.95 * r.fit_rms_px);
    }
    const RowResult &nc = row(rows, "noncentral 6+2"), &c6 = row(rows, "central 6");
    // measured 0.419 vs 0.638 px; 0.3 px noise alone gives 0.42 px
    assert_true(nc.heldout_rms_px < 0.45);
    assert_true(c6.heldout_rms_px > 1.3 * nc.heldout_rms_px);
    for (const auto& r : rows) assert_true(r.heldout_rms_px >= nc.heldout_rms_px);
}

void test_central_lens(void**)
{
    const auto rows = compare_on("fisheye185-central");
    const RowResult &nc = row(rows, "noncentral 6+2"), &c6 = row(rows, "central 6");
    // the shift terms buy nothing on a lens without a shift
    assert_true(std::fabs(nc.heldout_rms_px - c6.heldout_rms_px) < 0.01);
    assert_true(c6.heldout_rms_px < 0.45);
}

// The real Fisheye2 set (../shared/data, skipped when absent): every model
// row predicts held-out views better than OCamCalib's own calibration of
// this camera does with its poses re-fitted.
void test_real_images(void**)
{
    // skip() leaves by longjmp: decide before any C++ object owns memory
    static const char kData[] = AXC_TEST_SOURCE_DIR "/../../shared/data/ocam-fisheye2";
    if (access(AXC_TEST_SOURCE_DIR "/../../shared/data/ocam-fisheye2/Fisheye2_1.jpg", R_OK) != 0) {
        std::printf("  skipped: %s is absent (the real images are not part of the repository)\n", kData);
        skip();
    }
    const std::string data = kData;
    std::vector<std::string> images;
    for (int i = 1; i <= 16; ++i) images.push_back(data + "/Fisheye2_" + std::to_string(i) + ".jpg");
    const Detection d = detect_images(images, parse_board("checkerboard:6x8:0.117"));
    assert_true(d.observations.views.size() >= 14);
    axc_params ocam;
    const std::string text = read_text_file(data + "/ocamcalib_calib_results.txt");
    assert_int_equal(axc_params_from_ocamcalib(&ocam, text.data(), text.size()), AXC_OK);
    const RowResult ref = fixed_camera_row(d.observations, ocam, "OCamCalib");
    std::printf("  OCamCalib's calibration, poses re-fitted: %.4f px over %d corners\n", ref.heldout_rms_px,
                ref.heldout_corners);
    assert_int_equal(ref.folds_failed, 0);
    const auto rows = compare_models(d.observations, default_model_rows(), 5);
    double best = HUGE_VAL;
    for (const auto& r : rows) {
        std::printf("  %-20s fit %.4f px, held-out %.4f px\n", r.label.c_str(), r.fit_rms_px, r.heldout_rms_px);
        assert_true(r.error.empty());
        assert_true(r.heldout_rms_px < ref.heldout_rms_px);  // measured 0.094-0.123 vs 0.271
        best = std::min(best, r.heldout_rms_px);
    }
    // The default (the model search) picks a model within 2 % of the best row.
    const ModelSelection m = select_model(d.observations, SelectionOptions());
    const ScoredCandidate& c = m.table[m.chosen];
    std::printf("  model search: %s, held-out %.4f px (best --compare row %.4f px), %zu candidates, %.1f s\n",
                c.label.c_str(), c.heldout_rms_px, best, m.table.size(), m.seconds);
    assert_int_equal(c.folds_failed, 0);
    assert_true(c.heldout_rms_px <= 1.02 * best);
}

void test_too_few_views(void**)
{
    Observations o;
    o.image_width = 100;
    o.image_height = 100;
    o.views.resize(4);
    bool threw = false;
    try {
        compare_models(o, default_model_rows(), 5);
    } catch (const std::runtime_error& e) {
        (void)e;
        threw = true;
    }
    assert_true(threw);
}

}  // namespace

int main()
{
    const CMUnitTest tests[] = {
        cmocka_unit_test(test_shifted_lens),
        cmocka_unit_test(test_central_lens),
        cmocka_unit_test(test_real_images),
        cmocka_unit_test(test_too_few_views),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
