// chart_camera.cpp — see chart_camera.hpp.
#include "sim/chart_camera.hpp"

#include <algorithm>
#include <cmath>
#include <memory>

#include "sim/truth_lens.hpp"

namespace axcam {

ChartCamera chart_camera(const TruthLens& lens)
{
    auto model = std::make_shared<const TruthModel>(lens);
    ChartCamera c;
    c.ray = [model](const double pixel[2], double origin[3], double direction[3]) {
        return model->unproject(pixel, origin, direction);
    };
    c.width = uint32_t(lens.image_width);
    c.height = uint32_t(lens.image_height);
    c.cx = lens.cx;
    c.cy = lens.cy;
    double far = 0;  // the image corner farthest from the principal point
    for (double u : {-0.5, lens.image_width - 0.5})
        for (double v : {-0.5, lens.image_height - 0.5}) far = std::max(far, std::hypot(u - lens.cx, v - lens.cy));
    c.vignetting_radius_px = std::min(lens.image_circle_px, far);
    return c;
}

}  // namespace axcam
