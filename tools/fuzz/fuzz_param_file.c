/* libFuzzer target for the parameter-file decoder / encoder (src/param_*.c)
 * and the model it builds (src/model.c, src/project.c). Built by `make fuzz`
 * (tools/fuzz/fuzz.mk); run single inputs with
 *     build/fuzz/fuzz_param_file FILE...
 * (FUZZ_VERBOSE=1 in the environment prints every projection call first).
 *
 * For every input:
 *  1. axc_params_decode and axc_model_load on the raw bytes;
 *  2. when the input holds at least a header and a CRC, a copy with the
 *     header's length field set to the input size and a valid CRC-32, so that
 *     mutations get past the CRC check into the record parser and
 *     axc_model_init;
 *  3. when that copy decodes and axc_model_init accepts it: encode into a
 *     buffer of exactly axc_params_encoded_size bytes, decode again and
 *     memcmp the parameters (and the models); then project / unproject a set
 *     of points (fixed edge cases, points read from the input bytes, points
 *     from optional unknown records) and require finite outputs whenever
 *     AXC_OK is returned.
 * Every broken expectation prints a line on stderr and calls abort().
 *
 * The bugs it found are kept as regression tests in tests/test_fuzz_findings.c
 * and their inputs in the seed corpus (tools/fuzz/corpus/finding-*.axc).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "axcam.h"

#define HEADER_SIZE 16
#define CRC_SIZE 4
#define MAX_INPUT_POINTS 16

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void fail(const char *what, int code)
{
    fprintf(stderr, "fuzz_param_file: %s (code %d: %s)\n", what, code, axc_strerror(code));
    abort();
}

static uint32_t get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}
static void put_u32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; ++i) p[i] = (uint8_t)(v >> (8 * i));
}
static float get_f32(const uint8_t *p)
{
    uint32_t b = get_u32(p);
    float f;
    memcpy(&f, &b, sizeof f);
    return f;
}

static int all_finite(const float *v, int n)
{
    for (int i = 0; i < n; ++i)
        if (!isfinite(v[i])) return 0;
    return 1;
}

static int verbose = -1; /* FUZZ_VERBOSE set: print every call before making it */

static int trace(void)
{
    if (verbose < 0) verbose = getenv("FUZZ_VERBOSE") != NULL;
    return verbose;
}

static void print_floats(const char *name, const float *v, int n)
{
    fprintf(stderr, "  %s:", name);
    for (int i = 0; i < n; ++i) fprintf(stderr, " %a", (double)v[i]);
    fprintf(stderr, "\n");
}

/* ---- projection checks --------------------------------------------------- */
static void check_unproject(const axc_model *m, const float pixel[2])
{
    float origin[3] = {0}, direction[3] = {0};
    if (trace()) fprintf(stderr, "unproject(%a, %a)\n", (double)pixel[0], (double)pixel[1]);
    int err = axc_unproject(m, pixel, origin, direction);
    if (err == AXC_OK && !(all_finite(origin, 3) && all_finite(direction, 3))) {
        print_floats("pixel", pixel, 2);
        print_floats("origin", origin, 3);
        print_floats("direction", direction, 3);
        fail("axc_unproject returned AXC_OK with a non-finite ray", err);
    }
    if (err == AXC_OK) {
        /* The direction of an unprojected pixel is in view by construction
           (up to rounding); only finiteness is required of its projection. */
        float back[2], jac[6];
        if (axc_project_direction(m, direction, back, jac) == AXC_OK && !all_finite(back, 2)) {
            print_floats("direction", direction, 3);
            print_floats("pixel", back, 2);
            fail("axc_project_direction(unproject(pixel)) gave a non-finite pixel", AXC_OK);
        }
    }
    err = axc_unproject(m, pixel, NULL, direction);
    if (err == AXC_OK && !all_finite(direction, 3)) {
        print_floats("pixel", pixel, 2);
        fail("axc_unproject (origin NULL) returned AXC_OK with a non-finite direction", err);
    }
}

static void check_point(const axc_model *m, const float point[3])
{
    float pixel[2], jac[6];
    for (int use_jacobian = 0; use_jacobian < 2; ++use_jacobian) {
        for (int direction = 0; direction < 2; ++direction) {
            pixel[0] = pixel[1] = 0.0f;
            memset(jac, 0, sizeof jac);
            float *J = use_jacobian ? jac : NULL;
            if (trace())
                fprintf(stderr, "%s(%a, %a, %a)%s\n", direction ? "project_direction" : "project",
                        (double)point[0], (double)point[1], (double)point[2],
                        use_jacobian ? " + jacobian" : "");
            int err = direction ? axc_project_direction(m, point, pixel, J)
                                : axc_project(m, point, pixel, J);
            if (err != AXC_OK) continue;
            const char *fn = direction ? "axc_project_direction" : "axc_project";
            if (!all_finite(pixel, 2)) {
                print_floats("point", point, 3);
                print_floats("pixel", pixel, 2);
                fprintf(stderr, "  %s\n", fn);
                fail("projection returned AXC_OK with a non-finite pixel", err);
            }
            if (J && !all_finite(jac, 6)) {
                print_floats("point", point, 3);
                print_floats("pixel", pixel, 2);
                print_floats("jacobian", jac, 6);
                fprintf(stderr, "  %s\n", fn);
                fail("projection returned AXC_OK with a non-finite Jacobian", err);
            }
            if (!use_jacobian) check_unproject(m, pixel);
        }
    }
}

static const float special[] = {
    0.0f, -0.0f, 1.0f, -1.0f, 0.5f, 2.0f, 1e-3f, -1e-3f, 1e-20f, 1e-40f /* subnormal */,
    1.17549435e-38f /* FLT_MIN */, 3.40282347e38f /* FLT_MAX */, -3.40282347e38f,
    1e19f, 1.8446744e19f, 1e30f, -1e30f, 1e6f, 1000.0f, 0.01f,
    NAN, INFINITY, -INFINITY};
#define N_SPECIAL ((int)(sizeof special / sizeof special[0]))

static void check_model(const axc_model *m, const uint8_t *data, size_t size)
{
    static const float fixed[][3] = {
        {0, 0, 1}, {0, 0, 0}, {0, 0, -1}, {1, 0, 0}, {0, 1, 0}, {-1, -1, 0}, {1, 1, 1},
        {1, 0, -1}, {1, 0, -1e-30f}, {0.01f, 0, -1}, {1e-40f, 0, 1}, {1e-40f, 1e-40f, 1e-40f},
        {0, 0, 1e38f}, {1e38f, 0, 1}, {1e38f, 1e38f, 1e38f}, {3e38f, 3e38f, -3e38f},
        {1e20f, 1e20f, 1e20f}, {1e19f, 0, 0}, {1e-20f, 0, 1e-20f}, {2e-19f, 2e-19f, 0},
        {NAN, 0, 1}, {0, 0, INFINITY}, {-INFINITY, 0, 1}, {0.3f, -0.2f, 0.9f},
        {0, 0, 0.008106f}, {0, 0, 0.0106f},
    };
    float fov_s = 0, fov_c = 0;
    int err = axc_field_of_view(m, &fov_s, &fov_c);
    if (err != AXC_OK || !isfinite(fov_s) || !isfinite(fov_c)) {
        fprintf(stderr, "  sin %a cos %a\n", (double)fov_s, (double)fov_c);
        fail("axc_field_of_view: non-finite or failed on an initialised model", err);
    }
    for (size_t i = 0; i < sizeof fixed / sizeof fixed[0]; ++i) check_point(m, fixed[i]);

    /* On the axis at the viewpoint (AXC_E_DEGENERATE) and next to it. */
    {
        const float p0[3] = {0, 0, m->axis_shift}, p1[3] = {1e-30f, 0, m->axis_shift};
        check_point(m, p0);
        check_point(m, p1);
    }
    /* The edge of the field of view, just inside and outside. */
    {
        const float pe[3] = {fov_s, 0, fov_c}, pi[3] = {fov_s * 0.999f, 0, fov_c},
                    po[3] = {fov_s, 0, fov_c - 1e-3f};
        check_point(m, pe);
        check_point(m, pi);
        check_point(m, po);
    }
    /* Points read from the input: raw float bit patterns (any NaN, huge,
       subnormal) and combinations of the special values chosen by bytes. */
    if (size >= 12) {
        uint32_t h = axc_crc32(0, data, size);
        for (int i = 0; i < 8; ++i) {
            const size_t off = (h + (uint32_t)i * 2654435761u) % (size - 11);
            float p[3] = {get_f32(data + off), get_f32(data + off + 4), get_f32(data + off + 8)};
            check_point(m, p);
            float q[3] = {special[data[off] % N_SPECIAL], special[data[off + 1] % N_SPECIAL],
                          special[data[off + 2] % N_SPECIAL]};
            check_point(m, q);
            float r[3] = {q[0] * p[0], q[1] * p[1], p[2]};
            check_point(m, r);
            check_unproject(m, p);
            float px[2] = {m->centre[0] + special[data[off + 3] % N_SPECIAL],
                           m->centre[1] + special[data[off + 4] % N_SPECIAL]};
            check_unproject(m, px);
        }
    }
    /* Pixels: centre, image corners, the valid circle and just past it. */
    {
        const float W = (float)m->image_width, H = (float)m->image_height;
        const float cx = m->centre[0], cy = m->centre[1], r = m->rho_valid;
        const float px[][2] = {
            {cx, cy}, {0, 0}, {W - 1, H - 1}, {W - 1, 0}, {0, H - 1}, {-0.5f, -0.5f},
            {cx + r, cy}, {cx, cy + r}, {cx - r * 0.7071f, cy - r * 0.7071f},
            {cx + r * 0.999f, cy}, {cx + r * 1.001f, cy}, {cx + 1e-3f, cy},
            {1e38f, 1e38f}, {-3e38f, 3e38f}, {NAN, cy}, {cx, INFINITY}};
        for (size_t i = 0; i < sizeof px / sizeof px[0]; ++i) check_unproject(m, px[i]);
    }
}

/* Points carried by optional unknown records (u16 type, u16 flags bit 0, u32
   length, body): their bodies are read as (x, y, z) float triples. The seed
   corpus uses this to hand the fuzzer NaN / huge / zero points. */
static void check_record_points(const axc_model *m, const uint8_t *p, size_t size)
{
    int done = 0;
    const size_t end = size - CRC_SIZE;
    for (size_t off = HEADER_SIZE; off + 8 <= end && done < MAX_INPUT_POINTS;) {
        const uint32_t type = (uint32_t)p[off] | (uint32_t)p[off + 1] << 8;
        const uint32_t n = get_u32(p + off + 4);
        off += 8;
        if (n > end - off) break;
        if (type >= 6) /* unknown (optional: the file decoded) */
            for (uint32_t k = 0; k + 12 <= n && done < MAX_INPUT_POINTS; k += 12, ++done) {
                float q[3] = {get_f32(p + off + k), get_f32(p + off + k + 4), get_f32(p + off + k + 8)};
                check_point(m, q);
                check_unproject(m, q);
            }
        off += n;
    }
}

/* ---- round trip ------------------------------------------------------------ */
static void check_round_trip(const axc_params *params, const axc_model *model)
{
    const size_t size = axc_params_encoded_size(params);
    if (size < HEADER_SIZE + CRC_SIZE || size > AXC_FILE_MAX_SIZE) {
        fprintf(stderr, "  encoded size %zu\n", size);
        fail("axc_params_encoded_size out of range for a valid model", AXC_OK);
    }
    /* Exactly sized heap buffers, so ASan sees any write past the end. */
    uint8_t *buf = (uint8_t *)malloc(size);
    uint8_t *small = (uint8_t *)malloc(size - 1);
    if (!buf || !small) abort();
    size_t written = 0;
    int err = axc_params_encode(params, small, size - 1, &written);
    if (err != AXC_E_BUFFER_TOO_SMALL) fail("axc_params_encode into size-1 bytes", err);
    err = axc_params_encode(params, buf, size, &written);
    if (err != AXC_OK) fail("axc_params_encode failed on parameters axc_model_init accepts", err);
    if (written != size) {
        fprintf(stderr, "  written %zu, encoded size %zu\n", written, size);
        fail("axc_params_encode size_out differs from axc_params_encoded_size", err);
    }
    axc_params again;
    memset(&again, 0xA5, sizeof again);
    err = axc_params_decode(&again, buf, size);
    if (err != AXC_OK) fail("axc_params_decode of an encoded file failed", err);
    if (memcmp(&again, params, sizeof again) != 0)
        fail("parameters differ after an encode/decode round trip", AXC_OK);

    /* Idempotence: encoding the decoded copy gives the same bytes. */
    uint8_t *buf2 = (uint8_t *)malloc(size);
    if (!buf2) abort();
    err = axc_params_encode(&again, buf2, size, NULL);
    if (err != AXC_OK || memcmp(buf, buf2, size) != 0)
        fail("re-encoding the decoded parameters gives different bytes", err);

    /* Same model through axc_model_load. */
    axc_model loaded;
    memset(&loaded, 0x5A, sizeof loaded);
    err = axc_model_load(&loaded, buf, size);
    if (err != AXC_OK) fail("axc_model_load of an encoded file failed", err);
    if (memcmp(&loaded, model, sizeof loaded) != 0)
        fail("axc_model_load(encode(params)) differs from axc_model_init(params)", AXC_OK);
    free(buf2);
    free(small);
    free(buf);
}

/* ---- one buffer ------------------------------------------------------------ */
static void run_checks(const uint8_t *p, size_t size)
{
    axc_params params;
    axc_model model, model2;
    memset(&params, 0, sizeof params);
    int err = axc_params_decode(&params, p, size);
    int load_err = axc_model_load(&model2, p, size);
    if (err != AXC_OK) {
        if (load_err != err) fail("axc_model_load and axc_params_decode disagree", load_err);
        return;
    }
    err = axc_model_init(&model, &params);
    if (load_err != err) fail("axc_model_load differs from decode + axc_model_init", load_err);
    if (err != AXC_OK) {
        uint8_t out[2048];
        int enc = axc_params_encode(&params, out, sizeof out, NULL);
        if (enc != err) fail("axc_params_encode accepted parameters axc_model_init rejects", enc);
        return;
    }
    if (memcmp(&model, &model2, sizeof model) != 0)
        fail("axc_model_load differs from axc_model_init on the same bytes", AXC_OK);
    check_round_trip(&params, &model);
    check_model(&model, p, size);
    check_record_points(&model, p, size);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    axc_params params;
    axc_model model;
    /* 1. Raw bytes. */
    int raw = axc_params_decode(&params, data, size);
    int raw_load = axc_model_load(&model, data, size);
    if (raw != AXC_OK && raw_load != raw)
        fail("axc_model_load and axc_params_decode disagree on raw bytes", raw_load);

    /* 2. + 3. The same bytes with the length and CRC fixed up (unless the raw
       input already decoded: then the copy would be identical). */
    if (size < HEADER_SIZE + CRC_SIZE) return 0;
    if (raw == AXC_OK) {
        run_checks(data, size);
        return 0;
    }
    uint8_t *copy = (uint8_t *)malloc(size);
    if (!copy) return 0;
    memcpy(copy, data, size);
    put_u32(copy + 12, (uint32_t)size);
    put_u32(copy + size - CRC_SIZE, axc_crc32(0, copy, size - CRC_SIZE));
    run_checks(copy, size);
    free(copy);
    return 0;
}
