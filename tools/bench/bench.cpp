// tools/bench/bench.cpp — Axcam runtime vs OpenCV's fisheye (Kannala-Brandt)
// model, single thread, ns per point. Built and run by `make bench`
// (tools/bench/bench.mk). OpenCV is a dependency of this program only.
//
// What is timed (each number: best of --reps runs over --points points,
// after one warm-up run; every run writes its results to an output array whose
// checksum is printed, and every axc call is a call into libaxcam.a, so no
// work can be dropped):
//   unprojection  axc_unproject on FIXTURE_CENTRAL6 and FIXTURE_NONCENTRAL185,
//                 pixels uniform over each image circle (rejection sampling of a
//                 disk around the centre, kept where axc_unproject succeeds);
//                 cv::fisheye::undistortPoints on the central pixels, one batch
//                 call (time / points) and, for reference, calls of 1 point.
//   projection    axc_project_direction (central, unit directions of those
//                 pixels), axc_project (central, and non-central: points
//                 origin + s * direction of each fixture's rays, s log-uniform
//                 in [0.3, 10] m), each without and with the Jacobian;
//                 cv::fisheye::projectPoints (identity rvec/tvec) on the same
//                 3D points, batch and 1-point calls.
//
// The equivalent OpenCV camera: K = [f 0 cx; 0 f cy; 0 0 1], D = (k1..k4),
// fitted here, at start-up, to FIXTURE_CENTRAL6 by linear least squares: for
// directions on a grid (theta uniform in (0, theta_valid], 16 azimuths phi)
// the fixture's pixel (axc_project_direction) is modelled as
//     u = cx + cos(phi) * (a1 theta + a3 theta^3 + ... + a9 theta^9)
//     v = cy + sin(phi) * (same polynomial)
// which is linear in (cx, cy, a1, a3, a5, a7, a9); then f = a1, k_i = a_(2i+1)/f.
// (fx = fy and no skew: the fixture's 1.0003 affine stretch is left as residual.)
//
// Both libraries get the same float32 interleaved arrays: cv::Mat headers
// (1 x N, CV_32FC2 / CV_32FC3) wrap the buffers axc reads, no copy or layout
// change. OpenCV computes in double internally; axc in float.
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
extern "C" {
#include "support/fixtures.h"
}

#include "bench_support.hpp"

namespace {

using namespace bench;

using Clock = std::chrono::steady_clock;

struct Options {
    size_t points = 65536;
    int reps = 25;
    size_t single_points = 4096; // points for the 1-point-per-call variants
    int single_reps = 5;
};

// One timed case. All cases are run round-robin (one run of each per round),
// so a burst of background load hits every case alike instead of spoiling
// one case's whole series; each case keeps its best run.
struct Case {
    std::string name;
    int section = 0;            // 1: unprojection, 2: projection
    size_t n = 0;               // points per run
    bool single = false;        // 1-point calls: only the first single_reps rounds
    int ref = -1;               // index of the OpenCV case it is compared with
    std::function<long()> run;  // one run over n points; returns the error count
    std::function<double()> check; // checksum of the last run's outputs
    double best_ns = 1e300;     // best run, ns per point
    long errors = 0;
    double checksum = 0;
};

double load_average()
{
    double l = -1;
    if (FILE *f = std::fopen("/proc/loadavg", "r")) {
        if (std::fscanf(f, "%lf", &l) != 1) l = -1;
        std::fclose(f);
    }
    return l;
}

void usage(const char *argv0)
{
    std::fprintf(stderr, "usage: %s [--points N] [--reps R] [--single-points N]\n", argv0);
    std::exit(2);
}

} // namespace

int main(int argc, char **argv)
{
    Options opt;
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        if (i + 1 >= argc) usage(argv[0]);
        if (a == "--points") opt.points = std::strtoul(argv[++i], nullptr, 10);
        else if (a == "--reps") opt.reps = std::atoi(argv[++i]);
        else if (a == "--single-points") opt.single_points = std::strtoul(argv[++i], nullptr, 10);
        else usage(argv[0]);
    }
    if (opt.points < 16 || opt.points > (1u << 26) || opt.reps < 1) usage(argv[0]);
    opt.single_points = std::max<size_t>(1, std::min(opt.single_points, opt.points));
    opt.single_reps = std::min(opt.single_reps, opt.reps);

    const auto t_start = Clock::now();
    const double load_start = load_average();
    cv::setNumThreads(1);

    const Camera central = load_camera(FIXTURE_CENTRAL6);
    const Camera noncentral = load_camera(FIXTURE_NONCENTRAL185);
    const Rays rc = make_rays(central, opt.points, 0x5eed0001u);
    const Rays rn = make_rays(noncentral, opt.points, 0x5eed0002u);
    const size_t N = opt.points, M = opt.single_points;
    const int n = (int)N;

    const KannalaBrandt kb = fit_kannala_brandt(central.model);
    const cv::Matx33d K = kb.K();
    const cv::Vec4d D = kb.D();
    // Not a comparison: the central fixture is an equidistant lens, its fitted
    // k1..k4 are ~0 and undistortPoints' Newton loop stops after one step (its
    // best case). The same call for a fit to noncentral185's equisolid f:
    const KannalaBrandt kb2 = fit_kannala_brandt(noncentral.model);
    const cv::Matx33d K2 = kb2.K();
    const cv::Vec4d D2 = kb2.D();
    const cv::Vec3d rvec(0, 0, 0), tvec(0, 0, 0);

    std::printf("Axcam %s vs OpenCV %s fisheye, single thread (cv::getNumThreads() = %d)\n",
                axc_version_string(), CV_VERSION, cv::getNumThreads());
    std::printf("%zu points per batch, best of %d runs (1-point calls: %zu points, best of %d);\n"
                "cases interleaved round-robin; 1-min load average at start %.2f\n\n",
                N, opt.reps, M, opt.single_reps, load_start);
    std::printf("OpenCV camera: Kannala-Brandt least-squares fit to %s over theta in (0, %.2f deg]\n",
                fixture_name(FIXTURE_CENTRAL6),
                180.0 / M_PI * std::atan2((double)central.model.rho_valid,
                                          (double)central.model.valid_distortion));
    std::printf("  fx = fy = %.6f  cx = %.6f  cy = %.6f\n", kb.f, kb.cx, kb.cy);
    std::printf("  k1..k4 = %.9g %.9g %.9g %.9g   residual rms %.3f px, max %.3f px\n",
                kb.k[0], kb.k[1], kb.k[2], kb.k[3], kb.rms, kb.max);

    // ---- agreement of the two cameras on the benchmark data (not timed) -----
    {
        cv::Mat obj(1, n, CV_32FC3, (void *)rc.direction.data()), img;
        cv::fisheye::projectPoints(obj, img, rvec, tvec, K, D, 0.0);
        cv::Mat pix(1, n, CV_32FC2, (void *)rc.pixel.data()), und;
        cv::fisheye::undistortPoints(pix, und, K, D);
        double dpx = 0, dang = 0;
        size_t front = 0;
        for (size_t i = 0; i < N; ++i) {
            const float *d = &rc.direction[3 * i];
            if (!(d[2] > 0.02f)) continue; // OpenCV's model ends at 90 deg
            ++front;
            const cv::Vec2f p = img.at<cv::Vec2f>((int)i);
            dpx = std::max(dpx, (double)std::hypot(p[0] - rc.pixel[2 * i], p[1] - rc.pixel[2 * i + 1]));
            const cv::Vec2f q = und.at<cv::Vec2f>((int)i);
            const double nq = std::sqrt(1.0 + q[0] * q[0] + q[1] * q[1]);
            const double dot = (q[0] * d[0] + q[1] * d[1] + d[2]) / nq;
            dang = std::max(dang, std::acos(std::min(1.0, dot)));
        }
        std::printf("  on the %zu benchmark rays within 88.9 deg: projectPoints vs fixture pixel max %.3f px,\n"
                    "  undistortPoints vs axc_unproject max %.4f deg; %.1f%% of the rays are past 88.9 deg\n"
                    "  (OpenCV's projection folds them back to the front: same cost, wrong pixel)\n\n",
                    front, dpx, dang * 180.0 / M_PI, 100.0 * (double)(N - front) / (double)N);
    }

    // ---- the cases --------------------------------------------------------------
    // Shared output buffers; OpenCV writes straight into them through Mat headers.
    std::vector<float> out2(2 * N), out3(3 * N), orig3(3 * N), jac6(6 * N);
    cv::Mat dst2(1, n, CV_32FC2, out2.data()), cv_jac;
    cv::Mat cv_pix_c(1, n, CV_32FC2, (void *)rc.pixel.data());
    cv::Mat cv_pix_n(1, n, CV_32FC2, (void *)rn.pixel.data());
    cv::Mat cv_pts_c(1, n, CV_32FC3, (void *)rc.point.data());
    cv::Mat cv_pts_n(1, n, CV_32FC3, (void *)rn.point.data());
    auto sum2 = [&] { return checksum(out2.data(), out2.size()); };
    auto sum2_single = [&] { return checksum(out2.data(), 2 * M); }; // 1-point cases write 2M
    double roundtrip[2] = {0, 0}; // projection: max |pixel - original pixel|

    std::vector<Case> C;
    auto add = [&](const std::string &name, int section, size_t count, bool single, int ref,
                   std::function<long()> run, std::function<double()> check) {
        Case c;
        c.name = name; c.section = section; c.n = count; c.single = single; c.ref = ref;
        c.run = std::move(run); c.check = std::move(check);
        C.push_back(std::move(c));
        return (int)C.size() - 1;
    };

    // [1] pixel -> ray
    const int cv_undist = add("cv::fisheye::undistortPoints, batch", 1, N, false, -1,
        [&] { cv::fisheye::undistortPoints(cv_pix_c, dst2, K, D); return 0L; }, sum2);
    const int cv_undist1 = add("cv::fisheye::undistortPoints, 1 point/call", 1, M, true, -1,
        [&] {
            for (size_t i = 0; i < M; ++i) {
                cv::Mat s1(1, 1, CV_32FC2, (void *)&rc.pixel[2 * i]);
                cv::Mat d1(1, 1, CV_32FC2, &out2[2 * i]);
                cv::fisheye::undistortPoints(s1, d1, K, D);
            }
            return 0L;
        }, sum2_single);
    add("  (info) batch, KB fit to noncentral185's f", 1, N, false, -1,
        [&] { cv::fisheye::undistortPoints(cv_pix_n, dst2, K2, D2); return 0L; }, sum2);
    int axc_unproj[2];
    for (int k = 0; k < 2; ++k) {
        const Camera *cam = k ? &noncentral : &central;
        const Rays *r = k ? &rn : &rc;
        axc_unproj[k] = add(std::string("axc_unproject ") + fixture_name(k ? FIXTURE_NONCENTRAL185 : FIXTURE_CENTRAL6),
            1, N, false, cv_undist,
            [&, cam, r] {
                long err = 0;
                for (size_t i = 0; i < N; ++i)
                    err += axc_unproject(&cam->model, &r->pixel[2 * i], &orig3[3 * i], &out3[3 * i]) != AXC_OK;
                return err;
            },
            [&] { return checksum(out3.data(), out3.size()) + checksum(orig3.data(), orig3.size()); });
    }

    // [2] point / direction -> pixel
    const int cv_proj_c = add("cv::fisheye::projectPoints, batch (central pts)", 2, N, false, -1,
        [&] { cv::fisheye::projectPoints(cv_pts_c, dst2, rvec, tvec, K, D, 0.0); return 0L; }, sum2);
    const int cv_proj_n = add("cv::fisheye::projectPoints, batch (non-central pts)", 2, N, false, -1,
        [&] { cv::fisheye::projectPoints(cv_pts_n, dst2, rvec, tvec, K, D, 0.0); return 0L; }, sum2);
    const int cv_proj_j = add("cv::fisheye::projectPoints + jacobian (2Nx15)", 2, N, false, -1,
        [&] { cv::fisheye::projectPoints(cv_pts_n, dst2, rvec, tvec, K, D, 0.0, cv_jac); return 0L; },
        [&] {
            double s = sum2();
            for (int i = 0; i < cv_jac.rows; i += 97) s += cv_jac.at<double>(i, 0) + cv_jac.at<double>(i, 9);
            return s;
        });
    const int cv_proj1 = add("cv::fisheye::projectPoints, 1 point/call", 2, M, true, -1,
        [&] {
            for (size_t i = 0; i < M; ++i) {
                cv::Mat s1(1, 1, CV_32FC3, (void *)&rc.point[3 * i]);
                cv::Mat d1(1, 1, CV_32FC2, &out2[2 * i]);
                cv::fisheye::projectPoints(s1, d1, rvec, tvec, K, D, 0.0);
            }
            return 0L;
        }, sum2_single);
    struct ProjCase {
        const char *name;
        const Camera *cam;
        const std::vector<float> *in;
        int direction, jacobian, ref;
    };
    const ProjCase proj[] = {
        {"axc_project_direction central6", &central, &rc.direction, 1, 0, cv_proj_c},
        {"axc_project_direction central6 + J", &central, &rc.direction, 1, 1, cv_proj_c},
        {"axc_project central6", &central, &rc.point, 0, 0, cv_proj_c},
        {"axc_project central6 + J", &central, &rc.point, 0, 1, cv_proj_c},
        {"axc_project noncentral185", &noncentral, &rn.point, 0, 0, cv_proj_n},
        {"axc_project noncentral185 + J", &noncentral, &rn.point, 0, 1, cv_proj_n},
    };
    int axc_nc = -1, axc_nc_j = -1;
    for (const ProjCase &pc : proj) {
        const axc_model *m = &pc.cam->model;
        const float *in = pc.in->data();
        float *jac = pc.jacobian ? jac6.data() : nullptr;
        const Rays *r = (pc.cam == &central) ? &rc : &rn;
        double *rt = &roundtrip[pc.cam == &central ? 0 : 1];
        std::function<long()> run;
        if (pc.direction)
            run = [&, m, in, jac] {
                long err = 0;
                for (size_t i = 0; i < N; ++i)
                    err += axc_project_direction(m, in + 3 * i, &out2[2 * i], jac ? jac + 6 * i : nullptr) != AXC_OK;
                return err;
            };
        else
            run = [&, m, in, jac] {
                long err = 0;
                for (size_t i = 0; i < N; ++i)
                    err += axc_project(m, in + 3 * i, &out2[2 * i], jac ? jac + 6 * i : nullptr) != AXC_OK;
                return err;
            };
        const int idx = add(pc.name, 2, N, false, pc.ref, run, [&, r, rt, jac] {
            for (size_t i = 0; i < N; ++i)
                *rt = std::max(*rt, (double)std::hypot(out2[2 * i] - r->pixel[2 * i],
                                                       out2[2 * i + 1] - r->pixel[2 * i + 1]));
            return sum2() + (jac ? checksum(jac6.data(), jac6.size()) : 0.0);
        });
        if (pc.cam == &noncentral) (pc.jacobian ? axc_nc_j : axc_nc) = idx;
    }

    // ---- run: one warm-up round, then opt.reps timed rounds ---------------------
    for (Case &c : C) c.run();
    for (int round = 0; round < opt.reps; ++round) {
        for (Case &c : C) {
            if (c.single && round >= opt.single_reps) continue;
            const auto t0 = Clock::now();
            const long err = c.run();
            const auto t1 = Clock::now();
            const double ns = std::chrono::duration<double, std::nano>(t1 - t0).count() / (double)c.n;
            c.best_ns = std::min(c.best_ns, ns);
            c.errors = std::max(c.errors, err);
            c.checksum = c.check(); // outside the timed region
        }
    }
    if (dst2.data != (uchar *)out2.data()) std::printf("  (note: OpenCV reallocated an output)\n");

    // ---- table ------------------------------------------------------------------
    auto print_section = [&](int section) {
        std::printf("  %-50s %10s %11s %7s  %s\n", "", "ns/point", "axc/OpenCV", "errors", "checksum");
        for (const Case &c : C) {
            if (c.section != section) continue;
            char ratio[32] = "-";
            if (c.ref >= 0) std::snprintf(ratio, sizeof ratio, "%.3fx", c.best_ns / C[c.ref].best_ns);
            std::printf("  %-50s %10.1f %11s %7ld  %.6e\n", c.name.c_str(), c.best_ns, ratio, c.errors, c.checksum);
        }
    };
    std::printf("[1] pixel -> ray (pixels uniform over each image circle)\n");
    print_section(1);
    std::printf("  (axc/OpenCV: time ratio vs undistortPoints batch; < 1 means axc is faster)\n");
    std::printf("  (info row: KB fit to %s's f: k1..k4 = %.4g %.4g %.4g %.4g, residual rms %.2f px;\n"
                "   the central6 fit has k ~ 0, so undistortPoints stops after one Newton step there)\n\n",
                fixture_name(FIXTURE_NONCENTRAL185), kb2.k[0], kb2.k[1], kb2.k[2], kb2.k[3], kb2.rms);

    std::printf("[2] point / direction -> pixel (points at 0.3..10 m along each fixture's rays)\n");
    print_section(2);
    std::printf("  (axc/OpenCV: time ratio vs projectPoints batch on the same 3D points, without its jacobian;\n"
                "   OpenCV's jacobian is d(pixel)/d(intrinsics, pose), axc's is d(pixel)/d(point))\n");
    std::printf("  with Jacobians on both sides: axc_project noncentral185 + J / projectPoints + jacobian = %.2fx\n",
                C[axc_nc_j].best_ns / C[cv_proj_j].best_ns);
    std::printf("  round trip pixel -> ray -> pixel, max error: central %.2g px, non-central %.2g px\n\n",
                roundtrip[0], roundtrip[1]);
    std::printf("  1-point calls: undistortPoints %.1f ns (%.1fx its batch cost), projectPoints %.1f ns (%.1fx)\n\n",
                C[cv_undist1].best_ns, C[cv_undist1].best_ns / C[cv_undist].best_ns,
                C[cv_proj1].best_ns, C[cv_proj1].best_ns / C[cv_proj_c].best_ns);

    // ---- product targets ------------------------------------------------------------
    std::printf("[3] product targets (reported only; the benchmark never fails on timing)\n");
    const double t1 = C[axc_nc].best_ns / C[cv_proj_n].best_ns;
    const double t1j = C[axc_nc_j].best_ns / C[cv_proj_n].best_ns;
    std::printf("  non-central axc_project <= 1.5x cv::fisheye::projectPoints per point:  %.2fx  %s\n",
                t1, t1 <= 1.5 ? "MET" : "NOT MET");
    std::printf("    (with the Jacobian: %.2fx  %s)\n", t1j, t1j <= 1.5 ? "within 1.5x" : "over 1.5x");
    const double t2c = C[axc_unproj[0]].best_ns / C[cv_undist].best_ns;
    const double t2n = C[axc_unproj[1]].best_ns / C[cv_undist].best_ns;
    std::printf("  axc_unproject faster than cv::fisheye::undistortPoints per point:      central %.3fx, "
                "non-central %.3fx  %s\n",
                t2c, t2n, (t2c < 1.0 && t2n < 1.0) ? "MET" : "NOT MET");

    std::printf("\ntotal benchmark time %.1f s, 1-min load average at end %.2f\n",
                std::chrono::duration<double>(Clock::now() - t_start).count(), load_average());
    return 0;
}
