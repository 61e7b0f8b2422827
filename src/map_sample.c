/* axc_map_source_pixel: the source coordinate the remap samples for one view
 * pixel, decoded exactly as the kernels decode it (map_internal.h). */
#include "map_internal.h"

int axc_map_source_pixel(const axc_map *map, uint32_t x, uint32_t y,
                         float source_pixel[2])
{
    int32_t sx = 0, sy = 0;
    int ok, rc;
    if (!map || !source_pixel) return AXC_E_ARGUMENT;
    rc = axc__map_check(map);
    if (rc != AXC_OK) return rc;
    if (x >= map->width || y >= map->height) return AXC_E_ARGUMENT;
    if (map->kind == AXC_MAP_FULL) ok = axc__map_full_source(map, x, y, &sx, &sy);
    else ok = axc__map_mesh_source(map, x, y, &sx, &sy);
    if (!ok) return AXC_E_OUT_OF_FOV;
    /* |s| < 2^21: exact in float */
    source_pixel[0] = (float)sx * (1.0f / (float)AXC__ONE);
    source_pixel[1] = (float)sy * (1.0f / (float)AXC__ONE);
    return AXC_OK;
}
