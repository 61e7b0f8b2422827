/* Remap kernels shared by remap.c (GREY, RGB24, the API) and remap_yuv.c
 * (YUYV, NV12). Not installed.
 *
 * Coordinates reach the kernels in one of two forms:
 * - map form: the FULL map's own int16 (x, y) + uint16 fraction, read in
 *   place (the fast GREY/RGB24 path, no decoding pass);
 * - t form: uint32 t = s + AXC__TBIAS, s the source coordinate in 1/32 px,
 *   so every shift and mask is on a non-negative value (right shifts of
 *   negative ints are implementation-defined in C99). |s| < 2^22 for every
 *   map, so t > 0; t = 0 marks an invalid entry. YUYV and NV12 decode rows
 *   into this form, in chunks of AXC__CHUNK pixels on the stack;
 * - mesh form (GREY, RGB24): a 64-bit accumulator per axis whose high word
 *   is s modulo 2^32 (no bias: the unsigned compare against the source size
 *   rejects negative s too), stepped by one add per pixel along a mesh
 *   cell (axc__mesh_row). */
#ifndef AXC_REMAP_INTERNAL_H
#define AXC_REMAP_INTERNAL_H

#include "map_internal.h"

#if defined(__GNUC__)
#define AXC__KERNEL static inline __attribute__((always_inline))
#define AXC__NOINLINE __attribute__((noinline))
#else
#define AXC__KERNEL static inline
#define AXC__NOINLINE
#endif

#define AXC__TBIAS (1u << 23)
#define AXC__TBIAS_PX (1 << 18) /* AXC__TBIAS in whole pixels */
#define AXC__CHUNK 128          /* pixels per decoded chunk: 1 KB of t per row */

/* One plane of a source image: pixels of `step` bytes, channels `cstep`
   bytes apart inside a pixel. */
typedef struct axc__plane {
    const uint8_t *data;
    size_t stride;
    int32_t width, height;
    int replicate;          /* AXC_BORDER_REPLICATE */
    uint8_t border[3];      /* constant value per channel */
} axc__plane;

/* Slow path: any neighbourhood touching or crossing the border. */
AXC__KERNEL void axc__sample_slow(const axc__plane *pl, int32_t xi, int32_t yi,
                                  uint32_t widx, uint8_t *o, int C, int P, int CS,
                                  int OCS)
{
    /* weights in 1/1024 of fraction index fx | fy << 5 */
    int32_t fx = (int32_t)(widx & AXC__FRAC_MASK), fy = (int32_t)((widx >> AXC_MAP_FRAC_BITS) & AXC__FRAC_MASK);
    int32_t w[4];
    int32_t acc[3];
    int i, j, c;
    w[0] = (AXC__ONE - fx) * (AXC__ONE - fy);
    w[1] = fx * (AXC__ONE - fy);
    w[2] = (AXC__ONE - fx) * fy;
    w[3] = fx * fy;
    acc[0] = acc[1] = acc[2] = 512;
    for (j = 0; j < 2; ++j) {
        for (i = 0; i < 2; ++i) {
            int32_t X = xi + i, Y = yi + j, wt = w[j * 2 + i];
            const uint8_t *p;
            if (wt == 0) continue;
            if (pl->replicate) {
                X = X < 0 ? 0 : (X >= pl->width ? pl->width - 1 : X);
                Y = Y < 0 ? 0 : (Y >= pl->height ? pl->height - 1 : Y);
            } else if (X < 0 || Y < 0 || X >= pl->width || Y >= pl->height) {
                for (c = 0; c < C; ++c) acc[c] += wt * pl->border[c];
                continue;
            }
            p = pl->data + (size_t)Y * pl->stride + (size_t)X * (size_t)P;
            for (c = 0; c < C; ++c) acc[c] += wt * p[c * CS];
        }
    }
    for (c = 0; c < C; ++c) o[c * OCS] = (uint8_t)(acc[c] >> 10);
}

/* Fast path: the 2x2 neighbourhood at p is inside the plane. The channel
   loops are written out: compilers do not unroll them at -O2.
   One channel: both columns in one 64-bit word, 20 bits apart (V = vl +
   vr 2^20), so the vertical pass is one multiply, V = 32 T + (B - T) fy,
   and the horizontal one another, V (fx + (32 - fx) 2^20), whose middle
   coefficient vl (32 - fx) + vr fx < 2^18 is the sum (every step is exact
   modulo 2^64 and the true values are non-negative and far below it).
   Three channels: one word per pixel, channels 21 bits apart; vertical then
   horizontal, three multiplies for all channels instead of twelve. Both
   give exactly the four-weight sum (weights (32-fx)(32-fy), ... in 1/1024)
   rounded as (sum + 512) >> 10. */
#define AXC__LANES3(p) ((uint64_t)(p)[0] | (uint64_t)(p)[1] << 21 | (uint64_t)(p)[2] << 42)
#define AXC__ROUND3 ((uint64_t)512 | (uint64_t)512 << 21 | (uint64_t)512 << 42)

/* Horizontal weights of the one-channel kernel: fx | (32 - fx) << 20. */
extern const uint64_t axc__hweight[AXC__ONE];

AXC__KERNEL uint8_t axc__bilinear1w(const uint8_t *p, size_t st, size_t P, uint64_t wx,
                                    uint32_t fy)
{
    uint64_t t = (uint64_t)p[0] | (uint64_t)p[P] << 20;
    uint64_t b = (uint64_t)p[st] | (uint64_t)p[st + P] << 20;
    uint64_t v = (t << 5) + (b - t) * fy;
    return (uint8_t)((v * wx + ((uint64_t)512 << 20)) >> 30);
}

/* The fast path with fx, fy apart (fx, fy < 32). */
AXC__KERNEL void axc__sample_fxy(const uint8_t *p, size_t st, uint32_t fx, uint32_t fy,
                                 uint8_t *o, int C, int P, int CS, int OCS)
{
    if (C == 3 && P == 3 && CS == 1) {
        uint64_t t0 = AXC__LANES3(p), t1 = AXC__LANES3(p + 3);
        uint64_t b0 = AXC__LANES3(p + st), b1 = AXC__LANES3(p + st + 3);
        uint64_t vl = (t0 << 5) + (b0 - t0) * fy, vr = (t1 << 5) + (b1 - t1) * fy;
        uint64_t h = (vl << 5) + (vr - vl) * fx + AXC__ROUND3;
        o[0] = (uint8_t)(h >> 10);
        o[OCS] = (uint8_t)(h >> 31);
        o[2 * OCS] = (uint8_t)(h >> 52);
    } else {
        uint64_t wx = axc__hweight[fx];
        o[0] = axc__bilinear1w(p, st, (size_t)P, wx, fy);
        if (C >= 2) o[OCS] = axc__bilinear1w(p + CS, st, (size_t)P, wx, fy);
        if (C >= 3) o[2 * OCS] = axc__bilinear1w(p + 2 * CS, st, (size_t)P, wx, fy);
    }
}

AXC__KERNEL void axc__sample_fast(const uint8_t *p, size_t st, uint32_t widx,
                                  uint8_t *o, int C, int P, int CS, int OCS)
{
    axc__sample_fxy(p, st, widx & AXC__FRAC_MASK, widx >> AXC_MAP_FRAC_BITS, o, C, P, CS, OCS);
}

AXC__KERNEL void axc__fill(uint8_t *o, const uint8_t *v, int C, int OCS)
{
    int c;
    for (c = 0; c < C; ++c) o[c * OCS] = v[c];
}

/* The t-form slow path (border or invalid), out of line: rare. */
void axc__sample_border(const axc__plane *pl, uint32_t tx, uint32_t ty, uint8_t *o,
                        int C, int P, int CS, int OCS);

/* Samples one pixel at t-form coordinate (tx, ty); invalid (tx == 0) gives
   the constant border. */
AXC__KERNEL void axc__sample_t(const axc__plane *pl, uint32_t tx, uint32_t ty,
                               uint8_t *o, int C, int P, int CS, int OCS)
{
    uint32_t xs = tx - AXC__TBIAS, ys = ty - AXC__TBIAS;
    uint32_t widx = (xs & AXC__FRAC_MASK) | (ys & AXC__FRAC_MASK) << AXC_MAP_FRAC_BITS;
    if (xs < (uint32_t)(pl->width - 1) * AXC__ONE && ys < (uint32_t)(pl->height - 1) * AXC__ONE) {
        const uint8_t *p = pl->data + (size_t)(ys >> AXC_MAP_FRAC_BITS) * pl->stride +
                           (size_t)(xs >> AXC_MAP_FRAC_BITS) * (size_t)P;
        axc__sample_fast(p, pl->stride, widx, o, C, P, CS, OCS);
    } else {
        axc__sample_border(pl, tx, ty, o, C, P, CS, OCS);
    }
}

/* ---- mesh rows ---------------------------------------------------------

   Along a view row the mesh offset is linear in x inside each cell:
   o(ax) = S cl + ax (cr - cl), cl and cr the node columns interpolated
   along y (exact int32). The source coordinate is x * 32 + round(o / 2^s),
   s = q + 2g - 5 (halves up; o * 2^-s exact when s <= 0), and
   round(o / 2^s) = floor((o 2^(32-s) + 2^31) / 2^32) for every s <= 19: so
   each axis is a 64-bit accumulator u = o 2^(32-s) + 2^31 + ((x * 32 +
   bias) << 32), stepped by a constant add per pixel inside a segment (the
   pixels of one cell in the row), and the coordinate is its high word: no
   variable shift per pixel, and on a 32-bit core the add is an adds/adc
   pair and the shift is free. |o 2^(32-s)| < 2^52 and x * 32 + bias <
   2^24, so every value is exact modulo 2^64 and the high word is exact
   modulo 2^32. A segment is recomputed from its nodes at its start (no
   drift), so its cost is spread over 2^g pixels. */
typedef struct axc__mesh_row {
    const int16_t *r0, *r1;  /* node rows above and below view row y */
    uint32_t g, cols, width;
    int32_t wa, wb;          /* vertical weights S - ay, ay */
    int sh;                  /* 32 - s, 13..35 */
    uint64_t ybase;          /* (y * 32 + bias) << 32 + 2^31 */
    uint32_t bias;
    uint32_t x, end, kx;     /* current position, end of its segment, cell */
    int valid;               /* segment valid (all four nodes) */
    uint64_t ux, uy, sx, sy; /* accumulators at x, steps */
} axc__mesh_row;

/* Starts view row y at x = 0. bias: added to the coordinate (AXC__TBIAS for
   t form, 0 for mesh form). */
void axc__mesh_row_init(axc__mesh_row *it, const axc_map *m, uint32_t y, uint32_t bias);
/* Moves to the next segment (it->end < it->width). */
void axc__mesh_row_next(axc__mesh_row *it);

/* View row y, pixels [x0, x0 + n), n <= AXC__CHUNK, in t form. FULL maps:
   it is unused (NULL). MESH maps: it was started on row y with bias
   AXC__TBIAS and is at x0 (chunks are consecutive). */
void axc__map_row_t(const axc_map *m, axc__mesh_row *it, uint32_t y, uint32_t x0,
                    uint32_t n, uint32_t *tx, uint32_t *ty);

/* The YUYV and NV12 remaps of rows [y0, y1) (checked, even bounds). */
void axc__remap_yuyv(const axc_map *m, const axc_image *src, axc_image *dst,
                     int replicate, const uint8_t border[3], uint32_t y0, uint32_t y1);
void axc__remap_nv12(const axc_map *m, const axc_image *src, axc_image *dst,
                     int replicate, const uint8_t border[3], uint32_t y0, uint32_t y1);

#endif
