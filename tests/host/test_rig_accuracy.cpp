// The figures a rig's calibration must reach (docs/rig.md, docs/measurements.md
// "Rigs"): on a simulated ring of six fisheyes with 0.3 px of corner noise,
//   - the array test (Tezaur et al. Table 2) with the calibrated cameras is
//     within 1.25x of the same test with the true cameras (the floor: what the
//     noise alone costs), average and 90th percentile, and loses no prediction;
//   - the same data calibrated with the central model is at least 2.5x worse
//     on average;
//   - the camera poses' errors against the truth agree with their reported
//     standard deviations: the RMS of the actual errors over the RMS of the
//     predicted ones in [0.7, 1.4], over seeds.
// CI runs two seeds; AXCAM_RIG_SEEDS=N runs N (docs/measurements.md).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "calib/rig_calibration.hpp"
#include "report/rig_eval.hpp"
#include "sim/rig_synth.hpp"

#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}

using namespace axcam;

namespace {

RigSynthResult ring_of_six(uint64_t seed)
{
    RigSynthOptions o;
    o.cameras = 6;
    o.view.noise_px = 0.3;
    o.view.seed = seed;
    o.view.test_points_per_depth = 1;  // the rig test does not use them
    return synthesize_rig(o);
}

RigResult calibrate(const RigSynthResult& rig, ModelKind model)
{
    std::vector<std::string> files;
    std::vector<Observations> obs;
    for (const RigCameraSession& c : rig.cameras) {
        files.push_back(c.name);
        obs.push_back(c.session.observations);
    }
    RigOptions o;
    o.calibration.model = model;
    o.calibration.progress = false;
    return calibrate_rig(files, obs, o);
}

std::vector<Observations> test_observations(const RigSynthResult& rig)
{
    std::vector<Observations> test;
    for (const RigCameraSession& c : rig.cameras) test.push_back(c.test_observations);
    return test;
}

ArrayTest calibrated_array_test(const RigSynthResult& rig, const RigResult& r)
{
    std::vector<std::unique_ptr<CalibratedCamera>> own;
    std::vector<const ArrayCamera*> cams;
    for (const RigCameraResult& c : r.cameras) {
        own.push_back(std::make_unique<CalibratedCamera>(c.array.params));
        cams.push_back(own.back().get());
    }
    return array_test(cams, test_observations(rig), rig.truth.neighbours);
}

ArrayTest floor_array_test(const RigSynthResult& rig)
{
    std::vector<std::unique_ptr<TrueCamera>> own;
    std::vector<const ArrayCamera*> cams;
    for (size_t k = 0; k < rig.cameras.size(); ++k) {
        own.push_back(std::make_unique<TrueCamera>(rig.cameras[k].session.truth.lens, rig.truth.cameras[k].pose));
        cams.push_back(own.back().get());
    }
    return array_test(cams, test_observations(rig), rig.truth.neighbours);
}

void print(const char* what, const PredictionErrors& e)
{
    std::printf("  %-22s average %.3f px, p90 %.3f px, max %.3f px, %d predictions, %d lost\n", what, e.px.mean,
                e.px.p90, e.px.max, e.px.count, e.lost());
}

int seeds()
{
    const char* s = std::getenv("AXCAM_RIG_SEEDS");
    const int n = s ? std::atoi(s) : 2;
    return n >= 1 ? n : 2;
}

// Sums over cameras (the rig frame's excluded: its pose is fixed) of squared
// actual and predicted errors: rotation (deg) and translation (mm).
struct Consistency {
    double rot_actual = 0, rot_predicted = 0, trans_actual = 0, trans_predicted = 0;
    void add(const RigSynthResult& rig, const RigResult& r)
    {
        std::vector<Pose> fitted, truth;
        for (size_t k = 0; k < r.cameras.size(); ++k) {
            fitted.push_back(r.cameras[k].pose);
            truth.push_back(rig.truth.cameras[k].pose);
        }
        const RigPoseErrors e = rig_pose_errors(fitted, truth, r.rig_frame);
        for (size_t k = 0; k < r.cameras.size(); ++k) {
            if (int(k) == r.rig_frame) continue;
            const double* sr = r.cameras[k].rotation_stddev_deg;
            const double* st = r.cameras[k].translation_stddev_mm;
            rot_actual += e.rotation_deg[k] * e.rotation_deg[k];
            trans_actual += e.translation_mm[k] * e.translation_mm[k];
            rot_predicted += sr[0] * sr[0] + sr[1] * sr[1] + sr[2] * sr[2];
            trans_predicted += st[0] * st[0] + st[1] * st[1] + st[2] * st[2];
        }
    }
};

void test_ring_of_six(void**)
{
    Consistency poses;
    const int n = seeds();
    for (int s = 0; s < n; ++s) {
        const uint64_t seed = 11 + uint64_t(s);
        const RigSynthResult rig = ring_of_six(seed);
        const RigResult noncentral = calibrate(rig, ModelKind::noncentral);
        poses.add(rig, noncentral);
        if (s > 0) continue;  // the prediction figures on the first seed (each run is ~2800 predictions)
        const ArrayTest fitted = calibrated_array_test(rig, noncentral), floor = floor_array_test(rig);
        const ArrayTest central = calibrated_array_test(rig, calibrate(rig, ModelKind::central));
        std::printf("  seed %llu:\n", (unsigned long long)seed);
        print("true cameras (floor)", floor.all);
        print("non-central 6+2", fitted.all);
        print("central 6", central.all);
        assert_true(fitted.all.px.count > 1000);
        assert_int_equal(fitted.all.lost(), 0);
        assert_true(fitted.all.px.mean <= 1.25 * floor.all.px.mean);
        assert_true(fitted.all.px.p90 <= 1.25 * floor.all.px.p90);
        assert_true(central.all.px.mean >= 2.5 * fitted.all.px.mean);
    }
    const double rot = std::sqrt(poses.rot_actual / poses.rot_predicted),
                 trans = std::sqrt(poses.trans_actual / poses.trans_predicted);
    std::printf("  camera poses over %d seed(s): actual / predicted error, rotation %.2f, translation %.2f\n", n, rot,
                trans);
    assert_true(rot >= 0.7 && rot <= 1.4);
    assert_true(trans >= 0.7 && trans <= 1.4);
}

}  // namespace

int main()
{
    const CMUnitTest tests[] = {cmocka_unit_test(test_ring_of_six)};
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
