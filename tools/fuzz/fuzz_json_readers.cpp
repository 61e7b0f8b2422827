// fuzz_json_readers.cpp — libFuzzer target for the host tool's JSON readers,
// through their public, path-based functions (io/json_io.hpp,
// capture/session_store.hpp). Built by `make fuzz-json` (tools/fuzz/fuzz.mk);
// run single inputs with
//     build/fuzz/fuzz_json_readers FILE...
//
// Each input is written to a temporary folder (under $TMPDIR) and read as
//  1. observations (read_observations): chart corners and the dense
//     correspondences of `axcam decode` are the same format;
//  2. a ground-truth folder (read_truth): the input is both its truth.json
//     and its test_points.json, so that one document reaches both readers;
//  3. a capture session's manifest.json, resumed (SessionStore): the rig's
//     cameras and the saved frames, for a session of one 64x48 camera
//     /dev/video0 with board charuco:5x4:0.04 (the seeds' rig).
// Besides the sanitizers, it checks what the readers promise: an input is
// accepted, or refused with a std::runtime_error whose message names the file
// (or the session folder). Any other exception, or a message without the
// path, is a finding. Accepted observations must read back unchanged after
// write_observations, and a resumed session must be resumable again.
// Every broken expectation prints a line on stderr and calls abort().
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>

#include "capture/session_store.hpp"
#include "core/session.hpp"
#include "io/json_io.hpp"

namespace fs = std::filesystem;

namespace {

fs::path work;  // this process's folder: removed at exit

[[noreturn]] void fail(const std::string& reader, const std::string& what)
{
    std::fprintf(stderr, "fuzz_json_readers: %s: %s\n", reader.c_str(), what.c_str());
    std::abort();
}

void write_file(const fs::path& path, const uint8_t* data, size_t size)
{
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
    if (!out) fail("setup", "cannot write " + path.string());
}

// Runs read; a refusal must be a std::runtime_error naming `named`. True if
// the input was accepted.
bool accepted(const std::string& reader, const std::string& named, const std::function<void()>& read)
{
    try {
        read();
        return true;
    } catch (const std::runtime_error& e) {
        if (std::string(e.what()).find(named) == std::string::npos)
            fail(reader, "the message does not name " + named + ": " + e.what());
        return false;
    } catch (const std::exception& e) {
        fail(reader, std::string("not a std::runtime_error: ") + e.what());
    }
}

bool same_observations(const axcam::Observations& a, const axcam::Observations& b)
{
    if (a.image_width != b.image_width || a.image_height != b.image_height || a.views.size() != b.views.size())
        return false;
    for (size_t i = 0; i < a.views.size(); ++i) {
        const auto &va = a.views[i], &vb = b.views[i];
        if (va.name != vb.name || va.corners.size() != vb.corners.size()) return false;
        for (size_t k = 0; k < va.corners.size(); ++k) {
            const auto &ca = va.corners[k], &cb = vb.corners[k];
            if (ca.X != cb.X || ca.Y != cb.Y || ca.u != cb.u || ca.v != cb.v) return false;
        }
    }
    return true;
}

void fuzz_observations(const uint8_t* data, size_t size)
{
    const fs::path path = work / "observations.json";
    write_file(path, data, size);
    axcam::Observations obs;
    if (!accepted("read_observations", path.string(), [&] { obs = axcam::read_observations(path.string()); }))
        return;
    const fs::path again = work / "written.json";
    try {
        axcam::write_observations(again.string(), obs);
    } catch (const std::exception& e) {
        fail("write_observations", std::string("cannot write what was read: ") + e.what());
    }
    axcam::Observations back;
    if (!accepted("read_observations (written)", again.string(),
                  [&] { back = axcam::read_observations(again.string()); }))
        fail("read_observations", "refuses what write_observations wrote");
    if (!same_observations(obs, back)) fail("read_observations", "written and read again, the observations differ");
}

void fuzz_truth(const uint8_t* data, size_t size)
{
    const fs::path dir = work / "truth";
    fs::create_directories(dir);
    write_file(dir / "truth.json", data, size);
    write_file(dir / "test_points.json", data, size);
    accepted("read_truth", dir.string(), [&] { axcam::read_truth(dir.string()); });
}

void fuzz_manifest(const uint8_t* data, size_t size)
{
    const fs::path dir = work / "session";
    fs::remove_all(dir);
    fs::create_directories(dir);
    write_file(dir / "manifest.json", data, size);
    axcam::capture::SessionCamera camera;
    camera.device = "/dev/video0";
    camera.width = 64;
    camera.height = 48;
    const std::string board = "charuco:5x4:0.04";
    size_t frames = 0;
    const auto resume = [&] {
        const axcam::capture::SessionStore store(dir.string(), true, board, {camera}, "");
        frames = store.frames().size();
    };
    if (!accepted("SessionStore (resume)", dir.string(), resume)) return;
    const size_t first = frames;
    if (!accepted("SessionStore (resume again)", dir.string(), resume))
        fail("SessionStore", "a session it wrote cannot be resumed");
    if (frames != first) fail("SessionStore", "resumed again, the session has another number of frames");
}

void remove_work() { fs::remove_all(work); }

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***)
{
    std::string templ = (fs::temp_directory_path() / "fuzz_json_readers.XXXXXX").string();
    if (!mkdtemp(templ.data())) fail("setup", "cannot create a temporary folder in " + fs::temp_directory_path().string());
    work = templ;
    std::atexit(remove_work);
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    fuzz_observations(data, size);
    fuzz_truth(data, size);
    fuzz_manifest(data, size);
    return 0;
}
