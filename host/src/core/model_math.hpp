// model_math.hpp — the runtime's camera model (include/axcam.h, docs/model.md)
// as templates over the scalar type T: double for the host's own numbers,
// ceres::Jet for automatic derivatives in the optimiser. Polynomial radial
// functions only (tables are not fitted).
//
//   pixel = S x / (1 + q . x) + c                     sensor (Tezaur (5))
//   ray   = (0, 0, g(rho)) + d (x, y, f(rho)), d > 0  Tezaur (7)
//   f, g  = polynomials in t = rho / rho_ref
//   projection: root of G(rho) = R f(rho) - (Z - g(rho)) rho  (Tezaur (11), corrected)
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <ceres/jet.h>

#include "axcam.h"

namespace axcam {

// Scalar part of a double or a Jet.
inline double scalar(double x) { return x; }
template <typename J, int N>
double scalar(const ceres::Jet<J, N>& x) { return x.a; }

// A polynomial of t = rho / rho_ref stored densely for Horner's scheme:
// c[i] multiplies s^i, with s = t^2 when only even powers are present
// (even_only), else s = t. count == 0 is the zero function.
template <typename T>
struct RadialPoly {
    int count = 0;
    bool even_only = true;
    T c[AXC_POLY_MAX_DEGREE + 1]{};
};

// The model in the runtime's terms (axc_params with polynomial f and g).
template <typename T>
struct Intrinsics {
    T centre[2]{};
    T stretch[4]{};       // row-major 2x2
    T projective[2]{};
    double rho_ref = 1.0;
    // Projection and back-projection work on [0, rho_valid]: the first turning
    // point of the incidence angle (valid_radius()), never larger than rho_max.
    double rho_valid = std::numeric_limits<double>::infinity();
    RadialPoly<T> distortion;       // f(rho), px
    RadialPoly<T> viewpoint_shift;  // g(rho), m; count 0: central
};

// ---- radial functions ---------------------------------------------------
// Value at rho and, if deriv is not null, d/drho.
template <typename T>
T radial_value(const RadialPoly<T>& p, double rho_ref, const T& rho, T* deriv = nullptr)
{
    if (p.count == 0) {
        if (deriv) *deriv = T(0.0);
        return T(0.0);
    }
    const T t = rho / rho_ref;
    const T s = p.even_only ? t * t : t;
    T value = p.c[p.count - 1], d = T(0.0);
    for (int i = p.count - 2; i >= 0; --i) {
        d = d * s + value;
        value = value * s + p.c[i];
    }
    if (deriv) *deriv = (p.even_only ? d * (2.0 * t) : d) / rho_ref;  // f(t) = p(t^2): f' = 2t p'
    return value;
}

template <typename T>
T distortion(const Intrinsics<T>& m, const T& rho, T* deriv = nullptr)
{
    return radial_value(m.distortion, m.rho_ref, rho, deriv);
}

template <typename T>
T viewpoint_shift(const Intrinsics<T>& m, const T& rho, T* deriv = nullptr)
{
    return radial_value(m.viewpoint_shift, m.rho_ref, rho, deriv);
}

// ---- sensor transform ---------------------------------------------------
template <typename T>
void ideal_to_pixel(const Intrinsics<T>& m, const T xy[2], T uv[2])
{
    const T* S = m.stretch;
    const T w = 1.0 + m.projective[0] * xy[0] + m.projective[1] * xy[1];
    uv[0] = (S[0] * xy[0] + S[1] * xy[1]) / w + m.centre[0];
    uv[1] = (S[2] * xy[0] + S[3] * xy[1]) / w + m.centre[1];
}

// Inverse of [[S, 0], [q^T, 1]] is [[S^-1, 0], [-q^T S^-1, 1]]. False beyond
// the homography's horizon (w <= 0) or for a singular stretch.
template <typename T>
bool pixel_to_ideal(const Intrinsics<T>& m, const T uv[2], T xy[2])
{
    const T* S = m.stretch;
    const T det = S[0] * S[3] - S[1] * S[2];
    if (!(scalar(det) != 0.0)) return false;
    const T du = uv[0] - m.centre[0], dv = uv[1] - m.centre[1];
    const T xs = (S[3] * du - S[1] * dv) / det;
    const T ys = (S[0] * dv - S[2] * du) / det;
    const T w = 1.0 - m.projective[0] * xs - m.projective[1] * ys;
    if (!(scalar(w) > 0.0)) return false;
    xy[0] = xs / w;
    xy[1] = ys / w;
    return true;
}

// ---- double-only pieces (model_math.cpp) ---------------------------------
// First radius in (0, limit] where the incidence angle atan2(rho, f) stops
// growing (f - rho f' <= 0), or limit. 512-step scan, then bisection.
double valid_radius(const Intrinsics<double>& m, double limit);

// Root of G(rho) = R f - (Z - g) rho in [0, m.rho_valid] (g only if use_shift)
// by Newton's method inside a shrinking bracket (bisection when Newton leaves
// it). hint: starting radius, or < 0. False if G(rho_valid) > 0 (out of view).
bool solve_radius(const Intrinsics<double>& m, double R, double Z, bool use_shift,
                  double hint, double* rho);

// A polynomial radial function with coefficient c[i] of t^powers[i] (powers
// distinct, <= AXC_POLY_MAX_DEGREE); no powers: AXC_RADIAL_ZERO. The one place
// that packs a power mask.
void set_radial_poly(axc_radial_params& r, const std::vector<int>& powers, const double* c);
// The powers present in a polynomial radial function, ascending (empty for
// zero and table functions).
std::vector<int> radial_powers(const axc_radial_params& r);

// axc_params (polynomial or zero radial functions) -> Intrinsics; rho_valid is
// valid_radius(.., rho_max). Throws std::invalid_argument for tables.
Intrinsics<double> intrinsics_from_params(const axc_params& p);

template <typename T>
Intrinsics<double> to_double(const Intrinsics<T>& m)
{
    Intrinsics<double> d;
    for (int i = 0; i < 2; ++i) d.centre[i] = scalar(m.centre[i]);
    for (int i = 0; i < 4; ++i) d.stretch[i] = scalar(m.stretch[i]);
    for (int i = 0; i < 2; ++i) d.projective[i] = scalar(m.projective[i]);
    d.rho_ref = m.rho_ref;
    d.rho_valid = m.rho_valid;
    d.distortion.count = m.distortion.count;
    d.distortion.even_only = m.distortion.even_only;
    for (int i = 0; i < m.distortion.count; ++i) d.distortion.c[i] = scalar(m.distortion.c[i]);
    d.viewpoint_shift.count = m.viewpoint_shift.count;
    d.viewpoint_shift.even_only = m.viewpoint_shift.even_only;
    for (int i = 0; i < m.viewpoint_shift.count; ++i)
        d.viewpoint_shift.c[i] = scalar(m.viewpoint_shift.c[i]);
    return d;
}

// ---- projection -----------------------------------------------------------
// Point (camera frame, m) -> pixel; use_shift = false projects a direction
// (g drops out). The root rho is found in double; for a Jet, one Newton step
//     rho = rho0 - G(rho0) / G'(rho0)
// in T arithmetic from the double root rho0 gives the exact value (G(rho0) = 0)
// and, as G(rho0) = 0, the implicit-function derivative -dG/dparam / G'.
// hint: a starting radius for the solver (or < 0). False: out of view.
template <typename T>
bool project_point(const Intrinsics<T>& m, const T P[3], T uv[2], bool use_shift = true,
                   double hint = -1.0)
{
    const Intrinsics<double> md = to_double(m);
    const double X = scalar(P[0]), Y = scalar(P[1]), Z = scalar(P[2]);
    if (!std::isfinite(X) || !std::isfinite(Y) || !std::isfinite(Z)) return false;
    use_shift = use_shift && m.viewpoint_shift.count > 0;
    T xy[2];
    if (X * X + Y * Y == 0.0) {
        // On the axis: rho / R -> f(0) / (Z - g(0)) (the pinhole limit).
        const T zero(0.0);
        const T depth = P[2] - (use_shift ? viewpoint_shift(m, zero) : zero);
        if (!(scalar(depth) > 0.0)) return false;
        const T k = distortion(m, zero) / depth;
        xy[0] = k * P[0];
        xy[1] = k * P[1];
    } else {
        double rho_d;
        if (!solve_radius(md, std::sqrt(X * X + Y * Y), Z, use_shift, hint, &rho_d)) return false;
        const T R = sqrt(P[0] * P[0] + P[1] * P[1]);
        const T rho0(rho_d);
        T df, dg(0.0), g(0.0);
        const T f = distortion(m, rho0, &df);
        if (use_shift) g = viewpoint_shift(m, rho0, &dg);
        const T G = R * f - (P[2] - g) * rho0;
        const T dG = R * df - P[2] + g + rho0 * dg;
        const T k = (rho0 - G / dG) / R;
        xy[0] = k * P[0];
        xy[1] = k * P[1];
    }
    ideal_to_pixel(m, xy, uv);
    return true;
}

template <typename T>
bool project_direction(const Intrinsics<T>& m, const T direction[3], T uv[2])
{
    return project_point(m, direction, uv, false);
}

// Pixel -> ray: origin (0, 0, g(rho)) and unit direction. False beyond the
// valid radius or the homography's horizon.
template <typename T>
bool unproject(const Intrinsics<T>& m, const T uv[2], T origin[3], T direction[3])
{
    T xy[2];
    if (!pixel_to_ideal(m, uv, xy)) return false;
    const T rho2 = xy[0] * xy[0] + xy[1] * xy[1];
    const T rho = scalar(rho2) > 0.0 ? sqrt(rho2) : T(0.0);  // sqrt'(0) is infinite
    if (!(scalar(rho) <= m.rho_valid)) return false;
    const T f = distortion(m, rho);
    const T n = sqrt(rho2 + f * f);
    direction[0] = xy[0] / n;
    direction[1] = xy[1] / n;
    direction[2] = f / n;
    origin[0] = T(0.0);
    origin[1] = T(0.0);
    origin[2] = viewpoint_shift(m, rho);
    return true;
}

// ---- the optimiser's parameter vector --------------------------------------
// Free intrinsics, in this order:
//   sensor   IDENTITY:   c1 c2
//            AFFINE:     c1 c2 a1 a2              S = [[a1, a2], [0, 1]], q = 0
//            HOMOGRAPHY: c1 c2 a1 a2 p1 p2        S as affine, q = (p1 a1, p1 a2 + p2)
//   f_k      one per distortion power k (coefficient of t^k, px)
//   g_k      one per viewpoint-shift power k (coefficient of t^k, m)
// The affine stretch has a3 = 0: a rotation of the ideal plane about the axis
// is absorbed by the chart poses (Tezaur §2), and S[1][1] = 1 fixes the scale
// of the ideal plane against f. Every stretch with det > 0 is such an upper
// triangle times a rotation times a scale, so nothing is lost.
struct IntrinsicLayout {
    int sensor_kind = AXC_SENSOR_HOMOGRAPHY;
    std::vector<int> distortion_powers{0, 2, 4, 6, 8, 10};
    std::vector<int> shift_powers{2, 4};
    double rho_ref = 1000.0;

    int sensor_size() const
    {
        return sensor_kind == AXC_SENSOR_HOMOGRAPHY ? 6 : sensor_kind == AXC_SENSOR_AFFINE ? 4 : 2;
    }
    int size() const
    {
        return sensor_size() + (int)distortion_powers.size() + (int)shift_powers.size();
    }
    // "c1", "c2", "a1", "a2", "p1", "p2", "f0", "f2", ..., "g2", "g4", ...
    std::vector<std::string> names() const;
    // Parameter vector of p (rho_ref rescaled to ours); throws
    // std::invalid_argument if p is not of this layout's family.
    std::vector<double> pack(const axc_params& p) const;
    axc_params to_params(const double* x, uint32_t width, uint32_t height, double rho_max) const;

    template <typename T>
    Intrinsics<T> unpack(const T* x, double rho_valid) const
    {
        Intrinsics<T> m;
        m.centre[0] = x[0];
        m.centre[1] = x[1];
        m.stretch[0] = m.stretch[3] = T(1.0);
        if (sensor_kind != AXC_SENSOR_IDENTITY) {
            m.stretch[0] = x[2];
            m.stretch[1] = x[3];
        }
        if (sensor_kind == AXC_SENSOR_HOMOGRAPHY) {
            m.projective[0] = x[4] * x[2];
            m.projective[1] = x[4] * x[3] + x[5];
        }
        m.rho_ref = rho_ref;
        m.rho_valid = rho_valid;
        const T* c = x + sensor_size();
        fill(m.distortion, distortion_powers, c);
        fill(m.viewpoint_shift, shift_powers, c + distortion_powers.size());
        return m;
    }

private:
    template <typename T>
    static void fill(RadialPoly<T>& p, const std::vector<int>& powers, const T* c)
    {
        p.count = 0;
        p.even_only = true;
        for (int k : powers) p.even_only = p.even_only && k % 2 == 0;
        for (size_t i = 0; i < powers.size(); ++i) {
            const int slot = p.even_only ? powers[i] / 2 : powers[i];
            p.c[slot] = c[i];
            if (slot + 1 > p.count) p.count = slot + 1;
        }
    }
};

// The most free intrinsics of a layout calibrate() builds: the homography
// sensor's 6, every even distortion power and every even shift power up to
// AXC_POLY_MAX_DEGREE. Its largest intrinsics block; uncertainty's Jet size.
constexpr int kMaxIntrinsics = 6 + (AXC_POLY_MAX_DEGREE / 2 + 1) + AXC_POLY_MAX_DEGREE / 2;

}  // namespace axcam
