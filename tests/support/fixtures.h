/* Fixture cameras for the tests (and benchmarks): exact parameters. */
#ifndef AXC_TEST_FIXTURES_H
#define AXC_TEST_FIXTURES_H
#include "axcam.h"

#ifdef __cplusplus
extern "C" {
#endif

enum {
    FIXTURE_OCAMCALIB,     /* OCamCalib calib_results.txt of the Fisheye2 set, 748x480 */
    FIXTURE_CENTRAL6,      /* central, 6-term even f, 185 deg, 2448x2048, affine */
    FIXTURE_NONCENTRAL185, /* 6-term even f + 2-term g (10 mm at 90 deg), homography */
    FIXTURE_TABLE,         /* sampled f and g (33 samples), 190 deg, identity sensor */
    FIXTURE_COUNT
};

const char *fixture_name(int which);
void fixture_params(int which, axc_params *out);
/* fixture_params + axc_model_init; returns axc_model_init's code. */
int fixture_model(int which, axc_model *out);

/* The OCamCalib file text the FIXTURE_OCAMCALIB values come from. */
extern const char fixture_ocamcalib_text[];

#ifdef __cplusplus
}
#endif

#endif
