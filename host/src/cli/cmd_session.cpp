// cmd_session.cpp — axcam synth and axcam eval: simulated sessions with ground truth, and a calibration judged against it.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/json_io.hpp"
#include "sim/render_chart.hpp"
#include "sim/render_screen.hpp"
#include "sim/synth.hpp"
#include "vision/board.hpp"
#include "vision/gray_code.hpp"

#include "cli/cli.hpp"

namespace axcam::cli {

const char* const synth_help =
    "usage: axcam synth [--lens NAME] [--views N] [--noise SIGMA_PX] [--seed S] -o DIR\n"
    "  Simulates chart sessions through a ground-truth lens and writes\n"
    "  DIR/observations.json, DIR/truth.json and DIR/test_points.json.\n"
    "  --lens   fisheye185 (185 deg, 2448x2048, ~10 mm viewpoint shift; default),\n"
    "           fisheye185-central (same, no shift), fullframe16mm\n"
    "  --views  number of chart views (36)    --noise  pixel noise sigma (0.3)\n"
    "  --seed   random seed (1)   --board COLSxROWS inner corners (14x10)   --square M (0.04)\n"
    "  --distance MIN:MAX  camera to board centre, metres (0.3:1)\n"
    "  --tilt DEG          largest board tilt away from the line of sight (60)\n"
    "  --render charuco|checkerboard  also render each view as\n"
    "                      the camera would have seen it: DIR/images/*.png (blur, vignetting,\n"
    "                      noise; docs/rendering.md); a ChArUco board lets partial views be read\n"
    "  --patterns WxH[:WMxHM[:P]]  with --render: also render a W x H px screen (WM x HM m,\n"
    "                      default the board's inner-corner area; narrowest stripes P px,\n"
    "                      default 2) showing the Gray-code sequence at each view's pose:\n"
    "                      DIR/patterns/VIEW/pattern_NNN.png (docs/dense-correspondences.md)\n"
    "  --dense STEP[:SIGMA_MM]  also write DIR/dense.json: what axcam decode gives for a screen\n"
    "                      over the board's inner-corner area at each view's pose, computed\n"
    "                      instead of rendered: every STEP-th pixel, screen points with\n"
    "                      Gaussian noise SIGMA_MM (0.02 mm)\n";

int cmd_synth(const Args& a)
{
    SynthOptions o;
    o.lens = a.get("lens", o.lens);
    o.views = static_cast<int>(a.number("views", o.views));
    o.noise_px = a.number("noise", o.noise_px);
    o.seed = static_cast<uint64_t>(a.number("seed", static_cast<double>(o.seed)));
    o.square_m = a.number("square", o.square_m);
    if (a.has("board") && std::sscanf(a.get("board").c_str(), "%dx%d", &o.board_cols, &o.board_rows) != 2)
        throw std::invalid_argument("--board expects COLSxROWS, e.g. 14x10");
    if (a.has("distance") &&
        std::sscanf(a.get("distance").c_str(), "%lf:%lf", &o.min_distance_m, &o.max_distance_m) != 2)
        throw std::invalid_argument("--distance expects MIN:MAX in metres, e.g. 0.3:1");
    o.max_tilt_deg = a.number("tilt", o.max_tilt_deg);
    if (!a.has("output")) throw std::invalid_argument("synth: -o DIR is required");
    if (o.views < 1 || o.noise_px < 0) throw std::invalid_argument("synth: --views >= 1 and --noise >= 0");
    const std::string dir = a.get("output");
    if (a.has("patterns") && !a.has("render")) throw std::invalid_argument("synth: --patterns needs --render");
    ScreenSpec screen;  // --patterns: the screen, by default over the board's inner corners
    screen.width_m = (o.board_cols - 1) * o.square_m;
    screen.height_m = (o.board_rows - 1) * o.square_m;
    unsigned stripe = 2;
    if (a.has("patterns") && std::sscanf(a.get("patterns").c_str(), "%ux%u:%lfx%lf:%u", &screen.width_px,
                                         &screen.height_px, &screen.width_m, &screen.height_m, &stripe) < 2)
        throw std::invalid_argument("--patterns expects WxH[:WMxHM[:P]], e.g. 1920x1080:0.52x0.2925:8");
    if (a.has("patterns") && !(screen.width_m > 0 && screen.height_m > 0))
        throw std::invalid_argument("--patterns: the screen size must be positive metres");
    if (a.has("patterns")) make_pattern_sequence(screen.width_px, screen.height_px, stripe);  // checks W, H, P now
    const SynthResult r = synthesize(o);
    OutputSet outputs;  // every file lands at the end, or none
    outputs.add(dir + "/observations.json", observations_text(r.observations));
    write_truth(outputs, dir, r.truth);
    size_t corners = 0;
    for (const auto& v : r.observations.views) corners += v.corners.size();
    std::printf("synth: %zu views, %zu corners, %zu test points -> %s\n", r.observations.views.size(),
                corners, r.truth.test_points.size(), dir.c_str());
    if (a.has("dense")) {
        double step = 0, sigma_mm = 0.02;
        if (std::sscanf(a.get("dense").c_str(), "%lf:%lf", &step, &sigma_mm) < 1)
            throw std::invalid_argument("--dense expects STEP[:SIGMA_MM], e.g. 4:0.02");
        const Observations dense = synthesize_dense(r, o, step, sigma_mm * 1e-3);
        char screen[160];
        std::snprintf(screen, sizeof screen, "{\"width_m\": %.10g, \"height_m\": %.10g, \"computed_step_px\": %.10g}",
                      (o.board_cols - 1) * o.square_m, (o.board_rows - 1) * o.square_m, step);
        write_dense(outputs, dir + "/dense.json", dense, screen);
        size_t n = 0;
        for (const auto& v : dense.views) n += v.corners.size();
        std::printf("synth: %zu dense correspondences (every %g px, noise %g mm) -> %s/dense.json\n", n, step,
                    sigma_mm, dir.c_str());
    }
    if (a.has("render")) {
        const std::string kind = a.get("render");
        if (kind != "charuco" && kind != "checkerboard")
            throw std::invalid_argument("--render: charuco or checkerboard");
        char spec[96];
        std::snprintf(spec, sizeof spec, "%s:%dx%d:%.10g", kind.c_str(), o.board_cols, o.board_rows, o.square_m);
        const BoardSpec board = parse_board(spec);
        ChartRenderOptions ro;
        ro.seed = o.seed;
        std::vector<std::string> written;
        render_session(r, board, ro, dir, outputs, &written);
        std::printf("synth: %zu images (board %s) -> %s/images\n", written.size(), spec, dir.c_str());
        if (a.has("patterns")) {
            render_session_patterns(r, screen, stripe, ro, dir, outputs);
            std::printf("synth: patterns for a %ux%u px, %gx%g m screen -> %s/patterns\n", screen.width_px,
                        screen.height_px, screen.width_m, screen.height_m, dir.c_str());
        }
    }
    outputs.commit();
    return 0;
}


const char* const eval_help =
    "usage: axcam eval CAM.axc --truth DIR [--report REPORT.json] [--json OUT.json]\n"
    "  Compares a calibration with the ground truth that `axcam synth` wrote to DIR:\n"
    "  principal point, distortion curve, chart poses (from the calibration report),\n"
    "  true corners at true poses, held-out points at 0.3, 0.5, 1, 3 m and infinity, and\n"
    "  held-out views with their poses re-fitted (against the true lens doing the same).\n";

int cmd_eval(const Args& a)
{
    if (a.positional.size() != 1 || !a.has("truth"))
        throw std::invalid_argument("eval: CAM.axc and --truth DIR expected");
    const axc_params p = read_camera(a.positional[0]);
    const std::string dir = a.get("truth");
    const Truth truth = read_truth(dir);
    const Observations obs = read_observations(dir + "/observations.json");
    std::vector<Pose> poses;
    std::vector<bool> used;
    if (a.has("report")) {
        // the calibration's poses, matched to the truth's views by name (a
        // calibration from detected images may have skipped some)
        std::ifstream in(a.get("report"));
        if (!in) throw std::runtime_error(a.get("report") + ": cannot open");
        const json r = json::parse(in);
        std::map<std::string, Pose> by_name;
        for (const auto& v : r.at("views")) {
            if (!v.value("used", false)) continue;
            Pose pose;
            pose.R = v.at("pose").at("R").get<std::array<double, 9>>();
            pose.t = v.at("pose").at("t").get<std::array<double, 3>>();
            by_name[v.at("name").get<std::string>()] = pose;
        }
        for (size_t j = 0; j < truth.poses.size(); ++j) {
            const std::string name = j < truth.view_names.size() ? truth.view_names[j] : "";
            const auto it = by_name.find(name);
            poses.push_back(it == by_name.end() ? Pose{} : it->second);
            used.push_back(it != by_name.end());
        }
    }
    const Evaluation e = evaluate(p, truth, obs, poses, &used);
    json out = {{"principal_point_px", e.principal_point_px},
                {"distortion_curve_px", stats_json(e.distortion_curve_px)},
                {"true_pose_px", stats_json(e.true_pose_px)}};
    if (!poses.empty()) {
        out["reprojection_px"] = stats_json(e.reprojection_px);
        out["chart_rotation_deg"] = stats_json(e.rotation_deg);
        out["chart_translation_mm"] = stats_json(e.translation_mm);
    }
    json pred = json::object();
    for (const auto& d : e.prediction) pred[d.depth] = stats_json(d.error_px);
    out["prediction_px"] = pred;
    out["directions_85deg_px"] = stats_json(e.directions_85deg_px);
    if (!truth.heldout_views.empty()) {
        out["heldout_refit_px"] = stats_json(e.heldout_refit_px);
        out["heldout_refit_truth_px"] = stats_json(e.heldout_refit_truth_px);
    }
    if (a.has("json")) write_text_atomic(a.get("json"), out.dump(2) + "\n");
    std::printf("%-28s %10s %10s\n", "", "avg", "max");
    if (!poses.empty())
        std::printf("%-28s %10.3f %10.3f\n", "reprojection (px)", e.reprojection_px.mean, e.reprojection_px.max);
    std::printf("%-28s %10.3f\n", "principal point (px)", e.principal_point_px);
    std::printf("%-28s %10.3f %10.3f\n", "distortion curve (px)", e.distortion_curve_px.mean,
                e.distortion_curve_px.max);
    if (!poses.empty()) {
        std::printf("%-28s %10.3f %10.3f\n", "chart rotation (deg)", e.rotation_deg.mean, e.rotation_deg.max);
        std::printf("%-28s %10.3f %10.3f\n", "chart translation (mm)", e.translation_mm.mean,
                    e.translation_mm.max);
    }
    std::printf("%-28s %10.3f %10.3f\n", "true corners, true poses (px)", e.true_pose_px.mean,
                e.true_pose_px.max);
    std::printf("%-28s %10.3f %10.3f\n", "directions within 85 deg (px)", e.directions_85deg_px.mean,
                e.directions_85deg_px.max);
    if (!truth.heldout_views.empty()) {
        std::printf("%-28s %10.3f %10.3f   (%zu views, poses re-fitted)\n", "held-out views (px)",
                    e.heldout_refit_px.mean, e.heldout_refit_px.max, truth.heldout_views.size());
        std::printf("%-28s %10.3f %10.3f   (ratio of means %.3f)\n", "  same, true lens (px)",
                    e.heldout_refit_truth_px.mean, e.heldout_refit_truth_px.max,
                    e.heldout_refit_px.mean / e.heldout_refit_truth_px.mean);
    }
    for (const auto& d : e.prediction)
        std::printf("prediction at %-14s %10.3f %10.3f   (%d points, %d not projected)\n",
                    (d.depth == "inf" ? std::string("infinity") : d.depth + " m").c_str(), d.error_px.mean,
                    d.error_px.max, d.error_px.count, d.error_px.failed);
    return 0;
}

const Command synth_command = {"synth", synth_help, cmd_synth, {},
                               {"board", "dense", "distance", "lens", "noise", "output", "patterns", "render",
                                "seed", "square", "tilt", "views"}};
const Command eval_command = {"eval", eval_help, cmd_eval, {}, {"json", "report", "truth"}};

}  // namespace axcam::cli
