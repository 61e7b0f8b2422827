// dropped_corners.cpp — counting and saying the dropped corners (dropped_corners.hpp).
#include "calib/dropped_corners.hpp"

#include "core/format.hpp"

namespace axcam {

std::vector<ViewDrops> drops_by_view(const CalibrationResult& r)
{
    std::vector<ViewDrops> out;
    for (size_t j = 0; j < r.corner_dropped.size(); ++j) {
        ViewDrops d{j, {}};
        for (size_t i = 0; i < r.corner_dropped[j].size(); ++i)
            if (r.corner_dropped[j][i]) d.corners.push_back(i);
        if (!d.corners.empty()) out.push_back(std::move(d));
    }
    return out;
}

size_t dropped_count(const CalibrationResult& r)
{
    size_t n = 0;
    for (const ViewDrops& d : drops_by_view(r)) n += d.corners.size();
    return n;
}

std::string dropped_summary(const Observations& obs, const CalibrationResult& r, size_t names)
{
    const std::vector<ViewDrops> views = drops_by_view(r);
    if (views.empty()) return {};
    const size_t n = dropped_count(r);
    std::string s = std::to_string(n) + (n == 1 ? " corner" : " corners") + " dropped as gross errors (> " +
                    fmt("%.2f", r.dropped_above_px) + " px";
    s += r.residual_sigma_px > 0 ? " = " + fmt("%.1f", r.dropped_above_px / r.residual_sigma_px) + " sigma, sigma " +
                                       fmt("%.3f", r.residual_sigma_px) + " px):"
                                 : ", the fixed threshold):";
    for (size_t k = 0; k < views.size() && k < names; ++k) {
        const std::string& name = obs.views[views[k].view].name;
        s += std::string(k ? ", " : " ") + (name.empty() ? "view " + std::to_string(views[k].view) : name) + " (" +
             std::to_string(views[k].corners.size()) + ")";
    }
    if (views.size() > names) s += " and " + std::to_string(views.size() - names) + " more views";
    return s;
}

}  // namespace axcam
