// stats.hpp — order statistics of samples, one copy for every part of the tool.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

namespace axcam {

// The q-quantile (0 <= q <= 1) with linear interpolation between order
// statistics (NumPy's default); 0 for no samples.
inline double quantile(std::vector<double> v, double q)
{
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    const double pos = q * double(v.size() - 1);
    const size_t i = size_t(pos);
    const double a = pos - double(i);
    return i + 1 < v.size() ? v[i] * (1 - a) + v[i + 1] * a : v[i];
}

// The sample nearest the q-quantile (rank round(q (n - 1))), found in linear
// time; reorders v. For q = 0.5 the upper median. v must not be empty.
inline double quantile_nearest(std::vector<double>& v, double q)
{
    const size_t k = size_t(std::lround(q * double(v.size() - 1)));
    std::nth_element(v.begin(), v.begin() + long(k), v.end());
    return v[k];
}

}  // namespace axcam
