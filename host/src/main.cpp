// axcam — the host tool: synthetic sessions, calibration, evaluation, and the
// runtime's model from the command line. `axcam <command> --help` for each.
#include <glog/logging.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "axcam.h"
#include "axcam_map.h"
#include "calibrate.hpp"
#include "eval.hpp"
#include "json_io.hpp"
#include "synth.hpp"
#include "render.hpp"
#include "truth_lens.hpp"
#include "undistort.hpp"

using nlohmann::json;

namespace {

// ---- argument parsing: positional arguments and --name VALUE options -------
struct Args {
    std::vector<std::string> positional;
    std::map<std::string, std::string> options;
    bool has(const std::string& k) const { return options.count(k) != 0; }
    std::string get(const std::string& k, const std::string& def = "") const
    {
        auto it = options.find(k);
        return it == options.end() ? def : it->second;
    }
    double number(const std::string& k, double def) const
    {
        if (!has(k)) return def;
        char* end = nullptr;
        const std::string& s = options.at(k);
        const double v = std::strtod(s.c_str(), &end);
        if (s.empty() || *end || !std::isfinite(v))
            throw std::invalid_argument("--" + k + " expects a number, got '" + s + "'");
        return v;
    }
};

// flags: options that take no value
Args parse(int argc, char** argv, const std::vector<std::string>& flags)
{
    Args a;
    for (int i = 0; i < argc; ++i) {
        std::string s = argv[i];
        if (s.rfind("--", 0) == 0) {
            std::string key = s.substr(2), value = "1";
            const size_t eq = key.find('=');
            if (eq != std::string::npos) {
                value = key.substr(eq + 1);
                key = key.substr(0, eq);
            } else if (std::find(flags.begin(), flags.end(), key) == flags.end()) {
                if (i + 1 >= argc) throw std::invalid_argument("--" + key + " needs a value");
                value = argv[++i];
            }
            a.options[key] = value;
        } else if (s == "-o") {
            if (i + 1 >= argc) throw std::invalid_argument("-o needs a value");
            a.options["output"] = argv[++i];
        } else {
            a.positional.push_back(s);
        }
    }
    return a;
}

axc_params read_camera(const std::string& path)
{
    axc_params p;
    int err = axc_params_read_file(&p, path.c_str());
    if (err) throw std::runtime_error(path + ": " + axc_strerror(err));
    axc_model m;
    err = axc_model_init(&m, &p);
    if (err) throw std::runtime_error(path + ": " + axc_strerror(err));
    return p;
}

void write_camera(const axc_params& p, const std::string& path)
{
    const int err = axc_params_write_file(&p, path.c_str());
    if (err) throw std::runtime_error(path + ": " + axc_strerror(err));
}

json stats_json(const axcam::ErrorStats& s)
{
    return {{"mean", s.mean}, {"max", s.max}, {"p90", s.p90}, {"count", s.count}, {"failed", s.failed}};
}

json pose_json(const axcam::Pose& p) { return {{"R", p.R}, {"t", p.t}}; }

// ---- commands ------------------------------------------------------------------
const char* synth_help =
    "usage: axcam synth [--lens NAME] [--views N] [--noise SIGMA_PX] [--seed S] -o DIR\n"
    "  Simulates chart sessions through a ground-truth lens and writes\n"
    "  DIR/observations.json, DIR/truth.json and DIR/test_points.json.\n"
    "  --lens   fisheye185 (185 deg, 2448x2048, ~10 mm viewpoint shift; default),\n"
    "           fisheye185-central (same, no shift), fullframe16mm\n"
    "  --views  number of chart views (36)    --noise  pixel noise sigma (0.3)\n"
    "  --seed   random seed (1)   --board COLSxROWS inner corners (14x10)   --square M (0.04)\n"
    "  --distance MIN:MAX  camera to board centre, metres (0.3:1)\n"
    "  --tilt DEG          largest board tilt away from the line of sight (60)\n";

int cmd_synth(const Args& a)
{
    axcam::SynthOptions o;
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
    const axcam::SynthResult r = axcam::synthesize(o);
    axcam::write_observations(dir + "/observations.json", r.observations);
    axcam::write_truth(dir, r.truth);
    size_t corners = 0;
    for (const auto& v : r.observations.views) corners += v.corners.size();
    std::printf("synth: %zu views, %zu corners, %zu test points -> %s\n", r.observations.views.size(),
                corners, r.truth.test_points.size(), dir.c_str());
    return 0;
}

const char* calibrate_help =
    "usage: axcam calibrate OBS.json [--model ocam|central|noncentral] [--dist-order K]\n"
    "         [--shift-order M] [--sensor affine|homography] [--cost reprojection|spatial]\n"
    "         [--loss none|huber:S|cauchy:S] [--outliers PX] -o CAM.axc [--report REPORT.json]\n"
    "  Linear initialisation (Tezaur et al. 4.1) and Levenberg-Marquardt (Ceres).\n"
    "  --model       noncentral (default): even distortion + viewpoint shift;\n"
    "                central: even distortion; ocam: Scaramuzza/Matlab f0+f2r^2+f3r^3+f4r^4\n"
    "  --dist-order  number of even distortion terms f0, f2, ... (6)\n"
    "  --shift-order number of viewpoint-shift terms g2, g4, ... (2; 0 for central)\n"
    "  --sensor      homography (default; Tezaur eq. 5) or affine\n"
    "  --outliers PX drop corners with a residual above PX pixels and solve again\n";

int cmd_calibrate(const Args& a)
{
    if (a.positional.size() != 1) throw std::invalid_argument("calibrate: one OBS.json expected");
    if (!a.has("output")) throw std::invalid_argument("calibrate: -o CAM.axc is required");
    axcam::CalibrationOptions o;
    o.model = a.get("model", o.model);
    o.dist_params = static_cast<int>(a.number("dist-order", o.dist_params));
    o.shift_params = static_cast<int>(a.number("shift-order", o.model == "noncentral" ? o.shift_params : 0));
    o.sensor = a.get("sensor", o.model == "ocam" ? "affine" : o.sensor);
    o.cost = a.get("cost", o.cost);
    const std::string loss = a.get("loss", "none");
    o.loss = loss.substr(0, loss.find(':'));
    if (loss.find(':') != std::string::npos) o.loss_scale = std::strtod(loss.c_str() + loss.find(':') + 1, nullptr);
    o.outlier_px = a.number("outliers", 0);
    o.progress = isatty(2);
    const axcam::Observations obs = axcam::read_observations(a.positional[0]);
    const axcam::CalibrationResult r = axcam::calibrate(obs, o);
    write_camera(r.params, a.get("output"));
    for (const auto& w : r.warnings) std::fprintf(stderr, "calibrate: warning: %s\n", w.c_str());
    std::printf("calibrate: %s, RMS %.4f px, %d iterations, %.2f s -> %s\n", o.model.c_str(), r.rms_px,
                r.iterations, r.seconds, a.get("output").c_str());
    if (a.has("report")) {
        json views = json::array();
        for (size_t j = 0; j < obs.views.size(); ++j) {
            json v = {{"name", obs.views[j].name}, {"used", bool(r.view_used[j])}};
            if (r.view_used[j]) {
                v["rms_px"] = r.view_rms_px[j];
                v["pose"] = pose_json(r.poses[j]);
            }
            views.push_back(v);
        }
        json params = json::array();
        for (size_t i = 0; i < r.parameter_names.size(); ++i)
            params.push_back({{"name", r.parameter_names[i]},
                              {"value", r.parameter_values[i]},
                              {"stddev", i < r.parameter_stddev.size() ? r.parameter_stddev[i] : NAN}});
        const json report = {{"model", o.model},   {"rms_px", r.rms_px},     {"iterations", r.iterations},
                             {"seconds", r.seconds}, {"views", views},       {"parameters", params},
                             {"warnings", r.warnings}};
        axcam::write_text_atomic(a.get("report"), report.dump(2) + "\n");
    }
    return 0;
}

const char* eval_help =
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
    const axcam::Truth truth = axcam::read_truth(dir);
    const axcam::Observations obs = axcam::read_observations(dir + "/observations.json");
    std::vector<axcam::Pose> poses;
    if (a.has("report")) {
        std::ifstream in(a.get("report"));
        if (!in) throw std::runtime_error(a.get("report") + ": cannot open");
        const json r = json::parse(in);
        for (const auto& v : r.at("views")) {
            axcam::Pose pose;
            if (v.value("used", false)) {
                pose.R = v.at("pose").at("R").get<std::array<double, 9>>();
                pose.t = v.at("pose").at("t").get<std::array<double, 3>>();
            }
            poses.push_back(pose);
        }
    }
    const axcam::Evaluation e = axcam::evaluate(p, truth, obs, poses);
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
    if (a.has("json")) axcam::write_text_atomic(a.get("json"), out.dump(2) + "\n");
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

const char* project_help =
    "usage: axcam project CAM.axc < points\n"
    "  Reads lines 'X Y Z' (camera frame: x right, y down, z forward, metres) and\n"
    "  prints 'u v', or 'nan nan REASON' for points the model cannot project.\n";

const char* unproject_help =
    "usage: axcam unproject CAM.axc < pixels\n"
    "  Reads lines 'u v' and prints the ray 'ox oy oz dx dy dz' (origin in metres,\n"
    "  unit direction), or six nan and the reason.\n";

axc_model model_of(const std::string& path)
{
    const axc_params p = read_camera(path);
    axc_model m;
    axc_model_init(&m, &p);
    return m;
}

int cmd_project(const Args& a, bool inverse)
{
    if (a.positional.size() != 1) throw std::invalid_argument("one CAM.axc expected");
    const axc_model m = model_of(a.positional[0]);
    std::string line;
    long n = 0;
    while (std::getline(std::cin, line)) {
        ++n;
        std::istringstream in(line);
        double v[3];
        const int want = inverse ? 2 : 3;
        int got = 0;
        while (got < want && in >> v[got]) ++got;
        std::string rest;
        if (got != want || (in >> rest)) {
            std::fprintf(stderr, "line %ld: expected %d numbers\n", n, want);
            std::printf(inverse ? "nan nan nan nan nan nan bad-input\n" : "nan nan bad-input\n");
            continue;
        }
        if (inverse) {
            const float uv[2] = {float(v[0]), float(v[1])};
            float o[3], d[3];
            const int err = axc_unproject(&m, uv, o, d);
            if (err) std::printf("nan nan nan nan nan nan %s\n", axc_strerror(err));
            else std::printf("%.9g %.9g %.9g %.9g %.9g %.9g\n", o[0], o[1], o[2], d[0], d[1], d[2]);
        } else {
            const float P[3] = {float(v[0]), float(v[1]), float(v[2])};
            float uv[2];
            const int err = axc_project(&m, P, uv, nullptr);
            if (err) std::printf("nan nan %s\n", axc_strerror(err));
            else std::printf("%.6f %.6f\n", uv[0], uv[1]);
        }
    }
    return 0;
}

const char* info_help = "usage: axcam info CAM.axc [--json]\n  Prints the model in the file.\n";

json radial_json(const axc_radial_params& r)
{
    if (r.kind == AXC_RADIAL_ZERO) return {{"kind", "zero"}};
    if (r.kind == AXC_RADIAL_TABLE)
        return {{"kind", "table"}, {"table_rho_max", r.table_rho_max},
                {"samples", std::vector<double>(r.value, r.value + r.count)}};
    json c = json::object();
    for (int k = 0; k <= AXC_POLY_MAX_DEGREE; ++k)
        if ((r.power_mask >> k) & 1u) c[std::to_string(k)] = r.value[k];
    return {{"kind", "polynomial"}, {"coefficients_of_t_power", c}};
}

int cmd_info(const Args& a)
{
    if (a.positional.size() != 1) throw std::invalid_argument("info: one CAM.axc expected");
    const axc_params p = read_camera(a.positional[0]);
    axc_model m;
    axc_model_init(&m, &p);
    float s, c;
    axc_field_of_view(&m, &s, &c);
    const char* sensor = p.sensor_kind == AXC_SENSOR_IDENTITY ? "identity"
                         : p.sensor_kind == AXC_SENSOR_AFFINE ? "affine" : "homography";
    const json j = {{"image_width", p.image_width}, {"image_height", p.image_height},
                    {"sensor", {{"kind", sensor}, {"centre", p.centre}, {"stretch", p.stretch},
                                {"projective", p.projective}}},
                    {"rho_ref", p.rho_ref}, {"rho_max", p.rho_max}, {"rho_valid", m.rho_valid},
                    {"field_of_view_deg", 2 * std::atan2(s, c) * 180 / M_PI},
                    {"central", bool(m.central)},
                    {"distortion", radial_json(p.distortion)},
                    {"viewpoint_shift", radial_json(p.viewpoint_shift)}};
    if (a.has("json")) {
        std::printf("%s\n", j.dump(2).c_str());
        return 0;
    }
    std::printf("image %ux%u, sensor %s, centre (%.4f, %.4f) px\n", p.image_width, p.image_height, sensor,
                p.centre[0], p.centre[1]);
    std::printf("stretch [%.6g %.6g; %.6g %.6g], projective (%.6g, %.6g)\n", p.stretch[0], p.stretch[1],
                p.stretch[2], p.stretch[3], p.projective[0], p.projective[1]);
    std::printf("valid radius %.2f px (rho_max %.2f), field of view %.2f deg, %s\n", m.rho_valid, p.rho_max,
                2 * std::atan2(s, c) * 180 / M_PI, m.central ? "central" : "non-central");
    std::printf("distortion f:      %s\n", radial_json(p.distortion).dump().c_str());
    std::printf("viewpoint shift g: %s\n", radial_json(p.viewpoint_shift).dump().c_str());
    return 0;
}

const char* convert_help =
    "usage: axcam convert --from ocamcalib calib_results.txt -o CAM.axc\n"
    "  Imports an OCamCalib calibration exactly (see docs/model.md).\n";

int cmd_convert(const Args& a)
{
    if (a.get("from") != "ocamcalib") throw std::invalid_argument("convert: --from ocamcalib is supported");
    if (a.positional.size() != 1 || !a.has("output"))
        throw std::invalid_argument("convert: calib_results.txt and -o CAM.axc expected");
    std::ifstream in(a.positional[0], std::ios::binary);
    if (!in) throw std::runtime_error(a.positional[0] + ": cannot open");
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    axc_params p;
    const int err = axc_params_from_ocamcalib(&p, text.data(), text.size());
    if (err) throw std::runtime_error(a.positional[0] + ": " + axc_strerror(err));
    write_camera(p, a.get("output"));
    std::printf("convert: %s -> %s\n", a.positional[0].c_str(), a.get("output").c_str());
    return 0;
}

const char* undistort_help =
    "usage: axcam undistort CAM.axc [--view perspective|equirect|cylindrical|fisheye] [--fov DEG]\n"
    "         [--size WxH] [--yaw DEG] [--pitch DEG] [--roll DEG] [--depth D [--depth-shape plane|sphere]]\n"
    "         [--map full|mesh] [--grid G] [--border constant|replicate] [--export-map FILE]\n"
    "         [IMAGES...] [-o DIR]\n"
    "  Views the camera's images through a virtual camera and writes DIR/<name>.png.\n"
    "  --view   perspective (default; --fov 120), equirect (200), cylindrical (200),\n"
    "           fisheye (equidistant, 190); --fov is the horizontal field of view\n"
    "  --size   output size (default: the camera's)   --yaw/--pitch/--roll: view direction\n"
    "  --depth  scene at D metres (a plane facing the view, or --depth-shape sphere); default:\n"
    "           at infinity. Matters for non-central cameras only.\n"
    "  --map    full: 6 bytes per output pixel, 1/32 px (default); mesh: nodes every 2^G px (G = 4)\n"
    "  --export-map FILE  also write the map file (docs/map-file.md) for devices\n";

int cmd_undistort(const Args& a)
{
    if (a.positional.empty()) throw std::invalid_argument("undistort: CAM.axc is required");
    const axc_params p = read_camera(a.positional[0]);
    axc_model camera;
    axc_model_init(&camera, &p);  // read_camera checked it
    axcam::UndistortOptions o;
    const std::string view = a.get("view", "perspective");
    if (view == "perspective") o.view_kind = AXC_VIEW_PERSPECTIVE;
    else if (view == "equirect") o.view_kind = AXC_VIEW_EQUIRECT;
    else if (view == "cylindrical") o.view_kind = AXC_VIEW_CYLINDRICAL;
    else if (view == "fisheye") o.view_kind = AXC_VIEW_FISHEYE;
    else throw std::invalid_argument("--view: unknown view '" + view + "'");
    o.fov_deg = a.number("fov", 0);
    if (a.has("fov") && !(o.fov_deg > 0)) throw std::invalid_argument("--fov must be > 0");
    if (a.has("size") && (std::sscanf(a.get("size").c_str(), "%ux%u", &o.width, &o.height) != 2 || !o.width ||
                          !o.height || o.width > AXC_MAX_IMAGE_SIZE || o.height > AXC_MAX_IMAGE_SIZE))
        throw std::invalid_argument("--size expects WxH, e.g. 1920x1080");
    o.yaw_deg = a.number("yaw", 0);
    o.pitch_deg = a.number("pitch", 0);
    o.roll_deg = a.number("roll", 0);
    if (a.has("depth")) {
        o.depth_m = a.number("depth", 0);
        if (!(o.depth_m > 0)) throw std::invalid_argument("--depth must be > 0 metres");
        const std::string shape = a.get("depth-shape", "plane");
        if (shape == "plane") o.depth_kind = AXC_DEPTH_PLANE;
        else if (shape == "sphere") o.depth_kind = AXC_DEPTH_SPHERE;
        else throw std::invalid_argument("--depth-shape: plane or sphere");
    }
    const std::string map = a.get("map", "full");
    if (map == "full") o.map_kind = AXC_MAP_FULL;
    else if (map == "mesh") o.map_kind = AXC_MAP_MESH;
    else throw std::invalid_argument("--map: full or mesh");
    o.grid_log2 = static_cast<int>(a.number("grid", 4));
    if (o.grid_log2 < 1 || o.grid_log2 > AXC_MAX_GRID_LOG2) throw std::invalid_argument("--grid: 1..8");
    const std::string border = a.get("border", "constant");
    if (border == "constant") o.border = AXC_BORDER_CONSTANT;
    else if (border == "replicate") o.border = AXC_BORDER_REPLICATE;
    else throw std::invalid_argument("--border: constant or replicate");

    const std::vector<std::string> images(a.positional.begin() + 1, a.positional.end());
    if (images.empty() && !a.has("export-map"))
        throw std::invalid_argument("undistort: give images (and -o DIR) or --export-map FILE");
    if (!images.empty() && !a.has("output")) throw std::invalid_argument("undistort: -o DIR is required");

    const axc_view v = axcam::make_view(o, camera);
    axc_map m;
    std::vector<uint32_t> storage;
    axcam::build_map(camera, v, o.map_kind, o.grid_log2, m, storage);
    if (a.has("export-map")) {
        const std::filesystem::path target(a.get("export-map"));
        std::error_code ec;
        if (target.has_parent_path()) std::filesystem::create_directories(target.parent_path(), ec);
        const int err = axc_map_write_file(&m, a.get("export-map").c_str());
        if (err) throw std::runtime_error(a.get("export-map") + ": " + axc_strerror(err));
        std::printf("undistort: map %ux%u (%s) -> %s\n", m.width, m.height, map.c_str(), a.get("export-map").c_str());
    }
    if (!images.empty()) {
        const auto written = axcam::undistort_images(m, images, a.get("output"), o.border);
        std::printf("undistort: %zu of %zu images -> %s\n", written.size(), images.size(), a.get("output").c_str());
        if (written.size() != images.size()) return 1;
    }
    return 0;
}

const char* render_help =
    "usage: axcam render (CAM.axc | --truth DIR) [--square M] [--supersampling N] -o IMAGE.png\n"
    "  Renders a synthetic room (checkerboard walls, floor and ceiling, squares of\n"
    "  M metres, 0.25) through a camera: a model, or the ground-truth lens of an\n"
    "  `axcam synth` session (DIR/truth.json); N x N samples per pixel (3).\n"
    "  A test picture for undistort: the room's edges are straight lines.\n";

int cmd_render(const Args& a)
{
    if (a.positional.size() != (a.has("truth") ? 0u : 1u))
        throw std::invalid_argument("render: give one CAM.axc or --truth DIR");
    if (!a.has("output")) throw std::invalid_argument("render: -o IMAGE.png is required");
    axcam::RoomOptions o;
    o.square_m = a.number("square", o.square_m);
    o.supersampling = static_cast<int>(a.number("supersampling", o.supersampling));
    axcam::Image img;
    if (a.has("truth")) {
        const axcam::Truth truth = axcam::read_truth(a.get("truth"));
        const axcam::TruthModel lens(truth.lens);
        img = axcam::render_room(
            [&lens](const double px[2], double origin[3], double dir[3]) { return lens.unproject(px, origin, dir); },
            uint32_t(truth.lens.image_width), uint32_t(truth.lens.image_height), o);
    } else {
        const axc_params p = read_camera(a.positional[0]);
        axc_model camera;
        axc_model_init(&camera, &p);
        img = axcam::render_room(camera, o);
    }
    axcam::write_png(a.get("output"), img);
    std::printf("render: %ux%u -> %s\n", img.width, img.height, a.get("output").c_str());
    return 0;
}

struct Command {
    const char* name;
    const char* help;
    std::function<int(const Args&)> run;
    std::vector<std::string> flags;
};

}  // namespace

int main(int argc, char** argv)
{
    google::InitGoogleLogging(argv[0]);  // Ceres logs through glog: warnings only, on stderr
    FLAGS_minloglevel = google::GLOG_WARNING;
    FLAGS_logtostderr = true;
    const std::vector<Command> commands = {
        {"synth", synth_help, cmd_synth, {}},
        {"calibrate", calibrate_help, cmd_calibrate, {}},
        {"eval", eval_help, cmd_eval, {}},
        {"project", project_help, [](const Args& a) { return cmd_project(a, false); }, {}},
        {"unproject", unproject_help, [](const Args& a) { return cmd_project(a, true); }, {}},
        {"info", info_help, cmd_info, {"json"}},
        {"convert", convert_help, cmd_convert, {}},
        {"undistort", undistort_help, cmd_undistort, {}},
        {"render", render_help, cmd_render, {}},
    };
    auto usage = [&](FILE* to) {
        std::fprintf(to, "usage: axcam <command> [options]   (axcam <command> --help)\ncommands:");
        for (const auto& c : commands) std::fprintf(to, " %s", c.name);
        std::fprintf(to, "\n");
    };
    if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
        usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    for (const auto& c : commands) {
        if (std::strcmp(argv[1], c.name)) continue;
        for (int i = 2; i < argc; ++i)
            if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) {
                std::fputs(c.help, stdout);
                return 0;
            }
        try {
            std::vector<std::string> flags = c.flags;
            return c.run(parse(argc - 2, argv + 2, flags));
        } catch (const std::invalid_argument& e) {
            std::fprintf(stderr, "axcam %s: %s\n%s", c.name, e.what(), c.help);
            return 2;
        } catch (const std::exception& e) {
            std::fprintf(stderr, "axcam %s: %s\n", c.name, e.what());
            return 1;
        }
    }
    std::fprintf(stderr, "axcam: unknown command '%s'\n", argv[1]);
    usage(stderr);
    return 2;
}
