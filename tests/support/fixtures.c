#include <string.h>
#include "support/fixtures.h"

/* Values copied from the OCamCalib v3 sample calib_results.txt for the
   Fisheye2 image set (480 x 748). */
const char fixture_ocamcalib_text[] =
    "#polynomial coefficients for the DIRECT mapping function (ocam_model.ss in MATLAB). These are used by cam2world\n\n"
    "5 -2.063866e+02 0.000000e+00 2.165610e-03 -4.495456e-06 1.810639e-08 \n\n"
    "#polynomial coefficients for the inverse mapping function (ocam_model.invpol in MATLAB). These are used by world2cam\n\n"
    "12 293.052431 151.538629 -11.130942 27.892086 7.952091 -1.062672 10.373416 1.171771 -6.054173 0.762221 3.136665 0.865190 \n\n"
    "#center: \"row\" and \"column\", starting from 0 (C convention)\n\n"
    "241.019976 385.783141\n\n"
    "#affine parameters \"c\", \"d\", \"e\"\n\n"
    "0.998881 -0.042038 0.045079\n\n"
    "#image size: \"height\" and \"width\"\n\n"
    "480 748\n";

const char *fixture_name(int which)
{
    static const char *names[FIXTURE_COUNT] = {"ocamcalib", "central6", "noncentral185", "table"};
    return (which >= 0 && which < FIXTURE_COUNT) ? names[which] : "?";
}

static void set_poly(axc_radial_params *r, const double *c, const int *powers, int n)
{
    memset(r, 0, sizeof *r);
    r->kind = AXC_RADIAL_POLY;
    for (int i = 0; i < n; ++i) {
        r->power_mask |= 1u << powers[i];
        r->value[powers[i]] = c[i];
    }
}

static void set_table(axc_radial_params *r, const double *v, int n, double rho_max)
{
    memset(r, 0, sizeof *r);
    r->kind = AXC_RADIAL_TABLE;
    r->count = n;
    r->table_rho_max = rho_max;
    memcpy(r->value, v, sizeof(double) * (size_t)n);
}

void fixture_params(int which, axc_params *p)
{
    static const int even6[6] = {0, 2, 4, 6, 8, 10};
    static const int even2[2] = {2, 4};
    switch (which) {
    case FIXTURE_OCAMCALIB: {
        /* Converted by hand as in src/hosted/ocamcalib.c's comment. */
        static const double ss[5] = {-2.063866e+02, 0.0, 2.165610e-03, -4.495456e-06, 1.810639e-08};
        const double xc = 241.019976, yc = 385.783141, c = 0.998881, d = -0.042038, e = 0.045079;
        const double r = 455.0; /* about the farthest corner; any radius inside works */
        axc_params_defaults(p, 748, 480, yc, xc);
        p->sensor_kind = AXC_SENSOR_AFFINE;
        p->stretch[0] = 1.0; p->stretch[1] = e; p->stretch[2] = d; p->stretch[3] = c;
        p->rho_ref = r;
        p->rho_max = r;
        p->distortion.power_mask = 1u | 4u | 8u | 16u;
        p->distortion.value[0] = -ss[0];
        p->distortion.value[2] = -ss[2] * r * r;
        p->distortion.value[3] = -ss[3] * r * r * r;
        p->distortion.value[4] = -ss[4] * r * r * r * r;
        break;
    }
    case FIXTURE_CENTRAL6: {
        /* Least-squares even fit to an equidistant 185 deg lens (1000 px at 92.5 deg). */
        static const double f[6] = {619.4141945172565, -538.1707513688232, -93.17418087440916,
                                    -24.64605380854752, -3.3598762088517162, -3.7224262114971083};
        axc_params_defaults(p, 2448, 2048, 1226.3, 1021.7);
        p->sensor_kind = AXC_SENSOR_AFFINE;
        p->stretch[0] = 1.0003; p->stretch[1] = 0.0002; p->stretch[2] = 0.0; p->stretch[3] = 1.0;
        p->rho_ref = 1000.0;
        p->rho_max = 1000.0;
        set_poly(&p->distortion, f, even6, 6);
        break;
    }
    case FIXTURE_NONCENTRAL185: {
        /* Even fit to an equisolid 185 deg lens (1010 px at 92.5 deg); viewpoint
           shift g = g2 t^2 + g4 t^4 reaching 10 mm at 90 deg (rho = 988.7 px). */
        static const double f[6] = {699.1030394655854, -547.877647309808, -111.08630770089331,
                                    -75.42636555057777, 36.8299608180848, -45.590540425804534};
        static const double g[2] = {0.008106026423304777, 0.002431807926991433};
        const double a1 = 1.0004, a2 = 0.0008, p1 = 2e-6, p2 = -1e-6; /* Tezaur (5) */
        axc_params_defaults(p, 2448, 2048, 1227.4, 1019.2);
        p->sensor_kind = AXC_SENSOR_HOMOGRAPHY;
        p->stretch[0] = a1; p->stretch[1] = a2; p->stretch[2] = 0.0; p->stretch[3] = 1.0;
        p->projective[0] = p1 * a1;
        p->projective[1] = p1 * a2 + p2;
        p->rho_ref = 1010.0;
        p->rho_max = 1010.0;
        set_poly(&p->distortion, f, even6, 6);
        set_poly(&p->viewpoint_shift, g, even2, 2);
        break;
    }
    case FIXTURE_TABLE: {
        /* Stereographic 190 deg lens sampled every 30.625 px (Tardif's f_d), and
           a viewpoint shift t_d = 12 mm sin^2(theta) (1 + 0.2 theta). */
        static const double f[33] = {
            449.002275269, 448.480067099, 446.913442591, 444.302401743, 440.646944557,
            435.947071032, 430.202781168, 423.414074965, 415.580952423, 406.703413543,
            396.781458323, 385.815086764, 373.804298867, 360.74909463, 346.649474055,
            331.505437141, 315.316983888, 298.084114295, 279.806828364, 260.485126095,
            240.119007486, 218.708472538, 196.253521251, 172.754153626, 148.210369661,
            122.622169358, 95.9895527156, 68.3125197344, 39.5910704143, 9.82520475522,
            -20.9850772427, -52.8397755796, -85.7388902554};
        static const double g[33] = {
            0, 5.64558299825e-05, 0.000227267347218, 0.00051214639659, 0.00090756401372,
            0.00140693009733, 0.00200092546535, 0.00267795733723, 0.00342470098311,
            0.00422668638402, 0.00506888926686, 0.00593629021207, 0.0068143726509,
            0.00768953924528, 0.00854943517307, 0.0093831752169, 0.0101814785637,
            0.0109367204751, 0.0116429133921, 0.0122956317189, 0.0128918947812,
            0.0134300216097, 0.0139094696366, 0.0143306674235, 0.0146948494363,
            0.0150038988414, 0.0152602024445, 0.0154665203108, 0.015625871313,
            0.0157414348516, 0.0158164682573, 0.0158542388831, 0.0158579695733};
        axc_params_defaults(p, 2448, 2048, 1223.9, 1024.6);
        p->rho_ref = 980.0;
        p->rho_max = 980.0;
        set_table(&p->distortion, f, 33, 980.0);
        set_table(&p->viewpoint_shift, g, 33, 980.0);
        break;
    }
    default: memset(p, 0, sizeof *p);
    }
}

int fixture_model(int which, axc_model *out)
{
    axc_params p;
    fixture_params(which, &p);
    return axc_model_init(out, &p);
}
