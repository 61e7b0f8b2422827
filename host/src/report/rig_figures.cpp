// rig_figures.cpp — see rig_figures.hpp.
#include "report/rig_figures.hpp"

#include <algorithm>
#include <cmath>

#include "report/plot.hpp"

namespace axcam {

cv::Mat rig_top_view(const std::vector<Pose>& camera_poses, const std::vector<std::array<double, 3>>& chart_centres)
{
    // The axes' drawn length: a tenth of the scene's extent, at least 2 cm.
    double lo_x = 0, hi_x = 0, lo_z = 0, hi_z = 0;
    auto extend = [&](double x, double z) {
        lo_x = std::min(lo_x, x), hi_x = std::max(hi_x, x), lo_z = std::min(lo_z, z), hi_z = std::max(hi_z, z);
    };
    for (const Pose& p : camera_poses) extend(p.t[0], p.t[2]);
    for (const auto& c : chart_centres) extend(c[0], c[2]);
    const double span = std::max({hi_x - lo_x, hi_z - lo_z, 0.1});
    const double axis = std::max(0.02, 0.1 * span);
    // the same scale on both axes: a square figure over a square range
    const double cx = 0.5 * (lo_x + hi_x), cz = 0.5 * (lo_z + hi_z), half = 0.5 * span + 1.5 * axis;
    plot::Figure f(900, 900, "rig from above (x right, z up; y points down, into the picture)");
    f.x_axis("x (m)", cx - half, cx + half);
    f.y_axis("z (m)", cz - half, cz + half);
    std::vector<double> chart_x, chart_z;
    for (const auto& c : chart_centres) chart_x.push_back(c[0]), chart_z.push_back(c[2]);
    if (!chart_x.empty()) f.scatter(chart_x, chart_z, plot::kGrey, "chart positions", 3);
    std::vector<double> cam_x, cam_z;
    for (size_t k = 0; k < camera_poses.size(); ++k) {
        const Pose& p = camera_poses[k];
        cam_x.push_back(p.t[0]);
        cam_z.push_back(p.t[2]);
        // columns of R: the camera's axes in the rig frame
        f.line({p.t[0], p.t[0] + axis * p.R[2]}, {p.t[2], p.t[2] + axis * p.R[8]}, plot::kBlue,
               k == 0 ? "optical axis (z)" : "", false, 2);
        f.line({p.t[0], p.t[0] + 0.5 * axis * p.R[0]}, {p.t[2], p.t[2] + 0.5 * axis * p.R[6]}, plot::kOrange,
               k == 0 ? "camera x axis" : "", false, 2);
    }
    f.scatter(cam_x, cam_z, plot::kBlack, "cameras", 4);
    f.note(std::to_string(camera_poses.size()) + " cameras, " + std::to_string(chart_centres.size()) +
           " chart positions");
    return f.render();
}

cv::Mat pair_error_figure(const std::vector<PairErrorBar>& pairs, const std::string& title)
{
    plot::Figure f(900, 500, title);
    f.x_axis("neighbouring pair", -0.5, double(pairs.size()) - 0.5);
    f.y_axis("prediction error (px)", 0);
    std::vector<double> x, mean, p90;
    std::vector<std::pair<double, std::string>> ticks;
    for (size_t i = 0; i < pairs.size(); ++i) {
        const double at = double(i);
        const bool some = pairs[i].count > 0;
        x.push_back(at);
        mean.push_back(some ? pairs[i].mean_px : 0);
        p90.push_back(some ? pairs[i].p90_px : 0);
        ticks.push_back({at, pairs[i].label + (some ? "" : " n/a")});
    }
    std::vector<double> left, right;
    for (double v : x) left.push_back(v - 0.18), right.push_back(v + 0.18);
    f.bars(left, mean, 0.34, plot::kBlue, "average");
    f.bars(right, p90, 0.34, plot::kOrange, "90th percentile");
    f.x_ticks(ticks);
    return f.render();
}

}  // namespace axcam
