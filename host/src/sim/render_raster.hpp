// render_raster.hpp — the image-formation steps the host tool's renderers
// share (render_chart.cpp: charts, render_screen.cpp: screens showing
// patterns): the camera's cached pixel-centre rays, rows split across
// threads, adaptive N-rooks supersampling, and the finishing of a linear
// image (optical blur, vignetting, noise, 8 bits). docs/rendering.md
// describes the model.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/session.hpp"
#include "io/image_io.hpp"
#include "sim/chart_camera.hpp"
#include "sim/synth.hpp"

namespace axcam {

// std::invalid_argument unless the options are in their ranges.
void check_image_formation(const ImageFormation& options);

// std::invalid_argument unless every number of the pose is finite.
void check_pose(const Pose& pose);

// work(y0, y1) on blocks of rows, on `threads` threads (<= 1: this one).
void parallel_rows(uint32_t height, int threads, const std::function<void(uint32_t, uint32_t)>& work);

// A camera with the ray of every pixel centre cached (about 24 bytes per
// pixel), and the threads its renderer uses.
struct PixelRays {
    ChartCamera camera;
    int threads = 1;
    std::vector<float> rays;     // origin (3) and direction (3) per pixel centre, i = y * width + x
    std::vector<uint8_t> valid;  // 1 where the camera sees (a finite ray)

    // std::invalid_argument without a ray function or outside 2..20000 px;
    // threads <= 0: all cores.
    PixelRays(const ChartCamera& camera, int threads);

    // The cached ray of pixel centre i.
    void at(size_t i, double o[3], double d[3]) const;

    // The ray through a sub-pixel position: bilinear between the cached
    // pixel-centre rays, or the camera itself where a neighbour is missing.
    bool interpolated(double px, double py, double o[3], double d[3]) const;
};

// The plane point (2 per pixel centre in `hits`, NaN: none) at a sub-pixel
// position, bilinear between the four pixel centres around it; false unless
// all four have one (the pixel -> plane map is smooth: the error is ~1e-4 px).
bool interpolate_hits(const std::vector<float>& hits, uint32_t width, uint32_t height, double px, double py,
                      double xy[2]);

// The mean over each pixel's area: N x N samples (N-rooks pattern) where the
// 3 x 3 neighbourhood of pixel-centre values `centre` (NaN: unseen) is not
// flat or not fully seen, the centre value elsewhere (unseen: 0).
// sample(px, py) gives the grey level at a point of the image.
cv::Mat supersample(uint32_t width, uint32_t height, const std::vector<float>& centre, int N, int threads,
                    const std::function<double(double, double)>& sample);

// Blur, motion blur (image_degradation.hpp), vignetting about (cx, cy) with
// radius vignetting_radius_px, noise (deterministic from options.seed, one
// stream per row), rounding to 8 bits, JPEG compression.
Image finish_grey(cv::Mat linear, const ChartCamera& camera, const ImageFormation& options, int threads);

// The file name of view k of a rendered session: the truth's view name, else
// the observations', else "view_%03zu".
std::string view_file_name(const SynthResult& session, size_t k);

// std::runtime_error if a view name cannot be a file name (empty, '/', "." or "..").
void check_view_file_name(const std::string& name);

}  // namespace axcam
