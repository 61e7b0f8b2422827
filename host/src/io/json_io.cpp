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
#include "io/json_reader.hpp"
#include "io/observations_reader.hpp"

namespace axcam {

namespace fs = std::filesystem;
using nlohmann::json;
using ojson = nlohmann::ordered_json;  // keeps the documented field order

// ---- reading --------------------------------------------------------------------

namespace {

// The caps (docs/promises.md, "Reading files"). A text file: as large as an
// observations file, which dense.json is. The ground truth, read as a whole
// document (some ten times its size in memory): axcam synth writes well
// under 1 MiB of each.
constexpr ReadLimit kTextLimit = {uint64_t(1) << 30, "a text file"};
constexpr ReadLimit kTruthLimit = {uint64_t(64) << 20, "a truth file"};
constexpr ReadLimit kTestPointsLimit = {uint64_t(64) << 20, "a test points file"};

// Checked access to a parsed document; every error names file and field.
class Doc {
public:
    Doc(std::string file, const ReadLimit& limit) : file_(std::move(file)), root_(parse_json_file(file_, limit))
    {
        if (!root_.is_object()) fail("", "expected a JSON object at the top level");
    }
    const json& root() const { return root_; }

    [[noreturn]] void fail(const std::string& where, const std::string& what) const
    {
        throw std::runtime_error(file_ + ": " + (where.empty() ? "" : where + ": ") + what);
    }
    const json& field(const json& obj, const std::string& where, const char* key) const
    {
        if (!obj.is_object()) fail(where, std::string("expected an object, got ") + obj.type_name());
        const auto it = obj.find(key);
        if (it == obj.end()) fail(where, std::string("missing field \"") + key + "\"");
        return *it;
    }
    static std::string at(const std::string& where, const char* key)
    {
        return where.empty() ? key : where + "." + key;
    }
    static std::string at(const std::string& where, size_t i) { return where + "[" + std::to_string(i) + "]"; }

    double number(const json& v, const std::string& where) const
    {
        if (!v.is_number()) fail(where, std::string("expected a number, got ") + v.type_name());
        const double d = v.get<double>();
        if (!std::isfinite(d)) fail(where, "not a finite number");
        return d;
    }
    double number(const json& obj, const std::string& where, const char* key) const
    {
        return number(field(obj, where, key), at(where, key));
    }
    int positive_int(const json& obj, const std::string& where, const char* key) const
    {
        const double d = number(obj, where, key);
        if (!(d >= 1 && d <= 1e6 && d == std::floor(d)))
            fail(at(where, key), "expected a positive integer (at most 1000000)");
        return int(d);
    }
    bool boolean(const json& obj, const std::string& where, const char* key) const
    {
        const json& v = field(obj, where, key);
        if (!v.is_boolean()) fail(at(where, key), std::string("expected true or false, got ") + v.type_name());
        return v.get<bool>();
    }
    std::string str(const json& obj, const std::string& where, const char* key) const
    {
        const json& v = field(obj, where, key);
        if (!v.is_string()) fail(at(where, key), std::string("expected a string, got ") + v.type_name());
        return v.get<std::string>();
    }
    const json& array(const json& obj, const std::string& where, const char* key) const
    {
        const json& v = field(obj, where, key);
        if (!v.is_array()) fail(at(where, key), std::string("expected an array, got ") + v.type_name());
        return v;
    }
    // An array of finite numbers; n > 0 demands exactly n of them.
    std::vector<double> numbers(const json& obj, const std::string& where, const char* key, size_t n = 0) const
    {
        const json& a = array(obj, where, key);
        if (n && a.size() != n)
            fail(at(where, key), "expected " + std::to_string(n) + " numbers, got " + std::to_string(a.size()));
        std::vector<double> out;
        for (size_t i = 0; i < a.size(); ++i) out.push_back(number(a[i], at(at(where, key), i)));
        return out;
    }

private:
    std::string file_;
    json root_;
};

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
            const std::vector<double> R = d.numbers(views[i], w, "R", 9), tr = d.numbers(views[i], w, "t", 3);
            Pose p;
            std::copy(R.begin(), R.end(), p.R.begin());
            std::copy(tr.begin(), tr.end(), p.t.begin());
            // R R^T = I: a pose that is not a rotation would silently skew every check
            for (int a = 0; a < 3; ++a)
                for (int b = 0; b < 3; ++b) {
                    double s = 0;
                    for (int k = 0; k < 3; ++k) s += R[3 * a + k] * R[3 * b + k];
                    if (std::fabs(s - (a == b)) > 1e-9) d.fail(Doc::at(w, "R"), "not a rotation matrix");
                }
            t.view_names.push_back(d.str(views[i], w, "name"));
            t.poses.push_back(p);
        }
        if (d.root().contains("heldout_views")) {
            const json& held = d.array(d.root(), "", "heldout_views");
            for (size_t i = 0; i < held.size(); ++i) {
                const std::string w = Doc::at("heldout_views", i);
                HeldOutView h;
                h.name = d.str(held[i], w, "name");
                const std::vector<double> R = d.numbers(held[i], w, "R", 9), tr = d.numbers(held[i], w, "t", 3);
                std::copy(R.begin(), R.end(), h.pose.R.begin());
                std::copy(tr.begin(), tr.end(), h.pose.t.begin());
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

namespace {

double finite(double v, const char* what)
{
    if (!std::isfinite(v)) throw std::invalid_argument(std::string("cannot write non-finite ") + what);
    return v;
}

template <class Seq>
ojson finite_array(const Seq& values, const char* what)
{
    ojson a = ojson::array();
    for (double v : values) a.push_back(finite(v, what));
    return a;
}

bool is_flat(const ojson& j)
{
    for (const auto& c : j)
        if (c.is_structured()) return false;
    return true;
}

// Pretty-printing that keeps containers of plain values on one line: one
// corner, pose or test point per line instead of one number per line.
// Numbers come from nlohmann, which prints the shortest round-trip form.
void format(const ojson& j, int indent, std::string& out)
{
    if (!j.is_structured() || j.empty()) {
        out += j.dump();
        return;
    }
    const bool obj = j.is_object(), flat = is_flat(j);
    const std::string pad(indent + 2, ' ');
    out += obj ? '{' : '[';
    bool first = true;
    for (auto it = j.begin(); it != j.end(); ++it) {
        out += first ? "" : ",";
        out += flat ? (first ? "" : " ") : "\n" + pad;
        if (obj) out += ojson(it.key()).dump() + ": ";
        format(it.value(), indent + 2, out);
        first = false;
    }
    if (!flat) out += "\n" + std::string(indent, ' ');
    out += obj ? '}' : ']';
}

std::string to_text(const ojson& j)
{
    std::string s;
    format(j, 0, s);
    return s + "\n";
}

ojson named_pose_json(const Pose& p, const std::string& name)
{
    ojson v;
    v["name"] = name;
    v["R"] = finite_array(p.R, "rotation");
    v["t"] = finite_array(p.t, "translation");
    return v;
}

}  // namespace

std::string observations_text(const Observations& o)
{
    if (o.image_width <= 0 || o.image_height <= 0) throw std::invalid_argument("observations: bad image size");
    ojson j;
    j["image_width"] = o.image_width;
    j["image_height"] = o.image_height;
    j["views"] = ojson::array();
    for (const View& v : o.views) {
        ojson corners = ojson::array();
        for (const Corner& c : v.corners) corners.push_back(finite_array(std::array<double, 4>{{c.X, c.Y, c.u, c.v}}, "corner"));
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
