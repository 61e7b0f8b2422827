// gross_errors.cpp — the robust scale and threshold of gross_errors.hpp.
#include "calib/gross_errors.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <Eigen/Dense>

#include "core/stats.hpp"

namespace axcam {

namespace {

// The corners of a view in order of X, so that the nearest ones on the chart
// are found without comparing every pair (dense correspondences bring
// thousands per view).
class ChartNeighbours {
public:
    explicit ChartNeighbours(const std::vector<ChartResidual>& view) : view_(view), order_(view.size()), rank_(view.size())
    {
        std::iota(order_.begin(), order_.end(), size_t(0));
        std::sort(order_.begin(), order_.end(), [&](size_t a, size_t b) { return view[a].X < view[b].X; });
        for (size_t r = 0; r < order_.size(); ++r) rank_[order_[r]] = r;
    }
    // Indices of the n corners nearest to corner i among those `allowed`
    // (all if empty), i itself left out; nearest first.
    std::vector<size_t> nearest(size_t i, size_t n, const std::vector<bool>& allowed = {}) const
    {
        std::vector<std::pair<double, size_t>> best;  // sorted, at most n
        auto offer = [&](size_t k) {
            if (k == i || (!allowed.empty() && !allowed[k])) return;
            const double d = std::hypot(view_[k].X - view_[i].X, view_[k].Y - view_[i].Y);
            if (best.size() == n && d >= best.back().first) return;
            best.insert(std::upper_bound(best.begin(), best.end(), std::make_pair(d, k)), {d, k});
            if (best.size() > n) best.pop_back();
        };
        auto far = [&](size_t k) { return best.size() == n && std::fabs(view_[k].X - view_[i].X) >= best.back().first; };
        for (size_t r = rank_[i] + 1; r < order_.size() && !far(order_[r]); ++r) offer(order_[r]);
        for (size_t r = rank_[i]; r-- > 0 && !far(order_[r]);) offer(order_[r]);
        std::vector<size_t> out;
        for (const auto& b : best) out.push_back(b.second);
        return out;
    }

private:
    const std::vector<ChartResidual>& view_;
    std::vector<size_t> order_, rank_;
};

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

double grid_spacing_px(const std::vector<ChartResidual>& view)
{
    if (view.size() < 2) return 0;
    const ChartNeighbours near(view);
    std::vector<double> d;
    for (size_t i = 0; i < view.size(); ++i) {
        const ChartResidual& n = view[near.nearest(i, 1)[0]];
        d.push_back(std::hypot(n.u - view[i].u, n.v - view[i].v));
    }
    return quantile(std::move(d), 0.5);
}

std::vector<double> isolated_residuals(const std::vector<ChartResidual>& view, size_t neighbours)
{
    std::vector<double> out(view.size());
    if (view.size() < 5) {
        for (size_t i = 0; i < view.size(); ++i) out[i] = std::hypot(view[i].du, view[i].dv);
        return out;
    }
    // First look: astray beyond 3 sigma of the median scores (liberal: a
    // clean corner left out of the neighbourhoods costs little).
    const ChartNeighbours near(view);
    std::vector<double> first(view.size());
    for (size_t i = 0; i < view.size(); ++i) first[i] = median_score(view, i, near.nearest(i, neighbours));
    const double limit = 3 * rayleigh_sigma(first);
    std::vector<bool> clean(view.size());
    for (size_t i = 0; i < view.size(); ++i) clean[i] = first[i] <= limit;
    for (size_t i = 0; i < view.size(); ++i) {
        const double a = affine_score(view, i, near.nearest(i, neighbours, clean));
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
