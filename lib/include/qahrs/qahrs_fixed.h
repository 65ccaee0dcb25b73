/**
 * @file qahrs_fixed.h
 * @brief Fixed-point primitives of qahrs: the only place where products are formed.
 *
 * Every primitive has an exact definition in portable C here. A port may replace one by an
 * assembly kernel (port/avr/kernels/) that must return the identical bit pattern for every input;
 * the tests check that on the target. Right shifts of negative values are arithmetic (GCC's
 * documented behaviour); rounding is "round half up": floor(x / 2^s + 1/2).
 *
 * Formats (see qahrs_formats.h for the full list):
 *  - Q16.16 (`fix16_t`): public API values.
 *  - Q2.30 (`qahrs_q30_t`): unit quaternions and unit vectors, range [-2, 2).
 *  - Q1.15 (`qahrs_q15_t`): low-precision unit quantities, range [-1, 1).
 */
#ifndef QAHRS_FIXED_H
#define QAHRS_FIXED_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef int32_t qahrs_q30_t; /**< Q2.30 */
typedef int16_t qahrs_q15_t; /**< Q1.15 */

#define QAHRS_Q30_ONE ((int32_t)0x40000000L) /**< 1.0 in Q2.30 */

/** @brief Portable reference: round(a*b / 2^30), half up. Q2.30 x Q2.30 -> Q2.30. */
static inline int32_t qahrs_mul_q30_c(int32_t a, int32_t b)
{
    return (int32_t)(((int64_t)a * (int64_t)b + ((int64_t)1 << 29)) >> 30);
}

/** @brief Portable reference: round(a*b / 2^16), half up. Q16.16 x Q16.16 -> Q16.16. */
static inline int32_t qahrs_mul_q16_c(int32_t a, int32_t b)
{
    return (int32_t)(((int64_t)a * (int64_t)b + ((int64_t)1 << 15)) >> 16);
}

/** @brief Portable reference: round(a*b / 2^15), half up. (32-bit) x Q1.15 -> same format as a. */
static inline int32_t qahrs_mul_q15x32_c(int32_t a, int16_t b)
{
    return (int32_t)(((int64_t)a * (int64_t)b + ((int64_t)1 << 14)) >> 15);
}

#if defined(QAHRS_AVR_KERNELS)
/* Assembly kernels, bit-exact with the *_c references above (port/avr/kernels/). */
int32_t qahrs_mul_q30_avr(int32_t a, int32_t b);
int32_t qahrs_mul_q16_avr(int32_t a, int32_t b);
int32_t qahrs_mul_q15x32_avr(int32_t a, int16_t b);
#define qahrs_mul_q30(a, b)    qahrs_mul_q30_avr((a), (b))
#define qahrs_mul_q16(a, b)    qahrs_mul_q16_avr((a), (b))
#define qahrs_mul_q15x32(a, b) qahrs_mul_q15x32_avr((a), (b))
#else
#define qahrs_mul_q30(a, b)    qahrs_mul_q30_c((a), (b))
#define qahrs_mul_q16(a, b)    qahrs_mul_q16_c((a), (b))
#define qahrs_mul_q15x32(a, b) qahrs_mul_q15x32_c((a), (b))
#endif

/** @brief Exact 16 x 16 -> 32 signed product (never relies on int promotion). */
static inline int32_t qahrs_mul16(int16_t a, int16_t b)
{
    return (int32_t)a * (int32_t)b;
}

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_FIXED_H */
