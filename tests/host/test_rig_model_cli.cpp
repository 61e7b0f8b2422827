// axcam project / unproject --rig and axcam info on a camera with its rig
// pose: the program prints what the runtime's rig calls give.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "axcam.h"
#include "support/fixtures.h"
#include "support/run_axcam.hpp"

#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}

#include "support/temp_dir.hpp"

namespace {

// The non-central fixture yawed 90 degrees about y, 0.1 m along x.
axc_params posed_camera()
{
    axc_params p;
    fixture_params(FIXTURE_NONCENTRAL185, &p);
    p.has_pose = 1;
    p.rig_index = 2;
    const double R[9] = {0, 0, 1, 0, 1, 0, -1, 0, 0};
    for (int i = 0; i < 9; ++i) p.pose.rotation[i] = R[i];
    p.pose.translation[0] = 0.1;
    return p;
}

void put(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

bool contains(const Run& r, const std::string& s) { return r.out.find(s) != std::string::npos; }

void test_project_and_unproject_in_the_rig(void**)
{
    TempDir dir("axcam-rig-cli");
    const axc_params p = posed_camera();
    assert_int_equal(axc_params_write_file(&p, dir.file("cam.axc").c_str()), AXC_OK);
    axc_model m;
    assert_int_equal(axc_model_init(&m, &p), AXC_OK);
    // a rig-frame point in front of the yawed camera (along +x of the rig)
    put(dir.file("points"), "0.8 -0.1 0.2\n");
    Run r = run_axcam("project " + dir.file("cam.axc") + " --rig", dir.file("points"));
    assert_int_equal(r.status, 0);
    const float X[3] = {0.8f, -0.1f, 0.2f};
    float uv[2];
    assert_int_equal(axc_project_rig(&m, X, uv, nullptr), AXC_OK);
    double u = 0, v = 0;
    assert_int_equal(std::sscanf(r.out.c_str(), "%lf %lf", &u, &v), 2);
    assert_true(std::fabs(u - uv[0]) < 1e-5 && std::fabs(v - uv[1]) < 1e-5);
    // without --rig the same numbers are a camera-frame point: another pixel
    r = run_axcam("project " + dir.file("cam.axc"), dir.file("points"));
    double u0 = 0, v0 = 0;
    assert_int_equal(std::sscanf(r.out.c_str(), "%lf %lf", &u0, &v0), 2);
    assert_true(std::hypot(u0 - u, v0 - v) > 100);
    // the pixel's rig-frame ray passes through the point
    put(dir.file("pixels"), std::to_string(uv[0]) + " " + std::to_string(uv[1]) + "\n");
    r = run_axcam("unproject " + dir.file("cam.axc") + " --rig", dir.file("pixels"));
    assert_int_equal(r.status, 0);
    double o[3], d[3];
    assert_int_equal(std::sscanf(r.out.c_str(), "%lf %lf %lf %lf %lf %lf", &o[0], &o[1], &o[2], &d[0], &d[1], &d[2]),
                     6);
    const double q[3] = {X[0] - o[0], X[1] - o[1], X[2] - o[2]};
    const double c[3] = {q[1] * d[2] - q[2] * d[1], q[2] * d[0] - q[0] * d[2], q[0] * d[1] - q[1] * d[0]};
    assert_true(std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]) < 1e-5);  // distance of X from the ray, m
    assert_true(o[0] > 0.09);  // the origin moved with the pose
    // info names the pose
    r = run_axcam("info " + dir.file("cam.axc"));
    assert_true(contains(r, "rig pose (camera 2 -> rig): rotation 90.0000 deg, translation (0.100000, 0.000000"));
    r = run_axcam("info " + dir.file("cam.axc") + " --json");
    assert_true(contains(r, "\"rig_pose\""));
}

void test_rig_without_a_pose_is_refused(void**)
{
    TempDir dir("axcam-rig-cli");
    axc_params p;
    fixture_params(FIXTURE_NONCENTRAL185, &p);
    assert_int_equal(axc_params_write_file(&p, dir.file("alone.axc").c_str()), AXC_OK);
    put(dir.file("points"), "0 0 1\n");
    const Run r = run_axcam("project " + dir.file("alone.axc") + " --rig", dir.file("points"));
    assert_int_equal(r.status, 1);
    assert_true(contains(r, "alone.axc: no rig pose in the file"));
    assert_true(contains(run_axcam("info " + dir.file("alone.axc")), "rig pose: none"));
}

}  // namespace

int main()
{
    const CMUnitTest tests[] = {
        cmocka_unit_test(test_project_and_unproject_in_the_rig),
        cmocka_unit_test(test_rig_without_a_pose_is_refused),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
