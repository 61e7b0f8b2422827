/* Map building (axcam_map.h section 4): view pixel -> source pixel in the
   FULL (OpenCV CV_16SC2 + CV_16UC1) and MESH fixed-point formats.

   Invalid rule: an entry (FULL) or node (MESH) is invalid exactly where the
   model does not see the scene point (axc__view_source fails). Source
   coordinates off the source image are kept: the REPLICATE border needs
   them. FULL coordinates beyond int16 are saturated to +-32767 (frac 0):
   the source image is at most 32767 px (AXC_E_MAP_RANGE otherwise), so such
   a coordinate and the saturated one are both at least 1 px off the image,
   and bilinear sampling gives the same border value for both, CONSTANT or
   REPLICATE. */
#include <math.h>
#include <stdint.h>
#include <string.h>
#include "internal.h"
#include "axcam_map.h"

#define FULL_SCALE ((float)(1 << AXC_MAP_FRAC_BITS))
#define FULL_MASK ((1u << AXC_MAP_FRAC_BITS) - 1u)
/* xy of the saturated coordinate: the largest int16 magnitude that is not
   AXC_MAP_INVALID. */
#define XY_LIMIT 32767
#define MAX_SOURCE_SIZE 32767u
/* 32768 * 2^AXC_MAP_FRAC_BITS: the end of the non-negative int16 range in
   units of the fraction */
#define FULL_HI ((float)(32768u << AXC_MAP_FRAC_BITS))
/* floor(v) for |v| < 2^31 without relying on how >> treats negative ints. */
static inline int32_t floor_i(float v)
{
    int32_t t = (int32_t)v; /* toward zero */
    return ((float)t > v) ? t - 1 : t;
}
/* Round to nearest, halves up: floor(v + 1/2) (truncation when that is
   non-negative, the usual case of source coordinates). */
static inline int32_t round_i(float v)
{
    const float h = v + 0.5f;
    return h >= 0.0f ? (int32_t)h : floor_i(h);
}

size_t axc_map_size(int32_t kind, uint32_t width, uint32_t height, uint32_t grid_log2)
{
    return AXC_MAP_SIZE(kind, width, height, grid_log2);
}

/* One coordinate of a FULL entry: xy and the fraction in 1/32 px. */
static inline int16_t full_coord(float c, uint32_t *frac)
{
    const float v = c * FULL_SCALE;
    /* In range: floor(round(v) / 32) in [-32767, 32767]. */
    if (v >= -(float)XY_LIMIT * FULL_SCALE - 0.5f &&
        v < ((float)XY_LIMIT + 1.0f) * FULL_SCALE - 0.5f) {
        /* Bias to non-negative, so >> and & are floor division and modulo. */
        const uint32_t u = (uint32_t)(round_i(v) + (int32_t)(32768u << AXC_MAP_FRAC_BITS));
        *frac = u & FULL_MASK;
        return (int16_t)((int32_t)(u >> AXC_MAP_FRAC_BITS) - 32768);
    }
    *frac = 0; /* saturated (see the top of the file) */
    return (int16_t)(c > 0.0f ? XY_LIMIT : -XY_LIMIT);
}

/* One FULL entry from the source pixel s (ok: the model sees it). */
static inline void full_entry(int16_t *xy, uint16_t *frac, const float s[2], int ok)
{
    if (!ok) {
        xy[0] = xy[1] = (int16_t)AXC_MAP_INVALID;
        *frac = 0;
        return;
    }
    uint32_t fx, fy;
    xy[0] = full_coord(s[0], &fx);
    xy[1] = full_coord(s[1], &fy);
    *frac = (uint16_t)(fx | fy << AXC_MAP_FRAC_BITS);
}

/* ---- FULL maps through the fast projection table (section 2) -------------
   A FULL map projects one scene point per view pixel. Instead of solving
   Tezaur (11) per pixel, the builder evaluates an axc_projection_table
   built for the view into TABLE_FLOATS floats on the stack:
   - central model, any depth: the direction d itself (scale does not
     matter), one term: TABLE_FLOATS / 4 + 1 angle nodes;
   - non-central, depth at infinity: the direction (g drops out, as in
     axc_project_direction). The table is built with 2 terms
     (TABLE_FLOATS / 8 + 1 angle nodes) and its s = 0 column, the direction
     solve (record[0..3]: sigma = 0 is a Chebyshev-Lobatto node, so the
     constant coefficient is that node's value), is repacked as a one-term
     table, which the projection evaluates like a central one: no distance
     terms, no shift, any scale;
   - non-central, plane or sphere at depth D: the scene point, 4 terms,
     min_distance = D (1 - 2^-8) (every point of the plane is at least D
     away, every point of the sphere D): TABLE_FLOATS / 16 + 1 nodes.
   Safety: when it is built, every angle interval of the table is checked
   against the exact solve at three points inside the interval and, at
   finite depth, six distances from near min_distance to infinity; an
   interval that misses by more than VERIFY_TOLERANCE px gets NaN
   coefficients, so the table's pixel is NaN there and the pixel takes the
   exact path (axc__view_project). So does every point the table refuses
   (nearer than min_distance, out of view, not finite) and every point
   within a hair of the edge of the field of view (the table's edge test
   has a 2^-20 slack outward; the map's invalid entries are exactly
   axc_project's). A table that cannot be built (a depth under twice the
   viewpoint shift) leaves the whole map to the exact path, as do views of
   fewer than FAST_MIN_PIXELS pixels (where building and checking the table
   costs more than it saves). The choice depends on the view only, never on
   the row range, so bands built apart equal the whole map. */
#define TABLE_FLOATS 512u   /* 2 KB: the Cortex-M4F stack budget */
#define FAST_MIN_PIXELS 1024u
/* The check of a finite-depth table at s = 0: the point 2^36 d (6.9e10 m,
   on the table's common path; the viewpoint shift is below float
   resolution there). */
#define DIRECTION_SCALE 68719476736.0f
/* min_distance of the table whose s = 0 column serves directions: any
   value the builder accepts (the column does not depend on it). */
#define DIRECTION_MIN_DISTANCE 1e6f
/* The table's min_distance at depth D: D (1 - 2^-8). */
#define DEPTH_MARGIN 0.99609375f
/* |rho table - rho exact| allowed at the check points, px: about three
   times the exact solve's own tolerance (one float ulp of the valid
   radius) and its rounding. */
#define VERIFY_TOLERANCE 3e-4f
/* Points whose squared edge-test terms are within this relative margin of
   the edge of the field of view take the exact path. */
#define EDGE_MARGIN 2.44140625e-4f /* 2^-12 */

typedef struct full_projector {
    axc_projection_table table;
    int32_t mode;      /* FAST_OFF, FAST_DIRECTION (the direction d), FAST_POINT (the scene point) */
    float shift;       /* edge test: Z' = Z - shift */
    float edge_f2, edge_r2; /* f(rho_v)^2, rho_v^2 with margins, see inside() */
    int32_t edge_front; /* f(rho_v) > 0: the field of view is under 180 deg */
} full_projector;

#define FAST_OFF 0
#define FAST_DIRECTION 1
#define FAST_POINT 2

/* 1 if the point (X, Y, Z' = Z - shift) is inside the field of view by a
   margin: axc_project's test R f_v - Z' rho_v <= 0, on squares (no sqrt). */
static inline int inside(const full_projector *fp, const float p[3])
{
    const float R2 = p[0] * p[0] + p[1] * p[1], Zs = p[2] - fp->shift;
    const float A = R2 * fp->edge_f2, B = Zs * Zs * fp->edge_r2;
    return fp->edge_front ? (Zs > 0.0f && A < B) : (Zs >= 0.0f || A > B);
}

/* Checks every interval of the table against the exact solve and refuses
   (NaN) those that miss; values: the table's records. The comparison is on
   the image radius rho (px), read as the table's own pixel under an
   identity sensor transform at azimuth 0 (T does not depend on the
   azimuth), so the sensor transform's rounding of large pixel coordinates
   (shared by both paths) does not count. */
static void verify_table(full_projector *fp, const axc_model *m, float *values)
{
    static const float sigmas[6] = {0.0f, 0.05f, 0.25f, 0.5f, 0.75f, 0.95f};
    axc_projection_table ideal = fp->table;
    ideal.centre[0] = ideal.centre[1] = 0.0f;
    ideal.stretch[0] = ideal.stretch[3] = 1.0f;
    ideal.stretch[1] = ideal.stretch[2] = 0.0f;
    ideal.projective[0] = ideal.projective[1] = 0.0f;
    ideal.sensor_kind = AXC_SENSOR_IDENTITY;
    const uint32_t intervals = ideal.angle_samples - 1u, record = 4u * ideal.distance_samples;
    const int point = fp->mode == FAST_POINT;
    const uint32_t ns = point ? 6u : 1u;
    const float s_max = point ? 1.0f / ideal.distance_scale : 0.0f;
    const float gv = point ? ideal.shift : 0.0f;
    float start[6] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f}; /* the solver's starts */
    for (uint32_t i = 0; i < intervals; ++i) {
        int ok = 1;
        for (uint32_t k = 1; ok && k < 4u; ++k) {
            /* node index x = angle_scale (1 - cos a) */
            const float x = (float)i + 0.25f * (float)k;
            const float C = 1.0f - x / ideal.angle_scale;
            const float S2 = (1.0f - C) * (1.0f + C), S = sqrtf(S2 > 0.0f ? S2 : 0.0f);
            /* in view (axc_project's test: the edge ray from (0, 0, g_v)) */
            if (!(S > 0.0f && S * m->valid_distortion - C * m->rho_valid < 0.0f)) continue;
            for (uint32_t j = 0; ok && j < ns; ++j) {
                float p[3], r, px[2];
                if (sigmas[j] == 0.0f) { /* a direction: the table's s = 0 */
                    const float c = point ? DIRECTION_SCALE : 1.0f;
                    p[0] = S * c;
                    p[1] = 0.0f;
                    p[2] = C * c;
                    r = axc__solve_radius(m, S, C, 0, start[j]);
                } else {
                    const float q = 1.0f / (sigmas[j] * s_max); /* |P'| */
                    p[0] = S * q;
                    p[1] = 0.0f;
                    p[2] = C * q + gv;
                    r = axc__solve_radius(m, p[0], p[2], 1, start[j]);
                }
                start[j] = r;
                /* points the table refuses take the exact path in the map */
                if (axc_projection_table_project(&ideal, p, px) != AXC_OK) continue;
                ok = fabsf(px[0] - r) <= VERIFY_TOLERANCE;
            }
        }
        if (!ok)
            for (uint32_t l = 0; l < record; ++l) values[(size_t)i * record + l] = NAN;
    }
}

/* Builds and checks the table for the view; fp->mode FAST_OFF if none. */
static void fast_init(full_projector *fp, const axc_model *m, const axc_view *view, float *values)
{
    memset(fp, 0, sizeof *fp);
    fp->mode = FAST_OFF;
    if ((uint64_t)view->width * view->height < FAST_MIN_PIXELS) return;
    uint32_t terms;
    float md;
    if (m->central || view->depth_kind == AXC_DEPTH_INFINITY) {
        fp->mode = FAST_DIRECTION;
        terms = m->central ? 1u : 2u;
        md = DIRECTION_MIN_DISTANCE;
    } else {
        fp->mode = FAST_POINT;
        fp->shift = m->valid_shift;
        terms = 4u;
        md = view->depth * DEPTH_MARGIN;
    }
    const uint32_t samples = TABLE_FLOATS / (4u * terms) + 1u;
    const size_t size = axc_projection_table_size(m, samples, terms);
    if (size == 0 || size > TABLE_FLOATS * sizeof(float) ||
        axc_projection_table_build(&fp->table, m, md, samples, terms, values,
                                   TABLE_FLOATS * sizeof(float)) != AXC_OK) {
        fp->mode = FAST_OFF;
        return;
    }
    if (fp->mode == FAST_DIRECTION && !m->central) {
        /* Keep the s = 0 column (record[0..3], the direction solve) as a
           one-term table: the layout of a central table, which project()
           evaluates as such (any scale, no shift). */
        const uint32_t intervals = samples - 1u;
        for (uint32_t i = 0; i < intervals; ++i)
            for (uint32_t l = 0; l < 4u; ++l) values[4u * i + l] = values[4u * terms * i + l];
        fp->table.distance_samples = 1u;
        fp->table.distance_scale = 0.0f;
        fp->table.min_distance = 0.0f;
        fp->table.shift = 0.0f;
    }
    const float fv = m->valid_distortion, rv = m->rho_valid;
    fp->edge_front = fv > 0.0f;
    /* inside: front R^2 f_v^2 < Z'^2 rho_v^2 (1 - margin), else the reverse
       with (1 + margin) */
    fp->edge_f2 = fv * fv;
    fp->edge_r2 = rv * rv * (fp->edge_front ? 1.0f - EDGE_MARGIN : 1.0f + EDGE_MARGIN);
    verify_table(fp, m, values);
}

/* Row constants of a view row y: PERSPECTIVE has e = (a, b, 1), linear in
   x, so d = d0 + x * step (one multiply-add per component, no rounding
   accumulated by repeated adds). */
typedef struct full_row {
    float d0[3], step[3];
    float y;
    int linear;
} full_row;

static void row_init(full_row *r, const axc_view *view, uint32_t y)
{
    const float *R = view->rotation;
    const float inv_f = 1.0f / view->focal[0];
    const float a0 = -view->centre[0] * inv_f;
    const float b = ((float)y - view->centre[1]) / view->focal[1];
    r->linear = view->kind == AXC_VIEW_PERSPECTIVE;
    r->y = (float)y;
    r->d0[0] = R[0] * a0 + R[1] * b + R[2];
    r->d0[1] = R[3] * a0 + R[4] * b + R[5];
    r->d0[2] = R[6] * a0 + R[7] * b + R[8];
    r->step[0] = R[0] * inv_f;
    r->step[1] = R[3] * inv_f;
    r->step[2] = R[6] * inv_f;
}

/* Direction d (camera frame) and e_z of view pixel x of the row; 0 if the
   pixel has none (including the plane's e_z > 0, which the table does not
   see). The fast and the exact path both take d from here. */
static int pixel_direction(const full_row *r, const axc_view *view, uint32_t x, float d[3],
                           float *e_z)
{
    if (r->linear) {
        const float fx = (float)x;
        d[0] = r->d0[0] + fx * r->step[0];
        d[1] = r->d0[1] + fx * r->step[1];
        d[2] = r->d0[2] + fx * r->step[2];
        *e_z = 1.0f;
        return 1;
    }
    const float *R = view->rotation;
    float e[3] = {0.0f, 0.0f, 1.0f};
    const int ok = axc__view_direction(view, (float)x, r->y, e) == AXC_OK;
    d[0] = R[0] * e[0] + R[1] * e[1] + R[2] * e[2];
    d[1] = R[3] * e[0] + R[4] * e[1] + R[5] * e[2];
    d[2] = R[6] * e[0] + R[7] * e[1] + R[8] * e[2];
    *e_z = e[2];
    return ok && (view->depth_kind != AXC_DEPTH_PLANE || e[2] > 0.0f);
}

/* FULL rows go through the table in chunks of CHUNK pixels: the scene
   points of a chunk, one axc_projection_table_project_many call, then the
   entries (the exact path for the pixels the table does not serve). */
#define CHUNK 32u
#define USE_NONE 0  /* no direction: invalid entry */
#define USE_TABLE 1 /* inside the field of view by the margin: the table's pixel */
#define USE_EXACT 2 /* axc__view_project */

static void build_full(const axc_model *model, const axc_view *view, int16_t *xy, uint16_t *frac,
                       uint32_t row_begin, uint32_t row_end)
{
    const uint32_t w = view->width;
    float values[TABLE_FLOATS]; /* the table's records */
    full_projector fp;
    fast_init(&fp, model, view, values);
    const int fast = fp.mode != FAST_OFF;
    const int32_t depth_kind = model->central ? AXC_DEPTH_INFINITY : view->depth_kind;
    /* the scene point as axc__view_project computes it, d k (a direction:
       d itself, k = 1); PERSPECTIVE rows have e_z = 1, so a plane's k is
       the depth */
    const float depth = view->depth;
    float pts[3u * CHUNK], pix[2u * CHUNK];
    uint8_t use[CHUNK];
    for (uint32_t y = row_begin; y < row_end; ++y) {
        int16_t *q = xy + 2u * (size_t)y * w;
        uint16_t *fq = frac + (size_t)y * w;
        full_row row;
        row_init(&row, view, y);
        for (uint32_t x0 = 0; x0 < w; x0 += CHUNK) {
            const uint32_t n = (w - x0 < CHUNK) ? w - x0 : CHUNK;
            if (fast && row.linear && depth_kind != AXC_DEPTH_SPHERE) {
                /* the common case: k constant along the row */
                const float k = depth_kind == AXC_DEPTH_PLANE ? depth : 1.0f;
                for (uint32_t j = 0; j < n; ++j) {
                    const float fx = (float)(x0 + j);
                    float *p = pts + 3u * j;
                    p[0] = (row.d0[0] + fx * row.step[0]) * k;
                    p[1] = (row.d0[1] + fx * row.step[1]) * k;
                    p[2] = (row.d0[2] + fx * row.step[2]) * k;
                    use[j] = (uint8_t)(inside(&fp, p) ? USE_TABLE : USE_EXACT);
                }
            } else {
                for (uint32_t j = 0; j < n; ++j) {
                    float d[3], e_z, *p = pts + 3u * j;
                    if (!pixel_direction(&row, view, x0 + j, d, &e_z)) {
                        use[j] = USE_NONE;
                        p[0] = p[1] = 0.0f;
                        p[2] = 1.0f;
                        continue;
                    }
                    float k = 1.0f;
                    if (depth_kind == AXC_DEPTH_PLANE) k = depth / e_z;
                    else if (depth_kind == AXC_DEPTH_SPHERE)
                        k = depth / sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
                    p[0] = d[0] * k;
                    p[1] = d[1] * k;
                    p[2] = d[2] * k;
                    use[j] = (uint8_t)(fast && inside(&fp, p) ? USE_TABLE : USE_EXACT);
                }
            }
            if (fast) axc_projection_table_project_many(&fp.table, pts, n, 3u, pix, NULL);
            for (uint32_t j = 0; j < n; ++j) {
                const uint32_t x = x0 + j;
                float *s = pix + 2u * j;
                if (use[j] == USE_TABLE) {
                    /* the usual entry: both coordinates in [-1/64, 32768) px
                       (h in [0, 32768 * 32)), where full_coord's rounding is
                       the truncation of h and the bias cancels; NaN fails */
                    const float h0 = s[0] * FULL_SCALE + 0.5f, h1 = s[1] * FULL_SCALE + 0.5f;
                    if (h0 >= 0.0f && h1 >= 0.0f && h0 < FULL_HI && h1 < FULL_HI) {
                        const uint32_t u0 = (uint32_t)(int32_t)h0, u1 = (uint32_t)(int32_t)h1;
                        q[2u * x] = (int16_t)(u0 >> AXC_MAP_FRAC_BITS);
                        q[2u * x + 1u] = (int16_t)(u1 >> AXC_MAP_FRAC_BITS);
                        fq[x] = (uint16_t)((u0 & FULL_MASK) | (u1 & FULL_MASK) << AXC_MAP_FRAC_BITS);
                        continue;
                    }
                    /* NaN: refused by the table (an unchecked point or a
                       refused interval) */
                    if (s[0] - s[0] == 0.0f && s[1] - s[1] == 0.0f) {
                        full_entry(q + 2u * x, fq + x, s, 1);
                        continue;
                    }
                }
                int ok = use[j] != USE_NONE;
                if (ok) {
                    float d[3], e_z;
                    pixel_direction(&row, view, x, d, &e_z);
                    ok = axc__view_project(model, view, d, e_z, s) == AXC_OK;
                }
                full_entry(q + 2u * x, fq + x, s, ok);
            }
        }
    }
}

/* Mesh node (i, j): offset of its source from its pixel, in px; 0 if the
   model does not see it. Bilinear interpolation of exact samples errs by
   (S^2 / 8) (fxx + fyy) at a cell's centre (S = 2^g) and by 0 at the nodes,
   always to the same side where the map curves one way; the node is moved
   by half that, -L / 16 with L the second difference of the sources over
   the node's four neighbours, which halves the worst error. A node next to
   an unseen neighbour keeps its exact sample. */
static int mesh_node(const axc_model *model, const axc_view *view, uint32_t g, uint32_t i,
                     uint32_t j, float off[2])
{
    const float S = (float)(1u << g), px = (float)i * S, py = (float)j * S;
    float s[2], n[2], L[2] = {0.0f, 0.0f};
    if (axc__view_source(model, view, px, py, s) != AXC_OK) return 0;
    off[0] = s[0] - px;
    off[1] = s[1] - py;
    for (int k = 0; k < 4; ++k) {
        const float nx = px + (k == 0 ? S : k == 1 ? -S : 0.0f);
        const float ny = py + (k == 2 ? S : k == 3 ? -S : 0.0f);
        if (axc__view_source(model, view, nx, ny, n) != AXC_OK) return 1;
        L[0] += n[0] - s[0];
        L[1] += n[1] - s[1];
    }
    off[0] -= L[0] * (1.0f / 16.0f);
    off[1] -= L[1] * (1.0f / 16.0f);
    return 1;
}

/* Mesh: frac_bits from a scan of every node (so that any row range gives
   the same map), then the node rows the range owns. */
static int build_mesh(axc_map *map, const axc_model *model, const axc_view *view, int16_t *xy,
                      uint32_t row_begin, uint32_t row_end)
{
    const uint32_t g = map->grid_log2, cols = map->cols, rows = map->rows;
    float hi = 0.0f, lo = 0.0f, o[2]; /* largest and smallest valid offsets */
    for (uint32_t j = 0; j < rows; ++j)
        for (uint32_t i = 0; i < cols; ++i) {
            if (!mesh_node(model, view, g, i, j, o)) continue;
            if (o[0] > hi) hi = o[0];
            if (o[1] > hi) hi = o[1];
            if (o[0] < lo) lo = o[0];
            if (o[1] < lo) lo = o[1];
        }
    int32_t fb = AXC_MAX_GRID_LOG2;
    /* Rounding is monotonic: the extremes fit iff every offset fits, and
       floor(v + 1/2) is in [-32767, 32767] iff v is in [-32767.5, 32767.5)
       (compared in float: no int conversion of a huge offset). */
    for (; fb >= 0; --fb) {
        const float k = (float)(1u << fb);
        if (hi * k < (float)XY_LIMIT + 0.5f && lo * k >= -(float)XY_LIMIT - 0.5f) break;
    }
    if (fb < 0) return AXC_E_MAP_RANGE;
    map->frac_bits = fb;

    /* Node row j belongs to view row min(j 2^g, height - 1): disjoint row
       ranges write disjoint node rows, and ranges covering the view cover
       every node row. */
    const float k = (float)(1u << fb);
    for (uint32_t j = 0; j < rows; ++j) {
        uint32_t owner = j << g;
        if (owner > view->height - 1u) owner = view->height - 1u;
        if (owner < row_begin || owner >= row_end) continue;
        int16_t *q = xy + 2u * (size_t)j * cols;
        for (uint32_t i = 0; i < cols; ++i) {
            if (!mesh_node(model, view, g, i, j, o)) {
                q[2u * i] = q[2u * i + 1u] = (int16_t)AXC_MAP_INVALID;
                continue;
            }
            q[2u * i] = (int16_t)round_i(o[0] * k);
            q[2u * i + 1u] = (int16_t)round_i(o[1] * k);
        }
    }
    return AXC_OK;
}

int axc_map_build(axc_map *map, const axc_model *model, const axc_view *view, int32_t kind,
                  uint32_t grid_log2, void *buffer, size_t capacity, uint32_t row_begin,
                  uint32_t row_end)
{
    if (!map) return AXC_E_ARGUMENT;
    memset(map, 0, sizeof *map);
    if (!model || !view || !buffer || !(model->rho_valid > 0.0f)) return AXC_E_ARGUMENT;
    int err = axc_view_check(view);
    if (err) return err;
    const size_t size = axc_map_size(kind, view->width, view->height, grid_log2);
    if (size == 0) return AXC_E_BAD_MAP;
    if (((uintptr_t)buffer & 3u) != 0u) return AXC_E_ALIGNMENT;
    if (capacity < size) return AXC_E_BUFFER_TOO_SMALL;
    if (row_begin > row_end || row_end > view->height) return AXC_E_ARGUMENT;
    /* int16 source coordinates: the remap kernels take images up to 32767 px. */
    if (model->image_width > MAX_SOURCE_SIZE || model->image_height > MAX_SOURCE_SIZE)
        return AXC_E_MAP_RANGE;

    axc_map m;
    memset(&m, 0, sizeof m);
    m.kind = kind;
    m.width = view->width;
    m.height = view->height;
    m.source_width = model->image_width;
    m.source_height = model->image_height;
    m.grid_log2 = grid_log2;
    int16_t *xy = (int16_t *)buffer;
    if (kind == AXC_MAP_FULL) {
        m.cols = view->width;
        m.rows = view->height;
        m.frac_bits = AXC_MAP_FRAC_BITS;
        uint16_t *frac = (uint16_t *)(void *)(xy + 2u * (size_t)m.cols * m.rows);
        m.xy = xy;
        m.frac = frac;
        build_full(model, view, xy, frac, row_begin, row_end);
    } else {
        m.cols = AXC_GRID_NODES(view->width, grid_log2);
        m.rows = AXC_GRID_NODES(view->height, grid_log2);
        m.xy = xy;
        err = build_mesh(&m, model, view, xy, row_begin, row_end);
    }
    if (err) return err;
    *map = m;
    return AXC_OK;
}
