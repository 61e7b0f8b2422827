// render.cpp — see render.hpp.
#include "sim/render.hpp"

#include <cmath>
#include <stdexcept>

#include "axcam_map.h"

namespace axcam {

namespace {

// The room in the camera frame (x right, y down, z forward), metres: the
// camera stands off centre so that no wall is seen square on.
constexpr double kLo[3] = {-2.0, -1.3, -2.0}, kHi[3] = {2.4, 1.2, 3.0};

// Grey level of the surface point p on the face `axis` = lo (side 0) or hi
// (side 1): a checkerboard in the two other coordinates, each face with its
// own pair of levels so the faces stay apart where they meet.
double shade(const double p[3], int axis, int side, double square)
{
    const int a = (axis + 1) % 3, b = (axis + 2) % 3;
    const long ia = long(std::floor(p[a] / square)), ib = long(std::floor(p[b] / square));
    const bool dark = ((ia + ib) & 1) != 0;
    static const double light_level[6] = {235, 215, 200, 225, 245, 190};
    static const double dark_level[6] = {35, 60, 25, 50, 70, 45};
    const int face = 2 * axis + side;
    return dark ? dark_level[face] : light_level[face];
}

// Nearest face of the box hit by origin + t dir, t > 0; the camera is inside.
double trace(const double o[3], const double d[3], double square)
{
    double best_t = INFINITY, level = 0;
    for (int axis = 0; axis < 3; ++axis) {
        if (d[axis] == 0) continue;
        for (int side = 0; side < 2; ++side) {
            const double wall = side ? kHi[axis] : kLo[axis];
            const double t = (wall - o[axis]) / d[axis];
            if (!(t > 0) || t >= best_t) continue;
            double p[3];
            bool inside = true;
            for (int k = 0; k < 3; ++k) {
                p[k] = o[k] + t * d[k];
                if (k != axis && (p[k] < kLo[k] - 1e-9 || p[k] > kHi[k] + 1e-9)) inside = false;
            }
            if (!inside) continue;
            best_t = t;
            level = shade(p, axis, side, square);
        }
    }
    return level;
}

}  // namespace

Image render_room(const PixelRay& camera, uint32_t width, uint32_t height, const RoomOptions& options)
{
    const int n = options.supersampling;
    if (n < 1 || n > 16) throw std::invalid_argument("render: supersampling must be 1..16");
    if (!(options.square_m > 0)) throw std::invalid_argument("render: square size must be > 0");
    Image img;
    img.format = AXC_PIXEL_GREY;
    img.width = width;
    img.height = height;
    img.pixels.assign(size_t(width) * height, 0);
    for (uint32_t y = 0; y < height; ++y)
        for (uint32_t x = 0; x < width; ++x) {
            double sum = 0;
            for (int j = 0; j < n; ++j)
                for (int i = 0; i < n; ++i) {
                    // sample positions spread evenly over the pixel's square
                    const double px[2] = {x + (i + 0.5) / n - 0.5, y + (j + 0.5) / n - 0.5};
                    double o[3], d[3];
                    if (camera(px, o, d)) sum += trace(o, d, options.square_m);
                }
            // samples outside the image circle count as black: the rim is anti-aliased too
            img.pixels[size_t(y) * width + x] = uint8_t(std::lround(sum / (n * n)));
        }
    return img;
}

Image render_room(const axc_model& camera, const RoomOptions& options)
{
    const PixelRay ray = [&camera](const double pixel[2], double origin[3], double direction[3]) {
        const float px[2] = {float(pixel[0]), float(pixel[1])};
        float o[3], d[3];
        if (axc_unproject(&camera, px, o, d) != AXC_OK) return false;
        for (int k = 0; k < 3; ++k) {
            origin[k] = o[k];
            direction[k] = d[k];
        }
        return true;
    };
    return render_room(ray, camera.image_width, camera.image_height, options);
}

}  // namespace axcam
