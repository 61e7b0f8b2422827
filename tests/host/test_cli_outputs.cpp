// test_cli_outputs.cpp — all outputs of one axcam command or none
// (docs/promises.md): a command whose last file cannot be written exits 1 and
// leaves none of the others, no temporary and no folder it made; one path
// given to two outputs is refused (exit 2); a stop by SIGINT during a long run
// leaves no temporary. An unwritable output that stops root too: a path under
// a regular file (ENOTDIR), or a non-empty folder where a file must go.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "support/run_axcam.hpp"

// CMocka last: its macros (fail, ...) clash with the C++ library.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}

namespace {

namespace fs = std::filesystem;

fs::path root;  // this test's folder; a synthetic session in root/s

Run run(const std::string& args) { return run_axcam(args); }

void expect_in(const Run& r, const std::string& part)
{
    if (r.out.find(part) == std::string::npos) fail_msg("output lacks '%s':\n%s", part.c_str(), r.out.c_str());
}

// A fresh folder for one case, holding file.txt, a regular file: a path
// below it cannot be written, not even by root.
fs::path fresh(const std::string& name)
{
    const fs::path d = root / name;
    fs::remove_all(d);
    fs::create_directories(d);
    std::ofstream(d / "file.txt") << "x";
    return d;
}

// The names below d, sorted, one a line: what the case left.
std::string listing(const fs::path& d)
{
    std::vector<std::string> names;
    for (const auto& e : fs::recursive_directory_iterator(d)) names.push_back(fs::relative(e.path(), d).string());
    std::sort(names.begin(), names.end());
    std::string s;
    for (const auto& n : names) s += n + "\n";
    return s;
}

void expect_listing(const fs::path& d, const std::string& expected)
{
    const std::string got = listing(d);
    if (got != expected) fail_msg("%s holds:\n%sexpected:\n%s", d.c_str(), got.c_str(), expected.c_str());
}

const std::string& observations()
{
    static const std::string obs = (root / "s/observations.json").string();
    return obs;
}

// The issue's case: -o in a writable folder, --report where nothing can be.
void test_calibrate_report_fails(void**)
{
    const fs::path t = fresh("calibrate");
    const std::string model = " --model central --dist-order 4 ";
    Run r = run("calibrate " + observations() + model + "-o " + (t / "rw/cam.axc").string() + " --report " +
                (t / "file.txt/rep.json").string());
    assert_int_equal(r.status, 1);
    expect_in(r, (t / "file.txt/rep.json").string());
    expect_in(r, "Not a directory");
    expect_listing(t, "file.txt\n");  // no cam.axc, no rw/ made for it, no temporary
    // a report folder whose last file cannot go: the camera and the pictures stay out too
    fs::create_directories(t / "rd/summary.txt/x");
    r = run("calibrate " + observations() + model + "-o " + (t / "cam.axc").string() + " --report " +
            (t / "rep.json").string() + " --report-dir " + (t / "rd").string());
    assert_int_equal(r.status, 1);
    expect_in(r, (t / "rd/summary.txt").string());
    expect_listing(t, "file.txt\nrd\nrd/summary.txt\nrd/summary.txt/x\n");
    // and when everything can be written, everything is
    r = run("calibrate " + observations() + model + "-o " + (t / "rw/cam.axc").string() + " --report " +
            (t / "rw/rep.json").string());
    assert_int_equal(r.status, 0);
    assert_true(fs::exists(t / "rw/cam.axc") && fs::exists(t / "rw/rep.json"));
}

// A calibration that fails writes nothing (here: too few corners to start).
void test_failed_calibration_writes_nothing(void**)
{
    const fs::path t = fresh("failed");
    std::ofstream(t / "obs.json") << R"({"image_width": 640, "image_height": 480, "views": [)"
                                  << R"({"name": "v", "corners": [[0, 0, 1, 1], [0.1, 0, 2, 1]]}]})";
    const Run r = run("calibrate " + (t / "obs.json").string() + " -o " + (t / "out/cam.axc").string() +
                      " --report " + (t / "out/rep.json").string());
    assert_int_equal(r.status, 1);
    expect_listing(t, "file.txt\nobs.json\n");
}

void test_same_path_twice(void**)
{
    const fs::path t = fresh("twice");
    Run r = run("calibrate " + observations() + " -o " + (t / "x").string() + " --report " + t.string() + "/./x");
    assert_int_equal(r.status, 2);
    expect_in(r, "-o and --report name the same file");
    r = run("centre " + observations() + " --json " + (t / "c").string() + " --plot " + (t / "c").string());
    assert_int_equal(r.status, 2);
    expect_in(r, "--json and --plot name the same file");
    expect_listing(t, "file.txt\n");
}

// synth's last file (test_points.json) cannot be replaced: a folder is there.
void test_synth_last_file_fails(void**)
{
    const fs::path t = fresh("synth");
    fs::create_directories(t / "s/test_points.json/x");
    const Run r = run("synth --views 3 -o " + (t / "s").string());
    assert_int_equal(r.status, 1);
    expect_in(r, "test_points.json");
    expect_in(r, "Is a directory");
    expect_listing(t, "file.txt\ns\ns/test_points.json\ns/test_points.json/x\n");
}

// undistort: the map cannot be written, or one image cannot be read: no image
// is written either.
void test_undistort_all_or_none(void**)
{
    const fs::path t = fresh("undistort");
    const std::string cam = (t / "cam.axc").string(), room = (t / "room.png").string();
    assert_int_equal(run("calibrate " + observations() + " --model central --dist-order 4 -o " + cam).status, 0);
    assert_int_equal(run("render " + cam + " --supersampling 1 -o " + room).status, 0);
    const std::string view = "undistort " + cam + " --size 160x120 ";
    Run r = run(view + room + " -o " + (t / "u").string() + " --export-map " + (t / "file.txt/m.axm").string());
    assert_int_equal(r.status, 1);
    expect_in(r, "file.txt/m.axm");
    r = run(view + room + " " + (t / "missing.png").string() + " -o " + (t / "u").string() + " --export-map " +
            (t / "m.axm").string());
    assert_int_equal(r.status, 1);
    expect_in(r, "1 of 2 images not undistorted");
    expect_listing(t, "cam.axc\nfile.txt\nroom.png\n");
    r = run(view + room + " -o " + (t / "u").string() + " --export-map " + (t / "m.axm").string());
    assert_int_equal(r.status, 0);
    assert_true(fs::exists(t / "u/room.png") && fs::exists(t / "m.axm"));
}

// centre --plot and --json; patterns' many files.
void test_centre_and_patterns(void**)
{
    const fs::path t = fresh("centre");
    Run r = run("centre " + observations() + " --surface 3:1 --plot " + (t / "p.png").string() + " --json " +
                (t / "file.txt/c.json").string());
    assert_int_equal(r.status, 1);
    fs::create_directories(t / "pat/patterns.json/x");
    r = run("patterns --screen 64x32 -o " + (t / "pat").string());
    assert_int_equal(r.status, 1);
    expect_listing(t, "file.txt\npat\npat/patterns.json\npat/patterns.json/x\n");
}

// SIGINT during synth --render (seconds of staged images): the process ends
// by the signal and leaves no temporary.
void test_interrupted_run_leaves_no_temporary(void**)
{
    const fs::path t = fresh("interrupt");
    const pid_t pid = fork();
    if (pid == 0) {
        signal(SIGINT, SIG_DFL);  // as from a terminal, not ignored as in a background job
        const int null = open("/dev/null", O_WRONLY);
        dup2(null, 1);
        dup2(null, 2);
        execl(AXCAM_BIN, AXCAM_BIN, "synth", "--views", "3", "--render", "checkerboard", "-o",
              (t / "s").c_str(), (char*)nullptr);
        _exit(127);
    }
    // until the first image is staged (its temporary exists); names only,
    // error codes, as files come and go meanwhile
    auto first_image_staged = [&] {
        std::error_code ec;
        for (fs::directory_iterator it(t / "s/images", ec), end; !ec && it != end; it.increment(ec))
            if (it->path().filename().string().rfind("view_000.png.tmp", 0) == 0) return true;
        return false;
    };
    bool staged = false;
    for (int k = 0; k < 600 && !staged; ++k) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        staged = first_image_staged();
    }
    kill(pid, SIGINT);
    int st = 0;
    waitpid(pid, &st, 0);
    assert_true(staged);
    assert_true(WIFSIGNALED(st) && WTERMSIG(st) == SIGINT);
    const std::string left = listing(t);
    if (left.find(".tmp") != std::string::npos) fail_msg("temporaries left:\n%s", left.c_str());
    assert_false(fs::exists(t / "s/observations.json"));
}

int setup(void**)
{
    std::string t = (fs::temp_directory_path() / "axcam-cli-outputs-XXXXXX").string();
    if (!mkdtemp(t.data())) return -1;
    root = t;
    return run("synth --views 8 -o " + (root / "s").string()).status;
}

int teardown(void**)
{
    fs::remove_all(root);
    return 0;
}

}  // namespace

int main()
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_calibrate_report_fails),
        cmocka_unit_test(test_failed_calibration_writes_nothing),
        cmocka_unit_test(test_same_path_twice),
        cmocka_unit_test(test_synth_last_file_fails),
        cmocka_unit_test(test_undistort_all_or_none),
        cmocka_unit_test(test_centre_and_patterns),
        cmocka_unit_test(test_interrupted_run_leaves_no_temporary),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
