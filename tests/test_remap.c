/* Remap: every pixel format against a double-precision bilinear reference
 * at the decoded source coordinate, the mesh decoder against the exact warp
 * and an independent integer decoder, borders, invalid entries, row bands,
 * and every error code. Maps are built by hand from an analytic warp. */
#include <math.h>
#include <string.h>
#include "support/test_util.h"
#include "support/fixtures.h"
#include "axcam_map.h"

#ifdef AXC_TEST_COARSE
#define SW 40
#define SH 30
#define VW 36
#define VH 26
#else
#define SW 96
#define SH 72
#define VW 88
#define VH 64
#endif
#define MAX_NODES ((VW / 2 + 2) * (VH / 2 + 2))

static uint8_t src_buf[SW * SH * 3], dst_buf[VW * VH * 3], dst2_buf[VW * VH * 3];
static uint8_t built_dst[64 * 48]; /* the 64x48 view of the built-map test */
static int16_t full_xy[2 * VW * VH], mesh_xy[2 * MAX_NODES];
static uint16_t full_frac[VW * VH];
static axc_map full_map, mesh_map;

/* View pixel -> source pixel: rotation, scale and a radial term, centred so
   that the corners fall off the source (borders) and a disc beyond radius
   invalid_r is invalid (as outside a fisheye's image circle). */
static const double invalid_r = 0.55 * VW;
static int warp(double x, double y, double *u, double *v)
{
    double a = x - 0.5 * (VW - 1), b = y - 0.5 * (VH - 1);
    double c = cos(0.3), s = sin(0.3), k = 1.12;
    double r2 = (a * a + b * b) / (VW * VW);
    double f = k * (1.0 + 0.25 * r2);
    if (sqrt(a * a + b * b) > invalid_r) return 0;
    *u = 0.5 * (SW - 1) + 1.7 + f * (c * a - s * b);
    *v = 0.5 * (SH - 1) - 0.9 + f * (s * a + c * b);
    return 1;
}

static void build_full(void)
{
    for (int y = 0; y < VH; ++y)
        for (int x = 0; x < VW; ++x) {
            double u, v;
            int k = y * VW + x;
            if (!warp(x, y, &u, &v)) {
                full_xy[2 * k] = full_xy[2 * k + 1] = AXC_MAP_INVALID;
                full_frac[k] = 0;
                continue;
            }
            long iu = lround(floor(u * 32 + 0.5)), iv = lround(floor(v * 32 + 0.5));
            full_xy[2 * k] = (int16_t)floor(iu / 32.0);
            full_xy[2 * k + 1] = (int16_t)floor(iv / 32.0);
            full_frac[k] = (uint16_t)((iu - 32 * full_xy[2 * k]) | (iv - 32 * full_xy[2 * k + 1]) << 5);
        }
    full_map = (axc_map){AXC_MAP_FULL, VW, VH, SW, SH, 0, VW, VH, AXC_MAP_FRAC_BITS,
                         full_xy, full_frac};
}

/* Mesh of the warp: nodes beyond invalid_r are invalid; with_invalid = 0
   evaluates every node (the formula extends past the disc). */
static void build_mesh(uint32_t g, int with_invalid)
{
    uint32_t S = 1u << g, cols = (VW - 1 + S - 1) / S + 1, rows = (VH - 1 + S - 1) / S + 1;
    double off[2 * MAX_NODES], m = 0;
    int valid[MAX_NODES];
    assert_true(cols * rows <= MAX_NODES);
    for (uint32_t j = 0; j < rows; ++j)
        for (uint32_t i = 0; i < cols; ++i) {
            double u, v, x = i * S, y = j * S;
            int k = j * cols + i;
            valid[k] = warp(x, y, &u, &v);
            if (!valid[k]) {
                double a = x - 0.5 * (VW - 1), b = y - 0.5 * (VH - 1), f = 1.12 * (1.0 + 0.25 * (a * a + b * b) / (VW * VW));
                u = 0.5 * (SW - 1) + 1.7 + f * (cos(0.3) * a - sin(0.3) * b);
                v = 0.5 * (SH - 1) - 0.9 + f * (sin(0.3) * a + cos(0.3) * b);
                if (with_invalid) valid[k] = 0; else valid[k] = 1;
            }
            off[2 * k] = u - x;
            off[2 * k + 1] = v - y;
            if (valid[k]) m = fmax(m, fmax(fabs(u - x), fabs(v - y)));
        }
    int q = 8;
    while (q > 0 && lround(m * (1 << q)) > 32767) --q;
    for (uint32_t k = 0; k < cols * rows; ++k) {
        mesh_xy[2 * k] = valid[k] ? (int16_t)lround(off[2 * k] * (1 << q)) : AXC_MAP_INVALID;
        mesh_xy[2 * k + 1] = valid[k] ? (int16_t)lround(off[2 * k + 1] * (1 << q)) : AXC_MAP_INVALID;
    }
    mesh_map = (axc_map){AXC_MAP_MESH, VW, VH, SW, SH, g, cols, rows, q, mesh_xy, NULL};
}

/* Smooth test pattern (under 16 levels per pixel, so a 1/64 px coordinate
   rounding moves a sample by less than 0.25 level), distinct per channel. */
static void fill_source(int32_t format, axc_image *im)
{
    assert_ok(axc_image_init(im, format, SW, SH, src_buf));
    size_t n = axc_image_size(format, SW, SH);
    for (size_t i = 0; i < n; ++i) {
        double t = (double)i;
        src_buf[i] = (uint8_t)lround(127.5 + 100.0 * sin(0.137 * fmod(t, 97.0) + 0.05 * t / 97.0) *
                                                 cos(0.003 * t));
    }
    /* row-structured for the planar parts: recompute per pixel */
    for (int y = 0; y < SH; ++y)
        for (int x = 0; x < SW; ++x) {
            double val = 127.5 + 90.0 * sin(0.21 * x + 0.1 * y) * cos(0.17 * y - 0.05 * x);
            double val2 = 127.5 + 80.0 * cos(0.13 * x - 0.19 * y + 1.0);
            double val3 = 127.5 + 70.0 * sin(0.09 * x * 1.3 + 0.23 * y + 2.0);
            switch (format) {
            case AXC_PIXEL_GREY: im->data[y * im->stride + x] = (uint8_t)lround(val); break;
            case AXC_PIXEL_RGB24:
                im->data[y * im->stride + 3 * x] = (uint8_t)lround(val);
                im->data[y * im->stride + 3 * x + 1] = (uint8_t)lround(val2);
                im->data[y * im->stride + 3 * x + 2] = (uint8_t)lround(val3);
                break;
            case AXC_PIXEL_YUYV:
                im->data[y * im->stride + 2 * x] = (uint8_t)lround(val);
                /* chroma: smooth in chroma-plane coordinates */
                im->data[y * im->stride + 2 * x + 1] =
                    (uint8_t)lround((x & 1) ? 127.5 + 80.0 * cos(0.26 * (x / 2) - 0.19 * y + 1.0)
                                            : 127.5 + 70.0 * sin(0.24 * (x / 2) + 0.23 * y + 2.0));
                break;
            case AXC_PIXEL_NV12:
                im->data[y * im->stride + x] = (uint8_t)lround(val);
                if (y < SH / 2 && x < SW)
                    im->data_uv[y * im->stride_uv + x] =
                        (uint8_t)lround((x & 1) ? 127.5 + 80.0 * cos(0.26 * (x / 2) - 0.38 * y + 1.0)
                                                : 127.5 + 70.0 * sin(0.24 * (x / 2) + 0.46 * y + 2.0));
                break;
            }
        }
}

/* One channel of a plane: base, pixel step, size. */
typedef struct { const uint8_t *base; size_t step, stride; int w, h; } ref_plane;

static double ref_fetch(const ref_plane *p, int x, int y, int replicate, double border)
{
    if (replicate) {
        x = x < 0 ? 0 : (x >= p->w ? p->w - 1 : x);
        y = y < 0 ? 0 : (y >= p->h ? p->h - 1 : y);
    } else if (x < 0 || y < 0 || x >= p->w || y >= p->h) {
        return border;
    }
    return p->base[(size_t)y * p->stride + (size_t)x * p->step];
}

static double ref_bilinear(const ref_plane *p, double u, double v, int replicate, double border)
{
    double fu = floor(u), fv = floor(v), a = u - fu, b = v - fv;
    int x = (int)fu, y = (int)fv;
    return (1 - a) * (1 - b) * ref_fetch(p, x, y, replicate, border) +
           a * (1 - b) * ref_fetch(p, x + 1, y, replicate, border) +
           (1 - a) * b * ref_fetch(p, x, y + 1, replicate, border) +
           a * b * ref_fetch(p, x + 1, y + 1, replicate, border);
}

static double max_err;
static void check_value(uint8_t got, double want, const char *what, int x, int y)
{
    double e = fabs(got - want);
    if (e > max_err) max_err = e;
    if (e > 1.0) fail_msg("%s at (%d, %d): got %u, reference %.3f", what, x, y, got, want);
}

static const uint8_t border[3] = {17, 200, 90};

/* Remaps with map m in format and mode, compares with the reference. */
static void check_format(const axc_map *m, int32_t format, int mode)
{
    axc_image src, dst;
    fill_source(format, &src);
    memset(dst_buf, 0xA5, sizeof dst_buf);
    assert_ok(axc_image_init(&dst, format, VW, VH, dst_buf));
    assert_ok(axc_remap(m, &src, &dst, mode, border, 0, VH));
    int rep = mode == AXC_BORDER_REPLICATE;
    int C = format == AXC_PIXEL_RGB24 ? 3 : 1;
    size_t lstep = format == AXC_PIXEL_RGB24 ? 3 : format == AXC_PIXEL_YUYV ? 2 : 1;
    for (int y = 0; y < VH; ++y)
        for (int x = 0; x < VW; ++x) {
            float sp[2];
            int rc = axc_map_source_pixel(m, (uint32_t)x, (uint32_t)y, sp);
            assert_true(rc == AXC_OK || rc == AXC_E_OUT_OF_FOV);
            for (int c = 0; c < C; ++c) {
                ref_plane p = {src.data + c, lstep, src.stride, SW, SH};
                double want = rc ? border[c] : ref_bilinear(&p, sp[0], sp[1], rep, border[c]);
                check_value(dst.data[(size_t)y * dst.stride + (size_t)x * lstep + c], want, "luma", x, y);
            }
        }
    if (format == AXC_PIXEL_YUYV) {
        for (int y = 0; y < VH; ++y)
            for (int j = 0; j < VW / 2; ++j) {
                float a[2], b[2];
                int ok = axc_map_source_pixel(m, 2 * j, y, a) == AXC_OK &&
                         axc_map_source_pixel(m, 2 * j + 1, y, b) == AXC_OK;
                /* ((x0 + x1) / 2 - 1/2) / 2 and (y0 + y1) / 2, rounded half up to
                   1/32 px as documented (exact integers in 1/32 px) */
                double cx = floor((32.0 * a[0] + 32.0 * b[0] - 30.0) / 4.0) / 32.0;
                double cy = floor((32.0 * a[1] + 32.0 * b[1] + 1.0) / 2.0) / 32.0;
                for (int c = 0; c < 2; ++c) {
                    ref_plane p = {src.data + 1 + 2 * c, 4, src.stride, SW / 2, SH};
                    double want = ok ? ref_bilinear(&p, cx, cy, rep, border[1 + c]) : border[1 + c];
                    check_value(dst.data[(size_t)y * dst.stride + 4 * j + 1 + 2 * c], want, "yuyv chroma", j, y);
                }
            }
    }
    if (format == AXC_PIXEL_NV12) {
        for (int i = 0; i < VH / 2; ++i)
            for (int j = 0; j < VW / 2; ++j) {
                double sx = 0, sy = 0;
                int ok = 1;
                for (int k = 0; k < 4; ++k) {
                    float s[2];
                    ok &= axc_map_source_pixel(m, 2 * j + (k & 1), 2 * i + (k >> 1), s) == AXC_OK;
                    sx += s[0];
                    sy += s[1];
                }
                /* (mean - 1/2) / 2 per axis, rounded half up to 1/32 px */
                double cx = floor((32.0 * sx - 60.0) / 8.0) / 32.0;
                double cy = floor((32.0 * sy - 60.0) / 8.0) / 32.0;
                for (int c = 0; c < 2; ++c) {
                    ref_plane p = {src.data_uv + c, 2, src.stride_uv, SW / 2, SH / 2};
                    double want = ok ? ref_bilinear(&p, cx, cy, rep, border[1 + c]) : border[1 + c];
                    check_value(dst.data_uv[(size_t)i * dst.stride_uv + 2 * j + c], want, "nv12 chroma", j, i);
                }
            }
    }
}

static void test_formats_against_reference(void **state)
{
    (void)state;
    static const int32_t formats[4] = {AXC_PIXEL_GREY, AXC_PIXEL_RGB24, AXC_PIXEL_YUYV, AXC_PIXEL_NV12};
    build_full();
    for (int mk = 0; mk < 3; ++mk) {
        const axc_map *m = &full_map;
        if (mk) {
            build_mesh(mk == 1 ? 2 : 3, 1);
            m = &mesh_map;
        }
        for (int f = 0; f < 4; ++f)
            for (int mode = 0; mode < 2; ++mode) {
                max_err = 0;
                check_format(m, formats[f], mode);
                print_message("%s g=%u format %d mode %d: max |remap - reference| = %.3f\n",
                              mk ? "MESH" : "FULL", (unsigned)m->grid_log2, (int)formats[f], (int)mode, max_err);
            }
    }
}

/* Independent mesh decoder: int64, floor by division of doubles. */
static void mesh_reference(const axc_map *m, uint32_t x, uint32_t y, long long out[2], int *valid)
{
    uint32_t g = m->grid_log2, S = 1u << g;
    uint32_t kx = m->cols < 2 ? 0 : (x >> g > m->cols - 2 ? m->cols - 2 : x >> g);
    uint32_t ky = m->rows < 2 ? 0 : (y >> g > m->rows - 2 ? m->rows - 2 : y >> g);
    uint32_t kx1 = m->cols < 2 ? kx : kx + 1, ky1 = m->rows < 2 ? ky : ky + 1;
    long long ax = x - kx * S, ay = y - ky * S;
    const int16_t *n[4] = {m->xy + 2 * (ky * m->cols + kx), m->xy + 2 * (ky * m->cols + kx1),
                           m->xy + 2 * (ky1 * m->cols + kx), m->xy + 2 * (ky1 * m->cols + kx1)};
    *valid = 1;
    for (int k = 0; k < 4; ++k)
        if (n[k][0] == AXC_MAP_INVALID || n[k][1] == AXC_MAP_INVALID) *valid = 0;
    for (int c = 0; c < 2; ++c) {
        long long o = (S - ax) * (S - ay) * n[0][c] + ax * (S - ay) * n[1][c] +
                      (S - ax) * ay * n[2][c] + ax * ay * n[3][c];
        int s = m->frac_bits + 2 * (int)g - 5;
        long long r = s > 0 ? (long long)floor(((double)o + ldexp(1.0, s - 1)) / ldexp(1.0, s))
                            : o * (1LL << -s);
        out[c] = (c ? y : x) * 32LL + r;
    }
}

static void test_mesh_decoder(void **state)
{
    (void)state;
    for (uint32_t g = 1; g <= 4; ++g) {
        build_mesh(g, 0);
        double maxe = 0;
        for (uint32_t y = 0; y < VH; ++y)
            for (uint32_t x = 0; x < VW; ++x) {
                float sp[2];
                long long r[2];
                int valid;
                double u, v, a = x - 0.5 * (VW - 1), b = y - 0.5 * (VH - 1);
                double f = 1.12 * (1.0 + 0.25 * (a * a + b * b) / (VW * VW));
                assert_ok(axc_map_source_pixel(&mesh_map, x, y, sp));
                mesh_reference(&mesh_map, x, y, r, &valid);
                assert_true(valid);
                assert_true(sp[0] * 32.0 == (double)r[0] && sp[1] * 32.0 == (double)r[1]);
                u = 0.5 * (SW - 1) + 1.7 + f * (cos(0.3) * a - sin(0.3) * b);
                v = 0.5 * (SH - 1) - 0.9 + f * (sin(0.3) * a + cos(0.3) * b);
                maxe = fmax(maxe, fmax(fabs(sp[0] - u), fabs(sp[1] - v)));
            }
        /* Bilinear interpolation error of the radial term: its second
           derivatives are below 1.12 * 0.25 * 6 |r| / VW^2 <= 1.7 / VW per px^2
           here, times S^2 / 8 per axis (two axes), plus node quantisation
           2^-(q+1) and the 1/64 px output rounding. */
        double S = (double)(1u << g);
        double bound = 2 * S * S / 8 * 1.7 / VW + ldexp(1.0, -(mesh_map.frac_bits + 1)) + 1.0 / 64;
        print_message("mesh g=%u q=%d: max |decoded - warp| = %.4f px (bound %.4f)\n", (unsigned)g,
                      (int)mesh_map.frac_bits, maxe, bound);
        assert_below(maxe, bound);
    }
    /* every frac_bits and grid, random nodes: bit-exact against the int64 decoder,
       including the extremes |n| = 32767 at grid 8 */
    static int16_t nodes[2 * 4 * 4];
    uint32_t seed = 1;
    for (uint32_t g = 1; g <= AXC_MAX_GRID_LOG2; ++g)
        for (int q = 0; q <= 8; ++q) {
            uint32_t S = 1u << g;
            axc_map m = {AXC_MAP_MESH, 2 * S + 1, S + 1, 32767, 32767, g, 3, 2, q, nodes, NULL};
            for (int k = 0; k < 2 * 3 * 2; ++k) {
                seed = seed * 1103515245u + 12345u;
                nodes[k] = (int16_t)((int)(seed >> 16) % 65535 - 32767);
                if (k < 2) nodes[k] = 32767;
                if (k == 2 || k == 3) nodes[k] = -32767;
            }
            for (uint32_t y = 0; y < m.height; y += (g > 4 ? 7 : 1))
                for (uint32_t x = 0; x < m.width; x += (g > 4 ? 5 : 1)) {
                    float sp[2];
                    long long r[2];
                    int valid;
                    assert_ok(axc_map_source_pixel(&m, x, y, sp));
                    mesh_reference(&m, x, y, r, &valid);
                    if (sp[0] * 32.0 != (double)r[0] || sp[1] * 32.0 != (double)r[1])
                        fail_msg("g=%u q=%d (%u,%u): %.5f %.5f vs %lld %lld", (unsigned)g, (int)q, (unsigned)x, (unsigned)y, sp[0],
                                 sp[1], r[0], r[1]);
                }
        }
}

/* A 1-pixel-wide and a 1-pixel-high view: single-column / single-row meshes. */
static void test_thin_meshes(void **state)
{
    (void)state;
    static int16_t nodes[2 * 8] = {64, 32, 96, 32, 128, 0, 160, -32, 0, 0, 0, 0, 0, 0, 0, 0};
    axc_map col = {AXC_MAP_MESH, 1, 5, SW, SH, 1, 1, 3, 5, nodes, NULL};
    axc_map row = {AXC_MAP_MESH, 7, 1, SW, SH, 1, 4, 1, 5, nodes, NULL};
    float sp[2];
    assert_ok(axc_map_source_pixel(&col, 0, 0, sp));
    assert_true(sp[0] == 2.0f && sp[1] == 1.0f);
    assert_ok(axc_map_source_pixel(&col, 0, 1, sp)); /* halfway between nodes 0 and 1 */
    assert_true(sp[0] == 2.5f && sp[1] == 2.0f);
    assert_ok(axc_map_source_pixel(&row, 6, 0, sp)); /* last node */
    assert_true(sp[0] == 11.0f && sp[1] == -1.0f);
    assert_ok(axc_map_source_pixel(&row, 5, 0, sp));
    assert_true(sp[0] == 5.0f + 4.5f && sp[1] == -0.5f);
    /* remap of both agrees with the reference */
    axc_image src, dst;
    fill_source(AXC_PIXEL_GREY, &src);
    for (int k = 0; k < 2; ++k) {
        const axc_map *m = k ? &row : &col;
        assert_ok(axc_image_init(&dst, AXC_PIXEL_GREY, m->width, m->height, dst_buf));
        assert_ok(axc_remap(m, &src, &dst, AXC_BORDER_CONSTANT, border, 0, m->height));
        for (uint32_t y = 0; y < m->height; ++y)
            for (uint32_t x = 0; x < m->width; ++x) {
                ref_plane p = {src.data, 1, src.stride, SW, SH};
                assert_ok(axc_map_source_pixel(m, x, y, sp));
                check_value(dst.data[y * dst.stride + x], ref_bilinear(&p, sp[0], sp[1], 0, border[0]),
                            "thin", (int)x, (int)y);
            }
    }
}

static void test_borders_and_invalid(void **state)
{
    (void)state;
    /* a 4x2 FULL map: off the top-left, off the bottom-right, half a pixel
       past the right edge, inside, and invalid entries */
    static int16_t xy[16] = {-5, -5, SW + 3, SH + 7, SW - 1, 3, 2, 2,
                             AXC_MAP_INVALID, AXC_MAP_INVALID, 0, AXC_MAP_INVALID, -1, 0, 0, -1};
    static uint16_t fr[8] = {0, 0, 16, 0, 0, 0, 16, 16 << 5};
    axc_map m = {AXC_MAP_FULL, 4, 2, SW, SH, 0, 4, 2, AXC_MAP_FRAC_BITS, xy, fr};
    axc_image src, dst;
    fill_source(AXC_PIXEL_GREY, &src);
    const uint8_t *s = src.data;
    assert_ok(axc_image_init(&dst, AXC_PIXEL_GREY, 4, 2, dst_buf));
    assert_ok(axc_remap(&m, &src, &dst, AXC_BORDER_CONSTANT, border, 0, 2));
    assert_int_equal(dst_buf[0], border[0]);
    assert_int_equal(dst_buf[1], border[0]);
    assert_int_equal(dst_buf[2], (s[3 * SW + SW - 1] + border[0] + 1) / 2);
    assert_int_equal(dst_buf[3], s[2 * SW + 2]);
    assert_int_equal(dst_buf[4], border[0]);
    assert_int_equal(dst_buf[5], border[0]);
    assert_int_equal(dst_buf[6], (s[0] + border[0] + 1) / 2);
    assert_int_equal(dst_buf[7], (s[0] + border[0] + 1) / 2);
    assert_ok(axc_remap(&m, &src, &dst, AXC_BORDER_REPLICATE, border, 0, 2));
    assert_int_equal(dst_buf[0], s[0]);
    assert_int_equal(dst_buf[1], s[(SH - 1) * SW + SW - 1]);
    assert_int_equal(dst_buf[2], s[3 * SW + SW - 1]);
    assert_int_equal(dst_buf[3], s[2 * SW + 2]);
    assert_int_equal(dst_buf[4], border[0]); /* invalid: constant even here */
    assert_int_equal(dst_buf[5], border[0]);
    assert_int_equal(dst_buf[6], s[0]);
    assert_int_equal(dst_buf[7], s[0]);
    /* invalid mesh cells: every pixel of the disc's outside gets the border */
    build_mesh(2, 1);
    fill_source(AXC_PIXEL_RGB24, &src);
    assert_ok(axc_image_init(&dst, AXC_PIXEL_RGB24, VW, VH, dst_buf));
    assert_ok(axc_remap(&mesh_map, &src, &dst, AXC_BORDER_REPLICATE, border, 0, VH));
    int invalid = 0;
    for (uint32_t y = 0; y < VH; ++y)
        for (uint32_t x = 0; x < VW; ++x) {
            float sp[2];
            if (axc_map_source_pixel(&mesh_map, x, y, sp) != AXC_E_OUT_OF_FOV) continue;
            ++invalid;
            assert_memory_equal(dst_buf + (y * VW + x) * 3, border, 3);
        }
    assert_true(invalid > 0);
}

static void test_row_bands(void **state)
{
    (void)state;
    static const int32_t formats[4] = {AXC_PIXEL_GREY, AXC_PIXEL_RGB24, AXC_PIXEL_YUYV, AXC_PIXEL_NV12};
    build_full();
    build_mesh(3, 1);
    for (int mk = 0; mk < 2; ++mk)
        for (int f = 0; f < 4; ++f) {
            const axc_map *m = mk ? &mesh_map : &full_map;
            axc_image src, a, b;
            fill_source(formats[f], &src);
            memset(dst_buf, 1, sizeof dst_buf);
            memset(dst2_buf, 2, sizeof dst2_buf);
            assert_ok(axc_image_init(&a, formats[f], VW, VH, dst_buf));
            assert_ok(axc_image_init(&b, formats[f], VW, VH, dst2_buf));
            assert_ok(axc_remap(m, &src, &a, AXC_BORDER_CONSTANT, border, 0, VH));
            assert_ok(axc_remap(m, &src, &b, AXC_BORDER_CONSTANT, border, 0, VH / 2 & ~1u));
            assert_ok(axc_remap(m, &src, &b, AXC_BORDER_CONSTANT, border, VH / 2 & ~1u, VH));
            assert_memory_equal(dst_buf, dst2_buf, axc_image_size(formats[f], VW, VH));
            /* an empty band writes nothing */
            memset(dst2_buf, 3, sizeof dst2_buf);
            assert_ok(axc_remap(m, &src, &b, AXC_BORDER_CONSTANT, border, 4, 4));
            assert_int_equal(dst2_buf[0], 3);
            /* a band writes only its rows */
            assert_ok(axc_remap(m, &src, &b, AXC_BORDER_CONSTANT, border, 2, 4));
            assert_int_equal(dst2_buf[0], 3);
            assert_memory_equal(dst2_buf + 2 * b.stride, dst_buf + 2 * a.stride, 2 * b.stride);
            assert_int_equal(dst2_buf[4 * b.stride], 3);
        }
}

static void test_images(void **state)
{
    (void)state;
    axc_image im;
    assert_int_equal(axc_image_size(AXC_PIXEL_GREY, 5, 3), 15);
    assert_int_equal(axc_image_size(AXC_PIXEL_RGB24, 5, 3), 45);
    assert_int_equal(axc_image_size(AXC_PIXEL_YUYV, 6, 3), 36);
    assert_int_equal(axc_image_size(AXC_PIXEL_NV12, 6, 4), 36);
    assert_int_equal(axc_image_size(AXC_PIXEL_YUYV, 5, 3), 0);
    assert_int_equal(axc_image_size(AXC_PIXEL_NV12, 6, 3), 0);
    assert_int_equal(axc_image_size(99, 6, 4), 0);
    assert_int_equal(axc_image_size(AXC_PIXEL_GREY, 0, 4), 0);
    assert_int_equal(axc_image_size(AXC_PIXEL_GREY, 4, AXC_MAX_IMAGE_SIZE + 1), 0);
    assert_ok(axc_image_init(&im, AXC_PIXEL_NV12, 6, 4, dst_buf));
    assert_true(im.data == dst_buf && im.stride == 6 && im.data_uv == dst_buf + 24 && im.stride_uv == 6);
    assert_ok(axc_image_init(&im, AXC_PIXEL_YUYV, 6, 4, dst_buf));
    assert_int_equal(im.stride, 12);
    assert_err(axc_image_init(NULL, AXC_PIXEL_GREY, 6, 4, dst_buf), AXC_E_ARGUMENT);
    assert_err(axc_image_init(&im, AXC_PIXEL_GREY, 6, 4, NULL), AXC_E_ARGUMENT);
    assert_err(axc_image_init(&im, 0, 6, 4, dst_buf), AXC_E_BAD_IMAGE);
    assert_err(axc_image_init(&im, AXC_PIXEL_GREY, 0, 4, dst_buf), AXC_E_BAD_IMAGE_SIZE);
    assert_err(axc_image_init(&im, AXC_PIXEL_YUYV, 5, 4, dst_buf), AXC_E_BAD_IMAGE);
    assert_err(axc_image_init(&im, AXC_PIXEL_NV12, 6, 5, dst_buf), AXC_E_BAD_IMAGE);
}

static void test_errors(void **state)
{
    (void)state;
    axc_image src, dst, s2, d2;
    float sp[2];
    build_full();
    fill_source(AXC_PIXEL_GREY, &src);
    assert_ok(axc_image_init(&dst, AXC_PIXEL_GREY, VW, VH, dst_buf));
    const axc_map *m = &full_map;
    assert_err(axc_remap(NULL, &src, &dst, 0, border, 0, VH), AXC_E_ARGUMENT);
    assert_err(axc_remap(m, NULL, &dst, 0, border, 0, VH), AXC_E_ARGUMENT);
    assert_err(axc_remap(m, &src, NULL, 0, border, 0, VH), AXC_E_ARGUMENT);
    assert_err(axc_remap(m, &src, &dst, 0, NULL, 0, VH), AXC_E_ARGUMENT);
    assert_err(axc_remap(m, &src, &dst, 2, border, 0, VH), AXC_E_ARGUMENT);
    s2 = src; s2.data = NULL;
    assert_err(axc_remap(m, &s2, &dst, 0, border, 0, VH), AXC_E_ARGUMENT);
    /* rows */
    assert_err(axc_remap(m, &src, &dst, 0, border, 0, VH + 1), AXC_E_ARGUMENT);
    assert_err(axc_remap(m, &src, &dst, 0, border, 5, 4), AXC_E_ARGUMENT);
    assert_ok(axc_remap(m, &src, &dst, 0, border, 1, 3)); /* odd is fine for GREY */
    /* images */
    s2 = src; s2.format = 77;
    assert_err(axc_remap(m, &s2, &dst, 0, border, 0, VH), AXC_E_BAD_IMAGE);
    d2 = dst; d2.format = 0;
    assert_err(axc_remap(m, &src, &d2, 0, border, 0, VH), AXC_E_BAD_IMAGE);
    s2 = src; s2.stride = SW - 1;
    assert_err(axc_remap(m, &s2, &dst, 0, border, 0, VH), AXC_E_BAD_IMAGE);
    d2 = dst; d2.stride = VW - 1;
    assert_err(axc_remap(m, &src, &d2, 0, border, 0, VH), AXC_E_BAD_IMAGE);
    s2 = src; s2.width = SW - 2;
    assert_err(axc_remap(m, &s2, &dst, 0, border, 0, VH), AXC_E_BAD_IMAGE);
    d2 = dst; d2.height = VH - 2;
    assert_err(axc_remap(m, &src, &d2, 0, border, 0, VH), AXC_E_BAD_IMAGE);
    assert_ok(axc_image_init(&d2, AXC_PIXEL_RGB24, VW, VH, dst_buf));
    assert_err(axc_remap(m, &src, &d2, 0, border, 0, VH), AXC_E_BAD_IMAGE); /* formats differ */
    /* odd sizes and odd bands for YUYV / NV12 */
    fill_source(AXC_PIXEL_YUYV, &src);
    assert_ok(axc_image_init(&dst, AXC_PIXEL_YUYV, VW, VH, dst_buf));
    assert_err(axc_remap(m, &src, &dst, 0, border, 1, 4), AXC_E_ARGUMENT);
    assert_err(axc_remap(m, &src, &dst, 0, border, 2, 5), AXC_E_ARGUMENT);
    s2 = src; s2.width = SW - 1; /* odd; the map's would be wrong too, so change the map */
    {
        axc_map odd = full_map;
        odd.source_width = SW - 1;
        assert_err(axc_remap(&odd, &s2, &dst, 0, border, 0, VH), AXC_E_BAD_IMAGE);
    }
    fill_source(AXC_PIXEL_NV12, &src);
    assert_ok(axc_image_init(&dst, AXC_PIXEL_NV12, VW, VH, dst_buf));
    assert_err(axc_remap(m, &src, &dst, 0, border, 0, 3), AXC_E_ARGUMENT);
    {
        axc_map odd = full_map;
        s2 = src;
        s2.height = SH - 1;
        odd.source_height = SH - 1;
        assert_err(axc_remap(&odd, &s2, &dst, 0, border, 0, VH), AXC_E_BAD_IMAGE);
    }
    s2 = src; s2.stride_uv = SW - 2;
    assert_err(axc_remap(m, &s2, &dst, 0, border, 0, VH), AXC_E_BAD_IMAGE);
    s2 = src; s2.data_uv = NULL;
    assert_err(axc_remap(m, &s2, &dst, 0, border, 0, VH), AXC_E_ARGUMENT);
    /* maps */
    axc_map bad = full_map;
    bad.kind = 9;
    assert_err(axc_remap(&bad, &src, &dst, 0, border, 0, VH), AXC_E_BAD_MAP);
    assert_err(axc_map_source_pixel(&bad, 0, 0, sp), AXC_E_BAD_MAP);
    bad = full_map; bad.frac = NULL;
    assert_err(axc_remap(&bad, &src, &dst, 0, border, 0, VH), AXC_E_BAD_MAP);
    bad = full_map; bad.cols = VW + 1;
    assert_err(axc_remap(&bad, &src, &dst, 0, border, 0, VH), AXC_E_BAD_MAP);
    build_mesh(3, 1);
    bad = mesh_map; bad.grid_log2 = 0;
    assert_err(axc_remap(&bad, &src, &dst, 0, border, 0, VH), AXC_E_BAD_MAP);
    bad = mesh_map; bad.grid_log2 = AXC_MAX_GRID_LOG2 + 1;
    assert_err(axc_map_source_pixel(&bad, 0, 0, sp), AXC_E_BAD_MAP);
    bad = mesh_map; bad.rows = mesh_map.rows - 1;
    assert_err(axc_remap(&bad, &src, &dst, 0, border, 0, VH), AXC_E_BAD_MAP);
    bad = mesh_map; bad.frac_bits = 9;
    assert_err(axc_remap(&bad, &src, &dst, 0, border, 0, VH), AXC_E_BAD_MAP);
    bad = mesh_map; bad.xy = NULL;
    assert_err(axc_remap(&bad, &src, &dst, 0, border, 0, VH), AXC_E_BAD_MAP);
    /* axc_map_source_pixel */
    assert_err(axc_map_source_pixel(NULL, 0, 0, sp), AXC_E_ARGUMENT);
    assert_err(axc_map_source_pixel(&mesh_map, 0, 0, NULL), AXC_E_ARGUMENT);
    assert_err(axc_map_source_pixel(&mesh_map, VW, 0, sp), AXC_E_ARGUMENT);
    assert_err(axc_map_source_pixel(&full_map, 0, VH, sp), AXC_E_ARGUMENT);
    assert_err(axc_map_source_pixel(&full_map, 0, 0, sp), AXC_E_OUT_OF_FOV); /* a corner */
}

/* A map from the map builder: a perspective view through the OCamCalib
   fixture, remapped and compared with the reference. */
static uint8_t big_src[748 * 480];
static uint32_t built_buf[(6 * 64 * 48) / 4 + 64]; /* 4-byte aligned */

static void test_built_map(void **state)
{
    (void)state;
    axc_params p;
    axc_model model;
    axc_view view;
    axc_map m;
    axc_image src, dst;
    fixture_params(FIXTURE_OCAMCALIB, &p);
    assert_ok(axc_model_init(&model, &p));
    assert_ok(axc_view_init(&view, AXC_VIEW_PERSPECTIVE, 64, 48, 100.0f));
    for (int k = 0; k < 2; ++k) {
        int32_t kind = k ? AXC_MAP_MESH : AXC_MAP_FULL;
        uint32_t g = k ? 3 : 0;
        size_t need = axc_map_size(kind, 64, 48, g);
        assert_true(need > 0 && need <= sizeof built_buf);
        assert_ok(axc_map_build(&m, &model, &view, kind, g, built_buf, sizeof built_buf, 0, 48));
        assert_int_equal(m.source_width, 748);
        assert_ok(axc_image_init(&src, AXC_PIXEL_GREY, 748, 480, big_src));
        for (int y = 0; y < 480; ++y)
            for (int x = 0; x < 748; ++x)
                big_src[y * 748 + x] = (uint8_t)lround(127.5 + 100 * sin(0.05 * x) * cos(0.04 * y));
        assert_ok(axc_image_init(&dst, AXC_PIXEL_GREY, 64, 48, built_dst));
        assert_ok(axc_remap(&m, &src, &dst, AXC_BORDER_CONSTANT, border, 0, 48));
        max_err = 0;
        for (uint32_t y = 0; y < 48; ++y)
            for (uint32_t x = 0; x < 64; ++x) {
                float sp[2];
                ref_plane rp = {big_src, 1, 748, 748, 480};
                int rc = axc_map_source_pixel(&m, x, y, sp);
                check_value(built_dst[y * 64 + x], rc ? border[0] : ref_bilinear(&rp, sp[0], sp[1], 0, border[0]),
                            "built", (int)x, (int)y);
            }
        print_message("built %s map: max |remap - reference| = %.3f\n", k ? "MESH" : "FULL", max_err);
    }
}

/* The kernels' own mesh decoding (stepped accumulators) against
   axc_map_source_pixel: a MESH remap equals, byte for byte, the remap of the
   FULL map holding the decoded coordinates, for every grid, several
   frac_bits, every format and both border modes, with invalid nodes. */
static int16_t eq_xy[2 * VW * VH];
static uint16_t eq_frac[VW * VH];
static void test_mesh_equals_full(void **state)
{
    (void)state;
    static const int32_t formats[4] = {AXC_PIXEL_GREY, AXC_PIXEL_RGB24, AXC_PIXEL_YUYV, AXC_PIXEL_NV12};
    static const int qs[4] = {0, 3, 6, 8};
    uint32_t seed = 99;
    for (uint32_t g = 1; g <= AXC_MAX_GRID_LOG2; ++g)
        for (int qi = 0; qi < 4; ++qi) {
            uint32_t S = 1u << g, cols = (VW - 1 + S - 1) / S + 1, rows = (VH - 1 + S - 1) / S + 1;
            int q = qs[qi];
            assert_true(cols * rows <= MAX_NODES);
            for (uint32_t k = 0; k < cols * rows; ++k) {
                double x = (double)((k % cols) * S), y = (double)((k / cols) * S);
                seed = seed * 1103515245u + 12345u;
                double u = x * (SW + 6.0) / VW - 3.0 + (double)(seed >> 24) / 64.0;
                seed = seed * 1103515245u + 12345u;
                double v = y * (SH + 6.0) / VH - 3.0 + (double)(seed >> 24) / 64.0;
                mesh_xy[2 * k] = (int16_t)lround((u - x) * (1 << q));
                mesh_xy[2 * k + 1] = (int16_t)lround((v - y) * (1 << q));
                if ((seed >> 8) % 17 == 0) mesh_xy[2 * k + (seed >> 20 & 1)] = AXC_MAP_INVALID;
            }
            axc_map m = {AXC_MAP_MESH, VW, VH, SW, SH, g, cols, rows, q, mesh_xy, NULL};
            axc_map f = {AXC_MAP_FULL, VW, VH, SW, SH, 0, VW, VH, AXC_MAP_FRAC_BITS, eq_xy, eq_frac};
            for (uint32_t y = 0; y < VH; ++y)
                for (uint32_t x = 0; x < VW; ++x) {
                    float sp[2];
                    size_t k = y * VW + x;
                    if (axc_map_source_pixel(&m, x, y, sp) != AXC_OK) {
                        eq_xy[2 * k] = eq_xy[2 * k + 1] = AXC_MAP_INVALID;
                        eq_frac[k] = 0;
                    } else {
                        long sx = lround(sp[0] * 32.0), sy = lround(sp[1] * 32.0);
                        long X = (long)floor(sp[0]), Y = (long)floor(sp[1]);
                        eq_xy[2 * k] = (int16_t)X;
                        eq_xy[2 * k + 1] = (int16_t)Y;
                        eq_frac[k] = (uint16_t)((sx - 32 * X) | (sy - 32 * Y) << 5);
                    }
                }
            for (int fi = 0; fi < 4; ++fi)
                for (int mode = 0; mode < 2; ++mode) {
                    axc_image src, d1, d2;
                    int32_t bm = mode ? AXC_BORDER_REPLICATE : AXC_BORDER_CONSTANT;
                    fill_source(formats[fi], &src);
                    assert_ok(axc_image_init(&d1, formats[fi], VW, VH, dst_buf));
                    assert_ok(axc_image_init(&d2, formats[fi], VW, VH, dst2_buf));
                    assert_ok(axc_remap(&m, &src, &d1, bm, border, 0, VH));
                    assert_ok(axc_remap(&f, &src, &d2, bm, border, 0, VH));
                    if (memcmp(dst_buf, dst2_buf, axc_image_size(formats[fi], VW, VH)) != 0)
                        fail_msg("mesh != full: g=%u q=%d format %d mode %d", (unsigned)g, (int)q, (int)formats[fi], (int)mode);
                }
        }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_images),
        cmocka_unit_test(test_mesh_decoder),
        cmocka_unit_test(test_thin_meshes),
        cmocka_unit_test(test_formats_against_reference),
        cmocka_unit_test(test_borders_and_invalid),
        cmocka_unit_test(test_row_bands),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_built_map),
        cmocka_unit_test(test_mesh_equals_full),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
