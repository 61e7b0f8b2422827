/* Is a float 3x3 matrix a rotation? Shared by the views (view.c) and the
   rig poses (rig.c). */
#include <math.h>
#include "internal.h"

int axc__is_rotation(const float R[9], float tolerance)
{
    for (int i = 0; i < 3; ++i)
        for (int j = i; j < 3; ++j) {
            const float d = R[3 * i] * R[3 * j] + R[3 * i + 1] * R[3 * j + 1] +
                            R[3 * i + 2] * R[3 * j + 2] - (i == j ? 1.0f : 0.0f);
            if (!(fabsf(d) <= tolerance)) return 0;
        }
    const float det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) +
                      R[2] * (R[3] * R[7] - R[4] * R[6]);
    return fabsf(det - 1.0f) <= tolerance;
}
