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

/* ---- Further primitives (core helper). Each has an exact portable definition `*_c`; the
 * unsuffixed name is a macro that a port may point at a bit-exact kernel (define it in the
 * AVR mapping block above, before this point); otherwise it falls back to the C reference. ---- */

/** @brief Exact signed x unsigned 16 x 16 -> 32 product: a * b, |result| < 2^31. */
static inline int32_t qahrs_mul16su_c(int16_t a, uint16_t b)
{
    return (int32_t)a * (int32_t)b;
}

/** @brief Exact unsigned 16 x 16 -> 32 product. */
static inline uint32_t qahrs_mul16u_c(uint16_t a, uint16_t b)
{
    return (uint32_t)a * (uint32_t)b;
}

/**
 * @brief Portable reference: round((a0*b0 + a1*b1 + a2*b2) / 2^30), half up, with an exact
 * 64-bit sum (one rounding instead of three). Q2.30 . Q2.30 -> Q2.30; the caller guarantees the
 * result fits in int32.
 */
static inline int32_t qahrs_dot3_q30_c(const int32_t a[3], const int32_t b[3])
{
    int64_t s = (int64_t)a[0] * b[0] + (int64_t)a[1] * b[1] + (int64_t)a[2] * b[2];
    return (int32_t)((s + ((int64_t)1 << 29)) >> 30);
}

/** @brief Count of leading zero bits of a 32-bit word; qahrs_clz32(0) == 32. */
static inline uint8_t qahrs_clz32_c(uint32_t x)
{
    uint8_t n = 0;
    if (x == 0u) {
        return 32u;
    }
    if ((x & 0xFFFF0000u) == 0u) {
        n = (uint8_t)(n + 16u);
        x <<= 16;
    }
    if ((x & 0xFF000000u) == 0u) {
        n = (uint8_t)(n + 8u);
        x <<= 8;
    }
    if ((x & 0xF0000000u) == 0u) {
        n = (uint8_t)(n + 4u);
        x <<= 4;
    }
    if ((x & 0xC0000000u) == 0u) {
        n = (uint8_t)(n + 2u);
        x <<= 2;
    }
    if ((x & 0x80000000u) == 0u) {
        n = (uint8_t)(n + 1u);
    }
    return n;
}

#ifndef qahrs_mul16su
#define qahrs_mul16su(a, b) qahrs_mul16su_c((a), (b))
#endif
#ifndef qahrs_mul16u
#define qahrs_mul16u(a, b) qahrs_mul16u_c((a), (b))
#endif
#ifndef qahrs_dot3_q30
#define qahrs_dot3_q30(a, b) qahrs_dot3_q30_c((a), (b))
#endif
#ifndef qahrs_clz32
#define qahrs_clz32(x) qahrs_clz32_c(x)
#endif

/* ---- Exact helpers that form no product (no kernels needed). ---- */

/** @brief |x| as uint32 (exact also for INT32_MIN). */
static inline uint32_t qahrs_abs32(int32_t x)
{
    return x < 0 ? 0u - (uint32_t)x : (uint32_t)x;
}

/** @brief x * 2^s for 0 <= s < 32 without undefined behaviour (wraps like the hardware). */
static inline int32_t qahrs_shl32(int32_t x, uint8_t s)
{
    return (int32_t)((uint32_t)x << s);
}

/** @brief round(x / 2^s) = floor(x / 2^s + 1/2), for 1 <= s <= 31; never overflows. */
static inline int32_t qahrs_rshift_round32(int32_t x, uint8_t s)
{
    return (x >> s) + ((x >> (s - 1)) & 1);
}

/** @brief Saturate to the int16 range: Q1.15 +1.0 becomes 32767 (error 2^-15). */
static inline int16_t qahrs_sat16(int32_t x)
{
    return x > 32767 ? (int16_t)32767 : (x < -32768 ? (int16_t)-32768 : (int16_t)x);
}

/** @brief Q2.30 -> Q1.15, rounded half up, saturated (+1.0 -> 32767). */
static inline qahrs_q15_t qahrs_q30_to_q15(qahrs_q30_t x)
{
    return qahrs_sat16((x >> 15) + ((x >> 14) & 1));
}

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_FIXED_H */
