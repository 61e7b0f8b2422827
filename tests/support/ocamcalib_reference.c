#include <math.h>
#include "support/ocamcalib_reference.h"

/* The values of fixture_ocamcalib_text (fixtures.c). */
static const double ss[5] = {-2.063866e+02, 0.0, 2.165610e-03, -4.495456e-06, 1.810639e-08};
static const double invpol[12] = {293.052431, 151.538629, -11.130942, 27.892086, 7.952091, -1.062672,
                                  10.373416,  1.171771,   -6.054173,  0.762221,  3.136665, 0.865190};
static const double xc = 241.019976, yc = 385.783141, c_ = 0.998881, d_ = -0.042038, e_ = 0.045079;

void ocam_cam2world(double row, double col, double out[3])
{
    const double invdet = 1.0 / (c_ - d_ * e_);
    const double xp = invdet * ((row - xc) - d_ * (col - yc));
    const double yp = invdet * (-e_ * (row - xc) + c_ * (col - yc));
    const double r = sqrt(xp * xp + yp * yp);
    double zp = ss[0], ri = 1;
    for (int i = 1; i < 5; ++i) { ri *= r; zp += ri * ss[i]; }
    const double n = sqrt(xp * xp + yp * yp + zp * zp);
    out[0] = xp / n; out[1] = yp / n; out[2] = zp / n;
}

void ocam_world2cam(const double P[3], double *row, double *col)
{
    const double norm = sqrt(P[0] * P[0] + P[1] * P[1]), theta = atan(P[2] / norm);
    double rho = invpol[0], t = 1;
    for (int i = 1; i < 12; ++i) { t *= theta; rho += t * invpol[i]; }
    const double x = P[0] / norm * rho, y = P[1] / norm * rho;
    *row = x * c_ + y * d_ + xc;
    *col = x * e_ + y + yc;
}
