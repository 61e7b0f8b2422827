// json_io.cpp — reading (validated) and writing of the JSON files.
#include "io/json_io.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "io/file_reader.hpp"
#include "io/json_doc.hpp"
#include "io/json_reader.hpp"
#include "io/observations_reader.hpp"

namespace axcam {

namespace fs = std::filesystem;
using nlohmann::json;

// ---- reading --------------------------------------------------------------------

namespace {

// The caps (docs/promises.md, "Reading files"). A text file: as large as an
// observations file, which dense.json is. The ground truth, read as a whole
// document (some ten times its size in memory): axcam synth writes well
// under 1 MiB of each.
constexpr ReadLimit kTextLimit = {uint64_t(1) << 30, "a text file"};
constexpr ReadLimit kTruthLimit = {uint64_t(64) << 20, "a truth file"};
constexpr ReadLimit kTestPointsLimit = {uint64_t(64) << 20, "a test points file"};

}  // namespace

std::string read_text_file(const std::string& path) { return read_file(path, kTextLimit); }

Observations read_observations(const std::string& path) { return read_observations(path, kObservationsLimit); }

Truth read_truth(const std::string& dir)
{
    Truth t;
    {
        const Doc d((fs::path(dir) / "truth.json").string(), kTruthLimit);
        const json& lens = d.field(d.root(), "", "lens");
        TruthLens& l = t.lens;
        l.name = d.str(lens, "lens", "name");
        l.image_width = d.positive_int(lens, "lens", "image_width");
        l.image_height = d.positive_int(lens, "lens", "image_height");
        l.cx = d.number(lens, "lens", "cx");
        l.cy = d.number(lens, "lens", "cy");
        l.image_circle_px = d.number(lens, "lens", "image_circle_px");
        l.theta_rad = d.numbers(lens, "lens", "theta_rad");
        l.radius_px = d.numbers(lens, "lens", "radius_px");
        l.shift_m = d.numbers(lens, "lens", "shift_m");
        try {
            validate_truth_lens(l);
        } catch (const std::invalid_argument& e) {
            d.fail("lens", e.what());
        }
        const json& views = d.array(d.root(), "", "views");
        for (size_t i = 0; i < views.size(); ++i) {
            const std::string w = Doc::at("views", i);
            const Pose p = read_pose(d, views[i], w);
            t.view_names.push_back(d.str(views[i], w, "name"));
            t.poses.push_back(p);
        }
        if (d.root().contains("heldout_views")) {
            const json& held = d.array(d.root(), "", "heldout_views");
            for (size_t i = 0; i < held.size(); ++i) {
                const std::string w = Doc::at("heldout_views", i);
                HeldOutView h;
                h.name = d.str(held[i], w, "name");
                h.pose = read_pose(d, held[i], w);
                const json& corners = d.array(held[i], w, "corners");
                for (size_t k = 0; k < corners.size(); ++k) {
                    const std::string wc = Doc::at(Doc::at(w, "corners"), k);
                    if (!corners[k].is_array() || corners[k].size() != 6)
                        d.fail(wc, "expected [X, Y, u, v, u_exact, v_exact]");
                    double x[6];
                    for (size_t m = 0; m < 6; ++m) x[m] = d.number(corners[k][m], Doc::at(wc, m));
                    Corner o, e;
                    o.X = e.X = x[0];
                    o.Y = e.Y = x[1];
                    o.u = x[2];
                    o.v = x[3];
                    e.u = x[4];
                    e.v = x[5];
                    h.observed.push_back(o);
                    h.exact.push_back(e);
                }
                t.heldout_views.push_back(std::move(h));
            }
        }
    }
    const Doc d((fs::path(dir) / "test_points.json").string(), kTestPointsLimit);
    const json& points = d.array(d.root(), "", "points");
    for (size_t i = 0; i < points.size(); ++i) {
        const std::string w = Doc::at("points", i);
        TestPoint p;
        p.X = d.number(points[i], w, "X");
        p.Y = d.number(points[i], w, "Y");
        p.Z = d.number(points[i], w, "Z");
        p.at_infinity = d.boolean(points[i], w, "direction");
        p.depth_m = d.number(points[i], w, "depth_m");
        if (p.depth_m < 0) d.fail(Doc::at(w, "depth_m"), "must be >= 0");
        p.u = d.number(points[i], w, "u");
        p.v = d.number(points[i], w, "v");
        t.test_points.push_back(p);
    }
    return t;
}

// ---- writing --------------------------------------------------------------------

std::string observations_text(const Observations& o)
{
    if (o.image_width <= 0 || o.image_height <= 0) throw std::invalid_argument("observations: bad image size");
    ojson j;
    j["image_width"] = o.image_width;
    j["image_height"] = o.image_height;
    j["views"] = ojson::array();
    for (const View& v : o.views) {
        ojson corners = ojson::array();
        for (const Corner& c : v.corners)
            // the detector's sigma_px as a fifth element when known (> 0)
            corners.push_back(c.sigma_px > 0
                                  ? finite_array(std::array<double, 5>{{c.X, c.Y, c.u, c.v, c.sigma_px}}, "corner")
                                  : finite_array(std::array<double, 4>{{c.X, c.Y, c.u, c.v}}, "corner"));
        ojson view;
        view["name"] = v.name;
        view["corners"] = std::move(corners);
        j["views"].push_back(std::move(view));
    }
    return to_text(j);
}

void write_observations(const std::string& path, const Observations& o)
{
    write_text_atomic(path, observations_text(o));
}

void write_truth(OutputSet& outputs, const std::string& dir, const Truth& t)
{
    const TruthLens& l = t.lens;
    validate_truth_lens(l);
    ojson lens;
    lens["name"] = l.name;
    lens["image_width"] = l.image_width;
    lens["image_height"] = l.image_height;
    lens["cx"] = l.cx;
    lens["cy"] = l.cy;
    lens["image_circle_px"] = l.image_circle_px;
    lens["theta_rad"] = l.theta_rad;
    lens["radius_px"] = l.radius_px;
    lens["shift_m"] = l.shift_m;
    ojson truth;
    truth["lens"] = std::move(lens);
    truth["views"] = ojson::array();
    for (size_t i = 0; i < t.poses.size(); ++i)
        truth["views"].push_back(named_pose_json(t.poses[i], i < t.view_names.size() ? t.view_names[i] : ""));
    if (!t.heldout_views.empty()) {
        truth["heldout_views"] = ojson::array();
        for (const HeldOutView& h : t.heldout_views) {
            ojson v = named_pose_json(h.pose, h.name), corners = ojson::array();
            if (h.observed.size() != h.exact.size()) throw std::invalid_argument("held-out view: corner lists differ");
            for (size_t k = 0; k < h.observed.size(); ++k) {
                const Corner &o = h.observed[k], &e = h.exact[k];
                corners.push_back(finite_array(std::array<double, 6>{{o.X, o.Y, o.u, o.v, e.u, e.v}}, "corner"));
            }
            v["corners"] = std::move(corners);
            truth["heldout_views"].push_back(std::move(v));
        }
    }

    ojson points = ojson::array();
    for (const TestPoint& p : t.test_points) {
        ojson q;
        q["X"] = finite(p.X, "test point");
        q["Y"] = finite(p.Y, "test point");
        q["Z"] = finite(p.Z, "test point");
        q["direction"] = p.at_infinity;
        q["depth_m"] = finite(p.depth_m, "test point depth");
        q["u"] = finite(p.u, "test point pixel");
        q["v"] = finite(p.v, "test point pixel");
        points.push_back(std::move(q));
    }
    ojson tp;
    tp["points"] = std::move(points);
    // Both texts are built before either file is staged.
    const std::string truth_text = to_text(truth), points_text = to_text(tp);
    outputs.add((fs::path(dir) / "truth.json").string(), truth_text);
    outputs.add((fs::path(dir) / "test_points.json").string(), points_text);
}

void write_truth(const std::string& dir, const Truth& t)
{
    OutputSet outputs;
    write_truth(outputs, dir, t);
    outputs.commit();
}

nlohmann::json pose_json(const Pose& p) { return {{"R", p.R}, {"t", p.t}}; }

}  // namespace axcam
