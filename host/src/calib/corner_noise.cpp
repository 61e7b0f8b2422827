// corner_noise.cpp — local quadratic fits on the chart, the robust spread of
// their residuals (corner_noise.hpp).
#include "calib/corner_noise.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <vector>

#include <Eigen/Dense>

#include "core/stats.hpp"

namespace axcam {

namespace {

constexpr int kTerms = 6;            // 1, x, y, x^2, xy, y^2
constexpr double kMadToSigma = 1.4826;  // 1 / Phi^-1(3/4): sigma of a normal from its median |x|

// The view's pitch on the chart: the median distance from a corner to its
// nearest neighbour, over up to 200 corners (0 for fewer than 2).
double chart_pitch(const std::vector<Corner>& K)
{
    const size_t n = K.size();
    if (n < 2) return 0;
    std::vector<double> nn;
    for (size_t i = 0; i < n; i += std::max<size_t>(1, n / 200)) {
        double best = INFINITY;
        for (size_t j = 0; j < n; ++j)
            if (j != i) best = std::min(best, std::hypot(K[j].X - K[i].X, K[j].Y - K[i].Y));
        nn.push_back(best);
    }
    return quantile_nearest(nn, 0.5);
}

// Do the view's chart points form a grid of corners, i.e. lie (to 1 % of the
// pitch) on the lattice of that pitch through the first corner, within a
// million pitches of it? Chart corners do; dense correspondences (exact
// pixels, measured screen points) do not.
bool on_lattice(const std::vector<Corner>& K, double pitch)
{
    auto off = [&](double d) {
        const double steps = d / pitch;
        return !(std::fabs(steps) <= 1e6) || std::fabs(steps - std::round(steps)) > 0.01;
    };
    for (const Corner& c : K)
        if (off(c.X - K[0].X) || off(c.Y - K[0].Y)) return false;
    return true;
}

// The corners of a view in square cells of the chart plane, for neighbour look-ups.
class ChartCells {
public:
    ChartCells(const std::vector<Corner>& K, double cell) : K_(K), cell_(cell)
    {
        for (size_t i = 0; i < K.size(); ++i) cells_[key(cell_of(K[i].X), cell_of(K[i].Y))].push_back(i);
    }
    // The corners within `radius` (<= cell) of corner i, i included.
    std::vector<size_t> near(size_t i, double radius) const
    {
        std::vector<size_t> out;
        const long long cx = cell_of(K_[i].X), cy = cell_of(K_[i].Y);
        for (long long gx = cx - 1; gx <= cx + 1; ++gx)
            for (long long gy = cy - 1; gy <= cy + 1; ++gy) {
                const auto it = cells_.find(key(gx, gy));
                if (it == cells_.end()) continue;
                for (size_t j : it->second)
                    if (std::hypot(K_[j].X - K_[i].X, K_[j].Y - K_[i].Y) <= radius) out.push_back(j);
            }
        return out;
    }

private:
    long long cell_of(double x) const { return (long long)std::floor(x / cell_); }
    // gx in the high word, gy in the low one; shifted as unsigned (a negative
    // cell index shifted as signed is undefined).
    static long long key(long long gx, long long gy)
    {
        return (long long)(((unsigned long long)gx << 32) ^ (unsigned long long)(unsigned)(int)gy);
    }
    const std::vector<Corner>& K_;
    double cell_;
    std::unordered_map<long long, std::vector<size_t>> cells_;
};

// The quadratic fit of u and v over corner i's neighbours (chart offsets in
// pitches), i included: the residuals at i divided by sqrt(1 - h), h the
// fit's leverage at i, so that each has the corners' variance. False if the
// neighbours do not span a quadratic with 3 degrees of freedom left.
bool standardised_residual(const std::vector<Corner>& K, size_t i, const std::vector<size_t>& near, double pitch,
                           double r[2])
{
    const int m = (int)near.size();
    if (m < kTerms + 3) return false;
    using Design = Eigen::Matrix<double, Eigen::Dynamic, kTerms>;
    using Normal = Eigen::Matrix<double, kTerms, kTerms>;
    Design A(m, kTerms);
    Eigen::Matrix<double, Eigen::Dynamic, 2> b(m, 2);
    for (int k = 0; k < m; ++k) {
        const Corner& c = K[near[k]];
        const double x = (c.X - K[i].X) / pitch, y = (c.Y - K[i].Y) / pitch;
        A.row(k) << 1, x, y, x * x, x * y, y * y;
        b.row(k) << c.u, c.v;
    }
    const Normal N = A.transpose() * A;
    const Eigen::LDLT<Normal> ldlt(N);
    const Eigen::Matrix<double, kTerms, 1> d = ldlt.vectorD();
    if (ldlt.info() != Eigen::Success || !(d.minCoeff() > 1e-9 * d.maxCoeff())) return false;
    const Eigen::Matrix<double, kTerms, 2> coef = ldlt.solve(A.transpose() * b);
    const double h = ldlt.solve(Eigen::Matrix<double, kTerms, 1>::Unit(0))(0);  // corner i's row is (1, 0, ..., 0)
    if (!(h < 0.95)) return false;
    for (int a = 0; a < 2; ++a) r[a] = ((a ? K[i].v : K[i].u) - coef(0, a)) / std::sqrt(1 - h);
    return std::isfinite(r[0]) && std::isfinite(r[1]);
}

// One view's standardised residuals, appended to `out`; false if its chart
// points are not a grid of corners.
bool view_residuals(const std::vector<Corner>& K, const NoiseOptions& o, std::vector<double>& out)
{
    const double pitch = chart_pitch(K);
    if (!(pitch > 0) || !on_lattice(K, pitch)) return false;
    const double radius = o.radius * pitch;
    const ChartCells cells(K, radius);
    const size_t stride = std::max<size_t>(1, K.size() / std::max<size_t>(1, o.max_fits_per_view));
    for (size_t i = 0; i < K.size(); i += stride) {
        double r[2];
        if (!standardised_residual(K, i, cells.near(i, radius), pitch, r)) continue;
        out.push_back(std::fabs(r[0]));
        out.push_back(std::fabs(r[1]));
    }
    return true;
}

}  // namespace

NoiseEstimate estimate_corner_noise(const Observations& obs, const NoiseOptions& o)
{
    std::vector<double> abs_r;
    size_t grids = 0;
    for (const View& v : obs.views) grids += view_residuals(v.corners, o, abs_r);
    NoiseEstimate e;
    e.fits = abs_r.size() / 2;
    if (e.fits < o.min_fits) {
        e.sigma_px = NAN;
        e.why_not = grids == 0 ? "no view's chart points form a grid of corners (dense correspondences)"
                               : std::to_string(e.fits) + " corners have their 3 x 3 neighbours on the chart, " +
                                     std::to_string(o.min_fits) + " needed";
        return e;
    }
    e.sigma_px = kMadToSigma * quantile_nearest(abs_r, 0.5);
    return e;
}

}  // namespace axcam
