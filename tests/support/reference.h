/* Double-precision reference of the model, written independently of the
   runtime: full 3x3 homography and its adjugate inverse, polynomials summed
   power by power in the raw radius, projection by plain bisection. */
#ifndef AXC_TEST_REFERENCE_H
#define AXC_TEST_REFERENCE_H
#include "axcam.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ref_model {
    axc_params p;
    double H[9], H_inv[9];
    double rho_valid;
} ref_model;

int ref_init(ref_model *m, const axc_params *p);
double ref_radial(const axc_radial_params *r, double rho_ref, double rho, double *deriv);
double ref_f(const ref_model *m, double rho, double *deriv);
double ref_g(const ref_model *m, double rho, double *deriv);
void ref_ideal_to_pixel(const ref_model *m, const double xy[2], double uv[2]);
void ref_pixel_to_ideal(const ref_model *m, const double uv[2], double xy[2]);
/* 0 on success, -1 out of view, -2 degenerate. direction: g ignored. */
int ref_project(const ref_model *m, const double P[3], int direction, double uv[2]);
int ref_unproject(const ref_model *m, const double uv[2], double origin[3], double dir[3]);

#ifdef __cplusplus
}
#endif

#endif
