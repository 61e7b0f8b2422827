// tools/bench/bench_remap.cpp — axc_remap vs cv::remap, single thread, MP/s.
// Built and run by `make bench` (tools/bench/bench.mk) as
// build/bench/axcam_bench_remap. Timings are printed, never checked.
//
// The map: an undistortion-like warp of a 1920x1080 camera image into a
// 1920x1080 view, built analytically here (a perspective view, f = 700 px,
// looking through an equidistant fisheye, f = 560 px, with a small
// decentring and a 2 degree roll), so the benchmark depends on nothing but
// the remap. The float map goes through cv::convertMaps (CV_16SC2 +
// CV_16UC1): those two arrays ARE an AXC_MAP_FULL map (same layout), so both
// libraries remap with the very same fixed-point map. The MESH map
// (grid_log2 = 4) samples the same warp at its nodes.
//
// Each number: best of --reps rounds after one warm-up round, one full
// frame per run; every round runs axc FULL, axc MESH, memcpy and cv::remap
// once each, interleaved, so all see the same machine state. memcpy of the output image's bytes is the physical limit. The output
// of the FULL remaps is compared byte by byte (OpenCV's 8-bit bilinear uses
// the same 1/32 px weights and rounding, so they should agree).
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <vector>

#include "axcam.h"
#include "axcam_map.h"

namespace {

using Clock = std::chrono::steady_clock;

constexpr uint32_t kW = 1920, kH = 1080;   // view and camera image
constexpr uint32_t kGrid = 4;

int g_reps = 15;

// View pixel -> camera pixel.
void warp(double x, double y, double *u, double *v)
{
    const double fv = 700.0, fs = 560.0, roll = 2.0 * M_PI / 180.0;
    double a = (x - 959.5) / fv, b = (y - 539.5) / fv;
    double ar = std::cos(roll) * a - std::sin(roll) * b;
    double br = std::sin(roll) * a + std::cos(roll) * b;
    double r = std::sqrt(ar * ar + br * br);
    double theta = std::atan(r);
    double rho = fs * (theta - 0.02 * theta * theta * theta); // mild extra distortion
    double k = r > 1e-12 ? rho / r : fs;
    *u = 963.2 + k * ar;
    *v = 541.7 + k * br;
}

double mps(double seconds) { return (double)kW * kH / seconds / 1e6; }

struct Maps {
    cv::Mat mapx, mapy;      // float, for cv::convertMaps
    cv::Mat m1, m2;          // CV_16SC2, CV_16UC1
    axc_map full{};
    std::vector<int16_t> mesh_nodes;
    axc_map mesh{};
};

void build_maps(Maps &m)
{
    m.mapx.create(kH, kW, CV_32FC1);
    m.mapy.create(kH, kW, CV_32FC1);
    for (uint32_t y = 0; y < kH; ++y)
        for (uint32_t x = 0; x < kW; ++x) {
            double u, v;
            warp(x, y, &u, &v);
            m.mapx.at<float>(y, x) = (float)u;
            m.mapy.at<float>(y, x) = (float)v;
        }
    cv::convertMaps(m.mapx, m.mapy, m.m1, m.m2, CV_16SC2, false);
    m.full.kind = AXC_MAP_FULL;
    m.full.width = kW;
    m.full.height = kH;
    m.full.source_width = kW;
    m.full.source_height = kH;
    m.full.grid_log2 = 0;
    m.full.cols = kW;
    m.full.rows = kH;
    m.full.frac_bits = AXC_MAP_FRAC_BITS;
    m.full.xy = m.m1.ptr<int16_t>();
    m.full.frac = m.m2.ptr<uint16_t>();

    uint32_t S = 1u << kGrid;
    uint32_t cols = (kW - 1 + S - 1) / S + 1, rows = (kH - 1 + S - 1) / S + 1;
    std::vector<double> off(2 * (size_t)cols * rows);
    double maxoff = 0;
    for (uint32_t j = 0; j < rows; ++j)
        for (uint32_t i = 0; i < cols; ++i) {
            double u, v, x = i * S, y = j * S;
            warp(x, y, &u, &v);
            off[2 * (j * cols + i)] = u - x;
            off[2 * (j * cols + i) + 1] = v - y;
            maxoff = std::max({maxoff, std::fabs(u - x), std::fabs(v - y)});
        }
    int q = 8;
    while (q > 0 && std::lround(maxoff * (1 << q)) > 32767) --q;
    m.mesh_nodes.resize(off.size());
    for (size_t k = 0; k < off.size(); ++k)
        m.mesh_nodes[k] = (int16_t)std::lround(off[k] * (1 << q));
    m.mesh.kind = AXC_MAP_MESH;
    m.mesh.width = kW;
    m.mesh.height = kH;
    m.mesh.source_width = kW;
    m.mesh.source_height = kH;
    m.mesh.grid_log2 = kGrid;
    m.mesh.cols = cols;
    m.mesh.rows = rows;
    m.mesh.frac_bits = q;
    m.mesh.xy = m.mesh_nodes.data();
    m.mesh.frac = nullptr;
}

void fill_image(std::vector<uint8_t> &buf)
{
    uint32_t s = 12345;
    for (size_t i = 0; i < buf.size(); ++i) {
        s = s * 1664525u + 1013904223u;
        // smooth gradient + noise, like a real frame
        buf[i] = (uint8_t)(((i / 7) & 0x7f) + (s >> 26));
    }
}

void run_format(const Maps &m, int32_t format, const char *name, int cv_type)
{
    size_t bytes = axc_image_size(format, kW, kH);
    std::vector<uint8_t> src(bytes), dst(bytes), dst_cv(bytes), tmp(bytes);
    fill_image(src);
    axc_image is, id;
    if (axc_image_init(&is, format, kW, kH, src.data()) != AXC_OK ||
        axc_image_init(&id, format, kW, kH, dst.data()) != AXC_OK) {
        std::printf("%s: axc_image_init failed\n", name);
        return;
    }
    const uint8_t border[3] = {0, 128, 128};
    int rc = AXC_OK;
    cv::Mat s, d;
    if (cv_type >= 0) {
        s = cv::Mat(kH, kW, cv_type, src.data());
        d = cv::Mat(kH, kW, cv_type, dst_cv.data());
    }
    // Interleaved: every round times each candidate once, so all of them see
    // the same machine state; each figure is the best round.
    std::vector<std::function<void()>> runs = {
        [&] { rc |= axc_remap(&m.full, &is, &id, AXC_BORDER_CONSTANT, border, 0, kH); },
        [&] { rc |= axc_remap(&m.mesh, &is, &id, AXC_BORDER_CONSTANT, border, 0, kH); },
        [&] { std::memcpy(tmp.data(), src.data(), bytes); },
        [&] {
            if (cv_type >= 0)
                cv::remap(s, d, m.m1, m.m2, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
        },
    };
    std::vector<uint8_t> out_full;
    std::vector<double> best(runs.size(), 1e30);
    for (int r = -1; r < g_reps; ++r) // round -1: warm-up
        for (size_t k = 0; k < runs.size(); ++k) {
            auto t0 = Clock::now();
            runs[k]();
            double sec = std::chrono::duration<double>(Clock::now() - t0).count();
            if (r >= 0) best[k] = std::min(best[k], sec);
            if (r == -1 && k == 0) out_full = dst;
        }
    double t_full = best[0], t_mesh = best[1], t_copy = best[2], t_cv = best[3];
    if (rc != AXC_OK) std::printf("%s: axc_remap failed (%d)\n", name, rc);

    std::printf("%-6s axcam FULL %7.1f MP/s   MESH g=%u %7.1f MP/s   memcpy %7.1f MP/s (%.0f MB/s)\n",
                name, mps(t_full), kGrid, mps(t_mesh), mps(t_copy), bytes / t_copy / 1e6);
    if (cv_type >= 0) {
        size_t diff = 0;
        int maxd = 0;
        for (size_t i = 0; i < bytes; ++i) {
            int e = std::abs((int)out_full[i] - (int)dst_cv[i]);
            diff += e != 0;
            maxd = std::max(maxd, e);
        }
        std::printf("%-6s cv::remap  %7.1f MP/s   axcam/cv: FULL %.2fx  MESH %.2fx   "
                    "memcpy/cv %.2fx   bytes differing from cv: %zu (max %d)\n",
                    name, mps(t_cv), t_cv / t_full, t_cv / t_mesh, t_cv / t_copy, diff, maxd);
    }
}

} // namespace

int main(int argc, char **argv)
{
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--reps") && i + 1 < argc) g_reps = std::atoi(argv[++i]);
        else {
            std::fprintf(stderr, "usage: %s [--reps N]\n", argv[0]);
            return 2;
        }
    }
    cv::setNumThreads(1);
    Maps m;
    build_maps(m);
    size_t full_bytes = (size_t)kW * kH * 6;
    size_t mesh_bytes = (size_t)m.mesh.cols * m.mesh.rows * 4;
    std::printf("axc_remap vs cv::remap (INTER_LINEAR, CV_16SC2 + CV_16UC1, BORDER_CONSTANT), "
                "%ux%u, 1 thread, best of %d\n", kW, kH, g_reps);
    std::printf("map memory: FULL %zu B (6 B/px), MESH g=%u %ux%u nodes %zu B (frac_bits %d): %.0fx smaller\n",
                full_bytes, kGrid, m.mesh.cols, m.mesh.rows, mesh_bytes, m.mesh.frac_bits,
                (double)full_bytes / mesh_bytes);
    run_format(m, AXC_PIXEL_GREY, "GREY", CV_8UC1);
    run_format(m, AXC_PIXEL_RGB24, "RGB24", CV_8UC3);
    run_format(m, AXC_PIXEL_YUYV, "YUYV", -1);
    run_format(m, AXC_PIXEL_NV12, "NV12", -1);
    return 0;
}
