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

/** @brief A 64-bit sum kept as two 32-bit words (low first): the same layout on 8-bit targets and
 * on 32/64-bit hosts, whatever their int64 alignment. */
typedef struct {
    uint32_t lo; /**< bits 0..31 */
    int32_t hi;  /**< bits 32..63 (two's complement) */
} qahrs_sum64_t;

/**
 * @brief Portable reference: s += p q, exact, for p and q in [-2^23, 2^23) (|p q| < 2^46); the sum
 * wraps modulo 2^64 as a two's complement int64 would.
 */
static inline void qahrs_acc_mul24_c(qahrs_sum64_t *s, const int32_t *p, const int32_t *q)
{
    const uint64_t v = ((uint64_t)(uint32_t)s->hi << 32 | s->lo) + (uint64_t)((int64_t)*p * *q);
    s->lo = (uint32_t)v;
    s->hi = (int32_t)(uint32_t)(v >> 32); /* modulo 2^32 (GCC) */
}

#if defined(QAHRS_AVR_KERNELS)
/* Assembly kernels, bit-exact with the *_c references above (port/avr/kernels/). */
/** @brief AVR kernel of qahrs_mul_q30_c() (Q2.30 product, round half up), bit-exact. */
int32_t qahrs_mul_q30_avr(int32_t a, int32_t b);
/** @brief AVR kernel of qahrs_mul_q16_c() (Q16.16 product, round half up), bit-exact. */
int32_t qahrs_mul_q16_avr(int32_t a, int32_t b);
/** @brief AVR kernel of qahrs_mul_q15x32_c() (32-bit x Q1.15, round half up), bit-exact. */
int32_t qahrs_mul_q15x32_avr(int32_t a, int16_t b);
#define qahrs_mul_q30(a, b)    qahrs_mul_q30_avr((a), (b))
#define qahrs_mul_q16(a, b)    qahrs_mul_q16_avr((a), (b))
#define qahrs_mul_q15x32(a, b) qahrs_mul_q15x32_avr((a), (b))
/** @brief AVR kernel of qahrs_acc_mul24_c() (exact 24 x 24-bit product added to a 64-bit sum;
 * 9 byte products, reads only the low 3 bytes of *p and *q), bit-exact on its domain. */
void qahrs_acc_mul24_avr(qahrs_sum64_t *s, const int32_t *p, const int32_t *q);
#define qahrs_acc_mul24(s, p, q) qahrs_acc_mul24_avr((s), (p), (q))
/** @brief Speed helper: 24-bit-operand Q2.30 product (C reference qahrs_mul_q30_24_c in
 * qahrs_vec.h), bit-exact. */
int32_t qahrs_mul_q30_24_avr(int32_t a, int32_t b);
#define qahrs_mul_q30_24(a, b) qahrs_mul_q30_24_avr((a), (b))
/** @brief Speed helper: qahrs_sumsq_q28() kernel (C reference qahrs_sumsq_q28_c, qahrs_vec.h). */
uint32_t qahrs_sumsq_q28_avr(const int32_t *c, uint8_t n);
#define QAHRS_SUMSQ_Q28_KERNEL(c, n) qahrs_sumsq_q28_avr((c), (n))
/** @brief Speed helper: rows 1 and 3 of R(q) (C reference qahrs_quat_rows13_c, qahrs_vec.h). */
void qahrs_quat_rows13_avr(const void *q, int32_t *r);
#define QAHRS_QUAT_ROWS13_KERNEL(q, r) qahrs_quat_rows13_avr((q), (r))
/** @brief Speed helper: block floating point to int16 (C reference qahrs_block_scale16_c,
 * qahrs_vec.h). */
void qahrs_block_scale16_avr(const int32_t *in, int16_t *out, uint8_t n, uint8_t bits);
#define QAHRS_BLOCK_SCALE16_KERNEL(i, o, n, b) qahrs_block_scale16_avr((i), (o), (n), (b))
/** @brief AVR kernel of qahrs_rsqrt_mant_fast() (C in qahrs_vec.c), bit-exact. */
uint16_t qahrs_rsqrt_mant_fast_avr(uint32_t m);
/** @brief AVR kernel of qahrs_rsqrt_mant() (C in qahrs_vec.c), bit-exact. */
int32_t qahrs_rsqrt_mant_avr(uint32_t m);
#define QAHRS_RSQRT_MANT_KERNELS 1
int qahrs_vec3_unit_q30_avr(const void *v, int32_t *u); /**< qahrs_vec3_unit_q30() kernel */
#define QAHRS_VEC3_UNIT_Q30_KERNEL 1
void qahrs_quat_renormalize_avr(void *q); /**< qahrs_quat_renormalize() kernel */
#define QAHRS_QUAT_RENORMALIZE_KERNEL 1
/** @brief Speed helper: AVR kernel of the Jacobian products J_z^T u + J_x^T v
 * (qahrs_quat_rows13_grad, C reference in qahrs_vec.h), bit-exact. */
void qahrs_quat_rows13_grad_avr(const int16_t *q, const int16_t *uv, int32_t *g, uint8_t with_v);
#define QAHRS_QUAT_ROWS13_GRAD_KERNEL(q, uv, g, f) qahrs_quat_rows13_grad_avr((q), (uv), (g), (f))

/** @brief Speed helper: AVR kernel of the Madgwick gradient step bdt g / |g|
 * (qahrs_grad_step, C reference in qahrs_vec.h), bit-exact. */
void qahrs_grad_step_avr(const int32_t *g, int32_t bdt, int32_t *step);
#define QAHRS_GRAD_STEP_KERNEL(g, b, s) qahrs_grad_step_avr((g), (b), (s))

void qahrs_quat_to_q15_avr(const void *q, int16_t *out); /**< qahrs_quat_to_q15() kernel */
#define QAHRS_QUAT_TO_Q15_KERNEL 1

/* 16 x 16 -> 32 products inline (18-19 cycles, no call; avr-gcc would call __mulsuhisi3 or
 * __umulhisi3). MULSU takes r16..r23 only, hence the "a" constraints. r1 is restored to zero. */
/** @brief Inline AVR signed x unsigned 16 x 16 -> 32 product, bit-exact with qahrs_mul16su_c(). */
static inline int32_t qahrs_mul16su_avr(int16_t a, uint16_t b)
{
    int32_t r;
    uint8_t t;
    __asm__("clr  %[t]\n\t"
            "mul  %A[a], %A[b]\n\t"
            "movw %A[r], r0\n\t"
            "mulsu %B[a], %B[b]\n\t"
            "movw %C[r], r0\n\t"
            "mul  %A[a], %B[b]\n\t"
            "add  %B[r], r0\n\t"
            "adc  %C[r], r1\n\t"
            "adc  %D[r], %[t]\n\t"
            "mulsu %B[a], %A[b]\n\t"
            "sbc  %D[r], %[t]\n\t"
            "add  %B[r], r0\n\t"
            "adc  %C[r], r1\n\t"
            "adc  %D[r], %[t]\n\t"
            "clr  __zero_reg__"
            : [r] "=&r"(r), [t] "=&r"(t)
            : [a] "a"(a), [b] "a"(b)
            : "r0");
    return r;
}

/** @brief Inline AVR unsigned 16 x 16 -> 32 product, bit-exact with qahrs_mul16u_c(). */
static inline uint32_t qahrs_mul16u_avr(uint16_t a, uint16_t b)
{
    uint32_t r;
    uint8_t t;
    __asm__("clr  %[t]\n\t"
            "mul  %A[a], %A[b]\n\t"
            "movw %A[r], r0\n\t"
            "mul  %B[a], %B[b]\n\t"
            "movw %C[r], r0\n\t"
            "mul  %A[a], %B[b]\n\t"
            "add  %B[r], r0\n\t"
            "adc  %C[r], r1\n\t"
            "adc  %D[r], %[t]\n\t"
            "mul  %B[a], %A[b]\n\t"
            "add  %B[r], r0\n\t"
            "adc  %C[r], r1\n\t"
            "adc  %D[r], %[t]\n\t"
            "clr  __zero_reg__"
            : [r] "=&r"(r), [t] "=&r"(t)
            : [a] "r"(a), [b] "r"(b)
            : "r0");
    return r;
}
/** @brief Inline AVR signed 16 x 16 -> 32 product, bit-exact with qahrs_mul16(). */
static inline int32_t qahrs_mul16_avr(int16_t a, int16_t b)
{
    int32_t r;
    uint8_t t;
    __asm__("clr  %[t]\n\t"
            "muls %B[a], %B[b]\n\t"
            "movw %C[r], r0\n\t"
            "mul  %A[a], %A[b]\n\t"
            "movw %A[r], r0\n\t"
            "mulsu %B[a], %A[b]\n\t"
            "sbc  %D[r], %[t]\n\t"
            "add  %B[r], r0\n\t"
            "adc  %C[r], r1\n\t"
            "adc  %D[r], %[t]\n\t"
            "mulsu %B[b], %A[a]\n\t"
            "sbc  %D[r], %[t]\n\t"
            "add  %B[r], r0\n\t"
            "adc  %C[r], r1\n\t"
            "adc  %D[r], %[t]\n\t"
            "clr  __zero_reg__"
            : [r] "=&r"(r), [t] "=&r"(t)
            : [a] "a"(a), [b] "a"(b)
            : "r0");
    return r;
}
#define QAHRS_MUL16_KERNEL(a, b) \
    (__builtin_constant_p(b) ? (int32_t)(a) * (int16_t)(b) : qahrs_mul16_avr((a), (b)))
#define qahrs_mul16su(a, b) qahrs_mul16su_avr((a), (b))
#define qahrs_mul16u(a, b)  qahrs_mul16u_avr((a), (b))
#else
#define qahrs_mul_q30(a, b)    qahrs_mul_q30_c((a), (b))
#define qahrs_mul_q16(a, b)    qahrs_mul_q16_c((a), (b))
#define qahrs_mul_q15x32(a, b) qahrs_mul_q15x32_c((a), (b))
#endif

/* avr-gcc only emits its 16 x 16 -> 32 multiply (__mulhisi3 and friends) when it can see that
 * both operands are 16-bit values; an operand cut out of a 32-bit word makes it fall back to the
 * 32 x 32 __mulsi3 (73 cycles). An empty asm pins the operands as 16-bit registers. It changes
 * no value: the C definition is the same on every target. */
#if defined(__AVR__) && defined(__GNUC__)
#define QAHRS_PIN16(v) __asm__("" : "+r"(v))
#else
#define QAHRS_PIN16(v) ((void)0)
#endif

/** @brief Exact 16 x 16 -> 32 signed product (never relies on int promotion). */
static inline int32_t qahrs_mul16(int16_t a, int16_t b)
{
#if defined(QAHRS_MUL16_KERNEL)
    return QAHRS_MUL16_KERNEL(a, b); /* bit-exact inline asm (AVR mapping block above) */
#else
    QAHRS_PIN16(a);
    QAHRS_PIN16(b);
    return (int32_t)a * (int32_t)b;
#endif
}

/* ---- Further primitives (core helper). Each has an exact portable definition `*_c`; the
 * unsuffixed name is a macro that a port may point at a bit-exact kernel (define it in the
 * AVR mapping block above, before this point); otherwise it falls back to the C reference. ---- */

/** @brief Exact signed x unsigned 16 x 16 -> 32 product: a * b, |result| < 2^31. */
static inline int32_t qahrs_mul16su_c(int16_t a, uint16_t b)
{
    QAHRS_PIN16(a);
    QAHRS_PIN16(b);
    return (int32_t)a * (int32_t)b;
}

/** @brief Exact unsigned 16 x 16 -> 32 product. */
static inline uint32_t qahrs_mul16u_c(uint16_t a, uint16_t b)
{
    QAHRS_PIN16(a);
    QAHRS_PIN16(b);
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

/** @brief Count of leading zero bits of a 32-bit word; qahrs_clz32(0) == 32.
 * Word and byte steps first (register moves on an 8-bit core), then bit steps on one byte. */
static inline uint8_t qahrs_clz32_c(uint32_t x)
{
    uint8_t n = 0;
    if (x == 0u) {
        return 32u;
    }
    if ((x >> 16) == 0u) {
        n = 16u;
        x <<= 16;
    }
    if ((x >> 24) == 0u) {
        n = (uint8_t)(n + 8u);
        x <<= 8;
    }
    uint8_t b = (uint8_t)(x >> 24);
    if (b < 0x10u) {
        n = (uint8_t)(n + 4u);
        b = (uint8_t)(b << 4);
    }
    if (b < 0x40u) {
        n = (uint8_t)(n + 2u);
        b = (uint8_t)(b << 2);
    }
    if (b < 0x80u) {
        n = (uint8_t)(n + 1u);
    }
    return n;
}

#ifndef qahrs_mul16su
#define qahrs_mul16su(a, b) qahrs_mul16su_c((a), (b))
#endif
#ifndef qahrs_acc_mul24
#define qahrs_acc_mul24(s, p, q) qahrs_acc_mul24_c((s), (p), (q))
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

/* Shifts by a run-time count: an 8-bit core has no barrel shifter and compilers emit one loop
 * iteration per bit; splitting the count into 16/8/4/2/1 steps costs at most ~30 cycles. */

/** @brief x * 2^s (modulo 2^32, like the hardware) for 0 <= s < 32, without undefined behaviour. */
static inline int32_t qahrs_shl32(int32_t x, uint8_t s)
{
    uint32_t u = (uint32_t)x;
    if (s & 16u) {
        u <<= 16;
    }
    if (s & 8u) {
        u <<= 8;
    }
    if (s & 4u) {
        u <<= 4;
    }
    if (s & 2u) {
        u <<= 2;
    }
    if (s & 1u) {
        u <<= 1;
    }
    return (int32_t)u;
}

/** @brief floor(x / 2^s) (arithmetic shift right) for 0 <= s < 32. */
static inline int32_t qahrs_sar32(int32_t x, uint8_t s)
{
    if (s & 16u) {
        x >>= 16;
    }
    if (s & 8u) {
        x >>= 8;
    }
    if (s & 4u) {
        x >>= 4;
    }
    if (s & 2u) {
        x >>= 2;
    }
    if (s & 1u) {
        x >>= 1;
    }
    return x;
}

/** @brief x * 2^-s: floor for s > 0, exact left shift for s <= 0 (-31 <= s <= 31). */
static inline int32_t qahrs_scale_pow2(int32_t x, int8_t s)
{
    return s > 0 ? qahrs_sar32(x, (uint8_t)s) : qahrs_shl32(x, (uint8_t)-s);
}

/** @brief round(x / 2^s) = floor(x / 2^s + 1/2), for 1 <= s <= 31; never overflows.
 * (Round, not floor, wherever a common mantissa feeds a direction: floor biases every component
 * by -1/2 LSB, i.e. along a fixed direction, which integrates into a slow rotation.) */
static inline int32_t qahrs_rshift_round32(int32_t x, uint8_t s)
{
    int32_t t = qahrs_sar32(x, (uint8_t)(s - 1u));
    return (t >> 1) + (t & 1);
}

/** @brief x * 2^-s: rounded (half up) for s > 0, exact left shift for s <= 0 (-31 <= s <= 31). */
static inline int32_t qahrs_scale_pow2_round(int32_t x, int8_t s)
{
    return s > 0 ? qahrs_rshift_round32(x, (uint8_t)s) : qahrs_shl32(x, (uint8_t)-s);
}

/** @brief floor(x / 2^15) by a word move and one bit shift (avr-gcc loops 15 times for x >> 15). */
static inline int32_t qahrs_sar15(int32_t x)
{
    return (int32_t)(((uint32_t)(x >> 16) << 1) | (uint32_t)((uint16_t)x >> 15));
}

/** @brief floor(x / 2^15) for unsigned x, as qahrs_sar15. */
static inline uint32_t qahrs_shr15(uint32_t x)
{
    return ((x >> 16) << 1) | (uint32_t)((uint16_t)x >> 15);
}

/** @brief Saturate to the int16 range: Q1.15 +1.0 becomes 32767 (error 2^-15). */
static inline int16_t qahrs_sat16(int32_t x)
{
    return x > 32767 ? (int16_t)32767 : (x < -32768 ? (int16_t)-32768 : (int16_t)x);
}

/** @brief Q2.30 -> Q1.15, rounded half up, saturated (+1.0 -> 32767). */
static inline qahrs_q15_t qahrs_q30_to_q15(qahrs_q30_t x)
{
    return qahrs_sat16(qahrs_sar15(x) + (int32_t)(((uint16_t)x >> 14) & 1u));
}

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_FIXED_H */
