/* Axcam example: import an OCamCalib calibration, save it as an Axcam
 * parameter file, load that file the way a device does (from a memory
 * buffer), then project and back-project a few points.
 *
 *   usage: ocamcalib_demo CALIB_RESULTS.txt OUT.axc
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include "axcam.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static int fail(const char *what, int err)
{
    fprintf(stderr, "ocamcalib_demo: %s: %s\n", what, axc_strerror(err));
    return 1;
}

int main(int argc, char **argv)
{
    static char text[1 << 16];
    static unsigned char file[AXC_FILE_MAX_SIZE];
    axc_params params;
    axc_model model;
    int err;

    if (argc != 3) {
        fprintf(stderr, "usage: %s CALIB_RESULTS.txt OUT.axc\n", argv[0]);
        return 2;
    }
    FILE *fp = fopen(argv[1], "rb");
    if (!fp) return fail(argv[1], AXC_E_IO);
    const size_t n = fread(text, 1, sizeof text, fp);
    fclose(fp);

    /* 1. host side: import and write the parameter file (atomically) */
    if ((err = axc_params_from_ocamcalib(&params, text, n))) return fail("import", err);
    if ((err = axc_params_write_file(&params, argv[2]))) return fail(argv[2], err);

    /* 2. device side: the file's bytes in memory -> model */
    fp = fopen(argv[2], "rb");
    if (!fp) return fail(argv[2], AXC_E_IO);
    const size_t size = fread(file, 1, sizeof file, fp);
    fclose(fp);
    if ((err = axc_model_load(&model, file, size))) return fail("load", err);

    float sin_max, cos_max;
    axc_field_of_view(&model, &sin_max, &cos_max);
    printf("Axcam %s — %s -> %s (%zu bytes)\n", axc_version_string(), argv[1], argv[2], size);
    printf("camera %ux%u, centre (%.3f, %.3f) px, valid radius %.1f px, field of view %.1f deg\n",
           model.image_width, model.image_height, model.centre[0], model.centre[1],
           model.rho_valid, 2.0 * atan2(sin_max, cos_max) * 180.0 / M_PI);
    printf("(an OCamCalib file has no image circle: the valid radius runs to the farthest image\n"
           " corner, where OCamCalib's polynomial is extrapolated far beyond the lens)\n");

    /* 3. pixel -> ray -> point 1 m along it -> pixel */
    printf("\n%-18s %-30s %-22s %s\n", "pixel (u, v)", "ray direction (x, y, z)", "reprojected (u, v)", "error px");
    const float pixels[][2] = {{385.8f, 241.0f}, {100.0f, 240.0f}, {700.0f, 60.0f},
                               {20.0f, 470.0f}, {600.0f, 400.0f}};
    for (size_t i = 0; i < sizeof pixels / sizeof pixels[0]; ++i) {
        float origin[3], dir[3], back[2];
        if ((err = axc_unproject(&model, pixels[i], origin, dir))) {
            printf("(%6.1f, %6.1f)    %s\n", pixels[i][0], pixels[i][1], axc_strerror(err));
            continue;
        }
        const float point[3] = {origin[0] + dir[0], origin[1] + dir[1], origin[2] + dir[2]};
        if ((err = axc_project(&model, point, back, NULL))) return fail("project", err);
        printf("(%6.1f, %6.1f)    (%8.5f, %8.5f, %8.5f)    (%8.3f, %8.3f)   %.1e\n", pixels[i][0],
               pixels[i][1], dir[0], dir[1], dir[2], back[0], back[1],
               hypot(back[0] - pixels[i][0], back[1] - pixels[i][1]));
    }

    /* 4. 3D points (camera frame: x right, y down, z forward, metres) -> pixel */
    printf("\n%-26s %s\n", "point (X, Y, Z) m", "pixel (u, v) and d(u,v)/dX");
    const float points[][3] = {{0.0f, 0.0f, 1.0f}, {0.5f, -0.2f, 1.0f}, {-2.0f, 0.3f, 0.5f},
                               {1.0f, 1.0f, -0.2f}, {0.0f, 0.0f, -1.0f}};
    for (size_t i = 0; i < sizeof points / sizeof points[0]; ++i) {
        float pix[2], J[6];
        err = axc_project(&model, points[i], pix, J);
        printf("(%5.2f, %5.2f, %5.2f)       ", points[i][0], points[i][1], points[i][2]);
        if (err) printf("%s\n", axc_strerror(err));
        else printf("(%8.3f, %8.3f)  (%8.2f, %8.2f) px/m\n", pix[0], pix[1], J[0], J[3]);
    }
    return 0;
}
