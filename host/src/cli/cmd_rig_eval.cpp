// cmd_rig_eval.cpp — axcam eval --rig: a calibrated rig judged by the array
// test (docs/rig.md "The array test", "Evaluating a rig"), against the same
// test with the true cameras (the floor) and the true poses when a synthetic
// rig's truth is given.
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/format.hpp"
#include "core/rig.hpp"
#include "core/format.hpp"
#include "io/json_io.hpp"
#include "report/plot.hpp"
#include "report/rig_figures.hpp"
#include "io/rig_files.hpp"
#include "report/rig_eval.hpp"
#include "cli/cli.hpp"

namespace axcam::cli {

namespace {

namespace fs = std::filesystem;

// rig.json and its cameras' parameter files, each with its pose.
struct CalibratedRig {
    std::string path;  // rig.json, or the folder holding it, as given
    RigDescription description;
    std::vector<std::string> files;
    std::vector<axc_params> params;
    std::vector<std::unique_ptr<CalibratedCamera>> cameras;

    std::string name(int k) const { return description.cameras[size_t(k)].name; }
};

// A camera other than the rig frame's without a RIG_POSE, or with another
// index, is not this rig's: its rays would land in its own frame.
void check_pose(const CalibratedRig& rig, size_t k)
{
    const axc_params& p = rig.params[k];
    if (!p.has_pose && int(k) != rig.description.rig_frame)
        throw std::runtime_error(rig.files[k] + ": has no rig pose (no RIG_POSE record): not calibrated as camera " +
                                 std::to_string(k) + " of " + rig.path + " (axcam calibrate --rig writes one)");
    if (p.has_pose && p.rig_index != k)
        throw std::runtime_error(rig.files[k] + ": its rig index is " + std::to_string(p.rig_index) + ", but " +
                                 rig.path + " lists it as camera " + std::to_string(k));
}

CalibratedRig read_calibrated_rig(const std::string& path)
{
    CalibratedRig rig;
    rig.path = path;
    rig.description = read_rig(path);
    for (size_t k = 0; k < rig.description.cameras.size(); ++k) {
        rig.files.push_back(rig_camera_path(path, rig.description.cameras[k]));
        rig.params.push_back(read_camera(rig.files[k]));
        check_pose(rig, k);
        rig.cameras.push_back(std::make_unique<CalibratedCamera>(rig.params[k]));
    }
    return rig;
}

// --neighbours 0-1,1-2,...: whole camera indices of the rig, no pair twice.
std::vector<CameraPair> neighbours_option(const Args& a, const CalibratedRig& rig)
{
    if (!a.has("neighbours")) return rig.description.neighbours;
    const int n = int(rig.params.size());
    std::vector<CameraPair> pairs;
    std::set<CameraPair> seen;
    for (const std::string& f : split_fields(a.get("neighbours"), ',')) {
        std::vector<double> ab;
        const std::string why = "--neighbours: '" + f + "' ";
        if (!split_numbers(f, '-', ab) || ab.size() != 2 || !whole_in(ab[0], 0, n - 1) || !whole_in(ab[1], 0, n - 1))
            throw std::invalid_argument(why + "is not a pair A-B of camera indices 0.." + std::to_string(n - 1));
        const CameraPair p{int(ab[0]), int(ab[1])};
        if (p[0] == p[1]) throw std::invalid_argument(why + "pairs a camera with itself");
        if (!seen.insert({std::min(p[0], p[1]), std::max(p[0], p[1])}).second)
            throw std::invalid_argument(why + "is given twice");
        pairs.push_back(p);
    }
    return pairs;
}

// Test observations of camera k: its images must be the camera's size.
Observations read_test(const std::string& file, const CalibratedRig& rig, size_t k)
{
    Observations o = read_observations(file);
    const axc_params& p = rig.params[k];
    if (o.image_width != int(p.image_width) || o.image_height != int(p.image_height))
        throw std::runtime_error(file + ": its images are " + std::to_string(o.image_width) + "x" +
                                 std::to_string(o.image_height) + " px, " + rig.files[k] + "'s " +
                                 std::to_string(p.image_width) + "x" + std::to_string(p.image_height) +
                                 ": the test observations of another camera?");
    std::map<std::string, size_t> names;  // a view's name is its set: once in a file
    for (size_t i = 0; i < o.views.size(); ++i) {
        const auto seen = names.emplace(o.views[i].name, i);
        if (!seen.second)
            throw std::runtime_error(file + ": views[" + std::to_string(i) + "] has the name of views[" +
                                     std::to_string(seen.first->second) + "], '" + o.views[i].name +
                                     "': a set is one view in each camera");
    }
    return o;
}

// ---- --truth DIR: the synthetic rig --------------------------------------------------

struct RigTruthData {
    std::vector<Pose> poses;                      // camera -> rig, in the rig's camera order
    std::vector<std::unique_ptr<TrueCamera>> cameras;
    std::vector<Observations> test;
};

// The truth's index of each of the rig's cameras: by name, or by order when
// the names differ and the counts agree.
std::vector<size_t> truth_order(const RigTruth& truth, const CalibratedRig& rig, const std::string& dir)
{
    std::vector<size_t> order;
    for (const RigCamera& c : rig.description.cameras)
        for (size_t i = 0; i < truth.cameras.size(); ++i)
            if (truth.cameras[i].name == c.name) order.push_back(i);
    if (order.size() == rig.params.size()) return order;
    if (truth.cameras.size() != rig.params.size())
        throw std::runtime_error(dir + "/rig_truth.json: " + std::to_string(truth.cameras.size()) + " cameras, " +
                                 rig.path + " " + std::to_string(rig.params.size()) + ": not the same rig");
    std::printf("note: the cameras of %s are not named as in %s/rig_truth.json: matched in order\n",
                rig.path.c_str(), dir.c_str());
    order.clear();
    for (size_t i = 0; i < truth.cameras.size(); ++i) order.push_back(i);
    return order;
}

RigTruthData read_truth_of(const std::string& dir, const CalibratedRig& rig)
{
    const RigTruth truth = read_rig_truth(dir);
    RigTruthData t;
    const std::vector<size_t> order = truth_order(truth, rig, dir);
    for (size_t k = 0; k < order.size(); ++k) {
        const NamedPose& c = truth.cameras[order[k]];
        const std::string folder = (fs::path(dir) / c.name).string();
        t.poses.push_back(c.pose);
        t.cameras.push_back(std::make_unique<TrueCamera>(read_truth(folder).lens, c.pose));
        t.test.push_back(read_test((fs::path(folder) / "test_observations.json").string(), rig, k));
    }
    return t;
}

// ---- printing ---------------------------------------------------------------------------

std::string num(const char* f, double x) { return std::isnan(x) ? "n/a" : fmt(f, x); }

// "3 outside a valid radius, 2 nearly parallel rays", or "" when none was lost.
std::string losses(const PredictionErrors& e)
{
    const std::pair<int, const char*> causes[] = {
        {e.unprojected, "outside a camera's valid radius"}, {e.near_parallel, "nearly parallel rays"},
        {e.behind, "behind a camera"}, {e.degenerate, "parallel rays (no closest point)"},
        {e.unprojectable, "not projected by the predicting camera"}};
    std::string out;
    for (const auto& c : causes)
        if (c.first) out += (out.empty() ? "" : ", ") + std::to_string(c.first) + " " + c.second;
    return out;
}

void print_row(const std::string& label, const PredictionErrors& e)
{
    std::printf("%-24s %9s %9s %9s %9s %9s  %d", label.c_str(), num("%.3f", e.px.max).c_str(),
                num("%.3f", e.px.mean).c_str(), num("%.3f", e.px.p90).c_str(),
                num("%.2f", e.under_1px_pct).c_str(), num("%.2f", e.over_5px_pct).c_str(), e.px.count);
    if (e.lost()) std::printf(" (%d lost: %s)", e.lost(), losses(e).c_str());
    std::printf("\n");
}

void print_array_test(const ArrayTest& t, const ArrayTest* floor, const CalibratedRig& rig)
{
    std::printf("array test: %d test sets seen by 3 or more cameras, %d corners detected by 3 or more", t.sets,
                t.corners);
    if (t.corners_without_pair) std::printf(" (%d by no neighbouring pair)", t.corners_without_pair);
    std::printf("\n%-24s %9s %9s %9s %9s %9s  %s\n", "prediction error (px)", "max", "average", "90th pct",
                "under 1 %", "over 5 %", "predictions");
    print_row("calibrated cameras", t.all);
    if (floor) print_row("true cameras (floor)", floor->all);
    std::printf("per neighbouring pair (calibrated cameras):\n");
    for (const PairErrors& p : t.pairs) print_row("  " + rig.name(p.pair[0]) + "-" + rig.name(p.pair[1]), p.errors);
}

void print_poses(const RigPoseErrors& e, const CalibratedRig& rig)
{
    std::printf("camera poses (camera -> rig) against the truth, relative to %s:\n",
                rig.name(rig.description.rig_frame).c_str());
    std::printf("%-24s %14s %16s\n", "", "rotation (deg)", "translation (mm)");
    for (size_t k = 0; k < e.rotation_deg.size(); ++k)
        std::printf("  %-22s %14.4f %16.3f\n", rig.name(int(k)).c_str(), e.rotation_deg[k], e.translation_mm[k]);
    std::printf("  %-22s %14.4f %16.3f\n", "average", e.rotation.mean, e.translation.mean);
    std::printf("  %-22s %14.4f %16.3f\n\n", "max", e.rotation.max, e.translation.max);
}

// ---- --json ------------------------------------------------------------------------------

json prediction_json(const PredictionErrors& e)
{
    json j = stats_json(e.px);
    auto pct = [](double x) { return std::isnan(x) ? json(nullptr) : json(x); };
    j["under_1px_pct"] = pct(e.under_1px_pct);
    j["over_5px_pct"] = pct(e.over_5px_pct);
    j["lost"] = {{"outside_valid_radius", e.unprojected}, {"near_parallel", e.near_parallel},
                 {"behind", e.behind}, {"no_closest_point", e.degenerate}, {"not_projected", e.unprojectable}};
    return j;
}

json rig_json(const ArrayTest& t, const ArrayTest* floor, const RigPoseErrors* poses, const CalibratedRig& rig)
{
    json j = {{"rig", rig.path}, {"sets", t.sets}, {"corners", t.corners},
              {"corners_without_pair", t.corners_without_pair}, {"array_test", prediction_json(t.all)}};
    j["floor"] = floor ? prediction_json(floor->all) : json(nullptr);
    j["pairs"] = json::array();
    for (const PairErrors& p : t.pairs) {
        json e = prediction_json(p.errors);
        e["pair"] = {p.pair[0], p.pair[1]};
        e["cameras"] = {rig.name(p.pair[0]), rig.name(p.pair[1])};
        j["pairs"].push_back(e);
    }
    if (poses) {
        j["poses"] = {{"rotation_deg", stats_json(poses->rotation)}, {"translation_mm", stats_json(poses->translation)},
                      {"cameras", json::array()}};
        for (size_t k = 0; k < poses->rotation_deg.size(); ++k)
            j["poses"]["cameras"].push_back({{"name", rig.name(int(k))}, {"rotation_deg", poses->rotation_deg[k]},
                                             {"translation_mm", poses->translation_mm[k]}});
    }
    j["partial"] = t.all.lost() ? json(std::to_string(t.all.lost()) + " predictions lost: " + losses(t.all))
                                : json(nullptr);
    return j;
}

// ---- what was measured --------------------------------------------------------------------

std::string nothing_measured(const ArrayTest& t, size_t cameras)
{
    const std::string why = "nothing could be measured: ";
    if (!t.sets) return why + "no test set is seen by 3 or more of the " + std::to_string(cameras) + " cameras";
    if (!t.corners) return why + "no chart corner of the " + std::to_string(t.sets) + " test sets is detected by 3 or more cameras";
    if (t.corners_without_pair == t.corners)
        return why + "no neighbouring pair detected any of the " + std::to_string(t.corners) +
               " corners detected by 3 or more cameras";
    return why + "all " + std::to_string(t.all.lost()) + " predictions were lost: " + losses(t.all);
}

void warn_partial(const char* row, const PredictionErrors& e)
{
    if (!e.lost()) return;
    std::fprintf(stderr, "eval: warning: partial measurement: %s: %d of %d predictions lost (%s)\n", row, e.lost(),
                 e.px.given(), losses(e).c_str());
}

// The test observations files of --test: its value and the positional arguments.
std::vector<std::string> test_files(const Args& a, size_t cameras)
{
    std::vector<std::string> files;
    if (a.has("test")) files.push_back(a.get("test"));
    files.insert(files.end(), a.positional.begin(), a.positional.end());
    if (files.size() != cameras)
        throw std::invalid_argument("--test takes one test observations file per camera of the rig: " +
                                    std::to_string(files.size()) + " given, " + a.get("rig") + " has " +
                                    std::to_string(cameras) + " cameras");
    return files;
}

void check_usage(const Args& a)
{
    if (!a.has("rig")) throw std::invalid_argument("--test, --neighbours and --plot go with --rig OUTDIR");
    refuse_same_outputs(a, {"json", "plot"});
    if (a.has("report")) throw std::invalid_argument("--report is for one camera (axcam eval CAM.axc), not with --rig");
    if (a.has("truth") == a.has("test"))
        throw std::invalid_argument("--rig OUTDIR takes --truth DIR or --test OBS_0.json OBS_1.json ..., one of them");
    if (a.has("truth") && !a.positional.empty())
        throw std::invalid_argument("unexpected argument '" + a.positional[0] + "' (--rig OUTDIR --truth DIR takes none)");
}

template <typename Camera>
std::vector<const ArrayCamera*> pointers(const std::vector<std::unique_ptr<Camera>>& cameras)
{
    std::vector<const ArrayCamera*> out;
    for (const auto& c : cameras) out.push_back(c.get());
    return out;
}

// ---- --plot ------------------------------------------------------------------------------

std::vector<PairErrorBar> pair_bars(const ArrayTest& t, const CalibratedRig& rig)
{
    std::vector<PairErrorBar> bars;
    for (const PairErrors& p : t.pairs)
        bars.push_back({rig.name(p.pair[0]) + "-" + rig.name(p.pair[1]), p.errors.px.mean, p.errors.px.p90,
                        p.errors.px.count});
    return bars;
}

std::string pair_title(const ArrayTest& t)
{
    return "array test per neighbouring pair: " + std::to_string(t.all.px.count) + " predictions, average " +
           fmt("%.3f", t.all.px.mean) + " px";
}

}  // namespace

int cmd_eval_rig(const Args& a)
{
    check_usage(a);
    const CalibratedRig rig = read_calibrated_rig(a.get("rig"));
    const std::vector<CameraPair> neighbours = neighbours_option(a, rig);
    std::unique_ptr<RigTruthData> truth;
    std::vector<Observations> test;
    if (a.has("truth")) {
        truth = std::make_unique<RigTruthData>(read_truth_of(a.get("truth"), rig));
        test = truth->test;
    } else {
        const std::vector<std::string> files = test_files(a, rig.params.size());
        for (size_t k = 0; k < files.size(); ++k) test.push_back(read_test(files[k], rig, k));
    }
    std::printf("rig %s: %zu cameras, rig frame %s, %zu neighbouring pairs\n\n", rig.path.c_str(), rig.params.size(),
                rig.name(rig.description.rig_frame).c_str(), neighbours.size());
    std::unique_ptr<RigPoseErrors> poses;
    std::unique_ptr<ArrayTest> floor;
    if (truth) {
        std::vector<Pose> fitted;
        for (const axc_params& p : rig.params) fitted.push_back(camera_to_rig(p));
        poses = std::make_unique<RigPoseErrors>(rig_pose_errors(fitted, truth->poses, rig.description.rig_frame));
        print_poses(*poses, rig);
        floor = std::make_unique<ArrayTest>(array_test(pointers(truth->cameras), test, neighbours));
    }
    const ArrayTest t = array_test(pointers(rig.cameras), test, neighbours);
    print_array_test(t, floor.get(), rig);
    if (!t.all.px.count) throw std::runtime_error(nothing_measured(t, rig.params.size()));
    OutputSet outputs;  // --json and --plot together, or neither
    if (a.has("json")) outputs.add(a.get("json"), rig_json(t, floor.get(), poses.get(), rig).dump(2) + "\n");
    if (a.has("plot")) plot::save_png(outputs, a.get("plot"), pair_error_figure(pair_bars(t, rig), pair_title(t)));
    outputs.commit();
    warn_partial("calibrated cameras", t.all);
    if (floor) warn_partial("true cameras", floor->all);
    return 0;
}

}  // namespace axcam::cli
