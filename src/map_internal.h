/* Map decoding shared by axc_map_source_pixel, the remap kernels and the
 * tests: the source coordinate of a view pixel in 1/32 px (AXC_MAP_FRAC_BITS
 * fractional bits), bit for bit what the remap samples. Not installed. */
#ifndef AXC_MAP_INTERNAL_H
#define AXC_MAP_INTERNAL_H

#include "axcam_map.h"

#define AXC__ONE (1 << AXC_MAP_FRAC_BITS) /* 1 px in fixed point */
#define AXC__FRAC_MASK (AXC__ONE - 1)

/* round(o / 2^s), halves rounded up (towards +infinity), for s >= 1 and
   |o| <= 2^31 - 2^16 (every mesh offset, see axc__mesh_offset). Right shifts
   of negative ints are implementation-defined in C99, so o is moved to the
   unsigned range first: o + 2^31 (modulo 2^32, exact), then
   floor((floor(u / 2^(s-1)) + 1) / 2) = floor(u / 2^s + 1/2), and the bias
   2^(31-s) is taken off again. */
static inline int32_t axc__round_shift(int32_t o, int s)
{
    uint32_t u = (uint32_t)o ^ 0x80000000u;
    uint32_t r = ((u >> (s - 1)) + 1u) >> 1;
    return (int32_t)r - (int32_t)(1u << (31 - s));
}

/* Mesh rounding: source offset (in 2^-(q + 2g) px) -> 1/32 px. */
static inline int32_t axc__mesh_round(int32_t o, int32_t frac_bits, uint32_t g)
{
    int s = (int)frac_bits + 2 * (int)g - AXC_MAP_FRAC_BITS;
    if (s >= 1) return axc__round_shift(o, s);
    return o * (int32_t)(1 << -s); /* exact: |o| < 2^21 here */
}

static inline int axc__node_invalid(const int16_t *n)
{
    return n[0] == AXC_MAP_INVALID || n[1] == AXC_MAP_INVALID;
}

/* FULL map: source coordinate of view pixel (x, y) in 1/32 px; 0 for an
   invalid entry. x < width, y < height (not checked). */
static inline int axc__map_full_source(const axc_map *m, uint32_t x, uint32_t y,
                                       int32_t *sx, int32_t *sy)
{
    size_t k = (size_t)y * m->width + x;
    const int16_t *p = m->xy + 2 * k;
    uint32_t f = m->frac[k];
    if (axc__node_invalid(p)) return 0;
    *sx = (int32_t)p[0] * AXC__ONE + (int32_t)(f & AXC__FRAC_MASK);
    *sy = (int32_t)p[1] * AXC__ONE + (int32_t)((f >> AXC_MAP_FRAC_BITS) & AXC__FRAC_MASK);
    return 1;
}

/* Cell of a view coordinate along one axis: index of its first node and the
   position in the cell, 0..2^g (2^g only on the last node of the axis). */
static inline void axc__mesh_cell(uint32_t v, uint32_t g, uint32_t count,
                                  uint32_t *k, int32_t *a)
{
    uint32_t c = v >> g;
    if (count < 2) c = 0;
    else if (c > count - 2) c = count - 2;
    *k = c;
    *a = (int32_t)(v - (c << g));
}

/* MESH map: source coordinate of view pixel (x, y) in 1/32 px; 0 when a node
   of its cell is invalid. x < width, y < height (not checked).
   o = (S-ax)(S-ay) n00 + ax(S-ay) n10 + (S-ax) ay n01 + ax ay n11 is exact in
   int32: the four weights are >= 0 and sum to S^2 <= 2^16, and a valid node
   has |n| <= 32767, so |o| <= 2^16 * 32767 < 2^31. */
static inline int axc__map_mesh_source(const axc_map *m, uint32_t x, uint32_t y,
                                       int32_t *sx, int32_t *sy)
{
    uint32_t g = m->grid_log2, kx, ky;
    int32_t S = (int32_t)1 << g, ax, ay;
    axc__mesh_cell(x, g, m->cols, &kx, &ax);
    axc__mesh_cell(y, g, m->rows, &ky, &ay);
    {
        size_t dx = m->cols > 1 ? 2u : 0u;
        size_t dy = m->rows > 1 ? 2u * m->cols : 0u;
        const int16_t *n00 = m->xy + 2 * ((size_t)ky * m->cols + kx);
        const int16_t *n10 = n00 + dx, *n01 = n00 + dy, *n11 = n00 + dx + dy;
        int32_t w00 = (S - ax) * (S - ay), w10 = ax * (S - ay);
        int32_t w01 = (S - ax) * ay, w11 = ax * ay;
        int c;
        if (axc__node_invalid(n00) || axc__node_invalid(n10) ||
            axc__node_invalid(n01) || axc__node_invalid(n11))
            return 0;
        for (c = 0; c < 2; ++c) {
            int32_t o = w00 * n00[c] + w10 * n10[c] + w01 * n01[c] + w11 * n11[c];
            int32_t base = (int32_t)(c ? y : x) * AXC__ONE;
            int32_t v = base + axc__mesh_round(o, m->frac_bits, g);
            if (c) *sy = v;
            else *sx = v;
        }
    }
    return 1;
}

/* Checks the map header against its kind (AXC_E_BAD_MAP): sizes, grid, node
   counts, frac_bits, pointers. */
static inline int axc__map_check(const axc_map *m)
{
    if (!m->xy) return AXC_E_BAD_MAP;
    if (m->width == 0 || m->height == 0 || m->width > AXC_MAX_IMAGE_SIZE ||
        m->height > AXC_MAX_IMAGE_SIZE || m->source_width == 0 ||
        m->source_height == 0 || m->source_width > 32767 || m->source_height > 32767)
        return AXC_E_BAD_MAP;
    if (m->kind == AXC_MAP_FULL) {
        if (!m->frac || m->grid_log2 != 0 || m->cols != m->width ||
            m->rows != m->height || m->frac_bits != AXC_MAP_FRAC_BITS)
            return AXC_E_BAD_MAP;
        return AXC_OK;
    }
    if (m->kind == AXC_MAP_MESH) {
        uint32_t g = m->grid_log2;
        if (g < 1 || g > AXC_MAX_GRID_LOG2 || m->frac_bits < 0 || m->frac_bits > 8)
            return AXC_E_BAD_MAP;
        if (m->cols != AXC_GRID_NODES(m->width, g) || m->rows != AXC_GRID_NODES(m->height, g))
            return AXC_E_BAD_MAP;
        return AXC_OK;
    }
    return AXC_E_BAD_MAP;
}

#endif
