// tools/bench/bench_tables.cpp — ray tables and the fast projection table
// (axcam_map.h sections 1 and 2) against the exact runtime calls and OpenCV's
// fisheye model, single thread, ns per point. Built and run by `make bench`
// (tools/bench/bench.mk) as build/bench/axcam_bench_tables.
//
// Same method as bench.cpp: pixels uniform over each fixture's image circle
// (kept where axc_unproject succeeds), 3D points origin + s * direction with s
// log-uniform in [0.3, 10] m; every case runs over the same arrays, best of
// --reps runs after a warm-up, cases interleaved round-robin; outputs are
// checksummed so no work is dropped. Timings are printed, never checked.
// Each table case runs twice: one axc_projection_table_project call per
// point, and one axc_projection_table_project_many call over all points.
//
// OpenCV camera: a Kannala-Brandt least-squares fit to FIXTURE_CENTRAL6 (as
// in bench.cpp), used for cv::fisheye::undistortPoints / projectPoints on the
// same pixels / points, batch calls.
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "axcam.h"
#include "axcam_map.h"
extern "C" {
#include "support/fixtures.h"
}

#include "bench_support.hpp"

namespace {

using namespace bench;

using Clock = std::chrono::steady_clock;

struct Case {
    std::string name;
    int section = 0;
    int ref = -1;      // the case this one's time is divided by
    int cv_ref = -1;   // the OpenCV case
    std::string bytes; // table size, if any
    std::function<long()> run;
    double best_ns = 1e300;
    long errors = 0;
    double sum = 0;
};

} // namespace

int main(int argc, char **argv)
{
    size_t N = 65536;
    int reps = 15;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!std::strcmp(argv[i], "--points")) N = std::strtoul(argv[i + 1], nullptr, 10);
        else if (!std::strcmp(argv[i], "--reps")) reps = std::atoi(argv[i + 1]);
    }
    if (N < 16 || reps < 1) {
        std::fprintf(stderr, "usage: %s [--points N] [--reps R]\n", argv[0]);
        return 2;
    }
    cv::setNumThreads(1);
    const Camera cam[2] = {load_camera(FIXTURE_CENTRAL6), load_camera(FIXTURE_NONCENTRAL185)};
    const Rays rays[2] = {make_rays(cam[0], N, 0x5eed0001u), make_rays(cam[1], N, 0x5eed0002u)};
    const char *names[2] = {fixture_name(FIXTURE_CENTRAL6), fixture_name(FIXTURE_NONCENTRAL185)};
    const KannalaBrandt kb = fit_kannala_brandt(cam[0].model);
    const cv::Matx33d K = kb.K();
    const cv::Vec4d D = kb.D();
    const cv::Vec3d rvec(0, 0, 0), tvec(0, 0, 0);
    const int n = (int)N;

    // ---- tables ----------------------------------------------------------------
    const uint32_t grid = 4;
    struct RayTable { std::vector<float> mem; axc_ray_table t; size_t bytes; };
    RayTable rt[2][2]; // [camera][format]
    for (int c = 0; c < 2; ++c)
        for (int f = 0; f < 2; ++f) {
            const int32_t format = f ? AXC_RAYS_Q15 : AXC_RAYS_FLOAT;
            RayTable &r = rt[c][f];
            r.bytes = axc_ray_table_size(cam[c].model.image_width, cam[c].model.image_height, grid, format);
            r.mem.resize(r.bytes / sizeof(float) + 1);
            if (axc_ray_table_build(&r.t, &cam[c].model, grid, format, r.mem.data(), r.bytes) != AXC_OK) {
                std::fprintf(stderr, "axc_ray_table_build failed\n");
                return 1;
            }
        }
    struct ProjTable { std::vector<float> mem; axc_projection_table t; size_t bytes; uint32_t na, nq; int cam; };
    ProjTable pt[4] = {{{}, {}, 0, 32, 1, 0}, {{}, {}, 0, 64, 1, 0}, {{}, {}, 0, 32, 4, 1}, {{}, {}, 0, 64, 4, 1}};
    for (ProjTable &p : pt) {
        p.bytes = axc_projection_table_size(&cam[p.cam].model, p.na, p.nq);
        p.mem.resize(p.bytes / sizeof(float));
        if (axc_projection_table_build(&p.t, &cam[p.cam].model, 0.1f, p.na, p.nq, p.mem.data(),
                                       p.bytes) != AXC_OK) {
            std::fprintf(stderr, "axc_projection_table_build failed\n");
            return 1;
        }
    }

    // ---- cases -----------------------------------------------------------------
    std::vector<float> out2(2 * N), out3(3 * N), orig3(3 * N);
    std::vector<int32_t> status(N);
    cv::Mat dst2(1, n, CV_32FC2, out2.data());
    cv::Mat cv_pix(1, n, CV_32FC2, (void *)rays[0].pixel.data());
    cv::Mat cv_pts[2] = {cv::Mat(1, n, CV_32FC3, (void *)rays[0].point.data()),
                         cv::Mat(1, n, CV_32FC3, (void *)rays[1].point.data())};
    std::vector<Case> C;
    auto add = [&](Case c) { C.push_back(std::move(c)); return (int)C.size() - 1; };

    // [1] pixel -> ray
    Case cv_u;
    cv_u.name = "cv::fisheye::undistortPoints, batch (central6 pixels)";
    cv_u.section = 1;
    cv_u.run = [&] { cv::fisheye::undistortPoints(cv_pix, dst2, K, D); return 0L; };
    const int cv_undist = add(cv_u);
    for (int c = 0; c < 2; ++c) {
        Case e;
        e.name = std::string("axc_unproject ") + names[c];
        e.section = 1;
        e.cv_ref = cv_undist;
        e.run = [&, c] {
            long err = 0;
            for (size_t i = 0; i < N; ++i)
                err += axc_unproject(&cam[c].model, &rays[c].pixel[2 * i], &orig3[3 * i], &out3[3 * i]) != AXC_OK;
            return err;
        };
        const int exact = add(e);
        for (int f = 0; f < 2; ++f) {
            Case t;
            t.name = std::string("axc_ray_table_lookup ") + names[c] + (f ? " q15" : " float") + " grid 4";
            t.section = 1;
            t.ref = exact;
            t.cv_ref = cv_undist;
            t.bytes = std::to_string(rt[c][f].bytes);
            const axc_ray_table *tab = &rt[c][f].t;
            t.run = [&, c, tab] {
                long err = 0;
                for (size_t i = 0; i < N; ++i)
                    err += axc_ray_table_lookup(tab, &rays[c].pixel[2 * i], &orig3[3 * i], &out3[3 * i]) != AXC_OK;
                return err;
            };
            add(t);
        }
    }

    // [2] point -> pixel
    int cv_proj[2];
    for (int c = 0; c < 2; ++c) {
        Case p;
        p.name = std::string("cv::fisheye::projectPoints, batch (") + names[c] + " points)";
        p.section = 2;
        p.run = [&, c] { cv::fisheye::projectPoints(cv_pts[c], dst2, rvec, tvec, K, D, 0.0); return 0L; };
        cv_proj[c] = add(p);
    }
    for (int c = 0; c < 2; ++c) {
        Case e;
        e.name = std::string("axc_project ") + names[c];
        e.section = 2;
        e.cv_ref = cv_proj[c];
        e.run = [&, c] {
            long err = 0;
            for (size_t i = 0; i < N; ++i)
                err += axc_project(&cam[c].model, &rays[c].point[3 * i], &out2[2 * i], nullptr) != AXC_OK;
            return err;
        };
        const int exact = add(e);
        for (const ProjTable &p : pt) {
            if (p.cam != c) continue;
            Case t;
            t.name = std::string("axc_projection_table_project ") + names[c] + " " +
                     std::to_string(p.na) + " x " + std::to_string(p.t.distance_samples);
            t.section = 2;
            t.ref = exact;
            t.cv_ref = cv_proj[c];
            t.bytes = std::to_string(p.bytes);
            const axc_projection_table *tab = &p.t;
            t.run = [&, c, tab] {
                long err = 0;
                for (size_t i = 0; i < N; ++i)
                    err += axc_projection_table_project(tab, &rays[c].point[3 * i], &out2[2 * i]) != AXC_OK;
                return err;
            };
            add(t);
            Case b = t;
            b.name = std::string("axc_projection_table_project_many ") + names[c] + " " +
                     std::to_string(p.na) + " x " + std::to_string(p.t.distance_samples);
            b.run = [&, c, tab] {
                long err = 0;
                if (axc_projection_table_project_many(tab, rays[c].point.data(), N, 3, out2.data(),
                                                      status.data()) != AXC_OK)
                    return (long)N;
                for (size_t i = 0; i < N; ++i) err += status[i] != AXC_OK;
                return err;
            };
            add(b);
        }
    }

    // ---- run -------------------------------------------------------------------
    for (Case &c : C) c.run();
    for (int round = 0; round < reps; ++round)
        for (Case &c : C) {
            const auto t0 = Clock::now();
            const long err = c.run();
            const double ns = std::chrono::duration<double, std::nano>(Clock::now() - t0).count() / (double)N;
            c.best_ns = std::min(c.best_ns, ns);
            c.errors = std::max(c.errors, err);
            c.sum = checksum(out2.data(), out2.size()) + checksum(out3.data(), out3.size());
        }

    std::printf("Axcam %s lookup tables vs exact calls vs OpenCV %s fisheye, single thread\n"
                "%zu points per run, best of %d runs, cases interleaved round-robin\n\n",
                axc_version_string(), CV_VERSION, N, reps);
    auto section = [&](int s, const char *title, const char *ref_name) {
        std::printf("%s\n  %-58s %8s %9s %10s %8s %6s\n", title, "", "ns/point", ref_name, "vs OpenCV",
                    "bytes", "errors");
        for (const Case &c : C) {
            if (c.section != s) continue;
            char r1[32] = "-", r2[32] = "-";
            if (c.ref >= 0) std::snprintf(r1, sizeof r1, "%.2fx", C[c.ref].best_ns / c.best_ns);
            if (c.cv_ref >= 0) std::snprintf(r2, sizeof r2, "%.2fx", C[c.cv_ref].best_ns / c.best_ns);
            std::printf("  %-58s %8.1f %9s %10s %8s %6ld\n", c.name.c_str(), c.best_ns, r1, r2,
                        c.bytes.empty() ? "-" : c.bytes.c_str(), c.errors);
        }
        std::printf("\n");
    };
    section(1, "[1] pixel -> ray (pixels uniform over each image circle)", "speedup");
    std::printf("  (speedup: axc_unproject time / lookup time, same pixels; vs OpenCV: undistortPoints\n"
                "   batch time / this time; errors: pixels in a cell that touches the image circle)\n\n");
    section(2, "[2] point -> pixel (points at 0.3..10 m along each fixture's rays)", "speedup");
    std::printf("  (speedup: axc_project time / table time, same points; tables built for min_distance 0.1 m;\n"
                "   vs OpenCV: projectPoints batch time / this time)\n");
    return 0;
}
