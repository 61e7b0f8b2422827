// hb_calibrate() (Tardif et al. §III-B, "HB") on synthetic sessions from
// synthesize(): the linear result alone against the truth — poses, f(rho)
// against rho / tan(theta(rho)) of the truth lens, and the viewpoint shift
// g(rho) = shift_m(theta(rho)) — for the central and the non-central 185°
// lens, sparse corners (POLYNOMIAL) and a dense-like fine chart (DISCRETE),
// noise 0 and 0.3 px; conversions; degenerate input. The numbers are printed,
// the assertions keep a margin over what was measured (docs/hb-calibration.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "calib/calibrate.hpp"
#include "report/eval.hpp"
#include "calib/hb_calibration.hpp"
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

SynthResult session(const std::string& lens, double noise, int views = 24, int cols = 14, int rows = 10,
                    double square = 0.04)
{
    SynthOptions o;
    o.lens = lens;
    o.noise_px = noise;
    o.views = views;
    o.board_cols = cols;
    o.board_rows = rows;
    o.square_m = square;
    o.test_points_per_depth = 0;
    o.heldout_views = 0;
    o.seed = 7;
    return synthesize(o);
}

HbOptions options(bool noncentral, const TruthLens* centre_from = nullptr)
{
    HbOptions o;
    o.noncentral = noncentral;
    if (centre_from) {
        o.centre[0] = centre_from->cx;
        o.centre[1] = centre_from->cy;
    }
    return o;
}

struct Errors {
    double rot_deg = 0, rot_mean_deg = 0;  // worst and mean over used views
    double t_mm = 0, t_mean_mm = 0;
    double f_px = 0;                       // worst |f - f_true| on [0, 0.98 rho_data]
    double f_rel = 0;                      // worst |f - f_true| / f_true(0)
    double g_mm = 0;                       // worst |g - g_true| (same gauge)
    int used = 0;
};

// f of the truth at radius rho: the ray (x, y, f) has tan(theta) = rho / f, so
// f = rho / tan(theta(rho)) (negative past 90°); f(0) = d radius / d theta at 0.
double true_f(const TruthModel& m, double rho)
{
    if (rho < 1e-3) rho = 1e-3;
    return rho / std::tan(m.theta_of_radius(rho));
}

Errors measure(const HbResult& hb, const Truth& truth, double g_gauge_rho = 0, double from_rho = 0)
{
    const TruthModel m(truth.lens);
    // The gauge g(gauge_rho) = 0 puts the camera origin at z = g_off of the
    // truth's frame: t = t_true - g_off e3.
    const double g_off = hb.noncentral ? m.shift_m(m.theta_of_radius(g_gauge_rho)) : 0.0;
    Errors e;
    for (size_t j = 0; j < hb.poses.size(); ++j) {
        if (!hb.view_used[j]) continue;
        const Pose &p = hb.poses[j], &q = truth.poses[j];
        double tr = 0;
        for (int i = 0; i < 9; ++i) tr += p.R[i] * q.R[i];  // trace(P^T Q)
        const double angle = std::acos(std::max(-1.0, std::min(1.0, 0.5 * (tr - 1)))) * 180 / kPi;
        const double dt = 1000 * std::sqrt(std::pow(p.t[0] - q.t[0], 2) + std::pow(p.t[1] - q.t[1], 2) +
                                           std::pow(p.t[2] - (q.t[2] - g_off), 2));
        e.rot_deg = std::max(e.rot_deg, angle);
        e.t_mm = std::max(e.t_mm, dt);
        e.rot_mean_deg += angle;
        e.t_mean_mm += dt;
        ++e.used;
    }
    if (e.used) e.rot_mean_deg /= e.used, e.t_mean_mm /= e.used;
    const double f0 = true_f(m, 0);
    const double lo = std::max(from_rho, hb.form == HbOptions::Form::discrete ? hb.bin_rho.front() : 0.0);
    for (double rho = lo; rho <= 0.98 * hb.rho_data; rho += 2) {
        const double df = std::fabs(hb.focal_length(rho) - true_f(m, rho));
        e.f_px = std::max(e.f_px, df);
        e.f_rel = std::max(e.f_rel, df / f0);
        if (hb.noncentral) {
            const double dg = std::fabs(hb.shift(rho) - (m.shift_m(m.theta_of_radius(rho)) - g_off));
            e.g_mm = std::max(e.g_mm, 1000 * dg);
        }
    }
    return e;
}

void print(const char* what, const HbResult& hb, const Errors& e)
{
    std::printf("%-40s views %2d/%2zu  rot %.4f (mean %.4f) deg  t %.3f (mean %.3f) mm  "
                "f %.3f px (%.2e rel)  g %.3f mm  rho_data %.0f px  rms %.3g\n",
                what, e.used, hb.view_used.size(), e.rot_deg, e.rot_mean_deg, e.t_mm, e.t_mean_mm, e.f_px,
                e.f_rel, e.g_mm, hb.rho_data, hb.rms);
    for (const std::string& w : hb.warnings) std::printf("    warning: %s\n", w.c_str());
}

// HB_VERBOSE=1: f and g against the truth along the radius.
void print_curves(const HbResult& hb, const Truth& truth, double g_gauge_rho = 0)
{
    if (!std::getenv("HB_VERBOSE")) return;
    const TruthModel m(truth.lens);
    const double g_off = m.shift_m(m.theta_of_radius(g_gauge_rho));
    for (double rho = 0; rho <= hb.rho_data; rho += hb.rho_data / 20)
        std::printf("    rho %6.1f  f %9.3f  true %9.3f  g %8.3f mm  true %8.3f mm\n", rho, hb.focal_length(rho),
                    true_f(m, rho), 1000 * hb.shift(rho), 1000 * (m.shift_m(m.theta_of_radius(rho)) - g_off));
}

struct Limits {
    double rot_deg, t_mm, f_px, g_mm;
};

void check(const Errors& e, const Limits& l, int min_used)
{
    assert_above(e.used, min_used);
    assert_below(e.rot_deg, l.rot_deg);
    assert_below(e.t_mm, l.t_mm);
    assert_below(e.f_px, l.f_px);
    assert_below(e.g_mm, l.g_mm);
}

// Sparse corners, POLYNOMIAL form, distortion centre at the truth's
// principal point (what the derivation is checked on) and at the image
// centre (the default; the truth's principal point is 5.5 px away).
void run_sparse(const char* lens, bool noncentral, double noise, const Limits& given, const Limits& image)
{
    const SynthResult s = session(lens, noise);
    char what[96];
    HbResult hb = hb_calibrate(s.observations, options(noncentral, &s.truth.lens));
    Errors e = measure(hb, s.truth);
    std::snprintf(what, sizeof what, "%s %.1f px, true centre", lens, noise);
    print(what, hb, e);
    print_curves(hb, s.truth);
    check(e, given, 22);

    hb = hb_calibrate(s.observations, options(noncentral));
    e = measure(hb, s.truth);
    std::snprintf(what, sizeof what, "%s %.1f px, image centre", lens, noise);
    print(what, hb, e);
    check(e, image, 22);

    axc_params p;
    assert_int_equal(hb_to_params(hb, s.observations.image_width, s.observations.image_height, &p), AXC_OK);
    const LinearInit init = hb_to_linear_init(hb);
    assert_int_equal((int)init.distortion.size(), (int)hb.f_powers.size());
    assert_int_equal((int)init.poses.size(), (int)s.observations.views.size());
}

void central_sparse_exact(void**)
{
    run_sparse("fisheye185-central", false, 0.0, {0.01, 0.2, 2.0, 0}, {0.8, 13, 7, 0});
}

void central_sparse_noisy(void**)
{
    run_sparse("fisheye185-central", false, 0.3, {0.4, 3.0, 3.5, 0}, {0.8, 13, 7, 0});
}

void noncentral_sparse_exact(void**)
{
    run_sparse("fisheye185", true, 0.0, {0.01, 0.6, 2.0, 0.6}, {0.8, 13, 7, 1.5});
}

void noncentral_sparse_noisy(void**)
{
    run_sparse("fisheye185", true, 0.3, {0.4, 3.5, 2.0, 1.5}, {0.8, 13, 7, 1.5});
}

// Dense-like: a 60 x 40 chart of 8 mm squares, DISCRETE form, 8 px bins.
// from_rho: f and g are compared from there on (the innermost knots of the
// non-central DISCRETE form suffer the f_d - t_d ambiguity, §II-B).
void run_dense(const char* lens, bool noncentral, double noise, const Limits& l, double from_rho)
{
    const SynthResult s = session(lens, noise, 16, 60, 40, 0.008);
    HbOptions o = options(noncentral, &s.truth.lens);
    o.form = HbOptions::Form::discrete;
    o.bin_px = 8;
    o.min_bin_points = 20;
    const HbResult hb = hb_calibrate(s.observations, o);
    const Errors e = measure(hb, s.truth, hb.gauge_rho, from_rho);
    char what[96];
    std::snprintf(what, sizeof what, "%s %.1f px, dense, %zu bins", lens, noise, hb.bin_rho.size());
    print(what, hb, e);
    print_curves(hb, s.truth, hb.gauge_rho);
    // Per bin: f_d against the truth at the bin's mean radius.
    const TruthModel m(s.truth.lens);
    double worst = 0, sum = 0;
    for (size_t b = 0; b < hb.bin_rho.size(); ++b) {
        if (hb.bin_rho[b] < from_rho) {
            std::printf("    knot %.0f px: f_d %.2f, true %.2f px (not checked)\n", hb.bin_rho[b], hb.bin_f[b],
                        true_f(m, hb.bin_rho[b]));
            continue;
        }
        const double d = std::fabs(hb.bin_f[b] - true_f(m, hb.bin_rho[b]));
        worst = std::max(worst, d);
        sum += d * d;
    }
    std::printf("    per knot: worst |f_d - f| %.3f px, rms %.3f px (from %.0f px)\n", worst,
                std::sqrt(sum / (double)hb.bin_rho.size()), from_rho);
    check(e, l, 14);
    assert_below(worst, l.f_px);
    axc_params p;
    assert_int_equal(hb_to_params(hb, s.observations.image_width, s.observations.image_height, &p), AXC_OK);
    assert_int_equal(p.distortion.kind, AXC_RADIAL_TABLE);
}

void central_dense(void**) { run_dense("fisheye185-central", false, 0.3, {0.1, 0.6, 3.0, 0}, 0); }
void noncentral_dense(void**) { run_dense("fisheye185", true, 0.3, {0.15, 2.0, 3.5, 2.5}, 200); }
void noncentral_dense_exact(void**) { run_dense("fisheye185", true, 0.0, {0.01, 0.05, 0.2, 0.15}, 0); }

// A view whose chart points are collinear is skipped with a warning; fewer
// than 3 usable views throw; bad options throw invalid_argument.
void degenerate_input(void**)
{
    SynthResult s = session("fisheye185", 0.3, 6);
    View line;
    line.name = "collinear";
    for (int i = 0; i < 12; ++i) line.corners.push_back({0.01 * i, 0.02 * i, 1000.0 + 10 * i, 900.0 + 5 * i});
    s.observations.views.push_back(line);
    const HbResult hb = hb_calibrate(s.observations, options(true));
    assert_false(hb.view_used.back());
    bool warned = false;
    for (const std::string& w : hb.warnings) warned = warned || w.find("collinear") != std::string::npos;
    assert_true(warned);

    Observations few = s.observations;
    few.views.resize(2);
    bool thrown = false;
    try {
        hb_calibrate(few, options(true));
    } catch (const std::runtime_error& e) {
        thrown = std::string(e.what()).find("at least 3") != std::string::npos;
    }
    assert_true(thrown);

    HbOptions bad = options(true);
    bad.shift_powers = {0, 2};
    thrown = false;
    try {
        hb_calibrate(s.observations, bad);
    } catch (const std::invalid_argument& e) {
        thrown = true;
    }
    assert_true(thrown);
    assert_int_equal(hb_to_params(hb, 0, 0, nullptr), AXC_E_ARGUMENT);
}

}  // namespace

// HB as the linear start of the Ceres refinement (axcam calibrate --method hb):
// the refinement from it reaches the same calibration as from Tezaur's start.
void hb_starts_the_refinement(void**)
{
    SynthOptions so;
    so.seed = 3;
    so.views = 24;
    so.heldout_views = 0;
    const SynthResult s = synthesize(so);
    CalibrationOptions o;
    const CalibrationResult tezaur = calibrate(s.observations, o);
    o.init = InitMethod::hb;
    const CalibrationResult hb = calibrate(s.observations, o);
    const Evaluation e_t = evaluate(tezaur.params, s.truth, s.observations, tezaur.poses, &tezaur.view_used);
    const Evaluation e_h = evaluate(hb.params, s.truth, s.observations, hb.poses, &hb.view_used);
    std::printf("  refined from HB: RMS %.4f px, true corners %.3f / %.3f px, principal point %.3f px "
                "(from Tezaur's start: %.4f, %.3f / %.3f, %.3f)\n",
                hb.rms_px, e_h.true_pose_px.mean, e_h.true_pose_px.max, e_h.principal_point_px, tezaur.rms_px,
                e_t.true_pose_px.mean, e_t.true_pose_px.max, e_t.principal_point_px);
    assert_near(hb.rms_px, tezaur.rms_px, 1e-4);
    assert_near(e_h.true_pose_px.mean, e_t.true_pose_px.mean, 1e-3);
    assert_below(e_h.true_pose_px.mean, 0.3);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(central_sparse_exact),    cmocka_unit_test(central_sparse_noisy),
        cmocka_unit_test(noncentral_sparse_exact), cmocka_unit_test(noncentral_sparse_noisy),
        cmocka_unit_test(central_dense),           cmocka_unit_test(noncentral_dense),
        cmocka_unit_test(noncentral_dense_exact),  cmocka_unit_test(degenerate_input), cmocka_unit_test(hb_starts_the_refinement),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
