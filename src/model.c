/* axc_model_init: check the exact parameters, derive the float model: inverse
   stretch, valid radius (first turning point of the incidence angle) and the
   starting-guess table that makes projection converge in two Newton steps. */
#include <math.h>
#include <string.h>
#include "internal.h"

#define VALID_RADIUS_SCAN_STEPS 256
#define VALID_RADIUS_BISECTIONS 32
#define CURVATURE_SAMPLES 512
#define CURVATURE_MARGIN 1.25f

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

static int convert(const double *in, float *out, int n)
{
    for (int i = 0; i < n; ++i) {
        int err = axc__f64_to_f32(in[i], &out[i]);
        if (err) return err;
    }
    return AXC_OK;
}

static int init_radial(axc_radial *r, const axc_radial_params *p, float rho_ref,
                       int allow_zero)
{
    float c[AXC_RADIAL_MAX_VALUES];
    memset(r, 0, sizeof *r);
    r->kind = p->kind;
    if (p->reserved != 0) return AXC_E_BAD_RADIAL;
    if (p->kind == AXC_RADIAL_ZERO) {
        for (int i = 0; i < AXC_RADIAL_MAX_VALUES; ++i)
            if (!axc__f64_is_zero(p->value[i])) return AXC_E_BAD_RADIAL;
        return allow_zero ? AXC_OK : AXC_E_BAD_RADIAL;
    }
    if (p->kind == AXC_RADIAL_POLY) {
        const uint32_t mask = p->power_mask;
        if (mask == 0u || (mask >> (AXC_POLY_MAX_DEGREE + 1)) != 0u) return AXC_E_BAD_RADIAL;
        int degree = 0, even_only = 1;
        for (int k = 0; k < AXC_RADIAL_MAX_VALUES; ++k) {
            const int present = k <= AXC_POLY_MAX_DEGREE && ((mask >> k) & 1u);
            if (!present && !axc__f64_is_zero(p->value[k])) return AXC_E_BAD_RADIAL;
            if (present) {
                degree = k;
                if (k & 1) even_only = 0;
            }
        }
        int err = convert(p->value, c, degree + 1);
        if (err) return err;
        r->even_only = even_only;
        r->count = even_only ? degree / 2 + 1 : degree + 1;
        for (int i = 0; i < r->count; ++i) r->value[i] = c[even_only ? 2 * i : i];
        r->scale = 1.0f / rho_ref;
        return AXC_OK;
    }
    if (p->kind == AXC_RADIAL_TABLE) {
        float span;
        if (p->count < 2 || p->count > AXC_TABLE_MAX_SAMPLES) return AXC_E_BAD_RADIAL;
        int err = axc__f64_to_f32(p->table_rho_max, &span);
        if (!err) err = convert(p->value, r->value, p->count);
        if (err) return err;
        for (int i = p->count; i < AXC_RADIAL_MAX_VALUES; ++i)
            if (!axc__f64_is_zero(p->value[i])) return AXC_E_BAD_RADIAL;
        if (!(span > 0.0f)) return AXC_E_BAD_RADIAL;
        r->count = p->count;
        r->scale = (float)(p->count - 1) / span;
        if (!(r->scale > 0.0f && r->scale < 3.0e38f)) return AXC_E_BAD_RADIAL;
        return AXC_OK;
    }
    return AXC_E_BAD_RADIAL;
}

/* Largest rho of the tabulated domain of r (or `limit` for polynomials). */
static float radial_domain(const axc_radial *r, float limit)
{
    if (r->kind != AXC_RADIAL_TABLE) return limit;
    const float span = (float)(r->count - 1) / r->scale;
    return span < limit ? span : limit;
}

/* d/drho atan2(rho, f) has the sign of f - rho f'. */
static float angle_growth(const axc_radial *f, float rho)
{
    float df;
    const float v = axc__radial_eval(f, rho, &df, 0);
    return v - rho * df;
}

static float find_valid_radius(const axc_radial *f, float limit)
{
    float prev = 0.0f;
    for (int j = 1; j <= VALID_RADIUS_SCAN_STEPS; ++j) {
        const float rho = limit * ((float)j / (float)VALID_RADIUS_SCAN_STEPS);
        if (!(angle_growth(f, rho) > 0.0f)) {
            float lo = prev, hi = rho; /* growth > 0 at lo, <= 0 at hi */
            for (int i = 0; i < VALID_RADIUS_BISECTIONS; ++i) {
                const float mid = 0.5f * (lo + hi);
                if (angle_growth(f, mid) > 0.0f) lo = mid;
                else hi = mid;
            }
            return lo;
        }
        prev = rho;
    }
    return limit;
}

/* Bounds on the second derivatives the projection solver needs (its stopping
   rule): max |f''| and max |2 g' + rho g''| on [0, rho_valid], sampled densely
   and widened by a margin (a table's second derivative is piecewise linear
   and jumps at the knots, so the samples just beside a knot see its extremes). */
static void find_curvatures(axc_model *m)
{
    float fmax = 0.0f, gmax = 0.0f;
    for (int j = 0; j <= CURVATURE_SAMPLES; ++j) {
        const float rho = m->rho_valid * ((float)j / (float)CURVATURE_SAMPLES);
        float d1, d2;
        axc__radial_eval(&m->distortion, rho, &d1, &d2);
        if (fabsf(d2) > fmax) fmax = fabsf(d2);
        axc__radial_eval(&m->viewpoint_shift, rho, &d1, &d2);
        const float gc = fabsf(2.0f * d1 + rho * d2);
        if (gc > gmax) gmax = gc;
    }
    m->distortion_curvature = CURVATURE_MARGIN * fmax;
    m->shift_curvature = CURVATURE_MARGIN * gmax;
}

static int init_sensor(axc_model *m, const axc_params *p)
{
    int err = convert(p->centre, m->centre, 2);
    if (!err) err = convert(p->stretch, m->stretch, 4);
    if (!err) err = convert(p->projective, m->projective, 2);
    if (err) return err;
    if (p->reserved != 0) return AXC_E_BAD_SENSOR;
    const float *S = m->stretch;
    const int no_projective = m->projective[0] == 0.0f && m->projective[1] == 0.0f;
    switch (p->sensor_kind) {
    case AXC_SENSOR_IDENTITY:
        if (!(S[0] == 1.0f && S[1] == 0.0f && S[2] == 0.0f && S[3] == 1.0f))
            return AXC_E_BAD_SENSOR;
        /* fall through */
    case AXC_SENSOR_AFFINE:
        if (!no_projective) return AXC_E_BAD_SENSOR;
        break;
    case AXC_SENSOR_HOMOGRAPHY: break;
    default: return AXC_E_BAD_SENSOR;
    }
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

int axc_model_init(axc_model *model, const axc_params *params)
{
    axc_model m;
    float rho_max;
    if (!model || !params) return AXC_E_ARGUMENT;
    memset(&m, 0, sizeof m);
    if (params->image_width < 1u || params->image_width > AXC_MAX_IMAGE_SIZE ||
        params->image_height < 1u || params->image_height > AXC_MAX_IMAGE_SIZE)
        return AXC_E_BAD_IMAGE_SIZE;
    m.image_width = params->image_width;
    m.image_height = params->image_height;

    int err = init_sensor(&m, params);
    if (!err) err = axc__f64_to_f32(params->rho_ref, &m.rho_ref);
    if (!err) err = axc__f64_to_f32(params->rho_max, &rho_max);
    if (err) return err;
    if (!(m.rho_ref > 0.0f && rho_max > 0.0f)) return AXC_E_BAD_RADIUS;
    err = init_radial(&m.distortion, &params->distortion, m.rho_ref, 0);
    if (!err) err = init_radial(&m.viewpoint_shift, &params->viewpoint_shift, m.rho_ref, 1);
    if (err) return err;

    if (!(axc__radial_eval(&m.distortion, 0.0f, 0, 0) > 0.0f)) return AXC_E_BAD_DISTORTION;
    m.central = 1;
    for (int i = 0; i < m.viewpoint_shift.count; ++i)
        if (m.viewpoint_shift.value[i] != 0.0f) m.central = 0;

    const float limit = radial_domain(&m.viewpoint_shift, radial_domain(&m.distortion, rho_max));
    m.rho_valid = find_valid_radius(&m.distortion, limit);
    if (!(m.rho_valid > 1e-3f * limit)) return AXC_E_BAD_RADIUS;
    m.valid_distortion = axc__radial_eval(&m.distortion, m.rho_valid, 0, 0);
    m.valid_shift = axc__radial_eval(&m.viewpoint_shift, m.rho_valid, 0, 0);
    m.axis_shift = axc__radial_eval(&m.viewpoint_shift, 0.0f, 0, 0);
    if (!(fabsf(m.valid_distortion) < 3e38f && fabsf(m.valid_shift) < 3e38f))
        return AXC_E_BAD_RADIUS;
    /* The homography must not reach its horizon (w = 0) inside the circle. */
    if (!(1.0f - (fabsf(m.projective[0]) + fabsf(m.projective[1])) * m.rho_valid > 0.25f))
        return AXC_E_BAD_SENSOR;

    find_curvatures(&m);

    /* Starting-guess table: central radius at uniform steps of the angle
       coordinate w (internal.h), from the axis to the valid radius. */
    const float w_max = axc__angle_coordinate(m.rho_valid, m.valid_distortion);
    m.guess_step = w_max / (float)(AXC_GUESS_SAMPLES - 1);
    m.guess_step_inverse = 1.0f / m.guess_step;
    m.guess_rho[0] = 0.0f;
    m.guess_rho[AXC_GUESS_SAMPLES - 1] = m.rho_valid;
    for (int i = 1; i < AXC_GUESS_SAMPLES - 1; ++i) {
        const float w = (float)i * m.guess_step;
        const float R = (w <= 1.0f) ? w : 2.0f - w;
        m.guess_rho[i] = axc__solve_radius(&m, R, 1.0f - w, 0, m.guess_rho[i - 1]);
    }
    *model = m;
    return AXC_OK;
}
