// synth.cpp — synthetic chart sessions through a ground-truth lens.
#include "sim/synth.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

#include "core/rng.hpp"
#include "sim/truth_lens.hpp"
#include "vision/board.hpp"

namespace axcam {

namespace {

constexpr double kPi = 3.14159265358979323846;
using Vec3 = std::array<double, 3>;


Vec3 cross(const Vec3& a, const Vec3& b)
{
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 scaled(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
Vec3 unit(const Vec3& a) { return scaled(a, 1 / std::sqrt(dot(a, a))); }
// v rotated by angle about the unit axis k (Rodrigues).
Vec3 rotated(const Vec3& v, const Vec3& k, double angle)
{
    const double c = std::cos(angle), s = std::sin(angle), kv = dot(k, v) * (1 - c);
    const Vec3 kxv = cross(k, v);
    return {v[0] * c + kxv[0] * s + k[0] * kv, v[1] * c + kxv[1] * s + k[1] * kv,
            v[2] * c + kxv[2] * s + k[2] * kv};
}

}  // namespace

Pose chart_facing(Rng& rng, const Vec3& sight, double dist, double max_tilt_deg, const Vec3& board_centre)
{
    // Chart axes in the frame of sight: Z along the line of sight (the camera
    // sees the front, on the chart's -Z side), Y (rows) roughly down the image.
    const Vec3 hint = std::fabs(sight[1]) > 0.9 ? Vec3{0, 0, 1} : Vec3{0, 1, 0};
    const double h = dot(hint, sight);
    Vec3 y = unit(Vec3{hint[0] - h * sight[0], hint[1] - h * sight[1], hint[2] - h * sight[2]});
    Vec3 z = sight;
    const double roll = rng.uniform(-kPi / 4, kPi / 4);
    y = rotated(y, z, roll);
    Vec3 x = cross(y, z);

    const double tilt = rng.uniform(0, max_tilt_deg * kPi / 180), axis_angle = rng.uniform(0, 2 * kPi);
    const Vec3 axis = unit(Vec3{x[0] * std::cos(axis_angle) + y[0] * std::sin(axis_angle),
                                x[1] * std::cos(axis_angle) + y[1] * std::sin(axis_angle),
                                x[2] * std::cos(axis_angle) + y[2] * std::sin(axis_angle)});
    x = rotated(x, axis, tilt);
    y = rotated(y, axis, tilt);
    z = rotated(z, axis, tilt);

    Pose p;
    for (int i = 0; i < 3; ++i) {
        p.R[3 * i + 0] = x[i];
        p.R[3 * i + 1] = y[i];
        p.R[3 * i + 2] = z[i];
        // the board centre lands at dist along the line of sight
        p.t[i] = dist * sight[i] - (x[i] * board_centre[0] + y[i] * board_centre[1]);
    }
    return p;
}

namespace {

// A chart pose as people hold charts in front of a fisheye: board centre
// imaged anywhere on the sensor's part of the image circle and somewhat beyond
// (so about half the boards are cut by the rim or the sensor edge), facing the
// camera, then tilted by up to max_tilt about a random in-plane axis and
// rolled by up to 45 deg.
Pose draw_pose(Rng& rng, const SynthOptions& o, const TruthModel& truth, const Vec3& board_centre)
{
    // Board centre pixel area-uniform over 1.05 x the image circle, within 5 %
    // of the sensor: the periphery, where a fisheye calibration is decided,
    // gets its share of boards. Past the circle the angle is extrapolated.
    const TruthLens& l = truth.lens();
    double rho, phi, u, v;
    do {
        rho = 1.05 * l.image_circle_px * std::sqrt(rng.uniform());
        phi = rng.uniform(0, 2 * kPi);
        u = l.cx + rho * std::cos(phi);
        v = l.cy + rho * std::sin(phi);
    } while (std::fabs(u / l.image_width - 0.5) > 0.55 || std::fabs(v / l.image_height - 0.5) > 0.55);
    const double theta = rho <= l.image_circle_px ? truth.theta_of_radius(rho)
                                                  : truth.theta_max() * rho / l.image_circle_px;
    /* log-uniform: as many views at 0.3-0.55 m as at 0.55-1 m; near views make
       the viewpoint shift observable */
    const double dist = o.min_distance_m * std::exp(rng.uniform(0, std::log(o.max_distance_m / o.min_distance_m)));
    const Vec3 sight = {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};

    return chart_facing(rng, sight, dist, o.max_tilt_deg, board_centre);
}

bool in_image(const TruthLens& l, double u, double v)
{
    return u >= 0 && v >= 0 && u <= l.image_width - 1 && v <= l.image_height - 1;
}

// Corners closer than this are out of focus on any real fisheye and the
// detector would not find them.
constexpr double kMinCornerDistance = 0.1;


}  // namespace

void check_synth_options(const SynthOptions& o)
{
    if (o.views < 1) throw std::invalid_argument("synth: views must be >= 1");
    if (!(o.noise_px >= 0) || !std::isfinite(o.noise_px)) throw std::invalid_argument("synth: noise must be >= 0");
    if (o.board_cols < 2 || o.board_rows < 2) throw std::invalid_argument("synth: board needs >= 2x2 corners");
    if (!(o.square_m > 0) || !std::isfinite(o.square_m)) throw std::invalid_argument("synth: square must be > 0");
    if (!(o.tag_spacing >= 0 && o.tag_spacing <= 1) || (o.tag_spacing > 0 && (o.board_cols % 2 || o.board_rows % 2)))
        throw std::invalid_argument("synth: an AprilGrid needs even corner counts and a spacing in (0, 1]");
    if (!(o.min_distance_m > 0 && o.min_distance_m <= o.max_distance_m) || !std::isfinite(o.max_distance_m))
        throw std::invalid_argument("synth: need 0 < min distance <= max distance");
    if (!(o.max_tilt_deg >= 0 && o.max_tilt_deg < 80)) throw std::invalid_argument("synth: tilt in [0, 80) deg");
    if (o.min_corners < 1 || o.test_points_per_depth < 0 || o.heldout_views < 0)
        throw std::invalid_argument("synth: bad counts");
}

namespace {

// The chart's corner layout (board.hpp): a plain grid or an AprilGrid's.
BoardSpec chart_layout(const SynthOptions& o)
{
    BoardSpec b;
    b.kind = o.tag_spacing > 0 ? BoardSpec::AprilGrid : BoardSpec::Checkerboard;
    b.cols = o.board_cols;
    b.rows = o.board_rows;
    b.square_m = o.square_m;
    b.spacing = o.tag_spacing;
    return b;
}

}  // namespace

std::vector<Corner> visible_corners(const TruthModel& truth, const Pose& pose, const SynthOptions& o)
{
    const BoardSpec chart = chart_layout(o);
    std::vector<Corner> out;
    for (int j = 0; j < o.board_rows; ++j) {
        for (int i = 0; i < o.board_cols; ++i) {
            Corner c;
            c.X = chart.along(i);
            c.Y = chart.along(j);
            Vec3 P;
            pose.chart_to_camera(c.X, c.Y, P.data());
            double uv[2];
            if (std::sqrt(dot(P, P)) < kMinCornerDistance || !truth.project(P.data(), false, uv) ||
                !in_image(truth.lens(), uv[0], uv[1]))
                continue;
            c.u = uv[0];
            c.v = uv[1];
            out.push_back(c);
        }
    }
    return out;
}

void add_corner_noise(const TruthLens& lens, double noise_px, Rng& rng, View& exact, View& noisy)
{
    // Noise after the visibility decision: the noise stream is consumed the
    // same way for every noise level. A noisy corner off the sensor is dropped.
    std::vector<Corner> kept;
    noisy.corners.clear();
    for (const Corner& e : exact.corners) {
        Corner c = e;
        c.u += noise_px * rng.normal();
        c.v += noise_px * rng.normal();
        if (in_image(lens, c.u, c.v)) {
            noisy.corners.push_back(c);
            kept.push_back(e);
        }
    }
    exact.corners = kept;
}

// Held-out points: pixels uniform over the part of the image circle inside the
// image, each pushed out along its true ray to the depth class.
std::vector<TestPoint> synth_test_points(const TruthModel& truth, const SynthOptions& o, Rng& rng)
{
    const TruthLens& l = truth.lens();
    const double depths[] = {0.3, 0.5, 1, 3, 0};  // 0: at infinity
    std::vector<TestPoint> out;
    for (double depth : depths) {
        for (int n = 0; n < o.test_points_per_depth;) {
            const double rho = l.image_circle_px * std::sqrt(rng.uniform()), phi = rng.uniform(0, 2 * kPi);
            const double uv[2] = {l.cx + rho * std::cos(phi), l.cy + rho * std::sin(phi)};
            double origin[3], dir[3], check_uv[2];
            if (!in_image(l, uv[0], uv[1]) || !truth.unproject(uv, origin, dir)) continue;
            TestPoint t;
            t.at_infinity = depth == 0;
            t.depth_m = depth;
            t.X = t.at_infinity ? dir[0] : origin[0] + depth * dir[0];
            t.Y = t.at_infinity ? dir[1] : origin[1] + depth * dir[1];
            t.Z = t.at_infinity ? dir[2] : origin[2] + depth * dir[2];
            const double P[3] = {t.X, t.Y, t.Z};
            if (!truth.project(P, t.at_infinity, check_uv)) continue;  // rim rounding
            t.u = uv[0];
            t.v = uv[1];
            out.push_back(t);
            ++n;
        }
    }
    return out;
}

SynthResult synthesize(const SynthOptions& o)
{
    check_synth_options(o);
    const TruthModel truth(make_truth_lens(o.lens));
    const TruthLens& lens = truth.lens();

    // Separate streams, so the poses do not depend on the noise level and the
    // test points not on the number of views.
    Rng pose_rng(o.seed), noise_rng(o.seed ^ 0x9e3779b97f4a7c15ull), test_rng(o.seed ^ 0xd1b54a32d192ed03ull);

    SynthResult r;
    r.observations.image_width = lens.image_width;
    r.observations.image_height = lens.image_height;
    r.truth.lens = lens;
    const BoardSpec chart = chart_layout(o);
    const Vec3 board_centre = {chart.along(o.board_cols - 1) / 2, chart.along(o.board_rows - 1) / 2, 0};
    const long max_attempts = 1000L * o.views;

    // One view: a pose, the corners it sees (exact pixels), then the noisy
    // detections. False if too few corners are visible (the caller redraws).
    auto draw_view = [&](Rng& prng, Rng& nrng, Pose& pose, View& exact, View& noisy) {
        pose = draw_pose(prng, o, truth, board_centre);
        exact.corners = visible_corners(truth, pose, o);
        if (int(exact.corners.size()) < o.min_corners) return false;
        add_corner_noise(lens, o.noise_px, nrng, exact, noisy);
        return true;
    };

    for (long attempt = 0; int(r.observations.views.size()) < o.views; ++attempt) {
        if (attempt >= max_attempts)
            throw std::runtime_error("synth: cannot place the chart views (board too large for the distances?)");
        Pose pose;
        View exact, view;
        if (!draw_view(pose_rng, noise_rng, pose, exact, view)) continue;
        char name[32];
        std::snprintf(name, sizeof name, "view_%03zu", r.observations.views.size());
        view.name = name;
        r.observations.views.push_back(view);
        r.truth.poses.push_back(pose);
        r.truth.view_names.push_back(view.name);
    }
    // Held-out views: the same kind of session, drawn from streams of their
    // own, so the calibration data do not depend on how many are kept out.
    Rng heldout_pose_rng(o.seed ^ 0x8cb92ba72f3d8dd7ull), heldout_noise_rng(o.seed ^ 0x5851f42d4c957f2dull);
    for (long attempt = 0; int(r.truth.heldout_views.size()) < o.heldout_views; ++attempt) {
        if (attempt >= 1000L * o.heldout_views) throw std::runtime_error("synth: cannot place the held-out views");
        HeldOutView h;
        View exact, noisy;
        if (!draw_view(heldout_pose_rng, heldout_noise_rng, h.pose, exact, noisy)) continue;
        char name[32];
        std::snprintf(name, sizeof name, "heldout_%03zu", r.truth.heldout_views.size());
        h.name = name;
        h.observed = noisy.corners;
        h.exact = exact.corners;
        r.truth.heldout_views.push_back(std::move(h));
    }
    r.truth.test_points = synth_test_points(truth, o, test_rng);
    return r;
}

Observations synthesize_dense(const SynthResult& session, const SynthOptions& o, double step_px, double sigma_m,
                              double width_m, double height_m, double pixel_sigma_px)
{
    if (!(pixel_sigma_px >= 0) || !std::isfinite(pixel_sigma_px))
        throw std::invalid_argument("synth: dense pixel noise must be >= 0");
    if (!(step_px >= 1) || !(sigma_m >= 0) || !std::isfinite(sigma_m))
        throw std::invalid_argument("synth: dense step must be >= 1 px and its noise >= 0");
    const TruthModel truth(session.truth.lens);
    const TruthLens& lens = truth.lens();
    if (!(width_m > 0)) width_m = (o.board_cols - 1) * o.square_m;
    if (!(height_m > 0)) height_m = (o.board_rows - 1) * o.square_m;
    Rng rng(o.seed ^ 0x2545f4914f6cdd1dull);
    Observations out;
    out.image_width = lens.image_width;
    out.image_height = lens.image_height;
    // The pixels' rays once, then each view's plane.
    struct Ray {
        double u, v;
        Vec3 origin, dir;
    };
    std::vector<Ray> rays;
    for (double v = 0; v <= lens.image_height - 1; v += step_px)
        for (double u = 0; u <= lens.image_width - 1; u += step_px) {
            Ray r{u, v, {}, {}};
            const double uv[2] = {u, v};
            if (truth.unproject(uv, r.origin.data(), r.dir.data())) rays.push_back(r);
        }
    for (size_t j = 0; j < session.observations.views.size(); ++j) {
        const Pose& p = session.truth.poses[j];
        const Vec3 n = {p.R[2], p.R[5], p.R[8]}, t = {p.t[0], p.t[1], p.t[2]};  // chart normal, origin
        View view;
        view.name = session.observations.views[j].name;
        for (const Ray& r : rays) {
            const double nd = dot(n, r.dir);
            if (std::fabs(nd) < 1e-12) continue;
            const double s = (dot(n, t) - dot(n, r.origin)) / nd;
            if (!(s > 0)) continue;
            const Vec3 P = {r.origin[0] + s * r.dir[0] - t[0], r.origin[1] + s * r.dir[1] - t[1],
                            r.origin[2] + s * r.dir[2] - t[2]};
            if (std::sqrt(dot(r.dir, r.dir)) * s < kMinCornerDistance) continue;
            Corner c;  // chart coordinates: R^T (P - t)
            c.X = p.R[0] * P[0] + p.R[3] * P[1] + p.R[6] * P[2];
            c.Y = p.R[1] * P[0] + p.R[4] * P[1] + p.R[7] * P[2];
            if (c.X < 0 || c.Y < 0 || c.X > width_m || c.Y > height_m) continue;
            c.X += sigma_m * rng.normal();
            c.Y += sigma_m * rng.normal();
            c.u = r.u;
            c.v = r.v;
            if (pixel_sigma_px > 0) {
                c.u += pixel_sigma_px * rng.normal();
                c.v += pixel_sigma_px * rng.normal();
                if (!in_image(lens, c.u, c.v)) continue;
            }
            view.corners.push_back(c);
        }
        out.views.push_back(std::move(view));
    }
    return out;
}

}  // namespace axcam
