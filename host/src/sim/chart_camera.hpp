// chart_camera.hpp — the camera that takes the renderers' pictures
// (render_chart.hpp: charts, render_screen.hpp: screens showing patterns)
// and the options of its image formation (docs/rendering.md).
#pragma once

#include <cstdint>

#include "core/session.hpp"
#include "sim/render.hpp"

namespace axcam {

// The camera: its pixel rays, image size and the vignetting centre and
// radius (the principal point and the image circle, or the half diagonal of
// a rectilinear lens; <= 0: no vignetting).
struct ChartCamera {
    PixelRay ray;
    uint32_t width = 0, height = 0;
    double cx = 0, cy = 0;
    double vignetting_radius_px = 0;
};

// A ground-truth lens as a ChartCamera (TruthModel::unproject, vignetting
// about (cx, cy) with the image circle as radius, or the half diagonal if it
// is smaller). The returned camera keeps its own copy of the model.
ChartCamera chart_camera(const TruthLens& lens);

// How a picture is formed from the scene: the mean over each pixel's area,
// optical blur, vignetting, noise.
struct ImageFormation {
    int supersampling = 4;       // samples per pixel along each axis, 1..16
    double blur_sigma_px = 0.6;  // Gaussian optical blur; 0: none
    double noise_sigma = 2.0;    // Gaussian noise, grey levels (independent of the level); 0: none
    double vignetting = 0.35;    // brightness lost at the vignetting radius (0..1), smooth falloff
    uint64_t seed = 1;           // noise seed
};

}  // namespace axcam
