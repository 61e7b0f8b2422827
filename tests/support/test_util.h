/* Helpers shared by the test programs. */
#ifndef AXC_TEST_UTIL_H
#define AXC_TEST_UTIL_H
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include "axcam.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Dense grids on the host; coarse ones on the emulated cross targets. */
#ifdef AXC_TEST_COARSE
#define GRID_STEP_PX 32
#define RING_SAMPLES 90
#else
#define GRID_STEP_PX 8
#define RING_SAMPLES 2000
#endif

#define assert_ok(expr)                                                        \
    do {                                                                       \
        int assert_ok_rc_ = (expr);                                            \
        if (assert_ok_rc_ != AXC_OK)                                           \
            fail_msg("%s returned %d (%s)", #expr, assert_ok_rc_,              \
                     axc_strerror(assert_ok_rc_));                             \
    } while (0)

#define assert_err(expr, code)                                                 \
    do {                                                                       \
        int assert_err_rc_ = (expr);                                           \
        if (assert_err_rc_ != (code))                                          \
            fail_msg("%s returned %d (%s), expected %s", #expr, assert_err_rc_, \
                     axc_strerror(assert_err_rc_), #code);                     \
    } while (0)

#define assert_below(value, limit)                                             \
    do {                                                                       \
        double assert_below_v_ = (value);                                      \
        if (!(assert_below_v_ <= (limit)))                                     \
            fail_msg("%s = %.6g exceeds %.6g", #value, assert_below_v_,        \
                     (double)(limit));                                         \
    } while (0)

#endif
