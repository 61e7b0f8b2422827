// test_cli.cpp — the axcam program as a user runs it: help, exit codes, bad
// input with clear messages, project/unproject over stdin, info, and the exact
// OCamCalib import (cam2world to 1e-9 in double).
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iterator>
#include <vector>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>

#include "axcam.h"
#include "axcam_map.h"
#include "io/image_io.hpp"
#include "core/model_math.hpp"
#include "support/ocamcalib_reference.h"

// CMocka last: its macros (fail, ...) clash with the C++ library.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}
#include "support/host_asserts.hpp"

namespace {

// A folder of this process's own, so that parallel runs cannot collide.
const std::string dir = "/tmp/axcam-cli-test-" + std::to_string(getpid());

struct Run {
    int status;
    std::string out;  // stdout and stderr
};

Run run(const std::string& args, const std::string& input = "")
{
    const std::string in = dir + "/stdin.txt";
    std::ofstream(in) << input;
    const std::string cmd = std::string(AXCAM_BIN) + " " + args + " < " + in + " 2>&1";
    FILE* p = popen(cmd.c_str(), "r");
    std::string out;
    char buf[4096];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
    const int st = pclose(p);
    return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

bool contains(const Run& r, const char* s) { return r.out.find(s) != std::string::npos; }


void test_help_and_usage(void**)
{
    assert_int_equal(run("--help").status, 0);
    assert_int_equal(run("").status, 2);
    for (const char* c :
         {"synth", "calibrate", "eval", "project", "unproject", "info", "convert", "undistort", "render", "capture", "centre"}) {
        const Run r = run(std::string(c) + " --help");
        assert_int_equal(r.status, 0);
        assert_true(contains(r, "usage: axcam"));
    }
    const Run r = run("frobnicate");
    assert_int_equal(r.status, 2);
    assert_true(contains(r, "unknown command"));
}

void test_bad_input_gets_clear_errors(void**)
{
    Run r = run("calibrate /nonexistent.json -o " + dir + "/x.axc");
    assert_int_equal(r.status, 1);
    assert_true(contains(r, "/nonexistent.json"));
    r = run("synth --views many -o " + dir);
    assert_int_equal(r.status, 2);
    assert_true(contains(r, "--views expects a number"));
    r = run("info " + std::string(AXC_TEST_SOURCE_DIR) + "/test_model.c");  // not a parameter file
    assert_int_equal(r.status, 1);
    assert_true(contains(r, "bad magic"));
    std::ofstream(dir + "/bad.json") << "{\"image_width\": 100, \"views\": []}";
    r = run("calibrate " + dir + "/bad.json -o " + dir + "/x.axc");
    assert_int_equal(r.status, 1);
    assert_true(contains(r, "image_height"));
    std::ifstream none(dir + "/x.axc");
    assert_false(none.good());  // nothing written on failure
    // capture: no such camera (this machine has none), bad options
    r = run("capture --device /dev/video63 --board charuco:14x10:0.04 -o " + dir + "/cap");
    assert_int_equal(r.status, 1);
    assert_true(contains(r, "/dev/video63: cannot open"));
    r = run("capture --device /dev/video0 --board charuco:14x10:0.04 -o " + dir + "/cap --size 640by480");
    assert_int_equal(r.status, 2);
    assert_true(contains(r, "--size expects WxH"));
    r = run("capture --device /dev/video0 --board charuco:14x10:0.04 -o " + dir +
            "/cap --trigger gpiochip0:1 --button gpiochip0:2");
    assert_int_equal(r.status, 2);
    assert_true(contains(r, "at most one"));
    r = run("capture --device /dev/video0 --board charuco:14x10:0.04 -o " + dir + "/cap --trigger gpiochip0");
    assert_int_equal(r.status, 2);
    assert_true(contains(r, "CHIP:LINE"));
    r = run("capture --list --device /dev/video63");
    assert_int_equal(r.status, 0);
    assert_true(contains(r, "/dev/video63: cannot open"));
}

void test_synth_calibrate_eval_project(void**)
{
    Run r = run("synth --views 20 --noise 0.3 --seed 3 -o " + dir);
    assert_int_equal(r.status, 0);
    r = run("calibrate " + dir + "/observations.json -o " + dir + "/cam.axc --report " + dir + "/rep.json");
    assert_int_equal(r.status, 0);
    assert_true(contains(r, "RMS"));
    r = run("eval " + dir + "/cam.axc --truth " + dir + " --report " + dir + "/rep.json --json " + dir + "/e.json");
    assert_int_equal(r.status, 0);
    assert_true(contains(r, "principal point"));
    r = run("info " + dir + "/cam.axc --json");
    assert_int_equal(r.status, 0);
    assert_true(contains(r, "\"viewpoint_shift\""));
    // project: one good point, one behind the lens, one malformed line
    r = run("project " + dir + "/cam.axc", "0.1 0.2 1\n0 0 -1\nhello\n");
    assert_int_equal(r.status, 0);
    double u, v;
    assert_int_equal(std::sscanf(r.out.c_str(), "%lf %lf", &u, &v), 2);
    assert_true(contains(r, "nan nan outside the field of view"));
    assert_true(contains(r, "bad-input"));
    // unproject the pixel back: the ray passes through the point
    std::ostringstream px;
    px.precision(10);
    px << u << " " << v << "\n";
    r = run("unproject " + dir + "/cam.axc", px.str());
    double o[3], d[3];
    assert_int_equal(std::sscanf(r.out.c_str(), "%lf %lf %lf %lf %lf %lf", o, o + 1, o + 2, d, d + 1, d + 2), 6);
    const double s = (1 - o[2]) / d[2];  // reach z = 1
    assert_true(std::fabs(o[0] + s * d[0] - 0.1) < 1e-4 && std::fabs(o[1] + s * d[1] - 0.2) < 1e-4);
}

// Dense correspondences (computed as axcam decode would give them) through
// the centre search and RCC + refinement, as docs/rcc-calibration.md shows.
void test_dense_rcc_chain(void**)
{
    const std::string d = dir + "/dense";
    Run r = run("synth --lens fisheye185-central --views 5 --seed 2 --dense 16 -o " + d);
    assert_int_equal(r.status, 0);
    assert_true(contains(r, "dense correspondences"));
    r = run("centre " + d + "/dense.json --model central --truth " + d + " --plot " + d + "/surface.png --surface 9:2 --json " +
            d + "/centre.json");
    assert_int_equal(r.status, 0);
    double err = 1e9;
    const size_t at = r.out.find(" px from the true principal point");
    assert_true(at != std::string::npos);
    err = std::strtod(r.out.c_str() + r.out.rfind("centre: ", at) + 8, nullptr);
    assert_below(err, 0.5);
    assert_true(std::ifstream(d + "/surface.png").good());
    r = run("calibrate " + d + "/dense.json --model central --method rcc --centre search -o " + d +
            "/rcc.axc --report " + d + "/rcc.json");
    assert_int_equal(r.status, 0);
    r = run("eval " + d + "/rcc.axc --truth " + d + " --report " + d + "/rcc.json --json " + d + "/e.json");
    assert_int_equal(r.status, 0);
    std::ifstream ej(d + "/e.json");
    const std::string e((std::istreambuf_iterator<char>(ej)), std::istreambuf_iterator<char>());
    const size_t pp = e.find("\"principal_point_px\":");
    assert_true(pp != std::string::npos);
    assert_below(std::strtod(e.c_str() + pp + 21, nullptr), 0.5);
    r = run("calibrate " + dir + "/observations.json --method rcc -o " + d + "/x.axc");  // sparse corners
    assert_int_equal(r.status, 1);
    assert_true(contains(r, "RCC needs dense correspondences"));
}

// OCamCalib's cam2world (its C reference code's equations) against the
// imported model, in double: the import is exact.
void test_convert_ocamcalib_exact(void**)
{
    const std::string src = std::string(AXC_TEST_SOURCE_DIR) + "/../examples/ocamcalib_fisheye2.txt";
    Run r = run("convert --from ocamcalib " + src + " -o " + dir + "/ocam.axc");
    assert_int_equal(r.status, 0);
    axc_params p;
    assert_int_equal(axc_params_read_file(&p, (dir + "/ocam.axc").c_str()), AXC_OK);
    const axcam::Intrinsics<double> m = axcam::intrinsics_from_params(p);
    double worst = 0;
    for (int row = 0; row < 480; row += 8)
        for (int col = 0; col < 748; col += 8) {
            double r[3];
            ocam_cam2world(row, col, r);
            const double ocam[3] = {r[1], r[0], -r[2]};  // in Axcam's frame
            const double uv[2] = {double(col), double(row)};
            double origin[3], dir3[3];
            if (!axcam::unproject(m, uv, origin, dir3)) continue;
            for (int k = 0; k < 3; ++k) worst = std::fmax(worst, std::fabs(dir3[k] - ocam[k]));
        }
    std::printf("  OCamCalib cam2world vs imported model (double): %.2e\n", worst);
    assert_true(worst < 1e-9);
    r = run("convert --from ocamcalib /nonexistent.txt -o " + dir + "/o.axc");
    assert_int_equal(r.status, 1);
}

// axcam render + undistort on the example camera: the PNG is the view's size,
// its pixels are the source image sampled where the runtime's exact map says
// (bilinear, within 1 grey level: the map is rounded to 1/32 px), the map file
// decodes, and bad input is reported.
void test_undistort(void**)
{
    const std::string root = std::string(AXC_TEST_SOURCE_DIR) + "/..";
    const std::string cam = dir + "/undistort.axc", image = dir + "/room.png";
    Run r = run("convert --from ocamcalib " + root + "/examples/ocamcalib_fisheye2.txt -o " + cam);
    assert_int_equal(r.status, 0);
    r = run("render " + cam + " --supersampling 2 -o " + image);
    assert_int_equal(r.status, 0);
    r = run("undistort " + cam + " --view perspective --fov 100 --size 320x240 " + image + " -o " + dir +
            "/undistorted --export-map " + dir + "/view.axm");
    if (r.status) std::printf("%s\n", r.out.c_str());
    assert_int_equal(r.status, 0);
    const axcam::Image out = axcam::read_image(dir + "/undistorted/room.png");
    const axcam::Image src = axcam::read_image(image);
    {
        // The render: the centre of a light and of a dark square of the front
        // wall (z = 3 m, squares of 0.25 m, levels 190 and 45 on that face),
        // projected by the model, show those levels.
        axc_params cp;
        axc_model cm;
        assert_int_equal(axc_params_read_file(&cp, cam.c_str()), AXC_OK);
        assert_int_equal(axc_model_init(&cm, &cp), AXC_OK);
        const float light[3] = {0.125f, 0.125f, 3.0f}, dark[3] = {0.375f, 0.125f, 3.0f};
        float ul[2], ud[2];
        assert_int_equal(axc_project(&cm, light, ul, nullptr), AXC_OK);
        assert_int_equal(axc_project(&cm, dark, ud, nullptr), AXC_OK);
        auto level = [&](const float uv[2]) {
            return int(src.pixels[size_t(std::lround(uv[1])) * src.width + size_t(std::lround(uv[0]))]);
        };
        assert_int_equal(src.width, 748);
        assert_int_equal(level(ul), 190);
        assert_int_equal(level(ud), 45);
    }
    assert_int_equal(out.width, 320);
    assert_int_equal(out.height, 240);
    assert_int_equal(out.format, AXC_PIXEL_GREY);

    axc_params p;
    axc_model m;
    axc_view v;
    assert_int_equal(axc_params_read_file(&p, cam.c_str()), AXC_OK);
    assert_int_equal(axc_model_init(&m, &p), AXC_OK);
    assert_int_equal(axc_view_init(&v, AXC_VIEW_PERSPECTIVE, 320, 240, 100.0f), AXC_OK);
    int checked = 0;
    double worst = 0;
    for (int y = 0; y < 240; y += 7)
        for (int x = 0; x < 320; x += 7) {
            const float vp[2] = {float(x), float(y)};
            float sp[2];
            if (axc_view_source_pixel(&m, &v, vp, sp)) continue;
            const int x0 = int(std::floor(sp[0])), y0 = int(std::floor(sp[1]));
            if (x0 < 0 || y0 < 0 || x0 + 1 >= int(src.width) || y0 + 1 >= int(src.height)) continue;
            const double a = sp[0] - x0, b = sp[1] - y0;
            auto at = [&](int xx, int yy) { return double(src.pixels[size_t(yy) * src.width + xx]); };
            const double want = (1 - b) * ((1 - a) * at(x0, y0) + a * at(x0 + 1, y0)) +
                                b * ((1 - a) * at(x0, y0 + 1) + a * at(x0 + 1, y0 + 1));
            worst = std::fmax(worst, std::fabs(out.pixels[size_t(y) * 320 + x] - want));
            ++checked;
        }
    std::printf("  undistort: %d pixels checked against the exact map, worst %.2f grey levels\n", checked, worst);
    assert_true(checked > 1000);
    // 1/32 px of map rounding on an edge of 255 levels per pixel is ~8 levels
    // at worst; a smooth image region gives < 1. The bound is the former.
    assert_true(worst <= 8.5);

    std::ifstream f(dir + "/view.axm", std::ios::binary);
    std::vector<char> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    std::vector<uint32_t> aligned((bytes.size() + 3) / 4);
    std::memcpy(aligned.data(), bytes.data(), bytes.size());
    axc_map map;
    assert_int_equal(axc_map_decode(&map, aligned.data(), bytes.size()), AXC_OK);
    assert_int_equal(map.width, 320);
    assert_int_equal(map.source_width, 748);

    r = run("undistort " + cam + " /nonexistent.png -o " + dir + "/u2");
    assert_int_equal(r.status, 1);
    assert_true(contains(r, "/nonexistent.png"));
    axcam::Image small;
    small.format = AXC_PIXEL_GREY;
    small.width = 10;
    small.height = 10;
    small.pixels.assign(100, 7);
    axcam::write_png(dir + "/small.png", small);
    r = run("undistort " + cam + " " + dir + "/small.png -o " + dir + "/u2");
    assert_int_equal(r.status, 1);
    assert_true(contains(r, "the camera's is 748x480"));
    r = run("undistort " + cam + " --view sideways " + image + " -o " + dir + "/u2");
    assert_int_equal(r.status, 2);
    r = run("undistort " + cam + " --depth -1 " + image + " -o " + dir + "/u2");
    assert_int_equal(r.status, 2);
    r = run("undistort " + cam + " --view perspective --fov 200 " + image + " -o " + dir + "/u2");
    assert_int_equal(r.status, 2);
    assert_true(contains(r, "view:"));
}

// The commands that `axcam --help` lists.
std::vector<std::string> command_names()
{
    const Run r = run("--help");
    std::istringstream in(r.out.substr(r.out.find("commands:") + 9));
    std::vector<std::string> names;
    for (std::string w; in >> w;) names.push_back(w);
    assert_true(names.size() >= 15);
    return names;
}

// Every --word a command's help mentions is one it accepts: the lists in the
// command registry cannot drift from the help. Each is given a value, then an
// option no command has: parse() stops at the first it refuses, so the
// message must name the unknown one.
void test_help_options_are_accepted(void**)
{
    for (const std::string& c : command_names()) {
        const std::string help = run(c + " --help").out;
        std::string args;
        for (size_t at = help.find("--"); at != std::string::npos; at = help.find("--", at + 2)) {
            size_t end = at + 2;
            while (end < help.size() && (std::isalnum(static_cast<unsigned char>(help[end])) || help[end] == '-')) ++end;
            if (end > at + 2) args += " " + help.substr(at, end - at) + " 1";
        }
        const Run r = run(c + args + " --no-such-option");
        if (!contains(r, "unknown option --no-such-option")) std::printf("axcam %s%s:\n%s\n", c.c_str(), args.c_str(), r.out.c_str());
        assert_int_equal(r.status, 2);
        assert_true(contains(r, "unknown option --no-such-option"));
    }
}

// A small session and a camera for the option tests: DIR/options/observations.json, cam.axc.
std::string options_session()
{
    const std::string d = dir + "/options";
    static bool made = false;
    if (!made) {
        assert_int_equal(run("synth --views 3 --seed 4 -o " + d).status, 0);
        assert_int_equal(run("convert --from ocamcalib " + std::string(AXC_TEST_SOURCE_DIR) +
                             "/../examples/ocamcalib_fisheye2.txt -o " + d + "/cam.axc").status, 0);
        made = true;
    }
    return d;
}

// Each of cases exits 2 (a usage error) with its message, and writes no DIR/x.axc.
void assert_usage_errors(const std::string& d, const std::vector<std::pair<std::string, std::string>>& cases)
{
    for (const auto& [args, message] : cases) {
        const Run r = run(args);
        if (!contains(r, message.c_str())) std::printf("axcam %s:\n%s\n", args.c_str(), r.out.c_str());
        assert_int_equal(r.status, 2);
        assert_true(contains(r, message.c_str()));
    }
    assert_false(std::ifstream(d + "/x.axc").good());
}

// An unknown option is refused by every command: exit 2, named, the valid
// ones listed; a close name gets a suggestion, and nothing is written.
void test_unknown_options_are_refused(void**)
{
    for (const std::string& c : command_names()) {
        Run r = run(c + " --frobnicate");
        assert_int_equal(r.status, 2);
        assert_true(contains(r, ("axcam " + c + ": unknown option --frobnicate").c_str()));
        assert_true(contains(r, "; options:"));
    }
    const std::string d = options_session();
    assert_usage_errors(d, {
        {"calibrate " + d + "/observations.json --modle central -o " + d + "/x.axc",
         "unknown option --modle (did you mean --model?); options: --board, --centre, --compare,"},
        {"info " + d + "/cam.axc --jsno", "unknown option --jsno (did you mean --json?); options: --json"},
        {"project " + d + "/cam.axc -o " + d + "/p.txt", "unknown option -o; options: none"},  // stdout only
        {"eval " + d + "/cam.axc -x", "unknown option -x"},                                      // one dash too
    });
}

// Malformed values: exit 2, the option named.
void test_malformed_values_are_refused(void**)
{
    const std::string d = options_session(), obs = d + "/observations.json", out = " -o " + d + "/x.axc";
    assert_usage_errors(d, {
        {"detect a.png -o " + d + "/o.json --board", "--board needs a value"},  // at the end of the line
        {"calibrate " + obs + " --model --linear-only" + out, "--model needs a value"},
        {"calibrate " + obs + " --compare=no" + out, "--compare takes no value"},
        {"calibrate " + obs + " --dist-order abc" + out, "--dist-order expects a number: 'abc' is not a number"},
        {"undistort " + d + "/cam.axc --size 12 --export-map " + d + "/m.axm", "--size expects WxH"},
        {"patterns --screen 12 -o " + d + "/pat", "--screen expects WxH"},
    });
}

// The messages say what is wrong: a size above the limit is too large, not
// malformed; nan is not finite; 1e39 is a number but beyond float.
void test_messages_say_what_is_wrong(void**)
{
    const std::string d = options_session(), obs = d + "/observations.json", out = " -o " + d + "/x.axc";
    const std::string cam = d + "/cam.axc", too_large = "--size 100000x100000 is too large: at most 65535 px a side";
    assert_usage_errors(d, {
        {"capture --device /dev/video0 --board charuco:14x10:0.04 -o " + d + "/cap --size 100000x100000", too_large},
        {"undistort " + cam + " --size 100000x100000 --export-map " + d + "/m.axm", too_large},
        {"calibrate " + obs + " --centre nan,1" + out, "--centre nan,1: 'nan' is not a finite number"},
        {"calibrate " + obs + " --centre 1,2px" + out, "--centre 1,2px: '2px' is not a number"},
    });
    Run r = run("project " + cam, "1e39 0 1\nnan 0 1\n0.1 0.2 1\n");
    assert_int_equal(r.status, 0);
    assert_true(contains(r, "line 1: 1e39 is out of the float range"));
    assert_true(contains(r, "line 2: 'nan' is not a finite number"));
    assert_false(contains(r, "NaN or infinite"));
    assert_false(contains(r, "expected 3 numbers"));
    r = run("unproject " + cam, "inf 3\n");
    assert_true(contains(r, "line 1: 'inf' is not a finite number"));
}

}  // namespace

int main()
{
    std::system(("rm -rf " + dir + " && mkdir -p " + dir).c_str());
    const CMUnitTest tests[] = {
        cmocka_unit_test(test_help_and_usage),
        cmocka_unit_test(test_bad_input_gets_clear_errors),
        cmocka_unit_test(test_synth_calibrate_eval_project),
        cmocka_unit_test(test_dense_rcc_chain),
        cmocka_unit_test(test_convert_ocamcalib_exact),
        cmocka_unit_test(test_undistort),
        cmocka_unit_test(test_help_options_are_accepted),
        cmocka_unit_test(test_unknown_options_are_refused),
        cmocka_unit_test(test_malformed_values_are_refused),
        cmocka_unit_test(test_messages_say_what_is_wrong),
    };
    const int failed = cmocka_run_group_tests(tests, nullptr, nullptr);
    std::system(("rm -rf " + dir).c_str());
    return failed;
}
