// test_gray_code.cpp — Gray-code screen correspondences (gray_code.*,
// render_screen.*): the code itself, the sequence and its JSON, exact decoding
// with an identity (and a 3x magnifying) camera, decoding of patterns rendered
// through the fisheye185 truth lens (at quarter resolution, with blur,
// vignetting and noise) against the true ray–screen intersections, masking
// of pixels that do not see the screen, and error paths.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "axcam.h"

#include <sys/wait.h>
#include <unistd.h>

#include "vision/gray_code.hpp"
#include "io/image_io.hpp"
#include "io/json_io.hpp"
#include "core/model_math.hpp"
#include "sim/render_chart.hpp"
#include "sim/render_screen.hpp"
#include "sim/synth.hpp"
#include "sim/truth_lens.hpp"

// CMocka last: it defines macros (fail, ...) that clash with the C++ library.
#include <cstdarg>
#include <cstddef>
#include <csetjmp>
#include <cstdint>
extern "C" {
#include <cmocka.h>
}
#include "support/host_asserts.hpp"

using namespace axcam;

namespace {

std::vector<Image> screen_frames(const PatternSequence& seq)
{
    std::vector<Image> v;
    for (size_t k = 0; k < seq.frames.size(); ++k) v.push_back(pattern_image(seq, k));
    return v;
}

// Each screen pixel as s x s camera pixels.
Image magnify(const Image& im, uint32_t s)
{
    Image out = im;
    out.width = im.width * s;
    out.height = im.height * s;
    out.pixels.assign(size_t(out.width) * out.height, 0);
    for (uint32_t y = 0; y < out.height; ++y)
        for (uint32_t x = 0; x < out.width; ++x)
            out.pixels[size_t(y) * out.width + x] = im.pixels[size_t(y / s) * im.width + x / s];
    return out;
}

// The lens at a lower resolution: the same angles on fewer, larger pixels.
TruthLens scaled(TruthLens lens, double s)
{
    lens.image_width = int(std::lround(lens.image_width * s));
    lens.image_height = int(std::lround(lens.image_height * s));
    lens.cx = (lens.cx + 0.5) * s - 0.5;
    lens.cy = (lens.cy + 0.5) * s - 0.5;
    for (double& r : lens.radius_px) r *= s;
    lens.image_circle_px *= s;
    return lens;
}

double quantile(std::vector<double> v, double q)
{
    std::sort(v.begin(), v.end());
    return v.empty() ? NAN : v[std::min(v.size() - 1, size_t(q * double(v.size())))];
}

void test_gray_code_roundtrip(void** state)
{
    (void)state;
    for (uint32_t n = 0; n < 70000; ++n) {
        assert_int_equal(gray_decode(gray_encode(n)), n);
        const uint32_t changed = gray_encode(n) ^ gray_encode(n + 1);
        assert_int_equal(changed & (changed - 1), 0);  // neighbours differ in one bit
    }
}

void test_sequence_and_json(void** state)
{
    (void)state;
    const PatternSequence s = make_pattern_sequence(1920, 1080, 8);
    assert_int_equal(s.cell_px, 4);
    assert_int_equal(s.bits[0], 9);  // 480 cells
    assert_int_equal(s.bits[1], 9);  // 270 cells
    assert_int_equal(s.frames.size(), 2 + 2 * 9 + 2 * 9);
    assert_int_equal(s.frames[0].kind, PatternFrame::White);
    assert_int_equal(s.frames[1].kind, PatternFrame::Black);
    assert_string_equal(s.frames[2].file.c_str(), "pattern_002.png");
    assert_int_equal(s.frames[3].inverse_of, 2);
    // the finest x pattern: stripes 8 px wide
    const Image fine = pattern_image(s, 2 + 2 * 8);
    assert_int_equal(s.frames[2 + 2 * 8].bit, 0);
    int runs = 1;
    for (uint32_t x = 1; x < 64; ++x) runs += fine.pixels[x] != fine.pixels[x - 1];
    assert_true(runs >= 8 && runs <= 9);
    const PatternSequence r = parse_pattern_sequence(pattern_sequence_json(s), "p.json");
    assert_int_equal(r.frames.size(), s.frames.size());
    assert_int_equal(r.cell_px, 4);
    for (size_t k = 0; k < s.frames.size(); ++k) {
        assert_string_equal(r.frames[k].file.c_str(), s.frames[k].file.c_str());
        assert_int_equal(r.frames[k].bit, s.frames[k].bit);
        assert_int_equal(r.frames[k].inverse_of, s.frames[k].inverse_of);
    }
}

void test_identity_camera_exact(void** state)
{
    (void)state;
    for (uint32_t mag : {1u, 3u}) {
        const PatternSequence seq = make_pattern_sequence(100, 60, 2);
        std::vector<Image> caps = screen_frames(seq);
        for (Image& c : caps) c = magnify(c, mag);
        const DecodedScreen d = decode_patterns(seq, caps);
        assert_int_equal(d.valid_pixels, size_t(d.width) * d.height);
        size_t refined = 0;
        for (uint32_t v = 0; v < d.height; ++v)
            for (uint32_t u = 0; u < d.width; ++u) {
                const size_t i = size_t(v) * d.width + u;
                assert_int_equal(d.cell[0][i], int(u / mag));
                assert_int_equal(d.cell[1][i], int(v / mag));
                if (std::isnan(d.x[i])) continue;
                ++refined;
                // camera pixel u sees screen x = (u - (mag - 1) / 2) / mag
                assert_near(d.x[i], (u - (mag - 1) / 2.0) / mag, 1e-3);
                assert_near(d.y[i], (v - (mag - 1) / 2.0) / mag, 1e-3);
            }
        // all but the screen's first and last cells of each axis
        assert_int_equal(refined, size_t(98 * mag) * (58 * mag));
        const View view = dense_view(d, seq, 0.5, 0.3, "v", 4);
        assert_true(!view.corners.empty());
        const Corner& c = view.corners.front();
        assert_near(c.X, (c.u - (mag - 1) / 2.0) / mag * 0.005, 1e-6);
        assert_near(c.Y, (c.v - (mag - 1) / 2.0) / mag * 0.005, 1e-6);
    }
}

// The fisheye: a few synthetic poses, the screen where the chart was.
struct FisheyeCase {
    SynthResult session;
    ScreenSpec screen;
    TruthLens lens;
};

FisheyeCase fisheye_case(double scale, ScreenSpec screen)
{
    SynthOptions so;
    so.views = 2;
    so.heldout_views = 0;
    so.test_points_per_depth = 1;
    so.seed = 7;
    FisheyeCase f;
    f.session = synthesize(so);
    f.screen = screen;
    f.lens = scaled(f.session.truth.lens, scale);
    return f;
}

struct FisheyeStats {
    size_t refined = 0, masked_wrongly = 0, seen_inside = 0, valid_inside = 0;
    double median_px = NAN, p95_px = NAN, bias_x = NAN, bias_y = NAN;
};

FisheyeStats fisheye_decode(double scale, const ScreenSpec& screen, uint32_t min_stripe_px, int step)
{
    const FisheyeCase f = fisheye_case(scale, screen);
    const auto t0 = std::chrono::steady_clock::now();
    const ScreenRenderer renderer(chart_camera(f.lens), f.screen);
    // finest stripes 8 mm: >= ~2.5 camera px at quarter resolution
    const PatternSequence seq = make_pattern_sequence(f.screen.width_px, f.screen.height_px, min_stripe_px);
    const std::vector<Image> frames = screen_frames(seq);
    ChartRenderOptions ro;  // defaults: 4x4 supersampling, blur 0.6 px, noise 2 levels, vignetting
    ro.supersampling = 3;
    std::vector<double> err_px, err_x, err_y;
    size_t masked_wrongly = 0, seen_inside = 0, valid_inside = 0;
    for (size_t j = 0; j < f.session.truth.poses.size(); ++j) {
        const Pose& pose = f.session.truth.poses[j];
        const ScreenRenderer::Prepared at = renderer.prepare(pose);
        std::vector<Image> caps;
        for (size_t k = 0; k < frames.size(); ++k) {
            ro.seed = 100 * j + k;
            caps.push_back(renderer.render(at, frames[k], ro));
        }
        DecodeOptions dopt;
        dopt.step = step;
        const DecodedScreen d = decode_patterns(seq, caps, dopt);
        // the true screen point of every pixel, and whether it is on the active area
        const uint32_t W = d.width, H = d.height;
        std::vector<double> truth(2 * size_t(W) * H, NAN);
        std::vector<uint8_t> on(size_t(W) * H, 0);
        for (uint32_t v = 0; v < H; ++v)
            for (uint32_t u = 0; u < W; ++u) {
                const size_t i = size_t(v) * W + u;
                double* xy = &truth[2 * i];
                if (!renderer.screen_point(pose, u, v, xy)) xy[0] = xy[1] = NAN;
                on[i] = !std::isnan(xy[0]) && xy[0] > -0.5 && xy[1] > -0.5 && xy[0] < f.screen.width_px - 0.5 &&
                        xy[1] < f.screen.height_px - 0.5;
            }
        for (uint32_t v = 0; v < H; ++v)
            for (uint32_t u = 0; u < W; ++u) {
                const size_t i = size_t(v) * W + u;
                const bool valid = d.cell[0][i] >= 0 && d.cell[1][i] >= 0;
                const double* xy = &truth[2 * i];
                const bool sees = !std::isnan(xy[0]);
                // no pixel within 2 px sees the active area (blur, pixel area): must be masked
                bool near = false;
                for (int dv = -2; dv <= 2; ++dv)
                    for (int du = -2; du <= 2; ++du) {
                        const long uu = long(u) + du, vv = long(v) + dv;
                        if (uu >= 0 && vv >= 0 && uu < long(W) && vv < long(H)) near = near || on[size_t(vv) * W + size_t(uu)];
                    }
                if (!near && valid) ++masked_wrongly;
                const bool inside = sees && xy[0] > 16 && xy[1] > 16 && xy[0] < f.screen.width_px - 16 &&
                                    xy[1] < f.screen.height_px - 16;
                seen_inside += inside;
                valid_inside += inside && valid;
                if (std::isnan(d.x[i]) || !sees) continue;
                err_x.push_back(d.x[i] - xy[0]);
                err_y.push_back(d.y[i] - xy[1]);
                err_px.push_back(std::hypot(d.x[i] - xy[0], d.y[i] - xy[1]));
            }
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    FisheyeStats st;
    st.refined = err_px.size();
    st.masked_wrongly = masked_wrongly;
    st.seen_inside = seen_inside;
    st.valid_inside = valid_inside;
    st.median_px = quantile(err_px, 0.5);
    st.p95_px = quantile(err_px, 0.95);
    st.bias_x = quantile(err_x, 0.5);
    st.bias_y = quantile(err_y, 0.5);
    const double mm = 1000 * f.screen.width_m / f.screen.width_px;
    std::printf("fisheye185 @ %dx%d, %zu views, screen %ux%u px (%.3f mm), narrowest stripes %u px, step %d: "
                "%zu refined pixels, error median %.3f px (%.3f mm) p95 %.3f px (%.3f mm); median x %.3f y %.3f px; "
                "valid %zu / %zu inside; %zu wrongly valid; %.1f s\n",
                f.lens.image_width, f.lens.image_height, f.session.truth.poses.size(), f.screen.width_px,
                f.screen.height_px, mm, min_stripe_px, step, st.refined, st.median_px, st.median_px * mm, st.p95_px,
                st.p95_px * mm, st.bias_x, st.bias_y, valid_inside, seen_inside, masked_wrongly, secs);
    return st;
}

// (b) and (c): quarter resolution (612x512), 1 mm screen pixels over the
// board's inner-corner area, narrowest stripes 8 px (>= ~2.5 camera px).
void test_fisheye_render_decode(void** state)
{
    (void)state;
    const FisheyeStats st = fisheye_decode(0.25, {520, 360, 0.52, 0.36}, 8, 2);
    assert_above(double(st.refined), 5000);
    assert_below(st.median_px, 0.35);
    assert_below(st.p95_px, 1.0);
    assert_below(std::fabs(st.bias_x), 0.1);
    assert_below(std::fabs(st.bias_y), 0.1);
    // (c) masking
    assert_int_equal(st.masked_wrongly, 0);
    assert_above(double(st.valid_inside), 0.8 * double(st.seen_inside));
}

// AXCAM_GRAY_FULLRES=1: the full 2448x2048 image, a 1920x1080 screen of
// 0.52 m (0.27 mm pixels), narrowest stripes 8 px; prints, does not assert.
void test_fisheye_fullres(void** state)
{
    (void)state;
    if (!std::getenv("AXCAM_GRAY_FULLRES")) {
        skip();
        return;
    }
    fisheye_decode(1.0, {1920, 1080, 0.52, 0.2925}, 8, 4);
}

void test_errors(void** state)
{
    (void)state;
    const PatternSequence seq = make_pattern_sequence(40, 30, 2);
    std::vector<Image> caps = screen_frames(seq);
    // wrong number of captures
    std::vector<Image> fewer(caps.begin(), caps.end() - 1);
    bool threw = false;
    try {
        decode_patterns(seq, fewer);
    } catch (const std::invalid_argument& e) {
        threw = std::string(e.what()).find("captures") != std::string::npos;
    }
    assert_true(threw);
    // mixed sizes
    std::vector<Image> mixed = caps;
    mixed[5] = magnify(mixed[5], 2);
    threw = false;
    try {
        decode_patterns(seq, mixed);
    } catch (const std::invalid_argument& e) {
        threw = std::string(e.what()).find("capture 5") != std::string::npos;
    }
    assert_true(threw);
    // no contrast: nothing valid
    std::vector<Image> flat = caps;
    for (Image& c : flat) std::fill(c.pixels.begin(), c.pixels.end(), 128);
    assert_int_equal(decode_patterns(seq, flat).valid_pixels, 0);
    // bad sequences and JSON
    threw = false;
    try {
        make_pattern_sequence(640, 480, 3);
    } catch (const std::invalid_argument& e) {
        threw = true;
    }
    assert_true(threw);
    threw = false;
    try {
        parse_pattern_sequence("{\"screen\": 3}", "p.json");
    } catch (const std::runtime_error& e) {
        threw = std::string(e.what()).rfind("p.json: ", 0) == 0;
    }
    assert_true(threw);
    std::string text = pattern_sequence_json(seq);
    const size_t at = text.find("\"inverse_of\": 2");
    assert_true(at != std::string::npos);
    text.replace(at, 15, "\"inverse_of\": 0");
    threw = false;
    try {
        parse_pattern_sequence(text, "p.json");
    } catch (const std::runtime_error& e) {
        threw = true;
    }
    assert_true(threw);
    threw = false;
    try {
        dense_view(decode_patterns(seq, caps), seq, 0, 0.3, "v", 8);
    } catch (const std::invalid_argument& e) {
        threw = true;
    }
    assert_true(threw);
}

// The command line: patterns, decode of an identity "camera", and its errors
// (exit 1 with a message). Skipped if the axcam program is not built.
int run(const std::string& args, std::string* output = nullptr)
{
    const std::string out = 
        (std::filesystem::temp_directory_path() / ("axcam-gray-code-" + std::to_string(getpid()) + ".txt")).string();
    const int status = std::system((std::string(AXCAM_BIN) + " " + args + " > " + out + " 2>&1").c_str());
    if (output) {
        std::FILE* f = std::fopen(out.c_str(), "r");
        output->clear();
        char buf[512];
        while (f && std::fgets(buf, sizeof buf, f)) *output += buf;
        if (f) std::fclose(f);
    }
    std::remove(out.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

void test_cli(void** state)
{
    (void)state;
    if (!std::filesystem::exists(AXCAM_BIN) || run("patterns --help") != 0) {  // not built, or built before `patterns`
        std::printf("test_cli: %s missing or without `patterns`: skipped\n", AXCAM_BIN);
        skip();
        return;
    }
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() / ("axcam-gray-code-" + std::to_string(getpid()));
    fs::remove_all(dir);
    const std::string d = dir.string();
    assert_int_equal(run("patterns --screen 40x24 -o " + d + "/pat"), 0);
    const PatternSequence seq = parse_pattern_sequence(read_text_file(d + "/pat/patterns.json"), "p");
    std::string all, fewer;
    for (size_t k = 0; k < seq.frames.size(); ++k) {
        all += " " + d + "/pat/" + seq.frames[k].file;
        if (k + 1 < seq.frames.size()) fewer += " " + d + "/pat/" + seq.frames[k].file;
    }
    const std::string common = " --patterns " + d + "/pat --screen-size 0.4x0.24 --step 2 -o " + d + "/dense.json";
    std::string out;
    assert_int_equal(run("decode" + all + common + " --name a", &out), 0);
    assert_int_equal(run("decode" + all + common + " --name b --append", &out), 0);
    const Observations obs = read_observations(d + "/dense.json");
    assert_int_equal(obs.views.size(), 2);
    assert_int_equal(obs.image_width, 40);
    assert_true(!obs.views[1].corners.empty());
    assert_near(obs.views[1].corners[0].X, obs.views[1].corners[0].u * 0.01, 1e-6);
    assert_true(read_text_file(d + "/dense.json").find("\"dense\": true") != std::string::npos);
    // errors: a name again, too few captures, a missing image, mixed sizes
    assert_int_equal(run("decode" + all + common + " --name b --append", &out), 1);
    assert_true(out.find("already has") != std::string::npos);
    assert_int_equal(run("decode" + fewer + common, &out), 1);
    assert_true(out.find("captures, but") != std::string::npos);
    assert_int_equal(run("decode" + fewer + " " + d + "/missing.png" + common, &out), 1);
    assert_true(out.find("missing.png") != std::string::npos);
    Image big = pattern_image(seq, 0);
    big = magnify(big, 2);
    write_png(d + "/big.png", big);
    assert_int_equal(run("decode" + fewer + " " + d + "/big.png" + common, &out), 1);
    assert_true(out.find("big.png is 80x48") != std::string::npos);
    // usage errors
    assert_int_equal(run("patterns --screen 40x24 --min-period 3 -o " + d + "/p3"), 2);
    assert_int_equal(run("decode" + all + " --patterns " + d + "/pat -o " + d + "/x.json"), 2);
    fs::remove_all(dir);
}

// The whole chain through the command line: `axcam patterns` -> the
// sequence shown on a screen at 4 poses and rendered through the 185 deg
// non-central lens (quarter resolution, blur, noise, vignetting) ->
// `axcam decode --append` per pose -> `axcam calibrate --method hb --centre
// search`; the result against the truth: principal point, and the image radius
// of directions up to 85 deg about the model's own centre.
void test_cli_chain(void** state)
{
    (void)state;
    if (!std::filesystem::exists(AXCAM_BIN) || run("patterns --help") != 0) {
        std::printf("test_cli_chain: %s missing: skipped\n", AXCAM_BIN);
        skip();
        return;
    }
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() / ("axcam-gray-chain-" + std::to_string(getpid()));
    fs::remove_all(dir);
    const std::string d = dir.string();
    std::string out;
    assert_int_equal(run("patterns --screen 520x360 --min-period 8 -o " + d + "/pat", &out), 0);
    const PatternSequence seq = parse_pattern_sequence(read_text_file(d + "/pat/patterns.json"), "patterns.json");

    SynthOptions so;
    so.views = 4;
    so.heldout_views = 0;
    so.test_points_per_depth = 1;
    so.seed = 5;
    const SynthResult session = synthesize(so);
    const TruthLens lens = scaled(session.truth.lens, 0.25);
    const ScreenSpec screen{520, 360, 0.52, 0.36};
    const ScreenRenderer renderer(chart_camera(lens), screen);
    ChartRenderOptions ro;
    ro.supersampling = 3;
    for (size_t j = 0; j < session.truth.poses.size(); ++j) {
        const ScreenRenderer::Prepared at = renderer.prepare(session.truth.poses[j]);
        const std::string views = d + "/cap/view" + std::to_string(j);
        fs::create_directories(views);
        std::string files;
        for (size_t k = 0; k < seq.frames.size(); ++k) {
            ro.seed = 1000 + 100 * j + k;
            const Image shown = read_image(d + "/pat/" + seq.frames[k].file, true);
            char name[32];
            std::snprintf(name, sizeof name, "/%03zu.png", k);
            write_png(views + name, renderer.render(at, shown, ro));
            files += " " + views + name;
        }
        assert_int_equal(run("decode" + files + " --patterns " + d + "/pat --screen-size 0.52x0.36 --step 4 --name view" +
                                 std::to_string(j) + (j ? " --append" : "") + " -o " + d + "/dense.json",
                             &out),
                         0);
    }
    assert_int_equal(run("calibrate " + d + "/dense.json --method hb --centre search -o " + d + "/cam.axc", &out), 0);
    std::printf("%s", out.c_str());
    axc_params p;
    assert_int_equal(axc_params_read_file(&p, (d + "/cam.axc").c_str()), AXC_OK);
    const double pp = std::hypot(p.centre[0] - lens.cx, p.centre[1] - lens.cy);
    const Intrinsics<double> model = intrinsics_from_params(p);
    const TruthModel truth(lens);
    double worst = 0;
    const double kPi = 3.14159265358979323846;
    for (double deg = 5; deg <= 85; deg += 5)
        for (double az = 0; az < 360; az += 90) {
            const double t = deg * kPi / 180, a = az * kPi / 180;
            const double dir[3] = {std::sin(t) * std::cos(a), std::sin(t) * std::sin(a), std::cos(t)};
            double uv[2];
            assert_true(project_direction(model, dir, uv));
            const double r_model = std::hypot(uv[0] - p.centre[0], uv[1] - p.centre[1]);
            worst = std::max(worst, std::fabs(r_model - truth.radius_px(t)));
        }
    std::printf("chain at quarter resolution: principal point %.3f px from the truth, image radius of directions "
                "to 85 deg within %.3f px\n", pp, worst);
    assert_below(pp, 0.5);
    assert_below(worst, 0.5);
    fs::remove_all(dir);
}

}  // namespace

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_gray_code_roundtrip),
        cmocka_unit_test(test_sequence_and_json),
        cmocka_unit_test(test_identity_camera_exact),
        cmocka_unit_test(test_fisheye_render_decode),
        cmocka_unit_test(test_fisheye_fullres),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_cli),
        cmocka_unit_test(test_cli_chain),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
