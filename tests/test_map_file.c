/* Map file: byte layout, exact round trip of both kinds, one error code for
 * each kind of malformed input, every single-byte corruption, encoder errors
 * and (hosted builds) the atomic writer. */
#include <string.h>
#include "support/test_util.h"
#include "support/fixtures.h"
#include "axcam_map.h"

#define VIEW_W 40
#define VIEW_H 30
#define CAP (64 + 6 * VIEW_W * VIEW_H + 64)

static uint32_t map_buf[(6 * VIEW_W * VIEW_H + 3) / 4];
static uint32_t file_words[CAP / 4 + 2];
static uint32_t copy_words[CAP / 4 + 2];
static unsigned char *const file = (unsigned char *)file_words;
static unsigned char *const copy = (unsigned char *)copy_words;

static uint32_t rd32(const unsigned char *b)
{
    return (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
}
static void wr32(unsigned char *b, uint32_t v)
{
    for (int i = 0; i < 4; ++i) b[i] = (unsigned char)(v >> 8 * i);
}
/* Length field and CRC, so that an edit itself is what is tested. */
static void reseal(unsigned char *b, size_t n)
{
    wr32(b + 12, (uint32_t)n);
    wr32(b + n - 4, axc_crc32(0, b, n - 4));
}

/* An equirect view (with unseen parts: invalid entries) of the central lens. */
static void build(axc_map *map, int32_t kind, uint32_t g)
{
    axc_params p;
    axc_model m;
    axc_view v;
    fixture_params(FIXTURE_CENTRAL6, &p);
    assert_ok(axc_model_init(&m, &p));
    assert_ok(axc_view_init(&v, AXC_VIEW_EQUIRECT, VIEW_W, VIEW_H, 360.0f));
    assert_ok(axc_map_build(map, &m, &v, kind, g, map_buf, sizeof map_buf, 0, VIEW_H));
}

static size_t encode(const axc_map *map)
{
    size_t n = 0;
    assert_ok(axc_map_encode(map, file, CAP, &n));
    assert_int_equal(n, axc_map_encoded_size(map));
    return n;
}

static void same_map(const axc_map *a, const axc_map *b)
{
    assert_int_equal(a->kind, b->kind);
    assert_int_equal(a->width, b->width);
    assert_int_equal(a->height, b->height);
    assert_int_equal(a->source_width, b->source_width);
    assert_int_equal(a->source_height, b->source_height);
    assert_int_equal(a->grid_log2, b->grid_log2);
    assert_int_equal(a->cols, b->cols);
    assert_int_equal(a->rows, b->rows);
    assert_int_equal(a->frac_bits, b->frac_bits);
    const size_t n = (size_t)a->cols * a->rows;
    assert_memory_equal(a->xy, b->xy, 4 * n);
    if (a->kind == AXC_MAP_FULL) assert_memory_equal(a->frac, b->frac, 2 * n);
    else assert_null(b->frac);
}

static void test_layout(void **state)
{
    (void)state;
    axc_map map;
    build(&map, AXC_MAP_FULL, 0);
    const size_t n = encode(&map), entries = VIEW_W * VIEW_H;
    assert_int_equal(n, 56 + 6 * entries + 4);
    static const unsigned char magic[8] = {0x89, 'A', 'X', 'M', 0x0D, 0x0A, 0x1A, 0x0A};
    assert_memory_equal(file, magic, 8);
    assert_int_equal(file[8] | file[9] << 8, 1);   /* major */
    assert_int_equal(file[10] | file[11] << 8, 0); /* minor */
    assert_int_equal(rd32(file + 12), n);
    assert_int_equal(rd32(file + 16), AXC_MAP_FULL);
    assert_int_equal(rd32(file + 20), VIEW_W);
    assert_int_equal(rd32(file + 24), VIEW_H);
    assert_int_equal(rd32(file + 28), 2448);
    assert_int_equal(rd32(file + 32), 2048);
    assert_int_equal(rd32(file + 36), 0);
    assert_int_equal(rd32(file + 40), VIEW_W);
    assert_int_equal(rd32(file + 44), VIEW_H);
    assert_int_equal(rd32(file + 48), AXC_MAP_FRAC_BITS);
    assert_int_equal(rd32(file + 52), 0);
    /* entries little-endian: xy pairs, then frac */
    for (size_t k = 0; k < entries; ++k) {
        const int16_t x = (int16_t)(file[56 + 4 * k] | file[57 + 4 * k] << 8);
        const uint16_t f = (uint16_t)(file[56 + 4 * entries + 2 * k] | file[57 + 4 * entries + 2 * k] << 8);
        assert_int_equal(x, map.xy[2 * k]);
        assert_int_equal(f, map.frac[k]);
    }
    assert_int_equal(rd32(file + n - 4), axc_crc32(0, file, n - 4));

    build(&map, AXC_MAP_MESH, 3);
    const size_t m = encode(&map);
    assert_int_equal(m, 56 + 4 * (size_t)map.cols * map.rows + 4);
    assert_int_equal(rd32(file + 16), AXC_MAP_MESH);
    assert_int_equal(rd32(file + 36), 3);
    assert_int_equal(rd32(file + 40), (VIEW_W - 1 + 7) / 8 + 1);
    assert_int_equal(rd32(file + 48), map.frac_bits);
}

static void test_round_trip(void **state)
{
    (void)state;
    for (int kind = AXC_MAP_FULL; kind <= AXC_MAP_MESH; ++kind)
        for (uint32_t g = kind == AXC_MAP_FULL ? 0 : 1; g <= (kind == AXC_MAP_FULL ? 0u : 8u); ++g) {
            axc_map map, back, again;
            build(&map, kind, g);
            const size_t n = encode(&map);
            memset(&back, 0x77, sizeof back);
            assert_ok(axc_map_decode(&back, file, n));
            same_map(&map, &back);
            /* in place: the entries are the file's bytes */
            assert_ptr_equal(back.xy, (const void *)(file + 56));
            if (kind == AXC_MAP_FULL)
                assert_ptr_equal(back.frac, (const void *)(file + 56 + 4 * (size_t)map.cols * map.rows));
            /* the decoded map samples as the original */
            float a[2], b[2];
            for (uint32_t y = 0; y < VIEW_H; y += 3)
                for (uint32_t x = 0; x < VIEW_W; x += 3) {
                    const int ea = axc_map_source_pixel(&map, x, y, a);
                    assert_int_equal(ea, axc_map_source_pixel(&back, x, y, b));
                    if (ea == AXC_OK) assert_true(a[0] == b[0] && a[1] == b[1]);
                }
            /* re-encoding gives the same bytes */
            size_t m = 0;
            assert_ok(axc_map_encode(&back, copy, CAP, &m));
            assert_int_equal(m, n);
            assert_memory_equal(copy, file, n);
            assert_ok(axc_map_decode(&again, copy, m));
            same_map(&map, &again);
        }
}

static void expect_zero(const axc_map *m)
{
    static const axc_map zero;
    assert_memory_equal(m, &zero, sizeof zero);
}

static void test_structure_errors(void **state)
{
    (void)state;
    axc_map map, out;
    build(&map, AXC_MAP_FULL, 0);
    const size_t n = encode(&map);
    /* every truncation */
    for (size_t k = 0; k < n; ++k) {
        memset(&out, 0x55, sizeof out);
        assert_err(axc_map_decode(&out, file, k), AXC_E_TRUNCATED);
        expect_zero(&out);
    }
    assert_err(axc_map_decode(NULL, file, n), AXC_E_ARGUMENT);
    memset(&out, 0x55, sizeof out);
    assert_err(axc_map_decode(&out, NULL, n), AXC_E_ARGUMENT);
    expect_zero(&out);
    /* misaligned buffer */
    memcpy(copy + 2, file, n);
    memset(&out, 0x55, sizeof out);
    assert_err(axc_map_decode(&out, copy + 2, n), AXC_E_ALIGNMENT);
    expect_zero(&out);
    memcpy(copy + 1, file, n);
    assert_err(axc_map_decode(&out, copy + 1, n), AXC_E_ALIGNMENT);

#define EDIT(stmt, code)                                       \
    do {                                                       \
        memcpy(copy, file, n);                                 \
        stmt;                                                  \
        memset(&out, 0x55, sizeof out);                        \
        assert_err(axc_map_decode(&out, copy, n), code);       \
        if ((code) != AXC_OK) expect_zero(&out);              \
    } while (0)
#define EDIT_SEALED(stmt, code) EDIT(stmt; reseal(copy, n), code)

    EDIT(copy[3] = 'C', AXC_E_BAD_MAGIC); /* the parameter file's magic */
    EDIT(copy[0] = 0, AXC_E_BAD_MAGIC);
    EDIT(copy[8] = 2, AXC_E_VERSION);
    EDIT(copy[9] = 1, AXC_E_VERSION);
    EDIT(wr32(copy + 12, (uint32_t)n + 1), AXC_E_TRUNCATED);
    EDIT(wr32(copy + 12, (uint32_t)n - 1), AXC_E_TRAILING_DATA);
    EDIT(wr32(copy + 12, 59), AXC_E_BAD_MAP);
    EDIT(wr32(copy + 12, 0xFFFFFFFFu), AXC_E_TRUNCATED);
    EDIT(copy[100] ^= 1, AXC_E_CRC);
    EDIT(copy[n - 1] ^= 0x80, AXC_E_CRC);
    /* a minor version this reader does not know is still read */
    memcpy(copy, file, n);
    copy[10] = 3;
    reseal(copy, n);
    assert_ok(axc_map_decode(&out, copy, n));
    /* trailing data after a correct file */
    memcpy(copy, file, n);
    copy[n] = 0;
    assert_err(axc_map_decode(&out, copy, n + 1), AXC_E_TRAILING_DATA);

    /* header fields that do not match (resealed: only the field is wrong) */
    EDIT_SEALED(wr32(copy + 16, 3), AXC_E_BAD_MAP);             /* kind */
    EDIT_SEALED(wr32(copy + 16, AXC_MAP_MESH), AXC_E_BAD_MAP);  /* MESH with grid 0 */
    EDIT_SEALED(wr32(copy + 20, VIEW_W + 1), AXC_E_BAD_MAP);    /* width != cols */
    EDIT_SEALED(wr32(copy + 20, 0), AXC_E_BAD_MAP);
    EDIT_SEALED(wr32(copy + 24, 70000), AXC_E_BAD_MAP);         /* above AXC_MAX_IMAGE_SIZE */
    EDIT_SEALED(wr32(copy + 28, 0), AXC_E_BAD_MAP);             /* source width */
    EDIT_SEALED(wr32(copy + 32, 40000), AXC_E_BAD_MAP);         /* source above int16 */
    EDIT_SEALED(wr32(copy + 36, 1), AXC_E_BAD_MAP);             /* FULL with a grid */
    EDIT_SEALED(wr32(copy + 40, VIEW_W - 1), AXC_E_BAD_MAP);
    EDIT_SEALED(wr32(copy + 44, VIEW_H + 1), AXC_E_BAD_MAP);
    EDIT_SEALED(wr32(copy + 48, 4), AXC_E_BAD_MAP);             /* FULL frac_bits */
    EDIT_SEALED(wr32(copy + 52, 1), AXC_E_BAD_MAP);             /* reserved */
    /* consistent header, length that is not the header's: a square view
       claimed by a file of another size */
    EDIT_SEALED((wr32(copy + 20, VIEW_H), wr32(copy + 24, VIEW_W), wr32(copy + 40, VIEW_H),
                 wr32(copy + 44, VIEW_W)), AXC_OK);
    EDIT_SEALED((wr32(copy + 20, VIEW_W), wr32(copy + 24, VIEW_H - 1), wr32(copy + 44, VIEW_H - 1)),
                AXC_E_BAD_MAP);
    /* overflowing sizes: 65535 x 65535 (6 x 4.3e9 bytes) */
    EDIT_SEALED((wr32(copy + 20, 65535), wr32(copy + 24, 65535), wr32(copy + 40, 65535),
                 wr32(copy + 44, 65535)), AXC_E_BAD_MAP);

    /* entries: a valid FULL fraction is below 1024; invalid means both */
    const size_t frac0 = 56 + 4 * (size_t)VIEW_W * VIEW_H;
    size_t valid = 0, invalid = 0;
    while (map.xy[2 * valid] == AXC_MAP_INVALID) ++valid;
    while (map.xy[2 * invalid] != AXC_MAP_INVALID) ++invalid;
    EDIT_SEALED((copy[frac0 + 2 * valid] = 0x00, copy[frac0 + 2 * valid + 1] = 0x04), AXC_E_BAD_MAP);
    EDIT_SEALED((copy[frac0 + 2 * valid] = 0xFF, copy[frac0 + 2 * valid + 1] = 0x03), AXC_OK);
    EDIT_SEALED((copy[56 + 4 * valid] = 0x00, copy[57 + 4 * valid] = 0x80), AXC_E_BAD_MAP); /* x only */
    EDIT_SEALED((copy[58 + 4 * valid] = 0x00, copy[59 + 4 * valid] = 0x80), AXC_E_BAD_MAP); /* y only */
    EDIT_SEALED((copy[56 + 4 * invalid] = 0x00, copy[57 + 4 * invalid] = 0x00), AXC_E_BAD_MAP);
    EDIT_SEALED(copy[frac0 + 2 * invalid] = 1, AXC_E_BAD_MAP); /* invalid with a fraction */

    /* mesh: frac_bits above 8, wrong node counts, half-invalid nodes */
    build(&map, AXC_MAP_MESH, 2);
    const size_t m = encode(&map);
#undef EDIT
#define EDIT(stmt, code)                                       \
    do {                                                       \
        memcpy(copy, file, m);                                 \
        stmt;                                                  \
        memset(&out, 0x55, sizeof out);                        \
        assert_err(axc_map_decode(&out, copy, m), code);       \
        if ((code) != AXC_OK) expect_zero(&out);              \
    } while (0)
#undef EDIT_SEALED
#define EDIT_SEALED(stmt, code) EDIT(stmt; reseal(copy, m), code)
    EDIT_SEALED(wr32(copy + 48, 9), AXC_E_BAD_MAP);
    EDIT_SEALED(wr32(copy + 48, (uint32_t)-1), AXC_E_BAD_MAP);
    EDIT_SEALED(wr32(copy + 48, 8), AXC_OK);
    EDIT_SEALED(wr32(copy + 36, 9), AXC_E_BAD_MAP);
    EDIT_SEALED(wr32(copy + 36, 3), AXC_E_BAD_MAP); /* counts of grid 2 */
    EDIT_SEALED(wr32(copy + 40, map.cols + 1), AXC_E_BAD_MAP);
    EDIT_SEALED(wr32(copy + 16, AXC_MAP_FULL), AXC_E_BAD_MAP);
    invalid = 0;
    while (map.xy[2 * invalid] != AXC_MAP_INVALID) ++invalid;
    EDIT_SEALED((copy[56 + 4 * invalid] = 0, copy[57 + 4 * invalid] = 0), AXC_E_BAD_MAP);
#undef EDIT
#undef EDIT_SEALED
}

/* Every single-byte corruption (each bit pattern change of each byte) fails,
   unless the CRC still matches; none crashes. */
static void test_corruption(void **state)
{
    (void)state;
    for (int kind = AXC_MAP_FULL; kind <= AXC_MAP_MESH; ++kind) {
        axc_map map, out;
        if (kind == AXC_MAP_FULL) {
            axc_params p;
            axc_model model;
            axc_view v;
            fixture_params(FIXTURE_NONCENTRAL185, &p);
            assert_ok(axc_model_init(&model, &p));
            assert_ok(axc_view_init(&v, AXC_VIEW_FISHEYE, 12, 10, 200.0f));
            assert_ok(axc_map_build(&map, &model, &v, kind, 0, map_buf, sizeof map_buf, 0, 10));
        } else {
            build(&map, kind, 4);
        }
        const size_t n = encode(&map);
        const unsigned char flips[] = {0x01, 0x80, 0xFF, 0x10};
        long accepted = 0;
        for (size_t i = 0; i < n; ++i)
            for (size_t f = 0; f < sizeof flips; ++f) {
                memcpy(copy, file, n);
                copy[i] ^= flips[f];
                const int err = axc_map_decode(&out, copy, n);
                if (err == AXC_OK) {
                    ++accepted; /* only if the CRC still holds */
                    assert_int_equal(rd32(copy + n - 4), axc_crc32(0, copy, n - 4));
                } else {
                    expect_zero(&out);
                }
                /* with the CRC repaired the content checks alone decide */
                reseal(copy, n);
                if (axc_map_decode(&out, copy, n) == AXC_OK) {
                    float s[2];
                    for (uint32_t y = 0; y < out.height; y += 5)
                        for (uint32_t x = 0; x < out.width; x += 5) {
                            const int e = axc_map_source_pixel(&out, x, y, s);
                            assert_true(e == AXC_OK || e == AXC_E_OUT_OF_FOV);
                        }
                }
            }
        assert_int_equal(accepted, 0);
    }
}

static void test_encode_errors(void **state)
{
    (void)state;
    axc_map map, bad;
    build(&map, AXC_MAP_FULL, 0);
    const size_t n = axc_map_encoded_size(&map);
    size_t out = 123;
    assert_err(axc_map_encode(NULL, file, CAP, &out), AXC_E_ARGUMENT);
    assert_err(axc_map_encode(&map, NULL, CAP, &out), AXC_E_ARGUMENT);
    assert_err(axc_map_encode(&map, file, n - 1, &out), AXC_E_BUFFER_TOO_SMALL);
    assert_int_equal(out, 123);
    assert_ok(axc_map_encode(&map, file, n, NULL));
    assert_int_equal(axc_map_encoded_size(NULL), 0);
    bad = map; bad.kind = 0;
    assert_err(axc_map_encode(&bad, file, CAP, NULL), AXC_E_BAD_MAP);
    assert_int_equal(axc_map_encoded_size(&bad), 0);
    bad = map; bad.frac = NULL;
    assert_err(axc_map_encode(&bad, file, CAP, NULL), AXC_E_BAD_MAP);
    bad = map; bad.xy = NULL;
    assert_err(axc_map_encode(&bad, file, CAP, NULL), AXC_E_BAD_MAP);
    bad = map; bad.cols = 3;
    assert_err(axc_map_encode(&bad, file, CAP, NULL), AXC_E_BAD_MAP);
    bad = map; bad.frac_bits = 6;
    assert_err(axc_map_encode(&bad, file, CAP, NULL), AXC_E_BAD_MAP);
    /* entries remap could not use: encoded never, so files always decode */
    uint16_t *frac = (uint16_t *)(void *)((char *)map_buf + 4u * VIEW_W * VIEW_H);
    size_t valid = 0;
    while (map.xy[2 * valid] == AXC_MAP_INVALID) ++valid;
    const uint16_t keep = frac[valid];
    frac[valid] = 1024;
    assert_err(axc_map_encode(&map, file, CAP, NULL), AXC_E_BAD_MAP);
    frac[valid] = keep;
    int16_t *xy = (int16_t *)(void *)map_buf;
    const int16_t keep_y = xy[2 * valid + 1];
    xy[2 * valid + 1] = AXC_MAP_INVALID;
    assert_err(axc_map_encode(&map, file, CAP, NULL), AXC_E_BAD_MAP);
    xy[2 * valid + 1] = keep_y;
    assert_ok(axc_map_encode(&map, file, CAP, NULL));
}

#ifndef AXC_TEST_COARSE
#include <stdio.h>
static void test_write_file(void **state)
{
    (void)state;
    axc_map map, back;
    build(&map, AXC_MAP_MESH, 2);
    const size_t n = encode(&map);
    char path[] = "build/test_map_file.axm";
    FILE *probe = fopen("build/.probe", "wb");
    if (!probe) { /* not run from the repository root: use the working directory */
        memmove(path, path + 6, sizeof path - 6);
    } else {
        fclose(probe);
        remove("build/.probe");
    }
    assert_ok(axc_map_write_file(&map, path));
    FILE *fp = fopen(path, "rb");
    assert_non_null(fp);
    const size_t got = fread(copy, 1, CAP, fp);
    fclose(fp);
    assert_int_equal(got, n);
    assert_memory_equal(copy, file, n);
    assert_ok(axc_map_decode(&back, copy, got));
    same_map(&map, &back);
    char under_file[sizeof path + 8]; /* a folder that cannot exist: its parent is a file */
    snprintf(under_file, sizeof under_file, "%s/y.axm", path);
    assert_err(axc_map_write_file(&map, under_file), AXC_E_IO);
    remove(path);
    assert_err(axc_map_write_file(NULL, path), AXC_E_ARGUMENT);
    assert_err(axc_map_write_file(&map, NULL), AXC_E_ARGUMENT);
    axc_map bad = map;
    bad.kind = 9;
    assert_err(axc_map_write_file(&bad, path), AXC_E_BAD_MAP);
}
#endif

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_layout),           cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_structure_errors), cmocka_unit_test(test_corruption),
        cmocka_unit_test(test_encode_errors),
#ifndef AXC_TEST_COARSE
        cmocka_unit_test(test_write_file),
#endif
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
