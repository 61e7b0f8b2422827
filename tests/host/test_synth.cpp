// test_synth.cpp — ground-truth lenses (truth_lens.*) and synthetic sessions
// (synth.*): exact round trips, the shift curve, determinism, noise level,
// reprojection at the true poses, partial views, test points.
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

// CMocka last: it defines macros (fail, ...) that clash with the C++ library.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}
#include "support/host_asserts.hpp"

#include "sim/synth.hpp"
#include "sim/truth_lens.hpp"

using namespace axcam;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180;


void project_corner(const TruthModel& m, const Pose& p, const Corner& c, double uv[2], bool& ok)
{
    double P[3];
    for (int i = 0; i < 3; ++i) P[i] = p.R[3 * i] * c.X + p.R[3 * i + 1] * c.Y + p.t[i];
    ok = m.project(P, false, uv);
}

// Pixel -> ray -> point at depth -> pixel, over the image circle (grid and
// rim, the rim past 90 deg), for every lens.
void test_round_trip(void**)
{
    const double depths[] = {0.1, 0.3, 1, 10, 1000, 0};  // 0: direction
    for (const std::string& name : truth_lens_names()) {
        const TruthModel m(make_truth_lens(name));
        const TruthLens& l = m.lens();
        double worst = 0;
        int count = 0;
        auto check = [&](double u, double v) {
            const double uv[2] = {u, v};
            double o[3], d[3], back[2];
            if (!m.unproject(uv, o, d)) return;
            for (double depth : depths) {
                const double P[3] = {depth ? o[0] + depth * d[0] : d[0], depth ? o[1] + depth * d[1] : d[1],
                                     depth ? o[2] + depth * d[2] : d[2]};
                if (!m.project(P, depth == 0, back))
                    fail_msg("%s: (%.3f, %.3f) at depth %g does not project", name.c_str(), u, v, depth);
                worst = std::fmax(worst, std::hypot(back[0] - u, back[1] - v));
                ++count;
            }
        };
        const double step = std::fmin(23, l.image_width / 120.0);  // as dense on a small sensor
        for (double v = 0; v < l.image_height; v += step)
            for (double u = 0; u < l.image_width; u += step) check(u, v);
        for (int k = 0; k < 720; ++k) {  // just inside the rim: the widest angles
            const double rho = 0.9999 * l.image_circle_px, a = k * kPi / 360;
            check(l.cx + rho * std::cos(a), l.cy + rho * std::sin(a));
        }
        assert_true(count > 20000);
        assert_below(worst, 1e-9);
    }
}

// Directions from the axis to past 90 deg: the radius is radius_px(theta),
// the ray back is the same direction; beyond the image circle: false.
void test_directions_beyond_90(void**)
{
    const TruthModel m(make_truth_lens("fisheye185"));
    for (double deg = 0; deg <= 92.4; deg += 0.1) {
        for (int k = 0; k < 8; ++k) {
            const double t = deg * kDeg, a = k * kPi / 4 + 0.1;
            const double d[3] = {std::sin(t) * std::cos(a), std::sin(t) * std::sin(a), std::cos(t)};
            double uv[2], o[3], back[3];
            assert_true(m.project(d, true, uv));
            assert_below(std::fabs(std::hypot(uv[0] - 1227.4, uv[1] - 1019.6) - m.radius_px(t)), 1e-9);
            assert_true(m.unproject(uv, o, back));
            assert_below(std::fabs(back[0] - d[0]) + std::fabs(back[1] - d[1]) + std::fabs(back[2] - d[2]), 1e-12);
        }
    }
    const double beyond[3] = {std::sin(93 * kDeg), 0, std::cos(93 * kDeg)}, behind[3] = {0, 0, -1};
    const double centre[3] = {0, 0, 0}, outside_px[2] = {1227.4 + 1000.5, 1019.6};
    double uv[2], o[3], d[3];
    assert_false(m.project(beyond, true, uv));
    assert_false(m.project(beyond, false, uv));
    assert_false(m.project(behind, false, uv));
    assert_false(m.project(centre, false, uv));
    assert_false(m.unproject(outside_px, o, d));
    const double axis[3] = {0, 0, 2};
    assert_true(m.project(axis, false, uv));
    assert_true(uv[0] == 1227.4 && uv[1] == 1019.6);
}

void test_lens_curves(void**)
{
    const TruthModel nc(make_truth_lens("fisheye185")), c(make_truth_lens("fisheye185-central"));
    assert_below(std::fabs(nc.shift_m(kPi / 2) - 0.010), 5e-4);  // ~10 mm at 90 deg
    assert_true(nc.shift_m(kPi / 4) > 0 && nc.shift_m(kPi / 4) < nc.shift_m(kPi / 2));
    assert_true(c.shift_m(kPi / 2) == 0);
    assert_below(std::fabs(nc.lens().image_circle_px - 1000), 1);
    assert_below(std::fabs(nc.theta_max() - 92.5 * kDeg), 1e-12);
    assert_true(nc.radius_px(kPi / 3) == c.radius_px(kPi / 3));
    // the shift is seen: from the forward-shifted pupil a point 0.3 m to the side
    // lies past 90 deg, ~15 px further out
    const double P[3] = {0.3, 0, 0};
    double uv_nc[2], uv_c[2];
    assert_true(nc.project(P, false, uv_nc) && c.project(P, false, uv_c));
    if (!(uv_nc[0] - uv_c[0] > 5)) fail_msg("shift moves the image by %.3f px only", uv_nc[0] - uv_c[0]);
    // the spline passes through its samples
    const TruthLens& l = nc.lens();
    for (size_t i = 0; i < l.theta_rad.size(); ++i)
        assert_below(std::fabs(nc.radius_px(l.theta_rad[i]) - l.radius_px[i]), 1e-9);

    // the natural spline reproduces a smooth curve between the samples
    std::vector<double> x, y;
    for (int i = 0; i <= 100; ++i) {
        x.push_back(i * 0.02);
        y.push_back(std::sin(x.back()));
    }
    const Spline s(x, y);
    for (double t = 0.1; t < 1.9; t += 0.0037) {
        assert_below(std::fabs(s.value(t) - std::sin(t)), 1e-7);
        assert_below(std::fabs(s.slope(t) - std::cos(t)), 1e-5);
    }

    const TruthModel ff(make_truth_lens("fullframe16mm"));  // diagonal fisheye: corners at ~90 deg
    const double corner = std::hypot(ff.lens().cx, ff.lens().cy);
    assert_below(std::fabs(ff.theta_of_radius(corner) - kPi / 2), 2 * kDeg);
    try {
        make_truth_lens("pinhole");
        fail_msg("unknown lens accepted");
    } catch (const std::invalid_argument& e) {
        assert_non_null(std::strstr(e.what(), "fisheye185-central"));
    }
}

bool same(const Observations& a, const Observations& b)
{
    if (a.views.size() != b.views.size()) return false;
    for (size_t i = 0; i < a.views.size(); ++i) {
        const auto& p = a.views[i].corners;
        const auto& q = b.views[i].corners;
        if (p.size() != q.size()) return false;
        for (size_t k = 0; k < p.size(); ++k)
            if (p[k].X != q[k].X || p[k].Y != q[k].Y || p[k].u != q[k].u || p[k].v != q[k].v) return false;
    }
    return true;
}

void test_determinism(void**)
{
    SynthOptions o;
    const SynthResult a = synthesize(o), b = synthesize(o);
    assert_int_equal(a.observations.views.size(), 36);
    assert_true(same(a.observations, b.observations));
    for (size_t i = 0; i < a.truth.test_points.size(); ++i)
        assert_true(a.truth.test_points[i].u == b.truth.test_points[i].u);
    o.seed = 2;
    assert_false(same(a.observations, synthesize(o).observations));
    // poses do not depend on the noise level
    o.seed = 1;
    o.noise_px = 0;
    const SynthResult z = synthesize(o);
    for (size_t i = 0; i < z.truth.poses.size(); ++i) {
        assert_true(z.truth.poses[i].R == a.truth.poses[i].R && z.truth.poses[i].t == a.truth.poses[i].t);
        assert_string_equal(z.observations.views[i].name.c_str(), a.observations.views[i].name.c_str());
    }
}

// Every corner is its true projection plus the noise: within 5 sigma (exact
// at noise 0); the noise has the requested sigma.
void test_reprojection(void**)
{
    for (const std::string& lens : truth_lens_names()) {
        for (double sigma : {0.0, 0.3}) {
            SynthOptions o;
            o.lens = lens;
            o.noise_px = sigma;
            const SynthResult r = synthesize(o);
            const TruthModel m(r.truth.lens);
            assert_int_equal(r.truth.poses.size(), r.observations.views.size());
            double sum2 = 0;
            int n = 0;
            for (size_t i = 0; i < r.observations.views.size(); ++i) {
                for (const Corner& c : r.observations.views[i].corners) {
                    double uv[2];
                    bool ok;
                    project_corner(m, r.truth.poses[i], c, uv, ok);
                    assert_true(ok);
                    const double du = c.u - uv[0], dv = c.v - uv[1];
                    assert_below(std::fmax(std::fabs(du), std::fabs(dv)), sigma ? 5 * sigma : 1e-9);
                    assert_true(c.u >= 0 && c.v >= 0 && c.u <= r.observations.image_width - 1 &&
                                c.v <= r.observations.image_height - 1);
                    sum2 += du * du + dv * dv;
                    n += 2;
                }
            }
            if (sigma) assert_below(std::fabs(std::sqrt(sum2 / n) / sigma - 1), 0.05);
        }
    }
}

// Charts cover the field of view to its rim; about half are cut; all face the camera.
void test_coverage_and_partial_views(void**)
{
    const SynthOptions o;
    const SynthResult r = synthesize(o);
    const TruthModel m(r.truth.lens);
    int partial = 0;
    double widest = 0;
    for (size_t i = 0; i < r.observations.views.size(); ++i) {
        const View& v = r.observations.views[i];
        const Pose& p = r.truth.poses[i];
        assert_true(int(v.corners.size()) >= o.min_corners);
        partial += int(v.corners.size()) < o.board_cols * o.board_rows;
        // chart normal (its Z axis) points away from the camera: the front is seen
        assert_true(p.R[2] * p.t[0] + p.R[5] * p.t[1] + p.R[8] * p.t[2] > 0);
        for (const Corner& c : v.corners)
            widest = std::fmax(widest, m.theta_of_radius(std::hypot(c.u - m.lens().cx, c.v - m.lens().cy)));
    }
    const double fraction = double(partial) / r.observations.views.size();
    if (fraction < 0.3 || fraction > 0.7) fail_msg("%.2f of the views partial", fraction);
    assert_true(widest > 90 * kDeg);
}

void test_test_points(void**)
{
    const SynthResult r = synthesize(SynthOptions());
    const TruthModel m(r.truth.lens);
    assert_int_equal(r.truth.test_points.size(), 5 * 500);
    int at_infinity = 0;
    for (const TestPoint& t : r.truth.test_points) {
        const double P[3] = {t.X, t.Y, t.Z}, uv_px[2] = {t.u, t.v};
        double uv[2], o[3], d[3];
        assert_true(m.project(P, t.at_infinity, uv));
        assert_below(std::hypot(uv[0] - t.u, uv[1] - t.v), 1e-9);
        assert_true(m.unproject(uv_px, o, d));
        at_infinity += t.at_infinity;
        if (t.at_infinity) {
            assert_true(t.depth_m == 0);
        } else {
            const double dist = std::sqrt(std::pow(t.X - o[0], 2) + std::pow(t.Y - o[1], 2) + std::pow(t.Z - o[2], 2));
            assert_below(std::fabs(dist - t.depth_m), 1e-12);
        }
    }
    assert_int_equal(at_infinity, 500);
}

void test_bad_options(void**)
{
    SynthOptions o;
    o.views = 0;
    bool threw = false;
    try {
        synthesize(o);
    } catch (const std::invalid_argument&) {
        threw = true;
    }
    assert_true(threw);
    o = SynthOptions();
    o.lens = "nope";
    threw = false;
    try {
        synthesize(o);
    } catch (const std::invalid_argument&) {
        threw = true;
    }
    assert_true(threw);
}

}  // namespace

int main()
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_directions_beyond_90),
        cmocka_unit_test(test_lens_curves),
        cmocka_unit_test(test_determinism),
        cmocka_unit_test(test_reprojection),
        cmocka_unit_test(test_coverage_and_partial_views),
        cmocka_unit_test(test_test_points),
        cmocka_unit_test(test_bad_options),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
