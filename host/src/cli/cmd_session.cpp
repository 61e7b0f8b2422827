// cmd_session.cpp — axcam synth and axcam eval: simulated sessions with ground truth, and a calibration judged against it.
#include <algorithm>
#include <array>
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

#include "core/format.hpp"
#include "io/json_io.hpp"
#include "io/json_reader.hpp"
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
    "           fisheye185-central (same, no shift), fullframe16mm,\n"
    "           fisheye190-vga (190 deg, 752x480, 1.5 mm shift; use a coarse board,\n"
    "           e.g. --board 6x7 --square 0.06)\n"
    "  --views  number of chart views (36)    --noise  pixel noise sigma (0.3)\n"
    "  --seed   random seed, 0..2^64-1 (1)   --board COLSxROWS inner corners (14x10)   --square M (0.04)\n"
    "  --distance MIN:MAX  camera to board centre, metres (0.3:1)\n"
    "  --tilt DEG          largest board tilt away from the line of sight (60)\n"
    "  --render charuco|checkerboard|aprilgrid[:SPACING]  also render each view as\n"
    "                      the camera would have seen it: DIR/images/*.png (blur, vignetting,\n"
    "                      noise; docs/rendering.md); a ChArUco board or an AprilGrid lets\n"
    "                      partial views be read. aprilgrid: Kalibr's AprilGrid, --board counts\n"
    "                      tags (COLSxROWS), --square is the tag's edge, SPACING the gap between\n"
    "                      tags / the tag (0.3); detect it with the printed aprilgrid: spec\n"
    "  --blur SIGMA[:MAX]  with --render: Gaussian optical blur, px (0.6); with MAX, each image's\n"
    "                      own drawn from SIGMA..MAX (0..20)\n"
    "  --motion-blur PX    with --render: each image moved by up to PX px (0..50; 0)\n"
    "  --image-noise GREY  with --render: Gaussian noise of the pixels, grey levels (0..100; 2)\n"
    "  --jpeg Q            with --render: JPEG-compress each image at quality Q (1..100; 0: none)\n"
    "  --patterns WxH[:WMxHM[:P]]  with --render: also render a W x H px screen (WM x HM m,\n"
    "                      default the board's inner-corner area; narrowest stripes P px,\n"
    "                      default 2) showing the Gray-code sequence at each view's pose:\n"
    "                      DIR/patterns/VIEW/pattern_NNN.png (docs/dense-correspondences.md)\n"
    "  --dense STEP[:SIGMA_MM]  also write DIR/dense.json: what axcam decode gives for a screen\n"
    "                      over the board's inner-corner area at each view's pose, computed\n"
    "                      instead of rendered: every STEP-th pixel, screen points with\n"
    "                      Gaussian noise SIGMA_MM (0.02 mm)\n"
    "  --rig ring:N[:RADIUS_MM] | stereo[:BASELINE_MM]  a rig instead of one camera (docs/rig.md):\n"
    "                      N outward-looking cameras on a circle (3..64, radius 60 mm) or a pair\n"
    "                      with parallel axes (baseline 120 mm), each its own varied fisheye185;\n"
    "                      writes DIR/camK/{observations,test_observations,truth,test_points}.json\n"
    "                      and DIR/rig_truth.json. --views: chart sets (8 per camera; stereo 36),\n"
    "                      --test-sets N: held-out sets seen by >= 3 cameras (2 per camera; stereo\n"
    "                      12, seen by both), --distance: from the rig centre (0.35:1.5 for the\n"
    "                      default ring); --render renders DIR/camK/images; no --lens, --dense\n";

// --board COLSxROWS: whole numbers of inner corners.
void set_board(const std::string& spec, SynthOptions& o)
{
    std::vector<double> v;
    if (!split_numbers(spec, 'x', v) || v.size() != 2 || !whole_in(v[0], 2, 1000) || !whole_in(v[1], 2, 1000))
        throw std::invalid_argument("--board expects COLSxROWS inner corners, each 2..1000, e.g. 14x10, got '" + spec +
                                    "'");
    o.board_cols = int(v[0]);
    o.board_rows = int(v[1]);
}

// --distance MIN:MAX in metres.
void set_distance(const std::string& spec, SynthOptions& o)
{
    std::vector<double> v;
    if (!split_numbers(spec, ':', v) || v.size() != 2)
        throw std::invalid_argument("--distance expects MIN:MAX in metres, e.g. 0.3:1, got '" + spec + "'");
    o.min_distance_m = v[0];
    o.max_distance_m = v[1];
}

namespace {

// --render aprilgrid[:SPACING]: --board counted tags; the corner grid has two
// corners per tag along each axis. Returns the board spec for the images.
std::string set_aprilgrid(const std::string& kind, SynthOptions& o)
{
    const std::vector<std::string> parts = split_fields(kind, ':');
    std::vector<double> v;
    o.tag_spacing = 0.3;  // Kalibr's common target
    if (parts.size() > 2 || (parts.size() == 2 && (!split_numbers(parts[1], ':', v) || v.size() != 1 ||
                                                   !(v[0] > 0 && v[0] <= 1))))
        throw std::invalid_argument("--render aprilgrid[:SPACING] expects SPACING in (0, 1], got '" + kind + "'");
    if (parts.size() == 2) o.tag_spacing = v[0];
    char spec[128];
    std::snprintf(spec, sizeof spec, "aprilgrid:%dx%d:%.10g:%.10g", o.board_cols, o.board_rows, o.square_m,
                  o.tag_spacing);
    o.board_cols *= 2;
    o.board_rows *= 2;
    return spec;
}

// --patterns WxH[:WMxHM[:P]]: the screen in pixels, its size in metres, the narrowest stripes.
void set_patterns(const std::string& spec, ScreenSpec& screen, unsigned& stripe)
{
    const std::vector<std::string> parts = split_fields(spec, ':');
    std::vector<double> px, m, p;
    const bool ok = parts.size() <= 3 && split_numbers(parts[0], 'x', px) && px.size() == 2 &&
                    whole_in(px[0], 1, 65536) && whole_in(px[1], 1, 65536) &&
                    (parts.size() < 2 || (split_numbers(parts[1], 'x', m) && m.size() == 2)) &&
                    (parts.size() < 3 || (split_numbers(parts[2], 'x', p) && p.size() == 1 && whole_in(p[0], 1, 65536)));
    if (!ok)
        throw std::invalid_argument("--patterns expects WxH[:WMxHM[:P]] (W, H and P whole pixels), e.g. "
                                    "1920x1080:0.52x0.2925:8, got '" + spec + "'");
    screen.width_px = unsigned(px[0]);
    screen.height_px = unsigned(px[1]);
    if (parts.size() >= 2) screen.width_m = m[0], screen.height_m = m[1];
    if (parts.size() >= 3) stripe = unsigned(p[0]);
}

// --dense STEP[:SIGMA_MM].
void set_dense(const std::string& spec, double& step, double& sigma_mm)
{
    std::vector<double> v;
    if (!split_numbers(spec, ':', v) || v.size() > 2 || !(v[0] >= 1) || (v.size() == 2 && !(v[1] >= 0)))
        throw std::invalid_argument("--dense expects STEP[:SIGMA_MM], STEP >= 1 px and SIGMA_MM >= 0, e.g. 4:0.02, "
                                    "got '" + spec + "'");
    step = v[0];
    if (v.size() == 2) sigma_mm = v[1];
}

// --blur SIGMA[:MAX], --motion-blur PX, --image-noise GREY, --jpeg Q: the
// image formation of --render (docs/rendering.md).
void set_image_formation(const Args& a, ChartRenderOptions& ro)
{
    const bool given = a.has("blur") || a.has("motion-blur") || a.has("image-noise") || a.has("jpeg");
    if (given && !a.has("render"))
        throw std::invalid_argument("synth: --blur, --motion-blur, --image-noise and --jpeg need --render");
    if (a.has("blur")) {
        std::vector<double> v;
        const std::string spec = a.get("blur");
        if (!split_numbers(spec, ':', v) || v.size() > 2 || !(v[0] >= 0 && v[0] <= 20) ||
            (v.size() == 2 && !(v[1] >= v[0] && v[1] <= 20)))
            throw std::invalid_argument("--blur expects SIGMA[:MAX] px, 0 <= SIGMA <= MAX <= 20, e.g. 0.6:1.5, got '" +
                                        spec + "'");
        ro.blur_sigma_px = v[0];
        if (v.size() == 2) ro.blur_max_sigma_px = v[1];
    }
    ro.motion_blur_px = a.number("motion-blur", ro.motion_blur_px);
    if (!(ro.motion_blur_px >= 0 && ro.motion_blur_px <= 50))
        throw std::invalid_argument("--motion-blur expects 0..50 px, got '" + a.get("motion-blur") + "'");
    ro.noise_sigma = a.number("image-noise", ro.noise_sigma);
    if (!(ro.noise_sigma >= 0 && ro.noise_sigma <= 100))
        throw std::invalid_argument("--image-noise expects 0..100 grey levels, got '" + a.get("image-noise") + "'");
    ro.jpeg_quality = integer(a, "jpeg", ro.jpeg_quality, 0, 100);
}

}  // namespace

int cmd_synth(const Args& a)
{
    if (a.has("rig")) return cmd_synth_rig(a);
    SynthOptions o;
    o.lens = a.get("lens", o.lens);
    o.views = integer(a, "views", o.views, 1, 100000);
    o.noise_px = a.number("noise", o.noise_px);
    o.seed = u64_option(a, "seed", o.seed);
    o.square_m = a.number("square", o.square_m);
    if (a.has("board")) set_board(a.get("board"), o);
    if (a.has("distance")) set_distance(a.get("distance"), o);
    o.max_tilt_deg = a.number("tilt", o.max_tilt_deg);
    if (!a.has("output")) throw std::invalid_argument("synth: -o DIR is required");
    if (o.views < 1 || o.noise_px < 0) throw std::invalid_argument("synth: --views >= 1 and --noise >= 0");
    const std::string dir = a.get("output");
    if (a.has("patterns") && !a.has("render")) throw std::invalid_argument("synth: --patterns needs --render");
    ScreenSpec screen;  // --patterns: the screen, by default over the board's inner corners
    screen.width_m = (o.board_cols - 1) * o.square_m;
    screen.height_m = (o.board_rows - 1) * o.square_m;
    unsigned stripe = 2;
    if (a.has("patterns")) set_patterns(a.get("patterns"), screen, stripe);
    if (a.has("patterns") && !(screen.width_m > 0 && screen.height_m > 0))
        throw std::invalid_argument("--patterns: the screen size must be positive metres");
    if (a.has("patterns")) make_pattern_sequence(screen.width_px, screen.height_px, stripe);  // checks W, H, P now
    double step = 0, sigma_mm = 0.02;  // --dense, read before anything is written
    if (a.has("dense")) set_dense(a.get("dense"), step, sigma_mm);
    const std::string kind = a.get("render");
    const bool aprilgrid = kind.rfind("aprilgrid", 0) == 0 && (kind.size() == 9 || kind[9] == ':');
    if (a.has("render") && kind != "charuco" && kind != "checkerboard" && !aprilgrid)
        throw std::invalid_argument("--render: charuco, checkerboard or aprilgrid[:SPACING]");
    if (aprilgrid && (a.has("patterns") || a.has("dense")))
        throw std::invalid_argument("synth: --patterns and --dense need a plain grid, not --render aprilgrid");
    const std::string aprilgrid_spec = aprilgrid ? set_aprilgrid(kind, o) : "";
    ChartRenderOptions ro;
    ro.seed = o.seed;
    set_image_formation(a, ro);
    const SynthResult r = synthesize(o);
    OutputSet outputs;  // every file lands at the end, or none
    outputs.add(dir + "/observations.json", observations_text(r.observations));
    write_truth(outputs, dir, r.truth);
    size_t corners = 0;
    for (const auto& v : r.observations.views) corners += v.corners.size();
    std::printf("synth: %zu views, %zu corners, %zu test points -> %s\n", r.observations.views.size(),
                corners, r.truth.test_points.size(), dir.c_str());
    if (a.has("dense")) {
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
        char spec[128];
        std::snprintf(spec, sizeof spec, "%s:%dx%d:%.10g", kind.c_str(), o.board_cols, o.board_rows, o.square_m);
        if (aprilgrid) std::snprintf(spec, sizeof spec, "%s", aprilgrid_spec.c_str());
        const BoardSpec board = parse_board(spec);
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
    "  principal point, distortion curve, chart poses (from the calibration report that\n"
    "  axcam calibrate --report wrote), true corners at true poses, held-out points at 0.3,\n"
    "  0.5, 1, 3 m and infinity, and held-out views with their poses re-fitted (against the\n"
    "  true lens doing the same). Each row counts what it measured; a statistic over\n"
    "  nothing is n/a (null in OUT.json), and a camera that projects none of the truth's\n"
    "  points exits 1 (docs/measurements.md).\n"
    "usage: axcam eval --rig OUTDIR (--truth DIR | --test OBS_0.json OBS_1.json ...)\n"
    "                  [--neighbours 0-1,1-2,...] [--json OUT.json] [--plot PAIRS.png]\n"
    "  The array test of a calibrated rig (OUTDIR/rig.json and its cameras' files;\n"
    "  Tezaur et al. Table 2, docs/rig.md): each chart corner of the test sets detected\n"
    "  by 3 or more cameras is triangulated from each neighbouring pair that detected it\n"
    "  and predicted in the other cameras; max, average, 90th percentile, % under 1 px,\n"
    "  % over 5 px and the predictions lost. --truth DIR (axcam synth --rig): the test\n"
    "  observations DIR/<camera>/test_observations.json, the camera poses against the\n"
    "  true ones, and the same test with the true cameras (the floor). --test: one test\n"
    "  observations file per camera, in rig.json's order. --neighbours: the pairs that\n"
    "  triangulate, instead of rig.json's. --plot: the average and 90th percentile per\n"
    "  neighbouring pair, as a PNG. Exits 1 when no prediction could be made.\n";

// ---- --report REPORT.json: the calibration's poses ------------------------------

[[noreturn]] static void report_error(const std::string& path, const std::string& what)
{
    throw std::runtime_error(path + ": " + what);
}

// The n finite numbers of obj[key]; where names obj in the file.
template <size_t n>
static std::array<double, n> report_numbers(const std::string& path, const json& obj, const char* key,
                                            const std::string& where)
{
    const auto it = obj.find(key);
    if (it == obj.end()) report_error(path, where + ": missing \"" + key + "\"");
    if (!it->is_array() || it->size() != n)
        report_error(path, where + "." + key + ": expected " + std::to_string(n) + " numbers");
    std::array<double, n> out;
    for (size_t i = 0; i < n; ++i) {
        const json& x = (*it)[i];
        if (!x.is_number() || !std::isfinite(x.get<double>()))
            report_error(path, where + "." + key + "[" + std::to_string(i) + "]: expected a finite number");
        out[i] = x.get<double>();
    }
    return out;
}

// The poses of the views the calibration used, by view name. The file must be
// what axcam calibrate --report writes: "views", each with "name" and "used",
// a used one with its "pose".
static std::map<std::string, Pose> report_poses(const std::string& path)
{
    const std::string not_report = "not a calibration report (axcam calibrate --report writes one): ";
    if (std::filesystem::is_directory(path)) report_error(path, "a folder, not a calibration report");
    const json r = parse_json_file(path);  // names the file in its errors; duplicate keys refused
    if (!r.is_object() || !r.contains("views") || !r["views"].is_array())
        report_error(path, not_report + "no \"views\" list");
    std::map<std::string, Pose> by_name;
    for (size_t j = 0; j < r["views"].size(); ++j) {
        const json& v = r["views"][j];
        const std::string where = "views[" + std::to_string(j) + "]";
        if (!v.is_object() || !v.contains("used") || !v["used"].is_boolean())
            report_error(path, not_report + where + " has no \"used\" (true or false)");
        if (!v.contains("name") || !v["name"].is_string()) report_error(path, not_report + where + " has no \"name\"");
        if (!v["used"].get<bool>()) continue;
        if (!v.contains("pose") || !v["pose"].is_object())
            report_error(path, not_report + where + " is used but has no \"pose\"");
        Pose pose;
        pose.R = report_numbers<9>(path, v["pose"], "R", where + ".pose");
        pose.t = report_numbers<3>(path, v["pose"], "t", where + ".pose");
        if (!by_name.emplace(v["name"].get<std::string>(), pose).second)
            report_error(path, where + ": a second used view named \"" + v["name"].get<std::string>() + "\"");
    }
    if (by_name.empty()) report_error(path, "the calibration used no view: no pose to compare");
    return by_name;
}

// The report's poses in the truth's view order (a calibration from detected
// images may have skipped some); used[j]: view j has one. None matching is
// the report of another session.
static void match_poses(const std::string& path, const std::map<std::string, Pose>& by_name, const Truth& truth,
                        const std::string& dir, std::vector<Pose>& poses, std::vector<bool>& used)
{
    size_t matched = 0;
    for (size_t j = 0; j < truth.poses.size(); ++j) {
        const auto it = by_name.find(j < truth.view_names.size() ? truth.view_names[j] : "");
        poses.push_back(it == by_name.end() ? Pose{} : it->second);
        used.push_back(it != by_name.end());
        matched += used.back();
    }
    if (!matched)
        report_error(path, "none of its " + std::to_string(by_name.size()) + " posed views is a view of " + dir +
                               " (the names differ): the report of another session?");
}

// ---- the table ---------------------------------------------------------------------

// "5040 corners", or "4980 of 5040 corners projected" when some could not be measured.
static std::string counted(const ErrorStats& s, const std::string& noun, const std::string& verb)
{
    if (!s.partial()) return std::to_string(s.count) + " " + noun;
    return std::to_string(s.count) + " of " + std::to_string(s.given()) + " " + noun + " " + verb;
}

static void print_row(const std::string& label, const ErrorStats& s, const std::string& note)
{
    if (s.count)
        std::printf("%-30s %10.3f %10.3f   (%s)\n", label.c_str(), s.mean, s.max, note.c_str());
    else
        std::printf("%-30s %10s %10s   (%s)\n", label.c_str(), "n/a", "n/a", note.c_str());
}

static std::string depth_label(const DepthStats& d)
{
    return "prediction at " + (d.depth == "inf" ? std::string("infinity") : d.depth + " m");
}

// "12 views, poses re-fitted, 1680 corners", or how many views could be posed.
static std::string heldout_note(const ErrorStats& s, int posed, size_t views)
{
    const std::string corners = counted(s, "corners", "projected");
    if (size_t(posed) == views) return std::to_string(views) + " views, poses re-fitted, " + corners;
    return std::to_string(posed) + " of " + std::to_string(views) + " views re-posed, " + corners;
}

// The distortion curve's range; partial when the fitted field of view ends first.
static bool curve_cut(const Evaluation& e) { return e.curve_to_deg < e.truth_field_deg - 0.05; }
static std::string curve_note(const Evaluation& e)
{
    const std::string range = fmt("0-%.1f deg", e.curve_to_deg);
    return counted(e.distortion_curve_px, "directions", "projected") + ", " + range +
           (curve_cut(e) ? fmt(" of the true %.1f: the fitted field of view ends there", e.truth_field_deg) : "");
}

static void print_evaluation(const Evaluation& e, bool with_poses, size_t heldout_views)
{
    std::printf("%-30s %10s %10s\n", "", "avg", "max");
    if (with_poses)
        print_row("reprojection (px)", e.reprojection_px, counted(e.reprojection_px, "corners", "projected"));
    std::printf("%-30s %10.3f\n", "principal point (px)", e.principal_point_px);
    print_row("distortion curve (px)", e.distortion_curve_px, curve_note(e));
    if (with_poses) {
        print_row("chart rotation (deg)", e.rotation_deg, counted(e.rotation_deg, "views", "in the report"));
        print_row("chart translation (mm)", e.translation_mm, counted(e.translation_mm, "views", "in the report"));
    }
    print_row("true corners, true poses (px)", e.true_pose_px, counted(e.true_pose_px, "corners", "projected"));
    print_row("directions within 85 deg (px)", e.directions_85deg_px,
              counted(e.directions_85deg_px, "directions", "projected"));
    if (heldout_views) {
        print_row("held-out views (px)", e.heldout_refit_px,
                  heldout_note(e.heldout_refit_px, e.heldout_posed, heldout_views));
        const bool ratio = e.heldout_refit_px.count && e.heldout_refit_truth_px.count;
        print_row("  same, true lens (px)", e.heldout_refit_truth_px,
                  counted(e.heldout_refit_truth_px, "corners", "projected") + ", ratio of means " +
                      (ratio ? fmt("%.3f", e.heldout_refit_px.mean / e.heldout_refit_truth_px.mean) : "n/a"));
    }
    for (const auto& d : e.prediction)
        print_row(depth_label(d), d.error_px, counted(d.error_px, "points", "projected"));
}

// ---- what was measured ----------------------------------------------------------

static std::string field_of(const Evaluation& e)
{
    return "valid radius " + fmt("%.1f", e.rho_valid_px) + " px, " + fmt("%.1f", e.field_deg) + " deg off the axis";
}

// Why the run measured nothing: the truth offers nothing, or the camera projects none of it.
static std::string nothing_measured(const Evaluation& e, bool with_poses, const std::string& dir)
{
    int given = 0, points = 0;
    for (const ErrorStats* s : projection_stats(e, with_poses)) given += s->given();
    if (!given) return "nothing could be measured: " + dir + " holds no corners, test points or held-out views";
    for (const DepthStats& d : e.prediction) points += d.error_px.given();
    return "nothing could be measured: the camera projects none of the " +
           std::to_string(e.true_pose_px.given()) + " true corners, " + std::to_string(points) +
           " held-out points or " + std::to_string(e.heldout_refit_px.given()) + " corners of held-out views (" +
           field_of(e) + ")";
}

// The rows that measured only part of what they were given, or "" if none.
static std::string partial_rows(const Evaluation& e, bool with_poses, size_t heldout_views)
{
    std::vector<std::pair<std::string, const ErrorStats*>> rows = {
        {"true corners", &e.true_pose_px}, {"directions within 85 deg", &e.directions_85deg_px}};
    if (with_poses) {
        rows.push_back({"reprojection", &e.reprojection_px});
        rows.push_back({"chart poses", &e.rotation_deg});
    }
    if (heldout_views) rows.push_back({"held-out views", &e.heldout_refit_px});
    for (const DepthStats& d : e.prediction) rows.push_back({depth_label(d), &d.error_px});
    std::string out = curve_cut(e) || e.distortion_curve_px.partial() ? "distortion curve" : "";
    for (const auto& r : rows)
        if (r.second->partial()) out += (out.empty() ? "" : ", ") + r.first;
    return out;
}

static json evaluation_json(const Evaluation& e, bool with_poses, size_t heldout_views, const std::string& partial)
{
    json out = {{"principal_point_px", e.principal_point_px},
                {"distortion_curve_px", stats_json(e.distortion_curve_px)},
                {"true_pose_px", stats_json(e.true_pose_px)}};
    out["distortion_curve_px"]["to_deg"] = e.curve_to_deg;
    out["distortion_curve_px"]["true_field_deg"] = e.truth_field_deg;
    if (with_poses) {
        out["reprojection_px"] = stats_json(e.reprojection_px);
        out["chart_rotation_deg"] = stats_json(e.rotation_deg);
        out["chart_translation_mm"] = stats_json(e.translation_mm);
    }
    json pred = json::object();
    for (const auto& d : e.prediction) pred[d.depth] = stats_json(d.error_px);
    out["prediction_px"] = pred;
    out["directions_85deg_px"] = stats_json(e.directions_85deg_px);
    if (heldout_views) {
        out["heldout_refit_px"] = stats_json(e.heldout_refit_px);
        out["heldout_refit_px"]["views"] = heldout_views;
        out["heldout_refit_px"]["views_posed"] = e.heldout_posed;
        out["heldout_refit_truth_px"] = stats_json(e.heldout_refit_truth_px);
        out["heldout_refit_truth_px"]["views_posed"] = e.heldout_truth_posed;
    }
    out["partial"] = partial.empty() ? json(nullptr) : json(partial);
    return out;
}

int cmd_eval(const Args& a)
{
    if (a.has("rig") || a.has("test") || a.has("neighbours") || a.has("plot")) return cmd_eval_rig(a);
    if (a.positional.size() != 1 || !a.has("truth"))
        throw std::invalid_argument("eval: CAM.axc and --truth DIR expected");
    const axc_params p = read_camera(a.positional[0]);
    const std::string dir = a.get("truth");
    const Truth truth = read_truth(dir);
    const Observations obs = read_observations(dir + "/observations.json");
    std::vector<Pose> poses;
    std::vector<bool> used;
    if (a.has("report")) match_poses(a.get("report"), report_poses(a.get("report")), truth, dir, poses, used);
    const bool with_poses = a.has("report");
    const size_t heldout = truth.heldout_views.size();
    const Evaluation e = evaluate(p, truth, obs, poses, &used);
    print_evaluation(e, with_poses, heldout);
    if (measured_nothing(e, with_poses)) throw std::runtime_error(nothing_measured(e, with_poses, dir));
    const std::string partial = partial_rows(e, with_poses, heldout);
    if (a.has("json"))
        write_text_atomic(a.get("json"), evaluation_json(e, with_poses, heldout, partial).dump(2) + "\n");
    if (!partial.empty())
        std::fprintf(stderr,
                     "eval: warning: partial measurement: not every point or view could be measured for: %s "
                     "(the camera's %s); the counts are in parentheses\n",
                     partial.c_str(), field_of(e).c_str());
    return 0;
}

const Command synth_command = {"synth", synth_help, cmd_synth, {},
                               {"blur", "board", "dense", "distance", "image-noise", "jpeg", "lens", "motion-blur", "noise",
                                "output", "patterns", "render", "rig", "seed", "square", "test-sets", "tilt",
                                "views"}};
const Command eval_command = {"eval", eval_help, cmd_eval, {}, {"json", "neighbours", "plot", "report", "rig", "test", "truth"}};

}  // namespace axcam::cli
