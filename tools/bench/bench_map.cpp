// tools/bench/bench_map.cpp — map build time: axc_map_build (FULL and MESH)
// vs OpenCV's cv::fisheye::initUndistortRectifyMap (CV_16SC2), single
// thread. Built and run by `make bench` (tools/bench/bench.mk) as
// build/bench/axcam_bench_map; options: --reps N (default 7).
//
// Axcam: a 1920x1080 perspective view, 120 deg horizontal field of view, of
// FIXTURE_NONCENTRAL185 (2448x2048, non-central, homography sensor), depth at
// infinity and on a plane at 1 m (both through the fast projection table,
// src/map_build.c). OpenCV: the same view of a central equidistant (Kannala-Brandt)
// camera of the same size whose coefficients are the series of an equisolid
// lens, r = 2 f sin(theta / 2), with f = 699 px (1010 px at 92.5 deg, the
// fixture's image circle): theta_d = theta (1 - theta^2/24 + theta^4/1920 -
// theta^6/322560 + theta^8/92897280). Each case: best of --reps runs, run
// round-robin so background load hits all cases alike.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "axcam.h"
#include "axcam_map.h"
#include "support/fixtures.h"

namespace {

double now_ms()
{
    using namespace std::chrono;
    return duration<double, std::milli>(steady_clock::now().time_since_epoch()).count();
}

long checksum16(const int16_t *v, size_t n)
{
    long s = 0;
    for (size_t i = 0; i < n; i += 7) s += v[i];
    return s;
}

} // namespace

int main(int argc, char **argv)
{
    int reps = 7;
    for (int i = 1; i < argc; ++i)
        if (!std::strcmp(argv[i], "--reps") && i + 1 < argc) reps = std::atoi(argv[++i]);
    if (reps < 1) reps = 1;
    cv::setNumThreads(1);

    const uint32_t W = 1920, H = 1080;
    const float fov = 120.0f;
    axc_params params;
    axc_model model;
    fixture_params(FIXTURE_NONCENTRAL185, &params);
    if (axc_model_init(&model, &params) != AXC_OK) return 1;
    axc_view view;
    if (axc_view_init(&view, AXC_VIEW_PERSPECTIVE, W, H, fov) != AXC_OK) return 1;

    const size_t full_size = axc_map_size(AXC_MAP_FULL, W, H, 0);
    const size_t mesh_size = axc_map_size(AXC_MAP_MESH, W, H, 4);
    std::vector<uint32_t> full_buf(full_size / 4 + 1), mesh_buf(mesh_size / 4 + 1);
    axc_map full, mesh;

    // OpenCV camera and the same view as its new camera matrix P.
    const double f = 699.0, cx = 1227.4, cy = 1019.2;
    cv::Matx33d K(f, 0, cx, 0, f, cy, 0, 0, 1);
    cv::Vec4d D(-1.0 / 24, 1.0 / 1920, -1.0 / 322560, 1.0 / 92897280);
    cv::Matx33d P(view.focal[0], 0, view.centre[0], 0, view.focal[1], view.centre[1], 0, 0, 1);
    cv::Mat map1, map2;

    // The same view on a plane 1 m away: a non-central model at finite depth
    // uses the projection table with distance terms.
    axc_view plane = view;
    plane.depth_kind = AXC_DEPTH_PLANE;
    plane.depth = 1.0f;
    axc_map full_plane;

    double best_full = 1e300, best_mesh = 1e300, best_cv = 1e300, best_plane = 1e300;
    long sum = 0;
    for (int r = 0; r < reps + 1; ++r) { // run 0: warm-up
        double t0 = now_ms();
        int e1 = axc_map_build(&full, &model, &view, AXC_MAP_FULL, 0, full_buf.data(), full_size, 0, H);
        double t1 = now_ms();
        int e2 = axc_map_build(&mesh, &model, &view, AXC_MAP_MESH, 4, mesh_buf.data(), mesh_size, 0, H);
        double t2 = now_ms();
        cv::fisheye::initUndistortRectifyMap(K, D, cv::Matx33d::eye(), P, cv::Size((int)W, (int)H),
                                             CV_16SC2, map1, map2);
        double t3 = now_ms();
        int e3 = axc_map_build(&full_plane, &model, &plane, AXC_MAP_FULL, 0, full_buf.data(), full_size, 0, H);
        double t4 = now_ms();
        if (e1 || e2 || e3) {
            std::fprintf(stderr, "axc_map_build failed: %s / %s / %s\n", axc_strerror(e1),
                         axc_strerror(e2), axc_strerror(e3));
            return 1;
        }
        sum += checksum16(full.xy, 2 * (size_t)W * H) + checksum16(mesh.xy, 2 * (size_t)mesh.cols * mesh.rows) +
               checksum16(map1.ptr<int16_t>(), 2 * (size_t)W * H);
        if (r == 0) continue;
        best_full = std::min(best_full, t1 - t0);
        best_mesh = std::min(best_mesh, t2 - t1);
        best_cv = std::min(best_cv, t3 - t2);
        best_plane = std::min(best_plane, t4 - t3);
    }
    // full_buf now holds the plane map; count on the map built last.
    axc_map_build(&full, &model, &view, AXC_MAP_FULL, 0, full_buf.data(), full_size, 0, H);
    long invalid = 0;
    for (size_t k = 0; k < (size_t)W * H; ++k) invalid += full.xy[2 * k] == AXC_MAP_INVALID;

    const double px = (double)W * H;
    std::printf("== map build, %ux%u perspective view (%.0f deg), single thread, best of %d "
                "(checksum %ld)\n", W, H, (double)fov, reps, sum);
    std::printf("%-58s %9s %8s %9s\n", "case", "ms", "ns/px", "vs OpenCV");
    std::printf("%-58s %9.2f %8.2f %9s\n", "cv::fisheye::initUndistortRectifyMap, CV_16SC2",
                best_cv, best_cv * 1e6 / px, "1");
    std::printf("%-58s %9.2f %8.2f %8.2fx\n", "axc_map_build FULL, noncentral185, depth infinity",
                best_full, best_full * 1e6 / px, best_full / best_cv);
    std::printf("%-58s %9.2f %8.2f %8.2fx\n", "axc_map_build MESH grid_log2 4, noncentral185",
                best_mesh, best_mesh * 1e6 / px, best_mesh / best_cv);
    std::printf("%-58s %9.2f %8.2f %8.2fx\n", "axc_map_build FULL, noncentral185, plane at 1 m",
                best_plane, best_plane * 1e6 / px, best_plane / best_cv);
    std::printf("map sizes: FULL %zu bytes (%ld invalid entries), MESH %zu bytes (%ux%u nodes, "
                "frac_bits %d), FULL / MESH = %.1f\n",
                full_size, invalid, mesh_size, mesh.cols, mesh.rows, (int)mesh.frac_bits,
                (double)full_size / (double)mesh_size);
    std::printf("OpenCV maps: %zu bytes (map1 CV_16SC2 + map2 CV_16UC1)\n",
                map1.total() * map1.elemSize() + map2.total() * map2.elemSize());
    return 0;
}
