/* axc_params_defaults: a starting point for filling parameters by hand. */
#include <string.h>
#include "axcam.h"

void axc_params_defaults(axc_params *p, uint32_t width, uint32_t height,
                         double cx, double cy)
{
    if (!p) return;
    memset(p, 0, sizeof *p);
    p->image_width = width;
    p->image_height = height;
    p->sensor_kind = AXC_SENSOR_IDENTITY;
    p->centre[0] = cx;
    p->centre[1] = cy;
    p->stretch[0] = p->stretch[3] = 1.0;
    p->distortion.kind = AXC_RADIAL_POLY;
    p->viewpoint_shift.kind = AXC_RADIAL_ZERO;
}
