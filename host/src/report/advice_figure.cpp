// advice_figure.cpp — see advice_figure.hpp.
#include "report/advice_figure.hpp"

#include <algorithm>
#include <cmath>

#include "core/format.hpp"
#include "report/plot.hpp"

namespace axcam {

namespace {

const char* distance_name(AdviceDistance d)
{
    return d == AdviceDistance::close ? "close" : d == AdviceDistance::mid ? "mid-range" : "far";
}

const char* tilt_name(AdviceTilt t)
{
    return t == AdviceTilt::facing             ? "facing"
           : t == AdviceTilt::towards_centre   ? "tilted in"
           : t == AdviceTilt::away_from_centre ? "tilted out"
                                               : "tilted sideways";
}

// The outline of a suggested chart (the board's extent), in pixels, where it projects.
std::vector<cv::Point2d> chart_outline(const ReportData& d, const ViewSuggestion& s)
{
    Intrinsics<double> m = d.model;
    m.rho_valid = valid_radius(m, 2.0 * m.rho_ref);
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (const View& v : d.observations->views)
        for (const Corner& c : v.corners)
            lo[0] = std::min(lo[0], c.X), lo[1] = std::min(lo[1], c.Y), hi[0] = std::max(hi[0], c.X),
            hi[1] = std::max(hi[1], c.Y);
    std::vector<cv::Point2d> out;
    const double corner_x[] = {lo[0], hi[0], hi[0], lo[0], lo[0]}, corner_y[] = {lo[1], lo[1], hi[1], hi[1], lo[1]};
    for (int e = 0; e < 4; ++e)
        for (int k = 0; k < 20; ++k) {
            const double t = k / 20.0, X = corner_x[e] + t * (corner_x[e + 1] - corner_x[e]),
                         Y = corner_y[e] + t * (corner_y[e + 1] - corner_y[e]);
            double P[3], uv[2];
            s.pose.chart_to_camera(X, Y, P);
            if (project_point(m, P, uv) && uv[0] > -0.5 && uv[1] > -0.5 && uv[0] < d.width && uv[1] < d.height)
                out.emplace_back(uv[0], uv[1]);
        }
    return out;
}

// The per-region map: each cell painted by its best reduction, scaled to the map's range.
void paint_cells(plot::ImagePlot& fig, const CaptureAdvice& a, double lo, double hi)
{
    for (const AdviceCell& c : a.cells) {
        if (!c.in_field) continue;
        cv::Mat mask(a.cells_y, a.cells_x, CV_8U, cv::Scalar(0));
        mask.at<uint8_t>(c.y, c.x) = 255;
        fig.fill(mask, plot::ramp(hi > lo ? (c.reduction - lo) / (hi - lo) : 1.0), 0.45);
    }
}

}  // namespace

ReportAdvice report_advice(const ReportData& d)
{
    ReportAdvice r;
    if (!d.result) r.why_not = "no calibration result";
    else if (d.result->parameter_covariance.empty()) r.why_not = "the calibration has no covariance";
    if (!r.why_not.empty()) return r;
    try {
        r.advice = capture_advice(advice_input(*d.result, *d.observations));
    } catch (const std::invalid_argument& e) {
        r.why_not = e.what();
    }
    return r;
}

std::optional<Flag> advice_flag(const ReportAdvice& a, const AdviceOptions& o)
{
    if (!a.advice || !a.advice->near_flag) return std::nullopt;
    Flag f;
    f.id = "near_range_uncertainty";
    f.message = "projection uncertainty at 0.3 m is " + fmt("%.1f", a.advice->near_ratio) +
                " x that at infinity: add close views (advice.png)";
    f.value = a.advice->near_ratio;
    f.threshold = o.near_ratio;
    return f;
}

void draw_advice(const ReportData& d, const CaptureAdvice& a, OutputSet& outputs, const std::string& path)
{
    plot::ImagePlot fig(d.width, d.height, "Capture advice: where one more view reduces the projection uncertainty most");
    double lo = INFINITY, hi = -INFINITY;
    for (const AdviceCell& c : a.cells)
        if (c.in_field) lo = std::min(lo, c.reduction), hi = std::max(hi, c.reduction);
    if (!(hi >= lo)) lo = hi = 0;
    paint_cells(fig, a, lo, hi);
    for (const View& v : d.observations->views)
        for (const Corner& k : v.corners) fig.dot(k.u, k.v, cv::Scalar(150, 150, 150), 1);
    std::vector<cv::Point2d> field;
    for (int i = 0; i < 360; ++i) {
        const double t = 2 * M_PI * i / 360, xy[2] = {a.rho_field * std::cos(t), a.rho_field * std::sin(t)};
        double uv[2];
        ideal_to_pixel(d.model, xy, uv);
        field.emplace_back(uv[0], uv[1]);
    }
    fig.polyline(field, plot::kBlack, 2);
    for (size_t k = 0; k < a.suggestions.size(); ++k) {
        const ViewSuggestion& s = a.suggestions[k];
        const auto outline = chart_outline(d, s);
        for (const cv::Point2d& p : outline) fig.dot(p.x, p.y, plot::kPurple, 2);
        fig.dot(s.u, s.v, plot::kBlack, 14);
        fig.label(s.u, s.v, std::to_string(k + 1), cv::Scalar(255, 255, 255), 0.8);
        fig.note(std::to_string(k + 1) + ": " + distance_name(s.distance) + " " + fmt("%.2f", s.distance_m) + " m, " +
                 fmt("%.0f", s.incidence_deg) + " deg");
        fig.note(std::string("   ") + tilt_name(s.tilt) + ", " + fmt("%.3f", s.before_px) + " -> " +
                 fmt("%.3f", s.after_px) + " px");
    }
    fig.legend("image field", plot::kBlack);
    fig.legend("suggested chart (outline)", plot::kPurple);
    fig.note("grey dots: corners so far");
    fig.note("uncertainty now " + fmt("%.3f", a.current_px) + " px (rms,");
    fig.note("  0.3 m, 1 m and infinity)");
    if (a.near_flag) {
        fig.note("0.3 m is " + fmt("%.1f", a.near_ratio) + " x infinity:");
        fig.note("  add close views");
    }
    fig.note("tilted in: the chart's edge nearer");
    fig.note("  the image centre towards the camera");
    fig.colorbar(100 * lo, 100 * hi, "best reduction by one view there (%)");
    fig.save(outputs, path);
}

nlohmann::json advice_json(const ReportAdvice& r)
{
    if (!r.advice) return {{"available", false}, {"why_not", r.why_not}};
    const CaptureAdvice& a = *r.advice;
    nlohmann::json j = {{"available", true},
                        {"noise_sigma_px", a.noise_sigma_px},
                        {"field_radius_px", a.rho_field},
                        {"uncertainty_px", a.current_px},
                        {"near_ratio", a.near_ratio},
                        {"near_flag", a.near_flag},
                        {"candidates", a.candidates},
                        {"seconds", a.seconds}};
    for (const DepthUncertainty& u : a.current) j["uncertainty_by_depth_px"][u.depth] = u.rms_px;
    j["suggestions"] = nlohmann::json::array();
    for (const ViewSuggestion& s : a.suggestions)
        j["suggestions"].push_back({{"u", s.u},
                                    {"v", s.v},
                                    {"incidence_deg", s.incidence_deg},
                                    {"azimuth_deg", s.azimuth_deg},
                                    {"distance", distance_name(s.distance)},
                                    {"distance_m", s.distance_m},
                                    {"tilt", tilt_name(s.tilt)},
                                    {"before_px", s.before_px},
                                    {"after_px", s.after_px},
                                    {"pose", {{"R", s.pose.R}, {"t", s.pose.t}}},
                                    {"text", s.text}});
    nlohmann::json cells = nlohmann::json::array();
    for (int y = 0; y < a.cells_y; ++y) {
        nlohmann::json row = nlohmann::json::array();
        for (int x = 0; x < a.cells_x; ++x) {
            const AdviceCell& c = a.cells[(size_t)y * a.cells_x + x];
            row.push_back(c.in_field ? nlohmann::json(c.reduction) : nlohmann::json(nullptr));
        }
        cells.push_back(row);
    }
    j["region_reduction"] = {{"cells_x", a.cells_x}, {"cells_y", a.cells_y}, {"rows", cells}};
    return j;
}

std::string advice_summary(const ReportAdvice& r)
{
    if (!r.advice) return "capture advice: none (" + r.why_not + ")\n";
    std::string s = "capture advice (advice.png):\n";
    for (const std::string& l : r.advice->lines) s += "  " + l + "\n";
    return s;
}

}  // namespace axcam
