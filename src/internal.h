/* Internal declarations shared by the runtime core's files. Not installed. */
#ifndef AXC_INTERNAL_H
#define AXC_INTERNAL_H

#include "axcam.h"

/* axc_model's private members (axcam.h), all set by axc_model_init:
   - distortion, viewpoint_shift: f and g in float. axc_radial: kind
     (AXC_RADIAL_*); count: POLY the number of Horner terms, TABLE the
     samples; even_only: POLY, 1 if value[] are the coefficients of powers
     of t^2; scale: POLY 1/rho_ref, TABLE (count - 1)/table_rho_max.
   - distortion_curvature: bound on |f''| over [0, rho_valid];
     shift_curvature: bound on |2 g' + rho g''| there (the solver's stopping
     rule, axc__solve_radius).
   - guess_rho[i]: the central radius at angle coordinate w = i guess_step
     (axc__angle_coordinate), the solver's starting guess; guess_step_inverse
     = 1 / guess_step. */

/* 1 if R (row-major) is orthonormal with determinant +1: R R^T = I and
   det R = 1, each to tolerance (rotation.c); 0 otherwise, NaN included. */
int axc__is_rotation(const float R[9], float tolerance);

/* The rig pose of the parameters into the model (rig.c): identity without
   one; AXC_E_BAD_POSE for a rotation that is not one or a far translation. */
int axc__init_pose(axc_model *m, const axc_params *p);

/* Value of a radial function at rho and, if deriv is not NULL, d/d rho. */
float axc__radial_eval(const axc_radial *r, float rho, float *deriv);

/* Ideal plane -> pixel; jacobian (d(u,v)/d(x,y), row-major 2x2) may be NULL. */
void axc__ideal_to_pixel(const axc_model *m, float x, float y, float pixel[2],
                         float jacobian[4]);

/* Pixel -> ideal plane; AXC_E_OUT_OF_FOV beyond the homography's horizon. */
int axc__pixel_to_ideal(const axc_model *m, float u, float v, float ideal[2]);

/* Root rho in (0, rho_valid] of G(rho) = R f(rho) - (Z - g(rho)) rho, g used
   only if use_shift; requires G(0) > 0 >= G(rho_valid). rho is the start. */
float axc__solve_radius(const axc_model *m, float R, float Z, int use_shift,
                        float rho);

/* float64 bit pattern -> float, round to nearest even; values below float's
   normal range become signed zero. AXC_E_NONFINITE_PARAM for NaN/inf,
   AXC_E_PARAM_RANGE if the magnitude overflows a float. */
int axc__f64_to_f32(double value, float *out);

/* Angle coordinate of the direction (R, Z), a = atan2(R, Z):
   w = R / (R + Z) = tan a / (1 + tan a) in front (Z >= 0), 2 - R / (R - Z)
   behind. It grows from 0 on the axis through 1 at 90 degrees to 2 straight
   backwards, with dw/da in [1/2, 1] and continuous: a good table index for
   any field of view, at the cost of one division (no sqrt, no trigonometry).
   Its inverse on the unit square: (R, Z) = (min(w, 2 - w), 1 - w). */
static inline float axc__angle_coordinate(float R, float Z)
{
    return (Z >= 0.0f) ? R / (R + Z) : 2.0f - R / (R - Z);
}

/* +0 or -0, tested on the bits (no double arithmetic on single-precision FPUs). */
int axc__f64_is_zero(double value);

/* Views and maps (view.c, map_build.c). The view is checked by the caller. */
struct axc_view;
/* View pixel -> view-frame direction e (not unit length for PERSPECTIVE and
   CYLINDRICAL); AXC_E_OUT_OF_FOV where the view pixel has no direction. */
int axc__view_direction(const struct axc_view *view, float x, float y, float e[3]);
/* Camera-frame direction d = rotation e (e_z: the view-frame z of e) -> source
   pixel under the view's depth assumption; every failure is AXC_E_OUT_OF_FOV. */
int axc__view_project(const axc_model *model, const struct axc_view *view,
                      const float d[3], float e_z, float source_pixel[2]);
/* Both of the above: view pixel -> source pixel. */
int axc__view_source(const axc_model *model, const struct axc_view *view, float x,
                     float y, float source_pixel[2]);

#endif
