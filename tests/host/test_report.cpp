// test_report.cpp — the calibration report on synthetic sessions: every file
// is written and readable, the numbers agree with the calibration, a good
// session raises no flag and the usual faults raise theirs.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "calib/calibrate.hpp"
#include "report/report.hpp"
#include "sim/synth.hpp"

// CMocka last: its macros (fail, ...) clash with the C++ library.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}

using namespace axcam;

namespace {

std::string fresh_dir(const std::string& name)
{
    const std::string d = "/tmp/axcam_test_report_" + std::to_string(getpid()) + "/" + name;
    std::filesystem::remove_all(d);
    return d;
}

struct Session {
    SynthResult synth;
    CalibrationResult result;
};

const Session& good_session()
{
    static const Session s = [] {
        SynthOptions o;
        o.lens = "fisheye185";
        o.views = 36;
        o.noise_px = 0.3;
        o.seed = 1;
        Session r;
        r.synth = synthesize(o);
        r.result = calibrate(r.synth.observations, CalibrationOptions());
        return r;
    }();
    return s;
}

ReportResult report(const Observations& obs, const CalibrationResult& r, const std::string& dir, bool refit = false)
{
    ReportInput in;
    in.camera = &r.params;
    in.observations = &obs;
    in.result = &r;
    if (!refit) in.poses = r.poses;
    ReportResult out = write_report(in, dir);
    std::printf("%s", out.summary.c_str());
    return out;
}

bool has_flag(const ReportResult& r, const std::string& id)
{
    return std::find(r.flags.begin(), r.flags.end(), id) != r.flags.end();
}

void test_good_session(void**)
{
    const Session& s = good_session();
    const std::string dir = fresh_dir("good");
    const ReportResult r = report(s.synth.observations, s.result, dir);
    for (const char* name : {"residuals.png", "residual_histogram.png", "coverage.png", "distortion.png",
                             "viewpoint_shift.png", "views.png"}) {
        const std::string p = dir + "/" + name;
        const cv::Mat img = cv::imread(p, cv::IMREAD_COLOR);
        std::printf("  %s: %d x %d\n", name, img.cols, img.rows);
        assert_false(img.empty());
        assert_true(img.cols >= 800 && img.cols <= 3000);
        assert_true(img.rows >= 400 && img.rows <= 2000);
        // not a blank canvas
        cv::Scalar mean, dev;
        cv::meanStdDev(img, mean, dev);
        assert_true(dev[0] > 5);
    }
    assert_true(std::filesystem::exists(dir + "/report.json"));
    assert_true(std::filesystem::exists(dir + "/summary.txt"));
    assert_int_equal(r.files.size(), 8);
    const nlohmann::json& j = r.json;
    assert_true(std::fabs(j["rms_px"].get<double>() - s.result.rms_px) < 1e-9);
    const auto& views = j["views"];
    assert_int_equal(views.size(), s.result.view_rms_px.size());
    for (size_t k = 0; k < views.size(); ++k) {
        if (!s.result.view_used[k]) continue;
        assert_true(std::fabs(views[k]["rms_px"].get<double>() - s.result.view_rms_px[k]) < 1e-9);
    }
    assert_int_equal(j["corners"]["unprojected"].get<int>(), 0);
    assert_int_equal(j["flags"].size(), 0);
    assert_true(r.flags.empty());
    assert_int_equal(j["parameters"].size(), s.result.parameter_names.size());
    // the file is the JSON returned
    std::FILE* f = std::fopen((dir + "/report.json").c_str(), "rb");
    assert_non_null(f);
    std::string text;
    char buf[4096];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
    std::fclose(f);
    assert_true(nlohmann::json::parse(text) == j);
}

// Poses re-fitted for the fixed camera: the RMS is the calibration's within 1 %.
void test_refit_poses(void**)
{
    const Session& s = good_session();
    const ReportResult r = report(s.synth.observations, s.result, fresh_dir("refit"), true);
    const double rms = r.json["rms_px"].get<double>();
    std::printf("  re-fitted RMS %.6f px, calibration %.6f px\n", rms, s.result.rms_px);
    assert_true(std::fabs(rms - s.result.rms_px) < 0.01 * s.result.rms_px);
    assert_string_equal(r.json["poses"].get<std::string>().c_str(), "refit");
    for (const auto& v : r.json["views"]) assert_true(v["posed"].get<bool>());
    // without a calibration result at all
    ReportInput in;
    in.camera = &s.result.params;
    in.observations = &s.synth.observations;
    const ReportResult bare = write_report(in, fresh_dir("bare"));
    assert_true(std::fabs(bare.json["rms_px"].get<double>() - rms) < 1e-9);
    assert_false(bare.json.contains("parameters"));
}

// Only corners within 40 deg of the axis: the periphery is empty.
void test_central_coverage_flagged(void**)
{
    SynthOptions o;
    o.lens = "fisheye185";
    o.views = 36;
    o.noise_px = 0.3;
    o.seed = 2;
    const SynthResult s = synthesize(o);
    Observations obs = s.observations;
    obs.views.clear();
    for (size_t j = 0; j < s.observations.views.size(); ++j) {
        View v = s.observations.views[j];
        v.corners.clear();
        const Pose& p = s.truth.poses[j];
        for (const Corner& c : s.observations.views[j].corners) {
            double P[3];
            for (int k = 0; k < 3; ++k) P[k] = p.R[3 * k] * c.X + p.R[3 * k + 1] * c.Y + p.t[k];
            if (std::atan2(std::hypot(P[0], P[1]), P[2]) < 40 * M_PI / 180) v.corners.push_back(c);
        }
        if (v.corners.size() >= 15) obs.views.push_back(v);
    }
    std::printf("  %zu views keep corners within 40 deg\n", obs.views.size());
    assert_true(obs.views.size() >= 6);
    CalibrationOptions co;
    co.model = ModelKind::central;
    co.shift_params = 0;
    const CalibrationResult r = calibrate(obs, co);
    const ReportResult rep = report(obs, r, fresh_dir("central"));
    assert_true(has_flag(rep, "coverage_periphery"));
    assert_false(has_flag(rep, "outlier_views"));
}

// One view's corners moved by 5 px (in scattered directions): that view is an outlier.
void test_outlier_view_flagged(void**)
{
    const Session& s = good_session();
    Observations obs = s.synth.observations;
    View& v = obs.views[5];
    for (size_t i = 0; i < v.corners.size(); ++i) {
        const double a = 2.399963 * double(i);  // golden angle: directions spread evenly
        v.corners[i].u += 5 * std::cos(a);
        v.corners[i].v += 5 * std::sin(a);
    }
    CalibrationOptions o;
    o.drop_gross_errors = false;  // by default the calibration drops that view's corners as gross errors
    const CalibrationResult r = calibrate(obs, o);
    const ReportResult rep = report(obs, r, fresh_dir("outlier"));
    assert_true(has_flag(rep, "outlier_views"));
    assert_true(rep.json["views"][5]["outlier"].get<bool>());
    int outliers = 0;
    for (const auto& w : rep.json["views"]) outliers += w.value("outlier", false);
    assert_int_equal(outliers, 1);
    assert_true(has_flag(rep, "outlier_corners"));
}

void test_bad_input(void**)
{
    const Session& s = good_session();
    ReportInput in;
    in.observations = &s.synth.observations;
    bool threw = false;
    try {
        write_report(in, fresh_dir("none"));
    } catch (const std::invalid_argument&) {
        threw = true;
    }
    assert_true(threw);
    in.camera = &s.result.params;
    in.poses.resize(3);
    threw = false;
    try {
        write_report(in, fresh_dir("none"));
    } catch (const std::invalid_argument&) {
        threw = true;
    }
    assert_true(threw);
}

// A camera valid to 1.5 px poses no view: nothing measured, nothing written
// (before: "0 residuals, RMS 0.0000 px" and every file). Valid to 500 px: the
// views it cannot pose are flagged.
void test_nothing_measured(void**)
{
    const Session& s = good_session();
    axc_params tiny = s.result.params;
    tiny.rho_max = 1.5;
    ReportInput in;
    in.camera = &tiny;
    in.observations = &s.synth.observations;
    const std::string d = fresh_dir("tiny");
    std::string what;
    try {
        write_report(in, d);
    } catch (const std::runtime_error& e) {
        what = e.what();
    }
    std::printf("  %s\n", what.c_str());
    assert_true(what.find("nothing could be measured: no view could be posed for the camera") == 0);
    assert_true(what.find("valid radius (1.5 px") != std::string::npos);
    assert_false(std::filesystem::exists(d));

    axc_params half = s.result.params;
    half.rho_max = 500;
    in.camera = &half;
    const ReportResult r = write_report(in, fresh_dir("half"));
    assert_true(has_flag(r, "unposed_views"));
    int unposed = 0;
    for (const auto& v : r.json["views"]) unposed += !v["posed"].get<bool>();
    assert_true(unposed > 0);
    assert_true(r.summary.find("FLAG unposed_views: " + std::to_string(unposed) + " of 36 view(s)") != std::string::npos);
    assert_false(has_flag(report(s.synth.observations, s.result, fresh_dir("good_refit"), true), "unposed_views"));
}

int teardown(void**)
{
    std::filesystem::remove_all("/tmp/axcam_test_report_" + std::to_string(getpid()));
    return 0;
}

}  // namespace

int main()
{
    const CMUnitTest tests[] = {
        cmocka_unit_test(test_good_session),
        cmocka_unit_test(test_refit_poses),
        cmocka_unit_test(test_central_coverage_flagged),
        cmocka_unit_test(test_outlier_view_flagged),
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_nothing_measured),
    };
    const int rc = cmocka_run_group_tests(tests, nullptr, nullptr);
    if (std::getenv("AXCAM_KEEP_REPORT") == nullptr) teardown(nullptr);
    return rc;
}
