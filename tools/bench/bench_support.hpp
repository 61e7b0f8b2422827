// tools/bench/bench_support.hpp — what the runtime benchmarks share: the
// fixture cameras, rays uniform over an image circle, the OpenCV fisheye
// (Kannala-Brandt) camera fitted to a fixture, an output checksum.
#pragma once

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <vector>

#include "axcam.h"
extern "C" {
#include "support/fixtures.h"
}

namespace bench {

struct Camera {
    axc_params params;
    axc_model model;
};

struct Rays {
    std::vector<float> pixel;     // 2N: (u, v)
    std::vector<float> direction; // 3N: unit directions
    std::vector<float> point;     // 3N: origin + s * direction, s in [0.3, 10] m
    size_t n = 0;
};

struct KannalaBrandt {
    double f = 0, cx = 0, cy = 0, k[4] = {0, 0, 0, 0};
    double rms = 0, max = 0; // fit residual, px
    cv::Matx33d K() const { return cv::Matx33d(f, 0, cx, 0, f, cy, 0, 0, 1); }
    cv::Vec4d D() const { return cv::Vec4d(k[0], k[1], k[2], k[3]); }
};

inline Camera load_camera(int which)
{
    Camera c;
    fixture_params(which, &c.params);
    int err = axc_model_init(&c.model, &c.params);
    if (err) {
        std::fprintf(stderr, "axc_model_init(%s): %s\n", fixture_name(which), axc_strerror(err));
        std::exit(1);
    }
    return c;
}

// Pixels uniform over the image circle: uniform in a disk around the optical
// centre slightly larger than the circle, kept where axc_unproject succeeds.
inline Rays make_rays(const Camera &cam, size_t n, uint64_t seed)
{
    const axc_model &m = cam.model;
    const double *S = cam.params.stretch;
    const double stretch = std::max(std::hypot(S[0], S[1]), std::hypot(S[2], S[3]));
    const double r_disk = 1.02 * stretch * m.rho_valid;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    Rays r;
    r.n = n;
    r.pixel.resize(2 * n);
    r.direction.resize(3 * n);
    r.point.resize(3 * n);
    for (size_t i = 0; i < n;) {
        const double rad = r_disk * std::sqrt(uni(rng)), phi = 2.0 * M_PI * uni(rng);
        float px[2] = {(float)(cam.params.centre[0] + rad * std::cos(phi)),
                       (float)(cam.params.centre[1] + rad * std::sin(phi))};
        float o[3], d[3];
        if (axc_unproject(&m, px, o, d) != AXC_OK) continue;
        const float s = (float)(0.3 * std::pow(10.0 / 0.3, uni(rng)));
        std::memcpy(&r.pixel[2 * i], px, sizeof px);
        std::memcpy(&r.direction[3 * i], d, sizeof d);
        for (int k = 0; k < 3; ++k) r.point[3 * i + k] = o[k] + s * d[k];
        ++i;
    }
    return r;
}

// Least-squares Kannala-Brandt fit (see bench.cpp's header comment).
inline KannalaBrandt fit_kannala_brandt(const axc_model &m)
{
    float smax, cmax;
    axc_field_of_view(&m, &smax, &cmax);
    const double theta_max = std::atan2((double)smax, (double)cmax);
    const int NT = 400, NP = 16;
    std::vector<double> th, ph, us, vs;
    for (int j = 1; j <= NT; ++j) {
        const double theta = theta_max * (j - 0.001) / NT; // stay just inside the edge
        for (int k = 0; k < NP; ++k) {
            const double phi = 2.0 * M_PI * (k + 0.5) / NP;
            const float d[3] = {(float)(std::sin(theta) * std::cos(phi)),
                                (float)(std::sin(theta) * std::sin(phi)), (float)std::cos(theta)};
            float px[2];
            if (axc_project_direction(&m, d, px, nullptr) != AXC_OK) continue;
            th.push_back(theta); ph.push_back(phi); us.push_back(px[0]); vs.push_back(px[1]);
        }
    }
    const int rows = (int)th.size();
    cv::Mat A = cv::Mat::zeros(2 * rows, 7, CV_64F), b(2 * rows, 1, CV_64F), x;
    for (int i = 0; i < rows; ++i) {
        const double c = std::cos(ph[i]), s = std::sin(ph[i]);
        double t = th[i];
        A.at<double>(2 * i, 0) = 1.0;
        A.at<double>(2 * i + 1, 1) = 1.0;
        for (int p = 0; p < 5; ++p, t *= th[i] * th[i]) {
            A.at<double>(2 * i, 2 + p) = c * t;
            A.at<double>(2 * i + 1, 2 + p) = s * t;
        }
        b.at<double>(2 * i) = us[i];
        b.at<double>(2 * i + 1) = vs[i];
    }
    cv::solve(A, b, x, cv::DECOMP_SVD);
    KannalaBrandt kb;
    kb.cx = x.at<double>(0);
    kb.cy = x.at<double>(1);
    kb.f = x.at<double>(2);
    for (int p = 0; p < 4; ++p) kb.k[p] = x.at<double>(3 + p) / kb.f;
    cv::Mat res = A * x - b;
    double ss = 0;
    for (int i = 0; i < rows; ++i) {
        const double e = std::hypot(res.at<double>(2 * i), res.at<double>(2 * i + 1));
        ss += e * e;
        kb.max = std::max(kb.max, e);
    }
    kb.rms = std::sqrt(ss / rows);
    return kb;
}

inline double checksum(const float *v, size_t n)
{
    double s = 0;
    for (size_t i = 0; i < n; ++i) s += (double)v[i] * (double)((i % 7) + 1);
    return s;
}

}  // namespace bench
