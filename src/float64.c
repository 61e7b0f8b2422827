/* float64 -> float32 by integer arithmetic, so that loading a parameter file
   on a single-precision FPU (Cortex-M4F) needs no soft-double library.
   Values below float's normal range (|x| < 2^-126, ~1.2e-38) become signed
   zero: the runtime never needs subnormal parameters. */
#include <string.h>
#include "internal.h"

int axc__f64_to_f32(double value, float *out)
{
    uint64_t b;
    memcpy(&b, &value, sizeof b);
    const uint32_t sign = (uint32_t)(b >> 63) << 31;
    const int32_t e = (int32_t)((b >> 52) & 0x7FFu) - 1023 + 127; /* float exponent */
    /* 24 significant bits kept of 53, rounded to nearest even */
    const uint64_t m = (b & 0xFFFFFFFFFFFFFull) | (1ull << 52);
    const uint64_t rest = m & 0x1FFFFFFFu, half = 0x10000000u;
    uint32_t keep = (uint32_t)(m >> 29);
    if (e == 0x7FF - 1023 + 127) return AXC_E_NONFINITE_PARAM;
    if (rest > half || (rest == half && (keep & 1u))) ++keep;
    /* a carry out of 24 bits is exactly the next power of two */
    const int32_t fe = e + (keep >> 24);
    uint32_t bits = sign | ((uint32_t)fe << 23) | (keep & 0x7FFFFFu);
    if (fe >= 255) return AXC_E_PARAM_RANGE;
    if (e < 1) bits = sign; /* below float's normal range: signed zero */
    memcpy(out, &bits, sizeof *out);
    return AXC_OK;
}

int axc__f64_is_zero(double value)
{
    uint64_t b;
    memcpy(&b, &value, sizeof b);
    return (b << 1) == 0u;
}
