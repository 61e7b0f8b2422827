/* Import of OCamCalib's calib_results.txt (Scaramuzza's toolbox, v3 format).
 *
 * OCamCalib: [row; col] = [c d; e 1] [xp; yp] + [xc; yc], ray (xp, yp, ss(rho))
 * with ss(0) < 0, i.e. its frame is (down, right, backward). In Axcam's frame
 * (right, down, forward) the same ray is (x, y, f) = (yp, xp, -ss), so
 *     u = col = x + e y + yc,   v = row = d x + c y + xc,   f(rho) = -ss(rho)
 * exactly: stretch [1 e; d c], centre (yc, xc). The inverse polynomial is
 * not needed: projection solves the forward model. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "axcam.h"

/* Next number in text, skipping whitespace and '#' comment lines. */
static int next_number(const char **s, const char *end, double *out)
{
    char tmp[64];
    for (;;) {
        while (*s < end && (**s == ' ' || **s == '\t' || **s == '\r' || **s == '\n')) ++*s;
        if (*s < end && **s == '#') {
            while (*s < end && **s != '\n') ++*s;
            continue;
        }
        break;
    }
    size_t n = 0;
    while (*s + n < end && n < sizeof tmp - 1 && strchr("+-.0123456789eE", (*s)[n])) ++n;
    if (n == 0 || n == sizeof tmp - 1) return 0;
    memcpy(tmp, *s, n);
    tmp[n] = '\0';
    char *stop;
    *out = strtod(tmp, &stop);
    if (stop != tmp + n || !isfinite(*out)) return 0;
    *s += n;
    return 1;
}

int axc_params_from_ocamcalib(axc_params *params, const char *text, size_t size)
{
    double ss[AXC_POLY_MAX_DEGREE + 1], v, xc, yc, c, d, e, h, w;
    const char *s = text, *end = text + size;
    if (!params || !text) return AXC_E_ARGUMENT;

    if (!next_number(&s, end, &v) || v < 1 || v > AXC_POLY_MAX_DEGREE + 1 || v != floor(v))
        return AXC_E_BAD_RADIAL;
    const int n_ss = (int)v;
    for (int i = 0; i < n_ss; ++i)
        if (!next_number(&s, end, &ss[i])) return AXC_E_BAD_RADIAL;
    if (!next_number(&s, end, &v) || v < 0 || v > 1000 || v != floor(v)) return AXC_E_BAD_RADIAL;
    for (int i = 0, n_inv = (int)v; i < n_inv; ++i)
        if (!next_number(&s, end, &h)) return AXC_E_BAD_RADIAL;
    if (!next_number(&s, end, &xc) || !next_number(&s, end, &yc)) return AXC_E_BAD_SENSOR;
    if (!next_number(&s, end, &c) || !next_number(&s, end, &d) || !next_number(&s, end, &e))
        return AXC_E_BAD_SENSOR;
    if (!next_number(&s, end, &h) || !next_number(&s, end, &w) || h != floor(h) ||
        w != floor(w) || h < 1 || w < 1 || h > AXC_MAX_IMAGE_SIZE || w > AXC_MAX_IMAGE_SIZE)
        return AXC_E_BAD_IMAGE_SIZE;

    axc_params p;
    axc_params_defaults(&p, (uint32_t)w, (uint32_t)h, yc, xc);
    p.sensor_kind = AXC_SENSOR_AFFINE;
    p.stretch[0] = 1.0;
    p.stretch[1] = e;
    p.stretch[2] = d;
    p.stretch[3] = c;
    /* Image circle unknown: take the farthest image corner, in the ideal plane. */
    const double det = c - d * e;
    if (!(fabs(det) > 1e-9)) return AXC_E_BAD_SENSOR;
    double r_max = 0.0;
    for (int k = 0; k < 4; ++k) {
        const double du = ((k & 1) ? w - 0.5 : -0.5) - yc, dv = ((k & 2) ? h - 0.5 : -0.5) - xc;
        const double x = (c * du - e * dv) / det, y = (dv - d * du) / det;
        r_max = fmax(r_max, sqrt(x * x + y * y));
    }
    p.rho_max = r_max;
    p.rho_ref = r_max;
    double scale = 1.0;
    for (int k = 0; k < n_ss; ++k, scale *= r_max) {
        if (ss[k] == 0.0) continue;
        p.distortion.power_mask |= 1u << k;
        p.distortion.value[k] = -ss[k] * scale;
    }
    axc_model check;
    int err = axc_model_init(&check, &p);
    if (err) return err;
    *params = p;
    return AXC_OK;
}
