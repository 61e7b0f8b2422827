// gross_errors.cpp — the robust scale and threshold of gross_errors.hpp.
#include "calib/gross_errors.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "core/stats.hpp"

namespace axcam {

namespace {

// Indices of the n corners nearest to corner i on the chart among those
// `allowed` (all if empty), i itself left out.
std::vector<size_t> nearest(const std::vector<ChartResidual>& view, size_t i, size_t n,
                            const std::vector<bool>& allowed = {})
{
    std::vector<std::pair<double, size_t>> d;
    for (size_t k = 0; k < view.size(); ++k)
        if (k != i && (allowed.empty() || allowed[k]))
            d.push_back({std::hypot(view[k].X - view[i].X, view[k].Y - view[i].Y), k});
    n = std::min(n, d.size());
    std::partial_sort(d.begin(), d.begin() + long(n), d.end());
    std::vector<size_t> out;
    for (size_t k = 0; k < n; ++k) out.push_back(d[k].second);
    return out;
}

// |r_i - component-wise median of the neighbours' r|: the robust first look.
double median_score(const std::vector<ChartResidual>& view, size_t i, const std::vector<size_t>& near)
{
    std::vector<double> u, v;
    for (size_t k : near) u.push_back(view[k].du), v.push_back(view[k].dv);
    return std::hypot(view[i].du - quantile(u, 0.5), view[i].dv - quantile(v, 0.5));
}

// The affine fit of the neighbours' residuals, compared with corner i's
// (isolated_residuals); NaN if the neighbours do not span the plane.
double affine_score(const std::vector<ChartResidual>& view, size_t i, const std::vector<size_t>& near)
{
    if (near.size() < 4) return std::nan("");
    Eigen::MatrixXd A(near.size(), 3), R(near.size(), 2);
    for (size_t k = 0; k < near.size(); ++k) {
        const ChartResidual& c = view[near[k]];
        A.row((long)k) << 1.0, c.X - view[i].X, c.Y - view[i].Y;
        R.row((long)k) << c.du, c.dv;
    }
    const Eigen::Matrix3d N = A.transpose() * A;
    const Eigen::FullPivLU<Eigen::Matrix3d> lu(N);
    if (lu.rank() < 3 || lu.rcond() < 1e-9) return std::nan("");
    const Eigen::Matrix<double, 3, 2> coef = lu.solve(A.transpose() * R);
    const double h = lu.inverse()(0, 0);
    return std::hypot(view[i].du - coef(0, 0), view[i].dv - coef(0, 1)) / std::sqrt(1 + h);
}

}  // namespace

std::vector<double> isolated_residuals(const std::vector<ChartResidual>& view, size_t neighbours)
{
    std::vector<double> out(view.size());
    if (view.size() < 5) {
        for (size_t i = 0; i < view.size(); ++i) out[i] = std::hypot(view[i].du, view[i].dv);
        return out;
    }
    // First look: astray beyond 3 sigma of the median scores (liberal: a
    // clean corner left out of the neighbourhoods costs little).
    std::vector<double> first(view.size());
    for (size_t i = 0; i < view.size(); ++i) first[i] = median_score(view, i, nearest(view, i, neighbours));
    const double limit = 3 * rayleigh_sigma(first);
    std::vector<bool> clean(view.size());
    for (size_t i = 0; i < view.size(); ++i) clean[i] = first[i] <= limit;
    for (size_t i = 0; i < view.size(); ++i) {
        const double a = affine_score(view, i, nearest(view, i, neighbours, clean));
        out[i] = std::isfinite(a) ? a : first[i];
    }
    return out;
}

double rayleigh_sigma(std::vector<double> norms)
{
    if (norms.empty()) return 0;
    return quantile(std::move(norms), 0.5) / std::sqrt(2.0 * std::log(2.0));
}

GrossErrorThreshold gross_error_threshold(const std::vector<double>& norms, const GrossErrorRule& rule)
{
    GrossErrorThreshold t;
    t.sigma_px = rayleigh_sigma(norms);
    t.threshold_px = std::max(rule.k_sigma * t.sigma_px, rule.floor_px);
    t.above = (size_t)std::count_if(norms.begin(), norms.end(), [&](double e) { return e > t.threshold_px; });
    t.too_many = (double)t.above > rule.max_fraction * (double)norms.size();
    return t;
}

}  // namespace axcam
