/* Rigs: a camera's pose in the rig frame (camera -> rig, X_rig = R X + t),
   rays and points in that frame, and the closest point of several rays
   (docs/rig.md). Float only, no heap. */
#include <math.h>
#include <string.h>
#include "internal.h"

/* R R^T = I and det R = +1, to this (a rotation rounded from float64 to
   float is exact to about 1e-7). */
#define POSE_TOLERANCE 1e-6f

int axc__init_pose(axc_model *m, const axc_params *p)
{
    m->rotation[0] = m->rotation[4] = m->rotation[8] = 1.0f;
    if (p->has_pose == 0) return AXC_OK;
    if (p->has_pose != 1) return AXC_E_BAD_POSE;
    for (int i = 0; i < 9; ++i) {
        const int err = axc__f64_to_f32(p->pose.rotation[i], &m->rotation[i]);
        if (err) return err;
    }
    for (int i = 0; i < 3; ++i) {
        const int err = axc__f64_to_f32(p->pose.translation[i], &m->translation[i]);
        if (err) return err;
    }
    if (!axc__is_rotation(m->rotation, POSE_TOLERANCE)) return AXC_E_BAD_POSE;
    const float *t = m->translation;
    if (!(t[0] * t[0] + t[1] * t[1] + t[2] * t[2] <= AXC_MAX_SHIFT * AXC_MAX_SHIFT))
        return AXC_E_BAD_POSE;
    m->has_pose = 1;
    m->rig_index = p->rig_index;
    return AXC_OK;
}

int axc_project_rig(const axc_model *model, const float point[3], float pixel[2],
                    float jacobian[6])
{
    if (!model || !point || !pixel) return AXC_E_ARGUMENT;
    const float *R = model->rotation, *t = model->translation;
    const float q[3] = {point[0] - t[0], point[1] - t[1], point[2] - t[2]};
    float camera[3], jc[6];
    for (int i = 0; i < 3; ++i) /* R^T q */
        camera[i] = R[i] * q[0] + R[3 + i] * q[1] + R[6 + i] * q[2];
    const int err = axc_project(model, camera, pixel, jacobian ? jc : NULL);
    if (err || !jacobian) return err;
    /* d pixel / d X_rig = (d pixel / d X_camera) R^T */
    for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 3; ++c)
            jacobian[3 * r + c] = jc[3 * r] * R[3 * c] + jc[3 * r + 1] * R[3 * c + 1] +
                                  jc[3 * r + 2] * R[3 * c + 2];
    return AXC_OK;
}

int axc_unproject_rig(const axc_model *model, const float pixel[2], float origin[3],
                      float direction[3])
{
    if (!model || !pixel || !direction) return AXC_E_ARGUMENT;
    float o[3], d[3];
    const int err = axc_unproject(model, pixel, o, d);
    if (err) return err;
    const float *R = model->rotation, *t = model->translation;
    for (int i = 0; i < 3; ++i) {
        direction[i] = R[3 * i] * d[0] + R[3 * i + 1] * d[1] + R[3 * i + 2] * d[2];
        if (origin) origin[i] = R[3 * i] * o[0] + R[3 * i + 1] * o[1] + R[3 * i + 2] * o[2] + t[i];
    }
    return AXC_OK;
}

static int finite3(const float v[3])
{
    const float s = (v[0] - v[0]) + (v[1] - v[1]) + (v[2] - v[2]);
    return s == 0.0f;
}

/* Unit direction of ray i; 0 if it has no length. */
static int unit(const float d[3], float u[3])
{
    const float n2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    if (!(n2 > 0.0f) || !(n2 < 3e38f)) return 0;
    const float inv = 1.0f / sqrtf(n2);
    for (int k = 0; k < 3; ++k) u[k] = d[k] * inv;
    return 1;
}

/* An orthonormal basis (e1, e2, m) with m unit (Duff et al., "Building an
   Orthonormal Basis, Revisited", 2017): no branch but the sign, no sqrt. */
static void basis(const float m[3], float e1[3], float e2[3])
{
    const float sign = m[2] >= 0.0f ? 1.0f : -1.0f;
    const float a = -1.0f / (sign + m[2]), b = m[0] * m[1] * a;
    e1[0] = 1.0f + sign * m[0] * m[0] * a;
    e1[1] = sign * b;
    e1[2] = -sign * m[0];
    e2[0] = b;
    e2[1] = sign + m[1] * m[1] * a;
    e2[2] = -m[1];
}

static float dot3(const float a[3], const float b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* The normal equations of the squared distances to the lines, A x = b with
   A = sum (I - u u^T), b = sum (I - u u^T)(o - c), about the origins' mean c
   (short baselines keep their digits), in the frame whose z is the rays'
   mean direction. There the small eigenvalue of A (about sin^2 of the
   angle between the rays) sits on the diagonal, and 1 - u_k^2 is summed as
   the other two squares: no cancellation, so float keeps the depth along
   nearly parallel rays. frame: e1, e2, m (rows). */
static int normal_equations(const float (*o)[3], const float (*d)[3], size_t n,
                            const float c[3], float frame[9], float A[6], float b[3])
{
    float m[3] = {0.0f, 0.0f, 0.0f}, u[3];
    for (size_t i = 0; i < n; ++i) {
        if (!unit(d[i], u)) return AXC_E_DEGENERATE;
        for (int k = 0; k < 3; ++k) m[k] += u[k];
    }
    if (!unit(m, frame + 6)) unit(d[0], frame + 6); /* opposite rays: any axis */
    basis(frame + 6, frame, frame + 3);
    memset(A, 0, 6 * sizeof *A);
    memset(b, 0, 3 * sizeof *b);
    for (size_t i = 0; i < n; ++i) {
        unit(d[i], u);
        const float q0[3] = {o[i][0] - c[0], o[i][1] - c[1], o[i][2] - c[2]};
        const float v[3] = {dot3(frame, u), dot3(frame + 3, u), dot3(frame + 6, u)};
        const float q[3] = {dot3(frame, q0), dot3(frame + 3, q0), dot3(frame + 6, q0)};
        const float vq = dot3(v, q);
        /* A: xx xy xz yy yz zz */
        A[0] += v[1] * v[1] + v[2] * v[2]; A[1] -= v[0] * v[1]; A[2] -= v[0] * v[2];
        A[3] += v[0] * v[0] + v[2] * v[2]; A[4] -= v[1] * v[2]; A[5] += v[0] * v[0] + v[1] * v[1];
        for (int k = 0; k < 3; ++k) b[k] += q[k] - v[k] * vq;
    }
    return AXC_OK;
}

/* A x = b by the adjugate; A is symmetric positive semi-definite, singular
   when every line is parallel (det A = 2 sin^2 of the angle for two). 0 if
   it is (nearly) singular. */
static int solve_normal_equations(const float A[6], const float b[3], float x[3])
{
    const float c00 = A[3] * A[5] - A[4] * A[4], c01 = A[2] * A[4] - A[1] * A[5],
                c02 = A[1] * A[4] - A[2] * A[3], c11 = A[0] * A[5] - A[2] * A[2],
                c12 = A[1] * A[2] - A[0] * A[4], c22 = A[0] * A[3] - A[1] * A[1];
    const float det = A[0] * c00 + A[1] * c01 + A[2] * c02;
    const float scale = (A[0] + A[3] + A[5]) / 3.0f;
    if (!(det > 1e-6f * scale * scale * scale)) return 0;
    x[0] = (c00 * b[0] + c01 * b[1] + c02 * b[2]) / det;
    x[1] = (c01 * b[0] + c11 * b[1] + c12 * b[2]) / det;
    x[2] = (c02 * b[0] + c12 * b[1] + c22 * b[2]) / det;
    return 1;
}

static uint32_t triangulation_flags(const float (*o)[3], const float (*d)[3], size_t n,
                                    const float p[3])
{
    uint32_t flags = AXC_TRIANGULATION_NEAR_PARALLEL;
    for (size_t i = 0; i < n; ++i) {
        float u[3], w[3];
        unit(d[i], u);
        const float s = u[0] * (p[0] - o[i][0]) + u[1] * (p[1] - o[i][1]) + u[2] * (p[2] - o[i][2]);
        if (s < 0.0f) flags |= AXC_TRIANGULATION_BEHIND;
        for (size_t j = i + 1; j < n; ++j) {
            unit(d[j], w);
            const float x = u[1] * w[2] - u[2] * w[1], y = u[2] * w[0] - u[0] * w[2],
                        z = u[0] * w[1] - u[1] * w[0];
            if (x * x + y * y + z * z >= AXC_TRIANGULATION_MIN_ANGLE_SIN * AXC_TRIANGULATION_MIN_ANGLE_SIN)
                flags &= ~AXC_TRIANGULATION_NEAR_PARALLEL;
        }
    }
    return flags;
}

int axc_triangulate(const float origins[][3], const float directions[][3], size_t count,
                    float point[3], uint32_t *flags)
{
    if (!origins || !directions || !point || count < 2) return AXC_E_ARGUMENT;
    float c[3] = {0.0f, 0.0f, 0.0f}, A[6], b[3];
    for (size_t i = 0; i < count; ++i) {
        if (!finite3(origins[i]) || !finite3(directions[i])) return AXC_E_NONFINITE_INPUT;
        for (int k = 0; k < 3; ++k) c[k] += origins[i][k] / (float)count;
    }
    float frame[9], x[3], p[3];
    const int err = normal_equations(origins, directions, count, c, frame, A, b);
    if (err) return err;
    if (!solve_normal_equations(A, b, x)) return AXC_E_DEGENERATE;
    for (int k = 0; k < 3; ++k) /* back from the frame: c + x^T frame */
        p[k] = c[k] + x[0] * frame[k] + x[1] * frame[3 + k] + x[2] * frame[6 + k];
    if (!finite3(p)) return AXC_E_RESULT_RANGE;
    memcpy(point, p, sizeof p);
    if (flags) *flags = triangulation_flags(origins, directions, count, p);
    return AXC_OK;
}
