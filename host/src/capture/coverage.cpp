// coverage.cpp — see coverage.hpp.
#include "capture/coverage.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace axcam::capture {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Zones, as fractions of the image-circle radius R (coverage.hpp says why).
constexpr double kRingInner = 0.65;     // periphery ring: r >= 0.65 R
constexpr double kCentreDisc = 0.35;    // centre disc: r < 0.35 R
constexpr double kTiltZone = 0.65;      // tilt counted if the anchor is inside the periphery ring
constexpr double kDistanceZone = 0.8;   // distance counted within 0.8 R

constexpr int kSectorCorners = 4;       // corners of one view to cover a sector
constexpr int kCentreCorners = 8;       // corners of one view to count for the centre
constexpr int kCentreViews = 2;
constexpr double kFullTiltRangeDeg = 40;
constexpr double kFullDistanceRatio = 2;
constexpr double kFull = 0.99;          // a bar at least this full counts as full

constexpr double kFitSquares = 2.01;    // the local affine fit: corners within 2 squares ...
constexpr int kMinFitCorners = 6;       // ... at least this many
// Chart-coordinate spread of the fit's corners: smaller / larger eigenvalue
// below this is (nearly) collinear; two rows of the neighbourhood have 0.16.
constexpr double kMinSpread = 0.01;

using Vec3 = std::array<double, 3>;

double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

Vec3 cross(const Vec3& a, const Vec3& b)
{
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

Vec3 unit(const Vec3& a)
{
    const double n = std::sqrt(dot(a, a));
    return {a[0] / n, a[1] / n, a[2] / n};
}

// A corner a detector could have reported: finite and on the image.
bool usable(const Corner& c, int width, int height)
{
    return std::isfinite(c.X) && std::isfinite(c.Y) && c.u >= -0.5 && c.v >= -0.5 && c.u <= width - 0.5 &&
           c.v <= height - 0.5;
}

int popcount(unsigned m)
{
    int n = 0;
    for (; m; m &= m - 1) ++n;
    return n;
}

struct Geometry {
    double cx, cy, R, f;  // circle centre and radius px, equidistant focal length px/rad

    double radius(const Corner& c) const { return std::hypot(c.u - cx, c.v - cy); }

    int sector(const Corner& c) const
    {
        const double phi = std::atan2(c.v - cy, c.u - cx);  // [-pi, pi]
        const int k = int(std::floor((phi + kPi) / (2 * kPi / kCoverageSectors)));
        return std::min(std::max(k, 0), kCoverageSectors - 1);
    }

    // The corner's ray through the assumed equidistant lens.
    Vec3 ray(const Corner& c) const
    {
        const double du = c.u - cx, dv = c.v - cy, r = std::hypot(du, dv);
        if (r == 0) return {0, 0, 1};
        const double theta = r / f, s = std::sin(theta) / r;
        return {du * s, dv * s, std::cos(theta)};
    }
};

// Sectors of which at least 10 % of the ring's area lies on the sensor
// (sampled area-uniformly).
unsigned reachable_sectors(const Geometry& g, int width, int height)
{
    constexpr int kN = 16;
    unsigned mask = 0;
    for (int k = 0; k < kCoverageSectors; ++k) {
        int inside = 0;
        for (int i = 0; i < kN; ++i) {
            const double a = (i + 0.5) / kN;
            const double r = g.R * std::sqrt(kRingInner * kRingInner + a * (1 - kRingInner * kRingInner));
            for (int j = 0; j < kN; ++j) {
                const double phi = -kPi + (k + (j + 0.5) / kN) * (2 * kPi / kCoverageSectors);
                const double u = g.cx + r * std::cos(phi), v = g.cy + r * std::sin(phi);
                inside += u >= -0.5 && v >= -0.5 && u <= width - 0.5 && v <= height - 0.5;
            }
        }
        if (inside >= kN * kN / 10) mask |= 1u << k;
    }
    return mask;
}

struct Pose2 {
    bool ok = false;
    double tilt_deg = NAN, distance_m = NAN;
};

// The local affine fit of coverage.hpp around `anchor` (an index into pts),
// to the corners within 2 squares of it on the chart: a neighbourhood
// symmetric on the chart whatever the tilt, so the fit's second-order terms
// cancel and it is the map's Jacobian at the anchor (a ring of nearest
// pixels is lopsided on a tilted chart and reads pincushion as tilt).
Pose2 local_pose(const Geometry& g, const std::vector<Corner>& pts, size_t anchor)
{
    Pose2 out;
    const Corner& o = pts[anchor];
    double square = std::numeric_limits<double>::infinity();  // chart distance to the nearest other corner
    for (const Corner& c : pts) {
        const double d = std::hypot(c.X - o.X, c.Y - o.Y);
        if (d > 0) square = std::min(square, d);
    }
    if (!std::isfinite(square)) return out;
    std::vector<size_t> near;
    for (size_t i = 0; i < pts.size(); ++i)
        if (std::hypot(pts[i].X - o.X, pts[i].Y - o.Y) <= kFitSquares * square) near.push_back(i);

    // Gnomonic projection about the anchor's ray: a pinhole looking along it.
    const Vec3 a = g.ray(pts[anchor]);
    const Vec3 e1 = unit(cross(std::fabs(a[0]) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0}, a));
    const Vec3 e2 = cross(a, e1);
    std::vector<std::array<double, 4>> s;  // X, Y, x, y
    for (size_t i : near) {
        const Corner& c = pts[i];
        const Vec3 d = g.ray(c);
        const double z = dot(d, a);
        if (z < 0.05) continue;  // beyond 87 deg from the anchor: no plane image
        s.push_back({c.X, c.Y, dot(d, e1) / z, dot(d, e2) / z});
    }
    if (int(s.size()) < kMinFitCorners) return out;

    double m[4] = {0, 0, 0, 0};
    for (const auto& p : s)
        for (int i = 0; i < 4; ++i) m[i] += p[i] / double(s.size());
    // Centred moments: C = sum [X Y]^T [X Y], B = sum [x y]^T [X Y].
    double cXX = 0, cXY = 0, cYY = 0, b[2][2] = {{0, 0}, {0, 0}};
    for (const auto& p : s) {
        const double X = p[0] - m[0], Y = p[1] - m[1], x = p[2] - m[2], y = p[3] - m[3];
        cXX += X * X;
        cXY += X * Y;
        cYY += Y * Y;
        b[0][0] += x * X;
        b[0][1] += x * Y;
        b[1][0] += y * X;
        b[1][1] += y * Y;
    }
    const double det = cXX * cYY - cXY * cXY, tr = cXX + cYY;
    const double lmax = tr / 2 + std::sqrt(std::max(0.0, tr * tr / 4 - det));
    if (!(lmax > 0) || !(det / lmax >= kMinSpread * lmax)) return out;  // collinear (or NaN)
    // A = B C^-1
    const double A[4] = {(b[0][0] * cYY - b[0][1] * cXY) / det, (b[0][1] * cXX - b[0][0] * cXY) / det,
                         (b[1][0] * cYY - b[1][1] * cXY) / det, (b[1][1] * cXX - b[1][0] * cXY) / det};
    // Singular values of the 2 x 2 A: s_max^2 is the larger eigenvalue of A^T A.
    const double fro2 = A[0] * A[0] + A[1] * A[1] + A[2] * A[2] + A[3] * A[3];
    const double detA = std::fabs(A[0] * A[3] - A[1] * A[2]);
    const double smax = std::sqrt(fro2 / 2 + std::sqrt(std::max(0.0, fro2 * fro2 / 4 - detA * detA)));
    if (!(smax > 0) || !std::isfinite(smax)) return out;
    const double ratio = std::min(1.0, detA / (smax * smax));  // s_min / s_max
    out.ok = true;
    out.tilt_deg = std::acos(ratio) * 180 / kPi;
    out.distance_m = 1 / smax;
    return out;
}

void widen(double& lo, double& hi, double x)
{
    if (!std::isfinite(x)) return;
    lo = std::isnan(lo) ? x : std::min(lo, x);
    hi = std::isnan(hi) ? x : std::max(hi, x);
}

}  // namespace

CoverageOptions default_coverage_options(int width, int height)
{
    CoverageOptions o;
    o.circle_cx = (width - 1) / 2.0;
    o.circle_cy = (height - 1) / 2.0;
    o.circle_radius = std::min(width, height) / 2.0;
    return o;
}

Coverage::Coverage(int width, int height, CoverageOptions options) : width_(width), height_(height)
{
    if (width <= 0 || height <= 0) throw std::invalid_argument("coverage: image size must be positive");
    const CoverageOptions d = default_coverage_options(width, height);
    if (std::isnan(options.circle_cx)) options.circle_cx = d.circle_cx;
    if (std::isnan(options.circle_cy)) options.circle_cy = d.circle_cy;
    if (!(options.circle_radius > 0)) options.circle_radius = d.circle_radius;
    if (!std::isfinite(options.circle_cx) || !std::isfinite(options.circle_cy) ||
        !std::isfinite(options.circle_radius))
        throw std::invalid_argument("coverage: image circle must be finite");
    if (!(options.fov_deg > 0 && options.fov_deg < 360))
        throw std::invalid_argument("coverage: field of view must be in (0, 360) deg");
    options_ = options;
    reachable_ = reachable_sectors(Geometry{options.circle_cx, options.circle_cy, options.circle_radius, 1},
                                   width, height);
}

ViewCoverage Coverage::measure(const std::vector<Corner>& corners) const
{
    const CoverageOptions& o = options_;
    const Geometry g{o.circle_cx, o.circle_cy, o.circle_radius, o.circle_radius / (o.fov_deg / 2 * kPi / 180)};
    std::vector<Corner> pts;
    for (const Corner& c : corners)
        if (usable(c, width_, height_)) pts.push_back(c);
    ViewCoverage vc;
    vc.corners = int(pts.size());
    if (pts.empty()) return vc;

    std::array<int, kCoverageSectors> in_sector{};
    double mu = 0, mv = 0;
    for (const Corner& c : pts) {
        const double r = g.radius(c);
        if (r >= kRingInner * g.R) ++in_sector[size_t(g.sector(c))];
        if (r < kCentreDisc * g.R) ++vc.centre_corners;
        mu += c.u / double(pts.size());
        mv += c.v / double(pts.size());
    }
    for (int k = 0; k < kCoverageSectors; ++k)
        if (in_sector[size_t(k)] >= kSectorCorners) vc.sectors |= 1u << k;
    vc.new_sectors = popcount(vc.sectors & reachable_ & ~covered_);

    // The anchor: the corner nearest the centroid, so that it lies on the chart.
    size_t anchor = 0;
    for (size_t i = 1; i < pts.size(); ++i)
        if (std::hypot(pts[i].u - mu, pts[i].v - mv) < std::hypot(pts[anchor].u - mu, pts[anchor].v - mv))
            anchor = i;
    vc.radius = g.radius(pts[anchor]) / g.R;
    const Pose2 p = local_pose(g, pts, anchor);
    if (p.ok && vc.radius < kTiltZone) vc.tilt_deg = p.tilt_deg;
    if (p.ok && vc.radius < kDistanceZone) vc.distance_m = p.distance_m;
    return vc;
}

ViewCoverage Coverage::add(const std::vector<Corner>& corners)
{
    const ViewCoverage vc = measure(corners);
    if (vc.corners == 0) return vc;
    ++views_;
    covered_ |= vc.sectors & reachable_;
    if (vc.centre_corners >= kCentreCorners) ++centre_views_;
    widen(tilt_min_, tilt_max_, vc.tilt_deg);
    widen(dist_min_, dist_max_, vc.distance_m);
    return vc;
}

CoverageProgress Coverage::progress() const
{
    CoverageProgress p;
    p.views = views_;
    p.min_views = options_.min_views;
    p.sectors = covered_;
    p.sectors_covered = popcount(covered_);
    p.sectors_reachable = popcount(reachable_);
    p.periphery = p.sectors_reachable ? double(p.sectors_covered) / p.sectors_reachable : 0;
    p.centre_views = centre_views_;
    p.centre = std::min(1.0, double(centre_views_) / kCentreViews);
    p.tilt_min_deg = tilt_min_;
    p.tilt_max_deg = tilt_max_;
    if (!std::isnan(tilt_min_)) p.tilt = std::min(1.0, (tilt_max_ - tilt_min_) / kFullTiltRangeDeg);
    p.distance_min_m = dist_min_;
    p.distance_max_m = dist_max_;
    if (!std::isnan(dist_min_)) p.distance = std::min(1.0, std::log(dist_max_ / dist_min_) / std::log(kFullDistanceRatio));
    p.enough = p.periphery >= kFull && p.centre >= kFull && p.tilt >= kFull && p.distance >= kFull &&
               p.views >= p.min_views;
    return p;
}

namespace {

std::string bar_line(const char* name, double progress, int width, const std::string& detail)
{
    const double x = std::min(1.0, std::max(0.0, progress));
    const int filled = int(std::floor(x * width + 1e-9));
    char pct[16];
    std::snprintf(pct, sizeof pct, "%3d%%", int(std::floor(100 * x + 1e-9)));
    std::string s = name;
    s.resize(10, ' ');
    s += "[" + std::string(size_t(filled), '#') + std::string(size_t(width - filled), '-') + "] " + pct;
    if (!detail.empty()) s += "  " + detail;
    return s + "\n";
}

std::string range_text(double lo, double hi, const char* fmt)
{
    if (std::isnan(lo)) return "none measured";
    char buf[64];
    std::snprintf(buf, sizeof buf, fmt, lo, hi);
    return buf;
}

int percent(double x) { return int(std::floor(100 * std::min(1.0, std::max(0.0, x)) + 1e-9)); }

}  // namespace

std::string format_bars(const CoverageProgress& p, int width)
{
    width = std::max(1, width);
    std::string s;
    s += bar_line("periphery", p.periphery, width,
                  std::to_string(p.sectors_covered) + "/" + std::to_string(p.sectors_reachable) + " sectors");
    s += bar_line("centre", p.centre, width, std::to_string(p.centre_views) + "/" + std::to_string(kCentreViews) + " views");
    s += bar_line("tilt", p.tilt, width, range_text(p.tilt_min_deg, p.tilt_max_deg, "%.0f-%.0f deg"));
    s += bar_line("distance", p.distance, width, range_text(p.distance_min_m, p.distance_max_m, "%.2f-%.2f m"));
    s += "views     " + std::to_string(p.views) + "/" + std::to_string(p.min_views) +
         (p.enough ? "  enough data\n" : "\n");
    return s;
}

std::string format_line(const CoverageProgress& p)
{
    char buf[160];
    std::snprintf(buf, sizeof buf, "periphery %d%% centre %d%% tilt %d%% distance %d%% views %d/%d%s",
                  percent(p.periphery), percent(p.centre), percent(p.tilt), percent(p.distance), p.views,
                  p.min_views, p.enough ? " enough" : "");
    return buf;
}

namespace {

// The regions as digits 0..9 over the map's range ('.' outside the field).
std::string advice_map(const LiveAdvice& a)
{
    double lo = INFINITY, hi = -INFINITY;
    for (double r : a.reduction)
        if (std::isfinite(r)) lo = std::min(lo, r), hi = std::max(hi, r);
    std::string out;
    for (int y = 0; y < a.cells_y; ++y) {
        out += "   ";
        for (int x = 0; x < a.cells_x; ++x) {
            const size_t k = size_t(y) * a.cells_x + x;
            const double r = k < a.reduction.size() ? a.reduction[k] : NAN;
            const int digit = !std::isfinite(r) ? -1 : hi > lo ? (int)std::lround(9 * (r - lo) / (hi - lo)) : 9;
            out += ' ';
            out += digit < 0 ? '.' : char('0' + digit);
        }
        out += '\n';
    }
    return out;
}

std::string near_note(const LiveAdvice& a)
{
    char buf[96];
    std::snprintf(buf, sizeof buf, "add close views (0.3 m uncertainty %.1f x that at infinity)", a.near_ratio);
    return buf;
}

}  // namespace

std::string format_advice(const LiveAdvice& a, bool map)
{
    char head[128];
    std::snprintf(head, sizeof head, "advice (%d views): uncertainty %.3f px", a.views, a.uncertainty_px);
    if (!map) {
        std::string line = head;
        if (!a.suggestions.empty()) line += "; next: " + a.suggestions[0];
        if (a.near_flag) line += "; " + near_note(a);
        return line;
    }
    std::string out = std::string(head) + "; where one more view helps (9 most, 0 least):\n" + advice_map(a);
    for (size_t k = 0; k < a.suggestions.size() && k < 2; ++k)
        out += "  next " + std::to_string(k + 1) + ": " + a.suggestions[k] + "\n";
    if (a.near_flag) out += "  " + near_note(a) + "\n";
    return out;
}

}  // namespace axcam::capture
