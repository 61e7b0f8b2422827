// cmd_calibrate.cpp — from images or observations to a calibration: axcam detect, calibrate (with --compare) and report.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

#include "calib/calibrate.hpp"
#include "calib/compare.hpp"
#include "calib/dropped_corners.hpp"
#include "calib/model_selection.hpp"
#include "calib/model_selection_table.hpp"
#include "calib/result_gate.hpp"
#include "core/format.hpp"
#include "io/json_io.hpp"
#include "report/report.hpp"
#include "vision/board.hpp"
#include "vision/detect.hpp"

#include "cli/cli.hpp"

namespace axcam::cli {

const char* const calibrate_help =
    "usage: axcam calibrate (OBS.json | --images DIR --board SPEC) [--model ocam|central|noncentral]\n"
    "         [--dist-order K] [--shift-order M] [--sensor affine|homography]\n"
    "         [--cost reprojection|spatial] [--loss none|huber:S|cauchy:S] [--outliers PX|none]\n"
    "         [--method tezaur|hb|rcc] [--centre image|search|U,V] [--linear-only]\n"
    "         -o CAM.axc [--report REPORT.json] [--report-dir DIR] [--compare [--folds N]] [--force]\n"
    "       axcam calibrate --rig (OBS_0.json OBS_1.json ... | SESSION_DIR) [--rig-frame K]\n"
    "         [the model options above] -o OUTDIR [--force]\n"
    "  Linear initialisation (Tezaur et al. 4.1) and Levenberg-Marquardt (Ceres). Without\n"
    "  --model, --dist-order, --shift-order or --linear-only the model is chosen by the data:\n"
    "  candidates (central / non-central, 4-8 distortion terms, 0 or 2 shift terms, affine or\n"
    "  homography sensor, Scaramuzza's) scored by 5-fold leave-views-out cross-validation (poses\n"
    "  of the left-out views re-fitted), the one with the fewest parameters whose held-out RMS\n"
    "  is within one standard error of the lowest; the ranking is printed and kept in --report\n"
    "  and --report-dir (docs/calibration.md, \"Model choice\"); --sensor alone restricts the\n"
    "  candidates to that sensor, --folds N sets the folds. Fewer than N + 2 views: the default\n"
    "  model below. Prints the\n"
    "  RMS and the projection uncertainty: the pixel error (1 sigma) that the corners' noise\n"
    "  leaves in projecting points at 0.3 m, 1 m and infinity (docs/calibration.md)\n"
    "  A failed calibration is not written (exit 1, the reasons printed): an RMS far above the\n"
    "  corners' noise level (estimated from the corners alone), a principal point outside the\n"
    "  image, a distortion function that turns back inside the data, or a valid radius smaller\n"
    "  than the data's extent (docs/calibration.md, \"The result gate\")\n"
    "  --force       write it anyway: the reasons become warnings (and the report's \"warnings\")\n"
    "  --rig         the cameras of a rig together (docs/rig.md): views of the same name in two\n"
    "                cameras' files are one chart placement (a set); each camera is calibrated\n"
    "                alone, then all jointly with one pose per camera and per set; SESSION_DIR holds\n"
    "                cam0/observations.json, cam1/... (a capture session, axcam synth --rig). Writes\n"
    "                OUTDIR/cam<k>.axc (with the camera's pose in the rig), rig.json, rig_report.json;\n"
    "                the result gate judges each camera\n"
    "  --rig-frame K the camera whose frame is the rig frame (0)\n"
    "  --method      the linear start: tezaur (default), hb (Tardif et al.'s homography-based\n"
    "                calibration, docs/hb-calibration.md) or rcc (their right-cone constraint,\n"
    "                central, dense input only, docs/rcc-calibration.md); dense correspondences\n"
    "                (axcam decode) are read like corners\n"
    "  --centre image|search|U,V  distortion centre of the linear start: the image centre\n"
    "                (default), searched (docs/distortion-centre.md) or given in px\n"
    "  --linear-only the linear start is the result (no Levenberg-Marquardt)\n"
    "  --model       forces one model: noncentral (with --dist-order/--shift-order alone too):\n"
    "                even distortion + viewpoint shift; central: even distortion;\n"
    "                ocam: Scaramuzza/Matlab f0+f2r^2+f3r^3+f4r^4\n"
    "  --dist-order  number of even distortion terms f0, f2, ... (6)\n"
    "  --shift-order number of viewpoint-shift terms g2, g4, ... (2; 0 for central)\n"
    "  --sensor      homography (Tezaur eq. 5; the forced model's default) or affine\n"
    "  --outliers PX|none  gross corner errors are found and dropped by default (a robust scale of\n"
    "                the residuals, docs/calibration.md \"Gross errors\"); PX: drop corners with a\n"
    "                residual above PX pixels instead; none (or 0): drop no corner\n"
    "  --images DIR --board SPEC  detect the chart in DIR's images first (as axcam detect);\n"
    "                the observations go to DIR/observations.json unless --observations FILE;\n"
    "                -j N: N images at once (default: all cores)\n"
    "                --detector axcam|opencv as for axcam detect\n"
    "  --report-dir DIR  also write the report (as axcam report: pictures, report.json)\n"
    "  --compare [--folds N]  fit Scaramuzza's, central 6, non-central 4+2 and 6+2 rows and\n"
    "                cross-validate them (leave views out, N = 5 folds); -o then writes the row\n"
    "                with the lowest held-out error; --reference CAM.axc adds a camera calibrated\n"
    "                elsewhere (poses re-fitted) to the table\n";

const char* const detect_help =
    "usage: axcam detect IMAGES... --board SPEC -o OBS.json [--status STATUS.json] [-j N]\n"
    "         [--detector axcam|opencv]\n"
    "  Finds the chart's corners (sub-pixel) in each image and writes the observations\n"
    "  that axcam calibrate reads. SPEC: checkerboard:COLSxROWS:SQUARE (whole boards only)\n"
    "  or charuco:COLSxROWS:SQUARE[:MARKER[:DICT]] (partial boards too); COLSxROWS counts\n"
    "  inner corners, lengths in metres. aprilgrid:COLSxROWS:TAG:SPACING is Kalibr's\n"
    "  AprilGrid (partial boards too): COLSxROWS AprilTag 36h11 tags of edge TAG, SPACING\n"
    "  the gap between tags / TAG, as tagCols, tagRows, tagSize, tagSpacing in Kalibr's\n"
    "  target yaml (e.g. aprilgrid:6x6:0.088:0.3). Each image gets a status; unusable\n"
    "  images are reported and skipped (docs/detection.md), among them images of another\n"
    "  size than most (a session is one camera). -j N (--jobs N): N images searched at\n"
    "  once, 1..1024 (default: all cores); the output is the same for every N.\n"
    "  --detector    plain checkerboards: axcam (default; saddle points and a grid grown along\n"
    "                the lines, made for strong distortion) or opencv (findChessboardCornersSB)\n";

static json status_json(const std::vector<ImageStatus>& status)
{
    json out = json::array();
    for (const auto& s : status)
        out.push_back({{"image", s.image}, {"used", s.used}, {"corners", s.corners}, {"reason", s.reason}});
    return out;
}

// Detects, prints one line per image, stages OBS.json (and the statuses) in
// outputs; *summary: "detect: N of M images used", for the caller to print
// with "-> OBS.json" once the file is written.
static Observations detect_and_write(const std::vector<std::string>& images, const std::string& board_spec,
                                     const std::string& obs_path, const std::string& status_path,
                                     OutputSet& outputs, std::string* summary, const DetectOptions& o)
{
    const BoardSpec board = parse_board(board_spec);
    const Detection d = detect_images(images, board, o);
    size_t used = 0;
    for (const auto& s : d.status) {
        std::printf("detect: %-40s %s\n", s.image.c_str(),
                    s.used ? (std::to_string(s.corners) + " corners").c_str() : ("skipped: " + s.reason).c_str());
        used += s.used;
    }
    if (!used)
        throw std::runtime_error("the board was found in none of the " + std::to_string(images.size()) +
                                 " image(s); " + obs_path + " not written");
    outputs.add(obs_path, observations_text(d.observations));
    if (!status_path.empty()) outputs.add(status_path, status_json(d.status).dump(2) + "\n");
    *summary = "detect: " + std::to_string(used) + " of " + std::to_string(images.size()) + " images used";
    return d.observations;
}

// -j N (--jobs N): images detected at once; 0 (not given): all cores.
static int jobs(const Args& a)
{
    if (!a.has("jobs")) return 0;
    try {
        return integer(a, "jobs", 0, 1, 1024);
    } catch (const std::invalid_argument&) {
        throw std::invalid_argument("-j (--jobs) expects a whole number of images at once in [1, 1024], got '" +
                                    a.get("jobs") + "'");
    }
}

// --detector and -j: checked before any image is read (usage errors, exit 2).
static DetectOptions detect_options(const Args& a)
{
    DetectOptions o;
    try {
        o.detector = parse_detector(a.get("detector", "axcam"));
    } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(std::string("--detector: ") + e.what());
    }
    o.threads = jobs(a);
    return o;
}

int cmd_detect(const Args& a)
{
    if (a.positional.empty()) throw std::invalid_argument("detect: give the images");
    if (!a.has("board")) throw std::invalid_argument("detect: --board SPEC is required");
    if (!a.has("output")) throw std::invalid_argument("detect: -o OBS.json is required");
    refuse_same_outputs(a, {"output", "status"});
    const DetectOptions o = detect_options(a);
    OutputSet outputs;
    std::string summary;
    detect_and_write(a.positional, a.get("board"), a.get("output"), a.get("status", ""), outputs, &summary, o);
    outputs.commit();
    std::printf("%s -> %s\n", summary.c_str(), a.get("output").c_str());
    return 0;
}

const char* const report_help =
    "usage: axcam report CAM.axc OBS.json -o DIR\n"
    "  Pictures and numbers of a calibration (docs/report.md): residual vectors, residual\n"
    "  histogram, coverage of the image circle, f(rho) and incidence angle, viewpoint shift,\n"
    "  per-view RMS (PNG), report.json and summary.txt with the problems it sees.\n"
    "  Each view's pose is re-fitted for the camera; views it cannot pose are flagged, and\n"
    "  if it poses none (or projects none of their corners) nothing is written, exit 1.\n";

// The summary as summary.txt has it; its model search table is left out
// when calibrate has printed it already (table_printed).
static void print_report(const ReportResult& r, const std::string& dir, bool table_printed = false)
{
    const size_t table = table_printed ? r.summary.find("\nmodel search:\n") : std::string::npos;
    std::printf("%s", table == std::string::npos ? r.summary.c_str() : r.summary.substr(0, table + 1).c_str());
    std::printf("report: %zu files -> %s\n", r.files.size(), dir.c_str());
}

int cmd_report(const Args& a)
{
    if (a.positional.size() != 2) throw std::invalid_argument("report: CAM.axc OBS.json expected");
    if (!a.has("output")) throw std::invalid_argument("report: -o DIR is required");
    const axc_params p = read_camera(a.positional[0]);
    const Observations obs = read_observations(a.positional[1]);
    ReportInput in;
    in.camera = &p;
    in.observations = &obs;
    OutputSet outputs;
    const ReportResult report = write_report(in, a.get("output"), outputs);
    outputs.commit();
    print_report(report, a.get("output"));
    return 0;
}

// Image files of a folder, sorted by name.
static std::vector<std::string> images_in(const std::string& dir)
{
    std::vector<std::string> out;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
        std::string ext = e.path().extension().string();
        for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
        if (e.is_regular_file() && (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" ||
                                    ext == ".tif" || ext == ".tiff" || ext == ".pgm"))
            out.push_back(e.path().string());
    }
    if (ec) throw std::runtime_error(dir + ": cannot list the folder: " + ec.message());
    std::sort(out.begin(), out.end());
    if (out.empty()) throw std::runtime_error(dir + ": no image files (png, jpg, bmp, tif, pgm)");
    return out;
}

// The result gate (calib/result_gate.hpp), between the fit and any file: a
// calibration that fails it is an error (the fit's warnings and each reason
// printed first), unless --force: then its reasons are added to r's warnings
// and returned.
static std::vector<std::string> gate(const Args& a, const Observations& obs, const CalibrationOptions& o,
                                     CalibrationResult& r)
{
    const GateVerdict v =
        judge_calibration(r.params, used_observations(obs, r, o.outlier_px), r.rms_px, gate_limits(o));
    if (v.noise.estimated())
        std::printf("calibrate: corners' noise level %.3f px (from the corners alone, %zu local fits), "
                    "RMS %.1f times it\n", v.noise.sigma_px, v.noise.fits, r.rms_px / v.noise.sigma_px);
    std::fflush(stdout);
    for (const auto& n : v.notes) std::fprintf(stderr, "calibrate: note: %s\n", n.c_str());
    if (v.passed()) return {};
    if (a.has("force")) {
        r.warnings.insert(r.warnings.end(), v.reasons.begin(), v.reasons.end());
        return v.reasons;
    }
    for (const auto& w : r.warnings) std::fprintf(stderr, "calibrate: warning: %s\n", w.c_str());
    for (const auto& why : v.reasons) std::fprintf(stderr, "calibrate: failed: %s\n", why.c_str());
    throw std::runtime_error("the calibration failed the result gate and is not written (docs/calibration.md); "
                             "use --force to write it anyway");
}

// Stages the --report table and the -o camera in outputs.
static void cmd_compare(const Args& a, const Observations& obs, SensorKind sensor, OutputSet& outputs)
{
    const int folds = integer(a, "folds", 5, 2, 1000);
    const auto rows = default_model_rows(sensor);
    auto results = compare_models(obs, rows, folds);
    if (a.has("reference")) {
        const axc_params ref = read_camera(a.get("reference"));
        results.push_back(fixed_camera_row(obs, ref, "reference " + std::filesystem::path(a.get("reference")).filename().string()));
    }
    std::printf("%-24s %6s %12s %16s %9s\n", "model", "params", "fit RMS px", "held-out RMS px", "+- SE");
    json table = json::array();
    int best = -1;
    for (size_t i = 0; i < results.size(); ++i) {
        const auto& r = results[i];
        if (!r.error.empty()) {
            std::printf("%-24s  failed: %s\n", r.label.c_str(), r.error.c_str());
            table.push_back({{"model", r.label}, {"error", r.error}});
            continue;
        }
        std::printf("%-24s %6d %12.4f %16.4f %9.4f%s\n", r.label.c_str(), r.parameters, r.fit_rms_px,
                    r.heldout_rms_px, r.heldout_se_px,
                    r.folds_failed ? ("  (" + std::to_string(r.folds_failed) + " folds failed)").c_str() : "");
        table.push_back({{"model", r.label},
                         {"parameters", r.parameters},
                         {"fit_rms_px", r.fit_rms_px},
                         {"heldout_rms_px", r.heldout_rms_px},
                         {"heldout_se_px", r.heldout_se_px},
                         {"heldout_corners", r.heldout_corners},
                         {"folds_failed", r.folds_failed}});
        if (i < rows.size() && std::isfinite(r.heldout_rms_px) &&
            (best < 0 || r.heldout_rms_px < results[best].heldout_rms_px))
            best = int(i);  // the reference row is compared, never chosen
    }
    std::printf("(%d-fold leave-views-out cross-validation: each view predicted by the model fitted to the "
                "others, its pose re-fitted)\n", folds);
    if (a.has("report")) outputs.add(a.get("report"), json{{"folds", folds}, {"rows", table}}.dump(2) + "\n");
    if (best < 0) throw std::runtime_error("compare: no model could be fitted");
    std::printf("lowest held-out error: %s\n", results[best].label.c_str());
    if (a.has("output")) {
        CalibrationResult r = calibrate(obs, rows[best].options);
        for (const auto& w : gate(a, obs, rows[best].options, r))
            std::fprintf(stderr, "calibrate: warning: %s\n", w.c_str());
        write_camera(outputs, r.params, a.get("output"));
        std::printf("calibrate: %s -> %s\n", results[best].label.c_str(), a.get("output").c_str());
    }
}

// The observations: OBS.json, or detected in --images DIR (and staged in outputs).
static Observations observations_for(const Args& a, OutputSet& outputs)
{
    if (!a.has("images")) {
        if (a.positional.size() != 1) throw std::invalid_argument("calibrate: one OBS.json expected");
        return read_observations(a.positional[0]);
    }
    if (!a.positional.empty()) throw std::invalid_argument("calibrate: give OBS.json or --images, not both");
    if (!a.has("board")) throw std::invalid_argument("calibrate: --images needs --board SPEC");
    const DetectOptions o = detect_options(a);
    const std::string dir = a.get("images");
    const std::string obs_path = a.get("observations", (std::filesystem::path(dir) / "observations.json").string());
    std::string summary;
    Observations obs = detect_and_write(images_in(dir), a.get("board"), obs_path, "", outputs, &summary, o);
    std::printf("%s (%s is written with the calibration)\n", summary.c_str(), obs_path.c_str());
    return obs;
}

// --loss none|huber[:S]|cauchy[:S]: the loss and its scale S (px).
static void set_loss(const std::string& spec, CalibrationOptions& o)
{
    const size_t colon = spec.find(':');
    const std::string name = spec.substr(0, colon);
    if (!parse(name, &o.loss))
        throw std::invalid_argument("--loss must be " + accepted_names<LossKind>() + ", not '" + name + "'");
    if (colon == std::string::npos) return;
    if (rejected(number_rejection(spec.substr(colon + 1), &o.loss_scale)) || !(o.loss_scale > 0))
        throw std::invalid_argument("--loss " + spec + ": the scale must be a positive number");
}

// --centre image|search|U,V: U and V each a finite number of pixels.
static void set_centre(const std::string& spec, CalibrationOptions& o)
{
    if (spec == "image") return;
    if (spec == "search") {
        o.search_centre = true;
        return;
    }
    const size_t comma = spec.find(',');
    if (comma == std::string::npos) throw std::invalid_argument("--centre: image, search or U,V (px), not '" + spec + "'");
    const Rejection u = number_rejection(spec.substr(0, comma), &o.centre[0]);
    const Rejection v = number_rejection(spec.substr(comma + 1), &o.centre[1]);
    if (rejected(u) || rejected(v))
        throw std::invalid_argument("--centre " + spec + ": " + (rejected(u) ? u : v) + " (U,V in px)");
}

CalibrationOptions calibration_options(const Args& a)
{
    CalibrationOptions o;
    o.model = kind_option(a, "model", o.model);
    o.dist_params = integer(a, "dist-order", o.dist_params, 1, AXC_POLY_MAX_DEGREE / 2 + 1);
    o.shift_params =
        integer(a, "shift-order", o.model == ModelKind::noncentral ? o.shift_params : 0, 0, AXC_POLY_MAX_DEGREE / 2);
    o.sensor = kind_option(a, "sensor", o.model == ModelKind::ocam ? SensorKind::affine : o.sensor);
    o.cost = kind_option(a, "cost", o.cost);
    set_loss(a.get("loss", "none"), o);
    o.drop_gross_errors = !a.has("outliers");  // not given: gross errors found and dropped
    o.outlier_px = a.get("outliers") == "none" ? 0 : a.number("outliers", 0);
    if (o.outlier_px < 0)
        throw std::invalid_argument("--outliers expects a residual in pixels > 0, or none (or 0): no corner dropped");
    o.progress = isatty(2);
    o.init = kind_option(a, "method", o.init);
    set_centre(a.get("centre", "image"), o);
    o.refine = !a.has("linear-only");
    return o;
}

// Neither --model, --dist-order, --shift-order nor --linear-only: the data choose the model.
static bool model_given(const Args& a)
{
    return a.has("model") || a.has("dist-order") || a.has("shift-order") || a.has("linear-only");
}

// The model search (docs/calibration.md, "Model choice"), its table printed:
// o becomes the chosen candidate's options, started from its all-views fit
// (*warm). False (and o untouched) for too few views to cross-validate.
static bool choose_model(const Args& a, const Observations& obs, CalibrationOptions& o, ModelSelection& m,
                         WarmStart& warm)
{
    SelectionOptions so;
    so.folds = integer(a, "folds", so.folds, 2, 1000);
    so.base = o;
    so.restrict_sensor = a.has("sensor");
    if ((int)obs.views.size() < so.folds + 2) {
        std::printf("calibrate: %zu views are too few to choose the model by %d-fold cross-validation (at least "
                    "%d); the default %s %d+%d %s\n", obs.views.size(), so.folds, so.folds + 2, to_string(o.model),
                    o.dist_params, o.shift_params, to_string(o.sensor));
        return false;
    }
    m = select_model(obs, so);
    std::printf("calibrate: the model chosen by the data:\n%s", selection_table(m).c_str());
    std::fflush(stdout);
    o = chosen_options(m, o, &warm);
    return true;
}

// --report REPORT.json: the options, the fit, each view and parameter (and
// the model search's table, if it ran).
static void write_calibration_json(OutputSet& outputs, const std::string& path, const Observations& obs,
                                   const CalibrationOptions& o, const CalibrationResult& r,
                                   const ModelSelection* selection)
{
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
    const json report = {{"model", to_string(o.model)},
                         {"method", to_string(o.init)},
                         {"refined", o.refine},
                         {"linear_centre", {r.linear_centre[0], r.linear_centre[1]}},
                         {"centre_search_seconds", r.centre_search_seconds},
                         {"rms_px", r.rms_px},
                         {"iterations", r.iterations},
                         {"seconds", r.seconds},
                         {"views", views},
                         {"parameters", params},
                         {"projection_uncertainty", projection_uncertainty_json(r.projection_uncertainty)},
                         {"dropped_corners", dropped_corners_json(obs, r)},
                         {"warnings", r.warnings}};
    json out = report;
    if (selection) out["model_selection"] = selection_json(*selection);
    outputs.add(path, out.dump(2) + "\n");
}

// The calibration's report (as axcam report, with its poses), staged in outputs.
static ReportResult stage_report(const Observations& obs, const CalibrationResult& r, const std::string& dir,
                                 OutputSet& outputs, const ModelSelection* selection)
{
    ReportInput in;
    in.model_selection = selection;
    in.camera = &r.params;
    in.observations = &obs;
    in.result = &r;
    in.poses = r.poses;
    return write_report(in, dir, outputs);
}

int cmd_calibrate(const Args& a)
{
    if (a.has("jobs") && !a.has("images")) throw std::invalid_argument("calibrate: -j applies to --images only");
    if (a.has("rig")) return cmd_calibrate_rig(a);
    refuse_same_outputs(a, {"output", "report", "observations"});
    OutputSet outputs;  // every file lands at the end, or none
    const Observations obs = observations_for(a, outputs);
    if (a.has("compare")) {
        cmd_compare(a, obs, kind_option(a, "sensor", SensorKind::homography), outputs);
        outputs.commit();
        return 0;
    }
    if (!a.has("output")) throw std::invalid_argument("calibrate: -o CAM.axc is required");
    CalibrationOptions o = calibration_options(a);
    ModelSelection m;
    WarmStart warm;
    const bool searched = !model_given(a) && choose_model(a, obs, o, m, warm);
    const ModelSelection* selection = searched ? &m : nullptr;
    CalibrationResult r = calibrate(obs, o);
    gate(a, obs, o, r);
    for (const auto& w : r.warnings) std::fprintf(stderr, "calibrate: warning: %s\n", w.c_str());
    write_camera(outputs, r.params, a.get("output"));
    if (a.has("report")) write_calibration_json(outputs, a.get("report"), obs, o, r, selection);
    ReportResult report;
    if (a.has("report-dir")) report = stage_report(obs, r, a.get("report-dir"), outputs, selection);
    outputs.commit();
    const std::string model = searched ? m.table[m.chosen].label : to_string(o.model);
    std::printf("calibrate: %s, RMS %.4f px, %d iterations, %.2f s%s -> %s\n", model.c_str(), r.rms_px,
                r.iterations, r.seconds, searched ? fmt(" (model search %.1f s)", m.seconds).c_str() : "",
                a.get("output").c_str());
    if (dropped_count(r)) std::printf("calibrate: %s\n", dropped_summary(obs, r).c_str());
    if (!r.projection_uncertainty.empty())
        std::printf("calibrate: projection uncertainty (1 sigma, from the corners' noise): %s\n",
                    format_uncertainty(r.projection_uncertainty).c_str());
    if (a.has("report-dir")) print_report(report, a.get("report-dir"), searched);
    return 0;
}

const Command detect_command = {"detect", detect_help, cmd_detect, {}, {"board", "detector", "jobs", "output", "status"}};
const Command calibrate_command = {"calibrate", calibrate_help, cmd_calibrate, {"compare", "force", "linear-only", "rig"},
                                   {"board", "centre", "cost", "detector", "dist-order", "folds", "images", "jobs", "loss", "method",
                                    "model", "observations", "outliers", "output", "reference", "report",
                                    "report-dir", "rig-frame", "sensor", "shift-order"}};
const Command report_command = {"report", report_help, cmd_report, {}, {"output"}};

}  // namespace axcam::cli
