/* float64 -> float32 by integer arithmetic, so that loading a parameter file
   on a single-precision FPU (Cortex-M4F) needs no soft-double library. */
#include <string.h>
#include "internal.h"

int axc__f64_to_f32(double value, float *out)
{
    uint64_t b;
    memcpy(&b, &value, sizeof b);
    const uint32_t sign = (uint32_t)(b >> 63) << 31;
    const int32_t exponent = (int32_t)((b >> 52) & 0x7FFu);
    const uint64_t mantissa = b & 0xFFFFFFFFFFFFFull;
    uint32_t bits;

    if (exponent == 0x7FF) return AXC_E_NONFINITE_PARAM;
    if (exponent == 0) {
        bits = sign; /* zero or a double subnormal: far below float's range */
    } else {
        const uint64_t m = mantissa | (1ull << 52);      /* 53 significant bits */
        const int32_t e = exponent - 1023 + 127;          /* float biased exponent */
        /* Normal floats keep 24 bits (shift 29); subnormals keep fewer. */
        const int32_t shift = (e >= 1) ? 29 : 29 + 1 - e;
        uint64_t keep = 0;
        if (shift < 64) {
            const uint64_t rest = m & ((1ull << shift) - 1u);
            const uint64_t half = 1ull << (shift - 1);
            keep = m >> shift;
            if (rest > half || (rest == half && (keep & 1u))) ++keep; /* to even */
        }
        if (e >= 1) {
            int32_t fe = e;
            if (keep == (1ull << 24)) { keep >>= 1; ++fe; }
            if (fe >= 255) return AXC_E_PARAM_RANGE;
            bits = sign | ((uint32_t)fe << 23) | ((uint32_t)keep & 0x7FFFFFu);
        } else {
            /* keep <= 2^23; 2^23 carries into the smallest normal exponent. */
            bits = sign | (uint32_t)keep;
        }
    }
    memcpy(out, &bits, sizeof *out);
    return AXC_OK;
}

int axc__f64_is_zero(double value)
{
    uint64_t b;
    memcpy(&b, &value, sizeof b);
    return (b << 1) == 0u;
}
