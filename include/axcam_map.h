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
 * AXC_E_OUT_OF_FOV (rays are never extrapolated). Error against
 * axc_unproject: see docs/lookup-tables.md.
 */
#ifndef AXCAM_MAP_H
#define AXCAM_MAP_H

#include "axcam.h"

#ifdef __cplusplus
extern "C" {
#endif

#define AXC_MAX_GRID_LOG2 8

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

/* Evaluates every node with axc_unproject. buffer: 4-byte aligned,
   capacity >= axc_ray_table_size(). */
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
 * depends only on its incidence angle (central model) or on the angle and
 * the inverse distance s = 1 / |P| (non-central model: the shift g matters
 * less the farther the point). The table samples rho over the angle (and s
 * in [0, 1 / min_distance]); projection interpolates it and applies the
 * sensor transform. Points nearer than min_distance fail with
 * AXC_E_OUT_OF_FOV (use axc_project for them). Error bound: see
 * docs/lookup-tables.md.
 */
typedef struct axc_projection_table {
    float    centre[2], stretch[4], projective[2];  /* the model's sensor transform */
    int32_t  sensor_kind;
    uint32_t angle_samples;     /* table nodes along the angle coordinate */
    uint32_t distance_samples;  /* nodes along s (1 for a central model) */
    float    angle_scale;       /* angle coordinate -> node index */
    float    distance_scale;    /* s -> node index */
    float    max_angle_coordinate;
    float    min_distance;
    const float *values;        /* caller memory */
} axc_projection_table;

AXC_API size_t axc_projection_table_size(const axc_model *model,
                                         uint32_t angle_samples,
                                         uint32_t distance_samples);

/* min_distance: nearest point distance the table serves (> 0 m; ignored for
   a central model). buffer: 4-byte aligned. */
AXC_API int axc_projection_table_build(axc_projection_table *table,
                                       const axc_model *model, float min_distance,
                                       uint32_t angle_samples,
                                       uint32_t distance_samples,
                                       void *buffer, size_t capacity);

AXC_API int axc_projection_table_project(const axc_projection_table *table,
                                         const float point[3], float pixel[2]);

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
   rotation, depth at infinity. */
AXC_API int axc_view_init(axc_view *view, int32_t kind, uint32_t width,
                          uint32_t height, float fov_deg);

/* Checks a view (AXC_E_BAD_VIEW, AXC_E_BAD_IMAGE_SIZE, AXC_E_NONFINITE_PARAM). */
AXC_API int axc_view_check(const axc_view *view);

/* View pixel -> source pixel of the camera (the exact float map).
   AXC_E_OUT_OF_FOV when the camera does not see that scene point, or the
   view pixel has no direction (equirect |lat| > 90 deg, fisheye theta >
   180 deg, behind a plane). */
AXC_API int axc_view_source_pixel(const axc_model *model, const axc_view *view,
                                  const float view_pixel[2], float source_pixel[2]);

/* ------------------------------------------------------------------------
 * 4. Maps: view pixel -> source pixel, fixed point
 * ------------------------------------------------------------------------
 * AXC_MAP_FULL  one entry per view pixel, OpenCV's CV_16SC2 + CV_16UC1
 *   layout: xy[2 k], xy[2 k + 1] = floor of the source (x, y) scaled by
 *   2^frac_bits, then >> frac_bits; frac[k] = fx | fy << frac_bits with the
 *   fractional parts in 1/2^frac_bits px (frac_bits = AXC_MAP_FRAC_BITS).
 *   6 B per pixel; source images up to 32767 px. Rounding error <= 2^-6 px
 *   per coordinate.
 * AXC_MAP_MESH  nodes on a 2^grid_log2 grid of the view, laid out as the ray
 *   table's (cols, rows): xy[2 k], xy[2 k + 1] = round((source - view pixel)
 *   * 2^frac_bits), frac_bits the largest in 0..8 for which every offset
 *   fits an int16. The remap interpolates the nodes bilinearly (exactly, in
 *   integers). A 1920x1080 mesh at grid_log2 = 4 is 121 x 69 nodes, 33 KB.
 * Invalid entries (the camera does not see that pixel) have
 * xy = (AXC_MAP_INVALID, AXC_MAP_INVALID); remapped, they get the border
 * value (never clamped to the image circle). A mesh cell with an invalid
 * node is invalid as a whole.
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

/* Bytes of buffer axc_map_build needs; 0 if invalid. */
AXC_API size_t axc_map_size(int32_t kind, uint32_t width, uint32_t height,
                            uint32_t grid_log2);

/* Builds a map of the view through the model into buffer (4-byte aligned):
   xy first, then frac. Only view rows [row_begin, row_end) are written
   (0, view->height for all), so threads can share the work; the map header
   is filled whatever the range. */
AXC_API int axc_map_build(axc_map *map, const axc_model *model,
                          const axc_view *view, int32_t kind, uint32_t grid_log2,
                          void *buffer, size_t capacity,
                          uint32_t row_begin, uint32_t row_end);

/* Source pixel of view pixel (x, y) as the remap will use it (fixed point
   decoded, mesh interpolated); AXC_E_OUT_OF_FOV for an invalid entry. */
AXC_API int axc_map_source_pixel(const axc_map *map, uint32_t x, uint32_t y,
                                 float source_pixel[2]);

/* Map file (docs/map-file.md): header, the entries, CRC-32. */
AXC_API size_t axc_map_encoded_size(const axc_map *map);
AXC_API int axc_map_encode(const axc_map *map, void *buf, size_t capacity,
                           size_t *size_out);
/* Decodes in place: map->xy and map->frac point into buf, which must be
   4-byte aligned and outlive the map. */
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
/* Writes axc_map_encode()'s bytes atomically (temporary file, fsync, rename). */
AXC_API int axc_map_write_file(const axc_map *map, const char *path);
#endif

#ifdef __cplusplus
}
#endif
#endif /* AXCAM_MAP_H */
