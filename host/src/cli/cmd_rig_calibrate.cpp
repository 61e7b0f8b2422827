// cmd_rig_calibrate.cpp — axcam calibrate --rig: the cameras of a rig
// calibrated together (calib/rig_calibration.hpp); writes OUTDIR/cam<k>.axc
// (each with its pose camera -> rig), OUTDIR/rig.json and
// OUTDIR/rig_report.json, all or none.
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "calib/result_gate.hpp"
#include "calib/rig_calibration.hpp"
#include "core/rig.hpp"
#include "io/json_io.hpp"
#include "io/rig_files.hpp"
#include "report/plot.hpp"
#include "report/rig_figures.hpp"

#include "cli/cli.hpp"

namespace axcam::cli {

namespace fs = std::filesystem;

namespace {

// The observations files: each camera's, or those of a folder that holds one
// per camera (DIR/cam0/observations.json, ...: a capture session, a
// synthetic rig).
std::vector<std::string> observation_files(const Args& a)
{
    const auto& p = a.positional;
    if (p.size() == 1 && fs::is_directory(p[0])) {
        std::vector<std::string> files;
        for (int k = 0;; ++k) {
            const fs::path f = fs::path(p[0]) / ("cam" + std::to_string(k)) / "observations.json";
            if (!fs::exists(f)) break;
            files.push_back(f.string());
        }
        if (files.size() < 2)
            throw std::runtime_error(p[0] + ": not a rig's session folder: it holds " +
                                     std::to_string(files.size()) +
                                     " per-camera observations (cam0/observations.json, cam1/..., two or more needed)");
        return files;
    }
    if (p.size() < 2)
        throw std::invalid_argument("calibrate --rig: give each camera's observations (OBS_0.json OBS_1.json ...), "
                                    "or one session folder with cam0/observations.json, cam1/...");
    return p;
}

void refuse_single_camera_options(const Args& a)
{
    for (const char* key : {"compare", "images", "observations", "report", "report-dir", "reference", "folds"})
        if (a.has(key))
            throw std::invalid_argument(std::string("calibrate --rig: --") + key + " is for one camera only");
    if (!a.has("output")) throw std::invalid_argument("calibrate --rig: -o OUTDIR is required");
}

// The result gate (calib/result_gate.hpp) on each camera's fit in the array;
// a failure is an error naming the camera unless --force (then a warning).
void gate_cameras(const Args& a, const std::vector<Observations>& obs, const CalibrationOptions& o, RigResult& r)
{
    bool failed = false;
    for (size_t k = 0; k < r.cameras.size(); ++k) {
        RigCameraResult& c = r.cameras[k];
        const GateVerdict v = judge_calibration(c.array.params, used_observations(obs[k], c.array, o.outlier_px),
                                                c.array.rms_px, gate_limits(o));
        const std::string who = "camera " + std::to_string(k) + " (" + c.file + ")";
        for (const auto& n : v.notes) std::fprintf(stderr, "calibrate: note: %s: %s\n", who.c_str(), n.c_str());
        for (const auto& why : v.reasons) {
            std::fprintf(stderr, "calibrate: %s: %s: %s\n", a.has("force") ? "warning" : "failed", who.c_str(),
                         why.c_str());
            r.warnings.push_back(who + ": " + why);
        }
        failed = failed || !v.passed();
    }
    if (failed && !a.has("force"))
        throw std::runtime_error("the rig's calibration failed the result gate and is not written "
                                 "(docs/calibration.md); use --force to write it anyway");
}

nlohmann::json triple(const double v[3]) { return {v[0], v[1], v[2]}; }

// The rotation of pose as an angle-axis vector, degrees.
void angle_axis_deg(const Pose& pose, double aa[3])
{
    const Eigen::AngleAxisd r(Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(pose.R.data()));
    for (int i = 0; i < 3; ++i) aa[i] = r.angle() * r.axis()[i] * 180.0 / M_PI;
}

nlohmann::json report_json(const RigResult& r, const CalibrationOptions& o)
{
    using nlohmann::json;
    json cameras = json::array();
    for (size_t k = 0; k < r.cameras.size(); ++k) {
        const RigCameraResult& c = r.cameras[k];
        cameras.push_back({{"name", "cam" + std::to_string(k)},
                           {"observations", c.file},
                           {"views", c.views},
                           {"corners", c.corners},
                           {"mre_alone_px", c.alone.rms_px},
                           {"mre_array_px", c.array.rms_px},
                           {"pose", pose_json(c.pose)},
                           {"rotation_stddev_deg", triple(c.rotation_stddev_deg)},
                           {"translation_stddev_mm", triple(c.translation_stddev_mm)},
                           {"warnings_alone", c.alone.warnings}});
    }
    json sets = json::array();
    for (const RigSetResult& s : r.sets) {
        json j = {{"name", s.name}, {"used", s.used}, {"cameras", s.cameras}};
        if (s.used) j["rms_px"] = s.rms_px;
        sets.push_back(j);
    }
    return {{"format", "axcam rig report"},
            {"version", 1},
            {"model", to_string(o.model)},
            {"rig_frame", r.rig_frame},
            {"cameras", cameras},
            {"sets", sets},
            {"outliers", r.outliers},
            {"solver", {{"iterations", r.iterations}, {"solve_seconds", r.solve_seconds},
                        {"covariance_seconds", r.covariance_seconds}, {"seconds", r.seconds}}},
            {"warnings", r.warnings}};
}

// One line per camera: views, MRE alone and in the array, the pose (angle-axis
// in degrees, translation in mm) and the root-sum-square of its stddevs.
void print_table(const RigResult& r)
{
    std::printf("%-6s %6s %10s %10s  %-28s %7s  %-28s %7s\n", "camera", "views", "MRE alone", "MRE array",
                "rotation deg (angle-axis)", "+-deg", "translation mm", "+-mm");
    for (size_t k = 0; k < r.cameras.size(); ++k) {
        const RigCameraResult& c = r.cameras[k];
        double aa[3];
        angle_axis_deg(c.pose, aa);
        const double* sr = c.rotation_stddev_deg;
        const double* st = c.translation_stddev_mm;
        std::printf("cam%-3zu %6zu %9.4fpx %9.4fpx  (%8.3f, %8.3f, %8.3f) %7.4f  (%8.2f, %8.2f, %8.2f) %7.3f\n", k,
                    c.views, c.alone.rms_px, c.array.rms_px, aa[0], aa[1], aa[2],
                    std::sqrt(sr[0] * sr[0] + sr[1] * sr[1] + sr[2] * sr[2]), 1000 * c.pose.t[0],
                    1000 * c.pose.t[1], 1000 * c.pose.t[2], std::sqrt(st[0] * st[0] + st[1] * st[1] + st[2] * st[2]));
    }
}

// Each used set's chart centre in the rig frame: the mean chart point of its
// corners (in the first camera's view of it) through the set's pose.
std::vector<std::array<double, 3>> chart_centres(const RigResult& r, const std::vector<Observations>& obs)
{
    std::vector<std::array<double, 3>> centres;
    for (const RigSetResult& s : r.sets) {
        if (!s.used) continue;
        double X = 0, Y = 0;
        size_t n = 0;
        for (const Observations& o : obs) {
            for (const View& v : o.views)
                if (v.name == s.name)
                    for (const Corner& c : v.corners) X += c.X, Y += c.Y, ++n;
            if (n) break;
        }
        if (!n) continue;
        double P[3];
        s.pose.chart_to_camera(X / double(n), Y / double(n), P);  // chart -> rig
        centres.push_back({P[0], P[1], P[2]});
    }
    return centres;
}

}  // namespace

int cmd_calibrate_rig(const Args& a)
{
    refuse_single_camera_options(a);
    const std::vector<std::string> files = observation_files(a);
    RigOptions ro;
    ro.calibration = calibration_options(a);
    ro.calibration.progress = false;  // one camera after another: the table says it
    ro.rig_frame = integer(a, "rig-frame", 0, 0, (int)files.size() - 1);
    std::vector<Observations> obs;
    for (const auto& f : files) obs.push_back(read_observations(f));
    RigResult r = calibrate_rig(files, obs, ro);
    gate_cameras(a, obs, ro.calibration, r);
    for (const auto& w : r.warnings) std::fprintf(stderr, "calibrate: warning: %s\n", w.c_str());

    const fs::path dir = a.get("output");
    OutputSet outputs;  // every file lands at the end, or none
    RigDescription rig;
    rig.rig_frame = ro.rig_frame;
    for (size_t k = 0; k < r.cameras.size(); ++k) {
        const std::string name = "cam" + std::to_string(k);
        rig.cameras.push_back({name, name + ".axc"});
        write_camera(outputs, r.cameras[k].array.params, (dir / (name + ".axc")).string());
    }
    rig.neighbours = ring_neighbours((int)r.cameras.size());
    write_rig(outputs, (dir / "rig.json").string(), rig);
    outputs.add((dir / "rig_report.json").string(), report_json(r, ro.calibration).dump(2) + "\n");
    std::vector<Pose> poses;
    for (const RigCameraResult& c : r.cameras) poses.push_back(c.pose);
    plot::save_png(outputs, (dir / "rig_top.png").string(), rig_top_view(poses, chart_centres(r, obs)));
    outputs.commit();
    print_table(r);
    size_t used = 0;
    for (const auto& s : r.sets) used += s.used;
    std::printf("calibrate --rig: %zu cameras, %zu of %zu sets, rig frame cam%d, %d iterations, %.2f s "
                "(joint solve %.2f s, covariance %.2f s) -> %s\n",
                r.cameras.size(), used, r.sets.size(), r.rig_frame, r.iterations, r.seconds, r.solve_seconds,
                r.covariance_seconds, dir.string().c_str());
    return 0;
}

}  // namespace axcam::cli
