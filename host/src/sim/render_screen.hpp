// render_screen.hpp — what a camera sees of a flat screen showing an image
// (e.g. a Gray-code pattern, gray_code.hpp) at a pose, through a camera given
// by its pixel rays (chart_camera.hpp's ChartCamera, e.g. chart_camera() of a
// ground-truth lens). The same image formation as render_chart.hpp: ray
// samples over each pixel's area -> screen plane -> screen pixel (sharp
// squares, nearest) -> mean -> Gaussian blur -> vignetting -> noise -> 8-bit
// GREY, with chart_camera.hpp's ImageFormation options.
//
// The screen lies in the chart frame (Z = 0, emitting towards -Z like the
// chart's front): screen pixel (i, j)'s centre at (i * pitch_x, j * pitch_y),
// pitch = size_m / size_px. Off the screen's active area the camera sees a
// dark bezel / dim room that does not change with the pattern.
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

namespace axcam {

struct ScreenSpec {
    uint32_t width_px = 0, height_px = 0;
    double width_m = 0, height_m = 0;  // the active area
};

// Renders one screen through one camera; caches the camera's pixel-centre
// rays. prepare(pose) intersects them with the screen once, so the many
// frames of a pattern sequence at one pose cost only texture look-ups.
class ScreenRenderer {
public:
    ScreenRenderer(const ChartCamera& camera, const ScreenSpec& screen, int threads = 0);
    ~ScreenRenderer();
    ScreenRenderer(const ScreenRenderer&) = delete;
    ScreenRenderer& operator=(const ScreenRenderer&) = delete;

    // The screen points (screen px, NaN where the front of the screen plane
    // is not seen) of every pixel centre at this pose.
    struct Prepared {
        Pose pose;
        std::vector<float> hits;  // 2 per pixel
    };
    Prepared prepare(const Pose& pose) const;

    // GREY image of `screen_image` (GREY, the screen's size) shown at the
    // prepared pose; throws std::invalid_argument for bad options or image.
    Image render(const Prepared& at, const Image& screen_image, const ImageFormation& options) const;

    // The exact screen point (screen px) of the ray of camera pixel (u, v),
    // on the plane (also beyond the active area); false if the ray misses the
    // plane's front.
    bool screen_point(const Pose& pose, double u, double v, double xy[2]) const;

    const ChartCamera& camera() const;
    const ScreenSpec& screen() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// A session's pattern sequence, rendered for every view pose of the truth:
// DIR/patterns/<view name>/pattern_NNN.png (+ patterns.json), frame k of view
// j with noise seed options.seed ^ (j * 1000003 + k). One progress line per
// view on stderr. The files are staged in outputs (on disk at
// outputs.commit()). Throws std::runtime_error if a file cannot be staged.
void render_session_patterns(const SynthResult& session, const ScreenSpec& screen, uint32_t min_stripe_px,
                             const ImageFormation& options, const std::string& dir, OutputSet& outputs);

}  // namespace axcam
