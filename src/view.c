/* Virtual cameras (axcam_map.h section 3): view pixel -> view-frame
   direction -> scene point under the depth assumption -> source pixel. */
#include <math.h>
#include <string.h>
#include "internal.h"
#include "axcam_map.h"

#define PI_F 3.14159265358979f
#define HALF_PI_F 1.57079632679490f
#define ROTATION_TOLERANCE 1e-4f

static int finite_all(const float *v, int n)
{
    float s = 0.0f; /* x - x is 0 for finite x, NaN otherwise */
    for (int i = 0; i < n; ++i) s += v[i] - v[i];
    return s == 0.0f;
}

int axc_view_check(const axc_view *view)
{
    if (!view) return AXC_E_ARGUMENT;
    if (view->kind < AXC_VIEW_PERSPECTIVE || view->kind > AXC_VIEW_FISHEYE) return AXC_E_BAD_VIEW;
    if (view->depth_kind < AXC_DEPTH_INFINITY || view->depth_kind > AXC_DEPTH_SPHERE)
        return AXC_E_BAD_VIEW;
    if (view->width == 0u || view->width > AXC_MAX_IMAGE_SIZE || view->height == 0u ||
        view->height > AXC_MAX_IMAGE_SIZE)
        return AXC_E_BAD_IMAGE_SIZE;
    if (!finite_all(view->focal, 2) || !finite_all(view->centre, 2) ||
        !finite_all(view->rotation, 9) || !finite_all(&view->depth, 1))
        return AXC_E_NONFINITE_PARAM;
    if (!(view->focal[0] > 0.0f && view->focal[1] > 0.0f)) return AXC_E_BAD_VIEW;
    /* Orthonormal with determinant +1: R R^T = I and det = +1, each to 1e-4
       (a float rotation built from angles is accurate to about 1e-7). */
    if (!axc__is_rotation(view->rotation, ROTATION_TOLERANCE)) return AXC_E_BAD_VIEW;
    if (view->depth_kind != AXC_DEPTH_INFINITY && !(view->depth > 0.0f)) return AXC_E_BAD_VIEW;
    return AXC_OK;
}

int axc_view_init(axc_view *view, int32_t kind, uint32_t width, uint32_t height, float fov_deg)
{
    if (!view) return AXC_E_ARGUMENT;
    memset(view, 0, sizeof *view);
    if (kind < AXC_VIEW_PERSPECTIVE || kind > AXC_VIEW_FISHEYE) return AXC_E_BAD_VIEW;
    if (width == 0u || width > AXC_MAX_IMAGE_SIZE || height == 0u || height > AXC_MAX_IMAGE_SIZE)
        return AXC_E_BAD_IMAGE_SIZE;
    if (!finite_all(&fov_deg, 1)) return AXC_E_NONFINITE_PARAM;
    const float limit = (kind == AXC_VIEW_PERSPECTIVE) ? 180.0f : 360.0f;
    if (!(fov_deg > 0.0f) || (kind == AXC_VIEW_PERSPECTIVE ? !(fov_deg < limit) : !(fov_deg <= limit)))
        return AXC_E_BAD_VIEW;
    const float fov = fov_deg * (PI_F / 180.0f), w = (float)width;
    float f;
    if (kind == AXC_VIEW_PERSPECTIVE) {
        const float h = 0.5f * fov; /* tan as sin / cos: only sinf, cosf in the core */
        f = 0.5f * w * cosf(h) / sinf(h);
    } else {
        f = w / fov;
    }
    if (!(f > 0.0f) || !finite_all(&f, 1)) return AXC_E_BAD_VIEW; /* fov near 0 */
    view->kind = kind;
    view->width = width;
    view->height = height;
    view->focal[0] = view->focal[1] = f;
    view->centre[0] = 0.5f * (w - 1.0f);
    view->centre[1] = 0.5f * ((float)height - 1.0f);
    view->rotation[0] = view->rotation[4] = view->rotation[8] = 1.0f;
    view->depth_kind = AXC_DEPTH_INFINITY;
    return AXC_OK;
}

int axc__view_direction(const axc_view *view, float x, float y, float e[3])
{
    const float a = (x - view->centre[0]) / view->focal[0];
    const float b = (y - view->centre[1]) / view->focal[1];
    switch (view->kind) {
    case AXC_VIEW_PERSPECTIVE:
        e[0] = a;
        e[1] = b;
        e[2] = 1.0f;
        return AXC_OK;
    case AXC_VIEW_EQUIRECT: {
        if (!(fabsf(b) <= HALF_PI_F)) return AXC_E_OUT_OF_FOV;
        const float cl = cosf(b);
        e[0] = sinf(a) * cl;
        e[1] = sinf(b);
        e[2] = cosf(a) * cl;
        return AXC_OK;
    }
    case AXC_VIEW_CYLINDRICAL:
        e[0] = sinf(a);
        e[1] = b;
        e[2] = cosf(a);
        return AXC_OK;
    default: { /* AXC_VIEW_FISHEYE, equidistant */
        const float theta = sqrtf(a * a + b * b);
        if (!(theta <= PI_F)) return AXC_E_OUT_OF_FOV;
        if (theta == 0.0f) {
            e[0] = e[1] = 0.0f;
            e[2] = 1.0f;
            return AXC_OK;
        }
        const float s = sinf(theta) / theta;
        e[0] = a * s;
        e[1] = b * s;
        e[2] = cosf(theta);
        return AXC_OK;
    }
    }
}

int axc__view_project(const axc_model *model, const axc_view *view, const float d[3],
                      float e_z, float source_pixel[2])
{
    float s; /* the scene point is d s */
    int err;
    if (view->depth_kind == AXC_DEPTH_PLANE) {
        if (!(e_z > 0.0f)) return AXC_E_OUT_OF_FOV; /* parallel to or behind the plane */
        s = view->depth / e_z;
    } else if (view->depth_kind == AXC_DEPTH_SPHERE) {
        s = view->depth / sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    } else { /* at infinity: the direction itself */
        err = axc_project_direction(model, d, source_pixel, NULL);
        return err == AXC_OK ? AXC_OK : AXC_E_OUT_OF_FOV;
    }
    const float p[3] = {d[0] * s, d[1] * s, d[2] * s};
    err = axc_project(model, p, source_pixel, NULL);
    /* Degenerate or overflowing scene points are not seen either. */
    return err == AXC_OK ? AXC_OK : AXC_E_OUT_OF_FOV;
}

int axc__view_source(const axc_model *model, const axc_view *view, float x, float y,
                     float source_pixel[2])
{
    float e[3], d[3];
    int err = axc__view_direction(view, x, y, e);
    if (err) return err;
    const float *R = view->rotation;
    d[0] = R[0] * e[0] + R[1] * e[1] + R[2] * e[2];
    d[1] = R[3] * e[0] + R[4] * e[1] + R[5] * e[2];
    d[2] = R[6] * e[0] + R[7] * e[1] + R[8] * e[2];
    return axc__view_project(model, view, d, e[2], source_pixel);
}

int axc_view_source_pixel(const axc_model *model, const axc_view *view,
                          const float view_pixel[2], float source_pixel[2])
{
    if (!model || !view || !view_pixel || !source_pixel || !(model->rho_valid > 0.0f))
        return AXC_E_ARGUMENT;
    int err = axc_view_check(view);
    if (err) return err;
    if (!finite_all(view_pixel, 2)) return AXC_E_NONFINITE_INPUT;
    float out[2];
    err = axc__view_source(model, view, view_pixel[0], view_pixel[1], out);
    if (err) return err;
    source_pixel[0] = out[0];
    source_pixel[1] = out[1];
    return AXC_OK;
}
