/*
 * cmocka.c - the CMocka 1.1 compatible subset declared in cmocka.h, for
 * bare-metal Cortex-M test programs (newlib-nano, semihosting stdio).
 *
 * Mirrors CMocka 1.1.5's run loop and its "standard" output: messages of a
 * failing assertion are collected and printed to stderr as
 * "[  ERROR   ] --- <message>" when the test ends, results go to stdout
 * ("[ RUN      ]", "[       OK ]", "[  FAILED  ]", "[  SKIPPED ]"), the
 * summary to stderr ("[  PASSED  ] N test(s)." ...). The return value of
 * _cmocka_run_group_tests() is the number of failed plus errored tests
 * (a failing setup or teardown is an error; a failing group setup counts
 * one error and runs no test).
 *
 * newlib-nano's printf cannot print long long, so 64-bit values are
 * formatted here by hand.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cmocka.h"

enum cm_status { CM_TEST_NOT_STARTED, CM_TEST_PASSED, CM_TEST_FAILED,
                 CM_TEST_ERROR, CM_TEST_SKIPPED };

static jmp_buf cm_jmp;
static int cm_running;      /* inside a test or fixture: failures longjmp */
static int cm_skip_flag;    /* the current test called skip() */

/* Collected error message of the current test (CMocka's cm_error_message). */
static char cm_msg[4096];
static size_t cm_msg_len;

static void cm_msg_clear(void)
{
    cm_msg_len = 0;
    cm_msg[0] = '\0';
}

static void cm_vappend(const char *format, va_list ap)
{
    size_t room = sizeof(cm_msg) - cm_msg_len;
    int n;

    if (room <= 1) {
        return;
    }
    n = vsnprintf(cm_msg + cm_msg_len, room, format, ap);
    if (n < 0) {
        return;
    }
    if ((size_t)n >= room) {
        cm_msg_len = sizeof(cm_msg) - 1;
        memcpy(cm_msg + sizeof(cm_msg) - 5, "...", 4);
    } else {
        cm_msg_len += (size_t)n;
    }
}

static void cm_print_error(const char *format, ...) CMOCKA_PRINTF_ATTRIBUTE(1, 2);
static void cm_print_error(const char *format, ...)
{
    va_list ap;
    va_start(ap, format);
    cm_vappend(format, ap);
    va_end(ap);
}

/* 64-bit formatting without %ll: "%llu" and "%#llx". */
static const char *cm_dec(LargestIntegralType v, char buf[24])
{
    char *p = buf + 23;
    *p = '\0';
    do {
        *--p = (char)('0' + (int)(v % 10u));
        v /= 10u;
    } while (v != 0u);
    return p;
}

static const char *cm_hex(LargestIntegralType v, char buf[24])
{
    char *p = buf + 23;
    *p = '\0';
    if (v == 0u) {
        *--p = '0';
        return p;
    }
    while (v != 0u) {
        *--p = "0123456789abcdef"[v & 0xfu];
        v >>= 4;
    }
    *--p = 'x';
    *--p = '0';
    return p;
}

/* ---- output ------------------------------------------------------------- */
void vprint_message(const char *const format, va_list args)
{
    vprintf(format, args);
    fflush(stdout);
}

void vprint_error(const char *const format, va_list args)
{
    fflush(stdout);
    vfprintf(stderr, format, args);
    fflush(stderr);
}

void print_message(const char *const format, ...)
{
    va_list ap;
    va_start(ap, format);
    vprint_message(format, ap);
    va_end(ap);
}

void print_error(const char *const format, ...)
{
    va_list ap;
    va_start(ap, format);
    vprint_error(format, ap);
    va_end(ap);
}

void cmocka_set_message_output(enum cm_message_output output)
{
    (void)output;
}

/* ---- leaving a test ----------------------------------------------------- */
CMOCKA_NORETURN static void cm_exit_test(void)
{
    if (cm_running) {
        longjmp(cm_jmp, 1);
    }
    /* An assertion outside any test: CMocka prints and exits with -1. */
    if (cm_msg_len != 0u) {
        print_error("%s\n", cm_msg);
    }
    exit(-1);
}

void _fail(const char *const file, const int line)
{
    cm_print_error("[   LINE   ] --- %s:%d: error: Failure!", file, line);
    cm_exit_test();
}

void _skip(const char *const file, const int line)
{
    cm_print_error("%s:%d: Skipped!\n", file, line);
    cm_skip_flag = 1;
    cm_exit_test();
}

/* ---- assertions --------------------------------------------------------- */
void _assert_true(const LargestIntegralType result, const char *const expression,
                  const char *const file, const int line)
{
    if (!result) {
        cm_print_error("%s\n", expression);
        _fail(file, line);
    }
}

void _assert_return_code(const LargestIntegralType result, size_t rlen,
                         const LargestIntegralType error, const char *const expression,
                         const char *const file, const int line)
{
    LargestIntegralType valmax;

    switch (rlen) {
    case 1: valmax = 255u; break;
    case 2: valmax = 32767u; break;
    case 4: valmax = 2147483647u; break;
    default: valmax = (LargestIntegralType)9223372036854775807LL; break;
    }
    if (result > valmax - 1u) {
        if (error > 0u) {
            char b[24];
            cm_print_error("%s < 0, errno(%s): %s\n", expression, cm_dec(error, b),
                           strerror((int)error));
        } else {
            cm_print_error("%s < 0\n", expression);
        }
        _fail(file, line);
    }
}

static int cm_float_compare(const float left, const float right, const float epsilon)
{
    float diff = left - right;
    float abs_left, abs_right, largest;

    diff = (diff >= 0.f) ? diff : -diff;
    if (diff <= epsilon) {
        return 1;
    }
    abs_left = (left >= 0.f) ? left : -left;
    abs_right = (right >= 0.f) ? right : -right;
    largest = (abs_right > abs_left) ? abs_right : abs_left;
    return !(diff > largest * 1.19209290e-7f); /* FLT_EPSILON */
}

void _assert_float_equal(const float a, const float b, const float epsilon,
                         const char *const file, const int line)
{
    if (!cm_float_compare(a, b, epsilon)) {
        cm_print_error(FloatPrintfFormat " != " FloatPrintfFormat "\n", (double)a, (double)b);
        _fail(file, line);
    }
}

void _assert_float_not_equal(const float a, const float b, const float epsilon,
                             const char *const file, const int line)
{
    if (cm_float_compare(a, b, epsilon)) {
        cm_print_error(FloatPrintfFormat " == " FloatPrintfFormat "\n", (double)a, (double)b);
        _fail(file, line);
    }
}

void _assert_int_equal(const LargestIntegralType a, const LargestIntegralType b,
                       const char *const file, const int line)
{
    if (a != b) {
        char ba[24], bb[24];
        cm_print_error("%s != %s\n", cm_hex(a, ba), cm_hex(b, bb));
        _fail(file, line);
    }
}

void _assert_int_not_equal(const LargestIntegralType a, const LargestIntegralType b,
                           const char *const file, const int line)
{
    if (a == b) {
        char ba[24], bb[24];
        cm_print_error("%s == %s\n", cm_hex(a, ba), cm_hex(b, bb));
        _fail(file, line);
    }
}

void _assert_string_equal(const char *const a, const char *const b,
                          const char *const file, const int line)
{
    int same = (a == NULL || b == NULL) ? (a == b) : (strcmp(a, b) == 0);
    if (!same) {
        cm_print_error("\"%s\" != \"%s\"\n", a ? a : "(null)", b ? b : "(null)");
        _fail(file, line);
    }
}

void _assert_string_not_equal(const char *const a, const char *const b,
                              const char *const file, const int line)
{
    int same = (a == NULL || b == NULL) ? (a == b) : (strcmp(a, b) == 0);
    if (same) {
        cm_print_error("\"%s\" == \"%s\"\n", a ? a : "(null)", b ? b : "(null)");
        _fail(file, line);
    }
}

void _assert_memory_equal(const void *const a, const void *const b, const size_t size,
                          const char *const file, const int line)
{
    const unsigned char *l = (const unsigned char *)a;
    const unsigned char *r = (const unsigned char *)b;
    unsigned long differences = 0;
    size_t i;

    for (i = 0; i < size; i++) {
        if (l[i] != r[i]) {
            cm_print_error("difference at offset %lu 0x%02x 0x%02x\n",
                           (unsigned long)i, l[i], r[i]);
            differences++;
        }
    }
    if (differences != 0u) {
        cm_print_error("%lu bytes of %p and %p differ\n", differences, a, b);
        _fail(file, line);
    }
}

void _assert_memory_not_equal(const void *const a, const void *const b, const size_t size,
                              const char *const file, const int line)
{
    if (memcmp(a, b, size) == 0) {
        cm_print_error("%lu bytes of %p and %p the same\n", (unsigned long)size, a, b);
        _fail(file, line);
    }
}

void _assert_in_range(const LargestIntegralType value, const LargestIntegralType minimum,
                      const LargestIntegralType maximum, const char *const file,
                      const int line)
{
    if (value < minimum || value > maximum) {
        char bv[24], bmin[24], bmax[24];
        cm_print_error("%s is not within the range %s-%s\n", cm_dec(value, bv),
                       cm_dec(minimum, bmin), cm_dec(maximum, bmax));
        _fail(file, line);
    }
}

void _assert_not_in_range(const LargestIntegralType value, const LargestIntegralType minimum,
                          const LargestIntegralType maximum, const char *const file,
                          const int line)
{
    if (value >= minimum && value <= maximum) {
        char bv[24], bmin[24], bmax[24];
        cm_print_error("%s is within the range %s-%s\n", cm_dec(value, bv),
                       cm_dec(minimum, bmin), cm_dec(maximum, bmax));
        _fail(file, line);
    }
}

static void cm_print_set(const LargestIntegralType values[], size_t n)
{
    size_t i;
    char b[24];
    for (i = 0; i < n; i++) {
        cm_print_error("%s%s", cm_hex(values[i], b), i + 1 < n ? ", " : "");
    }
    cm_print_error(")\n");
}

void _assert_in_set(const LargestIntegralType value, const LargestIntegralType values[],
                    const size_t number_of_values, const char *const file, const int line)
{
    size_t i;
    char b[24];
    for (i = 0; i < number_of_values; i++) {
        if (values[i] == value) {
            return;
        }
    }
    cm_print_error("%s is not within the set (", cm_dec(value, b));
    cm_print_set(values, number_of_values);
    _fail(file, line);
}

void _assert_not_in_set(const LargestIntegralType value, const LargestIntegralType values[],
                        const size_t number_of_values, const char *const file,
                        const int line)
{
    size_t i;
    char b[24];
    for (i = 0; i < number_of_values; i++) {
        if (values[i] == value) {
            cm_print_error("%s is within the set (", cm_dec(value, b));
            cm_print_set(values, number_of_values);
            _fail(file, line);
        }
    }
}

/* ---- allocation --------------------------------------------------------- */
void *_test_malloc(const size_t size, const char *file, const int line)
{
    (void)file; (void)line;
    return malloc(size);
}

void *_test_calloc(const size_t number_of_elements, const size_t size,
                   const char *file, const int line)
{
    (void)file; (void)line;
    return calloc(number_of_elements, size);
}

void *_test_realloc(void *ptr, const size_t size, const char *file, const int line)
{
    (void)file; (void)line;
    return realloc(ptr, size);
}

void _test_free(void *const ptr, const char *file, const int line)
{
    (void)file; (void)line;
    free(ptr);
}

/* ---- running ------------------------------------------------------------ */
/* Run a test (fixture == NULL) or a fixture; 0 when it returned normally
 * (and, for a fixture, returned 0). */
static int cm_run_one(CMUnitTestFunction test, CMFixtureFunction fixture, void **state)
{
    /* volatile: read back after longjmp */
    volatile int rc = -1;

    cm_skip_flag = 0;
    cm_running = 1;
    if (setjmp(cm_jmp) == 0) {
        if (fixture != NULL) {
            rc = fixture(state);
        } else {
            test(state);
            rc = 0;
        }
    } else {
        rc = -1;
    }
    cm_running = 0;
    return rc;
}

static void cm_print_test_error(const char *name, const char *message)
{
    print_error("%s\n", message);
    print_error("[  ERROR   ] %s\n", name);
}

/* Totals of a group run. */
typedef struct cm_totals {
    size_t executed, passed, failed, errors, skipped;
} cm_totals;

/* One test with its own setup and teardown; *fixture_rc is non-zero when one
 * of them failed (the status is then CM_TEST_ERROR). */
static enum cm_status cm_run_test(const struct CMUnitTest *t, void *group_state, int *fixture_rc)
{
    void *state = NULL;
    enum cm_status st = CM_TEST_NOT_STARTED;
    int rc = 0;

    if (group_state != NULL) {
        state = group_state;
    } else if (t->initial_state != NULL) {
        state = t->initial_state;
    }
    if (t->setup_func != NULL) {
        rc = cm_run_one(NULL, t->setup_func, &state);
        if (rc != 0) {
            st = CM_TEST_ERROR;
            cm_print_error("Test setup failed");
        }
    }
    if (rc == 0) {
        if (cm_run_one(t->test_func, NULL, &state) == 0) {
            st = CM_TEST_PASSED;
        } else if (cm_skip_flag) {
            st = CM_TEST_SKIPPED;
            cm_skip_flag = 0;
        } else {
            st = CM_TEST_FAILED;
        }
    }
    if (rc == 0 && t->teardown_func != NULL) {
        rc = cm_run_one(NULL, t->teardown_func, &state);
        if (rc != 0) {
            st = CM_TEST_ERROR;
            cm_print_error("Test teardown failed");
        }
    }
    *fixture_rc = rc;
    return st;
}

/* The result line of one test, counted in *n. */
static void cm_report_test(const char *name, enum cm_status st, int fixture_rc, cm_totals *n)
{
    n->executed++;
    if (fixture_rc != 0) {
        print_error("Could not run test: %s\n", cm_msg);
        print_error("[  ERROR   ] %s\n", name);
        n->errors++;
        return;
    }
    switch (st) {
    case CM_TEST_PASSED:
        print_message("[       OK ] %s\n", name);
        n->passed++;
        break;
    case CM_TEST_SKIPPED:
        print_message("[  SKIPPED ] %s\n", name);
        n->skipped++;
        break;
    case CM_TEST_FAILED:
        print_error("[  ERROR   ] --- %s\n", cm_msg);
        print_message("[  FAILED  ] %s\n", name);
        n->failed++;
        break;
    default:
        cm_print_test_error(name, "Internal cmocka error");
        n->errors++;
        break;
    }
}

/* The names of the tests that ended with status st. */
static void cm_list_tests(const struct CMUnitTest *const tests, const unsigned char *status,
                          size_t executed, enum cm_status st, const char *label)
{
    size_t i;
    for (i = 0; status != NULL && i < executed; i++) {
        if (status[i] == st) {
            print_error("[  %s ] %s\n", label, tests[i].name);
        }
    }
}

int _cmocka_run_group_tests(const char *group_name, const struct CMUnitTest *const tests,
                            const size_t num_tests, CMFixtureFunction group_setup,
                            CMFixtureFunction group_teardown)
{
    unsigned char *status = NULL;
    void *group_state = NULL;
    cm_totals n = {0, 0, 0, 0, 0};
    size_t i;
    int rc = 0;

    if (num_tests != 0u) {
        status = (unsigned char *)calloc(num_tests, 1);
    }

    print_message("[==========] Running %lu test(s).\n", (unsigned long)num_tests);

    cm_msg_clear();
    if (group_setup != NULL) {
        rc = cm_run_one(NULL, group_setup, &group_state);
    }

    if (rc == 0) {
        for (i = 0; i < num_tests; i++) {
            int fixture_rc;
            print_message("[ RUN      ] %s\n", tests[i].name);
            cm_msg_clear();
            const enum cm_status st = cm_run_test(&tests[i], group_state, &fixture_rc);
            cm_report_test(tests[i].name, st, fixture_rc, &n);
            if (status != NULL) {
                status[i] = (unsigned char)st;
            }
        }
    } else {
        if (cm_msg_len != 0u) {
            print_error("[  ERROR   ] --- %s\n", cm_msg);
        }
        cm_print_test_error(group_name, "[  FAILED  ] GROUP SETUP");
        n.errors++;
    }

    if (group_teardown != NULL) {
        cm_msg_clear();
        if (cm_run_one(NULL, group_teardown, &group_state) != 0) {
            cm_print_test_error(group_name, "[  FAILED  ] GROUP TEARDOWN");
        }
    }

    print_message("[==========] %lu test(s) run.\n", (unsigned long)n.executed);
    print_error("[  PASSED  ] %lu test(s).\n", (unsigned long)n.passed);
    if (n.skipped != 0u) {
        print_error("[  SKIPPED ] %lu test(s), listed below:\n", (unsigned long)n.skipped);
        cm_list_tests(tests, status, n.executed, CM_TEST_SKIPPED, "SKIPPED");
        print_error("\n %lu SKIPPED TEST(S)\n", (unsigned long)n.skipped);
    }
    if (n.failed != 0u) {
        print_error("[  FAILED  ] %lu test(s), listed below:\n", (unsigned long)n.failed);
        cm_list_tests(tests, status, n.executed, CM_TEST_FAILED, "FAILED ");
        print_error("\n %lu FAILED TEST(S)\n", (unsigned long)(n.failed + n.errors));
    }

    free(status);
    cm_msg_clear();
    return (int)(n.failed + n.errors);
}
