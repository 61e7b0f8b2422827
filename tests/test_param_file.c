/* Parameter file: exact round trip, size, byte layout, and one distinct error
 * code for each kind of malformed input. */
#include <math.h>
#include <string.h>
#include "support/test_util.h"
#include "support/fixtures.h"

#define CAP 4096

static unsigned char file[CAP];
static size_t file_size;

static void encode_fixture(int which)
{
    axc_params p;
    fixture_params(which, &p);
    assert_ok(axc_params_encode(&p, file, sizeof file, &file_size));
    assert_int_equal(file_size, axc_params_encoded_size(&p));
}

static uint32_t rd32(const unsigned char *b) { return b[0] | b[1] << 8 | b[2] << 16 | (uint32_t)b[3] << 24; }
static void wr32(unsigned char *b, uint32_t v) { for (int i = 0; i < 4; ++i) b[i] = (unsigned char)(v >> 8 * i); }

/* Re-seal after an edit: length field and CRC, so the edit itself is tested. */
static void reseal(unsigned char *b, size_t n)
{
    wr32(b + 12, (uint32_t)n);
    wr32(b + n - 4, axc_crc32(0, b, n - 4));
}

/* Offset of the body of the record of this type (-1 if absent). */
static long find_record(const unsigned char *b, size_t n, unsigned type)
{
    for (size_t off = 16; off + 8 <= n - 4; off += 8 + rd32(b + off + 4))
        if ((unsigned)(b[off] | b[off + 1] << 8) == type) return (long)off + 8;
    return -1;
}

static void test_round_trip_exact(void **state)
{
    (void)state;
    for (int w = 0; w < FIXTURE_COUNT; ++w) {
        axc_params p, q;
        fixture_params(w, &p);
        encode_fixture(w);
        assert_ok(axc_params_decode(&q, file, file_size));
        /* every field bit for bit, padding included (structs are memset first) */
        assert_memory_equal(&p, &q, sizeof p);
        /* the model from the file is the model from the parameters */
        axc_model a, b;
        assert_ok(axc_model_init(&a, &p));
        assert_ok(axc_model_load(&b, file, file_size));
        assert_memory_equal(&a, &b, sizeof a);
        /* compact: polynomial models well under 512 bytes */
        if (p.distortion.kind == AXC_RADIAL_POLY) assert_true(file_size < 300);
        print_message("%-14s %zu bytes\n", fixture_name(w), file_size);
    }
}

static void test_byte_layout(void **state)
{
    (void)state;
    encode_fixture(FIXTURE_CENTRAL6);
    static const unsigned char magic[8] = {0x89, 'A', 'X', 'C', 0x0D, 0x0A, 0x1A, 0x0A};
    assert_memory_equal(file, magic, 8);
    assert_int_equal(file[8] | file[9] << 8, 1);        /* major */
    assert_int_equal(file[10] | file[11] << 8, 0);      /* minor */
    assert_int_equal(rd32(file + 12), file_size);
    /* first record: IMAGE, required, 8 bytes: 2448 x 2048 */
    assert_int_equal(file[16] | file[17] << 8, 1);
    assert_int_equal(file[18] | file[19] << 8, 0);
    assert_int_equal(rd32(file + 20), 8);
    assert_int_equal(rd32(file + 24), 2448);
    assert_int_equal(rd32(file + 28), 2048);
    /* SENSOR: kind affine, then centre u as float64 little-endian */
    assert_int_equal(file[32] | file[33] << 8, 2);
    assert_int_equal(rd32(file + 36), 72);
    assert_int_equal(rd32(file + 40), AXC_SENSOR_AFFINE);
    double cu;
    uint64_t bits = 0;
    for (int i = 7; i >= 0; --i) bits = bits << 8 | file[48 + i];
    memcpy(&cu, &bits, 8);
    assert_true(cu == 1226.3);
    /* DISTORTION: polynomial, mask of powers 0,2,..,10, six coefficients */
    long f = find_record(file, file_size, 4);
    assert_true(f > 0);
    assert_int_equal(rd32(file + f), AXC_RADIAL_POLY);
    assert_int_equal(rd32(file + f + 4), 0x555u);
    assert_int_equal(rd32(file + f - 4), 8 + 6 * 8);
    /* central: no VIEWPOINT_SHIFT record; CRC of everything before it */
    assert_true(find_record(file, file_size, 5) < 0);
    assert_int_equal(rd32(file + file_size - 4), axc_crc32(0, file, file_size - 4));
}

static void test_structure_errors(void **state)
{
    (void)state;
    axc_params p;
    unsigned char b[CAP];
    encode_fixture(FIXTURE_NONCENTRAL185);
    /* every truncation fails, none succeeds */
    for (size_t n = 0; n < file_size; ++n) assert_err(axc_params_decode(&p, file, n), AXC_E_TRUNCATED);
    assert_err(axc_params_decode(NULL, file, file_size), AXC_E_ARGUMENT);
    assert_err(axc_params_decode(&p, NULL, file_size), AXC_E_ARGUMENT);
    memcpy(b, file, file_size);
    b[1] = 'B';
    assert_err(axc_params_decode(&p, b, file_size), AXC_E_BAD_MAGIC);
    memcpy(b, file, file_size);
    b[8] = 2; /* major 2 */
    assert_err(axc_params_decode(&p, b, file_size), AXC_E_VERSION);
    memcpy(b, file, file_size);
    b[10] = 7; /* minor 7: still readable */
    reseal(b, file_size);
    assert_ok(axc_params_decode(&p, b, file_size));
    memcpy(b, file, file_size);
    wr32(b + 12, AXC_FILE_MAX_SIZE + 1);
    assert_err(axc_params_decode(&p, b, file_size), AXC_E_OVERSIZED);
    memcpy(b, file, file_size);
    b[file_size] = 0;
    assert_err(axc_params_decode(&p, b, file_size + 1), AXC_E_TRAILING_DATA);
    memcpy(b, file, file_size);
    wr32(b + 12, 12); /* declares less than header + CRC */
    assert_err(axc_params_decode(&p, b, file_size), AXC_E_BAD_RECORD);
    /* any single flipped bit is caught by the CRC */
    for (size_t i = 16; i < file_size - 4; ++i) {
        memcpy(b, file, file_size);
        b[i] ^= (unsigned char)(1u << (i % 8));
        assert_err(axc_params_decode(&p, b, file_size), AXC_E_CRC);
    }
}

static void test_record_errors(void **state)
{
    (void)state;
    axc_params p;
    unsigned char b[CAP];
    encode_fixture(FIXTURE_NONCENTRAL185);
    const size_t n = file_size;
    const long image = find_record(file, n, 1), sensor = find_record(file, n, 2),
               radii = find_record(file, n, 3), dist = find_record(file, n, 4),
               shift = find_record(file, n, 5);
    assert_true(image > 0 && sensor > 0 && radii > 0 && dist > 0 && shift > 0);

    /* a record body overrunning the file */
    memcpy(b, file, n);
    wr32(b + shift - 4, 4000);
    reseal(b, n);
    assert_err(axc_params_decode(&p, b, n), AXC_E_BAD_RECORD);
    /* wrong body length for a known record */
    memcpy(b, file, n);
    wr32(b + image - 4, 4);
    memmove(b + image + 4, b + image + 8, n - (size_t)image - 8);
    reseal(b, n - 4);
    assert_err(axc_params_decode(&p, b, n - 4), AXC_E_BAD_RECORD);
    /* a dangling partial record header */
    memcpy(b, file, n - 4);
    memset(b + n - 4, 0, 4);
    reseal(b, n + 4);
    assert_err(axc_params_decode(&p, b, n + 4), AXC_E_BAD_RECORD);

    /* unknown records: required -> error, optional -> skipped */
    for (int optional = 0; optional < 2; ++optional) {
        memcpy(b, file, n - 4);
        unsigned char *r = b + n - 4;
        r[0] = 0x40; r[1] = 0; r[2] = (unsigned char)optional; r[3] = 0;
        wr32(r + 4, 3);
        r[8] = r[9] = r[10] = 0xAB;
        reseal(b, n + 11);
        if (optional) {
            assert_ok(axc_params_decode(&p, b, n + 11));
            axc_params q;
            fixture_params(FIXTURE_NONCENTRAL185, &q);
            assert_memory_equal(&p, &q, sizeof p);
        } else {
            assert_err(axc_params_decode(&p, b, n + 11), AXC_E_UNKNOWN_RECORD);
        }
    }
    /* duplicate: the image record twice */
    memcpy(b, file, n - 4);
    memcpy(b + n - 4, file + image - 8, 16);
    reseal(b, n + 16);
    assert_err(axc_params_decode(&p, b, n + 16), AXC_E_DUPLICATE_RECORD);
    /* missing: turn the radii record into an optional unknown one */
    memcpy(b, file, n);
    b[radii - 8] = 0x41;
    b[radii - 6] = 1;
    reseal(b, n);
    assert_err(axc_params_decode(&p, b, n), AXC_E_MISSING_RECORD);
    /* values: NaN, and finite but beyond float, inside a sealed file */
    memcpy(b, file, n);
    memset(b + radii, 0xFF, 8);
    reseal(b, n);
    assert_err(axc_params_decode(&p, b, n), AXC_E_NONFINITE_PARAM);
    memcpy(b, file, n);
    const double huge = 1e300;
    uint64_t hb;
    memcpy(&hb, &huge, 8);
    for (int i = 0; i < 8; ++i) b[sensor + 8 + i] = (unsigned char)(hb >> 8 * i);
    reseal(b, n);
    assert_err(axc_params_decode(&p, b, n), AXC_E_PARAM_RANGE);
    /* kinds and masks */
    memcpy(b, file, n);
    wr32(b + dist, 9);
    reseal(b, n);
    assert_err(axc_params_decode(&p, b, n), AXC_E_BAD_RADIAL);
    memcpy(b, file, n);
    wr32(b + dist + 4, 0x555u | 1u << 25);
    reseal(b, n);
    assert_err(axc_params_decode(&p, b, n), AXC_E_BAD_RADIAL);
    memcpy(b, file, n);
    wr32(b + dist + 4, 0x557u); /* one more coefficient than stored */
    reseal(b, n);
    assert_err(axc_params_decode(&p, b, n), AXC_E_BAD_RECORD);
    memcpy(b, file, n);
    wr32(b + sensor + 4, 1); /* reserved word */
    reseal(b, n);
    assert_err(axc_params_decode(&p, b, n), AXC_E_BAD_RECORD);
    /* structurally fine, semantically not: decode passes, load refuses */
    memcpy(b, file, n);
    wr32(b + image, 0);
    reseal(b, n);
    assert_ok(axc_params_decode(&p, b, n));
    axc_model m;
    assert_err(axc_model_load(&m, b, n), AXC_E_BAD_IMAGE_SIZE);
    memcpy(b, file, n);
    wr32(b + sensor, 42);
    reseal(b, n);
    assert_err(axc_model_load(&m, b, n), AXC_E_BAD_SENSOR);
}

static void test_table_records(void **state)
{
    (void)state;
    axc_params p;
    unsigned char b[CAP];
    encode_fixture(FIXTURE_TABLE);
    const long dist = find_record(file, file_size, 4);
    memcpy(b, file, file_size);
    wr32(b + dist + 4, 1); /* count 1 */
    reseal(b, file_size);
    assert_err(axc_params_decode(&p, b, file_size), AXC_E_BAD_RADIAL);
    memcpy(b, file, file_size);
    wr32(b + dist + 4, 32); /* count does not match the body */
    reseal(b, file_size);
    assert_err(axc_params_decode(&p, b, file_size), AXC_E_BAD_RECORD);
}

static void test_encode_errors(void **state)
{
    (void)state;
    axc_params p;
    size_t n = 0;
    fixture_params(FIXTURE_CENTRAL6, &p);
    const size_t need = axc_params_encoded_size(&p);
    assert_err(axc_params_encode(&p, file, need - 1, &n), AXC_E_BUFFER_TOO_SMALL);
    assert_err(axc_params_encode(NULL, file, sizeof file, &n), AXC_E_ARGUMENT);
    p.distortion.value[0] = NAN; /* never writes a file that would not load */
    assert_err(axc_params_encode(&p, file, sizeof file, &n), AXC_E_NONFINITE_PARAM);
    p.distortion.kind = 77;
    assert_int_equal(axc_params_encoded_size(&p), 0);
    assert_int_equal(axc_params_encoded_size(NULL), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trip_exact), cmocka_unit_test(test_byte_layout),
        cmocka_unit_test(test_structure_errors), cmocka_unit_test(test_record_errors),
        cmocka_unit_test(test_table_records),    cmocka_unit_test(test_encode_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
