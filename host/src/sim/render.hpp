// render.hpp — pictures of a synthetic scene through a camera model: a room
// whose walls, floor and ceiling are checkerboards, ray traced from each
// pixel's ray (origin and direction from the runtime, so a non-central
// model's viewpoint shift is in the picture). Straight edges in the room make
// undistortion easy to judge by eye.
#pragma once

#include <cstdint>
#include <functional>

#include "axcam.h"
#include "io/image_io.hpp"

namespace axcam {

struct RoomOptions {
    int supersampling = 3;     // samples per pixel along each axis (anti-aliasing)
    double square_m = 0.25;    // checker square size on every surface
};

// Pixel -> ray (origin, unit direction) of the camera that takes the picture;
// false where it sees nothing.
using PixelRay = std::function<bool(const double pixel[2], double origin[3], double direction[3])>;

// GREY image of width x height; pixels the camera does not see are 0.
Image render_room(const PixelRay& camera, uint32_t width, uint32_t height, const RoomOptions& options = {});

// The same through a runtime model (its image size).
Image render_room(const axc_model& camera, const RoomOptions& options = {});

}  // namespace axcam
