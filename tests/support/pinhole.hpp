// pinhole.hpp — the host tests' ideal pinhole camera for rendered chart views
// (render_chart.hpp): its rays as a ChartCamera, its exact projection of a
// chart point at a pose, a frontal chart pose, and a rendered Image as a cv::Mat.
#pragma once

#include <cmath>
#include <cstdint>

#include <opencv2/core.hpp>

#include "core/session.hpp"
#include "io/image_io.hpp"
#include "sim/chart_camera.hpp"
#include "vision/board.hpp"

// A pinhole camera: f px, principal point (cx, cy).
struct Pinhole {
    double f, cx, cy;
    uint32_t w, h;
    axcam::ChartCamera camera() const
    {
        axcam::ChartCamera c;
        const Pinhole p = *this;
        c.ray = [p](const double px[2], double o[3], double d[3]) {
            o[0] = o[1] = o[2] = 0;
            const double x = (px[0] - p.cx) / p.f, y = (px[1] - p.cy) / p.f, n = std::sqrt(x * x + y * y + 1);
            d[0] = x / n;
            d[1] = y / n;
            d[2] = 1 / n;
            return true;
        };
        c.width = w;
        c.height = h;
        c.cx = cx;
        c.cy = cy;
        c.vignetting_radius_px = std::hypot(double(w), double(h)) / 2;
        return c;
    }
    void project(const axcam::Pose& pose, double X, double Y, double uv[2]) const
    {
        double P[3];
        for (int i = 0; i < 3; ++i) P[i] = pose.R[3 * i] * X + pose.R[3 * i + 1] * Y + pose.t[i];
        uv[0] = cx + f * P[0] / P[2];
        uv[1] = cy + f * P[1] / P[2];
    }
};

// Rotation about z by roll then about x by tilt (radians): the board seen from
// its front, its centre (the middle of its corners) at `dist` in front of the
// camera, shifted by (sx, sy) metres.
inline axcam::Pose frontal_pose(const axcam::BoardSpec& b, double roll, double tilt, double dist, double sx = 0,
                                double sy = 0)
{
    const double cr = std::cos(roll), sr = std::sin(roll), ct = std::cos(tilt), st = std::sin(tilt);
    const double Rz[9] = {cr, -sr, 0, sr, cr, 0, 0, 0, 1};
    const double Rx[9] = {1, 0, 0, 0, ct, -st, 0, st, ct};
    axcam::Pose p;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            double s = 0;
            for (int k = 0; k < 3; ++k) s += Rx[3 * i + k] * Rz[3 * k + j];
            p.R[3 * i + j] = s;
        }
    const double Xc = b.corner_x(b.corner_count() - 1) / 2, Yc = b.corner_y(b.corner_count() - 1) / 2;
    const double centre[3] = {sx, sy, dist};
    for (int i = 0; i < 3; ++i) p.t[i] = centre[i] - (p.R[3 * i] * Xc + p.R[3 * i + 1] * Yc);
    return p;
}

// A GREY image as an 8-bit cv::Mat (a copy).
inline cv::Mat as_mat(const axcam::Image& img)
{
    return cv::Mat(int(img.height), int(img.width), CV_8UC1, const_cast<uint8_t*>(img.pixels.data())).clone();
}
