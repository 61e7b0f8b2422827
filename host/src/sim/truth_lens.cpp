// truth_lens.cpp — ground-truth lenses: natural cubic splines through sampled
// radius and shift curves, and exact projection through them (double).
#include "sim/truth_lens.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <utility>

namespace axcam {

// ---- natural cubic spline -------------------------------------------------------
// Natural end conditions (y'' = 0): exact for the radius, an odd function of
// theta with zero curvature on the axis; the shift (even, curvature at_90 /
// 1.1 per rad^2 on the axis) is off by under 1 um in the first sample
// interval only.

Spline::Spline(std::vector<double> x, std::vector<double> y)
    : x_(std::move(x)), y_(std::move(y)), m_(x_.size(), 0.0)
{
    const size_t n = x_.size();
    if (n < 3 || y_.size() != n) throw std::invalid_argument("spline: need >= 3 matching samples");
    // Tridiagonal system for the inner second derivatives (Thomas algorithm).
    std::vector<double> diag(n, 0.0), rhs(n, 0.0);
    for (size_t i = 1; i + 1 < n; ++i) {
        const double h0 = x_[i] - x_[i - 1], h1 = x_[i + 1] - x_[i];
        diag[i] = 2 * (h0 + h1);
        rhs[i] = 6 * ((y_[i + 1] - y_[i]) / h1 - (y_[i] - y_[i - 1]) / h0);
        if (i > 1) {  // eliminate the sub-diagonal h0 with the previous row
            const double w = h0 / diag[i - 1];
            diag[i] -= w * h0;
            rhs[i] -= w * rhs[i - 1];
        }
    }
    for (size_t i = n - 2; i >= 1; --i) {
        const double h1 = x_[i + 1] - x_[i];
        m_[i] = (rhs[i] - h1 * m_[i + 1]) / diag[i];
    }
}

size_t Spline::interval(double x) const
{
    const size_t k = size_t(std::upper_bound(x_.begin(), x_.end(), x) - x_.begin());
    return std::min(std::max(k, size_t(1)), x_.size() - 1) - 1;
}

double Spline::value(double x) const
{
    if (x < x_.front()) return y_.front() + slope(x_.front()) * (x - x_.front());
    if (x > x_.back()) return y_.back() + slope(x_.back()) * (x - x_.back());
    const size_t i = interval(x);
    const double h = x_[i + 1] - x_[i], a = (x_[i + 1] - x) / h, b = 1 - a;
    return a * y_[i] + b * y_[i + 1] + ((a * a * a - a) * m_[i] + (b * b * b - b) * m_[i + 1]) * h * h / 6;
}

double Spline::slope(double x) const
{
    x = std::min(std::max(x, x_.front()), x_.back());
    const size_t i = interval(x);
    const double h = x_[i + 1] - x_[i], a = (x_[i + 1] - x) / h, b = 1 - a;
    return (y_[i + 1] - y_[i]) / h + ((3 * b * b - 1) * m_[i + 1] - (3 * a * a - 1) * m_[i]) * h / 6;
}

// ---- the lenses -------------------------------------------------------------------

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kSamples = 200;

struct LensDesign {
    int width, height;
    double cx, cy, theta_max_deg;
    std::function<double(double)> radius;  // px, of theta
    std::function<double(double)> shift;   // m, of theta
};

TruthLens sample(const std::string& name, const LensDesign& d)
{
    TruthLens l;
    l.name = name;
    l.image_width = d.width;
    l.image_height = d.height;
    l.cx = d.cx;
    l.cy = d.cy;
    const double theta_max = d.theta_max_deg * kPi / 180;
    for (int i = 0; i < kSamples; ++i) {
        const double theta = theta_max * i / (kSamples - 1);
        l.theta_rad.push_back(theta);
        l.radius_px.push_back(d.radius(theta));
        l.shift_m.push_back(d.shift(theta));
    }
    l.image_circle_px = l.radius_px.back();
    return l;
}

// Equisolid base 2 sin(theta/2) with an even correction factor: odd in theta
// as a real lens must be, compressing the rim more than equisolid does
// (slope falls from 685 to 408 px/rad), and no polynomial in the image radius.
double fisheye185_radius(double theta)
{
    const double t2 = theta * theta;
    return 2 * std::sin(theta / 2) * (1 + 0.03 * t2 - 0.01 * t2 * t2);
}

// Entrance pupil moving forward with incidence: 0 on the axis, `at_90` at
// 90 deg. Even in theta, as symmetry demands of a real lens, but through the
// radius curve not a polynomial of the image radius.
double pupil_shift(double theta, double at_90)
{
    const double s = std::sin(theta);
    return at_90 * (1 - std::cos(theta)) * (1 + 0.1 * s * s) / 1.1;
}

LensDesign fisheye185(double shift_at_90)
{
    const double theta_max = 92.5 * kPi / 180;
    const double k = 1000.0 / fisheye185_radius(theta_max);  // image circle 1000 px
    return {2448, 2048, 1227.4, 1019.6, 92.5, [k](double t) { return k * fisheye185_radius(t); },
            [shift_at_90](double t) { return pupil_shift(t, shift_at_90); }};
}

// 16 mm full-frame diagonal fisheye, sensor scaled to 3000 x 2000 px of 12 um
// (36 x 24 mm): near-equisolid, the sensor corners at about 90 deg, the image
// circle (95 deg) covering the whole sensor.
LensDesign fullframe16mm()
{
    const double f_px = 16e-3 / 12e-6;
    return {3000, 2000, 1501.3, 998.2, 95.0,
            [f_px](double t) { return 2 * f_px * std::sin(t / 2) * (1 - 0.018 * t * t); },
            [](double t) { return pupil_shift(t, 0.004); }};
}

// A 190 deg M12 fisheye on a 752 x 480 global-shutter sensor (6 um pixels),
// as on many visual-inertial rigs: a slow sine law, odd in theta, compressing
// the rim to half the axial scale (slope 182 -> 93 px/rad), the image circle
// of 250 px just cut by the sensor's top and bottom edges, the principal
// point off the sensor centre, and the small viewpoint shift of a lens a
// few millimetres across (1.5 mm at 90 deg).
double fisheye190_vga_radius(double theta) { return 1.6 * std::sin(theta / 1.6); }

LensDesign fisheye190_vga()
{
    const double theta_max = 95.0 * kPi / 180;
    const double k = 250.0 / fisheye190_vga_radius(theta_max);  // image circle 250 px
    return {752, 480, 371.8, 243.1, 95.0, [k](double t) { return k * fisheye190_vga_radius(t); },
            [](double t) { return pupil_shift(t, 0.0015); }};
}

}  // namespace

std::vector<std::string> truth_lens_names()
{
    return {"fisheye185", "fisheye185-central", "fullframe16mm", "fisheye190-vga"};
}

TruthLens make_truth_lens(const std::string& name)
{
    if (name == "fisheye185") return sample(name, fisheye185(0.010));
    if (name == "fisheye185-central") return sample(name, fisheye185(0.0));
    if (name == "fullframe16mm") return sample(name, fullframe16mm());
    if (name == "fisheye190-vga") return sample(name, fisheye190_vga());
    std::string known;
    for (const std::string& n : truth_lens_names()) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown lens \"" + name + "\" (known: " + known + ")");
}

// ---- projection -------------------------------------------------------------------

namespace {

// Root of h on [lo, hi], h(lo) and h(hi) of opposite sign (or zero), from the
// guess x: Newton steps, replaced by bisection whenever they leave the
// bracket that every evaluation narrows, so it always converges.
double bracketed_newton(const std::function<std::pair<double, double>(double)>& h, double lo, double hi,
                        double x)
{
    const bool lo_positive = h(lo).first > 0;
    x = std::min(std::max(x, lo), hi);
    for (int iter = 0; iter < 200; ++iter) {
        const auto [f, df] = h(x);
        if (f == 0) return x;
        ((f > 0) == lo_positive ? lo : hi) = x;
        double next = x - f / df;
        if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);  // also catches df == 0, NaN
        const double tol = 1e-15 * (1 + std::fabs(x));  // a few ulp: all double can give
        if (std::fabs(next - x) <= tol || hi - lo <= tol) return next;
        x = next;
    }
    return x;
}

}  // namespace

TruthModel::TruthModel(const TruthLens& lens) : lens_(lens)
{
    validate_truth_lens(lens_);
    radius_ = Spline(lens_.theta_rad, lens_.radius_px);
    shift_ = Spline(lens_.theta_rad, lens_.shift_m);
    circle_px_ = lens_.image_circle_px;
    theta_max_ = theta_of_radius(circle_px_);
}

double TruthModel::theta_of_radius(double rho) const
{
    if (!(rho > 0)) return 0;
    const double end = lens_.theta_rad.back();
    auto h = [this, rho](double t) { return std::make_pair(radius_.value(t) - rho, radius_.slope(t)); };
    return bracketed_newton(h, 0, end, end * rho / lens_.radius_px.back());
}

bool TruthModel::project(const double P[3], bool direction, double uv[2]) const
{
    const double X = P[0], Y = P[1], Z = P[2], R = std::hypot(X, Y);
    if (!std::isfinite(R) || !std::isfinite(Z) || (R == 0 && Z == 0)) return false;
    double theta;
    if (direction) {
        theta = std::atan2(R, Z);
    } else if (R == 0) {
        theta = Z > shift_.value(0) ? 0 : kPi;  // on the axis: centre, or behind the lens
    } else {
        // The ray at incidence theta leaves (0, 0, shift(theta)) along
        // (sin theta, cos theta) in the (R, Z) half-plane; it passes through P
        // iff F(theta) = R cos(theta) - (Z - shift(theta)) sin(theta) = 0.
        // F(0) = R > 0, so a root exists in the field of view iff F(theta_max) <= 0.
        auto F = [&](double t) {
            const double s = std::sin(t), c = std::cos(t), z = Z - shift_.value(t);
            return std::make_pair(R * c - z * s, -R * s - z * c + shift_.slope(t) * s);
        };
        if (F(theta_max_).first > 0) return false;
        theta = bracketed_newton(F, 0, theta_max_, std::atan2(R, Z));
    }
    if (!(theta <= theta_max_)) return false;
    const double r = radius_.value(theta);
    uv[0] = lens_.cx + (R > 0 ? r * X / R : 0);
    uv[1] = lens_.cy + (R > 0 ? r * Y / R : 0);
    return true;
}

bool TruthModel::unproject(const double uv[2], double origin[3], double dir[3]) const
{
    const double du = uv[0] - lens_.cx, dv = uv[1] - lens_.cy, rho = std::hypot(du, dv);
    if (!(rho <= circle_px_)) return false;  // also rejects NaN
    const double theta = theta_of_radius(rho), s = std::sin(theta);
    origin[0] = origin[1] = 0;
    origin[2] = shift_.value(theta);
    dir[0] = rho > 0 ? s * du / rho : 0;
    dir[1] = rho > 0 ? s * dv / rho : 0;
    dir[2] = std::cos(theta);
    return true;
}

bool truth_project(const TruthLens& lens, const double P[3], bool direction, double uv[2])
{
    return TruthModel(lens).project(P, direction, uv);
}

bool truth_unproject(const TruthLens& lens, const double uv[2], double origin[3], double dir[3])
{
    return TruthModel(lens).unproject(uv, origin, dir);
}

}  // namespace axcam
