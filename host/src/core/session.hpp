// session.hpp — the data a calibration session is made of, in memory: chart
// observations (observations.json), synthetic ground truth (truth.json,
// test_points.json) and chart poses. File formats: docs/host-files.md.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace axcam {

// One detected chart corner: chart-plane coordinates in metres (Z = 0) and its
// pixel, (0, 0) at the centre of the top-left pixel.
struct Corner {
    double X = 0, Y = 0;
    double u = 0, v = 0;
    // The detector's estimate of the standard deviation of u and v, px
    // (observations.json "sigma_px"); 0: unknown.
    double sigma_px = 0;
};

struct View {
    std::string name;
    std::vector<Corner> corners;
};

struct Observations {
    int image_width = 0, image_height = 0;
    std::vector<View> views;
};

// Chart -> camera: P_camera = R * P_chart + t (R row-major, t in metres).
// Camera frame: x right, y down, z forward.
struct Pose {
    std::array<double, 9> R{{1, 0, 0, 0, 1, 0, 0, 0, 1}};
    std::array<double, 3> t{{0, 0, 0}};

    // The chart point (X, Y, 0) in the camera frame.
    void chart_to_camera(double X, double Y, double P[3]) const
    {
        for (int i = 0; i < 3; ++i) P[i] = R[3 * i] * X + R[3 * i + 1] * Y + t[i];
    }
};

// A ground-truth lens defined by sampled curves, as a ray-traced lens design
// would give them (not a member of the fitted model family): at incidence
// angle theta the image point lies at radius radius_px(theta) from the
// principal point, in the azimuth of the ray, and the ray's apparent origin
// (entrance pupil) lies on the axis at z = shift_m(theta), shift_m(0) = 0.
// Square pixels, no sensor tilt. Curves are interpolated with natural cubic
// splines through the samples.
struct TruthLens {
    std::string name;
    int image_width = 0, image_height = 0;
    double cx = 0, cy = 0;           // principal point, px
    std::vector<double> theta_rad;   // strictly increasing, theta_rad[0] = 0
    std::vector<double> radius_px;   // strictly increasing, radius_px[0] = 0
    std::vector<double> shift_m;     // shift_m[0] = 0
    double image_circle_px = 0;      // radius of the image circle (largest radius used)
};

// A held-out point with its true pixel. at_infinity: (X, Y, Z) is a direction.
struct TestPoint {
    double X = 0, Y = 0, Z = 0;
    bool at_infinity = false;
    double depth_m = 0;              // the nominal depth class (0.3, 0.5, 1, 3; 0 for infinity)
    double u = 0, v = 0;
};

// A chart view kept out of the calibration: its noisy detections (what a
// detector would report) and the exact pixels of the same corners, same order.
struct HeldOutView {
    std::string name;
    Pose pose;
    std::vector<Corner> observed;
    std::vector<Corner> exact;
};

// Throws std::invalid_argument if the lens is unusable: sizes, sample counts,
// monotonicity, theta_rad[0] = radius_px[0] = shift_m[0] = 0, theta < pi.
void validate_truth_lens(const TruthLens& lens);

struct Truth {
    TruthLens lens;
    std::vector<Pose> poses;         // one per view of observations.json, same order
    std::vector<std::string> view_names;  // the views' names, same order (empty: unnamed)
    std::vector<TestPoint> test_points;
    std::vector<HeldOutView> heldout_views;  // truth.json "heldout_views" (optional)
};

}  // namespace axcam
