// rig_synth.cpp — synthetic camera rigs from the single-camera pieces of synth.hpp.
#include "sim/rig_synth.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <stdexcept>

#include "core/format.hpp"
#include "core/rng.hpp"
#include "sim/truth_lens.hpp"

namespace axcam {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180;
using Vec3 = std::array<double, 3>;
using Mat3 = std::array<double, 9>;

// How the cameras of a rig differ from fisheye185 and from their nominal mounting.
constexpr double kFocalSpread = 0.03;        // radius curve scaled by 1 +- this
constexpr double kCentreSpreadPx = 15;       // principal point off the image centre, per axis
constexpr double kShapeSpread = 0.02;        // radius times 1 + s (theta / theta_max)^2, |s| <= this
constexpr double kShift90Min = 0.008, kShift90Max = 0.012;  // viewpoint shift at 90 deg, m
constexpr double kMountDeg = 0.5, kMountM = 0.001;          // mounting error per axis
// Where the sets are: elevation within +-60 deg of the cameras' plane (area
// uniform), a stereo pair's within +-80 deg of its azimuth; a camera detects
// a chart only from its printed side, within 75 deg of its normal.
constexpr double kMaxElevationDeg = 60, kStereoAzimuthDeg = 80, kMaxViewDeg = 75;

Mat3 mul(const Mat3& a, const Mat3& b)
{
    Mat3 c{};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 3; ++k) c[3 * i + j] += a[3 * i + k] * b[3 * k + j];
    return c;
}

Vec3 rotate(const Mat3& a, const Vec3& v)
{
    return {a[0] * v[0] + a[1] * v[1] + a[2] * v[2], a[3] * v[0] + a[4] * v[1] + a[5] * v[2],
            a[6] * v[0] + a[7] * v[1] + a[8] * v[2]};
}

Mat3 transposed(const Mat3& a) { return {a[0], a[3], a[6], a[1], a[4], a[7], a[2], a[5], a[8]}; }

// The rotation by the rotation vector w (Rodrigues).
Mat3 rotation(const Vec3& w)
{
    const double angle = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    if (angle == 0) return {1, 0, 0, 0, 1, 0, 0, 0, 1};
    const double x = w[0] / angle, y = w[1] / angle, z = w[2] / angle, c = std::cos(angle), s = std::sin(angle),
                 C = 1 - c;
    return {c + x * x * C,     x * y * C - z * s, x * z * C + y * s, y * x * C + z * s, c + y * y * C,
            y * z * C - x * s, z * x * C - y * s, z * y * C + x * s, c + z * z * C};
}

// The rotation about the rig's vertical (camera y) axis taking z to (sin a, 0, cos a).
Mat3 yaw(double a) { return {std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a)}; }

// a after b: X -> Ra (Rb X + tb) + ta.
Pose compose(const Pose& a, const Pose& b)
{
    Pose p;
    p.R = mul(a.R, b.R);
    const Vec3 t = rotate(a.R, b.t);
    for (int i = 0; i < 3; ++i) p.t[i] = t[i] + a.t[i];
    return p;
}

Pose inverse(const Pose& p)
{
    Pose q;
    q.R = transposed(p.R);
    const Vec3 t = rotate(q.R, p.t);
    for (int i = 0; i < 3; ++i) q.t[i] = -t[i];
    return q;
}

// The cameras' distance from the rig centre.
double camera_distance(const RigSynthOptions& o)
{
    return o.layout == RigLayout::ring ? o.radius_m : o.baseline_m / 2;
}

Vec3 rig_centre(const RigSynthOptions& o)
{
    return o.layout == RigLayout::ring ? Vec3{0, 0, -o.radius_m} : Vec3{o.baseline_m / 2, 0, 0};
}

void check(const RigSynthOptions& o)
{
    check_synth_options(o.view);
    const bool ring = o.layout == RigLayout::ring;
    if (ring ? o.cameras < 3 || o.cameras > 64 : o.cameras != 2)
        throw std::invalid_argument("synth: a ring has 3 to 64 cameras, a stereo pair 2");
    if (!(o.radius_m > 0 && o.radius_m <= 5) || !(o.baseline_m > 0 && o.baseline_m <= 10))
        throw std::invalid_argument("synth: the ring's radius must be in (0, 5000] mm, the baseline in (0, 10000] mm");
    if (o.sets < 1 || o.test_sets < 0) throw std::invalid_argument("synth: a rig needs >= 1 set and >= 0 test sets");
    if (!(o.min_distance_m > camera_distance(o) && o.min_distance_m <= o.max_distance_m) ||
        !std::isfinite(o.max_distance_m))
        throw std::invalid_argument("synth: a rig needs " + fmt("%g", camera_distance(o)) +
                                    " m (its cameras' distance from its centre) < min distance <= max distance");
}

// fisheye185 made camera k's own: focal length, principal point, the shape of
// the radius curve, the size of the viewpoint shift (base_shift_90: the base
// lens's shift at 90 deg; the shift curve is scaled, and a spline through
// scaled samples is the scaled spline).
TruthLens varied_lens(const TruthLens& base, double base_shift_90, int k, Rng& rng)
{
    TruthLens l = base;
    l.name = base.name + "-cam" + std::to_string(k);
    const double focal = 1 + rng.uniform(-kFocalSpread, kFocalSpread);
    const double shape = rng.uniform(-kShapeSpread, kShapeSpread);
    l.cx = (l.image_width - 1) / 2.0 + rng.uniform(-kCentreSpreadPx, kCentreSpreadPx);
    l.cy = (l.image_height - 1) / 2.0 + rng.uniform(-kCentreSpreadPx, kCentreSpreadPx);
    const double shift = rng.uniform(kShift90Min, kShift90Max) / base_shift_90;
    const double theta_max = l.theta_rad.back();
    for (size_t i = 0; i < l.theta_rad.size(); ++i) {
        const double t = l.theta_rad[i] / theta_max;
        l.radius_px[i] *= focal * (1 + shape * t * t);
        l.shift_m[i] *= shift;
    }
    l.image_circle_px = l.radius_px.back();
    return l;
}

// Camera -> rig: the nominal ring or pair, then (except camera 0, which
// defines the rig frame) a small mounting error in the camera's own frame.
std::vector<Pose> camera_poses(const RigSynthOptions& o, Rng& rng)
{
    std::vector<Pose> poses(size_t(o.cameras));
    const Vec3 centre = rig_centre(o);
    for (int k = 1; k < o.cameras; ++k) {
        Pose& p = poses[size_t(k)];
        if (o.layout == RigLayout::ring) {
            const double a = 2 * kPi * k / o.cameras;
            p.R = yaw(a);
            p.t = {centre[0] + o.radius_m * std::sin(a), centre[1], centre[2] + o.radius_m * std::cos(a)};
        } else {
            p.t = {o.baseline_m, 0, 0};
        }
        Vec3 w;
        for (double& x : w) x = rng.uniform(-kMountDeg, kMountDeg) * kDeg;
        p.R = mul(p.R, rotation(w));
        for (double& x : p.t) x += rng.uniform(-kMountM, kMountM);
    }
    return poses;
}

// The cameras, and what every set is checked against.
struct Rig {
    RigSynthOptions o;
    std::vector<TruthModel> lenses;
    std::vector<Pose> to_camera;  // rig -> camera k
    Vec3 centre, board_centre;
};

// A chart -> rig pose: the board centre around the rig centre, at all
// azimuths of a ring (in front of a pair), facing the centre and tilted as
// synthesize() tilts its charts.
Pose draw_set(const Rig& rig, Rng& rng)
{
    const RigSynthOptions& o = rig.o;
    const double span = o.layout == RigLayout::ring ? kPi : kStereoAzimuthDeg * kDeg;
    const double azimuth = rng.uniform(-span, span);
    const double elevation = std::asin(rng.uniform(-1, 1) * std::sin(kMaxElevationDeg * kDeg));
    const double dist = o.min_distance_m * std::exp(rng.uniform(0, std::log(o.max_distance_m / o.min_distance_m)));
    const Vec3 sight = {std::cos(elevation) * std::sin(azimuth), -std::sin(elevation),
                        std::cos(elevation) * std::cos(azimuth)};
    Pose p = chart_facing(rng, sight, dist, o.view.max_tilt_deg, rig.board_centre);
    for (int i = 0; i < 3; ++i) p.t[i] += rig.centre[i];
    return p;
}

// Whether a camera can detect the chart at pose (chart -> camera) at all:
// its printed front (the chart's -Z side) faces the camera, not too obliquely.
bool faces(const Pose& p, const Vec3& board_centre)
{
    double B[3];
    p.chart_to_camera(board_centre[0], board_centre[1], B);
    const double along = p.R[2] * B[0] + p.R[5] * B[1] + p.R[8] * B[2];  // chart normal . (board centre - camera)
    return along > std::cos(kMaxViewDeg * kDeg) * std::sqrt(B[0] * B[0] + B[1] * B[1] + B[2] * B[2]);
}

// One camera's view of a set: exact corners, then (once the set is kept) noisy ones.
struct Sighting {
    int camera;
    Pose pose;  // chart -> camera
    View exact, noisy;
};

std::vector<Sighting> sightings(const Rig& rig, const Pose& set)
{
    std::vector<Sighting> out;
    for (int k = 0; k < int(rig.lenses.size()); ++k) {
        Sighting s{k, compose(rig.to_camera[size_t(k)], set), {}, {}};
        if (!faces(s.pose, rig.board_centre)) continue;
        s.exact.corners = visible_corners(rig.lenses[size_t(k)], s.pose, rig.o.view);
        if (int(s.exact.corners.size()) >= rig.o.view.min_corners) out.push_back(std::move(s));
    }
    return out;
}

using Keep = std::function<void(Sighting&)>;

// count placements named prefix_000, ..., each seen by >= need cameras (else
// redrawn); keep() receives each camera's sighting, noise added, named.
void place_sets(const Rig& rig, int count, int need, const char* prefix, Rng& pose_rng, Rng& noise_rng,
                std::vector<NamedPose>& placed, const Keep& keep)
{
    for (long attempt = 0; int(placed.size()) < count; ++attempt) {
        if (attempt >= 1000L * count)
            throw std::runtime_error(std::string("synth: cannot place ") + (need > 1 ? "test" : "chart") + " sets seen by " +
                                     std::to_string(need) + " camera" + (need > 1 ? "s" : "") +
                                     (need > 1 ? " (the cameras' views overlap too little; --test-sets 0 for none)"
                                               : " (board too large for the distances?)"));
        const Pose set = draw_set(rig, pose_rng);
        std::vector<Sighting> seen = sightings(rig, set);
        if (int(seen.size()) < need) continue;
        char name[32];
        std::snprintf(name, sizeof name, "%s_%03zu", prefix, placed.size());
        placed.push_back({name, set});
        for (Sighting& s : seen) {
            add_corner_noise(rig.lenses[size_t(s.camera)].lens(), rig.o.view.noise_px, noise_rng, s.exact, s.noisy);
            s.exact.name = s.noisy.name = name;
            keep(s);
        }
    }
}

// The cameras and their lenses, the per-camera sessions with their test points.
Rig make_rig(const RigSynthOptions& o, RigSynthResult& r)
{
    Rng lens_rng(o.view.seed ^ 0x4cf5ad432745937full), mount_rng(o.view.seed ^ 0x2127599bf4325c37ull);
    const TruthLens base = make_truth_lens("fisheye185");
    const double base_shift_90 = TruthModel(base).shift_m(kPi / 2);
    Rig rig{o, {}, {}, rig_centre(o),
            {(o.view.board_cols - 1) * o.view.square_m / 2, (o.view.board_rows - 1) * o.view.square_m / 2, 0}};
    const std::vector<Pose> poses = camera_poses(o, mount_rng);
    for (int k = 0; k < o.cameras; ++k) {
        rig.lenses.emplace_back(varied_lens(base, base_shift_90, k, lens_rng));
        rig.to_camera.push_back(inverse(poses[size_t(k)]));
        RigCameraSession c;
        c.name = "cam" + std::to_string(k);
        const TruthLens& l = rig.lenses.back().lens();
        c.session.truth.lens = l;
        c.session.observations.image_width = c.test_observations.image_width = l.image_width;
        c.session.observations.image_height = c.test_observations.image_height = l.image_height;
        Rng test_rng(o.view.seed ^ 0xf1357aea2e62a9c5ull ^ (0x9e3779b97f4a7c15ull * uint64_t(k + 1)));
        c.session.truth.test_points = synth_test_points(rig.lenses.back(), o.view, test_rng);
        r.truth.cameras.push_back({c.name, poses[size_t(k)]});
        r.cameras.push_back(std::move(c));
    }
    r.truth.neighbours = ring_neighbours(o.cameras);
    return rig;
}

}  // namespace

RigSynthOptions resolved(const RigSynthOptions& in)
{
    RigSynthOptions o = in;
    const bool ring = o.layout == RigLayout::ring;
    if (o.sets == 0) o.sets = ring ? 8 * o.cameras : 36;
    if (o.test_sets < 0) o.test_sets = ring ? 2 * o.cameras : 12;
    if (o.min_distance_m < 0 && o.max_distance_m < 0) {
        o.min_distance_m = camera_distance(o) + 0.29;
        o.max_distance_m = camera_distance(o) + 1.44;
    }
    return o;
}

int test_set_cameras(const RigSynthOptions& o) { return o.cameras < 3 ? o.cameras : 3; }

RigSynthResult synthesize_rig(const RigSynthOptions& options)
{
    const RigSynthOptions o = resolved(options);
    check(o);
    RigSynthResult r;
    const Rig rig = make_rig(o, r);
    const uint64_t seed = o.view.seed;
    // Streams of their own, as in synthesize(): the sets do not depend on the
    // noise, the calibration sets not on the number of test sets.
    Rng set_rng(seed), noise_rng(seed ^ 0x9e3779b97f4a7c15ull);
    Rng test_rng(seed ^ 0x8cb92ba72f3d8dd7ull), test_noise_rng(seed ^ 0x5851f42d4c957f2dull);
    place_sets(rig, o.sets, 1, "set", set_rng, noise_rng, r.truth.sets, [&](Sighting& s) {
        SynthResult& c = r.cameras[size_t(s.camera)].session;
        c.observations.views.push_back(std::move(s.noisy));
        c.truth.poses.push_back(s.pose);
        c.truth.view_names.push_back(s.exact.name);
    });
    place_sets(rig, o.test_sets, test_set_cameras(o), "test", test_rng, test_noise_rng, r.truth.test_sets,
               [&](Sighting& s) {
                   RigCameraSession& c = r.cameras[size_t(s.camera)];
                   c.test_observations.views.push_back(s.noisy);
                   c.session.truth.heldout_views.push_back({s.exact.name, s.pose, s.noisy.corners, s.exact.corners});
               });
    return r;
}

}  // namespace axcam
