/* Hosted helper: write a map file (axc_write_file, atomic_write.c). */
#include <stdlib.h>
#include "axcam_map.h"
#include "../internal.h"

int axc_map_write_file(const axc_map *map, const char *path)
{
    if (!map || !path) return AXC_E_ARGUMENT;
    const size_t size = axc_map_encoded_size(map);
    if (size == 0) return AXC_E_BAD_MAP;
    /* A FULL map is 6 bytes per view pixel: tens of MB, so on the heap. */
    unsigned char *buf = (unsigned char *)malloc(size);
    if (!buf) return AXC_E_IO;
    int err = axc_map_encode(map, buf, size, NULL);
    if (!err) err = axc_write_file(path, buf, size);
    free(buf);
    return err;
}
