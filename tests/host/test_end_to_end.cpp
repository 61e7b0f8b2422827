// test_end_to_end.cpp — synth -> calibrate -> eval on the 185-degree lens with
// a 10 mm viewpoint shift (ground truth outside the fitted family): the
// non-central model recovers the truth; central models show their bias.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "calibrate.hpp"
#include "eval.hpp"
#include "synth.hpp"

// CMocka last: its macros (fail, ...) clash with the C++ library.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}
#include "support/host_asserts.hpp"

using namespace axcam;

namespace {

struct Fit {
    CalibrationResult result;
    Evaluation eval;
};

Fit fit(const SynthResult& s, const std::string& model, int dist, int shift, const std::string& sensor = "homography")
{
    CalibrationOptions o;
    o.model = model;
    o.sensor = sensor;
    o.dist_params = dist;
    o.shift_params = shift;
    Fit f{calibrate(s.observations, o), {}};
    f.eval = evaluate(f.result.params, s.truth, s.observations, f.result.poses);
    std::printf("  %-10s %d+%d: rms %.3f px, principal point %.3f px, true corners %.3f / %.3f px, "
                "directions <= 85 deg %.3f / %.3f px, 0.3 m %.3f px, held-out %.3f px (true lens %.3f)\n",
                model.c_str(), dist, shift, f.result.rms_px, f.eval.principal_point_px,
                f.eval.true_pose_px.mean, f.eval.true_pose_px.max, f.eval.directions_85deg_px.mean,
                f.eval.directions_85deg_px.max, f.eval.prediction[0].error_px.mean, f.eval.heldout_refit_px.mean,
                f.eval.heldout_refit_truth_px.mean);
    return f;
}

SynthResult session(uint64_t seed)
{
    SynthOptions o;
    o.lens = "fisheye185";
    o.views = 36;
    o.noise_px = 0.3;
    o.seed = seed;
    return synthesize(o);
}

// Seed 1: measured 0.20 / 0.34 px on true corners, 0.20 / 0.30 px on
// directions within 85 deg; the limits leave a little room.
void test_noncentral_recovers_truth(void**)
{
    const SynthResult s = session(1);
    const Fit nc = fit(s, "noncentral", 6, 2);
    assert_true(nc.result.rms_px < 0.45);  // noise alone: 0.3 * sqrt(2) = 0.42 px
    assert_true(nc.eval.principal_point_px < 0.3);
    assert_true(nc.eval.true_pose_px.mean < 0.25);
    assert_true(nc.eval.true_pose_px.max < 0.45);
    assert_true(nc.eval.directions_85deg_px.max < 0.4);
    assert_int_equal(nc.eval.true_pose_px.failed, 0);
    for (const DepthStats& d : nc.eval.prediction) assert_true(d.error_px.mean < 0.3);
}

// Ten seeds, linear initialisation alone every time: the non-central fit stays
// within 0.45 / 1.0 px on true corners (measured worst 0.40 / 0.86) and every
// central fit is at least 10x worse (measured 13x at least). Under the
// sanitizers three seeds.
void test_ten_seeds(void**)
{
    for (uint64_t seed = 1; seed <= (kSanitizerBuild ? 3u : 10u); ++seed) {
        std::printf("  seed %d\n", int(seed));
        const SynthResult s = session(seed);
        const Fit nc = fit(s, "noncentral", 6, 2);
        const Fit c6 = fit(s, "central", 6, 0);
        assert_true(nc.eval.true_pose_px.mean < 0.45);
        assert_true(nc.eval.true_pose_px.max < 1.0);
        assert_true(c6.eval.true_pose_px.mean > 10 * nc.eval.true_pose_px.mean);
    }
}

// The paper's warning: central fits reach almost the same RMS, yet their
// predictions are an order of magnitude worse.
void test_central_models_show_their_bias(void**)
{
    const SynthResult s = session(1);
    const Fit nc = fit(s, "noncentral", 6, 2);
    const Fit c6 = fit(s, "central", 6, 0);
    const Fit oc = fit(s, "ocam", 4, 0);
    assert_true(c6.result.rms_px < 1.5 * nc.result.rms_px);
    assert_true(c6.eval.true_pose_px.mean > 10 * nc.eval.true_pose_px.mean);
    assert_true(oc.eval.true_pose_px.mean > 10 * nc.eval.true_pose_px.mean);
    assert_true(c6.eval.prediction[0].error_px.mean > 10 * nc.eval.prediction[0].error_px.mean);
}

// Held-out views, poses re-fitted (mrcal's measure): the true lens itself
// gives the noise floor of a 6-parameter pose fit from ~110 corners at
// 0.3 px (measured 0.054 px on seed 1). The 6 + 2 fit is 19 % above it (the
// truth is not in the model family: 6 even terms leave a model error), a
// fit with one more distortion term and the affine sensor 6 % (measured
// 1.19 and 1.06); a central fit is far off even with its poses re-fitted.
void test_heldout_views(void**)
{
    const SynthResult s = session(1);
    const Fit nc = fit(s, "noncentral", 6, 2);
    const Fit nc7 = fit(s, "noncentral", 7, 2, "affine");
    const Fit c6 = fit(s, "central", 6, 0);
    const double floor_px = nc.eval.heldout_refit_truth_px.mean;
    assert_true(floor_px > 0.03 && floor_px < 0.08);
    assert_int_equal(nc.eval.heldout_refit_px.failed, 0);
    assert_true(nc.eval.heldout_refit_px.count > 12 * 15);
    assert_true(nc.eval.heldout_refit_px.mean < 1.3 * floor_px);
    assert_true(nc7.eval.heldout_refit_px.mean < 1.1 * floor_px);
    assert_true(c6.eval.heldout_refit_px.mean > 3 * nc.eval.heldout_refit_px.mean);
}

// On the lens without a shift the shift terms change nothing that matters.
void test_shift_terms_harmless_on_central_lens(void**)
{
    SynthOptions o;
    o.lens = "fisheye185-central";
    o.seed = 1;
    const SynthResult s = synthesize(o);
    const Fit nc = fit(s, "noncentral", 6, 2);
    const Fit c6 = fit(s, "central", 6, 0);
    assert_true(c6.eval.true_pose_px.mean < 0.3);
    assert_true(std::fabs(nc.eval.true_pose_px.mean - c6.eval.true_pose_px.mean) < 0.1);
    assert_true(std::fabs(nc.result.params.viewpoint_shift.value[2]) < 2e-3);  // metres at t = 1
}

}  // namespace

int main()
{
    const CMUnitTest tests[] = {
        cmocka_unit_test(test_noncentral_recovers_truth),
        cmocka_unit_test(test_ten_seeds),
        cmocka_unit_test(test_central_models_show_their_bias),
        cmocka_unit_test(test_heldout_views),
        cmocka_unit_test(test_shift_terms_harmless_on_central_lens),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
