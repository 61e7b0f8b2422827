/* The parameter file: encoder and decoder (layout in docs/parameter-file.md).
 *
 *   header  8 magic "\x89AXC\r\n\x1a\n", u16 major, u16 minor, u32 length
 *   records u16 type, u16 flags (bit 0: optional), u32 body length, body
 *   trailer u32 CRC-32 of every byte before it
 * All little-endian; parameters as IEEE-754 float64.
 */
#include <string.h>
#include "internal.h"

#define FORMAT_MAJOR 1
#define FORMAT_MINOR 0
#define HEADER_SIZE 16
#define RECORD_HEADER_SIZE 8
#define CRC_SIZE 4
#define FLAG_OPTIONAL 1u

enum { REC_IMAGE = 1, REC_SENSOR = 2, REC_RADII = 3, REC_DISTORTION = 4,
       REC_VIEWPOINT_SHIFT = 5, REC_COUNT = 6 };

static const unsigned char magic[8] = {0x89, 'A', 'X', 'C', 0x0D, 0x0A, 0x1A, 0x0A};

/* ---- little-endian helpers --------------------------------------------- */
static uint32_t get_u16(const unsigned char *p) { return (uint32_t)p[0] | (uint32_t)p[1] << 8; }
static uint32_t get_u32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}
static void put_u16(unsigned char *p, uint32_t v) { p[0] = (unsigned char)v; p[1] = (unsigned char)(v >> 8); }
static void put_u32(unsigned char *p, uint32_t v)
{
    for (int i = 0; i < 4; ++i) p[i] = (unsigned char)(v >> (8 * i));
}
static void put_f64(unsigned char *p, double v)
{
    uint64_t b;
    memcpy(&b, &v, sizeof b);
    for (int i = 0; i < 8; ++i) p[i] = (unsigned char)(b >> (8 * i));
}
/* Reads n float64 values, each checked finite and float-representable. */
static int get_f64s(const unsigned char *p, double *out, int n)
{
    for (int i = 0; i < n; ++i) {
        uint64_t b = 0;
        float unused;
        for (int j = 7; j >= 0; --j) b = b << 8 | p[8 * i + j];
        memcpy(&out[i], &b, sizeof b);
        int err = axc__f64_to_f32(out[i], &unused);
        if (err) return err;
    }
    return AXC_OK;
}

static int popcount(uint32_t v)
{
    int n = 0;
    for (; v; v &= v - 1u) ++n;
    return n;
}

/* ---- radial records ------------------------------------------------------ */
static size_t radial_body_size(const axc_radial_params *r)
{
    switch (r->kind) {
    case AXC_RADIAL_ZERO: return 8;
    case AXC_RADIAL_POLY: return 8 + 8 * (size_t)popcount(r->power_mask);
    case AXC_RADIAL_TABLE: return 16 + 8 * (size_t)r->count;
    default: return 0;
    }
}

static int decode_radial(axc_radial_params *r, const unsigned char *b, uint32_t n)
{
    memset(r, 0, sizeof *r);
    if (n < 8) return AXC_E_BAD_RECORD;
    r->kind = (int32_t)get_u32(b);
    if (r->kind == AXC_RADIAL_ZERO) {
        return (n == 8 && get_u32(b + 4) == 0u) ? AXC_OK : AXC_E_BAD_RECORD;
    }
    if (r->kind == AXC_RADIAL_POLY) {
        double c[AXC_POLY_MAX_DEGREE + 1];
        r->power_mask = get_u32(b + 4);
        if (r->power_mask == 0u || (r->power_mask >> (AXC_POLY_MAX_DEGREE + 1)) != 0u)
            return AXC_E_BAD_RADIAL;
        const int count = popcount(r->power_mask);
        if (n != 8u + 8u * (uint32_t)count) return AXC_E_BAD_RECORD;
        int err = get_f64s(b + 8, c, count);
        if (err) return err;
        for (int k = 0, i = 0; k <= AXC_POLY_MAX_DEGREE; ++k)
            if ((r->power_mask >> k) & 1u) r->value[k] = c[i++];
        return AXC_OK;
    }
    if (r->kind == AXC_RADIAL_TABLE) {
        const uint32_t count = get_u32(b + 4);
        if (count < 2u || count > AXC_TABLE_MAX_SAMPLES) return AXC_E_BAD_RADIAL;
        if (n != 16u + 8u * count) return AXC_E_BAD_RECORD;
        r->count = (int32_t)count;
        int err = get_f64s(b + 8, &r->table_rho_max, 1);
        if (!err) err = get_f64s(b + 16, r->value, (int)count);
        return err;
    }
    return AXC_E_BAD_RADIAL;
}

static unsigned char *encode_radial(unsigned char *p, const axc_radial_params *r)
{
    put_u32(p, (uint32_t)r->kind);
    if (r->kind == AXC_RADIAL_ZERO) {
        put_u32(p + 4, 0);
        return p + 8;
    }
    if (r->kind == AXC_RADIAL_POLY) {
        put_u32(p + 4, r->power_mask);
        p += 8;
        for (int k = 0; k <= AXC_POLY_MAX_DEGREE; ++k)
            if ((r->power_mask >> k) & 1u) { put_f64(p, r->value[k]); p += 8; }
        return p;
    }
    put_u32(p + 4, (uint32_t)r->count);
    put_f64(p + 8, r->table_rho_max);
    p += 16;
    for (int i = 0; i < r->count; ++i) { put_f64(p, r->value[i]); p += 8; }
    return p;
}

/* ---- decoder --------------------------------------------------------------- */
static int decode_record(axc_params *out, uint32_t type, const unsigned char *b, uint32_t n)
{
    switch (type) {
    case REC_IMAGE:
        if (n != 8) return AXC_E_BAD_RECORD;
        out->image_width = get_u32(b);
        out->image_height = get_u32(b + 4);
        return AXC_OK;
    case REC_SENSOR: {
        double v[8];
        if (n != 72 || get_u32(b + 4) != 0u) return AXC_E_BAD_RECORD;
        out->sensor_kind = (int32_t)get_u32(b);
        int err = get_f64s(b + 8, v, 8);
        if (err) return err;
        memcpy(out->centre, v, sizeof out->centre);
        memcpy(out->stretch, v + 2, sizeof out->stretch);
        memcpy(out->projective, v + 6, sizeof out->projective);
        return AXC_OK;
    }
    case REC_RADII: {
        double v[2];
        if (n != 16) return AXC_E_BAD_RECORD;
        int err = get_f64s(b, v, 2);
        out->rho_ref = v[0];
        out->rho_max = v[1];
        return err;
    }
    case REC_DISTORTION: return decode_radial(&out->distortion, b, n);
    case REC_VIEWPOINT_SHIFT: return decode_radial(&out->viewpoint_shift, b, n);
    default: return AXC_E_UNKNOWN_RECORD;
    }
}

int axc_params_decode(axc_params *params, const void *buf, size_t size)
{
    const unsigned char *p = (const unsigned char *)buf;
    axc_params out;
    int seen[REC_COUNT] = {0};
    if (!params || !buf) return AXC_E_ARGUMENT;
    if (size < sizeof magic) return AXC_E_TRUNCATED;
    if (memcmp(p, magic, sizeof magic) != 0) return AXC_E_BAD_MAGIC;
    if (size < HEADER_SIZE + CRC_SIZE) return AXC_E_TRUNCATED;
    if (get_u16(p + 8) != FORMAT_MAJOR) return AXC_E_VERSION;
    const uint32_t length = get_u32(p + 12);
    if (length > AXC_FILE_MAX_SIZE) return AXC_E_OVERSIZED;
    if (length < HEADER_SIZE + CRC_SIZE) return AXC_E_BAD_RECORD;
    if (size < length) return AXC_E_TRUNCATED;
    if (size > length) return AXC_E_TRAILING_DATA;
    if (axc_crc32(0, p, length - CRC_SIZE) != get_u32(p + length - CRC_SIZE))
        return AXC_E_CRC;

    memset(&out, 0, sizeof out);
    out.viewpoint_shift.kind = AXC_RADIAL_ZERO; /* absent record: central */
    const uint32_t end = length - CRC_SIZE;
    for (uint32_t off = HEADER_SIZE; off < end;) {
        if (end - off < RECORD_HEADER_SIZE) return AXC_E_BAD_RECORD;
        const uint32_t type = get_u16(p + off), flags = get_u16(p + off + 2);
        const uint32_t n = get_u32(p + off + 4);
        off += RECORD_HEADER_SIZE;
        if (n > end - off) return AXC_E_BAD_RECORD;
        if (type > 0u && type < REC_COUNT) {
            if (seen[type]++) return AXC_E_DUPLICATE_RECORD;
            int err = decode_record(&out, type, p + off, n);
            if (err) return err;
        } else if (!(flags & FLAG_OPTIONAL)) {
            return AXC_E_UNKNOWN_RECORD;
        }
        off += n;
    }
    for (int t = REC_IMAGE; t <= REC_DISTORTION; ++t)
        if (!seen[t]) return AXC_E_MISSING_RECORD;
    *params = out;
    return AXC_OK;
}

int axc_model_load(axc_model *model, const void *buf, size_t size)
{
    axc_params params;
    if (!model) return AXC_E_ARGUMENT;
    int err = axc_params_decode(&params, buf, size);
    return err ? err : axc_model_init(model, &params);
}

/* ---- encoder ----------------------------------------------------------------- */
static int has_shift_record(const axc_params *p) { return p->viewpoint_shift.kind != AXC_RADIAL_ZERO; }

size_t axc_params_encoded_size(const axc_params *p)
{
    if (!p) return 0;
    const size_t f = radial_body_size(&p->distortion), g = radial_body_size(&p->viewpoint_shift);
    if (f == 0 || g == 0) return 0;
    return HEADER_SIZE + (RECORD_HEADER_SIZE + 8) + (RECORD_HEADER_SIZE + 72) +
           (RECORD_HEADER_SIZE + 16) + (RECORD_HEADER_SIZE + f) +
           (has_shift_record(p) ? RECORD_HEADER_SIZE + g : 0) + CRC_SIZE;
}

static unsigned char *record(unsigned char *p, uint32_t type, size_t body)
{
    put_u16(p, type);
    put_u16(p + 2, 0);
    put_u32(p + 4, (uint32_t)body);
    return p + RECORD_HEADER_SIZE;
}

int axc_params_encode(const axc_params *params, void *buf, size_t capacity, size_t *size_out)
{
    axc_model check;
    if (!params || !buf) return AXC_E_ARGUMENT;
    int err = axc_model_init(&check, params);
    if (err) return err;
    const size_t size = axc_params_encoded_size(params);
    if (size == 0) return AXC_E_BAD_RADIAL;
    if (capacity < size) return AXC_E_BUFFER_TOO_SMALL;

    unsigned char *p = (unsigned char *)buf, *q = p + HEADER_SIZE;
    memcpy(p, magic, sizeof magic);
    put_u16(p + 8, FORMAT_MAJOR);
    put_u16(p + 10, FORMAT_MINOR);
    put_u32(p + 12, (uint32_t)size);
    q = record(q, REC_IMAGE, 8);
    put_u32(q, params->image_width);
    put_u32(q + 4, params->image_height);
    q = record(q + 8, REC_SENSOR, 72);
    put_u32(q, (uint32_t)params->sensor_kind);
    put_u32(q + 4, 0);
    const double *sensor[3] = {params->centre, params->stretch, params->projective};
    const int sensor_n[3] = {2, 4, 2};
    q += 8;
    for (int s = 0; s < 3; ++s)
        for (int i = 0; i < sensor_n[s]; ++i) { put_f64(q, sensor[s][i]); q += 8; }
    q = record(q, REC_RADII, 16);
    put_f64(q, params->rho_ref);
    put_f64(q + 8, params->rho_max);
    q = record(q + 16, REC_DISTORTION, radial_body_size(&params->distortion));
    q = encode_radial(q, &params->distortion);
    if (has_shift_record(params)) {
        q = record(q, REC_VIEWPOINT_SHIFT, radial_body_size(&params->viewpoint_shift));
        q = encode_radial(q, &params->viewpoint_shift);
    }
    put_u32(q, axc_crc32(0, p, size - CRC_SIZE));
    if (size_out) *size_out = size;
    return AXC_OK;
}
