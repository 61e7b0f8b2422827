// cmd_centre.cpp — axcam centre: the distortion-centre search on its own
// (docs/distortion-centre.md), with the criterion surface as a picture.
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>

#include "calib/distortion_centre.hpp"
#include "cli/cli.hpp"
#include "io/json_io.hpp"
#include "report/plot.hpp"

namespace axcam::cli {

const char* const centre_help =
    "usage: axcam centre OBS.json [--model central|noncentral] [--criterion hb|radial]\n"
    "         [--surface N:STEP] [--plot SURFACE.png] [--truth DIR] [--json OUT.json]\n"
    "  Finds the distortion centre (Tardif et al. 5) by a coarse-to-fine search of the\n"
    "  criterion: hb (default) = the residual of HB's linear calibration at the candidate,\n"
    "  radial = the corners' distance from their radial lines. Dense input is thinned to\n"
    "  2000 correspondences a view. --plot: the criterion on an N x N grid of STEP px around\n"
    "  the result (21:1), log scale, the result marked (and the truth with --truth DIR).\n";

namespace {

// The surface as a heat map, cell = `cell` px, log of the criterion over its
// range; a cross at the found centre, a circle at the truth. Staged in outputs.
void plot_surface(OutputSet& outputs, const std::string& path, const std::vector<double>& v, int n, double step,
                  const double found[2], const double* truth)
{
    const int cell = std::max(8, 480 / n), margin = 40;
    double lo = INFINITY, hi = -INFINITY;
    for (double x : v)
        if (std::isfinite(x) && x > 0) lo = std::min(lo, std::log(x)), hi = std::max(hi, std::log(x));
    cv::Mat img(n * cell + 2 * margin, n * cell + 2 * margin, CV_8UC3, cv::Scalar(255, 255, 255));
    for (int iy = 0; iy < n; ++iy)
        for (int ix = 0; ix < n; ++ix) {
            const double x = v[(size_t)iy * n + ix];
            const cv::Scalar c = std::isfinite(x) && x > 0 && hi > lo ? plot::ramp((std::log(x) - lo) / (hi - lo))
                                                                     : plot::kGrey;
            cv::rectangle(img, cv::Rect(margin + ix * cell, margin + iy * cell, cell, cell), c, cv::FILLED);
        }
    auto at = [&](double u, double w) {
        return cv::Point((int)std::lround(margin + ((u - found[0]) / step + (n - 1) / 2.0 + 0.5) * cell),
                         (int)std::lround(margin + ((w - found[1]) / step + (n - 1) / 2.0 + 0.5) * cell));
    };
    const cv::Point f = at(found[0], found[1]);
    cv::drawMarker(img, f, plot::kBlack, cv::MARKER_CROSS, cell, 2);
    if (truth) cv::circle(img, at(truth[0], truth[1]), cell / 2, plot::kBlack, 2);
    char title[160];
    std::snprintf(title, sizeof title, "criterion (log), %dx%d at %g px; + found (%.2f, %.2f)%s", n, n, step, found[0],
                  found[1], truth ? ", o truth" : "");
    cv::putText(img, title, cv::Point(margin, margin - 12), cv::FONT_HERSHEY_SIMPLEX, 0.45, plot::kBlack, 1,
                cv::LINE_AA);
    plot::save_png(outputs, path, img);
}

// --surface N:STEP: N whole, 3..201, STEP > 0 px.
void surface_option(const std::string& spec, int* n, double* step)
{
    std::vector<double> v;
    if (!split_numbers(spec, ':', v) || v.size() != 2 || !whole_in(v[0], 3, 201) || !(v[1] > 0))
        throw std::invalid_argument("--surface expects N:STEP, N a whole number in 3..201 and STEP > 0 px, e.g. "
                                    "21:1, got '" + spec + "'");
    *n = int(v[0]);
    *step = v[1];
}

}  // namespace

int cmd_centre(const Args& a)
{
    if (a.positional.size() != 1) throw std::invalid_argument("centre: OBS.json expected");
    refuse_same_outputs(a, {"json", "plot"});
    const Observations obs = thin_for_centre_search(read_observations(a.positional[0]));
    if (obs.views.empty()) throw std::runtime_error(a.positional[0] + ": has no views: nothing to search the centre with");
    HbOptions base;
    const std::string model = a.get("model", "noncentral");
    if (model != "central" && model != "noncentral") throw std::invalid_argument("--model: central or noncentral");
    base.noncentral = model == "noncentral";
    CentreSearchOptions o;
    const std::string criterion = a.get("criterion", "hb");
    if (criterion != "hb" && criterion != "radial") throw std::invalid_argument("--criterion: hb or radial");
    o.criterion = criterion == "hb" ? CentreCriterion::hb_rms : CentreCriterion::radial;
    int n = 21;
    double step = 1;
    if (a.has("surface")) surface_option(a.get("surface"), &n, &step);
    const CentreSearchResult r = find_distortion_centre(obs, base, o);
    std::printf("centre: (%.3f, %.3f) px, criterion %.6g, %d evaluations, %.2f s\n", r.centre[0], r.centre[1],
                r.criterion, r.evaluations, r.seconds);
    json out = {{"centre", {r.centre[0], r.centre[1]}}, {"criterion", r.criterion}, {"evaluations", r.evaluations},
                {"seconds", r.seconds}};
    double truth[2];
    const bool has_truth = a.has("truth");
    if (has_truth) {
        const Truth t = read_truth(a.get("truth"));
        truth[0] = t.lens.cx;
        truth[1] = t.lens.cy;
        const double err = std::hypot(r.centre[0] - truth[0], r.centre[1] - truth[1]);
        std::printf("centre: %.3f px from the true principal point (%.3f, %.3f)\n", err, truth[0], truth[1]);
        out["truth"] = {truth[0], truth[1]};
        out["error_px"] = err;
    }
    OutputSet outputs;  // the files land together at the end, or none
    if (a.has("plot")) {
        const std::vector<double> s = criterion_surface(obs, base, o.criterion, r.centre, n, step);
        plot_surface(outputs, a.get("plot"), s, n, step, r.centre, has_truth ? truth : nullptr);
        out["surface"] = {{"n", n}, {"step_px", step}, {"values", s}};
    }
    if (a.has("json")) outputs.add(a.get("json"), out.dump(2) + "\n");
    outputs.commit();
    if (a.has("plot"))
        std::printf("centre: criterion surface %dx%d at %g px -> %s\n", n, n, step, a.get("plot").c_str());
    return 0;
}

const Command centre_command = {"centre", centre_help, cmd_centre, {}, {"criterion", "json", "model", "plot", "surface", "truth"}};

}  // namespace axcam::cli
