// session_store.cpp — saving frames so that none reported saved is lost.
#include "capture/session_store.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "io/json_io.hpp"
#include "io/json_reader.hpp"

namespace axcam::capture {
namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;

namespace {

const char* const kManifest = "manifest.json";
const int kLastSet = 999999999;  // set numbers have at most nine digits: set + 1 never overflows

// j[key], a whole number in lo..hi, or def when j has no key (no def: the key
// is required). Checked before any conversion: nlohmann's get<int>() of 1e300
// or of 2.5 is undefined behaviour or a silent truncation.
int64_t whole(const nlohmann::json& j, const char* key, int64_t lo, int64_t hi, const int64_t* def = nullptr)
{
    if (!j.is_object()) throw std::runtime_error(std::string("expected an object, got ") + j.type_name());
    if (!j.contains(key) && def) return *def;
    const nlohmann::json& v = j.at(key);
    const bool in_range = v.is_number_unsigned() ? v.get<uint64_t>() <= uint64_t(hi)
                          : v.is_number_integer() && v.get<int64_t>() >= lo && v.get<int64_t>() <= hi;
    if (!in_range)
        throw std::runtime_error(std::string(key) + ": expected a whole number in " + std::to_string(lo) + ".." +
                                 std::to_string(hi) + ", got " + v.dump());
    return v.get<int64_t>();
}

// read(), its std::runtime_error saying which entry of the manifest it is about.
template <typename Read>
auto at_entry(const char* list, size_t i, Read read)
{
    try {
        return read();
    } catch (const std::runtime_error& e) {
        throw std::runtime_error(std::string(kManifest) + ": " + list + "[" + std::to_string(i) + "]: " + e.what());
    }
}

std::string camera_dir(int camera) { return "cam" + std::to_string(camera); }

std::string frame_file(int camera, int set)
{
    char name[32];
    std::snprintf(name, sizeof name, "%06d.png", set);
    return camera_dir(camera) + "/" + name;
}

ojson camera_json(const SessionCamera& c)
{
    return ojson{{"device", c.device}, {"card", c.card},     {"bus_info", c.bus_info}, {"format", c.format},
                 {"width", c.width},   {"height", c.height}, {"fps", c.fps}};
}

SessionCamera camera_from(const nlohmann::json& j)
{
    SessionCamera c;
    c.device = j.at("device").get<std::string>();
    c.card = j.value("card", "");
    c.bus_info = j.value("bus_info", "");
    c.format = j.value("format", "");
    c.width = uint32_t(whole(j, "width", 0, UINT32_MAX));
    c.height = uint32_t(whole(j, "height", 0, UINT32_MAX));
    c.fps = j.value("fps", 0.0);
    return c;
}

ojson frame_json(const SavedFrame& f)
{
    ojson corners = ojson::array();
    for (const Corner& c : f.corners) corners.push_back({c.X, c.Y, c.u, c.v});
    return ojson{{"set", f.set},
                 {"camera", f.camera},
                 {"file", f.file},
                 {"sequence", f.sequence},
                 {"timestamp_ns", f.timestamp_ns},
                 {"trigger_ns", f.trigger_ns},
                 {"edge_width_px", std::isfinite(f.edge_width_px) ? f.edge_width_px : -1.0},
                 {"corners", corners}};
}

// A frame of a session of `cameras` cameras.
SavedFrame frame_from(const nlohmann::json& j, size_t cameras)
{
    const int64_t zero = 0;
    SavedFrame f;
    f.set = int(whole(j, "set", 0, kLastSet));
    f.camera = int(whole(j, "camera", 0, int64_t(cameras) - 1));
    f.file = j.at("file").get<std::string>();
    f.sequence = uint32_t(whole(j, "sequence", 0, UINT32_MAX, &zero));
    f.timestamp_ns = whole(j, "timestamp_ns", INT64_MIN, INT64_MAX, &zero);
    f.trigger_ns = whole(j, "trigger_ns", INT64_MIN, INT64_MAX, &zero);
    f.edge_width_px = j.value("edge_width_px", 0.0);
    for (const auto& c : j.at("corners")) {
        if (!c.is_array() || c.size() != 4) throw std::runtime_error("a corner is not [X, Y, u, v]");
        f.corners.push_back({c[0].get<double>(), c[1].get<double>(), c[2].get<double>(), c[3].get<double>()});
    }
    return f;
}

bool same_camera(const SessionCamera& a, const SessionCamera& b)
{
    return a.device == b.device && a.width == b.width && a.height == b.height;
}

// The highest set number among frame files on disk (saved or not), -1 if none.
int highest_file_set(const fs::path& dir, size_t cameras)
{
    int highest = -1;
    for (size_t k = 0; k < cameras; ++k) {
        std::error_code ec;
        for (const auto& e : fs::directory_iterator(dir / camera_dir(int(k)), ec)) {
            const std::string stem = e.path().stem().string();
            if (e.path().extension() == ".png" && !stem.empty() && stem.size() <= 9 &&
                stem.find_first_not_of("0123456789") == std::string::npos)
                highest = std::max(highest, std::stoi(stem));
        }
    }
    return highest;
}

}  // namespace

SessionStore::SessionStore(const std::string& dir, bool resume, const std::string& board,
                           const std::vector<SessionCamera>& cameras, const std::string& trigger)
    : dir_(dir), board_(board), trigger_(trigger), cameras_(cameras)
{
    const fs::path manifest = fs::path(dir) / kManifest;
    const bool exists = fs::exists(manifest);
    if (!resume && exists)
        throw std::runtime_error(dir + " already holds a capture session: add --resume to continue it, or choose "
                                       "another folder");
    if (resume && exists) {
        nlohmann::json j;
        try {
            j = parse_json_file(manifest.string());  // strict: a duplicate key is refused
            if (j.value("board", "") != board)
                throw std::runtime_error("the session's board is '" + j.value("board", "") + "', not '" + board + "'");
            const auto& cams = j.at("cameras");
            if (cams.size() != cameras.size())
                throw std::runtime_error("the session has " + std::to_string(cams.size()) + " cameras, not " +
                                         std::to_string(cameras.size()));
            for (size_t k = 0; k < cams.size(); ++k) {
                const SessionCamera c = at_entry("cameras", k, [&] { return camera_from(cams[k]); });
                if (!same_camera(c, cameras[k]))
                    throw std::runtime_error("camera " + std::to_string(k) + " was " + c.device + " at " +
                                             std::to_string(c.width) + "x" + std::to_string(c.height) + ", now " +
                                             cameras[k].device + " at " + std::to_string(cameras[k].width) + "x" +
                                             std::to_string(cameras[k].height));
            }
            const auto& frames = j.at("frames");
            if (!frames.is_array())
                throw std::runtime_error(std::string(kManifest) + ": frames: expected an array, got " + frames.type_name());
            for (size_t i = 0; i < frames.size(); ++i)
                frames_.push_back(at_entry("frames", i, [&] { return frame_from(frames[i], cameras.size()); }));
        } catch (const nlohmann::json::exception& e) {
            throw std::runtime_error(manifest.string() + ": not a capture manifest: " + e.what());
        } catch (const std::runtime_error& e) {
            throw std::runtime_error("cannot resume " + dir + ": " + e.what());
        }
    }
    for (const SavedFrame& f : frames_) next_set_ = std::max(next_set_, f.set + 1);
    next_set_ = std::max(next_set_, highest_file_set(dir, cameras.size()) + 1);
    std::error_code ec;
    for (size_t k = 0; k < cameras.size(); ++k) {
        fs::create_directories(fs::path(dir) / camera_dir(int(k)), ec);
        if (ec) throw std::runtime_error(dir + ": cannot create " + camera_dir(int(k)) + ": " + ec.message());
    }
    write_manifest(frames_);  // a new session is visible (and resumable) before its first frame
    for (size_t k = 0; k < cameras.size(); ++k) write_observations_of(int(k));
}

int SessionStore::sets() const
{
    std::vector<int> s;
    for (const SavedFrame& f : frames_) s.push_back(f.set);
    std::sort(s.begin(), s.end());
    return int(std::unique(s.begin(), s.end()) - s.begin());
}

std::string SessionStore::observations_path(int camera) const
{
    return (fs::path(dir_) / camera_dir(camera) / "observations.json").string();
}

int SessionStore::save(const std::vector<FrameToSave>& frames)
{
    if (next_set_ > kLastSet) throw std::runtime_error(dir_ + ": no set number left (the last is 999999999)");
    const int set = next_set_++;  // never reused, even if this save fails
    std::vector<SavedFrame> all = frames_;
    const std::vector<int> level_fast{cv::IMWRITE_PNG_COMPRESSION, 1};  // capture keeps pace; size matters less
    for (const FrameToSave& f : frames) {
        if (f.camera < 0 || size_t(f.camera) >= cameras_.size()) throw std::invalid_argument("save: no such camera");
        SavedFrame s;
        s.set = set;
        s.camera = f.camera;
        s.file = frame_file(f.camera, set);
        s.sequence = f.sequence;
        s.timestamp_ns = f.timestamp_ns;
        s.trigger_ns = f.trigger_ns;
        s.edge_width_px = f.edge_width_px;
        s.corners = f.corners;
        std::vector<uint8_t> png;
        if (!cv::imencode(".png", f.grey, png, level_fast)) throw std::runtime_error(s.file + ": PNG encoding failed");
        write_text_atomic((fs::path(dir_) / s.file).string(), std::string(png.begin(), png.end()));
        all.push_back(std::move(s));
    }
    write_manifest(all);  // the commit point
    frames_ = std::move(all);
    // Derived files: a failure here loses nothing (the manifest has it all),
    // but is reported like any other.
    for (const FrameToSave& f : frames) write_observations_of(f.camera);
    return set;
}

void SessionStore::write_manifest(const std::vector<SavedFrame>& frames) const
{
    ojson cams = ojson::array();
    for (const SessionCamera& c : cameras_) cams.push_back(camera_json(c));
    ojson list = ojson::array();
    for (const SavedFrame& f : frames) list.push_back(frame_json(f));
    ojson j{{"axcam_capture", 1},
            {"board", board_},
            {"trigger", trigger_},
            {"cameras", cams},
            {"frames", list}};
    write_text_atomic((fs::path(dir_) / kManifest).string(), j.dump(1) + "\n");
}

void SessionStore::write_observations_of(int camera) const
{
    Observations o;
    o.image_width = int(cameras_[size_t(camera)].width);
    o.image_height = int(cameras_[size_t(camera)].height);
    for (const SavedFrame& f : frames_) {
        if (f.camera != camera) continue;
        View v;
        v.name = fs::path(f.file).stem().string();
        v.corners = f.corners;
        o.views.push_back(std::move(v));
    }
    write_observations(observations_path(camera), o);
}

}  // namespace axcam::capture
