// render_raster.cpp — see render_raster.hpp.
#include "sim/render_raster.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>

#include <opencv2/imgproc.hpp>

#include "axcam_map.h"
#include "core/rng.hpp"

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

void cache_pixel_rays(const ChartCamera& camera, int threads, std::vector<float>& rays, std::vector<uint8_t>& valid)
{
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

Image finish_grey(cv::Mat img, const ChartCamera& cam, const ChartRenderOptions& o, int threads)
{
    const uint32_t W = uint32_t(img.cols), H = uint32_t(img.rows);
    if (o.blur_sigma_px > 0)
        cv::GaussianBlur(img, img, cv::Size(0, 0), o.blur_sigma_px, o.blur_sigma_px, cv::BORDER_REPLICATE);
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
    return out;
}

}  // namespace axcam
