// report_files.cpp — see report_files.hpp.
#include "report/report_files.hpp"

#include <algorithm>
#include <filesystem>
#include <numeric>

#include "calib/dropped_corners.hpp"
#include "calib/uncertainty.hpp"
#include "core/format.hpp"
#include "core/stats.hpp"
#include "io/json_io.hpp"

namespace axcam {

using nlohmann::json;

namespace {

json radial_terms_json(const axc_radial_params& r, const std::vector<int>& powers)
{
    json a = json::array();
    for (int k : powers) a.push_back({{"power", k}, {"value", r.value[k]}});
    return a;
}

json model_json(const ReportData& d)
{
    const axc_params& P = *d.camera;
    return {{"central", d.central},
            {"sensor", d.sensor},
            {"centre", {P.centre[0], P.centre[1]}},
            {"rho_ref", P.rho_ref},
            {"rho_max", P.rho_max},
            {"rho_valid", d.rho_valid},
            {"max_incidence_deg", d.theta_valid * kDegPerRad},
            {"distortion", radial_terms_json(P.distortion, d.distortion_powers)},
            {"viewpoint_shift", radial_terms_json(P.viewpoint_shift, d.shift_powers)}};
}

json views_json(const ReportData& d)
{
    json views = json::array();
    for (size_t j = 0; j < d.views.size(); ++j) {
        const View& ov = d.observations->views[j];
        const ViewResiduals& r = d.views[j];
        json v = {{"name", ov.name}, {"corners", ov.corners.size()}, {"posed", r.posed}};
        if (r.count) {
            v["rms_px"] = r.rms;
            v["max_px"] = r.max;
            v["residuals"] = r.count;
            v["outlier"] = r.outlier;
            if (d.refit) v["pose"] = pose_json(r.pose);
        }
        views.push_back(v);
    }
    return views;
}

// The 20 largest residuals, largest first.
json worst_json(const ReportData& d)
{
    const std::vector<double>& errs = d.errors;
    std::vector<size_t> worst(errs.size());
    std::iota(worst.begin(), worst.end(), 0);
    std::sort(worst.begin(), worst.end(), [&](size_t a, size_t b) { return errs[a] > errs[b]; });
    json out = json::array();
    for (size_t k = 0; k < std::min<size_t>(20, worst.size()); ++k) {
        const CornerResidual& r = d.residuals[worst[k]];
        out.push_back({{"view", r.view}, {"corner", r.index}, {"u", r.u}, {"v", r.v}, {"du", r.du},
                       {"dv", r.dv}, {"px", r.err}});
    }
    return out;
}

json corners_json(const ReportData& d)
{
    const std::vector<double>& errs = d.errors;
    const size_t N = errs.size();
    const ResidualHistogram& h = d.histogram;
    return {{"total", d.total_corners},
            {"residuals", N},
            {"unprojected", d.unprojected},
            {"mean_px", N ? std::accumulate(errs.begin(), errs.end(), 0.0) / N : 0.0},
            {"median_px", quantile(errs, 0.5)},
            {"p90_px", quantile(errs, 0.9)},
            {"p99_px", quantile(errs, 0.99)},
            {"max_px", N ? *std::max_element(errs.begin(), errs.end()) : 0.0},
            {"sigma_px", d.sigma},
            {"beyond_outlier_sigma", d.beyond_sigma},
            {"histogram", {{"bin_px", h.bin}, {"counts", h.counts}, {"beyond", h.beyond}}},
            {"worst", worst_json(d)}};
}

json coverage_json(const ReportData& d)
{
    const Coverage& c = d.coverage;
    json rings = json::array();
    for (const CoverageRing& r : c.rings)
        rings.push_back({{"from_deg", r.from_deg},
                         {"to_deg", r.to_deg},
                         {"corners", r.corners},
                         // a ring outside the image has no area to cover: null, not 0
                         {"area_fraction", r.cells ? json(double(r.covered) / r.cells) : json(nullptr)}});
    json sectors = json::array();
    const int S = int(c.sector_corners.size());
    for (int s = 0; s < S; ++s)
        sectors.push_back({{"from_deg", 360.0 * s / S},
                           {"to_deg", 360.0 * (s + 1) / S},
                           {"corners", c.sector_corners[s]},
                           {"inside_image", c.sector_inside[s]},
                           {"counted", c.sector_inside[s] >= d.thresholds.sector_min_inside}});
    return {{"inscribed_radius_px", c.rho_inscribed},
            {"reference_radius_px", c.rho_reference},
            {"periphery_radius_px", c.rho_periphery},
            {"periphery_fraction", c.periphery_fraction},
            {"data_radius_px", d.rho_data},
            {"rings", rings},
            {"outer_sectors", sectors}};
}

json parameters_json(const ReportData& d)
{
    json params = json::array();
    for (const ParameterRow& p : d.parameters)
        params.push_back({{"name", p.name},
                          {"value", p.value},
                          {"stddev", p.stddev},
                          {"relative_stddev", p.relative_stddev},
                          {"share", p.share},
                          {"meaningful", p.meaningful},
                          {"uncertain", p.uncertain}});
    return params;
}

std::string terms(const std::vector<int>& powers)
{
    std::string s;
    for (int k : powers) s += " t^" + std::to_string(k);
    return s;
}

}  // namespace

json projection_uncertainty_json(const std::vector<DepthUncertainty>& u)
{
    json j = json::object();
    for (const DepthUncertainty& d : u) j[d.depth] = {{"rms_px", d.rms_px}, {"max_px", d.max_px}, {"points", d.points}};
    return j;
}

json dropped_corners_json(const Observations& obs, const CalibrationResult& r)
{
    json views = json::array();
    for (const ViewDrops& v : drops_by_view(r))
        views.push_back({{"name", obs.views[v.view].name}, {"count", v.corners.size()}, {"corners", v.corners}});
    return {{"count", dropped_count(r)},
            {"threshold_px", r.dropped_above_px},
            {"sigma_px", r.residual_sigma_px},
            {"views", views}};
}

json report_json(const ReportData& d, const std::vector<std::string>& files)
{
    json j;
    j["image"] = {{"width", d.width}, {"height", d.height}};
    j["model"] = model_json(d);
    j["poses"] = d.refit ? "refit" : "given";
    j["rms_px"] = d.rms;
    j["corners"] = corners_json(d);
    j["views"] = views_json(d);
    j["view_rms_median_px"] = d.median_view_rms;
    j["view_outlier_limit_px"] = d.view_limit;
    j["coverage"] = coverage_json(d);
    if (d.result) {
        const CalibrationResult& r = *d.result;
        j["calibration"] = {{"rms_px", r.rms_px},
                            {"iterations", r.iterations},
                            {"projection_uncertainty", projection_uncertainty_json(r.projection_uncertainty)},
                            {"dropped_corners", dropped_corners_json(*d.observations, r)},
                            {"warnings", r.warnings}};
        j["parameters"] = parameters_json(d);
    }
    j["flags"] = json::array();
    for (const Flag& f : d.flags)
        j["flags"].push_back({{"id", f.id}, {"message", f.message}, {"value", f.value}, {"threshold", f.threshold}});
    j["files"] = json::array();
    for (const auto& f : files) j["files"].push_back(std::filesystem::path(f).filename().string());
    return j;
}

std::string report_summary(const ReportData& d)
{
    const axc_params& P = *d.camera;
    const size_t J = d.views.size(), N = d.errors.size();
    const double max_err = N ? *std::max_element(d.errors.begin(), d.errors.end()) : 0.0;
    const double theta_valid_deg = d.theta_valid * kDegPerRad;
    int posed = 0;
    for (const ViewResiduals& v : d.views) posed += v.count > 0;
    std::string s;
    auto line = [&](const std::string& t) { s += t + "\n"; };
    line("Axcam calibration report");
    line("model: " + std::string(d.central ? "central" : "non-central") + ", " + d.sensor + " sensor, f:" +
         terms(d.distortion_powers) + (d.central ? "" : ", g:" + terms(d.shift_powers)) + " (t = rho / " +
         fmt("%g", P.rho_ref) + " px)");
    line("centre (" + fmt("%.2f", P.centre[0]) + ", " + fmt("%.2f", P.centre[1]) + ") px, valid radius " +
         fmt("%.1f", d.rho_valid) + " px = " + fmt("%.1f", theta_valid_deg) + " deg off the axis");
    line("image " + std::to_string(d.width) + " x " + std::to_string(d.height) + ", " + std::to_string(J) +
         " views (" + std::to_string(posed) + " with a pose, " + (d.refit ? "poses re-fitted" : "poses given") +
         "), " + std::to_string(N) + " residuals" +
         (d.unprojected ? ", " + std::to_string(d.unprojected) + " not projectable" : ""));
    line("RMS " + fmt("%.4f", d.rms) + " px" +
         (d.result ? " (calibration " + fmt("%.4f", d.result->rms_px) + " px)" : std::string()) + ", sigma " +
         fmt("%.3f", d.sigma) + " px per axis, median " + fmt("%.3f", quantile(d.errors, 0.5)) + " px, max " +
         fmt("%.3f", max_err) + " px");
    line("views: median RMS " + fmt("%.3f", d.median_view_rms) + " px, " + std::to_string(d.outlier_names.size()) +
         " outlier(s)");
    const Coverage& c = d.coverage;
    line("coverage: " + fmt("%.1f", 100 * c.periphery_fraction) + " % of corners beyond " +
         fmt("%.0f", c.rho_periphery) + " px; outer ring: " + std::to_string(c.sectors_counted - c.sectors_empty) +
         " of " + std::to_string(c.sectors_counted) + " sectors with corners");
    for (const CoverageRing& r : c.rings)
        line("  " + fmt("%3.0f", r.from_deg) + "-" + fmt("%.0f", r.to_deg) + " deg: " + std::to_string(r.corners) +
             " corners, " + (r.cells ? fmt("%.0f", 100.0 * r.covered / r.cells) + " % of the area covered"
                                     : std::string("n/a (the ring lies outside the image)")));
    if (d.result && !d.result->projection_uncertainty.empty())
        line("projection uncertainty (1 sigma, from the corners' noise): " +
             format_uncertainty(d.result->projection_uncertainty));
    if (d.result && dropped_count(*d.result))
        line("calibration: " + dropped_summary(*d.observations, *d.result));
    if (d.result)
        for (const auto& w : d.result->warnings) line("calibration warning: " + w);
    if (d.flags.empty()) line("flags: none");
    for (const Flag& f : d.flags) line("FLAG " + f.id + ": " + f.message);
    return s;
}

}  // namespace axcam
