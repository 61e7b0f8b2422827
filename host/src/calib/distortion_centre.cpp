// distortion_centre.cpp — Tardif et al. §V with a cheaper criterion: the
// radial constraint (11), x P2 − y P1 = 0 with (P1, P2) = M̄ (X, Y, 1), holds
// for every corner only about the true distortion centre (for central and
// axial cameras alike, since neither f nor g enters it). Its fit residual,
// measured as the distance of each corner from its radial line, is one
// criterion; HB's joint residual (14c), which also needs one f(rho) shared by
// all views, is the other (default). A coarse-to-fine grid finds the minimum.
// docs/distortion-centre.md.
#include "calib/distortion_centre.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

// GCC 12 reports false -Wmaybe-uninitialized inside Eigen's triangular products.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Dense>
#pragma GCC diagnostic pop

#include "calib/radial_constraint.hpp"

namespace axcam {

namespace {

const double kInf = std::numeric_limits<double>::infinity();
// Reweighting rounds turning the algebraic (11) fit into a distance fit.
const int kReweight = 2;

struct RadialFit {
    double ss = 0;  // sum of squared distances, px^2
    int dof = 0;    // corners - 5
};

// One view: (11) by SVD on normalised coordinates, rows reweighted by
// 1/|(P1, P2)| so that the residual becomes the distance of the corner from
// its radial line. ok = false for a degenerate view.
bool fit_view(const View& view, const double centre[2], double scale_px, RadialFit& out)
{
    const size_t n = view.corners.size();
    if (n < 8) return false;
    RadialSystem sys;
    if (rejected(radial_system(view, centre, scale_px, sys))) return false;
    const double X0 = sys.X0, Y0 = sys.Y0, s = sys.s;
    const Eigen::MatrixXd& base = sys.A;
    Eigen::VectorXd w = Eigen::VectorXd::Ones((Eigen::Index)n);
    Eigen::VectorXd h;
    for (int round = 0; round <= kReweight; ++round) {
        if (!radial_null_vector(w.asDiagonal() * base, h)) return false;
        // New weights 1/|(P1, P2)|, normalised to mean 1 (only ratios matter).
        double sum = 0;
        for (size_t i = 0; i < n; ++i) {
            const Corner& k = view.corners[i];
            const double Xh = (k.X - X0) / s, Yh = (k.Y - Y0) / s;
            const double P1 = h(0) * Xh + h(1) * Yh + h(2), P2 = h(3) * Xh + h(4) * Yh + h(5);
            w((Eigen::Index)i) = 1.0 / std::max(std::hypot(P1, P2), 1e-12);
            sum += w((Eigen::Index)i);
        }
        w *= (double)n / sum;
    }
    // Distance of (x, y) from the line through the origin along (P1, P2).
    out = RadialFit();
    for (size_t i = 0; i < n; ++i) {
        const Corner& k = view.corners[i];
        const double Xh = (k.X - X0) / s, Yh = (k.Y - Y0) / s;
        const double P1 = h(0) * Xh + h(1) * Yh + h(2), P2 = h(3) * Xh + h(4) * Yh + h(5);
        const double x = k.u - centre[0], y = k.v - centre[1];
        const double d = (x * P2 - y * P1) / std::max(std::hypot(P1, P2), 1e-300);
        out.ss += d * d;
    }
    out.dof = (int)n - 5;
    return true;
}

void image_centre(const Observations& obs, double c[2])
{
    c[0] = (obs.image_width - 1) / 2.0;
    c[1] = (obs.image_height - 1) / 2.0;
}

// One grid level: (2k + 1)^2 candidates around `mid`; values row-major, y outer.
struct Grid {
    int k = 0;
    double step = 0, mid[2] = {0, 0};
    std::vector<double> values;
    int best = 0;
};

template <class F>
Grid evaluate_grid(F&& criterion, const double mid[2], double half, double step)
{
    Grid g;
    g.k = (int)std::lround(half / step);
    g.step = step;
    g.mid[0] = mid[0];
    g.mid[1] = mid[1];
    const int n = 2 * g.k + 1;
    g.values.assign((size_t)n * (size_t)n, kInf);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const double c[2] = {mid[0] + (i - g.k) * step, mid[1] + (j - g.k) * step};
            const double v = criterion(c);
            const size_t at = (size_t)j * (size_t)n + (size_t)i;
            g.values[at] = std::isfinite(v) ? v : kInf;
            if (g.values[at] < g.values[(size_t)g.best]) g.best = (int)at;
        }
    return g;
}

void grid_point(const Grid& g, int at, double c[2])
{
    const int n = 2 * g.k + 1;
    c[0] = g.mid[0] + (at % n - g.k) * g.step;
    c[1] = g.mid[1] + (at / n - g.k) * g.step;
}

// Separable parabola through the best value and its 4 neighbours; the offset
// is kept inside the cell (a non-convex neighbourhood gives no offset).
void quadratic_offset(const Grid& g, double c[2])
{
    const int n = 2 * g.k + 1, i = g.best % n, j = g.best / n;
    auto at = [&](int a, int b) { return g.values[(size_t)b * (size_t)n + (size_t)a]; };
    auto vertex = [](double m, double z, double p) {
        const double curv = m - 2 * z + p;
        if (!(curv > 0) || !std::isfinite(curv)) return 0.0;
        return std::clamp(0.5 * (m - p) / curv, -0.5, 0.5);
    };
    if (i > 0 && i < n - 1) c[0] += g.step * vertex(at(i - 1, j), at(i, j), at(i + 1, j));
    if (j > 0 && j < n - 1) c[1] += g.step * vertex(at(i, j - 1), at(i, j), at(i, j + 1));
}

}  // namespace

double radial_criterion(const Observations& obs, const double centre[2])
{
    if (obs.views.empty()) throw std::invalid_argument("distortion centre: no views");
    // Image scale for conditioning only: half the image diagonal (or 1000 px).
    const double diag = 0.5 * std::hypot((double)obs.image_width, (double)obs.image_height);
    const double scale = diag > 0 ? diag : 1000.0;
    double ss = 0;
    int dof = 0;
    for (const View& v : obs.views) {
        RadialFit f;
        if (!fit_view(v, centre, scale, f)) continue;
        ss += f.ss;
        dof += f.dof;
    }
    if (dof <= 0) throw std::runtime_error("distortion centre: no usable view (each needs >= 8 non-collinear corners)");
    return std::sqrt(ss / dof);
}

double centre_criterion(const Observations& obs, const HbOptions& base, CentreCriterion criterion,
                        const double centre[2])
{
    if (criterion == CentreCriterion::radial) return radial_criterion(obs, centre);
    if (obs.views.empty()) throw std::invalid_argument("distortion centre: no views");
    HbOptions o = base;
    o.centre[0] = centre[0];
    o.centre[1] = centre[1];
    try {
        return hb_calibrate(obs, o).rms;
    } catch (const std::runtime_error& failed) {
        (void)failed;  // too few usable views at this centre: not a candidate
        return kInf;
    }
}

CentreSearchResult find_distortion_centre(const Observations& obs, const HbOptions& base,
                                          const CentreSearchOptions& options)
{
    if (obs.views.empty()) throw std::invalid_argument("distortion centre: no views");
    if (options.steps.empty() || options.steps.size() != options.half_widths.size())
        throw std::invalid_argument("distortion centre: half_widths and steps must be non-empty and of equal length");
    for (size_t l = 0; l < options.steps.size(); ++l)
        if (!(options.steps[l] > 0) || !(options.half_widths[l] >= options.steps[l]))
            throw std::invalid_argument("distortion centre: each step must be > 0 and <= its half-width");

    const auto t0 = std::chrono::steady_clock::now();
    CentreSearchResult r;
    auto criterion = [&](const double c[2]) {
        ++r.evaluations;
        return centre_criterion(obs, base, options.criterion, c);
    };
    double mid[2];
    if (std::isfinite(options.start[0]) && std::isfinite(options.start[1])) {
        mid[0] = options.start[0];
        mid[1] = options.start[1];
    } else {
        image_centre(obs, mid);
    }
    Grid g;
    for (size_t l = 0; l < options.steps.size(); ++l) {
        g = evaluate_grid(criterion, mid, options.half_widths[l], options.steps[l]);
        if (!std::isfinite(g.values[(size_t)g.best])) {
            // Let HB say why (e.g. fewer than 3 usable views) before the generic message.
            if (options.criterion == CentreCriterion::hb_rms) {
                HbOptions o = base;
                o.centre[0] = mid[0];
                o.centre[1] = mid[1];
                hb_calibrate(obs, o);
            }
            throw std::runtime_error("distortion centre: the criterion is not finite on the search grid");
        }
        if (l == 0) {
            r.surface = g.values;
            r.surface_n = 2 * g.k + 1;
            r.surface_step = g.step;
            r.surface_origin[0] = g.mid[0];
            r.surface_origin[1] = g.mid[1];
        }
        grid_point(g, g.best, mid);
    }
    r.centre[0] = mid[0];
    r.centre[1] = mid[1];
    r.criterion = g.values[(size_t)g.best];
    if (options.quadratic_refine) {
        double c[2] = {mid[0], mid[1]};
        quadratic_offset(g, c);
        const double v = criterion(c);
        if (v < r.criterion) {  // keep the refinement only if it helps
            r.centre[0] = c[0];
            r.centre[1] = c[1];
            r.criterion = v;
        }
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

Observations thin_for_centre_search(const Observations& obs, size_t per_view)
{
    Observations thin = obs;
    for (View& v : thin.views) {
        const size_t n = v.corners.size();
        if (per_view == 0 || n <= per_view) continue;
        std::vector<Corner> kept;
        for (size_t i = 0; i < per_view; ++i) kept.push_back(v.corners[i * n / per_view]);
        v.corners = kept;
    }
    return thin;
}

std::vector<double> criterion_surface(const Observations& obs, const HbOptions& base, CentreCriterion criterion,
                                      const double centre[2], int n, double step)
{
    if (n < 1 || !(step > 0)) throw std::invalid_argument("criterion_surface: n >= 1 and step > 0");
    std::vector<double> out((size_t)n * n);
    for (int iy = 0; iy < n; ++iy)
        for (int ix = 0; ix < n; ++ix) {
            const double c[2] = {centre[0] + (ix - (n - 1) / 2.0) * step, centre[1] + (iy - (n - 1) / 2.0) * step};
            out[(size_t)iy * n + ix] = centre_criterion(obs, base, criterion, c);
        }
    return out;
}

}  // namespace axcam
