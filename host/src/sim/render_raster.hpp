// render_raster.hpp — the image-formation steps the host tool's renderers
// share (render_chart.cpp: charts, render_screen.cpp: screens showing
// patterns): rows split across threads, adaptive N-rooks supersampling, and
// the finishing of a linear image (optical blur, vignetting, noise, 8 bits).
// docs/rendering.md describes the model.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include <opencv2/core.hpp>

#include "io/image_io.hpp"
#include "sim/render_chart.hpp"

namespace axcam {

// work(y0, y1) on blocks of rows, on `threads` threads (<= 1: this one).
void parallel_rows(uint32_t height, int threads, const std::function<void(uint32_t, uint32_t)>& work);

// The ray of every pixel centre: rays[6 i ..] = origin, direction (float),
// valid[i] = 1 where the camera sees (a finite ray), i = y * width + x.
void cache_pixel_rays(const ChartCamera& camera, int threads, std::vector<float>& rays, std::vector<uint8_t>& valid);

// The mean over each pixel's area: N x N samples (N-rooks pattern) where the
// 3 x 3 neighbourhood of pixel-centre values `centre` (NaN: unseen) is not
// flat or not fully seen, the centre value elsewhere (unseen: 0).
// sample(px, py) gives the grey level at a point of the image.
cv::Mat supersample(uint32_t width, uint32_t height, const std::vector<float>& centre, int N, int threads,
                    const std::function<double(double, double)>& sample);

// Blur, vignetting about (cx, cy) with radius vignetting_radius_px, noise
// (deterministic from options.seed, one stream per row), rounding to 8 bits.
Image finish_grey(cv::Mat linear, const ChartCamera& camera, const ChartRenderOptions& options, int threads);

}  // namespace axcam
