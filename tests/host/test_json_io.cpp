// test_json_io.cpp — observations.json, truth.json, test_points.json: exact
// round trips, clear errors for malformed files, atomic replacement; every
// reader's cap on /dev/zero and FIFOs, duplicate keys, repeated corners, the
// JSON syntax, and the memory a large observations file takes.
#include <fcntl.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>

// CMocka last: it defines macros (fail, ...) that clash with the C++ library.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}

#include "support/temp_dir.hpp"
#include "axcam.h"
#include "axcam_map.h"
#include "capture/session_store.hpp"
#include "core/errors.hpp"
#include "io/file_reader.hpp"
#include "io/image_io.hpp"
#include "io/json_io.hpp"
#include "io/json_reader.hpp"
#include "io/observations_reader.hpp"
#include "sim/synth.hpp"
#include "vision/gray_code.hpp"

using namespace axcam;
namespace fs = std::filesystem;

#include "support/error_of.hpp"

namespace {


void put(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

void expect_error(const std::string& msg, const std::string& part)
{
    if (msg.find(part) == std::string::npos)
        fail_msg("error \"%s\" does not contain \"%s\"", msg.c_str(), part.c_str());
}

void assert_same(const Observations& a, const Observations& b)
{
    assert_int_equal(a.image_width, b.image_width);
    assert_int_equal(a.image_height, b.image_height);
    assert_int_equal(a.views.size(), b.views.size());
    for (size_t i = 0; i < a.views.size(); ++i) {
        assert_string_equal(a.views[i].name.c_str(), b.views[i].name.c_str());
        assert_int_equal(a.views[i].corners.size(), b.views[i].corners.size());
        for (size_t k = 0; k < a.views[i].corners.size(); ++k) {
            const Corner &p = a.views[i].corners[k], &q = b.views[i].corners[k];
            assert_true(p.X == q.X && p.Y == q.Y && p.u == q.u && p.v == q.v);  // bit-exact
        }
    }
}

void test_observations_round_trip(void**)
{
    TempDir dir;
    Observations o;
    o.image_width = 2448;
    o.image_height = 2048;
    // values that need all 17 digits, extremes, a name that needs escaping
    View v{"odd \"name\" \\ é", {{0.1, 1.0 / 3, 1227.4000000000001, 1e-300},
                                  {5e-324, -2.5, std::numeric_limits<double>::max(), 0}}};
    o.views = {v, View{"empty", {}}};
    write_observations(dir.file("obs.json"), o);
    assert_same(o, read_observations(dir.file("obs.json")));

    SynthOptions s;
    s.views = 5;
    const SynthResult r = synthesize(s);
    write_observations(dir.file("synth.json"), r.observations);
    assert_same(r.observations, read_observations(dir.file("synth.json")));
}

void test_truth_round_trip(void**)
{
    TempDir dir;
    SynthOptions s;
    s.views = 4;
    s.test_points_per_depth = 20;
    const SynthResult r = synthesize(s);
    write_truth(dir.file("session"), r.truth);  // the directory is created
    const Truth t = read_truth(dir.file("session"));
    const TruthLens &a = r.truth.lens, &b = t.lens;
    assert_string_equal(a.name.c_str(), b.name.c_str());
    assert_true(a.image_width == b.image_width && a.image_height == b.image_height);
    assert_true(a.cx == b.cx && a.cy == b.cy && a.image_circle_px == b.image_circle_px);
    assert_true(a.theta_rad == b.theta_rad && a.radius_px == b.radius_px && a.shift_m == b.shift_m);
    assert_int_equal(t.poses.size(), 4);
    for (size_t i = 0; i < t.poses.size(); ++i) {
        assert_true(t.poses[i].R == r.truth.poses[i].R && t.poses[i].t == r.truth.poses[i].t);
        assert_string_equal(t.view_names[i].c_str(), r.truth.view_names[i].c_str());
    }
    assert_int_equal(t.test_points.size(), 100);
    for (size_t i = 0; i < t.test_points.size(); ++i) {
        const TestPoint &p = r.truth.test_points[i], &q = t.test_points[i];
        assert_true(p.X == q.X && p.Y == q.Y && p.Z == q.Z && p.u == q.u && p.v == q.v);
        assert_true(p.at_infinity == q.at_infinity && p.depth_m == q.depth_m);
    }
    assert_int_equal(t.heldout_views.size(), r.truth.heldout_views.size());
    assert_true(!t.heldout_views.empty());
    for (size_t i = 0; i < t.heldout_views.size(); ++i) {
        const HeldOutView &p = r.truth.heldout_views[i], &q = t.heldout_views[i];
        assert_string_equal(p.name.c_str(), q.name.c_str());
        assert_true(p.pose.R == q.pose.R && p.pose.t == q.pose.t);
        assert_int_equal(p.observed.size(), q.observed.size());
        assert_int_equal(p.exact.size(), q.exact.size());
        for (size_t k = 0; k < p.exact.size(); ++k) {
            assert_true(p.observed[k].X == q.observed[k].X && p.observed[k].u == q.observed[k].u &&
                        p.observed[k].v == q.observed[k].v);
            assert_true(p.exact[k].X == q.exact[k].X && p.exact[k].Y == q.exact[k].Y &&
                        p.exact[k].u == q.exact[k].u && p.exact[k].v == q.exact[k].v);
        }
    }
}

void test_malformed_observations(void**)
{
    TempDir dir;
    const std::string f = dir.file("bad.json");
    const std::string ok_corner = "[0, 0, 10.5, 20.5]";
    struct Case {
        std::string text, message;
    } cases[] = {
        {"{\"image_height\": 2, \"views\": []}", "missing field \"image_width\""},
        {"{\"image_width\": \"2448\", \"image_height\": 2, \"views\": []}", "image_width: expected a number, got string"},
        {"{\"image_width\": 0, \"image_height\": 2, \"views\": []}", "image_width: expected a positive integer"},
        {"{\"image_width\": -4, \"image_height\": 2, \"views\": []}", "image_width: expected a positive integer"},
        {"{\"image_width\": 4.5, \"image_height\": 2, \"views\": []}", "image_width: expected a positive integer"},
        {"{\"image_width\": 4, \"image_height\": 2, \"views\": {}}", "views: expected an array, got object"},
        {"{\"image_width\": 4, \"image_height\": 2, \"views\": [{\"corners\": []}]}", "views[0]: missing field \"name\""},
        {"{\"image_width\": 4, \"image_height\": 2, \"views\": [{\"name\": 7, \"corners\": []}]}",
         "views[0].name: expected a string"},
        {"{\"image_width\": 4, \"image_height\": 2, \"views\": [{\"name\": \"a\", \"corners\": [" + ok_corner +
             ", [1, 2, 3]]}]}",
         "views[0].corners[1]: expected [X, Y, u, v], got 3 elements"},
        {"{\"image_width\": 4, \"image_height\": 2, \"views\": [{\"name\": \"a\", \"corners\": [7]}]}",
         "views[0].corners[0]: expected [X, Y, u, v], got number"},
        {"{\"image_width\": 4, \"image_height\": 2, \"views\": [{\"name\": \"a\", \"corners\": [[0, 0, \"1\", 2]]}]}",
         "views[0].corners[0][2]: expected a number, got string"},
        {"{\"image_width\": 4, \"image_height\": 2, \"views\": [{\"name\": \"a\", \"corners\": [[0, null, 1, 2]]}]}",
         "views[0].corners[0][1]: expected a number, got null"},
        {"{\"image_width\": 4, \"image_height\": 2, \"views\": [{\"name\": \"a\", \"corners\": [" + ok_corner,
         "invalid JSON"},  // truncated
        {"", "invalid JSON"},
        {"[1, 2]", "expected a JSON object at the top level"},
    };
    for (const Case& c : cases) {
        put(f, c.text);
        const std::string msg = error_of([&] { read_observations(f); });
        expect_error(msg, f + ": ");  // names the file
        expect_error(msg, c.message);
    }
    // numbers out of double range: JSON has no inf, but 1e999 must not slip through
    put(f, "{\"image_width\": 4, \"image_height\": 2, \"views\": [{\"name\": \"a\", \"corners\": [[1e999, 0, 1, 2]]}]}");
    expect_error(error_of([&] { read_observations(f); }), f + ": ");
    expect_error(error_of([&] { read_observations(dir.file("missing.json")); }), "cannot open");

    // extra fields are ignored
    put(f, "{\"image_width\": 4, \"image_height\": 2, \"camera\": \"x\", \"views\": [{\"name\": \"a\", "
           "\"t_us\": 12, \"corners\": [" + ok_corner + "]}]}");
    const Observations o = read_observations(f);
    assert_int_equal(o.views.at(0).corners.size(), 1);
    assert_true(o.views[0].corners[0].v == 20.5);
}

void test_malformed_truth(void**)
{
    TempDir dir;
    SynthOptions s;
    s.views = 2;
    s.test_points_per_depth = 2;
    write_truth(dir.path.string(), synthesize(s).truth);
    const std::string truth = read_text_file(dir.file("truth.json")), points = read_text_file(dir.file("test_points.json"));
    auto with = [&](const std::string& file, const std::string& text, const std::string& from, const std::string& to) {
        std::string t = text;
        const size_t at = t.find(from);
        if (at == std::string::npos) fail_msg("\"%s\" not in %s", from.c_str(), file.c_str());
        put(dir.file(file), t.replace(at, from.size(), to));
        const std::string msg = error_of([&] { read_truth(dir.path.string()); });
        put(dir.file(file), text);
        return msg;
    };
    expect_error(with("truth.json", truth, "\"theta_rad\"", "\"theta\""), "lens: missing field \"theta_rad\"");
    expect_error(with("truth.json", truth, "\"R\": [", "\"R\": [2, "), "views[0].R: expected 9 numbers, got 10");
    expect_error(with("truth.json", truth, "\"R\": [", "\"R\": [2, 0, 0, 0, 0, 0, 0, 0, 0], \"x\": ["),
                 "views[0].R: not a rotation matrix");
    expect_error(with("truth.json", truth, "\"radius_px\": [0.0,", "\"radius_px\": [-5.0,"),
                 "radius_px and shift_m must start at 0");
    expect_error(with("test_points.json", points, "\"direction\": false", "\"direction\": 0"),
                 "points[0].direction: expected true or false, got number");
    expect_error(with("test_points.json", points, "\"points\"", "\"pts\""), "test_points.json: missing field \"points\"");
    assert_int_equal(read_truth(dir.path.string()).poses.size(), 2);  // restored
}

void test_atomic_write(void**)
{
    TempDir dir;
    const std::string f = dir.file("report.json");
    write_text_atomic(f, "first\n");
    assert_string_equal(read_text_file(f).c_str(), "first\n");
    write_text_atomic(f, "second, longer\n");
    assert_string_equal(read_text_file(f).c_str(), "second, longer\n");
    assert_int_equal(dir.entries(), 1);  // no temporary left behind

    // rename over a directory fails: the temporary is removed, nothing else changes
    fs::create_directory(dir.path / "sub");
    expect_error(error_of([&] { write_text_atomic(dir.file("sub"), "x"); }), dir.file("sub"));
    assert_int_equal(dir.entries(), 2);
    assert_true(fs::is_empty(dir.path / "sub"));

    // parent directories are created
    write_text_atomic(dir.file("a/b/c.json"), "{}\n");
    assert_string_equal(read_text_file(dir.file("a/b/c.json")).c_str(), "{}\n");

    // non-finite values are refused before any file is touched
    Observations o;
    o.image_width = o.image_height = 10;
    o.views = {View{"v", {{0, 0, std::nan(""), 1}}}};
    expect_error(error_of([&] { write_observations(dir.file("nan.json"), o); }), "non-finite");
    assert_false(fs::exists(dir.file("nan.json")));
    assert_int_equal(dir.entries(), 3);
}

// What is at the output path decides how it is written: a FIFO stays a FIFO
// and its reader gets the text, a link stays a link and its target is
// replaced, a new file's mode is 0666 & ~umask, a replaced file keeps its mode.
void test_write_targets(void**)
{
    TempDir dir, other;
    const std::string fifo = dir.file("pipe");
    assert_int_equal(mkfifo(fifo.c_str(), 0600), 0);
    const int reader = open(fifo.c_str(), O_RDONLY | O_NONBLOCK);  // so the writer's open does not block
    assert_true(reader >= 0);
    write_text_atomic(fifo, "through the pipe\n");
    char got[64] = {};
    const ssize_t n = read(reader, got, sizeof got - 1);
    close(reader);
    assert_int_equal(n, 17);
    assert_string_equal(got, "through the pipe\n");
    assert_true(fs::is_fifo(fs::symlink_status(fifo)));

    const std::string target = other.file("report.json"), link = dir.file("link.json");
    put(target, "old\n");
    fs::create_symlink(target, link);
    write_text_atomic(link, "new\n");
    assert_true(fs::is_symlink(fs::symlink_status(link)));
    assert_string_equal(read_text_file(target).c_str(), "new\n");
    // a dangling relative link: the file it names is written
    fs::create_symlink("sub/dangling.json", dir.file("dangling.json"));
    write_text_atomic(dir.file("dangling.json"), "{}\n");
    assert_true(fs::is_symlink(fs::symlink_status(dir.file("dangling.json"))));
    assert_string_equal(read_text_file(dir.file("sub/dangling.json")).c_str(), "{}\n");

    const mode_t old_mask = umask(022);
    write_text_atomic(dir.file("new.json"), "x");
    assert_int_equal(fs::status(dir.file("new.json")).permissions(), fs::perms(0644));
    fs::permissions(dir.file("new.json"), fs::perms(0640));
    write_text_atomic(dir.file("new.json"), "y");
    assert_int_equal(fs::status(dir.file("new.json")).permissions(), fs::perms(0640));
    umask(old_mask);

    // a folder is refused, its content untouched; the cause is named
    const std::string msg = error_of([&] { write_text_atomic(dir.file("sub"), "x"); });
    expect_error(msg, dir.file("sub"));
    expect_error(msg, std::strerror(EISDIR));
    assert_string_equal(read_text_file(dir.file("sub/dangling.json")).c_str(), "{}\n");
}

// The runtime's AXC_E_IO carries its cause in errno; check_axc names it.
void test_runtime_io_error_names_the_cause(void**)
{
    TempDir dir;
    const std::string missing = dir.file("missing.axc");
    axc_params p;
    const std::string msg = error_of([&] { check_axc(axc_params_read_file(&p, missing.c_str()), missing); });
    assert_string_equal(msg.c_str(), (missing + ": file input/output error: " + std::strerror(ENOENT)).c_str());
}

// ---- reading: caps, devices, FIFOs, duplicates, streaming ------------------------

// A writer on its own thread, as a shell pipeline would feed a FIFO: `text`
// once, or (endless) again and again until the reader closes its end.
struct FifoWriter {
    std::thread thread;
    FifoWriter(const std::string& fifo, std::string text, bool endless)
        : thread([fifo, text = std::move(text), endless]() mutable {
              const int fd = open(fifo.c_str(), O_WRONLY);  // waits for the reader
              if (fd < 0) return;
              do {
                  for (size_t done = 0; done < text.size();) {
                      const ssize_t n = write(fd, text.data() + done, text.size() - done);
                      if (n <= 0) endless = false, done = text.size();  // EPIPE: the reader has gone
                      else done += size_t(n);
                  }
              } while (endless);
              close(fd);
          })
    {
    }
    ~FifoWriter() { thread.join(); }
};

// Before the caps, /dev/zero and an endless FIFO were read until memory ran
// out; the alarm turns such a hang into a failure.
void test_reading_devices_and_fifos(void**)
{
    signal(SIGPIPE, SIG_IGN);  // the endless writer learns from EPIPE that the reader stopped
    alarm(120);
    TempDir dir;
    expect_error(error_of([&] { read_observations("/dev/zero"); }),
                 "/dev/zero: not a text file (a NUL byte at offset 0)");
    const ReadLimit small = {1 << 20, "a test file"};
    expect_error(error_of([&] { read_file("/dev/zero", small); }),
                 "/dev/zero: larger than the 1 MiB a test file may be");
    expect_error(error_of([&] { read_text_file(dir.path.string()); }), ": cannot read: Is a directory");

    // a regular file above the cap: refused from its size, before reading
    const std::string big = dir.file("big.json");
    put(big, "");
    fs::resize_file(big, (2 << 20) + 1);
    expect_error(error_of([&] { read_file(big, small); }), big + ": larger than the 1 MiB a test file may be");
    expect_error(error_of([&] { read_observations(big, {1 << 20, "an observations file"}); }),
                 "larger than the 1 MiB an observations file may be");

    // a FIFO is read as a file is; an endless one stops at the cap
    const std::string fifo = dir.file("pipe");
    assert_int_equal(mkfifo(fifo.c_str(), 0600), 0);
    Observations o;
    o.image_width = 640;
    o.image_height = 480;
    o.views = {View{"v", {{0, 0, 10.5, 20.5}, {0.04, 0, 30.25, 20.5}}}};
    write_observations(dir.file("obs.json"), o);
    {
        FifoWriter w(fifo, read_text_file(dir.file("obs.json")), false);
        assert_same(o, read_observations(fifo));
    }
    {
        FifoWriter w(fifo, std::string(1 << 16, ' '), true);
        expect_error(error_of([&] { read_observations(fifo, {1 << 20, "an observations file"}); }),
                     fifo + ": larger than the 1 MiB an observations file may be");
    }
    // an image through a FIFO (cv::imread opens the path twice and could not)
    Image img;
    img.format = AXC_PIXEL_GREY;
    img.width = 8;
    img.height = 4;
    img.pixels.assign(32, 0);
    img.pixels[5] = 200;
    write_png(dir.file("img.png"), img);
    {
        FifoWriter w(fifo, read_text_file(dir.file("img.png")), false);
        const Image got = read_image(fifo);
        assert_true(got.width == 8 && got.height == 4 && got.pixels == img.pixels);
    }
    expect_error(error_of([&] { read_image(dir.file("obs.json")); }), "not an image file");
    alarm(0);
}

// nlohmann's parser, like most, keeps the last of two equal keys: a 100-px wide
// model from a file that also says 2448. Every reader refuses, naming the key.
void test_duplicate_keys(void**)
{
    TempDir dir;
    const std::string f = dir.file("obs.json");
    const std::string view = "{\"name\": \"a\", \"corners\": [[0, 0, 10.5, 20.5]]}";
    struct Case {
        std::string text, message;
    } cases[] = {
        {"{\"image_width\": 2448, \"image_height\": 2, \"image_width\": 100, \"views\": []}",
         "image_width: duplicate key"},
        {"{\"image_width\": 4, \"image_height\": 2, \"views\": [" + view +
             ", {\"name\": \"b\", \"name\": \"c\", \"corners\": []}]}",
         "views[1].name: duplicate key"},
        {"{\"image_width\": 4, \"image_height\": 2, \"views\": [{\"name\": \"a\", \"corners\": [], \"corners\": []}]}",
         "views[0].corners: duplicate key"},
        // in a field the reader does not use: still one object with two values for a key
        {"{\"camera\": {\"id\": 1, \"id\": 2}, \"image_width\": 4, \"image_height\": 2, \"views\": []}",
         "camera.id: duplicate key"},
        // dense.json: observations with the screen
        {"{\"dense\": true, \"screen\": {\"width_m\": 0.52, \"height_m\": 0.36, \"width_m\": 0.6}, "
         "\"image_width\": 4, \"image_height\": 2, \"views\": [" + view + "]}",
         "screen.width_m: duplicate key"},
    };
    for (const Case& c : cases) {
        put(f, c.text);
        expect_error(error_of([&] { read_observations(f); }), f + ": " + c.message);
    }

    SynthOptions s;
    s.views = 2;
    s.test_points_per_depth = 2;
    write_truth(dir.file("session"), synthesize(s).truth);
    const std::string truth = read_text_file(dir.file("session/truth.json"));
    const std::string points = read_text_file(dir.file("session/test_points.json"));
    put(dir.file("session/truth.json"), std::string(truth).insert(truth.find("\"cx\""), "\"cx\": 100, "));
    expect_error(error_of([&] { read_truth(dir.file("session")); }), "truth.json: lens.cx: duplicate key");
    put(dir.file("session/truth.json"), truth);
    put(dir.file("session/test_points.json"), std::string(points).insert(points.find("\"u\""), "\"u\": 1, "));
    expect_error(error_of([&] { read_truth(dir.file("session")); }), "test_points.json: points[0].u: duplicate key");

    // the capture session's manifest (the rig: its cameras and board), on resume
    const std::vector<capture::SessionCamera> cams = {{"/dev/video0", "cam", "usb-1", "GREY", 640, 480, 30}};
    { capture::SessionStore store(dir.file("capture"), false, "chess:9x6:0.025", cams, ""); }
    const std::string manifest = dir.file("capture/manifest.json"), m = read_text_file(manifest);
    put(manifest, std::string(m).insert(m.find("\"board\""), "\"board\": \"other\", "));
    expect_error(error_of([&] { capture::SessionStore(dir.file("capture"), true, "chess:9x6:0.025", cams, ""); }),
                 "manifest.json: board: duplicate key");

    // patterns.json (axcam patterns)
    const std::string pj = pattern_sequence_json(make_pattern_sequence(64, 32));
    const std::string twice = std::string(pj).insert(pj.find("\"cell_px\""), "\"cell_px\": 9, ");
    expect_error(error_of([&] { parse_pattern_sequence(twice, "p.json"); }), "p.json: cell_px: duplicate key");
}

// The same corner twice counts twice: the stated uncertainty shrinks by
// sqrt(2) as if it were two measurements. Refused, the view and corners named.
void test_repeated_corners(void**)
{
    TempDir dir;
    const std::string f = dir.file("obs.json");
    auto read_with = [&](const std::string& corners) {
        put(f, "{\"image_width\": 4, \"image_height\": 2, \"views\": [{\"name\": \"a\", \"corners\": [[0, 0, 1, 1]]}, "
               "{\"name\": \"b\", \"corners\": [" + corners + "]}]}");
        return error_of([&] { read_observations(f); });
    };
    expect_error(read_with("[0, 0, 10.5, 20.5], [0.04, 0, 30, 20], [0, 0, 10.5, 20.5]"),
                 f + ": views[1] (b): corners[2] repeats corners[0]: a corner given twice would count twice");
    expect_error(read_with("[0, 0, 10.5, 20.5], [0.04, 0, 30, 20], [0.08, 0, 10.5, 20.5]"),
                 "views[1] (b): corners[2] has the pixel (u 10.5, v 20.5) of corners[0] with another board point");
    expect_error(read_with("[0.04, 0, 30, 20], [0, 0, 10.5, 20.5], [0, 0, 11, 20.5]"),
                 "views[1] (b): corners[2] repeats the board point (X 0, Y 0) of corners[1] at another pixel");
    // the first repeat in the file is named
    expect_error(read_with("[1, 1, 5, 5], [0, 0, 7, 7], [0, 0, 7, 7], [1, 1, 5, 5]"), "corners[2] repeats corners[1]");
    // the corner of view a again in view b: another image, another measurement
    assert_string_equal(read_with("[0, 0, 1, 1], [0.04, 0, 2, 1]").c_str(), "");
}

// The parser itself: what nlohmann's accepts it reads the same; what JSON
// refuses it refuses, with the line and column.
void test_json_syntax(void**)
{
    using nlohmann::json;
    const std::string ok[] = {
        "{}", "[]", " [1, -2, 3.5e2, 1E-2, 0, -0.0, true, false, null, \"\"] ",
        "{\"a\": {\"b\": [[], {}]}, \"e\": \"\\\"\\\\\\/\\b\\f\\n\\r\\t\\u00e9\\u20ac\\ud83d\\ude00\"}",
        "\"caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80\"", "18446744073709551615", "-9223372036854775808",
        "18446744073709551616", "123456789012345678901234567890", "5e-324", "1.7976931348623157e308",
    };
    for (const std::string& t : ok) assert_true(parse_json_text(t, "t.json") == json::parse(t));
    assert_true(parse_json_text("1e-400", "t.json") == json(0.0));  // underflow: 0, as strtod gives
    assert_true(parse_json_text("{\"t\": 1700000000123456789}", "t.json")["t"].get<int64_t>() == 1700000000123456789);
    const std::string deep = std::string(64, '[') + std::string(64, ']');
    assert_true(parse_json_text(deep, "t.json").is_array());

    struct Case {
        std::string text, message;
    } bad[] = {
        {"", "line 1, column 1: expected a value, found the end of the file"},
        {"{\n  \"a\": x}", "line 2, column 8: expected a value, found 'x'"},
        {"{} {}", "after the end of the JSON value"},
        {"[1,]", "expected a value, found ']'"},
        {"[1 2]", "expected ',' or ']' after an element, found '2'"},
        {"{\"a\" 1}", "expected ':' after the key"},
        {"{\"a\": 1,}", "expected a key"},
        {"{'a': 1}", "expected a key"},
        {"01", "after the end of the JSON value"},
        {"1.", "expected a digit in the number"},
        {"-", "expected a digit in the number"},
        {".5", "expected a value, found '.'"},
        {"+1", "expected a value, found '+'"},
        {"tru", "expected a value (true?)"},
        {"nul", "expected a value (null?)"},
        {"1e999", "the number 1e999 is beyond the range of a double"},
        {"-1e400", "beyond the range of a double"},
        {std::string(5000, '1'), "a number longer than 4096 characters"},
        {"\"abc", "the file ends inside a string"},
        {"\"a\tb\"", "a control character (byte 0x09) in a string"},
        {"\"\\x\"", "unknown escape \\x"},
        {"\"\\u12g4\"", "\\u needs four hex digits"},
        {"\"\\udc00\"", "a low surrogate \\u escape without the high one"},
        {"\"\\ud800\"", "the low surrogate's \\u"},
        {"\"\\ud800\\u0041\"", "a high surrogate \\u escape without its low one"},
        {"\"\xc3\"", "not UTF-8 text"},
        {"\"\xc0\xaf\"", "not UTF-8 text (byte 0xC0"},          // overlong
        {"\"\xed\xa0\x80\"", "not UTF-8 text (byte 0xA0"},      // a surrogate
        {"\"\xf4\x90\x80\x80\"", "not UTF-8 text (byte 0x90"},  // above U+10FFFF
        {"\"\xff\"", "not UTF-8 text (byte 0xFF"},
        {"[" + deep + "]", "nested deeper than 64 levels"},
        {std::string("{\"a\": \"b\0c\"}", 12), "t.json: not a text file (a NUL byte at offset 8)"},
    };
    for (const Case& c : bad) {
        const std::string msg = error_of([&] { parse_json_text(c.text, "t.json"); });
        expect_error(msg, "t.json: ");
        expect_error(msg, c.message);
    }
}

// Peak resident memory above what it was at the call, in bytes, while f runs;
// -1 where Linux cannot reset the peak (/proc/self/clear_refs, since 4.0).
long peak_memory_of(const std::function<void()>& f)
{
    auto status = [](const char* field) {
        std::ifstream in("/proc/self/status");
        std::string line;
        while (std::getline(in, line))
            if (line.rfind(field, 0) == 0) return std::atol(line.c_str() + std::strlen(field)) * 1024L;
        return -1L;
    };
    const bool reset = bool(std::ofstream("/proc/self/clear_refs") << "5");
    const long before = status("VmRSS:");
    f();
    return reset && before >= 0 ? status("VmHWM:") - before : -1;
}

// A dense session's worth of corners, read as a stream into the Observations.
// The figures are printed; the memory a corner takes is checked (a document
// of the whole file took some 190 bytes a corner).
void test_large_observations(void**)
{
    TempDir dir;
    const std::string f = dir.file("dense.json");
    const size_t views = 20, per_view = 10000, corners = views * per_view;
    {
        std::ofstream out(f);
        out << "{\"dense\": true, \"screen\": {\"width_m\": 0.52, \"height_m\": 0.36}, \"image_width\": 2448, "
               "\"image_height\": 2048, \"views\": [";
        char line[160];
        for (size_t j = 0; j < views; ++j) {
            out << (j ? "]}, " : "") << "{\"name\": \"view_" << j << "\", \"corners\": [";
            for (size_t k = 0; k < per_view; ++k) {
                std::snprintf(line, sizeof line, "%s\n[%.17g, %.17g, %.1f, %.1f]", k ? "," : "",
                              0.5195645218076818 - 1e-5 * double(k), 0.0010159209099428951 + 1e-7 * double(j),
                              double(k % 1000) * 2, double(k / 1000) * 2);
                out << line;
            }
        }
        out << "]}]}\n";
    }
    Observations o;
    const auto t0 = std::chrono::steady_clock::now();
    const long peak = peak_memory_of([&] { o = read_observations(f); });
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    size_t n = 0;
    for (const View& v : o.views) n += v.corners.size();
    assert_int_equal(n, corners);
    assert_true(o.views[19].corners[9999].u == 1998 && o.views[19].corners[9999].v == 18);
    const double per_corner = double(peak) / double(corners);
    if (peak < 0)
        std::printf("read %zu corners (%.1f MB) in %.2f s; peak memory not measurable here\n", corners,
                    double(fs::file_size(f)) / 1e6, s);
    else
        std::printf("read %zu corners (%.1f MB) in %.2f s; peak memory +%.1f MB, %.0f bytes a corner\n", corners,
                    double(fs::file_size(f)) / 1e6, s, double(peak) / 1e6, per_corner);
#if !defined(__SANITIZE_ADDRESS__)  // ASan's redzones and quarantine are not the reader's
    if (peak >= 0) assert_true(per_corner <= 100);
#endif
}

}  // namespace

int main()
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_observations_round_trip),
        cmocka_unit_test(test_truth_round_trip),
        cmocka_unit_test(test_malformed_observations),
        cmocka_unit_test(test_malformed_truth),
        cmocka_unit_test(test_atomic_write),
        cmocka_unit_test(test_write_targets),
        cmocka_unit_test(test_runtime_io_error_names_the_cause),
        cmocka_unit_test(test_reading_devices_and_fifos),
        cmocka_unit_test(test_duplicate_keys),
        cmocka_unit_test(test_repeated_corners),
        cmocka_unit_test(test_json_syntax),
        cmocka_unit_test(test_large_observations),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
