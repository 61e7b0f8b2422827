// report_data.cpp — see report_data.hpp and docs/report.md. All numbers come
// from the double-precision mirror of the runtime's model (model_math.hpp),
// the same one the calibration minimises, so the RMS here is the
// calibration's RMS.
#include "report/report_data.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "core/errors.hpp"
#include "core/format.hpp"
#include "core/pose_fit.hpp"
#include "core/pose_start.hpp"
#include "core/stats.hpp"

namespace axcam {

namespace {

bool ideal_in_image(const Intrinsics<double>& m, int width, int height, double rho, double azimuth)
{
    const double xy[2] = {rho * std::cos(azimuth), rho * std::sin(azimuth)};
    const double w = 1.0 + m.projective[0] * xy[0] + m.projective[1] * xy[1];
    if (!(w > 0)) return false;
    double uv[2];
    ideal_to_pixel(m, xy, uv);
    return uv[0] >= -0.5 && uv[0] <= width - 0.5 && uv[1] >= -0.5 && uv[1] <= height - 0.5;
}

// Radius of the largest ideal-plane circle about the axis that the image holds.
double inscribed_radius(const Intrinsics<double>& m, int width, int height)
{
    double best = std::numeric_limits<double>::infinity();
    const double hi0 = 4.0 * std::max(width, height) / std::max(1e-6, std::fabs(m.stretch[3]));
    for (int i = 0; i < 720; ++i) {
        const double a = 2 * M_PI * i / 720;
        if (!ideal_in_image(m, width, height, 0, a)) return 0;  // the axis is outside the image
        double lo = 0, hi = hi0;
        for (int k = 0; k < 50; ++k) {
            const double mid = 0.5 * (lo + hi);
            (ideal_in_image(m, width, height, mid, a) ? lo : hi) = mid;
        }
        best = std::min(best, lo);
    }
    return best;
}

const char* sensor_name(int kind)
{
    return kind == AXC_SENSOR_HOMOGRAPHY ? "homography" : kind == AXC_SENSOR_AFFINE ? "affine" : "identity";
}

// The camera and the image, after checking the input.
void describe_model(const ReportInput& in, ReportData& d)
{
    if (!in.camera || !in.observations) throw std::invalid_argument("write_report: camera and observations are required");
    const axc_params& P = *in.camera;
    const Observations& obs = *in.observations;
    const size_t J = obs.views.size();
    if (!in.poses.empty() && in.poses.size() != J)
        throw std::invalid_argument("write_report: " + std::to_string(in.poses.size()) + " poses for " +
                                    std::to_string(J) + " views");
    if (in.result && in.result->view_used.size() != J)
        throw std::invalid_argument("write_report: the calibration result is not of these observations");
    axc_model am;
    check_axc(axc_model_init(&am, &P), "write_report: camera");
    d.camera = in.camera;
    d.observations = in.observations;
    d.result = in.result;
    d.thresholds = in.thresholds;
    d.model = intrinsics_from_params(P);
    const RadialPoly<double>& g = d.model.viewpoint_shift;
    d.central = g.count == 0 || std::all_of(g.c, g.c + g.count, [](double c) { return c == 0.0; });
    d.sensor = sensor_name(P.sensor_kind);
    d.distortion_powers = radial_powers(P.distortion);
    d.shift_powers = radial_powers(P.viewpoint_shift);
    d.rho_valid = d.model.rho_valid;
    d.theta_valid = incidence(d.model, d.rho_valid);
    d.width = obs.image_width > 0 ? obs.image_width : int(P.image_width);
    d.height = obs.image_height > 0 ? obs.image_height : int(P.image_height);
}

// The given poses (of the views the result used), or each view's re-fitted.
void pose_views(const ReportInput& in, ReportData& d)
{
    const Observations& obs = *in.observations;
    const Intrinsics<double>& m = d.model;
    d.refit = in.poses.empty();
    d.views.assign(obs.views.size(), ViewResiduals());
    const Projector project = [&m](const double Pc[3], double uv[2]) { return project_point(m, Pc, uv, true); };
    for (size_t j = 0; j < obs.views.size(); ++j) {
        ViewResiduals& v = d.views[j];
        if (!d.refit) {
            v.pose = in.poses[j];
            v.posed = !in.result || in.result->view_used[j];
            continue;
        }
        Pose start;
        v.posed = initial_pose(*in.camera, obs.views[j].corners, start) &&
                  fit_pose(obs.views[j].corners, project, start, v.pose);
    }
}

// Where corner c lies on the ideal plane.
CornerPlace place_of(const ReportData& d, const Corner& c)
{
    CornerPlace pl;
    const double uvo[2] = {c.u, c.v};
    double xy[2];
    if (pixel_to_ideal(d.model, uvo, xy)) {
        pl.rho = std::hypot(xy[0], xy[1]);
        pl.azimuth = std::atan2(xy[1], xy[0]);
        if (pl.rho <= d.rho_valid) pl.theta_deg = incidence(d.model, pl.rho) * kDegPerRad;
    }
    return pl;
}

// Every corner's place; every posed corner's residual, per view and in all.
void residuals(ReportData& d)
{
    const Observations& obs = *d.observations;
    double sum2 = 0;
    for (size_t j = 0; j < obs.views.size(); ++j) {
        ViewResiduals& view = d.views[j];
        double vs = 0;
        for (size_t i = 0; i < obs.views[j].corners.size(); ++i) {
            const Corner& c = obs.views[j].corners[i];
            ++d.total_corners;
            d.places.push_back(place_of(d, c));
            CornerPlace& pl = d.places.back();
            d.rho_data = std::max(d.rho_data, pl.rho);  // NaN (not back-projected) leaves it
            if (!view.posed) continue;
            double Pc[3], uv[2];
            view.pose.chart_to_camera(c.X, c.Y, Pc);
            if (!project_point(d.model, Pc, uv, true) || !std::isfinite(uv[0]) || !std::isfinite(uv[1])) {
                ++d.unprojected;
                continue;
            }
            CornerResidual r;
            r.view = int(j);
            r.index = int(i);
            r.u = c.u;
            r.v = c.v;
            r.du = uv[0] - c.u;
            r.dv = uv[1] - c.v;
            r.err = std::hypot(r.du, r.dv);
            // beyond the valid radius: the angle of the chart point instead
            if (!std::isfinite(pl.theta_deg)) pl.theta_deg = std::atan2(std::hypot(Pc[0], Pc[1]), Pc[2]) * kDegPerRad;
            vs += r.err * r.err;
            view.max = std::max(view.max, r.err);
            ++view.count;
            d.residuals.push_back(r);
            d.errors.push_back(r.err);
        }
        sum2 += vs;
        if (view.count) view.rms = std::sqrt(vs / view.count);
    }
    const size_t N = d.residuals.size();
    d.rms = N ? std::sqrt(sum2 / double(N)) : 0.0;
}

// Per-axis sigma, robust: 1.4826 x the median absolute residual component
// (the normal distribution's MAD), so a few outliers do not inflate it.
void residual_spread(ReportData& d)
{
    std::vector<double> comps;
    for (const CornerResidual& r : d.residuals) {
        comps.push_back(std::fabs(r.du));
        comps.push_back(std::fabs(r.dv));
    }
    const ReportThresholds& th = d.thresholds;
    d.sigma = comps.empty() ? 0.0 : 1.4826 * quantile(comps, 0.5);
    for (double e : d.errors) d.beyond_sigma += d.sigma > 0 && e > th.corner_outlier_sigma * d.sigma;

    ResidualHistogram& h = d.histogram;
    const double top = std::max(quantile(d.errors, 0.995) * 1.15, (th.corner_outlier_sigma + 0.5) * d.sigma);
    h.xmax = top > 0 ? top : 1.0;
    const int bins = 40;
    h.bin = h.xmax / bins;
    h.centres.assign(bins, 0.0);
    h.counts.assign(bins, 0.0);
    for (int b = 0; b < bins; ++b) h.centres[b] = (b + 0.5) * h.bin;
    for (double e : d.errors) {
        if (e >= h.xmax) ++h.beyond;
        else h.counts[std::min(bins - 1, int(e / h.bin))] += 1;
    }
}

void view_outliers(ReportData& d)
{
    const ReportThresholds& th = d.thresholds;
    std::vector<double> used_rms;
    for (const ViewResiduals& v : d.views)
        if (v.count) used_rms.push_back(v.rms);
    d.median_view_rms = quantile(used_rms, 0.5);
    d.max_view_rms = used_rms.empty() ? 0.0 : *std::max_element(used_rms.begin(), used_rms.end());
    d.view_limit = std::max(th.view_outlier_ratio * d.median_view_rms, th.view_outlier_px);
    for (size_t j = 0; j < d.views.size(); ++j) {
        ViewResiduals& v = d.views[j];
        v.outlier = v.count && v.rms > th.view_outlier_ratio * d.median_view_rms && v.rms > th.view_outlier_px;
        const std::string& name = d.observations->views[j].name;
        if (v.outlier) d.outlier_names.push_back(name.empty() ? std::to_string(j) : name);
    }
}

// The periphery's share of the corners and the outer ring's sectors.
void periphery(ReportData& d)
{
    const ReportThresholds& th = d.thresholds;
    Coverage& c = d.coverage;
    c.rho_inscribed = inscribed_radius(d.model, d.width, d.height);
    c.rho_reference = std::max(d.rho_valid, c.rho_inscribed);
    c.rho_periphery = th.periphery_radius * c.rho_reference;
    int outer = 0, placed = 0;
    for (const CornerPlace& pl : d.places) {
        if (!std::isfinite(pl.rho)) continue;
        ++placed;
        outer += pl.rho > c.rho_periphery;
    }
    c.periphery_fraction = placed ? double(outer) / placed : 0.0;
    // Outer ring sectors: [rho_periphery, rho_reference], azimuth from +u towards +v.
    const int S = std::max(1, th.sectors);
    c.sector_corners.assign(S, 0);
    c.sector_inside.assign(S, 0.0);
    for (const CornerPlace& pl : d.places) {
        if (!(pl.rho > c.rho_periphery)) continue;
        double a = pl.azimuth < 0 ? pl.azimuth + 2 * M_PI : pl.azimuth;
        c.sector_corners[std::min(S - 1, int(a / (2 * M_PI) * S))]++;
    }
    for (int s = 0; s < S; ++s) {
        int inside = 0, count = 0;
        for (int i = 0; i < 12; ++i)
            for (int k = 0; k < 12; ++k, ++count) {
                const double rho = c.rho_periphery + (c.rho_reference - c.rho_periphery) * (i + 0.5) / 12;
                const double a = 2 * M_PI * (s + (k + 0.5) / 12) / S;
                inside += ideal_in_image(d.model, d.width, d.height, rho, a);
            }
        c.sector_inside[s] = double(inside) / count;
    }
    for (int s = 0; s < S; ++s) {
        if (c.sector_inside[s] < th.sector_min_inside) continue;
        ++c.sectors_counted;
        c.sectors_empty += c.sector_corners[s] < th.sector_min_corners;
    }
}

// Rings of incidence angle, 15 degrees wide, and the area the charts cover:
// the union of every view's convex hull of corners, on a coarse grid.
void rings(ReportData& d)
{
    const Intrinsics<double>& m = d.model;
    Coverage& c = d.coverage;
    const int step = std::max(1, d.width / 400);
    const int gw = (d.width + step - 1) / step, gh = (d.height + step - 1) / step;
    c.covered = cv::Mat(gh, gw, CV_8U, cv::Scalar(0));
    c.outside = cv::Mat(gh, gw, CV_8U, cv::Scalar(0));
    for (const View& v : d.observations->views) {
        std::vector<cv::Point> pts, hull;
        for (const Corner& k : v.corners)
            pts.emplace_back(int(std::lround((k.u + 0.5) / step - 0.5)), int(std::lround((k.v + 0.5) / step - 0.5)));
        if (pts.size() < 3) continue;
        cv::convexHull(pts, hull);
        cv::fillConvexPoly(c.covered, hull, cv::Scalar(255));
    }
    const double theta_valid_deg = d.theta_valid * kDegPerRad;
    const int n = std::max(1, int(std::ceil(theta_valid_deg / 15.0 - 1e-9)));
    c.rings.assign(n, CoverageRing());
    for (int r = 0; r < n; ++r) {
        c.rings[r].from_deg = 15.0 * r;
        c.rings[r].to_deg = std::min(15.0 * (r + 1), theta_valid_deg);
    }
    for (int y = 0; y < gh; ++y)
        for (int x = 0; x < gw; ++x) {
            const double uv[2] = {(x + 0.5) * step - 0.5, (y + 0.5) * step - 0.5};
            double xy[2];
            if (!pixel_to_ideal(m, uv, xy) || std::hypot(xy[0], xy[1]) > d.rho_valid) {
                c.outside.at<uint8_t>(y, x) = 255;
                continue;
            }
            CoverageRing& ring = c.rings[std::min(n - 1, int(incidence(m, std::hypot(xy[0], xy[1])) * kDegPerRad / 15.0))];
            ++ring.cells;
            ring.covered += c.covered.at<uint8_t>(y, x) != 0;
        }
    for (const CornerPlace& pl : d.places)
        if (std::isfinite(pl.theta_deg)) c.rings[std::clamp(int(pl.theta_deg / 15.0), 0, n - 1)].corners++;
}

// Each free intrinsic with its standard deviation, and whether it is
// meaningful (the stretch a1, a ratio near 1, and radial coefficients with a
// share of at least parameter_min_share; the centre is a position and a2, p1,
// p2 are near zero by design) and uncertain.
void parameter_rows(ReportData& d)
{
    if (!d.result) return;
    const CalibrationResult& r = *d.result;
    const IntrinsicLayout& layout = r.layout;
    const size_t first = size_t(layout.sensor_size()), shift_first = first + layout.distortion_powers.size();
    const double t_data = d.rho_data / d.model.rho_ref;
    // A radial coefficient's share: |c_k| t^k at the outermost corner against
    // the largest such term of the same function (f or g).
    auto is_shift = [&](size_t i) { return i >= shift_first; };
    auto term = [&](size_t i) {
        if (i < first || i >= size_t(layout.size()) || i >= r.parameter_values.size()) return 0.0;
        const int power = is_shift(i) ? layout.shift_powers[i - shift_first] : layout.distortion_powers[i - first];
        return std::fabs(r.parameter_values[i]) * std::pow(t_data, power);
    };
    double largest[2] = {0, 0};
    for (size_t i = 0; i < r.parameter_names.size(); ++i) largest[is_shift(i)] = std::max(largest[is_shift(i)], term(i));
    for (size_t i = 0; i < r.parameter_names.size(); ++i) {
        ParameterRow p;
        p.name = r.parameter_names[i];
        p.value = i < r.parameter_values.size() ? r.parameter_values[i] : NAN;
        p.stddev = i < r.parameter_stddev.size() ? r.parameter_stddev[i] : NAN;
        p.share = largest[is_shift(i)] > 0 ? term(i) / largest[is_shift(i)] : 0.0;
        p.meaningful = p.name == "a1" || p.share >= d.thresholds.parameter_min_share;
        p.relative_stddev = std::isfinite(p.stddev) && p.value != 0 ? p.stddev / std::fabs(p.value) : NAN;
        p.uncertain = p.meaningful && std::isfinite(p.relative_stddev) &&
                      p.relative_stddev > d.thresholds.parameter_relative_stddev;
        d.parameters.push_back(p);
    }
}

std::string joined(const std::vector<std::string>& names)
{
    std::string s;
    for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
    return s;
}

void coverage_flags(ReportData& d)
{
    const ReportThresholds& th = d.thresholds;
    const Coverage& c = d.coverage;
    if (c.periphery_fraction < th.periphery_min_fraction)
        d.flags.push_back({"coverage_periphery",
                           fmt("%.1f", 100 * c.periphery_fraction) + " % of the corners lie beyond " +
                               fmt("%.0f", 100 * th.periphery_radius) + " % of the reference radius (" +
                               fmt("%.0f", c.rho_periphery) + " px); at least " +
                               fmt("%.0f", 100 * th.periphery_min_fraction) + " % expected",
                           c.periphery_fraction, th.periphery_min_fraction});
    if (c.sectors_empty > 0)
        d.flags.push_back({"coverage_sectors",
                           std::to_string(c.sectors_empty) + " of " + std::to_string(c.sectors_counted) +
                               " azimuth sectors of the outer ring have fewer than " +
                               std::to_string(th.sector_min_corners) + " corner(s)",
                           double(c.sectors_empty), 0});
}

void residual_flags(ReportData& d)
{
    const ReportThresholds& th = d.thresholds;
    if (!d.outlier_names.empty())
        d.flags.push_back({"outlier_views",
                           std::to_string(d.outlier_names.size()) + " view(s) with RMS above " +
                               fmt("%.3f", d.view_limit) + " px (" + fmt("%g", th.view_outlier_ratio) +
                               " x the median " + fmt("%.3f", d.median_view_rms) + " px, and above " +
                               fmt("%g", th.view_outlier_px) + " px): " + joined(d.outlier_names),
                           double(d.outlier_names.size()), d.view_limit});
    if (d.beyond_sigma > 0)
        d.flags.push_back({"outlier_corners",
                           std::to_string(d.beyond_sigma) + " corner(s) with a residual above " +
                               fmt("%g", th.corner_outlier_sigma) + " sigma (" +
                               fmt("%.3f", th.corner_outlier_sigma * d.sigma) + " px; sigma " +
                               fmt("%.3f", d.sigma) + " px per axis)",
                           double(d.beyond_sigma), th.corner_outlier_sigma * d.sigma});
    if (d.total_corners && double(d.unprojected) / d.total_corners > th.unprojected_max_fraction)
        d.flags.push_back({"unprojected_corners",
                           std::to_string(d.unprojected) +
                               " corner(s) of posed views cannot be projected (beyond the valid radius)",
                           double(d.unprojected) / d.total_corners, th.unprojected_max_fraction});
}

// Re-fitted poses: the views no pose could be fitted to, for the camera.
void pose_flags(ReportData& d)
{
    if (!d.refit) return;  // given poses: the calibration chose its views (its warnings say why)
    std::vector<std::string> unposed;
    for (size_t j = 0; j < d.views.size(); ++j) {
        const std::string& name = d.observations->views[j].name;
        if (!d.views[j].posed) unposed.push_back(name.empty() ? std::to_string(j) : name);
    }
    if (!unposed.empty())
        d.flags.push_back({"unposed_views",
                           std::to_string(unposed.size()) + " of " + std::to_string(d.views.size()) +
                               " view(s) could not be posed for the camera, left out of the residuals: " +
                               joined(unposed),
                           double(unposed.size()), 0});
}

void model_flags(ReportData& d)
{
    const ReportThresholds& th = d.thresholds;
    std::vector<std::string> uncertain;
    for (const ParameterRow& p : d.parameters)
        if (p.uncertain) uncertain.push_back(p.name + " (" + fmt("%.0f", 100 * p.relative_stddev) + " %)");
    if (!uncertain.empty())
        d.flags.push_back({"uncertain_parameters",
                           std::to_string(uncertain.size()) + " parameter(s) with a standard deviation above " +
                               fmt("%.0f", 100 * th.parameter_relative_stddev) + " % of the value: " + joined(uncertain),
                           double(uncertain.size()), th.parameter_relative_stddev});
    const double rho_turn = valid_radius(d.model, std::max({d.rho_data, d.camera->rho_max, 1.0}));
    if (rho_turn < d.rho_data)
        d.flags.push_back({"turning_point_inside_data",
                           "the incidence angle stops growing at rho = " + fmt("%.1f", rho_turn) +
                               " px, inside the data (corners out to " + fmt("%.1f", d.rho_data) + " px)",
                           rho_turn, d.rho_data});
}

}  // namespace

ReportData report_data(const ReportInput& in)
{
    ReportData d;
    describe_model(in, d);
    pose_views(in, d);
    residuals(d);
    residual_spread(d);
    view_outliers(d);
    periphery(d);
    rings(d);
    parameter_rows(d);
    coverage_flags(d);
    residual_flags(d);
    pose_flags(d);
    model_flags(d);
    return d;
}

std::string nothing_measured(const ReportData& d)
{
    if (!d.residuals.empty()) return "";
    const std::string valid = "valid radius (" + fmt("%.1f", d.rho_valid) + " px, " +
                              fmt("%.1f", d.theta_valid * kDegPerRad) + " deg off the axis)";
    if (!d.total_corners) return "the observations hold no corner";
    int posed = 0, corners = 0, inside = 0;
    for (size_t j = 0; j < d.views.size(); ++j)
        if (d.views[j].posed) {
            ++posed;
            corners += int(d.observations->views[j].corners.size());
        }
    for (const CornerPlace& pl : d.places) inside += pl.rho <= d.rho_valid;  // NaN: not inside
    if (!posed && d.refit)
        return "no view could be posed for the camera: " + std::to_string(inside) + " of " +
               std::to_string(d.total_corners) + " corners lie inside its " + valid;
    if (!posed) return "none of the " + std::to_string(d.views.size()) + " views has a pose";
    return "the camera projects none of the " + std::to_string(corners) + " corners of the " + std::to_string(posed) +
           " posed view(s) (its " + valid + ")";
}

}  // namespace axcam
