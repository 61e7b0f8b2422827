/*
 * cmocka.h - a CMocka 1.1 compatible subset for bare-metal Cortex-M test
 * programs (newlib + semihosting), used by tools/cross/cross.mk for the
 * Cortex-M4F build only: there is no CMocka for arm-none-eabi.
 *
 * Same macros, same types and the same semantics as CMocka 1.1.5 for what it
 * provides (checked against the host's real libcmocka):
 *   struct CMUnitTest, cmocka_unit_test*, cmocka_run_group_tests[_name]
 *     (returns failed + errored tests; group state, prestate, fixtures);
 *   assert_true/false, assert_non_null/null, assert_int_[not_]equal,
 *   assert_ptr_[not_]equal, assert_return_code, assert_float_[not_]equal,
 *   assert_string_[not_]equal, assert_memory_[not_]equal,
 *   assert_[not_]in_range, assert_[not_]in_set, fail, fail_msg, skip,
 *   print_message, print_error, test_malloc/calloc/realloc/free.
 * Values are cast to LargestIntegralType exactly as CMocka does (so, as
 * there, assert_in_range compares unsigned and assert_true(0.5) fails).
 * A failing assertion longjmps out of the running test.
 * Output: CMocka's "standard" format ([ RUN      ], [       OK ],
 * [  FAILED  ], [  SKIPPED ], [  PASSED  ] N test(s).).
 *
 * Not provided (a test using them fails to compile): mocking (will_return,
 * mock, expect_*), mock_assert/expect_assert_failure, the deprecated
 * run_tests API. test_malloc & co. do not track leaks. Only the standard
 * message output exists; cmocka_set_message_output() is accepted and ignored.
 */
#ifndef AXC_M4_CMOCKA_H
#define AXC_M4_CMOCKA_H

#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>

#ifdef __cplusplus
extern "C" {
#endif

#ifndef LargestIntegralType
#define LargestIntegralType unsigned long long int
#endif
/* As in CMocka on 32-bit targets. Note: newlib-nano's printf has no %ll. */
#ifndef LargestIntegralTypePrintfFormat
#define LargestIntegralTypePrintfFormat "%#llx"
#endif
#ifndef LargestIntegralTypePrintfFormatDecimal
#define LargestIntegralTypePrintfFormatDecimal "%llu"
#endif
#ifndef FloatPrintfFormat
#define FloatPrintfFormat "%f"
#endif

#define cast_to_largest_integral_type(value) ((LargestIntegralType)(value))
#define cast_to_pointer_integral_type(value) ((uintptr_t)((size_t)(value)))
#define cast_ptr_to_largest_integral_type(value) \
    cast_to_largest_integral_type(cast_to_pointer_integral_type(value))

#ifdef __GNUC__
#define CMOCKA_PRINTF_ATTRIBUTE(a, b) __attribute__((__format__(__printf__, a, b)))
#define CMOCKA_NORETURN __attribute__((__noreturn__))
#else
#define CMOCKA_PRINTF_ATTRIBUTE(a, b)
#define CMOCKA_NORETURN
#endif

typedef void (*CMUnitTestFunction)(void **state);
typedef int (*CMFixtureFunction)(void **state);

struct CMUnitTest {
    const char *name;
    CMUnitTestFunction test_func;
    CMFixtureFunction setup_func;
    CMFixtureFunction teardown_func;
    void *initial_state;
};

enum cm_message_output {
    CM_OUTPUT_STDOUT,
    CM_OUTPUT_SUBUNIT,
    CM_OUTPUT_TAP,
    CM_OUTPUT_XML
};

/* ---- assertions --------------------------------------------------------- */
#define assert_true(c) \
    _assert_true(cast_to_largest_integral_type(c), #c, __FILE__, __LINE__)
#define assert_false(c) \
    _assert_true(!(cast_to_largest_integral_type(c)), #c, __FILE__, __LINE__)
#define assert_return_code(rc, error) \
    _assert_return_code(cast_to_largest_integral_type(rc), sizeof(rc), \
                        cast_to_largest_integral_type(error), #rc, __FILE__, __LINE__)
#define assert_non_null(c) \
    _assert_true(cast_ptr_to_largest_integral_type(c), #c, __FILE__, __LINE__)
#define assert_null(c) \
    _assert_true(!(cast_ptr_to_largest_integral_type(c)), #c, __FILE__, __LINE__)
#define assert_ptr_equal(a, b) \
    _assert_int_equal(cast_ptr_to_largest_integral_type(a), \
                      cast_ptr_to_largest_integral_type(b), __FILE__, __LINE__)
#define assert_ptr_not_equal(a, b) \
    _assert_int_not_equal(cast_ptr_to_largest_integral_type(a), \
                          cast_ptr_to_largest_integral_type(b), __FILE__, __LINE__)
#define assert_int_equal(a, b) \
    _assert_int_equal(cast_to_largest_integral_type(a), \
                      cast_to_largest_integral_type(b), __FILE__, __LINE__)
#define assert_int_not_equal(a, b) \
    _assert_int_not_equal(cast_to_largest_integral_type(a), \
                          cast_to_largest_integral_type(b), __FILE__, __LINE__)
#define assert_float_equal(a, b, epsilon) \
    _assert_float_equal((float)a, (float)b, (float)epsilon, __FILE__, __LINE__)
#define assert_float_not_equal(a, b, epsilon) \
    _assert_float_not_equal((float)a, (float)b, (float)epsilon, __FILE__, __LINE__)
#define assert_string_equal(a, b) \
    _assert_string_equal((const char *)(a), (const char *)(b), __FILE__, __LINE__)
#define assert_string_not_equal(a, b) \
    _assert_string_not_equal((const char *)(a), (const char *)(b), __FILE__, __LINE__)
#define assert_memory_equal(a, b, size) \
    _assert_memory_equal((const void *)(a), (const void *)(b), size, __FILE__, __LINE__)
#define assert_memory_not_equal(a, b, size) \
    _assert_memory_not_equal((const void *)(a), (const void *)(b), size, __FILE__, __LINE__)
#define assert_in_range(value, minimum, maximum) \
    _assert_in_range(cast_to_largest_integral_type(value), \
                     cast_to_largest_integral_type(minimum), \
                     cast_to_largest_integral_type(maximum), __FILE__, __LINE__)
#define assert_not_in_range(value, minimum, maximum) \
    _assert_not_in_range(cast_to_largest_integral_type(value), \
                         cast_to_largest_integral_type(minimum), \
                         cast_to_largest_integral_type(maximum), __FILE__, __LINE__)
#define assert_in_set(value, values, number_of_values) \
    _assert_in_set(value, values, number_of_values, __FILE__, __LINE__)
#define assert_not_in_set(value, values, number_of_values) \
    _assert_not_in_set(value, values, number_of_values, __FILE__, __LINE__)

#define fail() _fail(__FILE__, __LINE__)
#define skip() _skip(__FILE__, __LINE__)
/* CMocka writes print_error("ERROR: " msg "\n", ##__VA_ARGS__); this form
 * prints the same without the GNU ## extension (msg must be a literal). */
#define fail_msg(...) do { \
    print_error("ERROR: " __VA_ARGS__); \
    print_error("\n"); \
    fail(); \
} while (0)

/* ---- tests and groups --------------------------------------------------- */
#define cmocka_unit_test(f) { #f, f, NULL, NULL, NULL }
#define cmocka_unit_test_setup(f, setup) { #f, f, setup, NULL, NULL }
#define cmocka_unit_test_teardown(f, teardown) { #f, f, NULL, teardown, NULL }
#define cmocka_unit_test_setup_teardown(f, setup, teardown) { #f, f, setup, teardown, NULL }
#define cmocka_unit_test_prestate(f, state) { #f, f, NULL, NULL, state }
#define cmocka_unit_test_prestate_setup_teardown(f, setup, teardown, state) \
    { #f, f, setup, teardown, state }

#define cmocka_run_group_tests(group_tests, group_setup, group_teardown) \
    _cmocka_run_group_tests(#group_tests, group_tests, \
                            sizeof(group_tests) / sizeof((group_tests)[0]), \
                            group_setup, group_teardown)
#define cmocka_run_group_tests_name(group_name, group_tests, group_setup, group_teardown) \
    _cmocka_run_group_tests(group_name, group_tests, \
                            sizeof(group_tests) / sizeof((group_tests)[0]), \
                            group_setup, group_teardown)

/* ---- allocation (plain newlib heap, no leak tracking) ------------------- */
#define test_malloc(size) _test_malloc(size, __FILE__, __LINE__)
#define test_calloc(num, size) _test_calloc(num, size, __FILE__, __LINE__)
#define test_realloc(ptr, size) _test_realloc(ptr, size, __FILE__, __LINE__)
#define test_free(ptr) _test_free(ptr, __FILE__, __LINE__)

/* ---- implementation entry points (as in CMocka) ------------------------- */
void _assert_true(const LargestIntegralType result, const char *const expression,
                  const char *const file, const int line);
void _assert_return_code(const LargestIntegralType result, size_t rlen,
                         const LargestIntegralType error, const char *const expression,
                         const char *const file, const int line);
void _assert_float_equal(const float a, const float b, const float epsilon,
                         const char *const file, const int line);
void _assert_float_not_equal(const float a, const float b, const float epsilon,
                             const char *const file, const int line);
void _assert_int_equal(const LargestIntegralType a, const LargestIntegralType b,
                       const char *const file, const int line);
void _assert_int_not_equal(const LargestIntegralType a, const LargestIntegralType b,
                           const char *const file, const int line);
void _assert_string_equal(const char *const a, const char *const b,
                          const char *const file, const int line);
void _assert_string_not_equal(const char *const a, const char *const b,
                              const char *const file, const int line);
void _assert_memory_equal(const void *const a, const void *const b, const size_t size,
                          const char *const file, const int line);
void _assert_memory_not_equal(const void *const a, const void *const b, const size_t size,
                              const char *const file, const int line);
void _assert_in_range(const LargestIntegralType value, const LargestIntegralType minimum,
                      const LargestIntegralType maximum, const char *const file,
                      const int line);
void _assert_not_in_range(const LargestIntegralType value, const LargestIntegralType minimum,
                          const LargestIntegralType maximum, const char *const file,
                          const int line);
void _assert_in_set(const LargestIntegralType value, const LargestIntegralType values[],
                    const size_t number_of_values, const char *const file, const int line);
void _assert_not_in_set(const LargestIntegralType value, const LargestIntegralType values[],
                        const size_t number_of_values, const char *const file,
                        const int line);
CMOCKA_NORETURN void _fail(const char *const file, const int line);
CMOCKA_NORETURN void _skip(const char *const file, const int line);

void *_test_malloc(const size_t size, const char *file, const int line);
void *_test_calloc(const size_t number_of_elements, const size_t size,
                   const char *file, const int line);
void *_test_realloc(void *ptr, const size_t size, const char *file, const int line);
void _test_free(void *const ptr, const char *file, const int line);

int _cmocka_run_group_tests(const char *group_name, const struct CMUnitTest *const tests,
                            const size_t num_tests, CMFixtureFunction group_setup,
                            CMFixtureFunction group_teardown);

void print_message(const char *const format, ...) CMOCKA_PRINTF_ATTRIBUTE(1, 2);
void print_error(const char *const format, ...) CMOCKA_PRINTF_ATTRIBUTE(1, 2);
void vprint_message(const char *const format, va_list args) CMOCKA_PRINTF_ATTRIBUTE(1, 0);
void vprint_error(const char *const format, va_list args) CMOCKA_PRINTF_ATTRIBUTE(1, 0);

void cmocka_set_message_output(enum cm_message_output output);

#ifdef __cplusplus
}
#endif

#endif /* AXC_M4_CMOCKA_H */
