// report_figures.cpp — see report_figures.hpp.
#include "report/report_figures.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "core/format.hpp"
#include "core/stats.hpp"
#include "report/plot.hpp"

namespace axcam {

namespace {

// Radius at which the incidence angle reaches theta, in [0, rho_hi] (the
// angle grows monotonically there); rho_hi if it never does.
double radius_of_angle(const Intrinsics<double>& m, double theta, double rho_hi)
{
    if (incidence(m, rho_hi) <= theta) return rho_hi;
    double lo = 0, hi = rho_hi;
    for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (lo + hi);
        (incidence(m, mid) < theta ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

// A circle of the ideal plane in pixels.
std::vector<cv::Point2d> ideal_circle(const Intrinsics<double>& m, double rho, int n = 360)
{
    std::vector<cv::Point2d> pts;
    for (int i = 0; i < n; ++i) {
        const double a = 2 * M_PI * i / n, xy[2] = {rho * std::cos(a), rho * std::sin(a)};
        double uv[2];
        ideal_to_pixel(m, xy, uv);
        pts.emplace_back(uv[0], uv[1]);
    }
    return pts;
}

double largest_error(const ReportData& d)
{
    return d.errors.empty() ? 0.0 : *std::max_element(d.errors.begin(), d.errors.end());
}

// The coverage picture's notes: the periphery and a table of the rings.
void coverage_notes(const ReportData& d, plot::ImagePlot& fig)
{
    fig.note("shaded: inside some chart's hull");
    fig.note("dots: corners, coloured by view");
    fig.note(fmt("%.1f", 100 * d.coverage.periphery_fraction) + " % of corners in the periphery");
    fig.note("ring      corners   area covered");
    for (const CoverageRing& r : d.coverage.rings) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "%3d-%3.0f deg %6d   ", int(r.from_deg), r.to_deg, r.corners);
        // a ring wholly outside the image has no area to cover: n/a, not 0 %
        fig.note(buf + (r.cells ? fmt("%5.1f %%", 100.0 * r.covered / r.cells) : std::string("  n/a")));
    }
}

}  // namespace

void draw_residuals(const ReportData& d, OutputSet& outputs, const std::string& path)
{
    const std::vector<double>& errs = d.errors;
    plot::ImagePlot fig(d.width, d.height, "Residuals (projected - detected), magnified");
    const double p95 = std::max(1e-6, quantile(errs, 0.95));
    const double mag = plot::nice_floor(0.02 * d.width / p95);
    const double cmax = d.sigma > 0 ? 4 * d.sigma : std::max(1e-3, quantile(errs, 0.99));
    fig.polyline(ideal_circle(d.model, d.rho_valid), plot::kBlack, 2);
    // the largest last, on top
    std::vector<size_t> order(errs.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return errs[a] < errs[b]; });
    for (size_t k : order) {
        const CornerResidual& r = d.residuals[k];
        fig.arrow(r.u, r.v, mag * r.du, mag * r.dv, plot::ramp(r.err / cmax), r.err > cmax ? 2 : 1);
    }
    fig.legend("valid radius (image circle)", plot::kBlack);
    fig.note("arrow = residual x " + fmt("%g", mag));
    fig.note(std::to_string(errs.size()) + " corners, RMS " + fmt("%.3f", d.rms) + " px");
    fig.note("sigma per axis " + fmt("%.3f", d.sigma) + " px");
    fig.note("largest " + fmt("%.3f", largest_error(d)) + " px");
    fig.colorbar(0, cmax, "|residual| (px), red >= 4 sigma");
    fig.save(outputs, path);
}

void draw_residual_histogram(const ReportData& d, OutputSet& outputs, const std::string& path)
{
    const ResidualHistogram& h = d.histogram;
    const double sigma = d.sigma, outlier = d.thresholds.corner_outlier_sigma;
    plot::Figure fig(1000, 600, "Residual magnitudes");
    fig.x_axis("|residual| (px)", 0, h.xmax);
    fig.y_axis("corners per bin");
    fig.bars(h.centres, h.counts, h.bin, plot::kBlue, "corners (bin " + fmt("%.3g", h.bin) + " px)");
    if (sigma > 0) {
        std::vector<double> rx, ry;
        for (int i = 0; i <= 200; ++i) {
            const double r = h.xmax * i / 200;
            rx.push_back(r);
            ry.push_back(double(d.errors.size()) * h.bin * r / (sigma * sigma) * std::exp(-r * r / (2 * sigma * sigma)));
        }
        fig.line(rx, ry, plot::kOrange, "Rayleigh, sigma " + fmt("%.3f", sigma) + " px per axis");
    }
    fig.vline(d.rms, plot::kGreen, "RMS " + fmt("%.3f", d.rms) + " px", false);
    if (outlier * sigma < h.xmax) fig.vline(outlier * sigma, plot::kRed, fmt("%g", outlier) + " sigma");
    if (h.beyond) fig.note(std::to_string(h.beyond) + " corner(s) beyond " + fmt("%.3g", h.xmax) + " px");
    fig.save(outputs, path);
}

void draw_coverage(const ReportData& d, OutputSet& outputs, const std::string& path)
{
    const Intrinsics<double>& m = d.model;
    const Coverage& c = d.coverage;
    plot::ImagePlot fig(d.width, d.height, "Coverage: corners, chart area, rings of incidence angle");
    fig.fill(c.outside, cv::Scalar(200, 200, 200));
    cv::Mat cov_in = c.covered.clone();
    cov_in.setTo(0, c.outside);
    fig.fill(cov_in, cv::Scalar(250, 225, 200));
    for (int r = 1; r < int(c.rings.size()); ++r) {
        const double rho = radius_of_angle(m, r * 15.0 / kDegPerRad, d.rho_valid);
        const auto ring = ideal_circle(m, rho);
        fig.polyline(ring, plot::kGrey, 1, true, true);
        fig.label(ring[315].x, ring[315].y, std::to_string(15 * r) + " deg", plot::kBlack, 0.5);
    }
    const auto& views = d.observations->views;
    const size_t J = views.size();
    for (size_t j = 0; j < J; ++j) {
        const cv::Scalar colour = plot::ramp(J > 1 ? double(j) / (J - 1) : 0.0);
        for (const Corner& k : views[j].corners) fig.dot(k.u, k.v, colour, 2);
    }
    const bool reference_shown = c.rho_reference > d.rho_valid * 1.001;
    fig.polyline(ideal_circle(m, d.rho_valid), plot::kBlack, 2);
    fig.polyline(ideal_circle(m, c.rho_periphery), plot::kRed, 2, true, true);
    if (reference_shown) fig.polyline(ideal_circle(m, c.rho_reference), plot::kPurple, 1, true, true);
    fig.legend("valid radius (" + fmt("%.1f", d.theta_valid * kDegPerRad) + " deg)", plot::kBlack);
    fig.legend("periphery: " + fmt("%.0f", 100 * d.thresholds.periphery_radius) + " % of reference", plot::kRed,
               true);
    if (reference_shown) fig.legend("reference radius", plot::kPurple, true);
    fig.legend("15 deg rings", plot::kGrey, true);
    coverage_notes(d, fig);
    fig.save(outputs, path);
}

void draw_distortion(const ReportData& d, OutputSet& outputs, const std::string& path)
{
    const Intrinsics<double>& m = d.model;
    const double rho_hi = std::max(d.rho_valid, d.rho_data);
    std::vector<double> r, f, th_deg;
    for (int i = 0; i <= 300; ++i) {
        const double rho = 1.05 * rho_hi * i / 300;
        r.push_back(rho);
        f.push_back(distortion(m, rho));
        th_deg.push_back(incidence(m, rho) * kDegPerRad);
    }
    plot::Figure fig(1000, 600, "Distortion f(rho) and incidence angle");
    fig.x_axis("ideal-plane radius rho (px)", 0, 1.05 * rho_hi);
    fig.y_axis("f(rho) (px)");
    fig.y2_axis("incidence angle (deg)");
    fig.line(r, f, plot::kBlue, "f(rho), left axis");
    fig.line(r, th_deg, plot::kOrange, "incidence angle, right axis", true);
    fig.hline(90, plot::kGrey, "90 deg", true, true);
    fig.vline(d.rho_valid, plot::kRed, "valid radius " + fmt("%.0f", d.rho_valid) + " px");
    fig.vline(d.rho_data, plot::kGreen, "outermost corner " + fmt("%.0f", d.rho_data) + " px");
    fig.save(outputs, path);
}

void draw_viewpoint_shift(const ReportData& d, OutputSet& outputs, const std::string& path)
{
    std::vector<double> a, g;
    for (int i = 0; i <= 300; ++i) {
        const double rho = d.rho_valid * i / 300;
        a.push_back(incidence(d.model, rho) * kDegPerRad);
        g.push_back(1000.0 * viewpoint_shift(d.model, rho));
    }
    plot::Figure fig(1000, 600, "Viewpoint shift g against incidence angle");
    fig.x_axis("incidence angle (deg)", 0, d.theta_valid * kDegPerRad);
    const double gmax = *std::max_element(g.begin(), g.end()), gmin = *std::min_element(g.begin(), g.end());
    if (d.central || gmax - gmin < 1e-6) fig.y_axis("g (mm)", std::min(-1.0, gmin), std::max(1.0, gmax));
    else fig.y_axis("g (mm)");
    fig.line(a, g, plot::kBlue, d.central ? "g = 0 (central model)" : "g: ray origin on the axis");
    fig.note("g > 0: the ray starts in front of the axis origin");
    fig.save(outputs, path);
}

void draw_views(const ReportData& d, OutputSet& outputs, const std::string& path)
{
    const size_t J = d.views.size();
    std::vector<double> x, h;
    std::vector<cv::Scalar> colours;
    int unused = 0;
    for (size_t j = 0; j < J; ++j) {
        const ViewResiduals& v = d.views[j];
        x.push_back(double(j));
        h.push_back(v.count ? v.rms : 0.0);
        colours.push_back(v.outlier ? plot::kRed : plot::kBlue);
        unused += !v.count;
    }
    plot::Figure fig(std::max(1000, std::min(2400, int(J) * 22 + 200)), 600, "RMS per view");
    fig.x_axis("view (order in the observations)", -0.5, J - 0.5);
    fig.y_axis("RMS (px)", 0, std::max(1e-3, std::max(d.view_limit, d.max_view_rms)) * 1.15);
    fig.bars(x, h, 0.8, plot::kBlue, "view RMS", colours);
    fig.hline(d.median_view_rms, plot::kGreen, "median " + fmt("%.3f", d.median_view_rms) + " px");
    fig.hline(d.view_limit, plot::kRed, "outlier above " + fmt("%.3f", d.view_limit) + " px");
    for (const auto& n : d.outlier_names) fig.note("outlier: " + n);
    if (unused) fig.note(std::to_string(unused) + " view(s) without a pose (no bar)");
    fig.save(outputs, path);
}

}  // namespace axcam
