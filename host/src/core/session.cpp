// session.cpp — checks of the session data (session.hpp).
#include "core/session.hpp"

#include <cmath>
#include <stdexcept>

namespace axcam {

void validate_truth_lens(const TruthLens& l)
{
    auto bad = [&](const std::string& what) {
        throw std::invalid_argument("truth lens \"" + l.name + "\": " + what);
    };
    const size_t n = l.theta_rad.size();
    if (l.image_width <= 0 || l.image_height <= 0) bad("image size must be positive");
    if (!std::isfinite(l.cx) || !std::isfinite(l.cy)) bad("principal point must be finite");
    if (n < 4 || l.radius_px.size() != n || l.shift_m.size() != n)
        bad("theta_rad, radius_px and shift_m need the same length, at least 4");
    for (size_t i = 0; i < n; ++i) {
        if (!std::isfinite(l.theta_rad[i]) || !std::isfinite(l.radius_px[i]) || !std::isfinite(l.shift_m[i]))
            bad("non-finite sample at index " + std::to_string(i));
        if (i > 0 && !(l.theta_rad[i] > l.theta_rad[i - 1] && l.radius_px[i] > l.radius_px[i - 1]))
            bad("theta_rad and radius_px must increase strictly (index " + std::to_string(i) + ")");
    }
    if (l.theta_rad[0] != 0 || l.radius_px[0] != 0 || l.shift_m[0] != 0)
        bad("theta_rad, radius_px and shift_m must start at 0");
    if (!(l.theta_rad.back() < M_PI)) bad("theta_rad must stay below pi");
    if (!(l.image_circle_px > 0 && l.image_circle_px <= l.radius_px.back()))
        bad("image_circle_px must be in (0, largest radius_px]");
}

}  // namespace axcam
