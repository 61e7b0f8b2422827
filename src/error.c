/* Error names and the library version. */
#include "axcam.h"

uint32_t axc_version_number(void) { return AXC_VERSION_NUMBER; }

#define AXC_STR2(x) #x
#define AXC_STR(x) AXC_STR2(x)
const char *axc_version_string(void)
{
    return AXC_STR(AXC_VERSION_MAJOR) "." AXC_STR(AXC_VERSION_MINOR) "." AXC_STR(
        AXC_VERSION_PATCH);
}

const char *axc_strerror(int code)
{
    switch (code) {
    case AXC_OK: return "success";
    case AXC_E_ARGUMENT: return "invalid argument (null pointer or impossible value)";
    case AXC_E_NONFINITE_INPUT: return "input point or pixel is NaN or infinite";
    case AXC_E_OUT_OF_FOV: return "outside the field of view (valid image radius)";
    case AXC_E_DEGENERATE: return "point coincides with the ray origin: no direction";
    case AXC_E_BUFFER_TOO_SMALL: return "buffer too small";
    case AXC_E_RESULT_RANGE: return "result overflows a float (infinite Jacobian at the edge of view?)";
    case AXC_E_BAD_SENSOR: return "sensor transform unknown, singular or inconsistent with its kind";
    case AXC_E_BAD_RADIAL: return "radial function unknown, bad power mask, count or table span, or |g| too large";
    case AXC_E_BAD_DISTORTION: return "distortion f must be positive at the centre, not tiny, and bounded";
    case AXC_E_BAD_RADIUS: return "rho_ref / rho_max out of range, or valid image radius under 1 px";
    case AXC_E_BAD_IMAGE_SIZE: return "image width or height is 0 or too large";
    case AXC_E_NONFINITE_PARAM: return "a parameter is NaN or infinite";
    case AXC_E_PARAM_RANGE: return "a parameter does not fit in a float";
    case AXC_E_BAD_POSE: return "rig pose: the rotation is not a rotation, or the translation is too long";
    case AXC_E_TRUNCATED: return "file truncated";
    case AXC_E_BAD_MAGIC: return "not the kind of Axcam file expected (.axc parameters or .axm map; bad magic)";
    case AXC_E_VERSION: return "file format version not supported";
    case AXC_E_OVERSIZED: return "parameter file larger than " AXC_STR(AXC_FILE_MAX_SIZE) " bytes (AXC_FILE_MAX_SIZE)";
    case AXC_E_TRAILING_DATA: return "data after the declared end of the file";
    case AXC_E_CRC: return "file CRC-32 mismatch (corrupt)";
    case AXC_E_BAD_RECORD: return "malformed record in the parameter file";
    case AXC_E_UNKNOWN_RECORD: return "unknown required record in the parameter file";
    case AXC_E_DUPLICATE_RECORD: return "duplicate record in the parameter file";
    case AXC_E_MISSING_RECORD: return "required record missing from the parameter file";
    case AXC_E_IO: return "file input/output error";
    case AXC_E_BAD_VIEW: return "virtual view unknown, or bad focal length, rotation or depth";
    case AXC_E_BAD_MAP: return "map kind or grid unknown, or map header inconsistent with its sizes";
    case AXC_E_MAP_RANGE: return "source coordinates do not fit the map's fixed-point format";
    case AXC_E_BAD_IMAGE: return "image format unknown, stride too small, odd size, or size not the map's";
    case AXC_E_ALIGNMENT: return "buffer not aligned as required";
    default: return "unknown error code";
    }
}
