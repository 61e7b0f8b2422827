/*
 * axcam.h — Axcam runtime: the radially symmetric axial (non-central) camera
 * model, its parameter file, projection and back-projection in float.
 *
 * This header is the manual. Everything the runtime does is declared here.
 *
 * ------------------------------------------------------------------------
 * 1. The model
 * ------------------------------------------------------------------------
 * Camera frame: x right, y down, z forward (optical axis), metres.
 * Pixel frame:  u right, v down; (0, 0) is the centre of the top-left pixel.
 *
 * A pixel (u, v) maps to a point (x, y) of the ideal image plane (units:
 * ideal-plane pixels) through the sensor transform, and the ray of (x, y) is
 *
 *     (0, 0, g(rho)) + d * (x, y, f(rho)),   d > 0,   rho = |(x, y)|
 *
 * (Tezaur, Kumar, Nestares, "A New Non-central Model for Fisheye
 * Calibration", eq. (7)). f(rho) is the distortion function: the axial
 * component of the ray direction, in ideal-plane pixels; f < 0 is normal for
 * incidence angles past 90 degrees. g(rho) is the viewpoint shift: the position
 * of the ray's origin on the optical axis, in metres (g == 0: central camera).
 * Tardif et al.'s per-circle focal length f_d and optical centre t_d are the
 * sampled form of the same two functions.
 *
 * Sensor transform, ideal plane -> pixel (a 3x3 homography written so that
 * affine and identity are exact special cases):
 *
 *     p = stretch * (x, y)            (stretch: 2x2, row-major)
 *     w = 1 + projective . (x, y)
 *     (u, v) = p / w + centre
 *
 * - identity (Tardif):      stretch = I, projective = 0.
 * - affine (OCamCalib, Matlab): projective = 0, any invertible stretch.
 *   OCamCalib's  [row; col] = [c d; e 1] [xp; yp] + [xc; yc]  with
 *   (x, y) = (yp, xp) becomes stretch = [1 e; d c], centre = (yc, xc), and
 *   f(rho) = -ss(rho) because OCamCalib's z axis points backwards.
 * - homography (Tezaur eq. (5), parameters c1 c2 a1 a2 p1 p2):
 *   stretch = [a1 a2; 0 1], projective = (p1*a1, p1*a2 + p2), centre = (c1, c2).
 *
 * Radial functions, of the normalised radius t = rho / rho_ref:
 * - polynomial: sum of c_k t^k over the powers set in power_mask (any powers,
 *   as OCamCalib; even powers only, as Tezaur eq. (4) and (8)). Evaluated in
 *   t with Horner's scheme (in t^2 when only even powers are present), so
 *   float keeps its precision at any degree up to AXC_POLY_MAX_DEGREE.
 * - table: samples y_i at rho_i = i * table_rho_max / (count - 1), with a
 *   cubic Hermite (Catmull-Rom) interpolant, continuous in value and slope,
 *   mirrored at rho = 0 so the function is even and flat at the centre.
 *
 * Valid radius: the model is used for rho in [0, rho_valid], where rho_valid
 * is the smaller of rho_max (the image circle, from the parameters) and the
 * first radius at which the incidence angle atan2(rho, f(rho)) stops growing
 * (f - rho f' <= 0). Beyond it projection is not one-to-one and the runtime
 * reports AXC_E_OUT_OF_FOV instead of returning a pixel.
 *
 * ------------------------------------------------------------------------
 * 2. Two structs: parameters (exact, double) and model (float, derived)
 * ------------------------------------------------------------------------
 * axc_params holds what the parameter file holds, in float64, so a host can
 * write a calibration without loss. axc_model is what the device uses: float
 * copies plus precomputed values (inverse stretch, valid radius, and private
 * state that lets projection stop early). Build it with axc_model_init() or
 * axc_model_load(). Treat both as plain data; never change an axc_model by
 * hand.
 *
 * No function allocates memory, keeps global state or needs anything beyond
 * <math.h>'s sqrtf. Everything that can fail returns an int: AXC_OK (0) or a
 * negative AXC_E_* code that axc_strerror() names.
 */
#ifndef AXCAM_H
#define AXCAM_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(_WIN32) && defined(AXC_BUILD_SHARED)
#define AXC_API __declspec(dllexport)
#elif defined(__GNUC__) && __GNUC__ >= 4
#define AXC_API __attribute__((visibility("default")))
#else
#define AXC_API
#endif

/* ---- Version ---------------------------------------------------------- */
#define AXC_VERSION_MAJOR 0
#define AXC_VERSION_MINOR 1
#define AXC_VERSION_PATCH 0
#define AXC_VERSION_NUMBER \
    (AXC_VERSION_MAJOR * 10000 + AXC_VERSION_MINOR * 100 + AXC_VERSION_PATCH)

/* Version of the library actually linked (compare with AXC_VERSION_NUMBER). */
AXC_API uint32_t axc_version_number(void);
AXC_API const char *axc_version_string(void);

/* ---- Error codes ------------------------------------------------------ */
#define AXC_OK 0
/* arguments and results */
#define AXC_E_ARGUMENT        (-1)  /* null pointer or impossible argument */
#define AXC_E_NONFINITE_INPUT (-2)  /* NaN or infinity in a point or pixel */
#define AXC_E_OUT_OF_FOV      (-3)  /* outside the valid radius / behind the camera */
#define AXC_E_DEGENERATE      (-4)  /* point at the ray origin: no direction */
#define AXC_E_BUFFER_TOO_SMALL (-5) /* caller's buffer is smaller than needed */
#define AXC_E_RESULT_RANGE    (-6)  /* result overflows a float (e.g. the Jacobian
                                       at the very edge of the field of view) */
/* parameters */
#define AXC_E_BAD_SENSOR      (-10) /* unknown sensor kind, singular or inconsistent transform */
#define AXC_E_BAD_RADIAL      (-11) /* unknown radial kind, bad count, mask or table
                                       span; |g| above AXC_MAX_SHIFT */
#define AXC_E_BAD_DISTORTION  (-12) /* f(0) <= 0 (the axis does not look forward),
                                       f(0) < 1e-3 rho_valid, |f| > AXC_MAX_DISTORTION */
#define AXC_E_BAD_RADIUS      (-13) /* rho_ref or rho_max not positive, rho_max above
                                       AXC_MAX_RADIUS, or a valid radius under 1 px */
#define AXC_E_BAD_IMAGE_SIZE  (-14) /* width or height 0 or above AXC_MAX_IMAGE_SIZE */
#define AXC_E_NONFINITE_PARAM (-15) /* NaN or infinity in a parameter */
#define AXC_E_PARAM_RANGE     (-16) /* finite, but does not fit a float */
#define AXC_E_BAD_POSE        (-17) /* rig pose: rotation not orthonormal with
                                       determinant +1 (to 1e-6), or |translation|
                                       above AXC_MAX_SHIFT */
/* parameter file */
#define AXC_E_TRUNCATED       (-20) /* buffer shorter than the header or the declared length */
#define AXC_E_BAD_MAGIC       (-21) /* not an Axcam parameter file */
#define AXC_E_VERSION         (-22) /* file format major version this reader does not know */
#define AXC_E_OVERSIZED       (-23) /* declared length above AXC_FILE_MAX_SIZE */
#define AXC_E_TRAILING_DATA   (-24) /* buffer longer than the declared length */
#define AXC_E_CRC             (-25) /* CRC-32 mismatch: corrupt file */
#define AXC_E_BAD_RECORD      (-26) /* record overruns the file or has the wrong length */
#define AXC_E_UNKNOWN_RECORD  (-27) /* unknown record marked required */
#define AXC_E_DUPLICATE_RECORD (-28)
#define AXC_E_MISSING_RECORD  (-29) /* a required record is absent */
#define AXC_E_IO              (-30) /* file helpers only: open/read/write/rename failed */
/* tables, maps and images (axcam_map.h) */
#define AXC_E_BAD_VIEW        (-40) /* unknown view or depth kind, bad focal, rotation or depth */
#define AXC_E_BAD_MAP         (-41) /* unknown map kind, bad grid, or a map (file) whose
                                       header does not match its sizes */
#define AXC_E_MAP_RANGE       (-42) /* source coordinates do not fit the fixed-point format */
#define AXC_E_BAD_IMAGE       (-43) /* unknown pixel format, stride too small, odd size where
                                       the format needs even, or size not the map's */
#define AXC_E_ALIGNMENT       (-44) /* buffer not aligned as the function requires */

/* Short English text for an error code; never NULL. */
AXC_API const char *axc_strerror(int code);

/* ---- Limits ----------------------------------------------------------- */
#define AXC_POLY_MAX_DEGREE   19   /* polynomial powers 0..19 */
#define AXC_TABLE_MAX_SAMPLES 64
#define AXC_RADIAL_MAX_VALUES 64   /* >= AXC_POLY_MAX_DEGREE + 1, >= table samples */
#define AXC_GUESS_SAMPLES     64   /* projection starting-guess table */
#define AXC_MAX_IMAGE_SIZE    65535
#define AXC_FILE_MAX_SIZE     65536
/* Ranges that keep every intermediate of projection inside float's range
   (15x the largest image; a focal length of 100 million px; 1 km of shift). */
#define AXC_MAX_RADIUS        1e6f   /* rho_max, ideal-plane px */
#define AXC_MAX_DISTORTION    1e8f   /* |f(rho)| on [0, rho_valid], px */
#define AXC_MAX_SHIFT         1e3f   /* |g(rho)| on [0, rho_valid], m */

/* ---- Kinds ------------------------------------------------------------ */
#define AXC_SENSOR_IDENTITY   1    /* centre only */
#define AXC_SENSOR_AFFINE     2    /* centre + 2x2 stretch */
#define AXC_SENSOR_HOMOGRAPHY 3    /* centre + stretch + projective row */

#define AXC_RADIAL_ZERO  0         /* g == 0 (central); not allowed for f */
#define AXC_RADIAL_POLY  1
#define AXC_RADIAL_TABLE 2

/* ---- Parameters: the exact (float64) description ---------------------- */
typedef struct axc_radial_params {
    int32_t  kind;          /* AXC_RADIAL_* */
    uint32_t power_mask;    /* POLY: bit k set <=> the t^k term is present */
    int32_t  count;         /* TABLE: number of samples, 2..AXC_TABLE_MAX_SAMPLES */
    int32_t  reserved;      /* 0 */
    double   table_rho_max; /* TABLE: rho of the last sample (> 0) */
    /* POLY: value[k] = coefficient c_k of t^k (0 where the mask bit is clear);
       TABLE: value[i] = sample i. Units: px for f, metres for g. */
    double   value[AXC_RADIAL_MAX_VALUES];
} axc_radial_params;

/* Camera -> rig: X_rig = rotation * X_camera + translation (rotation
   row-major, translation in metres). See "Rigs" below. */
typedef struct axc_rig_pose {
    double   rotation[9];
    double   translation[3];
} axc_rig_pose;

typedef struct axc_params {
    uint32_t image_width;   /* pixels, 1..AXC_MAX_IMAGE_SIZE */
    uint32_t image_height;
    int32_t  sensor_kind;   /* AXC_SENSOR_* */
    int32_t  reserved;      /* 0 */
    double   centre[2];     /* (u, v) of the optical axis, px */
    double   stretch[4];    /* row-major 2x2; identity for AXC_SENSOR_IDENTITY */
    double   projective[2]; /* zero unless AXC_SENSOR_HOMOGRAPHY */
    double   rho_ref;       /* normalisation radius of the polynomials, px */
    double   rho_max;       /* image circle radius in the ideal plane, px */
    axc_radial_params distortion;      /* f(rho) */
    axc_radial_params viewpoint_shift; /* g(rho); kind AXC_RADIAL_ZERO if central */
    /* The camera's place in a rig ("Rigs" below): has_pose 0 means no pose (the
       file has no RIG_POSE record) and the rig frame is the camera's own. */
    int32_t  has_pose;
    uint32_t rig_index;     /* the camera's index in its rig description */
    axc_rig_pose pose;      /* camera -> rig */
} axc_params;

/* Sets an identity sensor, centre (cx, cy), g == 0 and an empty polynomial f;
   the caller then fills the distortion coefficients and radii. */
AXC_API void axc_params_defaults(axc_params *params, uint32_t width,
                                 uint32_t height, double cx, double cy);

/* ---- Model: the float form used for projection ------------------------ */
/* The float form of one radial function, f or g. Private: it is part of
   axc_model's solver state (below) and only axc_model_init() fills it. */
typedef struct axc_radial {
    int32_t kind;
    int32_t count;
    int32_t even_only;
    int32_t reserved;
    float   scale;
    float   value[AXC_RADIAL_MAX_VALUES];
} axc_radial;

/* The caller allocates an axc_model (plain data without pointers: static,
   on the stack or inside a struct of its own) and axc_model_init() or
   axc_model_load() fills all of it. The first block describes the camera
   and may be read; the second is the projection solver's state, not part of
   the API. Never write to either. */
typedef struct axc_model {
    /* ---- Public, read-only ---- */
    uint32_t image_width;       /* as in axc_params */
    uint32_t image_height;
    int32_t  sensor_kind;       /* AXC_SENSOR_* */
    int32_t  central;           /* 1 if g == 0 */
    float    centre[2];         /* the sensor transform, as in axc_params */
    float    stretch[4];
    float    projective[2];
    float    stretch_inverse[4]; /* inverse of stretch, row-major */
    float    rho_ref;           /* as in axc_params */
    float    rho_valid;         /* valid radius (section 1), ideal-plane px */
    float    valid_distortion;  /* f(rho_valid), px */
    float    valid_shift;       /* g(rho_valid), m */
    float    axis_shift;        /* g(0), m */
    int32_t  has_pose;          /* as in axc_params; without a pose rotation = I, */
    uint32_t rig_index;         /* translation = 0 (the rig frame is the camera's) */
    float    rotation[9];       /* camera -> rig, row-major */
    float    translation[3];    /* m */

    /* ---- Private: the projection solver's state. Not part of the API: do
       not use these members; their meaning may change in any release. ---- */
    float    distortion_curvature;
    float    shift_curvature;
    float    guess_step;
    float    guess_step_inverse;
    axc_radial distortion;
    axc_radial viewpoint_shift;
    float    guess_rho[AXC_GUESS_SAMPLES];
} axc_model;

/* Checks the parameters and derives the float model, in place. Error codes:
   the parameter group (AXC_E_BAD_*, AXC_E_NONFINITE_PARAM, AXC_E_PARAM_RANGE);
   on error *model is all zero (and every projection call on it fails). */
AXC_API int axc_model_init(axc_model *model, const axc_params *params);

/* ---- Projection ------------------------------------------------------- */
/* Point (camera frame, metres) -> pixel. Solves R f(rho) - (Z - g(rho)) rho = 0
   (Tezaur eq. (11), corrected) with a bracketed Newton iteration.
   jacobian: NULL, or 6 floats receiving d(u,v)/d(X,Y,Z) row-major.
   Returns AXC_OK, AXC_E_OUT_OF_FOV (not seen by the lens, incl. behind it),
   AXC_E_DEGENERATE (point at the axial ray origin: closer than 1e-15 m to
   (0, 0, g(0)) for a non-central model, exactly there for a central one),
   AXC_E_NONFINITE_INPUT, AXC_E_RESULT_RANGE.
   On error pixel (and jacobian) are left untouched. */
AXC_API int axc_project(const axc_model *model, const float point[3],
                        float pixel[2], float jacobian[6]);

/* Direction (point at infinity, any length > 0) -> pixel; g drops out.
   jacobian: d(u,v)/d(direction). */
AXC_API int axc_project_direction(const axc_model *model,
                                  const float direction[3], float pixel[2],
                                  float jacobian[6]);

/* Pixel -> ray: origin (0, 0, g(rho)) in metres and unit direction.
   origin may be NULL. Returns AXC_E_OUT_OF_FOV outside the valid radius. */
AXC_API int axc_unproject(const axc_model *model, const float pixel[2],
                          float origin[3], float direction[3]);

/* Incidence-angle limit of the model as (sin, cos) of the largest angle
   between the optical axis and a ray, from the valid radius. */
AXC_API int axc_field_of_view(const axc_model *model, float *sin_max,
                              float *cos_max);

/* ---- Rigs: several cameras in one frame (docs/rig.md) ------------------- */
/* A rig is a set of cameras fixed to each other. Each camera's parameter
   file may carry its pose in the rig frame (an optional RIG_POSE record,
   format 1.1): camera -> rig, X_rig = R X_camera + t. The rig frame is one
   camera's frame (by default the first's: R = I, t = 0). A non-central
   camera's ray starts at (0, 0, g(rho)) in its own frame, so in the rig frame
   its origin is R (0, 0, g) + t: rays of a rig never share a centre.
   Without a pose (has_pose 0) these calls are the single-camera ones. */

/* Point in the rig frame (metres) -> pixel of this camera: X_camera =
   R^T (X_rig - t), then axc_project(). jacobian: NULL, or 6 floats receiving
   d(u,v)/d(X_rig) row-major. Error codes as axc_project(). */
AXC_API int axc_project_rig(const axc_model *model, const float point[3],
                            float pixel[2], float jacobian[6]);

/* Pixel -> ray in the rig frame: origin R o + t (metres) and unit direction
   R d, from axc_unproject()'s (o, d). origin may be NULL. Error codes as
   axc_unproject(). */
AXC_API int axc_unproject_rig(const axc_model *model, const float pixel[2],
                              float origin[3], float direction[3]);

/* Triangulation flags (axc_triangulate's *flags, or-ed). */
#define AXC_TRIANGULATION_NEAR_PARALLEL 1u /* no two rays more than
                                              AXC_TRIANGULATION_MIN_ANGLE apart:
                                              depth along them is poorly known */
#define AXC_TRIANGULATION_BEHIND        2u /* the point lies behind the origin
                                              of at least one ray */
#define AXC_TRIANGULATION_MIN_ANGLE_SIN 0.01f /* about 0.57 degrees */

/* The point closest to count >= 2 lines origin_i + s direction_i (least
   squares of the perpendicular distances; directions of any length > 0).
   Rays of non-central cameras have distinct origins: triangulate from them,
   never from camera centres. flags may be NULL. Returns AXC_E_ARGUMENT
   (count < 2, null pointer), AXC_E_NONFINITE_INPUT, AXC_E_DEGENERATE (a zero
   direction, or all lines parallel: no single closest point). */
AXC_API int axc_triangulate(const float origins[][3],
                            const float directions[][3], size_t count,
                            float point[3], uint32_t *flags);

/* ---- Parameter file (see docs/parameter-file.md) ---------------------- */
/* Bytes axc_params_encode() writes for these parameters (0 if invalid). */
AXC_API size_t axc_params_encoded_size(const axc_params *params);

/* Writes the file image into buf. Checks the parameters first (a file that
   would not load is never written). size_out may be NULL. */
AXC_API int axc_params_encode(const axc_params *params, void *buf,
                              size_t capacity, size_t *size_out);

/* Reads a file image of exactly `size` bytes. Checks structure, CRC and that
   every value is finite and fits a float; semantic checks are axc_model_init's.
   On error *params is all zero. */
AXC_API int axc_params_decode(axc_params *params, const void *buf, size_t size);

/* Decode + axc_model_init: the one call a device needs. */
AXC_API int axc_model_load(axc_model *model, const void *buf, size_t size);

/* CRC-32 (IEEE 802.3, as zlib's crc32), start with crc = 0. */
AXC_API uint32_t axc_crc32(uint32_t crc, const void *data, size_t size);

/* ---- Hosted helpers (not in the embedded build; need stdio) ----------- */
#ifndef AXC_NO_STDIO
/* Reads a parameter file from disk. */
AXC_API int axc_params_read_file(axc_params *params, const char *path);
/* Writes the encoded parameters as axc_write_file() writes a file. */
AXC_API int axc_params_write_file(const axc_params *params, const char *path);

/* Writes size bytes to path, the one way every Axcam file is written
   (docs/promises.md, "Writing files"), decided by what is at path:
   - a regular file, or nothing yet: replaced atomically. A temporary file
     in the same folder (missing folders created) is written, fsync'ed and
     renamed over path, then the folder fsync'ed: a reader sees the old file
     or the new one, never a part. A replaced file keeps its mode, a new one
     gets 0666 & ~umask;
   - a symbolic link: followed (chains too; a relative target is relative to
     the link's folder) and the file it names replaced; the link stays;
   - a device, FIFO or socket: written in place (no temporary, no rename);
   - a folder: refused (EISDIR).
   AXC_OK, or AXC_E_IO with errno set to the cause (strerror): a file at
   path is then as it was (a device may have taken part of the bytes) and no
   temporary is left. It is axc_stage_file() then axc_commit_file(). */
AXC_API int axc_write_file(const char *path, const void *data, size_t size);

/* Several files that must land together or not at all (docs/promises.md,
   "All outputs or none") are written in two phases: stage every one, and
   only when all are staged commit them; if one cannot be staged, discard
   the others. Nothing at a path changes before its commit. */
typedef struct axc_staged_file axc_staged_file;
/* Phase 1. A regular file or nothing yet: the temporary is written and
   fsync'ed (missing folders created), so every step that can fail is
   done; a device or FIFO: nothing is written yet, the bytes are kept; a
   folder: refused. AXC_OK with *staged set, to be passed to exactly one of
   axc_commit_file() and axc_discard_file(); or AXC_E_IO with errno set,
   *staged NULL and nothing left on disk (AXC_E_ARGUMENT: a NULL pointer). */
AXC_API int axc_stage_file(axc_staged_file **staged, const char *path,
                           const void *data, size_t size);
/* Phase 2: renames the temporary over its file (and fsyncs the folder), or
   writes the device or FIFO in place. Frees staged whatever the outcome; on
   failure (AXC_E_IO, errno set) the temporary is removed. Commit the files
   with no temporary first: their write can still fail (a full device, a
   FIFO's reader gone), a rename within one folder hardly. */
AXC_API int axc_commit_file(axc_staged_file *staged);
/* Removes the temporary and the folders made for it (while empty) and frees
   staged; NULL is ignored. Discard in the reverse order of staging, so that
   a folder made for several files goes with the last of them. */
AXC_API void axc_discard_file(axc_staged_file *staged);
/* The temporary's name until commit or discard; NULL for a device or FIFO
   (nothing on disk). E.g. for a signal handler that removes temporaries
   when the process is stopped (unlink is async-signal-safe). */
AXC_API const char *axc_staged_temp_path(const axc_staged_file *staged);
/* Parses OCamCalib's calib_results.txt text (DIRECT polynomial, centre
   row/column, affine c d e, height width) into exact parameters; rho_max is
   the distance from the centre to the farthest image corner. */
AXC_API int axc_params_from_ocamcalib(axc_params *params, const char *text,
                                      size_t size);
#endif

#ifdef __cplusplus
}
#endif
#endif /* AXCAM_H */
