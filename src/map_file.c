/* Map file (docs/map-file.md): encoder and in-place decoder.
 *
 *   0  8 magic "\x89AXM\r\n\x1a\n"      32 u32 source_height
 *   8  u16 major (1), u16 minor (0)     36 u32 grid_log2
 *  12  u32 length (whole file)          40 u32 cols
 *  16  u32 kind                         44 u32 rows
 *  20  u32 width                        48 i32 frac_bits
 *  24  u32 height                       52 u32 reserved (0)
 *  28  u32 source_width                 56 xy: cols * rows * 2 int16
 *  then (FULL) frac: cols * rows uint16; then u32 CRC-32 of every byte before.
 * All little-endian. The payload starts at offset 56 and frac right after
 * xy (a multiple of 4 bytes), so both are 4-byte aligned in an aligned buffer
 * and decoding points into it (little-endian CPUs only: the entries are used
 * as they lie). */
#include <string.h>
#include "map_internal.h"
#include "internal.h"
#include "le_bytes.h"

#define MAP_MAJOR 1u
#define MAP_MINOR 0u
#define MAP_HEADER_SIZE 56u
#define MAP_CRC_SIZE 4u

static const unsigned char map_magic[8] = {0x89, 'A', 'X', 'M', 0x0D, 0x0A, 0x1A, 0x0A};


static int little_endian(void)
{
    const uint16_t one = 1;
    unsigned char b;
    memcpy(&b, &one, 1);
    return b == 1;
}

/* Entries of a map whose header axc__map_check accepts; the file length in
   64 bits (a FULL map of the largest view does not fit a u32 length). */
static uint64_t entry_count(const axc_map *m) { return (uint64_t)m->cols * m->rows; }
static uint64_t file_length(const axc_map *m)
{
    const uint64_t n = entry_count(m);
    return MAP_HEADER_SIZE + n * 4u + (m->kind == AXC_MAP_FULL ? n * 2u : 0u) + MAP_CRC_SIZE;
}

/* What remap needs of the entries: an invalid entry is invalid in both
   coordinates (frac 0 for FULL), a valid FULL fraction is below 2^10. */
static int check_entries(const axc_map *m)
{
    const size_t n = (size_t)entry_count(m);
    const int16_t *xy = m->xy;
    for (size_t k = 0; k < n; ++k) {
        const int ix = xy[2 * k] == AXC_MAP_INVALID, iy = xy[2 * k + 1] == AXC_MAP_INVALID;
        if (ix != iy) return AXC_E_BAD_MAP;
        if (m->kind == AXC_MAP_FULL) {
            const uint32_t f = m->frac[k];
            if (ix ? f != 0u : f >= (1u << (2 * AXC_MAP_FRAC_BITS))) return AXC_E_BAD_MAP;
        }
    }
    return AXC_OK;
}

static int check_map(const axc_map *m)
{
    int err = axc__map_check(m);
    if (err) return err;
    if (file_length(m) > 0xFFFFFFFFu || file_length(m) > (uint64_t)SIZE_MAX) return AXC_E_BAD_MAP;
    return AXC_OK;
}

size_t axc_map_encoded_size(const axc_map *map)
{
    if (!map || check_map(map) != AXC_OK) return 0;
    return (size_t)file_length(map);
}

int axc_map_encode(const axc_map *map, void *buf, size_t capacity, size_t *size_out)
{
    if (!map || !buf) return AXC_E_ARGUMENT;
    int err = check_map(map);
    if (!err) err = check_entries(map);
    if (err) return err;
    const size_t size = (size_t)file_length(map), n = (size_t)entry_count(map);
    if (capacity < size) return AXC_E_BUFFER_TOO_SMALL;
    unsigned char *p = (unsigned char *)buf;
    memcpy(p, map_magic, sizeof map_magic);
    axc__put_u16(p + 8, MAP_MAJOR);
    axc__put_u16(p + 10, MAP_MINOR);
    axc__put_u32(p + 12, (uint32_t)size);
    axc__put_u32(p + 16, (uint32_t)map->kind);
    axc__put_u32(p + 20, map->width);
    axc__put_u32(p + 24, map->height);
    axc__put_u32(p + 28, map->source_width);
    axc__put_u32(p + 32, map->source_height);
    axc__put_u32(p + 36, map->grid_log2);
    axc__put_u32(p + 40, map->cols);
    axc__put_u32(p + 44, map->rows);
    axc__put_u32(p + 48, (uint32_t)map->frac_bits);
    axc__put_u32(p + 52, 0u);
    unsigned char *q = p + MAP_HEADER_SIZE;
    for (size_t k = 0; k < 2 * n; ++k, q += 2) axc__put_u16(q, (uint32_t)(uint16_t)map->xy[k]);
    if (map->kind == AXC_MAP_FULL)
        for (size_t k = 0; k < n; ++k, q += 2) axc__put_u16(q, map->frac[k]);
    axc__put_u32(q, axc_crc32(0, p, size - MAP_CRC_SIZE));
    if (size_out) *size_out = size;
    return AXC_OK;
}

static int decode(axc_map *m, const unsigned char *p, size_t size)
{
    if (size < sizeof map_magic) return AXC_E_TRUNCATED;
    if (memcmp(p, map_magic, sizeof map_magic) != 0) return AXC_E_BAD_MAGIC;
    if (size < MAP_HEADER_SIZE + MAP_CRC_SIZE) return AXC_E_TRUNCATED;
    if (axc__get_u16(p + 8) != MAP_MAJOR) return AXC_E_VERSION;
    const uint32_t length = axc__get_u32(p + 12);
    if (length < MAP_HEADER_SIZE + MAP_CRC_SIZE) return AXC_E_BAD_MAP;
    if (size < length) return AXC_E_TRUNCATED;
    if (size > length) return AXC_E_TRAILING_DATA;
    if (axc_crc32(0, p, length - MAP_CRC_SIZE) != axc__get_u32(p + length - MAP_CRC_SIZE))
        return AXC_E_CRC;
    if (axc__get_u32(p + 52) != 0u) return AXC_E_BAD_MAP;
    m->kind = (int32_t)axc__get_u32(p + 16);
    m->width = axc__get_u32(p + 20);
    m->height = axc__get_u32(p + 24);
    m->source_width = axc__get_u32(p + 28);
    m->source_height = axc__get_u32(p + 32);
    m->grid_log2 = axc__get_u32(p + 36);
    m->cols = axc__get_u32(p + 40);
    m->rows = axc__get_u32(p + 44);
    m->frac_bits = (int32_t)axc__get_u32(p + 48);
    /* axc__map_check wants the pointers; frac is only formed once the sizes
       are known to match the length (no pointer past the buffer). */
    m->xy = (const int16_t *)(const void *)(p + MAP_HEADER_SIZE);
    m->frac = (const uint16_t *)(const void *)p; /* placeholder, set below */
    int err = axc__map_check(m);
    if (err) return err;
    if (file_length(m) != length) return AXC_E_BAD_MAP;
    m->frac = NULL;
    if (m->kind == AXC_MAP_FULL)
        m->frac = (const uint16_t *)(const void *)(p + MAP_HEADER_SIZE + 4u * (size_t)entry_count(m));
    return check_entries(m);
}

int axc_map_decode(axc_map *map, const void *buf, size_t size)
{
    if (!map) return AXC_E_ARGUMENT;
    memset(map, 0, sizeof *map);
    if (!buf || !little_endian()) return AXC_E_ARGUMENT;
    if (((uintptr_t)buf & 3u) != 0u) return AXC_E_ALIGNMENT;
    axc_map m;
    memset(&m, 0, sizeof m);
    const int err = decode(&m, (const unsigned char *)buf, size);
    if (!err) *map = m;
    return err;
}
