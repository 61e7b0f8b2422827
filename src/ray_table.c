/* Ray tables (axcam_map.h section 1): pixel -> ray by bilinear interpolation
 * of nodes that axc_unproject evaluated once, on a 2^grid_log2 pixel grid. */
#include <math.h>
#include "internal.h"
#include "axcam_map.h"

#define Q15_ONE 32767.0f

static size_t node_bytes(int32_t format)
{
    return (format == AXC_RAYS_FLOAT) ? 4u * sizeof(float)
         : (format == AXC_RAYS_Q15)   ? 4u * sizeof(int16_t) : 0u;
}

size_t axc_ray_table_size(uint32_t image_width, uint32_t image_height,
                          uint32_t grid_log2, int32_t format)
{
    const size_t nb = node_bytes(format);
    if (nb == 0u || grid_log2 > AXC_MAX_GRID_LOG2 || image_width < 1u ||
        image_height < 1u || image_width > AXC_MAX_IMAGE_SIZE || image_height > AXC_MAX_IMAGE_SIZE)
        return 0;
    const size_t cols = AXC_GRID_NODES(image_width, grid_log2);
    const size_t rows = AXC_GRID_NODES(image_height, grid_log2);
    /* 65536^2 nodes of 16 B overflow a 32-bit size_t */
    if (cols > (size_t)-1 / rows || cols * rows > (size_t)-1 / nb) return 0;
    return cols * rows * nb;
}

static int16_t round_q15(float x)
{
    /* |x| <= 32767 here; round half away from zero */
    return (int16_t)(int32_t)(x >= 0.0f ? x + 0.5f : x - 0.5f);
}

int axc_ray_table_build(axc_ray_table *table, const axc_model *model,
                        uint32_t grid_log2, int32_t format, void *buffer, size_t capacity)
{
    if (!table || !model || !buffer || !(model->rho_valid > 0.0f)) return AXC_E_ARGUMENT;
    if (grid_log2 > AXC_MAX_GRID_LOG2 || node_bytes(format) == 0u) return AXC_E_BAD_MAP;
    if (((uintptr_t)buffer & 3u) != 0u) return AXC_E_ALIGNMENT;
    const size_t size = axc_ray_table_size(model->image_width, model->image_height,
                                           grid_log2, format);
    if (size == 0u) return AXC_E_ARGUMENT;
    if (capacity < size) return AXC_E_BUFFER_TOO_SMALL;

    axc_ray_table t;
    t.image_width = model->image_width;
    t.image_height = model->image_height;
    t.grid_log2 = grid_log2;
    t.cols = AXC_GRID_NODES(t.image_width, grid_log2);
    t.rows = AXC_GRID_NODES(t.image_height, grid_log2);
    t.format = format;
    t.origin_scale = 0.0f;
    t.nodes = buffer;
    const float step = (float)(1u << grid_log2);

    if (format == AXC_RAYS_Q15 && !model->central) {
        /* First pass: the largest |oz|, so that it maps to 32767. */
        float oz_max = 0.0f;
        for (uint32_t j = 0; j < t.rows; ++j)
            for (uint32_t i = 0; i < t.cols; ++i) {
                const float px[2] = {(float)i * step, (float)j * step};
                float o[3], d[3];
                if (axc_unproject(model, px, o, d) == AXC_OK && fabsf(o[2]) > oz_max)
                    oz_max = fabsf(o[2]);
            }
        t.origin_scale = oz_max / Q15_ONE;
    }
    const float oz_inverse = (t.origin_scale > 0.0f) ? 1.0f / t.origin_scale : 0.0f;

    float *nf = (float *)buffer;
    int16_t *nq = (int16_t *)buffer;
    for (uint32_t j = 0; j < t.rows; ++j)
        for (uint32_t i = 0; i < t.cols; ++i, nf += 4, nq += 4) {
            const float px[2] = {(float)i * step, (float)j * step};
            float o[3], d[3];
            const int ok = axc_unproject(model, px, o, d) == AXC_OK;
            if (format == AXC_RAYS_FLOAT) {
                nf[0] = ok ? o[2] : 0.0f;
                nf[1] = ok ? d[0] : 0.0f;
                nf[2] = ok ? d[1] : 0.0f;
                nf[3] = ok ? d[2] : NAN;
            } else if (ok) {
                float oz = o[2] * oz_inverse;
                if (oz > Q15_ONE) oz = Q15_ONE; /* rounding of the scale */
                if (oz < -Q15_ONE) oz = -Q15_ONE;
                nq[0] = round_q15(Q15_ONE * d[0]);
                nq[1] = round_q15(Q15_ONE * d[1]);
                nq[2] = round_q15(Q15_ONE * d[2]);
                nq[3] = round_q15(oz);
            } else {
                nq[0] = nq[1] = nq[2] = nq[3] = 0;
            }
        }
    *table = t;
    return AXC_OK;
}

/* Node (i, j) as floats (oz, dx, dy, dz, oz in metres, direction unscaled);
   0 for an invalid node. */
static int load_node(const axc_ray_table *t, uint32_t i, uint32_t j, float n[4])
{
    const size_t k = (size_t)j * t->cols + i;
    if (t->format == AXC_RAYS_FLOAT) {
        const float *p = (const float *)t->nodes + 4u * k;
        if (!(p[3] == p[3])) return 0; /* NaN: invalid */
        n[0] = p[0];
        n[1] = p[1];
        n[2] = p[2];
        n[3] = p[3];
    } else {
        const int16_t *p = (const int16_t *)t->nodes + 4u * k;
        if (p[0] == 0 && p[1] == 0 && p[2] == 0) return 0;
        n[0] = (float)p[3] * t->origin_scale;
        n[1] = (float)p[0];
        n[2] = (float)p[1];
        n[3] = (float)p[2];
    }
    return 1;
}

int axc_ray_table_lookup(const axc_ray_table *table, const float pixel[2],
                         float origin[3], float direction[3])
{
    if (!table || !pixel || !direction || !table->nodes || table->cols < 1u ||
        table->rows < 1u)
        return AXC_E_ARGUMENT;
    if (table->grid_log2 > AXC_MAX_GRID_LOG2 ||
        (table->format != AXC_RAYS_FLOAT && table->format != AXC_RAYS_Q15))
        return AXC_E_BAD_MAP;
    const float u = pixel[0], v = pixel[1];
    if (!((u - u) + (v - v) == 0.0f)) return AXC_E_NONFINITE_INPUT;
    if (!(u >= 0.0f && v >= 0.0f && u <= (float)(table->image_width - 1u) &&
          v <= (float)(table->image_height - 1u)))
        return AXC_E_OUT_OF_FOV;
    /* 2^-g from its bits: no division per lookup */
    union { uint32_t u; float f; } inv_step_bits;
    inv_step_bits.u = (127u - table->grid_log2) << 23;
    const float inv_step = inv_step_bits.f;
    const float x = u * inv_step, y = v * inv_step;
    /* the cell's first node; a single column or row uses its node twice */
    uint32_t i = (uint32_t)x, j = (uint32_t)y;
    if (i + 1u >= table->cols) i = (table->cols >= 2u) ? table->cols - 2u : 0u;
    if (j + 1u >= table->rows) j = (table->rows >= 2u) ? table->rows - 2u : 0u;
    const uint32_t i1 = (table->cols >= 2u) ? i + 1u : i, j1 = (table->rows >= 2u) ? j + 1u : j;
    const float fx = x - (float)i, fy = y - (float)j;
    float n00[4], n10[4], n01[4], n11[4], r[4];
    if (!load_node(table, i, j, n00) || !load_node(table, i1, j, n10) ||
        !load_node(table, i, j1, n01) || !load_node(table, i1, j1, n11))
        return AXC_E_OUT_OF_FOV;
    const float w00 = (1.0f - fx) * (1.0f - fy), w10 = fx * (1.0f - fy);
    const float w01 = (1.0f - fx) * fy, w11 = fx * fy;
    for (int c = 0; c < 4; ++c) r[c] = w00 * n00[c] + w10 * n10[c] + w01 * n01[c] + w11 * n11[c];
    const float norm2 = r[1] * r[1] + r[2] * r[2] + r[3] * r[3];
    if (!(norm2 > 0.0f)) return AXC_E_OUT_OF_FOV; /* opposite nodes cancel: no lens does that */
    const float inv = 1.0f / sqrtf(norm2);
    direction[0] = r[1] * inv;
    direction[1] = r[2] * inv;
    direction[2] = r[3] * inv;
    if (origin) {
        origin[0] = origin[1] = 0.0f;
        origin[2] = r[0];
    }
    return AXC_OK;
}
