// cmd_rig_synth.cpp — axcam synth --rig: a synthetic camera rig, one
// single-camera session per camera and the rig's truth (docs/rig.md).
#include <cstdio>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/format.hpp"
#include "io/json_io.hpp"
#include "io/rig_files.hpp"
#include "sim/render_chart.hpp"
#include "sim/rig_synth.hpp"
#include "vision/board.hpp"

#include "cli/cli.hpp"

namespace axcam::cli {

namespace {

const char* const kRigForms = "ring:N[:RADIUS_MM] or stereo[:BASELINE_MM], e.g. ring:6, ring:16:150 or stereo:120";

// A length in mm in (0, max_mm], from one field of --rig.
double rig_length_m(const std::string& field, const char* what, double max_mm, const std::string& spec)
{
    double mm = 0;
    const Rejection why = number_rejection(field, &mm);
    if (rejected(why) || !(mm > 0 && mm <= max_mm))
        throw std::invalid_argument("--rig '" + spec + "': the " + what + " must be in (0, " + fmt("%g", max_mm) +
                                    "] mm, got '" + field + "'");
    return mm / 1000;
}

// --rig ring:N[:RADIUS_MM] or stereo[:BASELINE_MM].
void set_rig(const std::string& spec, RigSynthOptions& o)
{
    const std::vector<std::string> f = split_fields(spec, ':');
    if (f[0] == "stereo" && f.size() <= 2) {
        o.layout = RigLayout::stereo;
        o.cameras = 2;
        if (f.size() == 2) o.baseline_m = rig_length_m(f[1], "baseline", 10000, spec);
        return;
    }
    if (f[0] != "ring" || f.size() > 3) throw std::invalid_argument("--rig expects " + std::string(kRigForms) +
                                                                    ", got '" + spec + "'");
    double n = 0;
    if (f.size() < 2 || rejected(number_rejection(f[1], &n)) || !whole_in(n, 3, 64))
        throw std::invalid_argument("--rig '" + spec + "': ring:N needs N, the number of cameras, 3..64 (two: stereo), "
                                    "got '" + (f.size() < 2 ? "" : f[1]) + "'");
    o.layout = RigLayout::ring;
    o.cameras = int(n);
    if (f.size() == 3) o.radius_m = rig_length_m(f[2], "radius", 5000, spec);
}

// The options of a rig: synth's own for the chart and the noise, --views as
// the number of sets.
RigSynthOptions rig_options(const Args& a)
{
    for (const char* key : {"dense", "patterns", "blur", "motion-blur", "image-noise", "jpeg"})
        if (a.has(key)) throw std::invalid_argument(std::string("--") + key + " is not supported with --rig");
    if (a.has("lens") && a.get("lens") != "fisheye185")
        throw std::invalid_argument("--lens does not apply to --rig: every camera has its own variant of fisheye185");
    RigSynthOptions o;
    set_rig(a.get("rig"), o);
    if (a.has("views")) o.sets = integer(a, "views", 0, 1, 100000);
    if (a.has("test-sets")) o.test_sets = integer(a, "test-sets", 0, 0, 10000);
    SynthOptions& v = o.view;
    v.noise_px = a.number("noise", v.noise_px);
    v.seed = u64_option(a, "seed", v.seed);
    v.square_m = a.number("square", v.square_m);
    if (a.has("board")) set_board(a.get("board"), v);
    v.max_tilt_deg = a.number("tilt", v.max_tilt_deg);
    if (a.has("distance")) {
        SynthOptions d;
        set_distance(a.get("distance"), d);
        o.min_distance_m = d.min_distance_m;
        o.max_distance_m = d.max_distance_m;
    }
    return o;
}

// "cam0 24, cam1 25, ..." of count(k).
template <typename Count>
std::string per_camera(const RigSynthResult& r, Count count)
{
    std::string out;
    for (size_t k = 0; k < r.cameras.size(); ++k)
        out += (k ? ", " : "") + r.cameras[k].name + " " + std::to_string(count(k));
    return out;
}

void print_summary(const RigSynthResult& r, const RigSynthOptions& o, const std::string& dir)
{
    const RigSynthOptions d = resolved(o);
    if (d.layout == RigLayout::ring)
        std::printf("synth: ring of %d cameras, radius %g mm: ", d.cameras, d.radius_m * 1000);
    else
        std::printf("synth: stereo pair, baseline %g mm: ", d.baseline_m * 1000);
    std::printf("%zu sets, %zu test sets (each seen by >= %d cameras) -> %s\n", r.truth.sets.size(),
                r.truth.test_sets.size(), test_set_cameras(d), dir.c_str());
    std::printf("synth: views per camera: %s\n",
                per_camera(r, [&](size_t k) { return r.cameras[k].session.observations.views.size(); }).c_str());
    std::printf("synth: test sets per camera: %s\n",
                per_camera(r, [&](size_t k) { return r.cameras[k].test_observations.views.size(); }).c_str());
    std::string shared;
    for (const CameraPair& p : r.truth.neighbours) {
        const std::vector<std::string>& a = r.cameras[size_t(p[0])].session.truth.view_names;
        const std::set<std::string> b(r.cameras[size_t(p[1])].session.truth.view_names.begin(),
                                      r.cameras[size_t(p[1])].session.truth.view_names.end());
        size_t n = 0;
        for (const std::string& name : a) n += b.count(name);
        shared += (shared.empty() ? "" : ", ") + r.cameras[size_t(p[0])].name + "-" + r.cameras[size_t(p[1])].name +
                  " " + std::to_string(n);
    }
    std::printf("synth: sets shared by neighbours: %s\n", shared.c_str());
    for (const RigCameraSession& c : r.cameras)
        if (c.session.observations.views.size() < 5)
            std::fprintf(stderr, "synth: warning: %s sees only %zu sets: too few to calibrate it (more --views?)\n",
                         c.name.c_str(), c.session.observations.views.size());
}

// Every camera's views and test sets as single-camera synth --render renders them.
void render_rig(const RigSynthResult& r, const RigSynthOptions& o, const std::string& kind, const std::string& dir,
                OutputSet& outputs)
{
    char spec[96];
    std::snprintf(spec, sizeof spec, "%s:%dx%d:%.10g", kind.c_str(), o.view.board_cols, o.view.board_rows,
                  o.view.square_m);
    const BoardSpec board = parse_board(spec);
    size_t images = 0;
    for (size_t k = 0; k < r.cameras.size(); ++k) {
        ChartRenderOptions ro;
        ro.seed = o.view.seed ^ (0x9e3779b97f4a7c15ull * k);  // camera 0: as synth
        std::vector<std::string> written;
        render_session(r.cameras[k].session, board, ro, dir + "/" + r.cameras[k].name, outputs, &written, true);
        images += written.size();
    }
    std::printf("synth: %zu images (board %s) -> %s/camK/images\n", images, spec, dir.c_str());
}

}  // namespace

int cmd_synth_rig(const Args& a)
{
    const RigSynthOptions o = rig_options(a);
    if (!a.has("output")) throw std::invalid_argument("synth: -o DIR is required");
    const std::string dir = a.get("output"), kind = a.get("render");
    if (a.has("render") && kind != "charuco" && kind != "checkerboard")
        throw std::invalid_argument("--render: charuco or checkerboard");
    const RigSynthResult r = synthesize_rig(o);
    OutputSet outputs;  // every file lands at the end, or none
    for (const RigCameraSession& c : r.cameras) {
        const std::string cam = dir + "/" + c.name;
        outputs.add(cam + "/observations.json", observations_text(c.session.observations));
        outputs.add(cam + "/test_observations.json", observations_text(c.test_observations));
        write_truth(outputs, cam, c.session.truth);
    }
    write_rig_truth(outputs, dir, r.truth);
    print_summary(r, o, dir);
    if (a.has("render")) render_rig(r, o, kind, dir, outputs);
    outputs.commit();
    return 0;
}

}  // namespace axcam::cli
