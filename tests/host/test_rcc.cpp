// rcc_calibrate() (Tardif et al. §IV-B, "RCC") on dense synthetic sessions
// (synthesize_dense(): what axcam decode gives, computed): the linear result
// alone against the truth — poses, and f_d of every circle against
// rho / tan(theta(rho)) of the true lens, past 90 deg too — then as the start
// of the refinement; the centre search on dense data with 0.5 px pixel noise;
// sparse corners and bad options refused. Numbers are printed; assertions keep
// a margin over what was measured (docs/rcc-calibration.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "calib/calibrate.hpp"
#include "calib/distortion_centre.hpp"
#include "report/eval.hpp"
#include "core/model_math.hpp"
#include "core/pose_fit.hpp"
#include "calib/rcc_calibration.hpp"
#include "sim/synth.hpp"
#include "sim/truth_lens.hpp"

// CMocka last: its fail() macro would break <ios>.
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

const double kPi = 3.14159265358979323846;

struct Dense {
    SynthResult session;
    Observations dense;
};

Dense dense_session(const std::string& lens, int views, uint64_t seed, double step_px, double sigma_m,
                    double pixel_noise = 0)
{
    SynthOptions o;
    o.lens = lens;
    o.views = views;
    o.seed = seed;
    o.test_points_per_depth = 0;
    o.heldout_views = 0;
    Dense d{synthesize(o), {}};
    d.dense = synthesize_dense(d.session, o, step_px, sigma_m, 0, 0, pixel_noise);
    return d;
}

double angle_deg(const Pose& p, const Pose& q)
{
    double tr = 0;
    for (int i = 0; i < 9; ++i) tr += p.R[i] * q.R[i];
    return std::acos(std::max(-1.0, std::min(1.0, 0.5 * (tr - 1)))) * 180 / kPi;
}

double distance_mm(const Pose& p, const Pose& q)
{
    return 1000 * std::sqrt(std::pow(p.t[0] - q.t[0], 2) + std::pow(p.t[1] - q.t[1], 2) + std::pow(p.t[2] - q.t[2], 2));
}

// The linear result, true distortion centre.
void central_dense(void**)
{
    const Dense d = dense_session("fisheye185-central", 8, 1, 6, 0.02e-3);
    RccOptions o;
    o.centre[0] = d.session.truth.lens.cx;
    o.centre[1] = d.session.truth.lens.cy;
    const RccResult r = rcc_calibrate(d.dense, o);
    const HbResult& c = r.circles;
    double rot = 0, tr = 0;
    int used = 0;
    for (size_t j = 0; j < c.poses.size(); ++j) {
        if (!c.view_used[j]) continue;
        rot = std::max(rot, angle_deg(c.poses[j], d.session.truth.poses[j]));
        std::printf("    %s: rotation %.4f deg, translation %.3f mm\n", d.dense.views[j].name.c_str(),
                    angle_deg(c.poses[j], d.session.truth.poses[j]), distance_mm(c.poses[j], d.session.truth.poses[j]));
        tr = std::max(tr, distance_mm(c.poses[j], d.session.truth.poses[j]));
        ++used;
    }
    const TruthModel m(d.session.truth.lens);
    double f_err = 0, theta_err = 0, theta_max = 0;
    int back_facing = 0;
    for (size_t k = 0; k < c.bin_rho.size(); ++k) {
        const double theta = m.theta_of_radius(c.bin_rho[k]);
        theta_err = std::max(theta_err, std::fabs(r.circle_theta[k] - theta));
        theta_max = std::max(theta_max, theta);
        f_err = std::max(f_err, std::fabs(c.bin_f[k] - c.bin_rho[k] / std::tan(theta)));
        back_facing += c.bin_f[k] < 0;
    }
    std::printf("  RCC linear: %d/%zu views, rotation %.4f deg, translation %.3f mm (worst); %zu circles to "
                "%.1f deg, %d past 90 deg; worst angle error %.4f mrad, f_d %.3f px; %d ellipses, %d hyperbolas\n",
                used, c.poses.size(), rot, tr, c.bin_rho.size(), theta_max * 180 / kPi, back_facing,
                1000 * theta_err, f_err, r.ellipses, r.hyperbolas);
    for (const std::string& w : c.warnings) std::printf("    %s\n", w.c_str());
    assert_true(used >= 6);
    assert_below(rot, 0.1);
    assert_below(tr, 0.5);
    assert_below(theta_err, 1e-3);
    assert_below(f_err, 2.0);
    assert_true(theta_max > kPi / 2 && back_facing > 0);  // cones past 90 deg: negative f
    assert_true(r.ellipses > 0 && r.hyperbolas > 0);       // both kinds of calibration conic

    axc_params p;
    assert_int_equal(hb_to_params(c, d.dense.image_width, d.dense.image_height, &p), AXC_OK);
    assert_int_equal(p.distortion.kind, AXC_RADIAL_TABLE);
}

// RCC + refinement with the centre searched, on 6 dense views (computed once:
// two tests use it).
const CalibrationResult& rcc_refined(const Dense& d)
{
    static const CalibrationResult r = [&d] {
        CalibrationOptions o;
        o.model = ModelKind::central;
        o.init = InitMethod::rcc;
        o.search_centre = true;
        return calibrate(d.dense, o);
    }();
    return r;
}

const Dense& calibration_session()
{
    static const Dense d = dense_session("fisheye185-central", 6, 2, 12, 0.02e-3);
    return d;
}

// RCC as the start of the refinement, the distortion centre searched.
void starts_the_refinement(void**)
{
    const Dense& d = calibration_session();
    const CalibrationResult& r = rcc_refined(d);
    const Evaluation e = evaluate(r.params, d.session.truth, d.dense, r.poses, &r.view_used);
    const double dc = std::hypot(r.linear_centre[0] - d.session.truth.lens.cx,
                                 r.linear_centre[1] - d.session.truth.lens.cy);
    std::printf("  RCC + refinement: RMS %.4f px, centre found %.3f px from the truth (%.1f s), principal point "
                "%.3f px, distortion curve %.3f / %.3f px, %.1f s\n",
                r.rms_px, dc, r.centre_search_seconds, e.principal_point_px, e.distortion_curve_px.mean,
                e.distortion_curve_px.max, r.seconds);
    assert_below(dc, 0.5);
    assert_below(e.principal_point_px, 0.5);
    assert_below(e.distortion_curve_px.max, 0.6);
}

// The distortion-centre search on dense data with sigma = 0.5 px pixel noise,
// alone and followed by the refinement (whose principal point is the final
// estimate of the centre).
void centre_search_dense_noisy(void**)
{
    std::vector<double> errors;
    double worst_refined = 0;
    const std::vector<uint64_t> seeds = kSanitizerBuild ? std::vector<uint64_t>{3} : std::vector<uint64_t>{3, 4, 5};
    for (uint64_t seed : seeds) {
        for (const char* lens : {"fisheye185", "fisheye185-central"}) {
            const Dense d = dense_session(lens, 6, seed, 16, 0, 0.5);
            const bool noncentral = std::string(lens) == "fisheye185";
            HbOptions base;
            base.noncentral = noncentral;
            const CentreSearchResult r = find_distortion_centre(d.dense, base);
            const double err = std::hypot(r.centre[0] - d.session.truth.lens.cx, r.centre[1] - d.session.truth.lens.cy);
            CalibrationOptions o;
            o.model = noncentral ? ModelKind::noncentral : ModelKind::central;
            o.init = InitMethod::hb;
            o.centre[0] = r.centre[0];
            o.centre[1] = r.centre[1];
            const CalibrationResult c = calibrate(d.dense, o);
            const Evaluation e = evaluate(c.params, d.session.truth, d.dense, c.poses, &c.view_used);
            std::printf("  %s seed %d, dense 16 px, 0.5 px noise: search %.3f px off (%d evaluations, %.1f s), "
                        "refined principal point %.3f px off\n",
                        lens, (int)seed, err, r.evaluations, r.seconds, e.principal_point_px);
            errors.push_back(err);
            worst_refined = std::max(worst_refined, e.principal_point_px);
        }
    }
    std::sort(errors.begin(), errors.end());
    assert_below(errors[errors.size() / 2], 0.5);
    assert_below(errors.back(), 1.5);
    assert_below(worst_refined, 0.5);
}

// Tardif et al.'s Table V: the camera moved to three positions 5 cm apart
// (no rotation) in front of the screen; each pose recovered with a
// calibration made from other views (RCC start + refinement), from its dense
// correspondences; distances p_ij (cm) and angles a_ij (deg) between the
// recovered camera positions against the truth.
void pose_motion_table_v(void**)
{
    const CalibrationResult& c = rcc_refined(calibration_session());

    // Three positions: the first view pose of another session, the camera then
    // moved 5 and 10 cm along its x axis (the chart moves -5, -10 cm in the
    // camera frame).
    SynthOptions so;
    so.lens = "fisheye185-central";
    so.views = 3;
    so.seed = 11;
    so.test_points_per_depth = 0;
    so.heldout_views = 0;
    SynthResult motion = synthesize(so);
    for (int i = 0; i < 3; ++i) {
        motion.truth.poses[i] = motion.truth.poses[0];
        motion.truth.poses[i].t[0] -= 0.05 * i;
    }
    const Observations dense = synthesize_dense(motion, so, 8, 0.02e-3);
    RccOptions ro;
    ro.centre[0] = c.params.centre[0];
    ro.centre[1] = c.params.centre[1];
    const RccResult start = rcc_calibrate(dense, ro);
    const Intrinsics<double> model = intrinsics_from_params(c.params);
    const Projector project = [&model](const double P[3], double uv[2]) { return project_point(model, P, uv); };
    Pose pose[3];
    for (int i = 0; i < 3; ++i) {
        assert_true(start.circles.view_used[i]);
        std::vector<Corner> thin;
        for (size_t k = 0; k < dense.views[i].corners.size(); k += 4) thin.push_back(dense.views[i].corners[k]);
        assert_true(fit_pose(thin, project, start.circles.poses[i], pose[i]));
    }
    // Camera centre in the chart frame, -R^T t; relative rotation R_i R_j^T.
    auto centre_of = [](const Pose& p, int k) {
        return -(p.R[k] * p.t[0] + p.R[3 + k] * p.t[1] + p.R[6 + k] * p.t[2]);
    };
    const int pairs[3][2] = {{0, 1}, {1, 2}, {0, 2}};
    const double truth_cm[3] = {5, 5, 10};
    std::printf("  Table V (camera moved 5 cm twice, no rotation):   p01    p12    p02 (cm)   a01    a12    a02 (deg)\n");
    std::printf("  ground truth                                   %6.3f %6.3f %6.3f      %6.3f %6.3f %6.3f\n", 5.0,
                5.0, 10.0, 0.0, 0.0, 0.0);
    double p_cm[3], a_deg[3];
    for (int k = 0; k < 3; ++k) {
        const Pose &P = pose[pairs[k][0]], &Q = pose[pairs[k][1]];
        double d2 = 0;
        for (int i = 0; i < 3; ++i) d2 += std::pow(centre_of(P, i) - centre_of(Q, i), 2);
        p_cm[k] = 100 * std::sqrt(d2);
        a_deg[k] = angle_deg(P, Q);
    }
    std::printf("  RCC + refinement (calibrated on other views)   %6.3f %6.3f %6.3f      %6.3f %6.3f %6.3f\n", p_cm[0],
                p_cm[1], p_cm[2], a_deg[0], a_deg[1], a_deg[2]);
    for (int k = 0; k < 3; ++k) {
        assert_near(p_cm[k], truth_cm[k], 0.05);  // 0.5 mm
        assert_below(a_deg[k], 0.05);
    }
}

void refused(void**)
{
    SynthOptions so;
    so.views = 6;
    so.test_points_per_depth = 0;
    so.heldout_views = 0;
    const SynthResult s = synthesize(so);
    bool thrown = false;
    try {
        rcc_calibrate(s.observations, RccOptions());
    } catch (const std::runtime_error& e) {
        thrown = std::string(e.what()).find("dense") != std::string::npos;
    }
    assert_true(thrown);
    RccOptions bad;
    bad.circle_spacing_px = 0;
    thrown = false;
    try {
        rcc_calibrate(s.observations, bad);
    } catch (const std::invalid_argument& e) {
        thrown = true;
    }
    assert_true(thrown);
    Observations nan = s.observations;
    nan.views[0].corners[0].u = NAN;
    thrown = false;
    try {
        rcc_calibrate(nan, RccOptions());
    } catch (const std::runtime_error& e) {
        thrown = std::string(e.what()).find("non-finite") != std::string::npos;
    }
    assert_true(thrown);
}

}  // namespace

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(central_dense),
        cmocka_unit_test(starts_the_refinement),
        cmocka_unit_test(centre_search_dense_noisy),
        cmocka_unit_test(pose_motion_table_v),
        cmocka_unit_test(refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
