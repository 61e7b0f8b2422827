/* OCamCalib's own cam2world and world2cam (the equations of its C reference
   code) for the Fisheye2 calibration in fixtures.c, in OCamCalib's frame:
   (row, col) pixels, (down, right, backward) rays. Tests compare imports
   against these. */
#ifndef AXC_TEST_OCAMCALIB_REFERENCE_H
#define AXC_TEST_OCAMCALIB_REFERENCE_H

#ifdef __cplusplus
extern "C" {
#endif

/* Unit ray of pixel (row, col). */
void ocam_cam2world(double row, double col, double out[3]);
/* Pixel of the ray P, through OCamCalib's fitted inverse polynomial. */
void ocam_world2cam(const double P[3], double *row, double *col);

#ifdef __cplusplus
}
#endif

#endif
