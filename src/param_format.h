/* The parameter file's layout (docs/parameter-file.md), shared by the
 * decoder and the encoder. Internal; not installed.
 *
 *   header  8 magic "\x89AXC\r\n\x1a\n", u16 major, u16 minor, u32 length
 *   records u16 type, u16 flags (bit 0: optional), u32 body length, body
 *   trailer u32 CRC-32 of every byte before it
 * All little-endian; parameters as IEEE-754 float64.
 */
#ifndef AXC_PARAM_FORMAT_H
#define AXC_PARAM_FORMAT_H

#include "internal.h"

#define FORMAT_MAJOR 1
#define FORMAT_MINOR 0      /* written without a RIG_POSE record (as 1.0 readers read it) */
#define FORMAT_MINOR_POSE 1 /* written with one */
#define HEADER_SIZE 16
#define RECORD_HEADER_SIZE 8
#define CRC_SIZE 4
#define FLAG_OPTIONAL 1u

enum { REC_IMAGE = 1, REC_SENSOR = 2, REC_RADII = 3, REC_DISTORTION = 4,
       REC_VIEWPOINT_SHIFT = 5, REC_RIG_POSE = 6, REC_COUNT = 7 };

/* Body sizes of the fixed-size records. */
#define IMAGE_BODY 8
#define SENSOR_BODY 72
#define RADII_BODY 16
#define RIG_POSE_BODY 104

static const unsigned char axc__magic[8] = {0x89, 'A', 'X', 'C', 0x0D, 0x0A, 0x1A, 0x0A};

static inline int axc__popcount(uint32_t v)
{
    int n = 0;
    for (; v; v &= v - 1u) ++n;
    return n;
}

#endif
