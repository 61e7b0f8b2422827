// gross_errors.cpp — the robust scale and threshold of gross_errors.hpp.
#include "calib/gross_errors.hpp"

#include <algorithm>
#include <cmath>

#include "core/stats.hpp"

namespace axcam {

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
