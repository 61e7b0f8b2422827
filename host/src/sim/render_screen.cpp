// render_screen.cpp — see render_screen.hpp and docs/dense-correspondences.md.
#include "sim/render_screen.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "axcam_map.h"
#include "io/json_io.hpp"
#include "sim/render_raster.hpp"
#include "vision/gray_code.hpp"

namespace axcam {

namespace {

// Grey levels before vignetting and noise: an LCD's black is not black.
constexpr double kScreenBlack = 20, kScreenWhite = 230;
constexpr double kBezel = 12;            // the frame around the active area, and the screen's back
constexpr double kRoom = 45;             // what the camera sees past the screen plane

}  // namespace

struct ScreenRenderer::Impl {
    PixelRays rays;  // the camera and its pixel-centre rays
    ScreenSpec screen;

    Impl(const ChartCamera& camera, const ScreenSpec& s, int threads) : rays(camera, threads), screen(s) {}

    // Camera-frame ray -> screen px on the plane's front; false otherwise.
    bool hit(const double o[3], const double d[3], const Pose& pose, double xy[2]) const
    {
        // chart frame: P_chart = R^T (P_camera - t)
        const double q[3] = {o[0] - pose.t[0], o[1] - pose.t[1], o[2] - pose.t[2]};
        double oc[3], dc[3];
        for (int i = 0; i < 3; ++i) {
            oc[i] = pose.R[i] * q[0] + pose.R[3 + i] * q[1] + pose.R[6 + i] * q[2];
            dc[i] = pose.R[i] * d[0] + pose.R[3 + i] * d[1] + pose.R[6 + i] * d[2];
        }
        if (dc[2] == 0 || oc[2] >= 0) return false;  // the front faces chart -Z
        const double s = -oc[2] / dc[2];
        if (!(s > 0)) return false;
        xy[0] = (oc[0] + s * dc[0]) * screen.width_px / screen.width_m;
        xy[1] = (oc[1] + s * dc[1]) * screen.height_px / screen.height_m;
        return std::isfinite(xy[0]) && std::isfinite(xy[1]);
    }

    double level(const double xy[2], const Image& img) const
    {
        const double fx = std::floor(xy[0] + 0.5), fy = std::floor(xy[1] + 0.5);
        if (fx < 0 || fy < 0 || fx >= screen.width_px || fy >= screen.height_px) return kBezel;
        const uint8_t p = img.pixels[size_t(fy) * img.width + size_t(fx)];
        return kScreenBlack + (kScreenWhite - kScreenBlack) * p / 255.0;
    }
};

ScreenRenderer::ScreenRenderer(const ChartCamera& camera, const ScreenSpec& screen, int threads)
    : impl_(new Impl(camera, screen, threads))
{
    if (screen.width_px < 2 || screen.height_px < 2 || !(screen.width_m > 0) || !(screen.height_m > 0) ||
        !std::isfinite(screen.width_m) || !std::isfinite(screen.height_m))
        throw std::invalid_argument("render: bad screen");
}

ScreenRenderer::~ScreenRenderer() = default;

const ChartCamera& ScreenRenderer::camera() const { return impl_->rays.camera; }
const ScreenSpec& ScreenRenderer::screen() const { return impl_->screen; }

bool ScreenRenderer::screen_point(const Pose& pose, double u, double v, double xy[2]) const
{
    const double p[2] = {u, v};
    double o[3], d[3];
    return impl_->rays.camera.ray(p, o, d) && impl_->hit(o, d, pose, xy);
}

ScreenRenderer::Prepared ScreenRenderer::prepare(const Pose& pose) const
{
    const Impl& m = *impl_;
    check_pose(pose);
    Prepared p;
    p.pose = pose;
    const ChartCamera& cam = m.rays.camera;
    p.hits.assign(2 * size_t(cam.width) * cam.height, NAN);
    parallel_rows(cam.height, m.rays.threads, [&](uint32_t y0, uint32_t y1) {
        for (size_t i = size_t(y0) * cam.width; i < size_t(y1) * cam.width; ++i) {
            if (!m.rays.valid[i]) continue;
            double o[3], d[3], xy[2];
            m.rays.at(i, o, d);
            if (m.hit(o, d, pose, xy)) {
                p.hits[2 * i] = float(xy[0]);
                p.hits[2 * i + 1] = float(xy[1]);
            }
        }
    });
    return p;
}

Image ScreenRenderer::render(const Prepared& at, const Image& img, const ImageFormation& o) const
{
    const Impl& m = *impl_;
    const uint32_t W = m.rays.camera.width, H = m.rays.camera.height;
    const size_t n = size_t(W) * H;
    check_image_formation(o);
    if (img.format != AXC_PIXEL_GREY || img.width != m.screen.width_px || img.height != m.screen.height_px ||
        img.pixels.size() != size_t(img.width) * img.height)
        throw std::invalid_argument("render: the screen image must be GREY at the screen's size");
    if (at.hits.size() != 2 * n) throw std::invalid_argument("render: prepared for another camera");

    // 1. one sample per pixel centre: NaN where the camera sees nothing
    std::vector<float> centre(n, NAN);
    for (size_t i = 0; i < n; ++i) {
        if (!m.rays.valid[i]) continue;
        const double xy[2] = {at.hits[2 * i], at.hits[2 * i + 1]};
        centre[i] = std::isnan(xy[0]) ? float(kRoom) : float(m.level(xy, img));
    }
    // a supersample: its screen point interpolated bilinearly between the four
    // pixel centres around it where all see the plane (the map is smooth),
    // else its own ray
    auto sample = [&](double px, double py) {
        double xy[2], oo[3], dd[3];
        if (interpolate_hits(at.hits, W, H, px, py, xy)) return m.level(xy, img);
        const double p[2] = {px, py};
        if (!m.rays.camera.ray(p, oo, dd)) return 0.0;  // unseen samples are black: the rim is anti-aliased
        return m.hit(oo, dd, at.pose, xy) ? m.level(xy, img) : kRoom;
    };

    // 2. the mean over the pixel's area, 3. blur, 4. vignetting, 5. noise,
    // 8 bits: as for charts (render_raster.hpp)
    return finish_grey(supersample(W, H, centre, o.supersampling, m.rays.threads, sample), m.rays.camera, o,
                       m.rays.threads);
}

void render_session_patterns(const SynthResult& session, const ScreenSpec& screen, uint32_t min_stripe_px,
                             const ImageFormation& options, const std::string& dir, OutputSet& outputs)
{
    const PatternSequence seq = make_pattern_sequence(screen.width_px, screen.height_px, min_stripe_px);
    std::vector<Image> frames;
    for (size_t k = 0; k < seq.frames.size(); ++k) frames.push_back(pattern_image(seq, k));
    const Truth& truth = session.truth;
    const ScreenRenderer renderer(chart_camera(truth.lens), screen);
    namespace fs = std::filesystem;
    for (size_t j = 0; j < truth.poses.size(); ++j) {
        const std::string name = view_file_name(session, j);
        check_view_file_name(name);
        const fs::path out = fs::path(dir) / "patterns" / name;
        outputs.add((out / "patterns.json").string(), pattern_sequence_json(seq));  // makes the folder
        const ScreenRenderer::Prepared at = renderer.prepare(truth.poses[j]);
        for (size_t k = 0; k < frames.size(); ++k) {
            ImageFormation o = options;
            o.seed = options.seed ^ (uint64_t(j) * 1000003u + k);
            write_png(outputs, (out / seq.frames[k].file).string(), renderer.render(at, frames[k], o));
        }
        std::fprintf(stderr, "render: patterns %zu/%zu -> %s\n", j + 1, truth.poses.size(), out.string().c_str());
    }
}

}  // namespace axcam
