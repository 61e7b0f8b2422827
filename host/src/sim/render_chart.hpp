// render_chart.hpp — rendered calibration-chart images with exact ground
// truth: a checkerboard or ChArUco board (board.hpp) printed on white paper,
// at a chart pose (session.hpp), seen through a camera given by its pixel rays
// (chart_camera.hpp's ChartCamera, so a non-central lens's viewpoint shift is
// in the picture), in front of a lightly textured mid-grey background.
//
// Image formation (docs/rendering.md): N x N ray samples over each pixel's
// area -> intersection with the chart plane Z = 0 -> texture (analytic squares,
// or OpenCV's drawn ChArUco board looked up by chart coordinates) -> mean ->
// Gaussian optical blur -> vignetting -> Gaussian noise (deterministic from the
// seed) -> 8-bit GREY. Pixel (0, 0) is the centre of the top-left pixel, as in
// the observations, so a corner the truth projects to (u, v) is drawn there.
//
// Labelling: the drawn corner (i, j) is board.hpp's corner id j * cols + i at
// chart (i * square, j * square); for ChArUco the markers are placed so that
// OpenCV's interpolated ChArUco corner id k is board.hpp's id k.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/session.hpp"
#include "io/image_io.hpp"
#include "io/output_set.hpp"
#include "sim/chart_camera.hpp"
#include "sim/synth.hpp"
#include "vision/board.hpp"

namespace axcam {

// The image formation (chart_camera.hpp) and the paper around the pattern.
struct ChartRenderOptions : ImageFormation {
    double margin_squares = 1.0;  // white paper around the pattern, in squares
};

// Renders views of one board through one camera; caches the camera's rays
// (one per pixel centre, about 24 bytes per pixel), so reuse it for many
// views. Supersamples are taken only in pixels whose neighbourhood is not
// flat, with rays interpolated bilinearly between the cached pixel-centre rays
// (exact calls where a neighbour sees nothing). Thread-safe to call render()
// concurrently; render() itself uses `threads` threads (0: all cores).
class ChartRenderer {
public:
    ChartRenderer(const ChartCamera& camera, const BoardSpec& board, int threads = 0);
    ~ChartRenderer();
    ChartRenderer(const ChartRenderer&) = delete;
    ChartRenderer& operator=(const ChartRenderer&) = delete;

    // GREY image; pixels that see nothing are black (plus noise).
    // Throws std::invalid_argument for bad options.
    Image render(const Pose& pose, const ChartRenderOptions& options) const;

    const ChartCamera& camera() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// One view, without keeping the ray cache (builds a ChartRenderer).
Image render_chart_view(const ChartCamera& camera, const Pose& pose, const BoardSpec& board,
                        const ChartRenderOptions& options);

// The same with the camera's parts spelled out.
Image render_chart_view(const PixelRay& camera, uint32_t width, uint32_t height, const Pose& pose,
                        const BoardSpec& board, const ChartRenderOptions& options, double vignetting_radius_px,
                        double cx, double cy);

// One PNG per view of the session (observations' views, poses of the truth):
// DIR/images/<view name>.png ("view_%03d" if the truth has no names), rendered
// through the session's true lens at its image size; view k gets noise seed
// options.seed ^ k (held-out views continue the count). Creates DIR/images. One progress line per image on
// stderr. `written` (optional) receives the paths written, in view order.
// Held-out views are rendered too when `heldout` is set (their names).
// Throws std::runtime_error if a file cannot be written.
void render_session(const SynthResult& session, const BoardSpec& board, const ChartRenderOptions& options,
                    const std::string& dir, std::vector<std::string>* written = nullptr, bool heldout = false);
// The same, the images staged in outputs (on disk at outputs.commit()).
void render_session(const SynthResult& session, const BoardSpec& board, const ChartRenderOptions& options,
                    const std::string& dir, OutputSet& outputs, std::vector<std::string>* written = nullptr,
                    bool heldout = false);

}  // namespace axcam
