// host_asserts.hpp — numeric assertions for the C++ host tests that print
// the value and the limit when they fail. Include after <cmocka.h>.
#pragma once

#include <cmath>

#define assert_near(value, expected, tol)                                                                    \
    do {                                                                                                     \
        const double v_ = (value), e_ = (expected);                                                          \
        if (!(std::fabs(v_ - e_) <= (tol))) fail_msg("%s = %.6g, expected %.6g +- %g", #value, v_, e_, double(tol)); \
    } while (0)
#define assert_below(value, limit)                                                            \
    do {                                                                                      \
        const double v_ = (value);                                                            \
        if (!(v_ <= (limit))) fail_msg("%s = %.6g exceeds %.6g", #value, v_, double(limit)); \
    } while (0)
#define assert_above(value, limit)                                                            \
    do {                                                                                      \
        const double v_ = (value);                                                            \
        if (!(v_ >= (limit))) fail_msg("%s = %.6g is below %.6g", #value, v_, double(limit)); \
    } while (0)

// True in an ASan build (make test SAN=1). The statistical tests then run
// their code on fewer seeds: the sanitizers look for memory and undefined-
// behaviour errors, which every seed exercises alike, and five times slower
// repeats would not find more of them.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitizerBuild = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kSanitizerBuild = true;
#else
constexpr bool kSanitizerBuild = false;
#endif
#else
constexpr bool kSanitizerBuild = false;
#endif
