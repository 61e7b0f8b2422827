/* Remap: images, argument checks, mesh row decoding, and the GREY and
 * RGB24 kernels (remap_internal.h describes the coordinate forms). */
#include "remap_internal.h"

/* ---- images ------------------------------------------------------------- */

static size_t row_bytes(int32_t format, uint32_t width)
{
    switch (format) {
    case AXC_PIXEL_GREY: return width;
    case AXC_PIXEL_RGB24: return (size_t)width * 3u;
    case AXC_PIXEL_YUYV: return (size_t)width * 2u;
    case AXC_PIXEL_NV12: return width;
    default: return 0;
    }
}

static int format_check(int32_t format, uint32_t width, uint32_t height)
{
    if (row_bytes(format, 1) == 0) return AXC_E_BAD_IMAGE;
    if (width == 0 || height == 0 || width > AXC_MAX_IMAGE_SIZE || height > AXC_MAX_IMAGE_SIZE)
        return AXC_E_BAD_IMAGE_SIZE;
    if ((format == AXC_PIXEL_YUYV || format == AXC_PIXEL_NV12) && (width & 1u))
        return AXC_E_BAD_IMAGE;
    if (format == AXC_PIXEL_NV12 && (height & 1u)) return AXC_E_BAD_IMAGE;
    return AXC_OK;
}

size_t axc_image_size(int32_t format, uint32_t width, uint32_t height)
{
    size_t n;
    if (format_check(format, width, height) != AXC_OK) return 0;
    n = row_bytes(format, width) * height;
    if (format == AXC_PIXEL_NV12) n += n / 2u;
    return n;
}

int axc_image_init(axc_image *image, int32_t format, uint32_t width,
                   uint32_t height, void *data)
{
    int rc;
    if (!image || !data) return AXC_E_ARGUMENT;
    rc = format_check(format, width, height);
    if (rc != AXC_OK) return rc;
    image->format = format;
    image->width = width;
    image->height = height;
    image->stride = (uint32_t)row_bytes(format, width);
    image->data = (uint8_t *)data;
    image->data_uv = NULL;
    image->stride_uv = 0;
    if (format == AXC_PIXEL_NV12) {
        image->data_uv = image->data + (size_t)width * height;
        image->stride_uv = width;
    }
    return AXC_OK;
}

static int image_check(const axc_image *im, uint32_t width, uint32_t height)
{
    if (!im->data || (im->format == AXC_PIXEL_NV12 && !im->data_uv)) return AXC_E_ARGUMENT;
    if (format_check(im->format, im->width, im->height) != AXC_OK) return AXC_E_BAD_IMAGE;
    if (im->width != width || im->height != height) return AXC_E_BAD_IMAGE;
    if (im->stride < row_bytes(im->format, im->width)) return AXC_E_BAD_IMAGE;
    if (im->format == AXC_PIXEL_NV12 && im->stride_uv < im->width) return AXC_E_BAD_IMAGE;
    return AXC_OK;
}

/* ---- mesh rows (remap_internal.h describes the accumulators) ----------- */

const uint64_t axc__hweight[AXC__ONE] = {
#define W_(f) ((uint64_t)(f) | (uint64_t)(32 - (f)) << 20)
    W_(0),  W_(1),  W_(2),  W_(3),  W_(4),  W_(5),  W_(6),  W_(7),
    W_(8),  W_(9),  W_(10), W_(11), W_(12), W_(13), W_(14), W_(15),
    W_(16), W_(17), W_(18), W_(19), W_(20), W_(21), W_(22), W_(23),
    W_(24), W_(25), W_(26), W_(27), W_(28), W_(29), W_(30), W_(31)
#undef W_
};

/* (uint64) v << sh for a signed v: exact modulo 2^64 (left shifts of
   negative values are undefined in C99). */
static uint64_t lsh(int64_t v, int sh)
{
    return (uint64_t)v << sh;
}

/* Sets up the segment that starts at it->x: cell, end, validity, the
   accumulators and their steps. */
static void mesh_segment(axc__mesh_row *it)
{
    uint32_t g = it->g, kx = it->x >> g;
    const int16_t *a, *b, *c, *d;
    size_t dx = it->cols > 1 ? 2u : 0u;
    if (it->cols < 2) kx = 0;
    else if (kx > it->cols - 2) kx = it->cols - 2;
    it->kx = kx;
    it->end = (it->cols < 2 || kx + 2 >= it->cols) ? it->width : (kx + 1) << g;
    a = it->r0 + 2 * (size_t)kx;
    b = a + dx;
    c = it->r1 + 2 * (size_t)kx;
    d = c + dx;
    it->valid = !(axc__node_invalid(a) || axc__node_invalid(b) || axc__node_invalid(c) ||
                  axc__node_invalid(d));
    if (it->valid) {
        int32_t wa = it->wa, wb = it->wb;
        int32_t clx = wa * a[0] + wb * c[0], crx = wa * b[0] + wb * d[0];
        int32_t cly = wa * a[1] + wb * c[1], cry = wa * b[1] + wb * d[1];
        int32_t ax = (int32_t)(it->x - (kx << g)), S = (int32_t)1 << g;
        int64_t ox = (int64_t)(S - ax) * clx + (int64_t)ax * crx;
        int64_t oy = (int64_t)(S - ax) * cly + (int64_t)ax * cry;
        it->ux = lsh(ox, it->sh) + ((uint64_t)1 << 31) +
                 ((uint64_t)(it->x * (uint32_t)AXC__ONE + it->bias) << 32);
        it->uy = lsh(oy, it->sh) + it->ybase;
        it->sx = lsh((int64_t)crx - clx, it->sh) + ((uint64_t)AXC__ONE << 32);
        it->sy = lsh((int64_t)cry - cly, it->sh);
    }
}

void axc__mesh_row_init(axc__mesh_row *it, const axc_map *m, uint32_t y, uint32_t bias)
{
    uint32_t ky;
    int32_t ay;
    it->g = m->grid_log2;
    it->cols = m->cols;
    it->width = m->width;
    it->bias = bias;
    it->sh = 32 - ((int)m->frac_bits + 2 * (int)m->grid_log2 - AXC_MAP_FRAC_BITS);
    axc__mesh_cell(y, it->g, m->rows, &ky, &ay);
    it->wa = ((int32_t)1 << it->g) - ay;
    it->wb = ay;
    it->r0 = m->xy + 2 * (size_t)ky * m->cols;
    it->r1 = it->r0 + (m->rows > 1 ? 2 * (size_t)m->cols : 0u);
    it->ybase = ((uint64_t)(y * (uint32_t)AXC__ONE + bias) << 32) + ((uint64_t)1 << 31);
    it->x = 0;
    mesh_segment(it);
}

void axc__mesh_row_next(axc__mesh_row *it)
{
    it->x = it->end;
    mesh_segment(it);
}

void axc__map_row_t(const axc_map *m, axc__mesh_row *it, uint32_t y, uint32_t x0,
                    uint32_t n, uint32_t *tx, uint32_t *ty)
{
    if (m->kind == AXC_MAP_MESH) {
        uint32_t i = 0;
        (void)y;
        (void)x0;
        while (i < n) {
            uint32_t k, cnt;
            if (it->x == it->end) axc__mesh_row_next(it);
            cnt = it->end - it->x;
            if (cnt > n - i) cnt = n - i;
            if (!it->valid) {
                for (k = 0; k < cnt; ++k) tx[i + k] = ty[i + k] = 0;
            } else {
                uint64_t ux = it->ux, uy = it->uy, sx = it->sx, sy = it->sy;
                for (k = 0; k < cnt; ++k) {
                    tx[i + k] = (uint32_t)(ux >> 32);
                    ty[i + k] = (uint32_t)(uy >> 32);
                    ux += sx;
                    uy += sy;
                }
                it->ux = ux;
                it->uy = uy;
            }
            it->x += cnt;
            i += cnt;
        }
    } else {
        const int16_t *xy = m->xy + 2 * ((size_t)y * m->width + x0);
        const uint16_t *fr = m->frac + (size_t)y * m->width + x0;
        uint32_t i;
        (void)it;
        for (i = 0; i < n; ++i) {
            if (axc__node_invalid(xy + 2 * i)) {
                tx[i] = ty[i] = 0;
            } else {
                tx[i] = (uint32_t)((int32_t)xy[2 * i] * AXC__ONE +
                                   (int32_t)(fr[i] & AXC__FRAC_MASK) + (int32_t)AXC__TBIAS);
                ty[i] = (uint32_t)((int32_t)xy[2 * i + 1] * AXC__ONE +
                                   (int32_t)((fr[i] >> AXC_MAP_FRAC_BITS) & AXC__FRAC_MASK) +
                                   (int32_t)AXC__TBIAS);
            }
        }
    }
}

void axc__sample_border(const axc__plane *pl, uint32_t tx, uint32_t ty, uint8_t *o,
                        int C, int P, int CS, int OCS)
{
    if (tx == 0) {
        axc__fill(o, pl->border, C, OCS);
    } else {
        uint32_t widx = (tx & AXC__FRAC_MASK) | (ty & AXC__FRAC_MASK) << AXC_MAP_FRAC_BITS;
        axc__sample_slow(pl, (int32_t)(tx >> AXC_MAP_FRAC_BITS) - AXC__TBIAS_PX,
                         (int32_t)(ty >> AXC_MAP_FRAC_BITS) - AXC__TBIAS_PX, widx, o,
                         C, P, CS, OCS);
    }
}

/* ---- GREY and RGB24 ----------------------------------------------------- */

/* Map-form slow path: border, or invalid entry. Out of line: rare. */
static AXC__NOINLINE void full_slow(const axc__plane *pl, int32_t X, int32_t Y, uint32_t f,
                                    uint8_t *o, int C)
{
    if (X == AXC_MAP_INVALID || Y == AXC_MAP_INVALID) {
        axc__fill(o, pl->border, C, 1);
    } else if (C == 1) {
        axc__sample_slow(pl, X, Y, f & 1023u, o, 1, 1, 1, 1);
    } else {
        axc__sample_slow(pl, X, Y, f & 1023u, o, 3, 3, 1, 1);
    }
}

/* FULL map, one output row, entries read in place (indexed: one counter
   for the three arrays). */
AXC__KERNEL void full_row(const axc__plane *pl, const int16_t *restrict xy,
                          const uint16_t *restrict fr, uint8_t *restrict o,
                          uint32_t n, int C)
{
    const uint8_t *restrict s = pl->data;
    size_t st = pl->stride, i;
    uint32_t wl = (uint32_t)pl->width - 1u, hl = (uint32_t)pl->height - 1u;
    for (i = 0; i < n; ++i) {
        int32_t X = xy[2 * i], Y = xy[2 * i + 1];
        uint32_t f = fr[i];
        if ((uint32_t)X < wl && (uint32_t)Y < hl)
            axc__sample_fxy(s + (size_t)Y * st + (size_t)X * (size_t)C, st, f & AXC__FRAC_MASK,
                            (f >> AXC_MAP_FRAC_BITS) & AXC__FRAC_MASK, o + i * (size_t)C, C, C,
                            1, 1);
        else
            full_slow(pl, X, Y, f & 1023u, o + i * (size_t)C, C);
    }
}

static AXC__NOINLINE void full_row_grey(const axc__plane *pl, const int16_t *xy,
                                        const uint16_t *fr, uint8_t *o, uint32_t n)
{
    full_row(pl, xy, fr, o, n, 1);
}

static AXC__NOINLINE void full_row_rgb(const axc__plane *pl, const int16_t *xy,
                                       const uint16_t *fr, uint8_t *o, uint32_t n)
{
    full_row(pl, xy, fr, o, n, 3);
}

/* Mesh-form slow path (border), out of line: rare. xs, ys: the accumulator
   high words, s modulo 2^32. */
static AXC__NOINLINE void mesh_slow(const axc__plane *pl, uint32_t xs, uint32_t ys,
                                    uint8_t *o, int C)
{
    axc__sample_border(pl, xs + AXC__TBIAS, ys + AXC__TBIAS, o, C, C, 1, 1);
}

/* One valid mesh segment of n pixels: the coordinate is the high word of
   the accumulators, one add per axis and pixel. */
AXC__KERNEL void mesh_span(const axc__plane *pl, uint64_t ux, uint64_t uy, uint64_t sx,
                           uint64_t sy, uint8_t *restrict o, uint32_t n, int C)
{
    const uint8_t *restrict s = pl->data;
    size_t st = pl->stride, i;
    uint32_t wl = ((uint32_t)pl->width - 1u) * AXC__ONE, hl = ((uint32_t)pl->height - 1u) * AXC__ONE;
    for (i = 0; i < n; ++i) {
        uint32_t xs = (uint32_t)(ux >> 32), ys = (uint32_t)(uy >> 32);
        if (xs < wl && ys < hl)
            axc__sample_fxy(s + (size_t)(ys >> AXC_MAP_FRAC_BITS) * st +
                                (size_t)(xs >> AXC_MAP_FRAC_BITS) * (size_t)C,
                            st, xs & AXC__FRAC_MASK, ys & AXC__FRAC_MASK, o + i * (size_t)C, C,
                            C, 1, 1);
        else
            mesh_slow(pl, xs, ys, o + i * (size_t)C, C);
        ux += sx;
        uy += sy;
    }
}

AXC__KERNEL void mesh_row(const axc_map *m, uint32_t y, const axc__plane *pl, uint8_t *o,
                          int C)
{
    axc__mesh_row it;
    axc__mesh_row_init(&it, m, y, 0);
    for (;;) {
        uint32_t n = it.end - it.x;
        uint8_t *q = o + (size_t)it.x * (size_t)C;
        if (it.valid) {
            mesh_span(pl, it.ux, it.uy, it.sx, it.sy, q, n, C);
        } else {
            uint32_t i;
            for (i = 0; i < n; ++i) axc__fill(q + (size_t)i * (size_t)C, pl->border, C, 1);
        }
        if (it.end >= it.width) break;
        axc__mesh_row_next(&it);
    }
}

static AXC__NOINLINE void mesh_row_grey(const axc_map *m, uint32_t y,
                                        const axc__plane *pl, uint8_t *o)
{
    mesh_row(m, y, pl, o, 1);
}

static AXC__NOINLINE void mesh_row_rgb(const axc_map *m, uint32_t y,
                                       const axc__plane *pl, uint8_t *o)
{
    mesh_row(m, y, pl, o, 3);
}

static void remap_packed(const axc_map *m, const axc_image *src, axc_image *dst,
                         const axc__plane *pl, uint32_t y0, uint32_t y1)
{
    int C = src->format == AXC_PIXEL_RGB24 ? 3 : 1;
    uint32_t y;
    for (y = y0; y < y1; ++y) {
        uint8_t *o = dst->data + (size_t)y * dst->stride;
        if (m->kind == AXC_MAP_FULL) {
            const int16_t *xy = m->xy + 2 * (size_t)y * m->width;
            const uint16_t *fr = m->frac + (size_t)y * m->width;
            if (C == 1) full_row_grey(pl, xy, fr, o, m->width);
            else full_row_rgb(pl, xy, fr, o, m->width);
        } else if (C == 1) {
            mesh_row_grey(m, y, pl, o);
        } else {
            mesh_row_rgb(m, y, pl, o);
        }
    }
}

int axc_remap(const axc_map *map, const axc_image *src, axc_image *dst,
              int32_t border_mode, const uint8_t border_value[3],
              uint32_t row_begin, uint32_t row_end)
{
    axc__plane pl;
    int rc;
    if (!map || !src || !dst || !border_value) return AXC_E_ARGUMENT;
    rc = axc__map_check(map);
    if (rc != AXC_OK) return rc;
    if (border_mode != AXC_BORDER_CONSTANT && border_mode != AXC_BORDER_REPLICATE)
        return AXC_E_ARGUMENT;
    rc = image_check(src, map->source_width, map->source_height);
    if (rc != AXC_OK) return rc;
    rc = image_check(dst, map->width, map->height);
    if (rc != AXC_OK) return rc;
    if (src->format != dst->format) return AXC_E_BAD_IMAGE;
    if (row_begin > row_end || row_end > map->height) return AXC_E_ARGUMENT;
    if ((src->format == AXC_PIXEL_YUYV || src->format == AXC_PIXEL_NV12) &&
        ((row_begin | row_end) & 1u))
        return AXC_E_ARGUMENT;
    if (row_begin == row_end) return AXC_OK;

    if (src->format == AXC_PIXEL_YUYV) {
        axc__remap_yuyv(map, src, dst, border_mode == AXC_BORDER_REPLICATE, border_value,
                        row_begin, row_end);
    } else if (src->format == AXC_PIXEL_NV12) {
        axc__remap_nv12(map, src, dst, border_mode == AXC_BORDER_REPLICATE, border_value,
                        row_begin, row_end);
    } else {
        pl.data = src->data;
        pl.stride = src->stride;
        pl.width = (int32_t)src->width;
        pl.height = (int32_t)src->height;
        pl.replicate = border_mode == AXC_BORDER_REPLICATE;
        pl.border[0] = border_value[0];
        pl.border[1] = src->format == AXC_PIXEL_RGB24 ? border_value[1] : 0;
        pl.border[2] = src->format == AXC_PIXEL_RGB24 ? border_value[2] : 0;
        remap_packed(map, src, dst, &pl, row_begin, row_end);
    }
    return AXC_OK;
}
