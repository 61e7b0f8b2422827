/* YUYV (4:2:2) and NV12 (4:2:0) remap. Luma is sampled per pixel; chroma
 * per pair (YUYV) or 2x2 block (NV12) at the mean source position of its
 * pixels, in chroma-plane coordinates. Chroma sits at the centre of the
 * luma samples it covers (luma x = 2 cx + 1/2, and for NV12 also
 * y = 2 cy + 1/2), in the source as in the output, so an identity map
 * copies chroma exactly: cx = (mean x - 1/2) / 2, rounded half up to
 * 1/32 px. A pair or block with an invalid entry gets the constant chroma. */
#include "remap_internal.h"

static void plane_init(axc__plane *pl, const uint8_t *data, size_t stride, uint32_t w,
                       uint32_t h, int replicate, uint8_t b0, uint8_t b1)
{
    pl->data = data;
    pl->stride = stride;
    pl->width = (int32_t)w;
    pl->height = (int32_t)h;
    pl->replicate = replicate;
    pl->border[0] = b0;
    pl->border[1] = b1;
    pl->border[2] = 0;
}

void axc__remap_yuyv(const axc_map *m, const axc_image *src, axc_image *dst,
                     int replicate, const uint8_t border[3], uint32_t y0, uint32_t y1)
{
    axc__plane luma, chroma;
    uint32_t tx[AXC__CHUNK], ty[AXC__CHUNK], y, x, n, i;
    axc__mesh_row it;
    plane_init(&luma, src->data, src->stride, src->width, src->height, replicate,
               border[0], 0);
    plane_init(&chroma, src->data + 1, src->stride, src->width / 2u, src->height,
               replicate, border[1], border[2]);
    for (y = y0; y < y1; ++y) {
        uint8_t *row = dst->data + (size_t)y * dst->stride;
        if (m->kind == AXC_MAP_MESH) axc__mesh_row_init(&it, m, y, AXC__TBIAS);
        for (x = 0; x < m->width; x += n) {
            uint8_t *o = row + 2 * (size_t)x;
            n = m->width - x < AXC__CHUNK ? m->width - x : AXC__CHUNK;
            axc__map_row_t(m, &it, y, x, n, tx, ty);
            for (i = 0; i < n; ++i) axc__sample_t(&luma, tx[i], ty[i], o + 2 * i, 1, 2, 1, 1);
            for (i = 0; i < n; i += 2) {
                uint8_t *oc = o + 2 * i + 1;
                if (tx[i] == 0 || tx[i + 1] == 0) {
                    axc__fill(oc, chroma.border, 2, 2);
                } else {
                    /* (t0 + t1 - 32 + 2) / 4: bias 2^24 -> 2^22, restored */
                    uint32_t cx = ((tx[i] + tx[i + 1] - 30u) >> 2) + (AXC__TBIAS >> 1);
                    uint32_t cy = (ty[i] + ty[i + 1] + 1u) >> 1;
                    axc__sample_t(&chroma, cx, cy, oc, 2, 4, 2, 2);
                }
            }
        }
    }
}

void axc__remap_nv12(const axc_map *m, const axc_image *src, axc_image *dst,
                     int replicate, const uint8_t border[3], uint32_t y0, uint32_t y1)
{
    axc__plane luma, chroma;
    uint32_t tx[2][AXC__CHUNK], ty[2][AXC__CHUNK], y, x, n, i, r;
    axc__mesh_row it[2];
    plane_init(&luma, src->data, src->stride, src->width, src->height, replicate,
               border[0], 0);
    plane_init(&chroma, src->data_uv, src->stride_uv, src->width / 2u, src->height / 2u,
               replicate, border[1], border[2]);
    for (y = y0; y < y1; y += 2) {
        uint8_t *uv = dst->data_uv + (size_t)(y / 2u) * dst->stride_uv;
        if (m->kind == AXC_MAP_MESH) {
            axc__mesh_row_init(&it[0], m, y, AXC__TBIAS);
            axc__mesh_row_init(&it[1], m, y + 1, AXC__TBIAS);
        }
        for (x = 0; x < m->width; x += n) {
            n = m->width - x < AXC__CHUNK ? m->width - x : AXC__CHUNK;
            for (r = 0; r < 2; ++r) {
                uint8_t *o = dst->data + (size_t)(y + r) * dst->stride + x;
                axc__map_row_t(m, &it[r], y + r, x, n, tx[r], ty[r]);
                for (i = 0; i < n; ++i) axc__sample_t(&luma, tx[r][i], ty[r][i], o + i, 1, 1, 1, 1);
            }
            for (i = 0; i < n; i += 2) {
                uint8_t *oc = uv + x + i;
                if (tx[0][i] == 0 || tx[0][i + 1] == 0 || tx[1][i] == 0 || tx[1][i + 1] == 0) {
                    axc__fill(oc, chroma.border, 2, 1);
                } else {
                    /* (sum - 64 + 4) / 8: bias 2^25 -> 2^22, restored */
                    uint32_t sx = tx[0][i] + tx[0][i + 1] + tx[1][i] + tx[1][i + 1];
                    uint32_t sy = ty[0][i] + ty[0][i + 1] + ty[1][i] + ty[1][i + 1];
                    uint32_t cx = ((sx - 60u) >> 3) + (AXC__TBIAS - (AXC__TBIAS >> 1));
                    uint32_t cy = ((sy - 60u) >> 3) + (AXC__TBIAS - (AXC__TBIAS >> 1));
                    axc__sample_t(&chroma, cx, cy, oc, 2, 2, 1, 1);
                }
            }
        }
    }
}
