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

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/imgcodecs.hpp>

#include "axcam.h"
#include "axcam_map.h"
#include "io/image_io.hpp"
#include "vision/board.hpp"
#include "core/model_math.hpp"
#include "support/ocamcalib_reference.h"
#include "support/run_axcam.hpp"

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

Run run(const std::string& args, const std::string& input = "")
{
    const std::string in = dir + "/stdin.txt";
    std::ofstream(in) << input;
    return run_axcam(args, in);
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
    assert_true(contains(r, "--views expects a whole number in [1, 100000]: 'many' is not a number"));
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
    const size_t at = r.out.find("commands:") + 9;
    std::istringstream in(r.out.substr(at, r.out.find('\n', at) - at));  // that line only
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
        {"project " + d + "/cam.axc -o " + d + "/p.txt", "unknown option -o; options: --rig"},  // stdout only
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
        {"calibrate " + obs + " --dist-order abc" + out, "--dist-order expects a whole number in [1, 10]: 'abc' is not a number"},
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

// ---- messages: nothing dropped or overwritten quietly, no library's raw log ----

bool exists(const std::string& path) { return std::ifstream(path).good(); }

// A ChArUco board drawn flat, 60 px squares: what detect finds whole.
void write_board_png(const std::string& path, const std::string& spec)
{
    const axcam::BoardSpec b = axcam::parse_board(spec);
    auto dict = cv::aruco::getPredefinedDictionary(axcam::aruco_dictionary_id(b.dictionary));
    auto board = cv::aruco::CharucoBoard::create(b.cols + 1, b.rows + 1, float(b.square_m), float(b.marker_m), dict);
    cv::Mat img;
    board->draw(cv::Size((b.cols + 1) * 60 + 80, (b.rows + 1) * 60 + 80), img, 40, 1);
    assert_true(cv::imwrite(path, img));
}

void write_grey_png(const std::string& path, unsigned w, unsigned h, uint8_t level)
{
    axcam::Image img;
    img.format = AXC_PIXEL_GREY;
    img.width = w;
    img.height = h;
    img.pixels.assign(size_t(w) * h, level);
    axcam::write_png(path, img);
}

// A line as a library prints it by itself: glog ("W1219 23:44:10.797245 ..."),
// OpenCV ("[ WARN:0@0.006] ..."), libpng, libjpeg.
bool raw_library_line(const Run& r)
{
    std::istringstream in(r.out);
    for (std::string line; std::getline(in, line);) {
        if (!line.rfind("[ WARN", 0) || !line.rfind("[ERROR", 0) || !line.rfind("libpng", 0) ||
            !line.rfind("Corrupt JPEG", 0))
            return true;
        if (line.size() > 5 && std::strchr("IWEF", line[0]) && std::isdigit(static_cast<unsigned char>(line[1])) &&
            std::isdigit(static_cast<unsigned char>(line[4])))
            return true;
    }
    return false;
}

// undistort d1/room.png d2/room.png: one output name for two images. Refused
// before anything is written (it said "2 of 2" and wrote one file).
void test_undistort_refuses_one_name_for_two_images(void**)
{
    const std::string cam = dir + "/undistort.axc", image = dir + "/room.png";  // test_undistort's
    std::system(("mkdir -p " + dir + "/d1 " + dir + "/d2 && cp " + image + " " + dir + "/d1/room.png && cp " + image +
                 " " + dir + "/d2/room.jpg").c_str());
    const Run r = run("undistort " + cam + " --size 64x48 " + dir + "/d1/room.png " + dir + "/d2/room.jpg -o " + dir +
                      "/same --export-map " + dir + "/same.axm");
    assert_int_equal(r.status, 2);
    assert_true(contains(r, (dir + "/d1/room.png and " + dir + "/d2/room.jpg would both be written to " + dir +
                             "/same/room.png").c_str()));
    assert_false(exists(dir + "/same/room.png"));
    assert_false(exists(dir + "/same.axm"));
}

// One small image named first does not decide the session's size: it is the
// one skipped, by name (it made every other image "of another size").
void test_detect_uses_the_majority_size(void**)
{
    const std::string d = dir + "/sizes";
    std::system(("mkdir -p " + d).c_str());
    write_grey_png(d + "/a_small.png", 50, 40, 128);
    write_board_png(d + "/b.png", "charuco:8x6:0.04");
    write_board_png(d + "/c.png", "charuco:8x6:0.04");
    Run r = run("detect " + d + "/a_small.png " + d + "/b.png " + d + "/c.png --board charuco:8x6:0.04 -o " + d +
                "/obs.json");
    if (r.status) std::printf("%s\n", r.out.c_str());
    assert_int_equal(r.status, 0);
    assert_true(contains(r, "a_small.png"));
    assert_true(contains(r, "skipped: image is 50x40, the other 2 image(s) 620x500"));
    assert_true(contains(r, "detect: 2 of 3 images used -> "));
    // two sizes, one image each: no camera to prefer, both named
    write_board_png(d + "/other.png", "charuco:6x5:0.04");
    r = run("detect " + d + "/b.png " + d + "/other.png --board charuco:8x6:0.04 -o " + d + "/obs2.json");
    assert_int_equal(r.status, 1);
    assert_true(contains(r, "none is the majority"));
    assert_true(contains(r, ("620x500: " + d + "/b.png").c_str()));
    assert_false(exists(d + "/obs2.json"));
}

// Every 64-bit seed is its own session (above 2^63 they all gave one); a
// seed outside 0..2^64-1 is refused.
void test_synth_seeds_are_64_bit(void**)
{
    const std::string d = dir + "/seeds";
    assert_int_equal(run("synth --views 1 --seed 9223372036854775808 -o " + d + "/a").status, 0);
    assert_int_equal(run("synth --views 1 --seed 9223372036854775809 -o " + d + "/b").status, 0);
    assert_int_equal(run("synth --views 1 --seed 18446744073709551615 -o " + d + "/c").status, 0);
    std::ifstream fa(d + "/a/observations.json"), fb(d + "/b/observations.json");
    const std::string a((std::istreambuf_iterator<char>(fa)), std::istreambuf_iterator<char>());
    const std::string b((std::istreambuf_iterator<char>(fb)), std::istreambuf_iterator<char>());
    assert_true(a.size() > 100);
    assert_true(a != b);
    assert_usage_errors(d, {
        {"synth --views 1 --seed 18446744073709551616 -o " + d + "/x", "--seed expects a whole number in [0, 18446744073709551615]"},
        {"synth --views 1 --seed -1 -o " + d + "/x", "got '-1'"},
        {"synth --views 1 --seed 1.5 -o " + d + "/x", "got '1.5'"},
    });
    assert_false(exists(d + "/x/observations.json"));
}

// detect says "-> FILE" only for a file it wrote, and names each unreadable
// image with its reason; the libraries' own lines (libpng, OpenCV) are not
// printed raw, and -v shows them as axcam's.
void test_detect_says_what_happened(void**)
{
    const std::string d = dir + "/unreadable";
    std::system(("mkdir -p " + d).c_str());
    write_grey_png(d + "/blank.png", 200, 150, 128);
    Run r = run("detect " + d + "/blank.png --board charuco:8x6:0.04 -o " + d + "/obs.json");
    assert_int_equal(r.status, 1);
    assert_false(contains(r, "->"));
    assert_true(contains(r, ("axcam detect: the board was found in none of the 1 image(s); " + d +
                             "/obs.json not written").c_str()));
    assert_false(exists(d + "/obs.json"));

    std::ofstream(d + "/junk.png") << "not an image";
    axcam::Image noise;  // a PNG cut in the middle of its pixels
    noise.format = AXC_PIXEL_GREY;
    noise.width = noise.height = 128;
    for (size_t k = 0; k < 128 * 128; ++k) noise.pixels.push_back(uint8_t(k * 2654435761u >> 24));
    axcam::write_png(d + "/cut.png", noise);
    assert_int_equal(truncate((d + "/cut.png").c_str(), 2000), 0);
    const std::string images = d + "/junk.png " + d + "/cut.png " + d + "/missing.png";
    r = run("detect " + images + " --board charuco:8x6:0.04 -o " + d + "/obs.json");
    assert_int_equal(r.status, 1);
    assert_true(contains(r, "none of the 3 image(s) could be read:"));
    assert_true(contains(r, (d + "/junk.png: cannot read the image: not an image file").c_str()));
    assert_true(contains(r, (d + "/cut.png: cannot read the image: corrupt or truncated image (libpng error").c_str()));
    assert_true(contains(r, (d + "/missing.png: cannot open: No such file or directory").c_str()));
    assert_false(raw_library_line(r));
    r = run("detect " + images + " --board charuco:8x6:0.04 -o " + d + "/obs.json -v");
    assert_true(contains(r, ("axcam: image " + d + "/cut.png: libpng error").c_str()));
    assert_false(raw_library_line(r));
}

// Ceres' glog lines (a camera that does not fit the corners: residuals not
// finite; a calibration whose covariance is singular) reach the terminal only
// with -v, and then as axcam's.
void test_ceres_log_lines_only_with_v(void**)
{
    const std::string d = options_session(), cam = d + "/cam.axc";  // cam.axc: another camera
    Run r = run("eval " + cam + " --truth " + d);
    assert_false(raw_library_line(r));
    assert_false(contains(r, "residual_block.cc"));
    r = run("eval " + cam + " --truth " + d + " -v");
    assert_true(contains(r, "axcam: ceres: warning (residual_block.cc:"));
    assert_false(raw_library_line(r));
    const std::string s = dir + "/twelve";
    assert_int_equal(run("synth --views 12 --seed 5 -o " + s).status, 0);
    r = run("report " + cam + " " + s + "/observations.json -o " + s + "/report");
    assert_false(raw_library_line(r));
    assert_false(contains(r, "residual_block.cc"));
    const std::string six = dir + "/six";
    assert_int_equal(run("synth --views 6 --seed 1 -o " + six).status, 0);
    r = run("calibrate " + six + "/observations.json --centre 0,0 -o " + six + "/cam.axc");
    assert_false(raw_library_line(r));
    assert_false(contains(r, "covariance_impl.cc"));
    r = run("calibrate " + six + "/observations.json --centre 0,0 -o " + six + "/cam.axc --verbose");
    assert_true(contains(r, "axcam: ceres: warning (covariance_impl.cc:"));
}

// info and convert say what the file is; centre with no views is a data error.
void test_files_are_named_for_what_they_are(void**)
{
    const std::string d = options_session(), cam = d + "/cam.axc";
    assert_int_equal(run("undistort " + cam + " --export-map " + d + "/view.axm").status, 0);
    Run r = run("info " + d + "/view.axm");
    assert_int_equal(r.status, 1);
    assert_true(contains(r, "view.axm: not an Axcam parameter file (bad magic): it is an Axcam map file (.axm)"));
    assert_false(contains(r, "AXC_FILE_MAX_SIZE"));
    r = run("info " + d + "/observations.json");
    assert_int_equal(r.status, 1);
    assert_true(contains(r, "observations.json: not an Axcam parameter file (bad magic): it is JSON text"));
    std::ofstream(d + "/hello.txt") << "hello\n";
    r = run("convert --from ocamcalib " + d + "/hello.txt -o " + d + "/x.axc");
    assert_int_equal(r.status, 1);
    assert_true(contains(r, "hello.txt: not an OCamCalib calib_results.txt: it does not begin"));
    assert_false(contains(r, "radial function unknown"));
    r = run("convert --from ocamcalib " + cam + " -o " + d + "/x.axc");
    assert_int_equal(r.status, 1);
    assert_true(contains(r, "cam.axc: not an OCamCalib calib_results.txt: it is an Axcam parameter file (.axc)"));
    assert_false(exists(d + "/x.axc"));
    std::ofstream(d + "/none.json") << "{\"image_width\": 100, \"image_height\": 100, \"views\": []}";
    r = run("centre " + d + "/none.json");
    assert_int_equal(r.status, 1);
    assert_true(contains(r, ("axcam centre: " + d + "/none.json: has no views").c_str()));
}

// A whole-number option is whole and in range (3.7 and 1e10 were cut to an
// int); a compound value has nothing after it (sscanf took "14x10junk").
void test_values_are_read_whole(void**)
{
    const std::string d = options_session(), obs = d + "/observations.json", out = " -o " + d + "/x.axc";
    const std::string synth = "synth --views 2 -o " + d + "/x ";
    assert_usage_errors(d, {
        {"synth --views 3.7 -o " + d + "/x", "--views expects a whole number in [1, 100000]: '3.7' is not a whole number"},
        {"synth --views 1e10 -o " + d + "/x", "--views expects a whole number in [1, 100000]: '1e10' is out of range"},
        {"calibrate " + obs + " --dist-order 2.5" + out, "--dist-order expects a whole number in [1, 10]"},
        {"undistort " + d + "/cam.axc --grid 2.5 --map mesh --export-map " + d + "/m.axm", "--grid expects a whole number in [1, 8]"},
        {synth + "--board 14x10junk", "--board expects COLSxROWS inner corners, each 2..1000, e.g. 14x10, got '14x10junk'"},
        {synth + "--board 14x10.5", "got '14x10.5'"},
        {synth + "--distance 0.3:1x", "--distance expects MIN:MAX in metres, e.g. 0.3:1, got '0.3:1x'"},
        {synth + "--distance nan:1", "got 'nan:1'"},
        {synth + "--dense 4junk", "--dense expects STEP[:SIGMA_MM], STEP >= 1 px and SIGMA_MM >= 0, e.g. 4:0.02, got '4junk'"},
        {synth + "--render charcuo", "--render: charuco, checkerboard or aprilgrid[:SPACING]"},
        {synth + "--render charuco --patterns 64x64junk", "--patterns expects WxH[:WMxHM[:P]]"},
        {synth + "--render charuco --patterns -5x10", "got '-5x10'"},
        {"centre " + obs + " --plot " + d + "/s.png --surface 9:2x", "--surface expects N:STEP"},
        {"centre " + obs + " --plot " + d + "/s.png --surface 9.5:2", "got '9.5:2'"},
    });
    assert_false(exists(d + "/x/observations.json"));
    assert_false(exists(d + "/m.axm"));
    assert_false(exists(d + "/s.png"));
}

// An option given twice: the last value is used, as getopt's tools do.
void test_last_value_wins(void**)
{
    const Run r = run("synth --views 5 --views 2 -o " + dir + "/twice");
    assert_int_equal(r.status, 0);
    assert_true(contains(r, "synth: 2 views"));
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
        cmocka_unit_test(test_undistort_refuses_one_name_for_two_images),
        cmocka_unit_test(test_detect_uses_the_majority_size),
        cmocka_unit_test(test_synth_seeds_are_64_bit),
        cmocka_unit_test(test_detect_says_what_happened),
        cmocka_unit_test(test_ceres_log_lines_only_with_v),
        cmocka_unit_test(test_files_are_named_for_what_they_are),
        cmocka_unit_test(test_values_are_read_whole),
        cmocka_unit_test(test_last_value_wins),
    };
    const int failed = cmocka_run_group_tests(tests, nullptr, nullptr);
    std::system(("rm -rf " + dir).c_str());
    return failed;
}
