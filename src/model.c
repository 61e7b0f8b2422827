/* axc_model_init: check the exact parameters, derive the float model: inverse
   stretch, valid radius (first turning point of the incidence angle) and the
   curvature bounds and the starting-guess table that let projection stop
   after a single evaluation of f and g in most cases. */
#include <math.h>
#include <string.h>
#include "internal.h"

#define RADIUS_SCAN_STEPS 512
#define RADIUS_BISECTIONS 32
#define CURVATURE_MARGIN 1.5f

static int convert(const double *in, float *out, int n)
{
    for (int i = 0; i < n; ++i) {
        int err = axc__f64_to_f32(in[i], &out[i]);
        if (err) return err;
    }
    return AXC_OK;
}

/* Polynomial: dense coefficients up to the highest power in the mask (in t^2
   when the mask has even powers only). Table: the samples. Every value outside
   those must be zero, so that nothing in the parameters is silently ignored. */
static int init_radial(axc_radial *r, const axc_radial_params *p, float rho_ref)
{
    const uint32_t mask = p->power_mask;
    int32_t used = 0; /* value[0 .. used) may be non-zero */
    memset(r, 0, sizeof *r);
    r->kind = p->kind;
    if (p->reserved != 0) return AXC_E_BAD_RADIAL;
    if (p->kind == AXC_RADIAL_POLY) {
        if (mask == 0u || (mask >> (AXC_POLY_MAX_DEGREE + 1)) != 0u) return AXC_E_BAD_RADIAL;
        while (mask >> used) ++used;
        r->even_only = (mask & 0xAAAAAAAAu) == 0u;
        r->scale = 1.0f / rho_ref;
    } else if (p->kind == AXC_RADIAL_TABLE) {
        float span;
        if (p->count < 2 || p->count > AXC_TABLE_MAX_SAMPLES) return AXC_E_BAD_RADIAL;
        used = p->count;
        int err = axc__f64_to_f32(p->table_rho_max, &span);
        if (err) return err;
        r->scale = (float)(used - 1) / span;
        if (!(span > 0.0f && r->scale < 3.0e38f)) return AXC_E_BAD_RADIAL;
    } else if (p->kind != AXC_RADIAL_ZERO) {
        return AXC_E_BAD_RADIAL;
    }
    for (int32_t i = 0; i < AXC_RADIAL_MAX_VALUES; ++i) {
        const int present = i < used && (p->kind != AXC_RADIAL_POLY || ((mask >> i) & 1u));
        if (!present) {
            if (!axc__f64_is_zero(p->value[i])) return AXC_E_BAD_RADIAL;
            continue;
        }
        int err = axc__f64_to_f32(p->value[i], &r->value[r->even_only ? i / 2 : i]);
        if (err) return err;
    }
    r->count = r->even_only ? (used + 1) / 2 : used;
    return AXC_OK;
}

/* Largest rho of the tabulated domain of r (or `limit` for polynomials). */
static float radial_domain(const axc_radial *r, float limit)
{
    if (r->kind != AXC_RADIAL_TABLE) return limit;
    const float span = (float)(r->count - 1) / r->scale;
    return span < limit ? span : limit;
}

/* d/drho atan2(rho, f) has the sign of f - rho f'. */
static float angle_growth(const axc_radial *f, float rho, float *df)
{
    return axc__radial_eval(f, rho, df) - rho * *df;
}

/* One pass outwards over [0, limit]: the valid radius, where the incidence
   angle first stops growing (refined by bisection); up to it, bounds on
   |f''| and |2 g' + rho g''| for the projection solver's stopping rule, from
   difference quotients of the first derivatives, widened by a margin (a
   table's second derivative jumps at the knots); and the check that f and g
   stay within AXC_MAX_DISTORTION and AXC_MAX_SHIFT, so that no float in
   projection can overflow. */
static int scan_radius(axc_model *m, float limit)
{
    const float h = limit / (float)RADIUS_SCAN_STEPS;
    float fmax = 0.0f, gmax = 0.0f, df0, dg0, df1, dg1;
    axc__radial_eval(&m->distortion, 0.0f, &df0);
    axc__radial_eval(&m->viewpoint_shift, 0.0f, &dg0);
    m->rho_valid = limit;
    for (int j = 1; j <= RADIUS_SCAN_STEPS; ++j) {
        const float rho = h * (float)j;
        const float f = axc__radial_eval(&m->distortion, rho, &df1);
        const float g = axc__radial_eval(&m->viewpoint_shift, rho, &dg1);
        if (!(fabsf(f) <= AXC_MAX_DISTORTION)) return AXC_E_BAD_DISTORTION;
        if (!(fabsf(g) <= AXC_MAX_SHIFT)) return AXC_E_BAD_RADIAL;
        if (!(f - rho * df1 > 0.0f)) {
            float lo = rho - h, hi = rho; /* growth > 0 at lo, <= 0 at hi */
            for (int i = 0; i < RADIUS_BISECTIONS; ++i) {
                const float mid = 0.5f * (lo + hi);
                if (angle_growth(&m->distortion, mid, &df1) > 0.0f) lo = mid;
                else hi = mid;
            }
            m->rho_valid = lo;
            break;
        }
        const float fc = fabsf(df1 - df0) / h;
        const float gc = fabsf(2.0f * dg1 + rho * (dg1 - dg0) / h);
        if (fc > fmax) fmax = fc;
        if (gc > gmax) gmax = gc;
        df0 = df1;
        dg0 = dg1;
    }
    m->distortion_curvature = CURVATURE_MARGIN * fmax;
    m->shift_curvature = CURVATURE_MARGIN * gmax;
    return AXC_OK;
}

static int init_sensor(axc_model *m, const axc_params *p)
{
    int err = convert(p->centre, m->centre, 2);
    if (!err) err = convert(p->stretch, m->stretch, 4);
    if (!err) err = convert(p->projective, m->projective, 2);
    if (err) return err;
    const float *S = m->stretch;
    const int affine = m->projective[0] == 0.0f && m->projective[1] == 0.0f;
    const int identity = affine && S[0] == 1.0f && S[1] == 0.0f && S[2] == 0.0f && S[3] == 1.0f;
    if (p->reserved != 0 || p->sensor_kind < AXC_SENSOR_IDENTITY ||
        p->sensor_kind > AXC_SENSOR_HOMOGRAPHY ||
        (p->sensor_kind == AXC_SENSOR_IDENTITY && !identity) ||
        (p->sensor_kind == AXC_SENSOR_AFFINE && !affine))
        return AXC_E_BAD_SENSOR;
    /* A positive determinant keeps the camera frame right-handed. */
    const float det = S[0] * S[3] - S[1] * S[2];
    const float norm = fabsf(S[0]) + fabsf(S[1]) + fabsf(S[2]) + fabsf(S[3]);
    if (!(det > 1e-6f * norm * norm)) return AXC_E_BAD_SENSOR;
    const float inv = 1.0f / det;
    m->stretch_inverse[0] = S[3] * inv;
    m->stretch_inverse[1] = -S[1] * inv;
    m->stretch_inverse[2] = -S[2] * inv;
    m->stretch_inverse[3] = S[0] * inv;
    m->sensor_kind = p->sensor_kind;
    return AXC_OK;
}

/* Fills *m (zeroed by the caller) in place, so no second model sits on the
   stack of a small device. */
static int build_model(axc_model *m, const axc_params *params)
{
    float rho_max;
    if (params->image_width < 1u || params->image_width > AXC_MAX_IMAGE_SIZE ||
        params->image_height < 1u || params->image_height > AXC_MAX_IMAGE_SIZE)
        return AXC_E_BAD_IMAGE_SIZE;
    m->image_width = params->image_width;
    m->image_height = params->image_height;

    int err = init_sensor(m, params);
    if (!err) err = axc__init_pose(m, params);
    if (!err) err = axc__f64_to_f32(params->rho_ref, &m->rho_ref);
    if (!err) err = axc__f64_to_f32(params->rho_max, &rho_max);
    if (err) return err;
    if (!(m->rho_ref > 0.0f && rho_max > 0.0f && rho_max <= AXC_MAX_RADIUS))
        return AXC_E_BAD_RADIUS;
    if (params->distortion.kind == AXC_RADIAL_ZERO) return AXC_E_BAD_RADIAL;
    err = init_radial(&m->distortion, &params->distortion, m->rho_ref);
    if (!err) err = init_radial(&m->viewpoint_shift, &params->viewpoint_shift, m->rho_ref);
    if (err) return err;

    const float f0 = axc__radial_eval(&m->distortion, 0.0f, 0);
    if (!(f0 > 0.0f)) return AXC_E_BAD_DISTORTION;
    m->central = 1;
    for (int i = 0; i < m->viewpoint_shift.count; ++i)
        if (m->viewpoint_shift.value[i] != 0.0f) m->central = 0;

    const float limit = radial_domain(&m->viewpoint_shift, radial_domain(&m->distortion, rho_max));
    err = scan_radius(m, limit);
    if (err) return err;
    if (!(m->rho_valid >= 1.0f && m->rho_valid > 1e-3f * limit)) return AXC_E_BAD_RADIUS;
    /* theta ~ rho / f(0) near the axis: a tiny f(0) against the valid radius is
       no lens (and would overflow the solver's scales). */
    if (!(f0 >= 1e-3f * m->rho_valid)) return AXC_E_BAD_DISTORTION;
    m->valid_distortion = axc__radial_eval(&m->distortion, m->rho_valid, 0);
    m->valid_shift = axc__radial_eval(&m->viewpoint_shift, m->rho_valid, 0);
    m->axis_shift = axc__radial_eval(&m->viewpoint_shift, 0.0f, 0);
    if (!(fabsf(m->valid_distortion) < 3e38f && fabsf(m->valid_shift) < 3e38f))
        return AXC_E_BAD_RADIUS;
    /* The homography must not reach its horizon (w = 0) inside the circle. */
    if (!(1.0f - (fabsf(m->projective[0]) + fabsf(m->projective[1])) * m->rho_valid > 0.25f))
        return AXC_E_BAD_SENSOR;

    /* Starting-guess table: central radius at uniform steps of the angle
       coordinate w (internal.h), from the axis to the valid radius. */
    const float w_max = axc__angle_coordinate(m->rho_valid, m->valid_distortion);
    m->guess_step = w_max / (float)(AXC_GUESS_SAMPLES - 1);
    m->guess_step_inverse = 1.0f / m->guess_step;
    if (!(m->guess_step_inverse < 3e38f)) return AXC_E_BAD_RADIUS;
    m->guess_rho[0] = 0.0f;
    m->guess_rho[AXC_GUESS_SAMPLES - 1] = m->rho_valid;
    for (int i = 1; i < AXC_GUESS_SAMPLES - 1; ++i) {
        const float w = (float)i * m->guess_step;
        const float R = (w <= 1.0f) ? w : 2.0f - w;
        m->guess_rho[i] = axc__solve_radius(m, R, 1.0f - w, 0, m->guess_rho[i - 1]);
    }
    return AXC_OK;
}

int axc_model_init(axc_model *model, const axc_params *params)
{
    if (!model || !params) return AXC_E_ARGUMENT;
    memset(model, 0, sizeof *model);
    const int err = build_model(model, params);
    if (err) memset(model, 0, sizeof *model); /* never half a model */
    return err;
}
