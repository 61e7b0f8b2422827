/* Rigs: the RIG_POSE record, rays and points in the rig frame against the
 * double reference, and triangulation of rays with distinct origins. */
#include <math.h>
#include <string.h>
#include "support/test_util.h"
#include "support/fixtures.h"
#include "support/reference.h"

#define CAP 4096

/* Rotation from yaw (about y), pitch (about x), roll (about z), degrees. */
static void rotation(double yaw, double pitch, double roll, double R[9])
{
    const double a = yaw * M_PI / 180, b = pitch * M_PI / 180, c = roll * M_PI / 180;
    const double Y[9] = {cos(a), 0, sin(a), 0, 1, 0, -sin(a), 0, cos(a)};
    const double X[9] = {1, 0, 0, 0, cos(b), -sin(b), 0, sin(b), cos(b)};
    const double Z[9] = {cos(c), -sin(c), 0, sin(c), cos(c), 0, 0, 0, 1};
    double YX[9];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            YX[3 * i + j] = 0;
            for (int k = 0; k < 3; ++k) YX[3 * i + j] += Y[3 * i + k] * X[3 * k + j];
        }
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            R[3 * i + j] = 0;
            for (int k = 0; k < 3; ++k) R[3 * i + j] += YX[3 * i + k] * Z[3 * k + j];
        }
}

/* The non-central fixture placed in a rig: yawed 60 deg, pitched and rolled
   a little, 0.1 m out. */
static void posed_fixture(axc_params *p, double yaw)
{
    fixture_params(FIXTURE_NONCENTRAL185, p);
    p->has_pose = 1;
    p->rig_index = 3;
    rotation(yaw, 2.0, -1.5, p->pose.rotation);
    const double t[3] = {0.1 * sin(yaw * M_PI / 180), -0.02, 0.1 * cos(yaw * M_PI / 180)};
    memcpy(p->pose.translation, t, sizeof t);
}

static long find_record(const unsigned char *f, size_t size, unsigned type)
{
    for (size_t off = 16; off + 8 <= size - 4;) {
        const unsigned t = f[off] | f[off + 1] << 8;
        const uint32_t n = (uint32_t)f[off + 4] | (uint32_t)f[off + 5] << 8 |
                           (uint32_t)f[off + 6] << 16 | (uint32_t)f[off + 7] << 24;
        if (t == type) return (long)off;
        off += 8 + n;
    }
    return -1;
}

static void reseal(unsigned char *b, size_t size)
{
    const uint32_t crc = axc_crc32(0, b, size - 4);
    for (int i = 0; i < 4; ++i) b[size - 4 + i] = (unsigned char)(crc >> (8 * i));
}

static void test_pose_record(void **state)
{
    (void)state;
    axc_params p, q, plain;
    unsigned char file[CAP];
    size_t size = 0, plain_size = 0;
    posed_fixture(&p, 60.0);
    assert_ok(axc_params_encode(&p, file, sizeof file, &size));
    fixture_params(FIXTURE_NONCENTRAL185, &plain);
    assert_int_equal(axc_params_encoded_size(&plain) + 8 + 104, size);
    /* format 1.1; the record is type 6, optional, 104 bytes */
    assert_int_equal(file[10] | file[11] << 8, 1);
    const long r = find_record(file, size, 6);
    assert_true(r > 0);
    assert_int_equal(file[r + 2] | file[r + 3] << 8, 1);
    assert_int_equal(file[r + 4], 104);
    /* round trip, exact */
    assert_ok(axc_params_decode(&q, file, size));
    assert_int_equal(q.has_pose, 1);
    assert_int_equal(q.rig_index, 3);
    assert_memory_equal(&q.pose, &p.pose, sizeof p.pose);
    /* a file without a pose is format 1.0 and loads without one */
    unsigned char old[CAP];
    assert_ok(axc_params_encode(&plain, old, sizeof old, &plain_size));
    assert_int_equal(old[10] | old[11] << 8, 0);
    assert_true(find_record(old, plain_size, 6) < 0);
    assert_ok(axc_params_decode(&q, old, plain_size));
    assert_int_equal(q.has_pose, 0);
    /* a reader that does not know type 6 skips it because it is optional:
       the same record under an unknown type number still loads */
    unsigned char b[CAP];
    memcpy(b, file, size);
    b[r] = 77;
    reseal(b, size);
    assert_ok(axc_params_decode(&q, b, size));
    assert_int_equal(q.has_pose, 0);
    /* wrong length, reserved word, duplicate */
    memcpy(b, file, size);
    b[r + 12] = 1;
    reseal(b, size);
    assert_err(axc_params_decode(&q, b, size), AXC_E_BAD_RECORD);
    memcpy(b, file, size);
    b[r + 4] = 96;
    reseal(b, size);
    assert_err(axc_params_decode(&q, b, size), AXC_E_BAD_RECORD);
}

static void test_bad_poses(void **state)
{
    (void)state;
    axc_params p;
    axc_model m;
    unsigned char file[CAP];
    posed_fixture(&p, 30.0);
    assert_ok(axc_model_init(&m, &p));
    assert_int_equal(m.has_pose, 1);
    p.pose.rotation[0] *= 1.001; /* not orthonormal */
    assert_err(axc_model_init(&m, &p), AXC_E_BAD_POSE);
    assert_err(axc_params_encode(&p, file, sizeof file, NULL), AXC_E_BAD_POSE);
    posed_fixture(&p, 30.0);
    for (int i = 0; i < 3; ++i) p.pose.rotation[i] = -p.pose.rotation[i]; /* a reflection */
    assert_err(axc_model_init(&m, &p), AXC_E_BAD_POSE);
    posed_fixture(&p, 30.0);
    p.pose.translation[1] = 2e3;
    assert_err(axc_model_init(&m, &p), AXC_E_BAD_POSE);
    posed_fixture(&p, 30.0);
    p.has_pose = 2;
    assert_err(axc_model_init(&m, &p), AXC_E_BAD_POSE);
    posed_fixture(&p, 30.0);
    p.pose.rotation[4] = NAN;
    assert_err(axc_model_init(&m, &p), AXC_E_NONFINITE_PARAM);
    /* without a pose its fields are not looked at */
    posed_fixture(&p, 30.0);
    p.has_pose = 0;
    p.pose.rotation[4] = NAN;
    assert_ok(axc_model_init(&m, &p));
    assert_int_equal(m.has_pose, 0);
    assert_true(m.rotation[0] == 1.0f && m.rotation[4] == 1.0f && m.rotation[8] == 1.0f);
    assert_true(m.translation[0] == 0.0f && m.rotation[1] == 0.0f);
}

/* X_rig = R X + t and back, in double. */
static void to_rig(const axc_rig_pose *T, const double x[3], double out[3], int is_point)
{
    for (int i = 0; i < 3; ++i)
        out[i] = T->rotation[3 * i] * x[0] + T->rotation[3 * i + 1] * x[1] +
                 T->rotation[3 * i + 2] * x[2] + (is_point ? T->translation[i] : 0.0);
}

static void from_rig(const axc_rig_pose *T, const double x[3], double out[3])
{
    const double q[3] = {x[0] - T->translation[0], x[1] - T->translation[1], x[2] - T->translation[2]};
    for (int i = 0; i < 3; ++i)
        out[i] = T->rotation[i] * q[0] + T->rotation[3 + i] * q[1] + T->rotation[6 + i] * q[2];
}

static void test_rays_and_points_in_the_rig(void **state)
{
    (void)state;
    axc_params p;
    axc_model m;
    ref_model ref;
    posed_fixture(&p, 60.0);
    assert_ok(axc_model_init(&m, &p));
    ref_init(&ref, &p);
    double worst_origin = 0, worst_dir = 0, worst_px = 0, worst_jac = 0;
    long checked = 0;
    const int step = 4 * GRID_STEP_PX;
    for (int v = 0; v < (int)p.image_height; v += step)
        for (int u = 0; u < (int)p.image_width; u += step) {
            const float uvf[2] = {(float)u, (float)v};
            const double uv[2] = {u, v};
            double o[3], d[3], O[3], D[3];
            if (ref_unproject(&ref, uv, o, d) != 0) continue;
            float of[3], df[3];
            assert_ok(axc_unproject_rig(&m, uvf, of, df));
            to_rig(&p.pose, o, O, 1);
            to_rig(&p.pose, d, D, 0);
            for (int k = 0; k < 3; ++k) {
                worst_origin = fmax(worst_origin, fabs(O[k] - of[k]));
                worst_dir = fmax(worst_dir, fabs(D[k] - df[k]));
            }
            /* a point 0.4 m along the rig-frame ray projects back to the pixel */
            const float X[3] = {(float)(O[0] + 0.4 * D[0]), (float)(O[1] + 0.4 * D[1]), (float)(O[2] + 0.4 * D[2])};
            float px[2], J[6];
            assert_ok(axc_project_rig(&m, X, px, J));
            worst_px = fmax(worst_px, hypot(px[0] - u, px[1] - v));
            /* Jacobian against central differences of the reference */
            for (int c = 0; c < 3; ++c) {
                double Xp[3] = {X[0], X[1], X[2]}, Xm[3] = {X[0], X[1], X[2]}, cp[3], cm[3], up[2], um[2];
                const double h = 1e-5;
                Xp[c] += h;
                Xm[c] -= h;
                from_rig(&p.pose, Xp, cp);
                from_rig(&p.pose, Xm, cm);
                if (ref_project(&ref, cp, 0, up) || ref_project(&ref, cm, 0, um)) continue;
                for (int r = 0; r < 2; ++r) {
                    const double fd = (up[r] - um[r]) / (2 * h);
                    worst_jac = fmax(worst_jac, fabs(fd - J[3 * r + c]) / fmax(1.0, fabs(fd)));
                }
            }
            ++checked;
        }
    print_message("  rig rays: %ld pixels, origin %.2g m, direction %.2g, reprojection %.2g px, jacobian %.2g\n",
                  checked, worst_origin, worst_dir, worst_px, worst_jac);
    assert_true(checked > 100);
    assert_below(worst_origin, 1e-6);
    assert_below(worst_dir, 2e-6);
    assert_below(worst_px, 0.005);
    assert_below(worst_jac, 2e-3);
}

/* Without a pose the rig calls are the camera calls, bit for bit. */
static void test_no_pose_is_the_camera_frame(void **state)
{
    (void)state;
    axc_model m;
    assert_ok(fixture_model(FIXTURE_NONCENTRAL185, &m));
    const float X[3] = {0.2f, -0.1f, 0.5f}, uv[2] = {1500.5f, 700.25f};
    float a[2], b[2], ja[6], jb[6], oa[3], ob[3], da[3], db[3];
    assert_ok(axc_project(&m, X, a, ja));
    assert_ok(axc_project_rig(&m, X, b, jb));
    assert_memory_equal(a, b, sizeof a);
    assert_memory_equal(ja, jb, sizeof ja);
    assert_ok(axc_unproject(&m, uv, oa, da));
    assert_ok(axc_unproject_rig(&m, uv, ob, db));
    assert_memory_equal(oa, ob, sizeof oa);
    assert_memory_equal(da, db, sizeof da);
    const float far[3] = {0.0f, 0.0f, -1.0f}; /* straight behind */
    assert_err(axc_project_rig(&m, far, a, NULL), AXC_E_OUT_OF_FOV);
    const float bad[3] = {NAN, 0.0f, 1.0f};
    assert_err(axc_project_rig(&m, bad, a, NULL), AXC_E_NONFINITE_INPUT);
    assert_err(axc_project_rig(NULL, X, a, NULL), AXC_E_ARGUMENT);
    assert_err(axc_unproject_rig(&m, uv, ob, NULL), AXC_E_ARGUMENT);
}

static void test_triangulate(void **state)
{
    (void)state;
    const float P[3] = {0.3f, -0.2f, 1.1f};
    float o[4][3] = {{0, 0, 0}, {0.12f, 0, 0}, {0.05f, 0.08f, -0.01f}, {-0.1f, 0.02f, 0.03f}}, d[4][3];
    for (int i = 0; i < 4; ++i)
        for (int k = 0; k < 3; ++k) d[i][k] = (P[k] - o[i][k]) * (float)(i + 1); /* any length */
    float X[3];
    uint32_t flags = 99;
    for (size_t n = 2; n <= 4; ++n) {
        assert_ok(axc_triangulate((const float(*)[3])o, (const float(*)[3])d, n, X, &flags));
        assert_int_equal(flags, 0);
        for (int k = 0; k < 3; ++k) assert_below(fabs(X[k] - P[k]), 2e-6);
    }
    /* two skew lines: x axis at z = 0 and y axis at z = 1 -> (0, 0, 0.5) */
    const float so[2][3] = {{5, 0, 0}, {0, -3, 1}}, sd[2][3] = {{1, 0, 0}, {0, 1, 0}};
    assert_ok(axc_triangulate(so, sd, 2, X, NULL));
    assert_below(fabs(X[0]) + fabs(X[1]) + fabs(X[2] - 0.5f), 1e-6);
    /* 0.3 deg apart: a point, flagged near parallel */
    const float a = 0.3f * (float)M_PI / 180.0f;
    const float po[2][3] = {{0, 0, 0}, {0.01f, 0, 0}}, pd[2][3] = {{0, 0, 1}, {-sinf(a), 0, cosf(a)}};
    assert_ok(axc_triangulate(po, pd, 2, X, &flags));
    assert_true(flags & AXC_TRIANGULATION_NEAR_PARALLEL);
    assert_false(flags & AXC_TRIANGULATION_BEHIND);
    /* the point behind a ray */
    const float bo[2][3] = {{0, 0, 0}, {1, 0, 1}}, bd[2][3] = {{0, 0, -1}, {-1, 0, 0}};
    assert_ok(axc_triangulate(bo, bd, 2, X, &flags));
    assert_true(flags & AXC_TRIANGULATION_BEHIND);
    /* exactly parallel, zero direction, NaN, too few rays */
    const float qd[2][3] = {{0, 0, 1}, {0, 0, 2}};
    assert_err(axc_triangulate(po, qd, 2, X, NULL), AXC_E_DEGENERATE);
    const float zd[2][3] = {{0, 0, 1}, {0, 0, 0}};
    assert_err(axc_triangulate(po, zd, 2, X, NULL), AXC_E_DEGENERATE);
    const float nd[2][3] = {{0, 0, 1}, {0, NAN, 1}};
    assert_err(axc_triangulate(po, nd, 2, X, NULL), AXC_E_NONFINITE_INPUT);
    assert_err(axc_triangulate(po, pd, 1, X, NULL), AXC_E_ARGUMENT);
    assert_err(axc_triangulate(NULL, pd, 2, X, NULL), AXC_E_ARGUMENT);
}

/* A chart point seen by two posed non-central cameras: their rig-frame rays
   meet at it (to float precision), while rays from the camera centres would
   miss it by the viewpoint shift's parallax. */
static void test_two_cameras_triangulate_a_point(void **state)
{
    (void)state;
    axc_params pa, pb;
    axc_model ma, mb;
    posed_fixture(&pa, 0.0);
    posed_fixture(&pb, 70.0);
    assert_ok(axc_model_init(&ma, &pa));
    assert_ok(axc_model_init(&mb, &pb));
    double worst = 0;
    for (int i = 0; i < 20; ++i) {
        const float P[3] = {0.6f * sinf(0.6f + 0.03f * (float)i), -0.1f + 0.01f * (float)i,
                            0.6f * cosf(0.6f + 0.03f * (float)i)};
        float ua[2], ub[2], o[2][3], d[2][3], X[3];
        assert_ok(axc_project_rig(&ma, P, ua, NULL));
        assert_ok(axc_project_rig(&mb, P, ub, NULL));
        assert_ok(axc_unproject_rig(&ma, ua, o[0], d[0]));
        assert_ok(axc_unproject_rig(&mb, ub, o[1], d[1]));
        uint32_t flags;
        assert_ok(axc_triangulate((const float(*)[3])o, (const float(*)[3])d, 2, X, &flags));
        assert_int_equal(flags, 0);
        worst = fmax(worst, sqrt((X[0] - P[0]) * (X[0] - P[0]) + (X[1] - P[1]) * (X[1] - P[1]) +
                                 (X[2] - P[2]) * (X[2] - P[2])));
    }
    print_message("  two-camera triangulation: worst %.2g m\n", worst);
    assert_below(worst, 1e-5);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pose_record),
        cmocka_unit_test(test_bad_poses),
        cmocka_unit_test(test_rays_and_points_in_the_rig),
        cmocka_unit_test(test_no_pose_is_the_camera_frame),
        cmocka_unit_test(test_triangulate),
        cmocka_unit_test(test_two_cameras_triangulate_a_point),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
