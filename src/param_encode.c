/* Parameter file encoder (docs/parameter-file.md). Writes only parameters
   that axc_model_init accepts, so every file written also loads. */
#include <string.h>
#include "param_format.h"
#include "le_bytes.h"

static void put_f64(unsigned char *p, double v)
{
    uint64_t b;
    memcpy(&b, &v, sizeof b);
    for (int i = 0; i < 8; ++i) p[i] = (unsigned char)(b >> (8 * i));
}
static size_t radial_body_size(const axc_radial_params *r)
{
    switch (r->kind) {
    case AXC_RADIAL_ZERO: return 8;
    case AXC_RADIAL_POLY: return 8 + 8 * (size_t)axc__popcount(r->power_mask);
    case AXC_RADIAL_TABLE: return 16 + 8 * (size_t)r->count;
    default: return 0;
    }
}

static unsigned char *encode_radial(unsigned char *p, const axc_radial_params *r)
{
    axc__put_u32(p, (uint32_t)r->kind);
    if (r->kind == AXC_RADIAL_ZERO) {
        axc__put_u32(p + 4, 0);
        return p + 8;
    }
    if (r->kind == AXC_RADIAL_POLY) {
        axc__put_u32(p + 4, r->power_mask);
        p += 8;
        for (int k = 0; k <= AXC_POLY_MAX_DEGREE; ++k)
            if ((r->power_mask >> k) & 1u) { put_f64(p, r->value[k]); p += 8; }
        return p;
    }
    axc__put_u32(p + 4, (uint32_t)r->count);
    put_f64(p + 8, r->table_rho_max);
    p += 16;
    for (int i = 0; i < r->count; ++i) { put_f64(p, r->value[i]); p += 8; }
    return p;
}

static int has_shift_record(const axc_params *p) { return p->viewpoint_shift.kind != AXC_RADIAL_ZERO; }

size_t axc_params_encoded_size(const axc_params *p)
{
    if (!p) return 0;
    const size_t f = radial_body_size(&p->distortion), g = radial_body_size(&p->viewpoint_shift);
    if (f == 0 || g == 0) return 0;
    return HEADER_SIZE + (RECORD_HEADER_SIZE + IMAGE_BODY) + (RECORD_HEADER_SIZE + SENSOR_BODY) +
           (RECORD_HEADER_SIZE + RADII_BODY) + (RECORD_HEADER_SIZE + f) +
           (has_shift_record(p) ? RECORD_HEADER_SIZE + g : 0) +
           (p->has_pose ? RECORD_HEADER_SIZE + RIG_POSE_BODY : 0) + CRC_SIZE;
}

static unsigned char *record(unsigned char *p, uint32_t type, size_t body)
{
    axc__put_u16(p, type);
    axc__put_u16(p + 2, type == REC_RIG_POSE ? FLAG_OPTIONAL : 0u); /* 1.0 readers skip it */
    axc__put_u32(p + 4, (uint32_t)body);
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
    memcpy(p, axc__magic, sizeof axc__magic);
    axc__put_u16(p + 8, FORMAT_MAJOR);
    axc__put_u16(p + 10, params->has_pose ? FORMAT_MINOR_POSE : FORMAT_MINOR);
    axc__put_u32(p + 12, (uint32_t)size);
    q = record(q, REC_IMAGE, IMAGE_BODY);
    axc__put_u32(q, params->image_width);
    axc__put_u32(q + 4, params->image_height);
    q = record(q + IMAGE_BODY, REC_SENSOR, SENSOR_BODY);
    axc__put_u32(q, (uint32_t)params->sensor_kind);
    axc__put_u32(q + 4, 0);
    const double *sensor[3] = {params->centre, params->stretch, params->projective};
    const int sensor_n[3] = {2, 4, 2};
    q += 8;
    for (int s = 0; s < 3; ++s)
        for (int i = 0; i < sensor_n[s]; ++i) { put_f64(q, sensor[s][i]); q += 8; }
    q = record(q, REC_RADII, RADII_BODY);
    put_f64(q, params->rho_ref);
    put_f64(q + 8, params->rho_max);
    q = record(q + 16, REC_DISTORTION, radial_body_size(&params->distortion));
    q = encode_radial(q, &params->distortion);
    if (has_shift_record(params)) {
        q = record(q, REC_VIEWPOINT_SHIFT, radial_body_size(&params->viewpoint_shift));
        q = encode_radial(q, &params->viewpoint_shift);
    }
    if (params->has_pose) {
        q = record(q, REC_RIG_POSE, RIG_POSE_BODY);
        axc__put_u32(q, params->rig_index);
        axc__put_u32(q + 4, 0);
        q += 8;
        for (int i = 0; i < 9; ++i) { put_f64(q, params->pose.rotation[i]); q += 8; }
        for (int i = 0; i < 3; ++i) { put_f64(q, params->pose.translation[i]); q += 8; }
    }
    axc__put_u32(q, axc_crc32(0, p, size - CRC_SIZE));
    if (size_out) *size_out = size;
    return AXC_OK;
}
