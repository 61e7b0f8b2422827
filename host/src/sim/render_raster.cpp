// render_raster.cpp — see render_raster.hpp.
#include "sim/render_raster.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <thread>

#include <opencv2/imgproc.hpp>

#include "axcam_map.h"
#include "core/rng.hpp"
#include "sim/image_degradation.hpp"

namespace axcam {
namespace {

constexpr double kFlatTolerance = 1.0;  // grey levels: a 3x3 neighbourhood this flat is not supersampled

uint64_t splitmix64(uint64_t x)
{
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

// Flat: all nine neighbours seen and within the tolerance, or none seen.
bool flat_at(const std::vector<float>& centre, uint32_t W, uint32_t H, uint32_t x, uint32_t y)
{
    float lo = INFINITY, hi = -INFINITY;
    int unseen = 0, seen = 0;
    for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
            const long xx = long(x) + dx, yy = long(y) + dy;
            if (xx < 0 || yy < 0 || xx >= long(W) || yy >= long(H)) continue;
            const float c = centre[size_t(yy) * W + size_t(xx)];
            if (std::isnan(c)) {
                ++unseen;
                continue;
            }
            ++seen;
            lo = std::min(lo, c);
            hi = std::max(hi, c);
        }
    return seen == 0 || (unseen == 0 && hi - lo <= kFlatTolerance);
}

}  // namespace

void check_image_formation(const ImageFormation& o)
{
    if (o.supersampling < 1 || o.supersampling > 16) throw std::invalid_argument("render: supersampling must be 1..16");
    if (!(o.blur_sigma_px >= 0) || o.blur_sigma_px > 20) throw std::invalid_argument("render: blur sigma must be 0..20 px");
    if (!(o.noise_sigma >= 0) || o.noise_sigma > 100) throw std::invalid_argument("render: noise sigma must be 0..100");
    if (!(o.vignetting >= 0 && o.vignetting <= 1)) throw std::invalid_argument("render: vignetting must be 0..1");
    check_degradation(o);
}

void check_pose(const Pose& pose)
{
    for (double v : pose.R)
        if (!std::isfinite(v)) throw std::invalid_argument("render: pose is not finite");
    for (double v : pose.t)
        if (!std::isfinite(v)) throw std::invalid_argument("render: pose is not finite");
}

void parallel_rows(uint32_t height, int threads, const std::function<void(uint32_t, uint32_t)>& work)
{
    constexpr uint32_t kBlock = 16;
    std::atomic<uint32_t> next{0};
    auto run = [&] {
        for (;;) {
            const uint32_t y0 = next.fetch_add(kBlock);
            if (y0 >= height) return;
            work(y0, std::min(height, y0 + kBlock));
        }
    };
    std::vector<std::thread> pool;
    for (int i = 1; i < threads; ++i) pool.emplace_back(run);
    run();
    for (std::thread& t : pool) t.join();
}

PixelRays::PixelRays(const ChartCamera& cam, int threads_wanted) : camera(cam)
{
    if (!camera.ray) throw std::invalid_argument("render: the camera has no ray function");
    if (camera.width < 2 || camera.height < 2 || camera.width > 20000 || camera.height > 20000)
        throw std::invalid_argument("render: image size must be 2..20000 px");
    threads = threads_wanted > 0 ? threads_wanted : std::max(1, int(std::thread::hardware_concurrency()));
    const size_t n = size_t(camera.width) * camera.height;
    rays.assign(6 * n, 0.0f);
    valid.assign(n, 0);
    parallel_rows(camera.height, threads, [&](uint32_t y0, uint32_t y1) {
        for (uint32_t y = y0; y < y1; ++y)
            for (uint32_t x = 0; x < camera.width; ++x) {
                const double p[2] = {double(x), double(y)};
                double o[3], d[3];
                const size_t i = size_t(y) * camera.width + x;
                if (!camera.ray(p, o, d)) continue;
                bool finite = true;
                for (int k = 0; k < 3; ++k) finite = finite && std::isfinite(o[k]) && std::isfinite(d[k]);
                if (!finite) continue;
                for (int k = 0; k < 3; ++k) {
                    rays[6 * i + k] = float(o[k]);
                    rays[6 * i + 3 + k] = float(d[k]);
                }
                valid[i] = 1;
            }
    });
}

void PixelRays::at(size_t i, double o[3], double d[3]) const
{
    for (int k = 0; k < 3; ++k) {
        o[k] = rays[6 * i + k];
        d[k] = rays[6 * i + 3 + k];
    }
}

bool PixelRays::interpolated(double px, double py, double o[3], double d[3]) const
{
    const double fx = std::floor(px), fy = std::floor(py);
    const long x0 = long(fx), y0 = long(fy);
    if (x0 >= 0 && y0 >= 0 && x0 + 1 < long(camera.width) && y0 + 1 < long(camera.height)) {
        const size_t i00 = size_t(y0) * camera.width + size_t(x0), i10 = i00 + 1, i01 = i00 + camera.width, i11 = i01 + 1;
        if (valid[i00] && valid[i10] && valid[i01] && valid[i11]) {
            const double a = px - fx, b = py - fy;
            const double w00 = (1 - a) * (1 - b), w10 = a * (1 - b), w01 = (1 - a) * b, w11 = a * b;
            const float *r00 = &rays[6 * i00], *r10 = &rays[6 * i10], *r01 = &rays[6 * i01], *r11 = &rays[6 * i11];
            for (int k = 0; k < 3; ++k) {
                o[k] = w00 * r00[k] + w10 * r10[k] + w01 * r01[k] + w11 * r11[k];
                d[k] = w00 * r00[k + 3] + w10 * r10[k + 3] + w01 * r01[k + 3] + w11 * r11[k + 3];
            }
            return true;
        }
    }
    const double p[2] = {px, py};
    return camera.ray(p, o, d);
}

bool interpolate_hits(const std::vector<float>& hits, uint32_t W, uint32_t H, double px, double py, double xy[2])
{
    const double fx = std::floor(px), fy = std::floor(py);
    const long x0 = long(fx), y0 = long(fy);
    if (!(x0 >= 0 && y0 >= 0 && x0 + 1 < long(W) && y0 + 1 < long(H))) return false;
    const size_t i00 = size_t(y0) * W + size_t(x0);
    const float *h00 = &hits[2 * i00], *h10 = h00 + 2, *h01 = &hits[2 * (i00 + W)], *h11 = h01 + 2;
    if (std::isnan(h00[0]) || std::isnan(h10[0]) || std::isnan(h01[0]) || std::isnan(h11[0])) return false;
    const double a = px - fx, b = py - fy;
    const double w00 = (1 - a) * (1 - b), w10 = a * (1 - b), w01 = (1 - a) * b, w11 = a * b;
    xy[0] = w00 * h00[0] + w10 * h10[0] + w01 * h01[0] + w11 * h11[0];
    xy[1] = w00 * h00[1] + w10 * h10[1] + w01 * h01[1] + w11 * h11[1];
    return true;
}

cv::Mat supersample(uint32_t W, uint32_t H, const std::vector<float>& centre, int N, int threads,
                    const std::function<double(double, double)>& sample)
{
    cv::Mat img(int(H), int(W), CV_32F);
    parallel_rows(H, threads, [&](uint32_t y0, uint32_t y1) {
        for (uint32_t y = y0; y < y1; ++y) {
            float* row = img.ptr<float>(int(y));
            for (uint32_t x = 0; x < W; ++x) {
                const size_t i = size_t(y) * W + x;
                if (N <= 1 || flat_at(centre, W, H, x, y)) {
                    row[x] = std::isnan(centre[i]) ? 0.0f : centre[i];
                    continue;
                }
                double sum = 0;
                for (int j = 0; j < N; ++j)
                    for (int k = 0; k < N; ++k) {
                        // N-rooks ("rotated grid") pattern: every sample in its own
                        // 1/N^2 column and row, so a straight edge's coverage steps
                        // by 1/N^2 of a pixel (a regular grid: 1/N, a bias of up
                        // to 1/(2N) px in the position of an axis-aligned edge)
                        const double px = x + (k * N + j + 0.5) / (N * N) - 0.5;
                        const double py = y + (j * N + k + 0.5) / (N * N) - 0.5;
                        sum += sample(px, py);
                    }
                row[x] = float(sum / (N * N));
            }
        }
    });
    return img;
}

Image finish_grey(cv::Mat img, const ChartCamera& cam, const ImageFormation& options, int threads)
{
    const uint32_t W = uint32_t(img.cols), H = uint32_t(img.rows);
    double motion_angle;
    const ImageFormation o = options_for_image(options, motion_angle);  // this image's blur and motion
    if (o.blur_sigma_px > 0)
        cv::GaussianBlur(img, img, cv::Size(0, 0), o.blur_sigma_px, o.blur_sigma_px, cv::BORDER_REPLICATE);
    motion_blur(img, o.motion_blur_px, motion_angle);
    Image out;
    out.format = AXC_PIXEL_GREY;
    out.width = W;
    out.height = H;
    out.pixels.assign(size_t(W) * H, 0);
    const double R = cam.vignetting_radius_px;
    parallel_rows(H, threads, [&](uint32_t y0, uint32_t y1) {
        for (uint32_t y = y0; y < y1; ++y) {
            // one stream per row: the same bytes whatever the thread count
            Rng rng(splitmix64(o.seed * 0x2545f4914f6cdd1dull + y));
            const float* row = img.ptr<float>(int(y));
            for (uint32_t x = 0; x < W; ++x) {
                double v = row[x];
                if (R > 0 && o.vignetting > 0) {
                    const double dx = x - cam.cx, dy = y - cam.cy;
                    const double s2 = std::min(1.0, (dx * dx + dy * dy) / (R * R));
                    v *= 1 - o.vignetting * s2 * (2 - s2);  // smooth, flat at the centre and at the rim
                }
                if (o.noise_sigma > 0) v += o.noise_sigma * rng.normal();
                out.pixels[size_t(y) * W + x] = uint8_t(std::clamp(std::floor(v + 0.5), 0.0, 255.0));
            }
        }
    });
    jpeg_compress(out, o.jpeg_quality);
    return out;
}

std::string view_file_name(const SynthResult& session, size_t k)
{
    const Truth& truth = session.truth;
    if (k < truth.view_names.size() && !truth.view_names[k].empty()) return truth.view_names[k];
    if (k < session.observations.views.size() && !session.observations.views[k].name.empty())
        return session.observations.views[k].name;
    char buf[32];
    std::snprintf(buf, sizeof buf, "view_%03zu", k);
    return buf;
}

void check_view_file_name(const std::string& name)
{
    if (name.empty() || name.find('/') != std::string::npos || name == "." || name == "..")
        throw std::runtime_error("render: unusable view name '" + name + "'");
}

}  // namespace axcam
