/* Seed corpus generator for tools/fuzz/fuzz_param_file.c.
 *
 *     make_corpus OUTDIR
 *
 * writes OUTDIR/seed-*.axc: the four test fixtures (tests/support/fixtures.c)
 * encoded with axc_params_encode, and hand-made edge cases built record by
 * record (optional unknown records carrying NaN / huge / zero points, table
 * and odd-power models, reordered records, a few malformed files). Each file
 * is checked against the result it is meant to give, so a change of the
 * format or of the fixtures shows up here. `make fuzz-seeds` (fuzz.mk)
 * refreshes tools/fuzz/corpus/ with it.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "axcam.h"
#include "support/fixtures.h"

#define MAX_FILE 4096
#define MAX_RECORDS 16

typedef struct {
    unsigned char b[MAX_FILE];
    size_t n;
} file_image;

typedef struct {
    unsigned type, flags;
    const unsigned char *body;
    size_t n;
} record_ref;

static const char *outdir;
static int failures;

static void put_u16(unsigned char *p, unsigned v) { p[0] = (unsigned char)v; p[1] = (unsigned char)(v >> 8); }
static void put_u32(unsigned char *p, uint32_t v)
{
    for (int i = 0; i < 4; ++i) p[i] = (unsigned char)(v >> (8 * i));
}
static uint32_t get_u32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}
static void put_f64(unsigned char *p, double v)
{
    uint64_t b;
    memcpy(&b, &v, sizeof b);
    for (int i = 0; i < 8; ++i) p[i] = (unsigned char)(b >> (8 * i));
}
static void put_f32(unsigned char *p, float v)
{
    uint32_t b;
    memcpy(&b, &v, sizeof b);
    put_u32(p, b);
}

static void need(const file_image *f, size_t more)
{
    if (f->n + more > MAX_FILE) {
        fprintf(stderr, "make_corpus: file image too large\n");
        exit(2);
    }
}

/* Header with a placeholder length; finish() fixes it and appends the CRC. */
static void begin(file_image *f, unsigned major, unsigned minor)
{
    static const unsigned char magic[8] = {0x89, 'A', 'X', 'C', 0x0D, 0x0A, 0x1A, 0x0A};
    memcpy(f->b, magic, 8);
    put_u16(f->b + 8, major);
    put_u16(f->b + 10, minor);
    put_u32(f->b + 12, 0);
    f->n = 16;
}

static void add_record(file_image *f, unsigned type, unsigned flags, const void *body, size_t n)
{
    need(f, 8 + n);
    put_u16(f->b + f->n, type);
    put_u16(f->b + f->n + 2, flags);
    put_u32(f->b + f->n + 4, (uint32_t)n);
    if (n) memcpy(f->b + f->n + 8, body, n);
    f->n += 8 + n;
}

static void finish(file_image *f)
{
    need(f, 4);
    put_u32(f->b + 12, (uint32_t)(f->n + 4));
    put_u32(f->b + f->n, axc_crc32(0, f->b, f->n));
    f->n += 4;
}

/* Encoded parameters without their CRC: records can be appended. */
static void from_params(file_image *f, const axc_params *p)
{
    size_t n = 0;
    int err = axc_params_encode(p, f->b, sizeof f->b, &n);
    if (err) {
        fprintf(stderr, "make_corpus: axc_params_encode: %s\n", axc_strerror(err));
        exit(2);
    }
    f->n = n - 4;
}

/* Records of an encoded image (without CRC), for reordering. */
static int split_records(const file_image *f, record_ref *r)
{
    int count = 0;
    for (size_t off = 16; off + 8 <= f->n && count < MAX_RECORDS; ++count) {
        r[count].type = f->b[off] | (unsigned)f->b[off + 1] << 8;
        r[count].flags = f->b[off + 2] | (unsigned)f->b[off + 3] << 8;
        r[count].n = get_u32(f->b + off + 4);
        r[count].body = f->b + off + 8;
        off += 8 + r[count].n;
    }
    return count;
}

/* Writes OUTDIR/seed-NAME.axc and checks decode / model results. */
static void emit(const char *name, const file_image *f, int want_decode, int want_model)
{
    char path[1024];
    axc_params p;
    axc_model m;
    const int dec = axc_params_decode(&p, f->b, f->n);
    const int mod = dec ? dec : axc_model_init(&m, &p);
    const int ok = dec == want_decode && (dec != AXC_OK || mod == want_model);
    printf("%-32s %5zu bytes  decode %4d  model %4d%s\n", name, f->n, dec, mod,
           ok ? "" : "   <-- unexpected");
    if (!ok) ++failures;
    snprintf(path, sizeof path, "%s/seed-%s.axc", outdir, name);
    FILE *out = fopen(path, "wb");
    if (!out || fwrite(f->b, 1, f->n, out) != f->n || fclose(out) != 0) {
        fprintf(stderr, "make_corpus: cannot write %s\n", path);
        exit(2);
    }
}

/* Body of an optional unknown record: (x, y, z) float triples that the fuzz
   target projects, so mutations start from interesting points. */
static size_t points_body(unsigned char *b)
{
    static const float pts[][3] = {
        {0.0f, 0.0f, 0.0f}, {NAN, 1.0f, 1.0f}, {3.0e38f, 3.0e38f, 1.0f},
        {1.0f, 0.0f, -1.0e-30f}, {1e-40f, 0.0f, 1.0f}, {INFINITY, 0.0f, 1.0f},
        {0.5f, -0.25f, -0.1f}, {1e20f, 0.0f, 1e-20f}};
    size_t n = 0;
    for (size_t i = 0; i < sizeof pts / sizeof pts[0]; ++i)
        for (int k = 0; k < 3; ++k, n += 4) put_f32(b + n, pts[i][k]);
    return n;
}

/* The four fixtures as axc_params_encode writes them. */
static void emit_fixtures(void)
{
    file_image f;
    axc_params p;
    for (int i = 0; i < FIXTURE_COUNT; ++i) {
        char name[64];
        fixture_params(i, &p);
        from_params(&f, &p);
        finish(&f);
        snprintf(name, sizeof name, "fixture-%s", fixture_name(i));
        emit(name, &f, AXC_OK, AXC_OK);
    }
}

/* Fixtures with an optional unknown record of points (type 0x7F01). */
static void emit_unknown_optional_records(void)
{
    file_image f;
    axc_params p;
    unsigned char body[1024];
    const size_t n = points_body(body);
    fixture_params(FIXTURE_NONCENTRAL185, &p);
    from_params(&f, &p);
    add_record(&f, 0x7F01, 1, body, n);
    finish(&f);
    emit("noncentral185-points", &f, AXC_OK, AXC_OK);
    fixture_params(FIXTURE_TABLE, &p);
    from_params(&f, &p);
    add_record(&f, 0x7F01, 1, body, n);
    add_record(&f, 0xFFFF, 1, NULL, 0); /* empty optional record */
    finish(&f);
    emit("table-points", &f, AXC_OK, AXC_OK);
}

/* Records in reverse order, a newer minor version, an explicit zero
   viewpoint-shift record. */
static void emit_order_and_versions(void)
{
    file_image f;
    axc_params p;
    unsigned char body[1024];
    record_ref r[MAX_RECORDS];
    file_image src;
    fixture_params(FIXTURE_NONCENTRAL185, &p);
    from_params(&src, &p);
    const int count = split_records(&src, r);
    begin(&f, 1, 3);
    for (int i = count - 1; i >= 0; --i) add_record(&f, r[i].type, r[i].flags, r[i].body, r[i].n);
    finish(&f);
    emit("reversed-minor3", &f, AXC_OK, AXC_OK);

    fixture_params(FIXTURE_CENTRAL6, &p);
    from_params(&f, &p);
    memset(body, 0, 8);
    add_record(&f, 5, 0, body, 8);
    finish(&f);
    emit("explicit-zero-shift", &f, AXC_OK, AXC_OK);
}

/* Smallest table (2 samples) on a 1x1 image; polynomial with all 20
   powers; table f with polynomial g; polynomial f with table g. */
static void emit_radial_kinds(void)
{
    file_image f;
    axc_params p;
    axc_params_defaults(&p, 1, 1, 0.0, 0.0);
    p.rho_ref = p.rho_max = 1.0;
    p.distortion.kind = AXC_RADIAL_TABLE;
    p.distortion.count = 2;
    p.distortion.table_rho_max = 1.0;
    p.distortion.value[0] = 2.0;
    p.distortion.value[1] = 1.5;
    from_params(&f, &p);
    finish(&f);
    emit("table2-1x1", &f, AXC_OK, AXC_OK);

    axc_params_defaults(&p, 640, 480, 320.5, 239.5);
    p.sensor_kind = AXC_SENSOR_AFFINE;
    p.stretch[0] = 0.98; p.stretch[1] = 0.01; p.stretch[2] = -0.02; p.stretch[3] = 1.01;
    p.rho_ref = p.rho_max = 400.0;
    p.distortion.power_mask = 0xFFFFFu;
    for (int k = 0; k <= AXC_POLY_MAX_DEGREE; ++k)
        p.distortion.value[k] = (k == 0) ? 300.0 : ((k & 1) ? 1.0 : -1.0) * 40.0 / (k * k);
    from_params(&f, &p);
    finish(&f);
    emit("poly-all-powers", &f, AXC_OK, AXC_OK);

    fixture_params(FIXTURE_TABLE, &p);
    memset(&p.viewpoint_shift, 0, sizeof p.viewpoint_shift);
    p.viewpoint_shift.kind = AXC_RADIAL_POLY;
    p.viewpoint_shift.power_mask = 0x6u;
    p.viewpoint_shift.value[1] = -0.001;
    p.viewpoint_shift.value[2] = 0.01;
    from_params(&f, &p);
    finish(&f);
    emit("table-f-poly-g", &f, AXC_OK, AXC_OK);

    axc_params t;
    fixture_params(FIXTURE_TABLE, &t);
    fixture_params(FIXTURE_CENTRAL6, &p);
    p.viewpoint_shift = t.viewpoint_shift;
    p.viewpoint_shift.table_rho_max = 900.0; /* shorter than rho_max */
    from_params(&f, &p);
    finish(&f);
    emit("poly-f-table-g", &f, AXC_OK, AXC_OK);
}

/* Strong homography (close to the horizon limit), and tiny / subnormal
   values: a g that is zero in float, coefficients below float's range. */
static void emit_extreme_values(void)
{
    file_image f;
    axc_params p;
    fixture_params(FIXTURE_NONCENTRAL185, &p);
    p.projective[0] = 5e-4;
    p.projective[1] = -2.4e-4;
    from_params(&f, &p);
    finish(&f);
    emit("homography-strong", &f, AXC_OK, AXC_OK);

    fixture_params(FIXTURE_CENTRAL6, &p);
    p.distortion.value[10] = 1e-300;
    p.viewpoint_shift.kind = AXC_RADIAL_POLY;
    p.viewpoint_shift.power_mask = 0x80001u;
    p.viewpoint_shift.value[0] = 1e-45;
    p.viewpoint_shift.value[19] = -4e-39;
    from_params(&f, &p);
    finish(&f);
    emit("subnormal-values", &f, AXC_OK, AXC_OK);
}

/* Files the decoder accepts but axc_model_init rejects. */
static void emit_model_rejections(void)
{
    file_image f;
    axc_params p;
    fixture_params(FIXTURE_CENTRAL6, &p);
    from_params(&f, &p);
    /* stretch (row-major) at header 16 + image record 16 + sensor record
       header 8 + kind/reserved 8 + centre 16 = 64: [1 2; 2 4], det 0 */
    put_f64(f.b + 64, 1.0);
    put_f64(f.b + 72, 2.0);
    put_f64(f.b + 80, 2.0);
    put_f64(f.b + 88, 4.0);
    put_u32(f.b + 12, (uint32_t)(f.n + 4));
    put_u32(f.b + f.n, axc_crc32(0, f.b, f.n));
    f.n += 4;
    emit("singular-stretch", &f, AXC_OK, AXC_E_BAD_SENSOR);
}

/* Malformed files (decoder errors past the CRC check). */
static void emit_decoder_errors(void)
{
    file_image f;
    axc_params p;
    unsigned char body[1024];
    fixture_params(FIXTURE_OCAMCALIB, &p);
    from_params(&f, &p);
    memset(body, 0, 16);
    add_record(&f, 0x0040, 0, body, 16); /* unknown, required */
    finish(&f);
    emit("unknown-required", &f, AXC_E_UNKNOWN_RECORD, 0);

    record_ref r[MAX_RECORDS];
    file_image src;
    from_params(&src, &p);
    const int count = split_records(&src, r);
    begin(&f, 1, 0);
    for (int i = 0; i < count; ++i) add_record(&f, r[i].type, r[i].flags, r[i].body, r[i].n);
    add_record(&f, r[2].type, 0, r[2].body, r[2].n);
    finish(&f);
    emit("duplicate-radii", &f, AXC_E_DUPLICATE_RECORD, 0);

    begin(&f, 1, 0);
    for (int i = 0; i < count; ++i)
        if (r[i].type != 3) add_record(&f, r[i].type, r[i].flags, r[i].body, r[i].n);
    finish(&f);
    emit("missing-radii", &f, AXC_E_MISSING_RECORD, 0);

    fixture_params(FIXTURE_TABLE, &p);
    from_params(&f, &p);
    finish(&f);
    f.b[f.n - 1] ^= 0x5A;
    emit("bad-crc", &f, AXC_E_CRC, 0);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: %s OUTDIR\n", argv[0]);
        return 2;
    }
    outdir = argv[1];
    emit_fixtures();
    emit_unknown_optional_records();
    emit_order_and_versions();
    emit_radial_kinds();
    emit_extreme_values();
    emit_model_rejections();
    emit_decoder_errors();
    if (failures) fprintf(stderr, "make_corpus: %d seed(s) with unexpected results\n", failures);
    return failures ? 1 : 0;
}
