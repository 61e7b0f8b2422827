/* Parameter file decoder: structure, CRC, and every value finite and
   float-representable (docs/parameter-file.md). The meaning is checked by
   axc_model_init. */
#include <string.h>
#include "param_format.h"
#include "le_bytes.h"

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

static int decode_radial(axc_radial_params *r, const unsigned char *b, uint32_t n)
{
    if (n < 8) return AXC_E_BAD_RECORD;
    const uint32_t word = axc__get_u32(b + 4); /* ZERO: 0; POLY: power mask; TABLE: count */
    r->kind = (int32_t)axc__get_u32(b);
    if (r->kind == AXC_RADIAL_ZERO) return (n == 8 && word == 0u) ? AXC_OK : AXC_E_BAD_RECORD;
    if (r->kind == AXC_RADIAL_POLY) {
        if (word == 0u || (word >> (AXC_POLY_MAX_DEGREE + 1)) != 0u) return AXC_E_BAD_RADIAL;
        if (n != 8u + 8u * (uint32_t)axc__popcount(word)) return AXC_E_BAD_RECORD;
        r->power_mask = word;
        b += 8;
        for (int k = 0; k <= AXC_POLY_MAX_DEGREE; ++k) /* stored lowest power first */
            if ((word >> k) & 1u) {
                int err = get_f64s(b, &r->value[k], 1);
                if (err) return err;
                b += 8;
            }
        return AXC_OK;
    }
    if (r->kind == AXC_RADIAL_TABLE) {
        if (word < 2u || word > AXC_TABLE_MAX_SAMPLES) return AXC_E_BAD_RADIAL;
        if (n != 16u + 8u * word) return AXC_E_BAD_RECORD;
        r->count = (int32_t)word;
        int err = get_f64s(b + 8, &r->table_rho_max, 1);
        return err ? err : get_f64s(b + 16, r->value, (int)word);
    }
    return AXC_E_BAD_RADIAL;
}

static int decode_record(axc_params *out, uint32_t type, const unsigned char *b, uint32_t n)
{
    switch (type) {
    case REC_IMAGE:
        if (n != IMAGE_BODY) return AXC_E_BAD_RECORD;
        out->image_width = axc__get_u32(b);
        out->image_height = axc__get_u32(b + 4);
        return AXC_OK;
    case REC_SENSOR: {
        if (n != SENSOR_BODY || axc__get_u32(b + 4) != 0u) return AXC_E_BAD_RECORD;
        out->sensor_kind = (int32_t)axc__get_u32(b);
        int err = get_f64s(b + 8, out->centre, 2);
        if (!err) err = get_f64s(b + 24, out->stretch, 4);
        return err ? err : get_f64s(b + 56, out->projective, 2);
    }
    case REC_RADII: {
        if (n != RADII_BODY) return AXC_E_BAD_RECORD;
        int err = get_f64s(b, &out->rho_ref, 1);
        return err ? err : get_f64s(b + 8, &out->rho_max, 1);
    }
    case REC_DISTORTION: return decode_radial(&out->distortion, b, n);
    case REC_VIEWPOINT_SHIFT: return decode_radial(&out->viewpoint_shift, b, n);
    case REC_RIG_POSE: {
        if (n != RIG_POSE_BODY || axc__get_u32(b + 4) != 0u) return AXC_E_BAD_RECORD;
        out->has_pose = 1;
        out->rig_index = axc__get_u32(b);
        int err = get_f64s(b + 8, out->pose.rotation, 9);
        return err ? err : get_f64s(b + 80, out->pose.translation, 3);
    }
    default: return AXC_E_UNKNOWN_RECORD;
    }
}

static int decode(axc_params *out, const unsigned char *p, size_t size)
{
    int seen[REC_COUNT] = {0};
    if (size < sizeof axc__magic) return AXC_E_TRUNCATED;
    if (memcmp(p, axc__magic, sizeof axc__magic) != 0) return AXC_E_BAD_MAGIC;
    if (size < HEADER_SIZE + CRC_SIZE) return AXC_E_TRUNCATED;
    if (axc__get_u16(p + 8) != FORMAT_MAJOR) return AXC_E_VERSION;
    const uint32_t length = axc__get_u32(p + 12);
    if (length > AXC_FILE_MAX_SIZE) return AXC_E_OVERSIZED;
    if (length < HEADER_SIZE + CRC_SIZE) return AXC_E_BAD_RECORD;
    if (size < length) return AXC_E_TRUNCATED;
    if (size > length) return AXC_E_TRAILING_DATA;
    if (axc_crc32(0, p, length - CRC_SIZE) != axc__get_u32(p + length - CRC_SIZE))
        return AXC_E_CRC;

    const uint32_t end = length - CRC_SIZE;
    for (uint32_t off = HEADER_SIZE; off < end;) {
        if (end - off < RECORD_HEADER_SIZE) return AXC_E_BAD_RECORD;
        const uint32_t type = axc__get_u16(p + off), flags = axc__get_u16(p + off + 2);
        const uint32_t n = axc__get_u32(p + off + 4);
        off += RECORD_HEADER_SIZE;
        if (n > end - off) return AXC_E_BAD_RECORD;
        if (type > 0u && type < REC_COUNT) {
            if (seen[type]++) return AXC_E_DUPLICATE_RECORD;
            int err = decode_record(out, type, p + off, n);
            if (err) return err;
        } else if (!(flags & FLAG_OPTIONAL)) {
            return AXC_E_UNKNOWN_RECORD;
        }
        off += n;
    }
    for (int t = REC_IMAGE; t <= REC_DISTORTION; ++t)
        if (!seen[t]) return AXC_E_MISSING_RECORD;
    return AXC_OK;
}

/* Decodes in place (a device has no room for a second copy); an absent
   VIEWPOINT_SHIFT record leaves kind AXC_RADIAL_ZERO (0): central. */
int axc_params_decode(axc_params *params, const void *buf, size_t size)
{
    if (!params || !buf) return AXC_E_ARGUMENT;
    memset(params, 0, sizeof *params);
    const int err = decode(params, (const unsigned char *)buf, size);
    if (err) memset(params, 0, sizeof *params);
    return err;
}

int axc_model_load(axc_model *model, const void *buf, size_t size)
{
    axc_params params;
    if (!model) return AXC_E_ARGUMENT;
    int err = axc_params_decode(&params, buf, size);
    return err ? err : axc_model_init(model, &params);
}

