// test_cli.cpp — the axcam program as a user runs it: help, exit codes, bad
// input with clear messages, project/unproject over stdin, info, and the exact
// OCamCalib import (cam2world to 1e-9 in double).
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "axcam.h"
#include "model_math.hpp"
#include "support/ocamcalib_reference.h"

// CMocka last: its macros (fail, ...) clash with the C++ library.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}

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
    for (const char* c : {"synth", "calibrate", "eval", "project", "unproject", "info", "convert"}) {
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

}  // namespace

int main()
{
    std::system(("rm -rf " + dir + " && mkdir -p " + dir).c_str());
    const CMUnitTest tests[] = {
        cmocka_unit_test(test_help_and_usage),
        cmocka_unit_test(test_bad_input_gets_clear_errors),
        cmocka_unit_test(test_synth_calibrate_eval_project),
        cmocka_unit_test(test_convert_ocamcalib_exact),
    };
    const int failed = cmocka_run_group_tests(tests, nullptr, nullptr);
    std::system(("rm -rf " + dir).c_str());
    return failed;
}
