/* libFuzzer target for the map-file decoder / encoder (src/map_file.c) and
 * the map sampler (src/map_sample.c). Built by `make fuzz-map`
 * (tools/fuzz/fuzz.mk); run single inputs with
 *     build/fuzz/fuzz_map_file FILE...
 *
 * For every input:
 *  1. axc_map_decode on the raw bytes (the fuzzer's buffer is heap-aligned);
 *     on failure the map must be all zero;
 *  2. when the input holds at least a header and a CRC, a copy with the
 *     length field set to the input size and a valid CRC-32, so that
 *     mutations get past the CRC into the header and entry checks;
 *  3. whenever a decode succeeds: axc_map_source_pixel on the corners, the
 *     centre and pixels chosen by the input bytes must give AXC_OK with a
 *     finite pixel or AXC_E_OUT_OF_FOV; re-encoding into a buffer of exactly
 *     axc_map_encoded_size bytes must reproduce the input bytes (minor
 *     version 0, so CRC aside), and a buffer one byte short must be refused.
 * Every broken expectation prints a line on stderr and calls abort().
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "axcam_map.h"

#define HEADER_SIZE 56
#define CRC_SIZE 4

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void fail(const char *what, int code)
{
    fprintf(stderr, "fuzz_map_file: %s (code %d: %s)\n", what, code, axc_strerror(code));
    abort();
}

static void put_u32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; ++i) p[i] = (uint8_t)(v >> (8 * i));
}

static int is_zero(const axc_map *m)
{
    static const axc_map zero;
    return memcmp(m, &zero, sizeof zero) == 0;
}

static void sample(const axc_map *m, uint32_t x, uint32_t y)
{
    float s[2] = {0.0f, 0.0f};
    const int err = axc_map_source_pixel(m, x, y, s);
    if (x >= m->width || y >= m->height) {
        if (err != AXC_E_ARGUMENT) fail("axc_map_source_pixel outside the view", err);
        return;
    }
    if (err == AXC_OK) {
        if (!isfinite(s[0]) || !isfinite(s[1])) fail("axc_map_source_pixel: non-finite pixel", err);
        /* int16 entries: within +-32768 px, plus a mesh node's reach */
        if (fabsf(s[0]) > 2e5f || fabsf(s[1]) > 2e5f) fail("axc_map_source_pixel: pixel out of range", err);
    } else if (err != AXC_E_OUT_OF_FOV) {
        fail("axc_map_source_pixel failed on a decoded map", err);
    }
}

static void check_decoded(const axc_map *m, const uint8_t *p, size_t size)
{
    const uint32_t W = m->width, H = m->height;
    sample(m, 0, 0);
    sample(m, W - 1, 0);
    sample(m, 0, H - 1);
    sample(m, W - 1, H - 1);
    sample(m, W / 2, H / 2);
    sample(m, W, 0);
    for (size_t i = 0; i + 4 <= size && i < 64; i += 4) {
        const uint32_t x = ((uint32_t)p[i] | (uint32_t)p[i + 1] << 8) % W;
        const uint32_t y = ((uint32_t)p[i + 2] | (uint32_t)p[i + 3] << 8) % H;
        sample(m, x, y);
    }

    const size_t n = axc_map_encoded_size(m);
    if (n != size) {
        fprintf(stderr, "  encoded size %zu, input %zu\n", n, size);
        fail("axc_map_encoded_size differs from the decoded file's size", AXC_OK);
    }
    /* Exactly sized heap buffers, so ASan sees any write past the end. */
    uint8_t *buf = (uint8_t *)malloc(n), *small = (uint8_t *)malloc(n - 1);
    if (!buf || !small) abort();
    size_t written = 0;
    int err = axc_map_encode(m, small, n - 1, &written);
    if (err != AXC_E_BUFFER_TOO_SMALL) fail("axc_map_encode into size-1 bytes", err);
    err = axc_map_encode(m, buf, n, &written);
    if (err != AXC_OK) fail("axc_map_encode refused a decoded map", err);
    if (written != n) fail("axc_map_encode size_out differs", err);
    /* The same bytes, but for the minor version, which the encoder writes
       as its own (0), and so the CRC. */
    uint8_t *expect = (uint8_t *)malloc(n);
    if (!expect) abort();
    memcpy(expect, p, n);
    expect[10] = expect[11] = 0;
    put_u32(expect + n - CRC_SIZE, axc_crc32(0, expect, n - CRC_SIZE));
    if (memcmp(buf, expect, n) != 0) fail("re-encoding a decoded map gives other bytes", AXC_OK);
    free(expect);
    axc_map again;
    err = axc_map_decode(&again, buf, n);
    if (err != AXC_OK) fail("decoding the re-encoded map failed", err);
    free(small);
    free(buf);
}

static void run(const uint8_t *p, size_t size)
{
    axc_map m;
    memset(&m, 0xA5, sizeof m);
    const int err = axc_map_decode(&m, p, size);
    if (err != AXC_OK) {
        if (!is_zero(&m)) fail("axc_map_decode left a non-zero map on error", err);
        return;
    }
    check_decoded(&m, p, size);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    /* libFuzzer's buffer is a fresh heap copy: 4-byte aligned. Copy anyway,
       aligned, so the target never depends on that. */
    uint32_t *words = (uint32_t *)malloc(4 * (size / 4 + 1));
    uint8_t *copy = (uint8_t *)words;
    if (!copy) return 0;
    memcpy(copy, data, size);
    run(copy, size);
    if (size >= HEADER_SIZE + CRC_SIZE) {
        put_u32(copy + 12, (uint32_t)size);
        put_u32(copy + size - CRC_SIZE, axc_crc32(0, copy, size - CRC_SIZE));
        run(copy, size);
    }
    free(words);
    return 0;
}
