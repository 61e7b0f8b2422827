// test_json_io.cpp — observations.json, truth.json, test_points.json: exact
// round trips, clear errors for malformed files, atomic replacement.
#include <fcntl.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>

// CMocka last: it defines macros (fail, ...) that clash with the C++ library.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}

#include "core/errors.hpp"
#include "io/json_io.hpp"
#include "sim/synth.hpp"

using namespace axcam;
namespace fs = std::filesystem;

namespace {

// A fresh directory under the system's temporary directory, removed afterwards.
struct TempDir {
    fs::path path;
    TempDir()
    {
        std::string t = (fs::temp_directory_path() / "axcam_json_XXXXXX").string();
        if (!mkdtemp(t.data())) fail_msg("mkdtemp failed");
        path = t;
    }
    ~TempDir() { fs::remove_all(path); }
    std::string file(const std::string& name) const { return (path / name).string(); }
    size_t entries() const { return size_t(std::distance(fs::directory_iterator(path), fs::directory_iterator())); }
};

void put(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

// The message of the exception f throws ("" if none).
std::string error_of(const std::function<void()>& f)
{
    try {
        f();
    } catch (const std::exception& e) {
        return e.what();
    }
    return "";
}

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
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
