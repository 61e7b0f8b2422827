// model_math.cpp — the double-only parts of model_math.hpp: valid radius,
// the bracketed Newton solver of the corrected Tezaur (11), conversions.
#include "core/model_math.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace axcam {

namespace {

// d/drho atan2(rho, f) has the sign of f - rho f'.
double angle_growth(const Intrinsics<double>& m, double rho)
{
    double df;
    const double f = distortion(m, rho, &df);
    return f - rho * df;
}

void poly_from_params(RadialPoly<double>& out, const axc_radial_params& r, const char* what)
{
    out = RadialPoly<double>();
    if (r.kind == AXC_RADIAL_ZERO) return;
    if (r.kind != AXC_RADIAL_POLY)
        throw std::invalid_argument(std::string(what) + ": only polynomial radial functions");
    out.even_only = (r.power_mask & 0xAAAAAAAAu) == 0u;
    for (int k = 0; k <= AXC_POLY_MAX_DEGREE; ++k) {
        if (!((r.power_mask >> k) & 1u)) continue;
        const int slot = out.even_only ? k / 2 : k;
        out.c[slot] = r.value[k];
        out.count = std::max(out.count, slot + 1);
    }
}

// Coefficient of t^k of r, re-expressed for a new normalisation radius:
// c t^k with t = rho / old = c (new / old)^k (rho / new)^k.
double coefficient(const axc_radial_params& r, int k, double old_ref, double new_ref)
{
    if (r.kind == AXC_RADIAL_ZERO || !((r.power_mask >> k) & 1u)) return 0.0;
    return r.value[k] * std::pow(new_ref / old_ref, k);
}

}  // namespace

void set_radial_poly(axc_radial_params& r, const std::vector<int>& powers, const double* c)
{
    std::memset(&r, 0, sizeof r);
    if (powers.empty()) return;  // AXC_RADIAL_ZERO
    r.kind = AXC_RADIAL_POLY;
    for (size_t i = 0; i < powers.size(); ++i) {
        r.power_mask |= 1u << powers[i];
        r.value[powers[i]] = c[i];
    }
}

std::vector<int> radial_powers(const axc_radial_params& r)
{
    std::vector<int> powers;
    if (r.kind != AXC_RADIAL_POLY) return powers;
    for (int k = 0; k <= AXC_POLY_MAX_DEGREE; ++k)
        if ((r.power_mask >> k) & 1u) powers.push_back(k);
    return powers;
}

double valid_radius(const Intrinsics<double>& m, double limit)
{
    const int steps = 512;
    const double h = limit / steps;
    for (int j = 1; j <= steps; ++j) {
        const double rho = h * j;
        if (!(angle_growth(m, rho) > 0.0)) {
            double lo = rho - h, hi = rho;
            for (int i = 0; i < 60; ++i) {
                const double mid = 0.5 * (lo + hi);
                (angle_growth(m, mid) > 0.0 ? lo : hi) = mid;
            }
            return lo;
        }
    }
    return limit;
}

bool solve_radius(const Intrinsics<double>& m, double R, double Z, bool use_shift, double hint,
                  double* rho_out)
{
    auto G = [&](double rho, double* dG) {
        double df, g = 0.0, dg = 0.0;
        const double f = distortion(m, rho, &df);
        if (use_shift) g = viewpoint_shift(m, rho, &dg);
        *dG = R * df - Z + g + rho * dg;
        return R * f - (Z - g) * rho;
    };
    double lo = 0.0, hi = m.rho_valid, d_lo, d_hi;
    const double G_lo = G(lo, &d_lo), G_hi = G(hi, &d_hi);
    if (!(G_hi <= 0.0) || !(G_lo > 0.0) || !std::isfinite(hi)) return false;
    const double tol = 1e-13 * hi;
    double rho = (hint > lo && hint < hi) ? hint : hi * G_lo / (G_lo - G_hi);  // regula falsi
    for (int i = 0; i < 200; ++i) {
        double dG;
        const double value = G(rho, &dG);
        if (value > 0.0) lo = rho;
        else if (value < 0.0) hi = rho;
        else break;
        double next = rho - value / dG;
        const bool newton = next > lo && next < hi;
        if (!newton) next = 0.5 * (lo + hi);
        const bool done = newton ? std::fabs(next - rho) <= tol : hi - lo <= tol;
        rho = next;
        if (done) break;
    }
    *rho_out = rho;
    return true;
}

Intrinsics<double> intrinsics_from_params(const axc_params& p)
{
    Intrinsics<double> m;
    for (int i = 0; i < 2; ++i) m.centre[i] = p.centre[i];
    for (int i = 0; i < 4; ++i) m.stretch[i] = p.stretch[i];
    for (int i = 0; i < 2; ++i) m.projective[i] = p.projective[i];
    m.rho_ref = p.rho_ref;
    poly_from_params(m.distortion, p.distortion, "distortion");
    poly_from_params(m.viewpoint_shift, p.viewpoint_shift, "viewpoint_shift");
    m.rho_valid = valid_radius(m, p.rho_max);
    return m;
}

std::vector<std::string> IntrinsicLayout::names() const
{
    static const char* sensor[6] = {"c1", "c2", "a1", "a2", "p1", "p2"};
    std::vector<std::string> n(sensor, sensor + sensor_size());
    for (int k : distortion_powers) n.push_back("f" + std::to_string(k));
    for (int k : shift_powers) n.push_back("g" + std::to_string(k));
    return n;
}

std::vector<double> IntrinsicLayout::pack(const axc_params& p) const
{
    auto fail = [](const std::string& why) { throw std::invalid_argument("IntrinsicLayout::pack: " + why); };
    const double* S = p.stretch;
    const double* q = p.projective;
    if (!(p.rho_ref > 0.0)) fail("rho_ref must be positive");
    if (sensor_kind != AXC_SENSOR_IDENTITY && (S[2] != 0.0 || S[3] != 1.0))
        fail("the stretch must be [[a1, a2], [0, 1]]");
    if (sensor_kind == AXC_SENSOR_IDENTITY && (S[0] != 1.0 || S[1] != 0.0 || S[2] != 0.0 || S[3] != 1.0))
        fail("the stretch must be the identity");
    if (sensor_kind != AXC_SENSOR_HOMOGRAPHY && (q[0] != 0.0 || q[1] != 0.0))
        fail("a projective sensor needs the homography layout");
    std::vector<double> x{p.centre[0], p.centre[1]};
    if (sensor_kind != AXC_SENSOR_IDENTITY) {
        x.push_back(S[0]);
        x.push_back(S[1]);
    }
    if (sensor_kind == AXC_SENSOR_HOMOGRAPHY) {
        const double p1 = q[0] / S[0];  // q = (p1 a1, p1 a2 + p2)
        x.push_back(p1);
        x.push_back(q[1] - p1 * S[1]);
    }
    auto radial = [&](const axc_radial_params& r, const std::vector<int>& powers, const char* what) {
        if (r.kind != AXC_RADIAL_ZERO && r.kind != AXC_RADIAL_POLY)
            fail(std::string(what) + " must be a polynomial");
        for (int k = 0; k <= AXC_POLY_MAX_DEGREE; ++k) {
            const bool ours = std::find(powers.begin(), powers.end(), k) != powers.end();
            if (!ours && coefficient(r, k, 1.0, 1.0) != 0.0)
                fail(std::string(what) + " has the power t^" + std::to_string(k) + " this layout lacks");
        }
        for (int k : powers) x.push_back(coefficient(r, k, p.rho_ref, rho_ref));
    };
    radial(p.distortion, distortion_powers, "distortion");
    radial(p.viewpoint_shift, shift_powers, "viewpoint_shift");
    return x;
}

axc_params IntrinsicLayout::to_params(const double* x, uint32_t width, uint32_t height,
                                      double rho_max) const
{
    axc_params p;
    axc_params_defaults(&p, width, height, x[0], x[1]);
    p.sensor_kind = sensor_kind;
    const Intrinsics<double> m = unpack(x, rho_max);
    for (int i = 0; i < 4; ++i) p.stretch[i] = m.stretch[i];
    for (int i = 0; i < 2; ++i) p.projective[i] = m.projective[i];
    p.rho_ref = rho_ref;
    p.rho_max = rho_max;
    set_radial_poly(p.distortion, distortion_powers, x + sensor_size());
    set_radial_poly(p.viewpoint_shift, shift_powers, x + sensor_size() + distortion_powers.size());
    return p;
}

}  // namespace axcam
