/* Hosted helpers: atomic file writing and reading, OCamCalib import. */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include "support/test_util.h"
#include "support/fixtures.h"
#include "support/ocamcalib_reference.h"

static char dir[256];

static int setup(void **state)
{
    (void)state;
    strcpy(dir, "/tmp/axcam-test-XXXXXX");
    return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    DIR *d = opendir(dir);
    struct dirent *e;
    char path[512];
    while (d && (e = readdir(d))) {
        if (e->d_name[0] == '.') continue;
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        unlink(path);
    }
    if (d) closedir(d);
    return rmdir(dir);
}

static int count_files(void)
{
    int n = 0;
    DIR *d = opendir(dir);
    struct dirent *e;
    while (d && (e = readdir(d))) n += e->d_name[0] != '.';
    if (d) closedir(d);
    return n;
}

static void write_bytes(const char *path, const void *b, size_t n)
{
    FILE *fp = fopen(path, "wb");
    assert_non_null(fp);
    assert_int_equal(fwrite(b, 1, n, fp), n);
    fclose(fp);
}

static void test_write_read_round_trip(void **state)
{
    (void)state;
    char path[512];
    snprintf(path, sizeof path, "%s/cam.axc", dir);
    for (int w = 0; w < FIXTURE_COUNT; ++w) {
        axc_params p, q;
        fixture_params(w, &p);
        assert_ok(axc_params_write_file(&p, path)); /* replaces the previous one */
        assert_ok(axc_params_read_file(&q, path));
        assert_memory_equal(&p, &q, sizeof p);
        assert_int_equal(count_files(), 1);        /* no temporary left behind */
    }
}

static void test_write_failure_keeps_old_file(void **state)
{
    (void)state;
    char path[512], bad[512];
    axc_params p, q;
    snprintf(path, sizeof path, "%s/keep.axc", dir);
    fixture_params(FIXTURE_CENTRAL6, &p);
    assert_ok(axc_params_write_file(&p, path));
    /* invalid parameters: refused before anything touches the disk */
    axc_params broken = p;
    broken.rho_ref = NAN;
    assert_err(axc_params_write_file(&broken, path), AXC_E_NONFINITE_PARAM);
    assert_ok(axc_params_read_file(&q, path));
    assert_memory_equal(&p, &q, sizeof p);
    /* a folder that cannot exist: its parent is a file */
    snprintf(bad, sizeof bad, "%s/keep.axc/cam.axc", dir);
    assert_err(axc_params_write_file(&p, bad), AXC_E_IO);
    /* the target is a directory: rename fails, the temporary is removed */
    snprintf(bad, sizeof bad, "%s/sub", dir);
    assert_int_equal(mkdir(bad, 0700), 0);
    char inner[600];
    snprintf(inner, sizeof inner, "%s/x", bad);
    write_bytes(inner, "x", 1);
    const int before = count_files();
    assert_err(axc_params_write_file(&p, bad), AXC_E_IO);
    assert_int_equal(count_files(), before);
    unlink(inner);
    rmdir(bad);
}

static void test_read_errors(void **state)
{
    (void)state;
    char path[512];
    axc_params p;
    snprintf(path, sizeof path, "%s/nope.axc", dir);
    assert_err(axc_params_read_file(&p, path), AXC_E_IO);
    assert_err(axc_params_read_file(&p, NULL), AXC_E_ARGUMENT);
    /* a big file is refused without reading it all: a parameter file too
       long, or (a map file, a JSON text) not a parameter file at all */
    static unsigned char big[AXC_FILE_MAX_SIZE + 100];
    snprintf(path, sizeof path, "%s/big.axc", dir);
    write_bytes(path, big, sizeof big);
    assert_err(axc_params_read_file(&p, path), AXC_E_BAD_MAGIC);
    memcpy(big, "\x89" "AXC\r\n\x1a\n", 8);
    write_bytes(path, big, sizeof big);
    assert_err(axc_params_read_file(&p, path), AXC_E_OVERSIZED);
    /* a text file */
    snprintf(path, sizeof path, "%s/text.axc", dir);
    write_bytes(path, fixture_ocamcalib_text, strlen(fixture_ocamcalib_text));
    assert_err(axc_params_read_file(&p, path), AXC_E_BAD_MAGIC);
    /* a directory */
    assert_err(axc_params_read_file(&p, dir), AXC_E_IO);
}

static void test_ocamcalib_import(void **state)
{
    (void)state;
    axc_params p, fx;
    axc_model m;
    assert_ok(axc_params_from_ocamcalib(&p, fixture_ocamcalib_text, strlen(fixture_ocamcalib_text)));
    assert_ok(axc_model_init(&m, &p));
    fixture_params(FIXTURE_OCAMCALIB, &fx);
    assert_int_equal(p.image_width, 748);
    assert_int_equal(p.image_height, 480);
    assert_int_equal(p.sensor_kind, AXC_SENSOR_AFFINE);
    assert_int_equal(p.distortion.power_mask, 0x1Du); /* a0, a2, a3, a4; a1 = 0 */
    assert_memory_equal(p.centre, fx.centre, sizeof p.centre);
    assert_memory_equal(p.stretch, fx.stretch, sizeof p.stretch);
    /* rays agree with OCamCalib's cam2world over the whole image */
    double worst_ray = 0, worst_pix = 0;
    for (int v = 0; v < 480; v += 4)
        for (int u = 0; u < 748; u += 4) {
            const float px[2] = {(float)u, (float)v};
            float o[3], d[3];
            if (axc_unproject(&m, px, o, d) != AXC_OK) continue;
            double r[3];
            ocam_cam2world(v, u, r);
            /* Axcam (x, y, z) = OCamCalib (y, x, -z) */
            const double ours[3] = {r[1], r[0], -r[2]};
            for (int k = 0; k < 3; ++k) worst_ray = fmax(worst_ray, fabs(ours[k] - d[k]));
            /* world2cam (inverse polynomial fit) vs our exact projection, within
               80 deg of the axis where OCamCalib fitted its inverse polynomial */
            if (d[2] < cos(80 * M_PI / 180)) continue;
            double row, col;
            ocam_world2cam(r, &row, &col);
            float pix[2];
            assert_ok(axc_project_direction(&m, d, pix, NULL));
            worst_pix = fmax(worst_pix, hypot(pix[0] - col, pix[1] - row));
        }
    print_message("OCamCalib import: worst ray difference %.2e, OCamCalib world2cam vs "
                  "Axcam projection %.3f px\n", worst_ray, worst_pix);
    assert_below(worst_ray, 2e-6);
    assert_below(worst_pix, 0.02); /* measured 0.002 px */
}

static void test_ocamcalib_bad_text(void **state)
{
    (void)state;
    axc_params p;
    const char *bad[] = {"", "# only a comment\n", "5 1 2 3\n", "2 -200 0\n1 200\n241 385\n1 0 0\n480\n",
                         "2 -200 0\n1 200\n241 385\n1 0 0\n0 748\n", "2 -200 nan\n"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i)
        assert_int_not_equal(axc_params_from_ocamcalib(&p, bad[i], strlen(bad[i])), AXC_OK);
    /* f(0) = -ss(0) must be positive */
    const char *backwards = "2 200 0\n1 200\n241 385\n1 0 0\n480 748\n";
    assert_err(axc_params_from_ocamcalib(&p, backwards, strlen(backwards)), AXC_E_BAD_DISTORTION);
    const char *ok = "2 -200 0\n1 200\n241 385\n1 0 0\n480 748\n";
    assert_ok(axc_params_from_ocamcalib(&p, ok, strlen(ok)));
}

/* The real calib_results.txt shipped with the image set, when present. */
static void test_ocamcalib_real_file(void **state)
{
    (void)state;
    const char *root = getenv("AXC_SHARED_DATA");
    char path[1024];
    snprintf(path, sizeof path, "%s/ocam-fisheye2/ocamcalib_calib_results.txt",
             root ? root : AXC_TEST_SOURCE_DIR "/../../shared/data");
    FILE *fp = fopen(path, "rb");
    if (!fp) {
        print_message("skipped: %s not found (set AXC_SHARED_DATA)\n", path);
        skip();
    }
    static char text[1 << 16];
    const size_t n = fread(text, 1, sizeof text, fp);
    fclose(fp);
    axc_params a, b;
    assert_ok(axc_params_from_ocamcalib(&a, text, n));
    assert_ok(axc_params_from_ocamcalib(&b, fixture_ocamcalib_text, strlen(fixture_ocamcalib_text)));
    assert_memory_equal(&a, &b, sizeof a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_write_read_round_trip),
        cmocka_unit_test(test_write_failure_keeps_old_file),
        cmocka_unit_test(test_read_errors),
        cmocka_unit_test(test_ocamcalib_import),
        cmocka_unit_test(test_ocamcalib_bad_text),
        cmocka_unit_test(test_ocamcalib_real_file),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
