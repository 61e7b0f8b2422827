// rig_files.cpp — see rig_files.hpp.
#include "io/rig_files.hpp"

#include <filesystem>
#include <set>

#include "io/json_doc.hpp"

namespace axcam {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr ReadLimit kRigLimit = {uint64_t(16) << 20, "a rig file"};

int index_in(const Doc& d, const json& v, const std::string& where, size_t cameras)
{
    const double x = d.number(v, where);
    if (!(x >= 0 && x < double(cameras) && x == double(int(x))))
        d.fail(where, "expected a camera index 0.." + std::to_string(cameras - 1));
    return int(x);
}

// "neighbours": [[a, b], ...]; absent: the ring.
std::vector<CameraPair> read_neighbours(const Doc& d, size_t cameras)
{
    if (!d.root().contains("neighbours")) return ring_neighbours(int(cameras));
    const json& a = d.array(d.root(), "", "neighbours");
    std::vector<CameraPair> pairs;
    std::set<CameraPair> seen;
    for (size_t i = 0; i < a.size(); ++i) {
        const std::string w = Doc::at("neighbours", i);
        if (!a[i].is_array() || a[i].size() != 2) d.fail(w, "expected a pair of camera indices [a, b]");
        const CameraPair p{index_in(d, a[i][0], Doc::at(w, size_t(0)), cameras), index_in(d, a[i][1], Doc::at(w, size_t(1)), cameras)};
        if (p[0] == p[1]) d.fail(w, "a camera cannot be its own neighbour");
        if (!seen.insert({std::min(p[0], p[1]), std::max(p[0], p[1])}).second) d.fail(w, "the pair is given twice");
        pairs.push_back(p);
    }
    return pairs;
}

void check_format(const Doc& d, const char* format)
{
    if (d.str(d.root(), "", "format") != format)
        d.fail("format", std::string("expected \"") + format + "\"");
    if (d.number(d.root(), "", "version") != 1) d.fail("version", "this reader knows version 1");
}

std::vector<NamedPose> read_poses(const Doc& d, const char* key)
{
    std::vector<NamedPose> out;
    std::set<std::string> names;
    const json& a = d.array(d.root(), "", key);
    for (size_t i = 0; i < a.size(); ++i) {
        const std::string w = Doc::at(key, i);
        NamedPose p{d.str(a[i], w, "name"), read_pose(d, a[i], w)};
        if (!names.insert(p.name).second) d.fail(Doc::at(w, "name"), "'" + p.name + "' is given twice");
        out.push_back(p);
    }
    return out;
}

ojson neighbours_json(const std::vector<CameraPair>& pairs)
{
    ojson a = ojson::array();
    for (const CameraPair& p : pairs) a.push_back({p[0], p[1]});
    return a;
}

}  // namespace

RigDescription read_rig(const std::string& path)
{
    std::error_code ec;
    const std::string file = fs::is_directory(path, ec) ? (fs::path(path) / "rig.json").string() : path;
    const Doc d(file, kRigLimit);
    check_format(d, "axcam rig");
    RigDescription rig;
    const json& cams = d.array(d.root(), "", "cameras");
    if (cams.empty()) d.fail("cameras", "no camera");
    std::set<std::string> names;
    for (size_t i = 0; i < cams.size(); ++i) {
        const std::string w = Doc::at("cameras", i);
        RigCamera c{d.str(cams[i], w, "name"), d.str(cams[i], w, "file")};
        if (c.name.empty() || !names.insert(c.name).second) d.fail(Doc::at(w, "name"), "empty or given twice");
        if (c.file.empty()) d.fail(Doc::at(w, "file"), "empty");
        rig.cameras.push_back(c);
    }
    rig.rig_frame = d.root().contains("rig_frame") ? index_in(d, d.root()["rig_frame"], "rig_frame", cams.size()) : 0;
    rig.neighbours = read_neighbours(d, cams.size());
    return rig;
}

std::string rig_camera_path(const std::string& rig_path, const RigCamera& camera)
{
    std::error_code ec;
    const fs::path folder = fs::is_directory(rig_path, ec) ? fs::path(rig_path) : fs::path(rig_path).parent_path();
    const fs::path f(camera.file);
    return f.is_absolute() ? f.string() : (folder / f).string();
}

void write_rig(OutputSet& outputs, const std::string& path, const RigDescription& rig)
{
    ojson j;
    j["format"] = "axcam rig";
    j["version"] = 1;
    j["rig_frame"] = rig.rig_frame;
    j["cameras"] = ojson::array();
    for (const RigCamera& c : rig.cameras) j["cameras"].push_back({{"name", c.name}, {"file", c.file}});
    j["neighbours"] = neighbours_json(rig.neighbours);
    outputs.add(path, to_text(j));
}

RigTruth read_rig_truth(const std::string& dir)
{
    const Doc d((fs::path(dir) / "rig_truth.json").string(), kRigLimit);
    check_format(d, "axcam rig truth");
    RigTruth t;
    t.cameras = read_poses(d, "cameras");
    if (t.cameras.empty()) d.fail("cameras", "no camera");
    t.sets = read_poses(d, "sets");
    t.test_sets = read_poses(d, "test_sets");
    t.neighbours = read_neighbours(d, t.cameras.size());
    return t;
}

void write_rig_truth(OutputSet& outputs, const std::string& dir, const RigTruth& t)
{
    ojson j;
    j["format"] = "axcam rig truth";
    j["version"] = 1;
    for (const char* key : {"cameras", "sets", "test_sets"}) {
        const std::vector<NamedPose>& poses =
            std::string(key) == "cameras" ? t.cameras : std::string(key) == "sets" ? t.sets : t.test_sets;
        j[key] = ojson::array();
        for (const NamedPose& p : poses) j[key].push_back(named_pose_json(p.pose, p.name));
    }
    j["neighbours"] = neighbours_json(t.neighbours);
    outputs.add((fs::path(dir) / "rig_truth.json").string(), to_text(j));
}

}  // namespace axcam
