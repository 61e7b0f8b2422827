#include <math.h>
#include <string.h>
#include "support/reference.h"

static double catmull_rom(const axc_radial_params *r, double rho, double *deriv)
{
    const int n = r->count;
    const double h = r->table_rho_max / (n - 1);
    double x = rho / h;
    int i = (int)floor(x);
    if (i > n - 2) i = n - 2;
    if (i < 0) i = 0;
    double u = x - i;
    /* samples extended: y[-1] = y[1] (even), y[n] = 2 y[n-1] - y[n-2] */
    double p0 = i == 0 ? r->value[1] : r->value[i - 1];
    double p1 = r->value[i], p2 = r->value[i + 1];
    double p3 = i + 2 < n ? r->value[i + 2] : 2 * p2 - p1;
    /* Catmull-Rom as the standard cubic in u */
    double a = -0.5 * p0 + 1.5 * p1 - 1.5 * p2 + 0.5 * p3;
    double b = p0 - 2.5 * p1 + 2.0 * p2 - 0.5 * p3;
    double c = -0.5 * p0 + 0.5 * p2;
    double d = p1;
    if (deriv) *deriv = (3 * a * u * u + 2 * b * u + c) / h;
    return ((a * u + b) * u + c) * u + d;
}

double ref_radial(const axc_radial_params *r, double rho_ref, double rho, double *deriv)
{
    double v = 0, dv = 0;
    if (r->kind == AXC_RADIAL_POLY) {
        /* power by power in the raw radius (not Horner, not normalised) */
        double ref_k = 1, rho_k = 1, rho_km1 = 0; /* rho_ref^k, rho^k, rho^(k-1) */
        for (int k = 0; k <= AXC_POLY_MAX_DEGREE; ++k) {
            if ((r->power_mask >> k) & 1u) {
                const double ck = r->value[k] / ref_k; /* raw-radius coefficient */
                v += ck * rho_k;
                dv += k * ck * rho_km1;
            }
            ref_k *= rho_ref;
            rho_km1 = rho_k;
            rho_k *= rho;
        }
    } else if (r->kind == AXC_RADIAL_TABLE) {
        v = catmull_rom(r, rho, &dv);
    }
    if (deriv) *deriv = dv;
    return v;
}

double ref_f(const ref_model *m, double rho, double *deriv)
{
    return ref_radial(&m->p.distortion, m->p.rho_ref, rho, deriv);
}

double ref_g(const ref_model *m, double rho, double *deriv)
{
    return ref_radial(&m->p.viewpoint_shift, m->p.rho_ref, rho, deriv);
}

static void inverse3(const double a[9], double out[9])
{
    const double c00 = a[4] * a[8] - a[5] * a[7], c01 = a[5] * a[6] - a[3] * a[8],
                 c02 = a[3] * a[7] - a[4] * a[6];
    const double det = a[0] * c00 + a[1] * c01 + a[2] * c02;
    out[0] = c00 / det;
    out[1] = (a[2] * a[7] - a[1] * a[8]) / det;
    out[2] = (a[1] * a[5] - a[2] * a[4]) / det;
    out[3] = c01 / det;
    out[4] = (a[0] * a[8] - a[2] * a[6]) / det;
    out[5] = (a[2] * a[3] - a[0] * a[5]) / det;
    out[6] = c02 / det;
    out[7] = (a[1] * a[6] - a[0] * a[7]) / det;
    out[8] = (a[0] * a[4] - a[1] * a[3]) / det;
}

static double angle_growth(const ref_model *m, double rho)
{
    double d;
    const double f = ref_f(m, rho, &d);
    return f - rho * d;
}

int ref_init(ref_model *m, const axc_params *p)
{
    memset(m, 0, sizeof *m);
    m->p = *p;
    /* H = T(centre) [[S, 0], [q^T, 1]] */
    const double *S = p->stretch, *q = p->projective, *c = p->centre;
    const double H[9] = {S[0] + c[0] * q[0], S[1] + c[0] * q[1], c[0],
                         S[2] + c[1] * q[0], S[3] + c[1] * q[1], c[1],
                         q[0], q[1], 1.0};
    memcpy(m->H, H, sizeof H);
    inverse3(m->H, m->H_inv);
    double limit = p->rho_max;
    if (p->distortion.kind == AXC_RADIAL_TABLE) limit = fmin(limit, p->distortion.table_rho_max);
    if (p->viewpoint_shift.kind == AXC_RADIAL_TABLE)
        limit = fmin(limit, p->viewpoint_shift.table_rho_max);
    m->rho_valid = limit;
    const int steps = 20000;
    for (int j = 1; j <= steps; ++j) {
        double rho = limit * j / steps;
        if (angle_growth(m, rho) <= 0) {
            double lo = limit * (j - 1) / steps, hi = rho;
            for (int i = 0; i < 100; ++i) {
                double mid = 0.5 * (lo + hi);
                if (angle_growth(m, mid) > 0) lo = mid; else hi = mid;
            }
            m->rho_valid = lo;
            break;
        }
    }
    return 0;
}

static void apply_h(const double H[9], const double in[2], double out[2])
{
    const double w = H[6] * in[0] + H[7] * in[1] + H[8];
    out[0] = (H[0] * in[0] + H[1] * in[1] + H[2]) / w;
    out[1] = (H[3] * in[0] + H[4] * in[1] + H[5]) / w;
}

void ref_ideal_to_pixel(const ref_model *m, const double xy[2], double uv[2]) { apply_h(m->H, xy, uv); }
void ref_pixel_to_ideal(const ref_model *m, const double uv[2], double xy[2]) { apply_h(m->H_inv, uv, xy); }

int ref_project(const ref_model *m, const double P[3], int direction, double uv[2])
{
    const double R = hypot(P[0], P[1]), Z = P[2];
    const int shift = !direction;
    double rho;
    if (R == 0.0) {
        const double depth = Z - (shift ? ref_g(m, 0, 0) : 0);
        if (depth == 0) return -2;
        if (depth < 0) return -1;
        const double xy[2] = {0, 0};
        ref_ideal_to_pixel(m, xy, uv);
        return 0;
    }
#define G(r) (R * ref_f(m, (r), 0) - (Z - (shift ? ref_g(m, (r), 0) : 0.0)) * (r))
    double lo = 0, hi = m->rho_valid;
    if (G(hi) > 0) return -1;
    for (int i = 0; i < 200 && hi - lo > 1e-13 * m->rho_valid; ++i) {
        const double mid = 0.5 * (lo + hi);
        if (G(mid) > 0) lo = mid; else hi = mid;
    }
#undef G
    rho = 0.5 * (lo + hi);
    const double xy[2] = {rho / R * P[0], rho / R * P[1]};
    ref_ideal_to_pixel(m, xy, uv);
    return 0;
}

int ref_unproject(const ref_model *m, const double uv[2], double origin[3], double dir[3])
{
    double xy[2];
    ref_pixel_to_ideal(m, uv, xy);
    const double rho = hypot(xy[0], xy[1]);
    if (rho > m->rho_valid) return -1;
    const double f = ref_f(m, rho, 0);
    const double n = sqrt(xy[0] * xy[0] + xy[1] * xy[1] + f * f);
    dir[0] = xy[0] / n;
    dir[1] = xy[1] / n;
    dir[2] = f / n;
    origin[0] = origin[1] = 0;
    origin[2] = ref_g(m, rho, 0);
    return 0;
}
