// report.cpp — see report.hpp and docs/report.md. All numbers come from the
// double-precision mirror of the runtime's model (model_math.hpp), the same
// one the calibration minimises, so the RMS here is the calibration's RMS.
#include "core/errors.hpp"
#include "report/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <numeric>
#include <stdexcept>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "core/format.hpp"
#include "core/model_math.hpp"
#include "core/pose_fit.hpp"
#include "core/pose_start.hpp"
#include "core/stats.hpp"
#include "io/json_io.hpp"
#include "report/plot.hpp"

namespace axcam {

using nlohmann::json;

namespace {

constexpr double kDeg = 180.0 / M_PI;


double incidence(const Intrinsics<double>& m, double rho)
{
    return std::atan2(rho, distortion(m, rho));
}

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

bool in_image(const Observations& obs, const double uv[2])
{
    return uv[0] >= -0.5 && uv[0] <= obs.image_width - 0.5 && uv[1] >= -0.5 && uv[1] <= obs.image_height - 0.5;
}

bool ideal_in_image(const Intrinsics<double>& m, const Observations& obs, double rho, double azimuth)
{
    const double xy[2] = {rho * std::cos(azimuth), rho * std::sin(azimuth)};
    const double w = 1.0 + m.projective[0] * xy[0] + m.projective[1] * xy[1];
    if (!(w > 0)) return false;
    double uv[2];
    ideal_to_pixel(m, xy, uv);
    return in_image(obs, uv);
}

// Radius of the largest ideal-plane circle about the axis that the image holds.
double inscribed_radius(const Intrinsics<double>& m, const Observations& obs)
{
    double best = std::numeric_limits<double>::infinity();
    const double hi0 = 4.0 * std::max(obs.image_width, obs.image_height) / std::max(1e-6, std::fabs(m.stretch[3]));
    for (int i = 0; i < 720; ++i) {
        const double a = 2 * M_PI * i / 720;
        if (!ideal_in_image(m, obs, 0, a)) return 0;  // the axis is outside the image
        double lo = 0, hi = hi0;
        for (int k = 0; k < 50; ++k) {
            const double mid = 0.5 * (lo + hi);
            (ideal_in_image(m, obs, mid, a) ? lo : hi) = mid;
        }
        best = std::min(best, lo);
    }
    return best;
}

struct CornerResidual {
    int view = 0, index = 0;
    double u = 0, v = 0, du = 0, dv = 0, err = 0;
};

struct CornerPlace {
    double rho = NAN, azimuth = NAN, theta_deg = NAN;  // of the observed pixel
};

}  // namespace

json projection_uncertainty_json(const std::vector<DepthUncertainty>& u)
{
    json j = json::object();
    for (const DepthUncertainty& d : u) j[d.depth] = {{"rms_px", d.rms_px}, {"max_px", d.max_px}, {"points", d.points}};
    return j;
}

ReportResult write_report(const ReportInput& in, const std::string& dir)
{
    if (!in.camera || !in.observations) throw std::invalid_argument("write_report: camera and observations are required");
    const axc_params& P = *in.camera;
    const Observations& obs = *in.observations;
    const ReportThresholds& th = in.thresholds;
    const size_t J = obs.views.size();
    if (!in.poses.empty() && in.poses.size() != J)
        throw std::invalid_argument("write_report: " + std::to_string(in.poses.size()) + " poses for " +
                                    std::to_string(J) + " views");
    if (in.result && in.result->view_used.size() != J)
        throw std::invalid_argument("write_report: the calibration result is not of these observations");
    axc_model am;
    check_axc(axc_model_init(&am, &P), "write_report: camera");
    const Intrinsics<double> m = intrinsics_from_params(P);
    const bool central = m.viewpoint_shift.count == 0 ||
                         std::all_of(m.viewpoint_shift.c, m.viewpoint_shift.c + m.viewpoint_shift.count,
                                     [](double c) { return c == 0.0; });
    const double rho_valid = m.rho_valid, theta_valid = incidence(m, rho_valid);
    const int W = obs.image_width > 0 ? obs.image_width : int(P.image_width);
    const int H = obs.image_height > 0 ? obs.image_height : int(P.image_height);
    Observations geom = obs;  // image size for the in-image tests
    geom.image_width = W;
    geom.image_height = H;
    geom.views.clear();

    std::filesystem::create_directories(dir);
    ReportResult out;
    auto path = [&](const std::string& name) {
        const std::string p = (std::filesystem::path(dir) / name).string();
        out.files.push_back(p);
        return p;
    };

    // ---- poses ---------------------------------------------------------------
    std::vector<Pose> poses(J);
    std::vector<bool> have(J, false);
    const bool refit = in.poses.empty();
    const Projector project = [&m](const double Pc[3], double uv[2]) { return project_point(m, Pc, uv, true); };
    for (size_t j = 0; j < J; ++j) {
        const bool used = !in.result || in.result->view_used[j];
        if (!refit) {
            poses[j] = in.poses[j];
            have[j] = used;
            continue;
        }
        Pose start;
        have[j] = initial_pose(P, obs.views[j].corners, start) && fit_pose(obs.views[j].corners, project, start, poses[j]);
    }

    // ---- residuals -------------------------------------------------------------
    std::vector<CornerResidual> res;
    std::vector<CornerPlace> place;  // every corner of every view, in order
    std::vector<double> view_rms(J, 0.0), view_max(J, 0.0);
    std::vector<int> view_count(J, 0);
    int unprojected = 0, total_corners = 0;
    double sum2 = 0, rho_data = 0;
    for (size_t j = 0; j < J; ++j) {
        double vs = 0;
        for (size_t i = 0; i < obs.views[j].corners.size(); ++i) {
            const Corner& c = obs.views[j].corners[i];
            ++total_corners;
            CornerPlace pl;
            const double uvo[2] = {c.u, c.v};
            double xy[2];
            if (pixel_to_ideal(m, uvo, xy)) {
                pl.rho = std::hypot(xy[0], xy[1]);
                pl.azimuth = std::atan2(xy[1], xy[0]);
                rho_data = std::max(rho_data, pl.rho);
                if (pl.rho <= rho_valid) pl.theta_deg = incidence(m, pl.rho) * kDeg;
            }
            place.push_back(pl);
            if (!have[j]) continue;
            const Pose& p = poses[j];
            double Pc[3], uv[2];
            for (int k = 0; k < 3; ++k) Pc[k] = p.R[3 * k] * c.X + p.R[3 * k + 1] * c.Y + p.t[k];
            if (!project_point(m, Pc, uv, true) || !std::isfinite(uv[0]) || !std::isfinite(uv[1])) {
                ++unprojected;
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
            if (!std::isfinite(pl.theta_deg)) {
                // beyond the valid radius: the angle of the chart point instead
                pl.theta_deg = std::atan2(std::hypot(Pc[0], Pc[1]), Pc[2]) * kDeg;
                place.back().theta_deg = pl.theta_deg;
            }
            vs += r.err * r.err;
            view_max[j] = std::max(view_max[j], r.err);
            ++view_count[j];
            res.push_back(r);
        }
        sum2 += vs;
        if (view_count[j]) view_rms[j] = std::sqrt(vs / view_count[j]);
    }
    const size_t N = res.size();
    const double rms = N ? std::sqrt(sum2 / double(N)) : 0.0;
    std::vector<double> errs(N), comps;
    for (size_t k = 0; k < N; ++k) {
        errs[k] = res[k].err;
        comps.push_back(std::fabs(res[k].du));
        comps.push_back(std::fabs(res[k].dv));
    }
    // Per-axis sigma, robust: 1.4826 x the median absolute residual component
    // (the normal distribution's MAD), so a few outliers do not inflate it.
    const double sigma = comps.empty() ? 0.0 : 1.4826 * quantile(comps, 0.5);
    int beyond_sigma = 0;
    for (double e : errs) beyond_sigma += sigma > 0 && e > th.corner_outlier_sigma * sigma;

    // ---- per-view outliers ---------------------------------------------------
    std::vector<double> used_rms;
    for (size_t j = 0; j < J; ++j)
        if (view_count[j]) used_rms.push_back(view_rms[j]);
    const double median_view = quantile(used_rms, 0.5);
    const double view_limit = std::max(th.view_outlier_ratio * median_view, th.view_outlier_px);
    std::vector<bool> outlier_view(J, false);
    std::vector<std::string> outlier_names;
    for (size_t j = 0; j < J; ++j) {
        outlier_view[j] = view_count[j] && view_rms[j] > th.view_outlier_ratio * median_view &&
                          view_rms[j] > th.view_outlier_px;
        if (outlier_view[j]) outlier_names.push_back(obs.views[j].name.empty() ? std::to_string(j) : obs.views[j].name);
    }

    // ---- coverage ------------------------------------------------------------
    const double rho_inscribed = inscribed_radius(m, geom);
    const double rho_reference = std::max(rho_valid, rho_inscribed);
    const double rho_periphery = th.periphery_radius * rho_reference;
    int periphery = 0, placed = 0;
    for (const CornerPlace& pl : place) {
        if (!std::isfinite(pl.rho)) continue;
        ++placed;
        periphery += pl.rho > rho_periphery;
    }
    const double periphery_fraction = placed ? double(periphery) / placed : 0.0;
    // Outer ring sectors: [rho_periphery, rho_reference], azimuth from +u towards +v.
    const int S = std::max(1, th.sectors);
    std::vector<int> sector_corners(S, 0);
    std::vector<double> sector_inside(S, 0.0);
    for (const CornerPlace& pl : place) {
        if (!(pl.rho > rho_periphery)) continue;
        double a = pl.azimuth < 0 ? pl.azimuth + 2 * M_PI : pl.azimuth;
        sector_corners[std::min(S - 1, int(a / (2 * M_PI) * S))]++;
    }
    for (int s = 0; s < S; ++s) {
        int inside = 0, count = 0;
        for (int i = 0; i < 12; ++i)
            for (int k = 0; k < 12; ++k, ++count) {
                const double rho = rho_periphery + (rho_reference - rho_periphery) * (i + 0.5) / 12;
                const double a = 2 * M_PI * (s + (k + 0.5) / 12) / S;
                inside += ideal_in_image(m, geom, rho, a);
            }
        sector_inside[s] = double(inside) / count;
    }
    int sectors_counted = 0, sectors_empty = 0;
    for (int s = 0; s < S; ++s) {
        if (sector_inside[s] < th.sector_min_inside) continue;
        ++sectors_counted;
        sectors_empty += sector_corners[s] < th.sector_min_corners;
    }

    // Rings of incidence angle, 15 degrees wide, and the area the charts cover:
    // the union of every view's convex hull of corners, on a coarse grid.
    const int step = std::max(1, W / 400);
    const int gw = (W + step - 1) / step, gh = (H + step - 1) / step;
    cv::Mat covered(gh, gw, CV_8U, cv::Scalar(0)), outside(gh, gw, CV_8U, cv::Scalar(0));
    for (const View& v : obs.views) {
        std::vector<cv::Point> pts, hull;
        for (const Corner& c : v.corners)
            pts.emplace_back(int(std::lround((c.u + 0.5) / step - 0.5)), int(std::lround((c.v + 0.5) / step - 0.5)));
        if (pts.size() < 3) continue;
        cv::convexHull(pts, hull);
        cv::fillConvexPoly(covered, hull, cv::Scalar(255));
    }
    const int rings = std::max(1, int(std::ceil(theta_valid * kDeg / 15.0 - 1e-9)));
    std::vector<long> ring_cells(rings, 0), ring_covered(rings, 0);
    std::vector<int> ring_corners(rings, 0);
    for (int y = 0; y < gh; ++y)
        for (int x = 0; x < gw; ++x) {
            const double uv[2] = {(x + 0.5) * step - 0.5, (y + 0.5) * step - 0.5};
            double xy[2];
            if (!pixel_to_ideal(m, uv, xy) || std::hypot(xy[0], xy[1]) > rho_valid) {
                outside.at<uint8_t>(y, x) = 255;
                continue;
            }
            const int r = std::min(rings - 1, int(incidence(m, std::hypot(xy[0], xy[1])) * kDeg / 15.0));
            ++ring_cells[r];
            ring_covered[r] += covered.at<uint8_t>(y, x) != 0;
        }
    for (const CornerPlace& pl : place)
        if (std::isfinite(pl.theta_deg)) ring_corners[std::clamp(int(pl.theta_deg / 15.0), 0, rings - 1)]++;

    // ---- flags ---------------------------------------------------------------
    json flags = json::array();
    auto flag = [&](const std::string& id, const std::string& message, double value, double threshold) {
        out.flags.push_back(id);
        flags.push_back({{"id", id}, {"message", message}, {"value", value}, {"threshold", threshold}});
    };
    if (periphery_fraction < th.periphery_min_fraction)
        flag("coverage_periphery",
             fmt("%.1f", 100 * periphery_fraction) + " % of the corners lie beyond " +
                 fmt("%.0f", 100 * th.periphery_radius) + " % of the reference radius (" + fmt("%.0f", rho_periphery) +
                 " px); at least " + fmt("%.0f", 100 * th.periphery_min_fraction) + " % expected",
             periphery_fraction, th.periphery_min_fraction);
    if (sectors_empty > 0)
        flag("coverage_sectors",
             std::to_string(sectors_empty) + " of " + std::to_string(sectors_counted) +
                 " azimuth sectors of the outer ring have fewer than " + std::to_string(th.sector_min_corners) +
                 " corner(s)",
             sectors_empty, 0);
    if (!outlier_names.empty()) {
        std::string names;
        for (const auto& n : outlier_names) names += (names.empty() ? "" : ", ") + n;
        flag("outlier_views",
             std::to_string(outlier_names.size()) + " view(s) with RMS above " + fmt("%.3f", view_limit) +
                 " px (" + fmt("%g", th.view_outlier_ratio) + " x the median " + fmt("%.3f", median_view) +
                 " px, and above " + fmt("%g", th.view_outlier_px) + " px): " + names,
             double(outlier_names.size()), view_limit);
    }
    if (beyond_sigma > 0)
        flag("outlier_corners",
             std::to_string(beyond_sigma) + " corner(s) with a residual above " + fmt("%g", th.corner_outlier_sigma) +
                 " sigma (" + fmt("%.3f", th.corner_outlier_sigma * sigma) + " px; sigma " + fmt("%.3f", sigma) +
                 " px per axis)",
             beyond_sigma, th.corner_outlier_sigma * sigma);
    if (total_corners && double(unprojected) / total_corners > th.unprojected_max_fraction)
        flag("unprojected_corners",
             std::to_string(unprojected) + " corner(s) of posed views cannot be projected (beyond the valid radius)",
             double(unprojected) / total_corners, th.unprojected_max_fraction);
    json params = json::array();
    std::vector<std::string> uncertain;
    if (in.result) {
        const CalibrationResult& r = *in.result;
        const double t_data = rho_data / m.rho_ref;
        // A radial coefficient's share: |c_k| t^k at the outermost corner
        // against the largest such term of the same function (f or g).
        auto term = [&](size_t i) {
            const std::string& n = r.parameter_names[i];
            if (n.size() < 2 || (n[0] != 'f' && n[0] != 'g') || i >= r.parameter_values.size()) return 0.0;
            return std::fabs(r.parameter_values[i]) * std::pow(t_data, std::atoi(n.c_str() + 1));
        };
        double largest[2] = {0, 0};
        for (size_t i = 0; i < r.parameter_names.size(); ++i)
            largest[r.parameter_names[i][0] == 'g'] = std::max(largest[r.parameter_names[i][0] == 'g'], term(i));
        for (size_t i = 0; i < r.parameter_names.size(); ++i) {
            const std::string& name = r.parameter_names[i];
            const double value = i < r.parameter_values.size() ? r.parameter_values[i] : NAN;
            const double sd = i < r.parameter_stddev.size() ? r.parameter_stddev[i] : NAN;
            // Meaningful: the stretch a1 (a ratio near 1) and radial
            // coefficients with a share of at least parameter_min_share; the
            // centre is a position and a2, p1, p2 are near zero by design.
            const double share = largest[name[0] == 'g'] > 0 ? term(i) / largest[name[0] == 'g'] : 0.0;
            const bool meaningful = name == "a1" || share >= th.parameter_min_share;
            const double rel = std::isfinite(sd) && value != 0 ? sd / std::fabs(value) : NAN;
            const bool bad = meaningful && std::isfinite(rel) && rel > th.parameter_relative_stddev;
            if (bad) uncertain.push_back(name + " (" + fmt("%.0f", 100 * rel) + " %)");
            params.push_back({{"name", name},
                              {"value", value},
                              {"stddev", sd},
                              {"relative_stddev", rel},
                              {"share", share},
                              {"meaningful", meaningful},
                              {"uncertain", bad}});
        }
    }
    if (!uncertain.empty()) {
        std::string names;
        for (const auto& n : uncertain) names += (names.empty() ? "" : ", ") + n;
        flag("uncertain_parameters",
             std::to_string(uncertain.size()) + " parameter(s) with a standard deviation above " +
                 fmt("%.0f", 100 * th.parameter_relative_stddev) + " % of the value: " + names,
             double(uncertain.size()), th.parameter_relative_stddev);
    }
    Intrinsics<double> wide = m;
    const double rho_turn = valid_radius(wide, std::max({rho_data, P.rho_max, 1.0}));
    if (rho_turn < rho_data)
        flag("turning_point_inside_data",
             "the incidence angle stops growing at rho = " + fmt("%.1f", rho_turn) +
                 " px, inside the data (corners out to " + fmt("%.1f", rho_data) + " px)",
             rho_turn, rho_data);

    // ---- pictures ---------------------------------------------------------------
    const std::vector<cv::Point2d> circle = ideal_circle(m, rho_valid);
    // residuals.png
    {
        plot::ImagePlot fig(W, H, "Residuals (projected - detected), magnified");
        const double p95 = std::max(1e-6, quantile(errs, 0.95));
        const double mag = plot::nice_floor(0.02 * W / p95);
        const double cmax = sigma > 0 ? 4 * sigma : std::max(1e-3, quantile(errs, 0.99));
        fig.polyline(circle, plot::kBlack, 2);
        std::vector<size_t> order(N);
        std::iota(order.begin(), order.end(), 0);
        std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return errs[a] < errs[b]; });
        for (size_t k : order) {
            const CornerResidual& r = res[k];
            fig.arrow(r.u, r.v, mag * r.du, mag * r.dv, plot::ramp(r.err / cmax), r.err > cmax ? 2 : 1);
        }
        fig.legend("valid radius (image circle)", plot::kBlack);
        fig.note("arrow = residual x " + fmt("%g", mag));
        fig.note(std::to_string(N) + " corners, RMS " + fmt("%.3f", rms) + " px");
        fig.note("sigma per axis " + fmt("%.3f", sigma) + " px");
        fig.note("largest " + fmt("%.3f", N ? *std::max_element(errs.begin(), errs.end()) : 0.0) + " px");
        fig.colorbar(0, cmax, "|residual| (px), red >= 4 sigma");
        fig.save(path("residuals.png"));
    }
    // residual_histogram.png
    json histogram;
    {
        const double top = std::max(quantile(errs, 0.995) * 1.15, (th.corner_outlier_sigma + 0.5) * sigma);
        const double xmax = top > 0 ? top : 1.0;
        const int bins = 40;
        const double bw = xmax / bins;
        std::vector<double> centres(bins), counts(bins, 0.0);
        int over = 0;
        for (int b = 0; b < bins; ++b) centres[b] = (b + 0.5) * bw;
        for (double e : errs) {
            if (e >= xmax) ++over;
            else counts[std::min(bins - 1, int(e / bw))] += 1;
        }
        plot::Figure fig(1000, 600, "Residual magnitudes");
        fig.x_axis("|residual| (px)", 0, xmax);
        fig.y_axis("corners per bin");
        fig.bars(centres, counts, bw, plot::kBlue, "corners (bin " + fmt("%.3g", bw) + " px)");
        if (sigma > 0) {
            std::vector<double> rx, ry;
            for (int i = 0; i <= 200; ++i) {
                const double r = xmax * i / 200;
                rx.push_back(r);
                ry.push_back(double(N) * bw * r / (sigma * sigma) * std::exp(-r * r / (2 * sigma * sigma)));
            }
            fig.line(rx, ry, plot::kOrange, "Rayleigh, sigma " + fmt("%.3f", sigma) + " px per axis");
        }
        fig.vline(rms, plot::kGreen, "RMS " + fmt("%.3f", rms) + " px", false);
        if (th.corner_outlier_sigma * sigma < xmax)
            fig.vline(th.corner_outlier_sigma * sigma, plot::kRed, fmt("%g", th.corner_outlier_sigma) + " sigma");
        if (over) fig.note(std::to_string(over) + " corner(s) beyond " + fmt("%.3g", xmax) + " px");
        fig.save(path("residual_histogram.png"));
        histogram = {{"bin_px", bw}, {"counts", counts}, {"beyond", over}};
    }
    // coverage.png
    {
        plot::ImagePlot fig(W, H, "Coverage: corners, chart area, rings of incidence angle");
        fig.fill(outside, cv::Scalar(200, 200, 200));
        cv::Mat cov_in = covered.clone();
        cov_in.setTo(0, outside);
        fig.fill(cov_in, cv::Scalar(250, 225, 200));
        for (int r = 1; r < rings; ++r) {
            const double rho = radius_of_angle(m, r * 15.0 / kDeg, rho_valid);
            const auto ring = ideal_circle(m, rho);
            fig.polyline(ring, plot::kGrey, 1, true, true);
            fig.label(ring[315].x, ring[315].y, std::to_string(15 * r) + " deg", plot::kBlack, 0.5);
        }
        for (size_t j = 0; j < J; ++j) {
            const cv::Scalar c = plot::ramp(J > 1 ? double(j) / (J - 1) : 0.0);
            for (const Corner& k : obs.views[j].corners) fig.dot(k.u, k.v, c, 2);
        }
        fig.polyline(circle, plot::kBlack, 2);
        fig.polyline(ideal_circle(m, rho_periphery), plot::kRed, 2, true, true);
        if (rho_reference > rho_valid * 1.001) fig.polyline(ideal_circle(m, rho_reference), plot::kPurple, 1, true, true);
        fig.legend("valid radius (" + fmt("%.1f", theta_valid * kDeg) + " deg)", plot::kBlack);
        fig.legend("periphery: " + fmt("%.0f", 100 * th.periphery_radius) + " % of reference", plot::kRed, true);
        if (rho_reference > rho_valid * 1.001) fig.legend("reference radius", plot::kPurple, true);
        fig.legend("15 deg rings", plot::kGrey, true);
        fig.note("shaded: inside some chart's hull");
        fig.note("dots: corners, coloured by view");
        fig.note(fmt("%.1f", 100 * periphery_fraction) + " % of corners in the periphery");
        fig.note("ring      corners   area covered");
        for (int r = 0; r < rings; ++r) {
            const double hi = std::min(15.0 * (r + 1), theta_valid * kDeg);
            char buf[96];
            std::snprintf(buf, sizeof buf, "%3d-%3.0f deg %6d   %5.1f %%", 15 * r, hi, ring_corners[r],
                          ring_cells[r] ? 100.0 * ring_covered[r] / ring_cells[r] : 0.0);
            fig.note(buf);
        }
        fig.save(path("coverage.png"));
    }
    // distortion.png
    {
        const double rho_hi = std::max(rho_valid, rho_data);
        std::vector<double> r, f, th_deg;
        for (int i = 0; i <= 300; ++i) {
            const double rho = 1.05 * rho_hi * i / 300;
            r.push_back(rho);
            f.push_back(distortion(m, rho));
            th_deg.push_back(incidence(m, rho) * kDeg);
        }
        plot::Figure fig(1000, 600, "Distortion f(rho) and incidence angle");
        fig.x_axis("ideal-plane radius rho (px)", 0, 1.05 * rho_hi);
        fig.y_axis("f(rho) (px)");
        fig.y2_axis("incidence angle (deg)");
        fig.line(r, f, plot::kBlue, "f(rho), left axis");
        fig.line(r, th_deg, plot::kOrange, "incidence angle, right axis", true);
        fig.hline(90, plot::kGrey, "90 deg", true, true);
        fig.vline(rho_valid, plot::kRed, "valid radius " + fmt("%.0f", rho_valid) + " px");
        fig.vline(rho_data, plot::kGreen, "outermost corner " + fmt("%.0f", rho_data) + " px");
        fig.save(path("distortion.png"));
    }
    // viewpoint_shift.png
    {
        std::vector<double> a, g;
        for (int i = 0; i <= 300; ++i) {
            const double rho = rho_valid * i / 300;
            a.push_back(incidence(m, rho) * kDeg);
            g.push_back(1000.0 * viewpoint_shift(m, rho));
        }
        plot::Figure fig(1000, 600, "Viewpoint shift g against incidence angle");
        fig.x_axis("incidence angle (deg)", 0, theta_valid * kDeg);
        const double gmax = *std::max_element(g.begin(), g.end()), gmin = *std::min_element(g.begin(), g.end());
        if (central || gmax - gmin < 1e-6) fig.y_axis("g (mm)", std::min(-1.0, gmin), std::max(1.0, gmax));
        else fig.y_axis("g (mm)");
        fig.line(a, g, plot::kBlue, central ? "g = 0 (central model)" : "g: ray origin on the axis");
        fig.note("g > 0: the ray starts in front of the axis origin");
        fig.save(path("viewpoint_shift.png"));
    }
    // views.png
    {
        std::vector<double> x, h;
        std::vector<cv::Scalar> colours;
        for (size_t j = 0; j < J; ++j) {
            x.push_back(double(j));
            h.push_back(view_count[j] ? view_rms[j] : 0.0);
            colours.push_back(outlier_view[j] ? plot::kRed : plot::kBlue);
        }
        plot::Figure fig(std::max(1000, std::min(2400, int(J) * 22 + 200)), 600, "RMS per view");
        fig.x_axis("view (order in the observations)", -0.5, J - 0.5);
        fig.y_axis("RMS (px)", 0, std::max(1e-3, std::max(view_limit, used_rms.empty() ? 0.0 :
                                              *std::max_element(used_rms.begin(), used_rms.end()))) * 1.15);
        fig.bars(x, h, 0.8, plot::kBlue, "view RMS", colours);
        fig.hline(median_view, plot::kGreen, "median " + fmt("%.3f", median_view) + " px");
        fig.hline(view_limit, plot::kRed, "outlier above " + fmt("%.3f", view_limit) + " px");
        for (const auto& n : outlier_names) fig.note("outlier: " + n);
        int unused = 0;
        for (size_t j = 0; j < J; ++j) unused += !view_count[j];
        if (unused) fig.note(std::to_string(unused) + " view(s) without a pose (no bar)");
        fig.save(path("views.png"));
    }

    // ---- report.json ---------------------------------------------------------
    json model = {{"central", central},
                  {"sensor", P.sensor_kind == AXC_SENSOR_HOMOGRAPHY ? "homography"
                             : P.sensor_kind == AXC_SENSOR_AFFINE   ? "affine"
                                                                    : "identity"},
                  {"centre", {P.centre[0], P.centre[1]}},
                  {"rho_ref", P.rho_ref},
                  {"rho_max", P.rho_max},
                  {"rho_valid", rho_valid},
                  {"max_incidence_deg", theta_valid * kDeg}};
    auto powers = [](const axc_radial_params& r) {
        json a = json::array();
        if (r.kind == AXC_RADIAL_POLY)
            for (int k = 0; k <= AXC_POLY_MAX_DEGREE; ++k)
                if (r.power_mask & (1u << k)) a.push_back({{"power", k}, {"value", r.value[k]}});
        return a;
    };
    model["distortion"] = powers(P.distortion);
    model["viewpoint_shift"] = powers(P.viewpoint_shift);
    json views = json::array();
    for (size_t j = 0; j < J; ++j) {
        json v = {{"name", obs.views[j].name}, {"corners", obs.views[j].corners.size()}, {"posed", bool(have[j])}};
        if (view_count[j]) {
            v["rms_px"] = view_rms[j];
            v["max_px"] = view_max[j];
            v["residuals"] = view_count[j];
            v["outlier"] = bool(outlier_view[j]);
            if (refit) v["pose"] = pose_json(poses[j]);
        }
        views.push_back(v);
    }
    std::vector<size_t> worst(N);
    std::iota(worst.begin(), worst.end(), 0);
    std::sort(worst.begin(), worst.end(), [&](size_t a, size_t b) { return errs[a] > errs[b]; });
    json worst_json = json::array();
    for (size_t k = 0; k < std::min<size_t>(20, N); ++k) {
        const CornerResidual& r = res[worst[k]];
        worst_json.push_back({{"view", r.view}, {"corner", r.index}, {"u", r.u}, {"v", r.v}, {"du", r.du},
                              {"dv", r.dv}, {"px", r.err}});
    }
    json rings_json = json::array();
    for (int r = 0; r < rings; ++r)
        rings_json.push_back({{"from_deg", 15.0 * r},
                              {"to_deg", std::min(15.0 * (r + 1), theta_valid * kDeg)},
                              {"corners", ring_corners[r]},
                              {"area_fraction", ring_cells[r] ? double(ring_covered[r]) / ring_cells[r] : 0.0}});
    json sectors_json = json::array();
    for (int s = 0; s < S; ++s)
        sectors_json.push_back({{"from_deg", 360.0 * s / S},
                                {"to_deg", 360.0 * (s + 1) / S},
                                {"corners", sector_corners[s]},
                                {"inside_image", sector_inside[s]},
                                {"counted", sector_inside[s] >= th.sector_min_inside}});
    json j;
    j["image"] = {{"width", W}, {"height", H}};
    j["model"] = model;
    j["poses"] = refit ? "refit" : "given";
    j["rms_px"] = rms;
    j["corners"] = {{"total", total_corners},
                    {"residuals", N},
                    {"unprojected", unprojected},
                    {"mean_px", N ? std::accumulate(errs.begin(), errs.end(), 0.0) / N : 0.0},
                    {"median_px", quantile(errs, 0.5)},
                    {"p90_px", quantile(errs, 0.9)},
                    {"p99_px", quantile(errs, 0.99)},
                    {"max_px", N ? *std::max_element(errs.begin(), errs.end()) : 0.0},
                    {"sigma_px", sigma},
                    {"beyond_outlier_sigma", beyond_sigma},
                    {"histogram", histogram},
                    {"worst", worst_json}};
    j["views"] = views;
    j["view_rms_median_px"] = median_view;
    j["view_outlier_limit_px"] = view_limit;
    j["coverage"] = {{"inscribed_radius_px", rho_inscribed},
                     {"reference_radius_px", rho_reference},
                     {"periphery_radius_px", rho_periphery},
                     {"periphery_fraction", periphery_fraction},
                     {"data_radius_px", rho_data},
                     {"rings", rings_json},
                     {"outer_sectors", sectors_json}};
    if (in.result) {
        j["calibration"] = {{"rms_px", in.result->rms_px},
                            {"iterations", in.result->iterations},
                            {"projection_uncertainty", projection_uncertainty_json(in.result->projection_uncertainty)},
                            {"warnings", in.result->warnings}};
        j["parameters"] = params;
    }
    j["flags"] = flags;

    // ---- summary.txt ---------------------------------------------------------
    std::string s;
    auto line = [&](const std::string& t) { s += t + "\n"; };
    std::string fterms, gterms;
    for (const auto& p : model["distortion"]) fterms += " t^" + std::to_string(p["power"].get<int>());
    for (const auto& p : model["viewpoint_shift"]) gterms += " t^" + std::to_string(p["power"].get<int>());
    line("Axcam calibration report");
    line("model: " + std::string(central ? "central" : "non-central") + ", " + model["sensor"].get<std::string>() +
         " sensor, f:" + fterms + (central ? "" : ", g:" + gterms) + " (t = rho / " + fmt("%g", P.rho_ref) + " px)");
    line("centre (" + fmt("%.2f", P.centre[0]) + ", " + fmt("%.2f", P.centre[1]) + ") px, valid radius " +
         fmt("%.1f", rho_valid) + " px = " + fmt("%.1f", theta_valid * kDeg) + " deg off the axis");
    int posed = 0;
    for (size_t q = 0; q < J; ++q) posed += view_count[q] > 0;
    line("image " + std::to_string(W) + " x " + std::to_string(H) + ", " + std::to_string(J) + " views (" +
         std::to_string(posed) + " with a pose, " + (refit ? "poses re-fitted" : "poses given") + "), " +
         std::to_string(N) + " residuals" + (unprojected ? ", " + std::to_string(unprojected) + " not projectable" : ""));
    line("RMS " + fmt("%.4f", rms) + " px" +
         (in.result ? " (calibration " + fmt("%.4f", in.result->rms_px) + " px)" : std::string()) + ", sigma " +
         fmt("%.3f", sigma) + " px per axis, median " + fmt("%.3f", quantile(errs, 0.5)) + " px, max " +
         fmt("%.3f", N ? *std::max_element(errs.begin(), errs.end()) : 0.0) + " px");
    line("views: median RMS " + fmt("%.3f", median_view) + " px, " + std::to_string(outlier_names.size()) +
         " outlier(s)");
    line("coverage: " + fmt("%.1f", 100 * periphery_fraction) + " % of corners beyond " +
         fmt("%.0f", rho_periphery) + " px; outer ring: " + std::to_string(sectors_counted - sectors_empty) + " of " +
         std::to_string(sectors_counted) + " sectors with corners");
    for (int r = 0; r < rings; ++r)
        line("  " + fmt("%3.0f", 15.0 * r) + "-" + fmt("%.0f", std::min(15.0 * (r + 1), theta_valid * kDeg)) +
             " deg: " + std::to_string(ring_corners[r]) + " corners, " +
             fmt("%.0f", ring_cells[r] ? 100.0 * ring_covered[r] / ring_cells[r] : 0.0) + " % of the area covered");
    if (in.result && !in.result->projection_uncertainty.empty())
        line("projection uncertainty (1 sigma, from the corners' noise): " +
             format_uncertainty(in.result->projection_uncertainty));
    if (in.result)
        for (const auto& w : in.result->warnings) line("calibration warning: " + w);
    if (flags.empty()) line("flags: none");
    for (const auto& f : flags) line("FLAG " + f["id"].get<std::string>() + ": " + f["message"].get<std::string>());
    out.summary = s;

    const std::string json_path = path("report.json"), summary_path = path("summary.txt");
    j["files"] = json::array();
    for (const auto& f : out.files) j["files"].push_back(std::filesystem::path(f).filename().string());
    write_text_atomic(json_path, j.dump(2) + "\n");
    write_text_atomic(summary_path, s);
    out.json = j;
    return out;
}

}  // namespace axcam
