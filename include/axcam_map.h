/*
 * axcam_map.h — Axcam lookup tables: ray tables, the fast projection table,
 * reprojection maps for virtual cameras in two fixed-point formats, their
 * file, and the remap kernels that apply them to camera frames.
 *
 * This header is the manual for the on-device half of Axcam; axcam.h (the
 * model) is the other half. The same rules hold: no function allocates
 * memory or keeps state; the caller owns every buffer and asks for its size
 * first (axc_*_size); everything that can fail returns AXC_OK or a negative
 * AXC_E_* code (axc_strerror names it).
 *
 * Pixel convention everywhere: (0, 0) is the centre of the top-left pixel.
 *
 * ------------------------------------------------------------------------
 * 1. Ray tables: pixel -> ray by interpolation
 * ------------------------------------------------------------------------
 * Nodes sit at pixels (i * 2^g, j * 2^g), i < cols, j < rows, with
 *     cols = ceil((width - 1) / 2^g) + 1,  rows = ceil((height - 1) / 2^g) + 1,
 * so the last node is at or beyond the last pixel (g = 0: one node per pixel).
 * A node holds the ray of its pixel (axc_unproject): the origin (0, 0, oz) on
 * the axis and the unit direction. A lookup interpolates the four nodes of
 * the cell bilinearly and renormalises the direction. Nodes outside the
 * valid radius are marked invalid; a lookup touching one fails with
 * AXC_E_OUT_OF_FOV (rays are never extrapolated). The lookup serves pixels
 * in [0, W-1] x [0, H-1] (else AXC_E_OUT_OF_FOV). Q15 nodes: origin_scale
 * = max |oz| / 32767 over the nodes. Error against axc_unproject, grid 4
 * (16 px): about 1e-4 rad on 2448 x 2048 fixtures, 4x per grid step; see
 * docs/lookup-tables.md.
 */
#ifndef AXCAM_MAP_H
#define AXCAM_MAP_H

#include "axcam.h"

#ifdef __cplusplus
extern "C" {
#endif

#define AXC_MAX_GRID_LOG2 8

/* Nodes along a side of n >= 1 pixels at spacing 2^grid_log2:
   ceil((n - 1) / 2^grid_log2) + 1, the cols and rows above (ray tables) and
   of a mesh map (section 4). A constant expression for constant arguments,
   which it evaluates more than once. */
#define AXC_GRID_NODES(n, grid_log2) \
    ((((uint32_t)(n) - 1u + ((1u << (grid_log2)) - 1u)) >> (grid_log2)) + 1u)

#define AXC_RAYS_FLOAT 1  /* node: float oz, dx, dy, dz (16 B); invalid: dz NaN */
#define AXC_RAYS_Q15   2  /* node: int16 dx, dy, dz = round(32767 * unit dir),
                             int16 oz = round(oz / origin_scale) (8 B);
                             invalid: dx = dy = dz = 0 */

typedef struct axc_ray_table {
    uint32_t image_width, image_height;
    uint32_t grid_log2;       /* 0..AXC_MAX_GRID_LOG2 */
    uint32_t cols, rows;      /* node counts, see above */
    int32_t  format;          /* AXC_RAYS_* */
    float    origin_scale;    /* Q15: metres per unit of oz (0 if central) */
    const void *nodes;        /* caller memory, row-major, rows * cols nodes */
} axc_ray_table;

/* Bytes of node memory for this image size, grid and format; 0 if invalid. */
AXC_API size_t axc_ray_table_size(uint32_t image_width, uint32_t image_height,
                                  uint32_t grid_log2, int32_t format);

/* Evaluates every node with axc_unproject. buffer: 4-byte aligned
   (AXC_E_ALIGNMENT), capacity >= axc_ray_table_size() (AXC_E_BUFFER_TOO_SMALL);
   grid_log2 > AXC_MAX_GRID_LOG2 or an unknown format: AXC_E_BAD_MAP. */
AXC_API int axc_ray_table_build(axc_ray_table *table, const axc_model *model,
                                uint32_t grid_log2, int32_t format,
                                void *buffer, size_t capacity);

/* Pixel -> ray, interpolated; origin may be NULL. AXC_E_OUT_OF_FOV outside
   the image or next to an invalid node. */
AXC_API int axc_ray_table_lookup(const axc_ray_table *table, const float pixel[2],
                                 float origin[3], float direction[3]);

/* ------------------------------------------------------------------------
 * 2. Fast projection table: point -> pixel without solving (11)
 * ------------------------------------------------------------------------
 * The model is radially symmetric, so the image radius rho of a point
 * depends only on its incidence angle a (central model) or on a and the
 * inverse distance s (non-central model: the shift g matters less the
 * farther the point), both measured from the ray origin of the valid
 * radius, P' = P - (0, 0, g_v): sin(a) f(rho) - (cos(a) - s (g(rho) - g_v))
 * rho = 0, s = 1 / |P'|; the edge of the field of view is then one angle for
 * every s. The table holds T = rho / sin(a) over v = sin^2(a / 2) in
 * [0, v_edge] (angle_samples nodes, uniform) and s in [0, s_max], s_max =
 * 1 / (min_distance - |g_v|), the runtime's solver giving every node: one
 * record per angle interval, 4 x distance_samples floats, the coefficients
 * of T = sum_k sigma^k sum_l c[4 k + l] t^l, sigma = s / s_max, t in [0, 1]
 * the position in the interval (cubic Lagrange interpolation in v; in s the
 * polynomial through distance_samples Chebyshev-Lobatto nodes, s = 0 among
 * them). Projection (one sqrtf, one division, one more for a homography):
 * index from cos(a), one record, (x, y) = T (X, Y) / |P'|, then the sensor
 * transform. The field-of-view test is axc_project's (a <= a_v, on the
 * node index, never rejecting a point axc_project serves). Points at
 * infinity are very distant points (s -> 0). Points nearer than
 * min_distance fail with AXC_E_OUT_OF_FOV (use axc_project for them).
 * 32 x 4 nodes (1984 B; 496 B central) stay within 0.001 px of axc_project
 * on the 185-degree test fixtures, 128 x 4 (8128 B; 2032 B central) within
 * 0.005 px on all of them, from 0.1 m to infinity; see docs/lookup-tables.md.
 */
typedef struct axc_projection_table {
    float    centre[2], stretch[4], projective[2];  /* the model's sensor transform */
    int32_t  sensor_kind;
    uint32_t angle_samples;     /* nodes along v, 4..65536: angle_samples - 1 records */
    uint32_t distance_samples;  /* terms in s, 2..8 (1 for a central model) */
    float    angle_scale;       /* node index = angle_scale (1 - cos a):
                                   (angle_samples - 1) / (2 v_edge) */
    float    index_limit;       /* in view iff node index <= this:
                                   (angle_samples - 1) (1 + 2^-20) */
    float    distance_scale;    /* sigma = distance_scale s: 1 / s_max (0 if central) */
    float    min_distance;      /* metres; 0 for a central model */
    float    shift;             /* g at the valid radius (0 if central): P' = P - (0, 0, shift) */
    const float *values;        /* caller memory: the records */
} axc_projection_table;

/* (angle_samples - 1) * 4 * terms floats, terms = distance_samples (1 for a
   central model, whatever distance_samples is); 0 for counts out of range. */
AXC_API size_t axc_projection_table_size(const axc_model *model,
                                         uint32_t angle_samples,
                                         uint32_t distance_samples);

/* min_distance: nearest point distance the table serves (>= 1e-6 m and at
   least twice |g| at the axis and at the valid radius, else AXC_E_ARGUMENT;
   ignored for a central model). buffer: 4-byte aligned (AXC_E_ALIGNMENT),
   capacity >= axc_projection_table_size() (AXC_E_BUFFER_TOO_SMALL); bad
   counts or model: AXC_E_ARGUMENT. */
AXC_API int axc_projection_table_build(axc_projection_table *table,
                                       const axc_model *model, float min_distance,
                                       uint32_t angle_samples,
                                       uint32_t distance_samples,
                                       void *buffer, size_t capacity);

/* Point (metres) -> pixel. AXC_E_OUT_OF_FOV outside the field of view or
   nearer than min_distance, AXC_E_NONFINITE_INPUT, AXC_E_DEGENERATE (the
   zero point, central model), AXC_E_ARGUMENT. */
AXC_API int axc_projection_table_project(const axc_projection_table *table,
                                         const float point[3], float pixel[2]);

/* The same for count points: point k is points[k * point_stride + 0..2]
   (point_stride in floats, >= 3), its pixel pixels[2 k], pixels[2 k + 1]
   (pixels must not overlap points). Each pixel is bit for bit the one
   axc_projection_table_project gives, or NaN, NaN where that call fails;
   status (NULL to skip) gets that call's code per point. Returns AXC_OK,
   or AXC_E_ARGUMENT (bad table or stride, NULL points or pixels with
   count > 0; nothing written). Faster per point than single calls: groups
   of 4 points on the common path (finite, at least min_distance away, not
   extremely far) are evaluated side by side without branches. */
AXC_API int axc_projection_table_project_many(const axc_projection_table *table,
                                              const float *points, size_t count,
                                              size_t point_stride, float *pixels,
                                              int32_t *status);

/* ------------------------------------------------------------------------
 * 3. Virtual cameras (the images a map produces)
 * ------------------------------------------------------------------------
 * A view pixel (x, y) has a direction e in the view's own frame (x right,
 * y down, z forward), with a = (x - centre[0]) / focal[0],
 * b = (y - centre[1]) / focal[1]:
 *   PERSPECTIVE   e = (a, b, 1)                          (pinhole, focal in px)
 *   EQUIRECT      lon = a, lat = b (radians, focal in px per radian):
 *                 e = (sin lon cos lat, sin lat, cos lon cos lat)
 *   CYLINDRICAL   lon = a, height b:  e = (sin lon, b, cos lon)
 *   FISHEYE       equidistant: theta = |(a, b)| (radians), e = (sin theta *
 *                 (a, b) / |(a, b)|, cos theta)
 * and the camera-frame direction is d = rotation * e (rotation row-major,
 * view frame -> camera frame). The scene point the view pixel shows is
 *   DEPTH_INFINITY  the direction d itself (axc_project_direction);
 *   DEPTH_PLANE     on the plane z_view = depth: depth * e / e_z, rotated
 *                   (needs e_z > 0);
 *   DEPTH_SPHERE    on the sphere of radius depth about the camera origin.
 * For a central model the depth changes nothing; for a non-central one it
 * is the assumption under which the undistorted image is exact.
 */
#define AXC_VIEW_PERSPECTIVE 1
#define AXC_VIEW_EQUIRECT    2
#define AXC_VIEW_CYLINDRICAL 3
#define AXC_VIEW_FISHEYE     4

#define AXC_DEPTH_INFINITY 0
#define AXC_DEPTH_PLANE    1
#define AXC_DEPTH_SPHERE   2

typedef struct axc_view {
    int32_t  kind;          /* AXC_VIEW_* */
    uint32_t width, height; /* 1..AXC_MAX_IMAGE_SIZE */
    float    focal[2];      /* > 0; units above */
    float    centre[2];     /* view pixel of a = b = 0 */
    float    rotation[9];   /* orthonormal, det +1 (checked to 1e-4) */
    int32_t  depth_kind;    /* AXC_DEPTH_* */
    float    depth;         /* metres, > 0 for PLANE and SPHERE */
} axc_view;

/* A centred view of the given kind whose horizontal field of view is
   fov_deg (PERSPECTIVE < 180, others <= 360), square pixels, identity
   rotation, depth at infinity: focal = (width / 2) / tan(fov / 2)
   (PERSPECTIVE) or width / fov in radians (the others), centre
   ((width - 1) / 2, (height - 1) / 2). AXC_E_BAD_VIEW for an unknown kind
   or a field of view out of range, AXC_E_BAD_IMAGE_SIZE, AXC_E_NONFINITE_PARAM. */
AXC_API int axc_view_init(axc_view *view, int32_t kind, uint32_t width,
                          uint32_t height, float fov_deg);

/* Checks a view (AXC_E_BAD_VIEW, AXC_E_BAD_IMAGE_SIZE, AXC_E_NONFINITE_PARAM;
   AXC_E_ARGUMENT for NULL). */
AXC_API int axc_view_check(const axc_view *view);

/* View pixel -> source pixel of the camera (the exact float map).
   AXC_E_OUT_OF_FOV when the camera does not see that scene point (any
   failure of axc_project / axc_project_direction on it, including a point
   at the ray origin or too far for a float), or the view pixel has no
   direction (equirect |lat| > 90 deg, fisheye theta > 180 deg, parallel to
   or behind a plane). AXC_E_NONFINITE_INPUT for a NaN or infinite pixel;
   the view's own errors as axc_view_check. */
AXC_API int axc_view_source_pixel(const axc_model *model, const axc_view *view,
                                  const float view_pixel[2], float source_pixel[2]);

/* ------------------------------------------------------------------------
 * 4. Maps: view pixel -> source pixel, fixed point
 * ------------------------------------------------------------------------
 * AXC_MAP_FULL  one entry per view pixel, OpenCV's CV_16SC2 + CV_16UC1
 *   layout: per coordinate v = round(source * 2^frac_bits), xy = floor(v /
 *   2^frac_bits), the fraction v - xy 2^frac_bits; frac[k] = fx | fy <<
 *   frac_bits (frac_bits = AXC_MAP_FRAC_BITS). 6 B per pixel; source images
 *   up to 32767 px. Rounding error <= 2^-6 px per coordinate. A source
 *   coordinate the model sees but int16 cannot hold (it is then more than
 *   1 px off the source image) is saturated to +-32767 with fraction 0,
 *   which samples the same border value, CONSTANT or REPLICATE.
 * AXC_MAP_MESH  nodes on a 2^grid_log2 grid of the view, laid out as the ray
 *   table's (cols, rows): xy[2 k], xy[2 k + 1] = round((source - view pixel
 *   - L / 16) * 2^frac_bits), frac_bits the largest in 0..8 for which every
 *   node fits an int16 (AXC_MAP_INVALID excluded). L, the second
 *   difference of the source over the node's four grid neighbours (0 if one
 *   of them is not seen), moves the node by half the bilinear error at the
 *   cell centres, halving the worst interpolation error (docs/maps.md). The
 *   remap interpolates the nodes bilinearly (exactly, in integers). A
 *   1920x1080 mesh at grid_log2 = 4 is 121 x 69 nodes, 33 KB.
 *   Decoding, with S = 2^g (g = grid_log2) and q = frac_bits: view pixel x
 *   lies in cell kx = min(x >> g, cols - 2) (0 if cols == 1) at
 *   ax = x - kx S, 0 <= ax <= S (S only on the last column); likewise ky,
 *   ay. Per coordinate, o = (S-ax)(S-ay) n00 + ax(S-ay) n10 + (S-ax)ay n01
 *   + ax ay n11 (n00 the node (kx, ky), n10 the next one along x, ...; a
 *   single column or row uses its node twice) is the offset in units of
 *   2^-(q + 2g) px, exact in int32; the source coordinate in 1/32 px is
 *   x * 32 + round(o / 2^(q + 2g - 5)), halves rounded up (a left shift when
 *   q + 2g < 5). The remap samples exactly this coordinate, as does
 *   axc_map_source_pixel.
 * Invalid entries (the camera does not see that pixel: exactly where
 * axc_view_source_pixel fails; a source off the image is not invalid) have
 * xy = (AXC_MAP_INVALID, AXC_MAP_INVALID) (FULL: frac 0); remapped, they
 * get the border value (never clamped to the image circle). An entry or node is invalid
 * when either of its two components is AXC_MAP_INVALID; a mesh cell with
 * an invalid node is invalid as a whole.
 */
#define AXC_MAP_FULL 1
#define AXC_MAP_MESH 2
#define AXC_MAP_FRAC_BITS 5
#define AXC_MAP_INVALID (-32768)

typedef struct axc_map {
    int32_t  kind;                     /* AXC_MAP_* */
    uint32_t width, height;            /* the view (output) image */
    uint32_t source_width, source_height; /* the camera image */
    uint32_t grid_log2;                /* MESH: node spacing 2^grid_log2 (1..8); FULL: 0 */
    uint32_t cols, rows;               /* MESH: nodes; FULL: width, height */
    int32_t  frac_bits;                /* see above */
    const int16_t  *xy;                /* 2 per entry */
    const uint16_t *frac;              /* FULL only; NULL for MESH */
} axc_map;

/* Bytes of buffer axc_map_build needs; 0 if invalid (a size of 0 or above
   AXC_MAX_IMAGE_SIZE, an unknown kind, a grid_log2 the kind does not take, or
   more bytes than size_t holds). */
AXC_API size_t axc_map_size(int32_t kind, uint32_t width, uint32_t height,
                            uint32_t grid_log2);

/* The same as a constant expression for constant arguments, for static
   buffers (it evaluates its arguments more than once):
       static uint32_t mesh[AXC_MAP_SIZE(AXC_MAP_MESH, 320, 240, 4) / 4];
   (uint32_t for the 4-byte alignment axc_map_build needs; a MESH size is a
   multiple of 4 bytes, a FULL one when width * height is even). */
#define AXC_MAP_SIZE(kind, width, height, grid_log2)                          \
    ((width) >= 1u && (width) <= AXC_MAX_IMAGE_SIZE && (height) >= 1u &&      \
             (height) <= AXC_MAX_IMAGE_SIZE &&                                \
             (uint64_t)(size_t)AXC_MAP_BYTES_(kind, width, height, grid_log2) \
                 == AXC_MAP_BYTES_(kind, width, height, grid_log2)            \
         ? (size_t)AXC_MAP_BYTES_(kind, width, height, grid_log2)             \
         : (size_t)0)
/* Private helper of AXC_MAP_SIZE: the bytes for valid sizes, in uint64_t
   (0 for a bad kind or grid). */
#define AXC_MAP_BYTES_(kind, width, height, grid_log2)                        \
    ((kind) == AXC_MAP_FULL                                                   \
         ? ((grid_log2) == 0u ? (uint64_t)(width) * (uint64_t)(height) * 6u   \
                              : (uint64_t)0)                                  \
     : (kind) == AXC_MAP_MESH && (grid_log2) >= 1u &&                         \
             (grid_log2) <= AXC_MAX_GRID_LOG2                                 \
         ? (uint64_t)AXC_GRID_NODES(width, grid_log2) *                       \
               AXC_GRID_NODES(height, grid_log2) * 4u                         \
         : (uint64_t)0)

/* Builds a map of the view through the model into buffer (4-byte aligned):
   xy first, then frac. Only view rows [row_begin, row_end) are written
   (0, view->height for all), so threads can share the work; the map header
   is filled whatever the range. FULL: entry rows row_begin..row_end-1.
   MESH: node row j is written by the range holding view row
   min(j 2^g, height - 1), so disjoint ranges write disjoint memory and
   ranges covering the view write every node; frac_bits comes from all
   nodes whatever the range (a band alone lacks the node row below it).
   Every thread passes its own axc_map. Errors: AXC_E_ARGUMENT (NULL, a
   model not initialised, row_begin > row_end or row_end > height), the
   view's (axc_view_check), AXC_E_BAD_MAP (kind, or grid_log2: FULL 0, MESH
   1..8), AXC_E_ALIGNMENT, AXC_E_BUFFER_TOO_SMALL, AXC_E_MAP_RANGE (source
   image above 32767 px, or mesh offsets beyond int16 even at frac_bits 0);
   on error *map is all zero. */
AXC_API int axc_map_build(axc_map *map, const axc_model *model,
                          const axc_view *view, int32_t kind, uint32_t grid_log2,
                          void *buffer, size_t capacity,
                          uint32_t row_begin, uint32_t row_end);

/* Source pixel of view pixel (x, y) as the remap samples it: the fixed-point
   coordinate decoded (mesh: interpolated and rounded to 1/32 px as above),
   exact in float. AXC_E_OUT_OF_FOV for an invalid entry or mesh cell,
   AXC_E_ARGUMENT for a null pointer or x >= width, y >= height,
   AXC_E_BAD_MAP for an inconsistent header. */
AXC_API int axc_map_source_pixel(const axc_map *map, uint32_t x, uint32_t y,
                                 float source_pixel[2]);

/* Map file (docs/map-file.md): 56-byte header (magic "\x89AXM\r\n\x1a\n",
   version 1.0, length, the axc_map fields), the entries as they lie in
   memory (little-endian), CRC-32. Encoded size 0 / AXC_E_BAD_MAP for a map
   the decoder would refuse (header or entries; length above 4 GiB);
   size_out may be NULL. */
AXC_API size_t axc_map_encoded_size(const axc_map *map);
AXC_API int axc_map_encode(const axc_map *map, void *buf, size_t capacity,
                           size_t *size_out);
/* Decodes in place: map->xy and map->frac point into buf, which must be
   4-byte aligned (AXC_E_ALIGNMENT) and outlive the map; size must be the
   file's length exactly. Errors: AXC_E_TRUNCATED, AXC_E_BAD_MAGIC,
   AXC_E_VERSION (major), AXC_E_TRAILING_DATA, AXC_E_CRC, AXC_E_BAD_MAP
   (header inconsistent with itself or the length, sizes above the limits,
   an entry remap cannot use), AXC_E_ARGUMENT (NULL, big-endian CPU).
   On error *map is all zero. */
AXC_API int axc_map_decode(axc_map *map, const void *buf, size_t size);

/* ------------------------------------------------------------------------
 * 5. Remap: apply a map to a camera frame
 * ------------------------------------------------------------------------
 * Bilinear, fixed point (weights in 1/2^AXC_MAP_FRAC_BITS, rounded to
 * nearest). Source coordinates off the source image take the border: the
 * constant border_value, or the nearest edge pixel (REPLICATE). Invalid
 * map entries always take the constant border_value.
 * Formats:
 *   GREY   1 byte per pixel
 *   RGB24  3 bytes per pixel (any channel order: channels are independent)
 *   YUYV   4:2:2, Y0 U Y1 V per pixel pair; width even. Luma per pixel;
 *          chroma of a pair sampled at the pair's mean source position.
 *   NV12   Y plane, then interleaved U V at half width and height; width
 *          and height even. Chroma of a 2x2 block at the block's mean
 *          source position, in chroma-plane coordinates.
 * Chroma siting (source and output alike): a chroma sample sits at the
 * centre of the luma samples it covers, luma x = 2 cx + 1/2 (NV12 also
 * y = 2 cy + 1/2), so an identity map copies chroma exactly; the chroma
 * coordinate is rounded half up to 1/32 px. A pair or block with an invalid
 * entry gets the constant chroma. docs/remap.md has the details.
 * border_value: GREY uses [0]; RGB24 [0..2]; YUYV and NV12 Y U V.
 * Only output rows [row_begin, row_end) are written (NV12 and YUYV: even
 * bounds), so callers can split a frame across threads or process it in
 * bands; a mesh remap needs no memory beyond the mesh.
 */
#define AXC_PIXEL_GREY  1
#define AXC_PIXEL_RGB24 2
#define AXC_PIXEL_YUYV  3
#define AXC_PIXEL_NV12  4

#define AXC_BORDER_CONSTANT  0
#define AXC_BORDER_REPLICATE 1

typedef struct axc_image {
    int32_t  format;        /* AXC_PIXEL_* */
    uint32_t width, height;
    uint32_t stride;        /* bytes per row of data */
    uint8_t *data;          /* GREY/RGB24/YUYV pixels; NV12 Y plane */
    uint8_t *data_uv;       /* NV12 only: UV plane */
    uint32_t stride_uv;     /* NV12 only */
} axc_image;

/* Fills image from format, size and one buffer (rows packed, NV12 UV plane
   right after the Y plane). Returns AXC_E_BAD_IMAGE for an odd size where
   the format needs even. */
AXC_API int axc_image_init(axc_image *image, int32_t format, uint32_t width,
                           uint32_t height, void *data);
/* Bytes of a packed image of this format and size; 0 if invalid. */
AXC_API size_t axc_image_size(int32_t format, uint32_t width, uint32_t height);

/* src must be map->source_width x source_height, dst map->width x height,
   same format (AXC_E_BAD_IMAGE otherwise). */
AXC_API int axc_remap(const axc_map *map, const axc_image *src, axc_image *dst,
                      int32_t border_mode, const uint8_t border_value[3],
                      uint32_t row_begin, uint32_t row_end);

/* ---- Hosted helpers (need stdio) ---------------------------------------- */
#ifndef AXC_NO_STDIO
/* Writes axc_map_encode()'s bytes as axc_params_write_file() writes a file:
   atomic replacement of a regular file, links followed, devices and FIFOs
   written in place; AXC_E_IO with errno set to the cause. */
AXC_API int axc_map_write_file(const axc_map *map, const char *path);
#endif

#ifdef __cplusplus
}
#endif
#endif /* AXCAM_MAP_H */
