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
// optical blur, motion blur, vignetting, noise, JPEG compression
// (image_degradation.hpp: the hard cases, all off by default).
struct ImageFormation {
    int supersampling = 4;       // samples per pixel along each axis, 1..16
    double blur_sigma_px = 0.6;  // Gaussian optical blur; 0: none
    // > blur_sigma_px: each image's blur drawn uniformly from
    // [blur_sigma_px, blur_max_sigma_px] by its seed (focus varying with the view)
    double blur_max_sigma_px = 0;
    double motion_blur_px = 0;   // > 0: each image moved by up to this many px, drawn length and direction
    double noise_sigma = 2.0;    // Gaussian noise, grey levels (independent of the level); 0: none
    double vignetting = 0.35;    // brightness lost at the vignetting radius (0..1), smooth falloff
    int jpeg_quality = 0;        // 1..100: the 8-bit image through JPEG at this quality; 0: none
    uint64_t seed = 1;           // seed of the noise and of the per-image draws
};

}  // namespace axcam
