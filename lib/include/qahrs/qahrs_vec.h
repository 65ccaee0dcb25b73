/**
 * @file qahrs_vec.h
 * @brief Vector and quaternion operations, reciprocal square root and normalisation (fixed point).
 *
 * Formats are listed in qahrs_formats.h. Vectors of the public API are Q16.16 (`qahrs_vec3_t`);
 * unit vectors come out as Q1.15 (fast, for the gradient step) or Q2.30 (precise); quaternions
 * are Q2.30 (`qahrs_quat_t`).
 *
 * Normalisation never overflows: a vector is first scaled by a power of two chosen from the
 * leading-zero count of its largest component (block floating point), then squared. Every
 * Q16.16 input is accepted, including components of +-32767 and INT32_MIN. A zero vector is
 * reported as QAHRS_ERR_DEGENERATE (with a zero result), never divided by.
 *
 * Reciprocal square root: a 193-entry uint16 table of 1/sqrt(x) over x in [1/4, 1] (386 bytes,
 * QAHRS_PROGMEM) with linear interpolation gives |relative error| < 3.2e-5 ("fast", 15 bits);
 * one Newton step in 32-bit arithmetic brings it below 3e-9 ("precise", 28.5 bits). The test
 * tests/core/test_vec.c measures and prints both bounds over the whole input range.
 */
#ifndef QAHRS_VEC_H
#define QAHRS_VEC_H

#include <stddef.h>

#include "qahrs/qahrs_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/**
 * @brief Q2.30 x Q2.30 -> Q2.30 from the top 24 bits of each operand (portable reference):
 * low 32 bits of round(((a >> 8) * (b >> 8)) / 2^14), arithmetic shifts, half up.
 *
 * The operands' low bytes are dropped (relative error < 2^-22 per operand, |error| < 2^-22 for
 * unit-size operands), which is enough for the Madgwick objective values (measured: fixed vs
 * double max 0.023 deg); on AVR the kernel needs 9 byte products instead of the 16 of
 * qahrs_mul_q30() (port/avr/kernels/qahrs_mul24_avr.S, bit-exact with this definition).
 */
static inline int32_t qahrs_mul_q30_24_c(int32_t a, int32_t b)
{
    return (int32_t)(((int64_t)(a >> 8) * (int64_t)(b >> 8) + ((int64_t)1 << 13)) >> 14);
}
#ifndef qahrs_mul_q30_24
#define qahrs_mul_q30_24(a, b) qahrs_mul_q30_24_c((a), (b))
#endif

/**
 * @brief Rows 1 and 3 of the rotation matrix R(q) (sensor -> earth) of a unit quaternion,
 * Q2.30, from nine qahrs_mul_q30_24() products (portable reference), modulo 2^32:
 * r[0..2] = [1 - 2(y^2 + z^2), 2(xy - wz), 2(xz + wy)], r[3..5] = [2(xz - wy), 2(yz + wx),
 * 1 - 2(x^2 + y^2)]. Precision: |error| < 2^-20 per entry for a unit q (24-bit operands).
 * qahrs_quat_rows13() is this, or on AVR a bit-exact kernel (port/avr/kernels/qahrs_rows_avr.S).
 */
static inline void qahrs_quat_rows13_c(const qahrs_quat_t *q, int32_t r[6])
{
    const uint32_t xx = (uint32_t)qahrs_mul_q30_24_c(q->x, q->x);
    const uint32_t yy = (uint32_t)qahrs_mul_q30_24_c(q->y, q->y);
    const uint32_t zz = (uint32_t)qahrs_mul_q30_24_c(q->z, q->z);
    const uint32_t xy = (uint32_t)qahrs_mul_q30_24_c(q->x, q->y);
    const uint32_t xz = (uint32_t)qahrs_mul_q30_24_c(q->x, q->z);
    const uint32_t yz = (uint32_t)qahrs_mul_q30_24_c(q->y, q->z);
    const uint32_t wx = (uint32_t)qahrs_mul_q30_24_c(q->w, q->x);
    const uint32_t wy = (uint32_t)qahrs_mul_q30_24_c(q->w, q->y);
    const uint32_t wz = (uint32_t)qahrs_mul_q30_24_c(q->w, q->z);
    r[0] = (int32_t)(0x40000000u - ((yy + zz) << 1));
    r[1] = (int32_t)((xy - wz) << 1);
    r[2] = (int32_t)((xz + wy) << 1);
    r[3] = (int32_t)((xz - wy) << 1);
    r[4] = (int32_t)((yz + wx) << 1);
    r[5] = (int32_t)(0x40000000u - ((xx + yy) << 1));
}
#if defined(QAHRS_QUAT_ROWS13_KERNEL)
#define qahrs_quat_rows13(q, r) QAHRS_QUAT_ROWS13_KERNEL((q), (r))
#else
#define qahrs_quat_rows13(q, r) qahrs_quat_rows13_c((q), (r))
#endif

/**
 * @brief Block floating point (portable reference): n int32 values to int16 mantissas sharing
 * one power of two, the largest |mantissa| in [2^(bits-1), 2^bits] (1 <= bits <= 15):
 * s = bitlength(OR |in_i|) - bits, out_i = round(in_i / 2^s) (half up, see
 * qahrs_scale_pow2_round()) for s > 0, in_i * 2^-s for s <= 0 (low 16 bits). Rounding, not floor:
 * a floor bias points in a fixed direction. qahrs_block_scale16() is this, or on AVR a bit-exact
 * kernel (port/avr/kernels/qahrs_block_avr.S).
 */
static inline void qahrs_block_scale16_c(const int32_t *in, int16_t *out, uint8_t n, uint8_t bits)
{
    uint32_t m = 0;
    for (uint8_t i = 0; i < n; i++) {
        m |= qahrs_abs32(in[i]);
    }
    const int8_t s = (int8_t)((int8_t)(32 - (int8_t)qahrs_clz32(m)) - (int8_t)bits);
    for (uint8_t i = 0; i < n; i++) {
        out[i] = (int16_t)qahrs_scale_pow2_round(in[i], s);
    }
}
#if defined(QAHRS_BLOCK_SCALE16_KERNEL)
#define qahrs_block_scale16(i, o, n, b) QAHRS_BLOCK_SCALE16_KERNEL((i), (o), (n), (b))
#else
#define qahrs_block_scale16(i, o, n, b) qahrs_block_scale16_c((i), (o), (n), (b))
#endif

/**
 * @brief Halved gradient over q of u . r3(q) (+ v . r1(q) when with_v), the Madgwick Jacobian
 * products J_z^T u (+ J_x^T v), from a Q1.15 q = [w x y z] and 16-bit uv = [u0 u1 u2 v0 v1 v2]
 * (portable reference): exact sums of 16 x 16 products modulo 2^32 (the doubled 2 u2, 2 v0 are
 * int16 products too):
 * g0 = x u1 - y u0 (+ y v2 - z v1), g1 = z u0 + w u1 - x 2u2 (+ y v1 + z v2),
 * g2 = z u1 - w u0 - y 2u2 (+ x v1 + w v2 - y 2v0), g3 = x u0 + y u1 (+ x v2 - w v1 - z 2v0).
 * qahrs_quat_rows13_grad() is this, or on AVR a bit-exact kernel (port/avr/kernels/qahrs_jt_avr.S).
 */
static inline void qahrs_quat_rows13_grad_c(const int16_t q[4], const int16_t *uv, int32_t g[4],
                                            uint8_t with_v)
{
    const int16_t w = q[0], x = q[1], y = q[2], z = q[3];
    const int16_t u2x2 = (int16_t)(uint16_t)((uint16_t)uv[2] << 1);
#define QAHRS_M16U(a, b) ((uint32_t)qahrs_mul16((a), (b)))
    uint32_t g0 = QAHRS_M16U(x, uv[1]) - QAHRS_M16U(y, uv[0]);
    uint32_t g1 = QAHRS_M16U(z, uv[0]) + QAHRS_M16U(w, uv[1]) - QAHRS_M16U(x, u2x2);
    uint32_t g2 = QAHRS_M16U(z, uv[1]) - QAHRS_M16U(w, uv[0]) - QAHRS_M16U(y, u2x2);
    uint32_t g3 = QAHRS_M16U(x, uv[0]) + QAHRS_M16U(y, uv[1]);
    if (with_v) { /* uv[3..5] are read only here: a u-only caller passes 3 values */
        const int16_t v0x2 = (int16_t)(uint16_t)((uint16_t)uv[3] << 1);
        g0 += QAHRS_M16U(y, uv[5]) - QAHRS_M16U(z, uv[4]);
        g1 += QAHRS_M16U(y, uv[4]) + QAHRS_M16U(z, uv[5]);
        g2 += QAHRS_M16U(x, uv[4]) + QAHRS_M16U(w, uv[5]) - QAHRS_M16U(y, v0x2);
        g3 += QAHRS_M16U(x, uv[5]) - QAHRS_M16U(w, uv[4]) - QAHRS_M16U(z, v0x2);
    }
#undef QAHRS_M16U
    g[0] = (int32_t)g0;
    g[1] = (int32_t)g1;
    g[2] = (int32_t)g2;
    g[3] = (int32_t)g3;
}
#if defined(QAHRS_QUAT_ROWS13_GRAD_KERNEL)
#define qahrs_quat_rows13_grad(q, uv, g, f) QAHRS_QUAT_ROWS13_GRAD_KERNEL((q), (uv), (g), (f))
#else
#define qahrs_quat_rows13_grad(q, uv, g, f) qahrs_quat_rows13_grad_c((q), (uv), (g), (f))
#endif

/** @brief Input of qahrs_quat_add_dtheta16_c(): the rotation increment and the Q1.15 copy of q. */
typedef struct {
    int32_t t[3];  /**< half rotation angle w dt / 2 per axis (Q2.30 rad) */
    int16_t qs[4]; /**< q as Q1.15 (w, x, y, z), e.g. from qahrs_quat_to_q15() */
} qahrs_dtheta_t;

/**
 * @brief Portable reference of qahrs_sumsq_q28(): with |c_i| = h 2^16 + l (unsigned halves),
 * sum of h^2 + floor((h l + 2^14) / 2^15), modulo 2^32 (the l^2 / 2^32 term is dropped).
 * On AVR qahrs_sumsq_q28() is an assembly kernel bit-exact with this
 * (port/avr/kernels/qahrs_sumsq_avr.S).
 */
static inline uint32_t qahrs_sumsq_q28_c(const int32_t *c, uint8_t n)
{
    uint32_t acc = 0;
    for (uint8_t i = 0; i < n; i++) {
        const uint32_t a = qahrs_abs32(c[i]);
        const uint16_t h = (uint16_t)(a >> 16), l = (uint16_t)a;
        acc += qahrs_mul16u(h, h) + qahrs_shr15(qahrs_mul16u(h, l) + 0x4000u);
    }
    return acc;
}

/**
 * @brief Fast 1/sqrt of a normalised mantissa.
 * @param m  x = m / 2^32 with m in [2^30, 2^32), i.e. x in [1/4, 1).
 * @return 1/sqrt(x) in unsigned Q1.15, (32768, 65535]; |relative error| < 3.2e-5.
 */
uint16_t qahrs_rsqrt_mant_fast(uint32_t m);

/**
 * @brief Precise 1/sqrt of a normalised mantissa (table + one Newton step).
 * @param m  x = m / 2^32 with m in [2^30, 2^32).
 * @return 1/sqrt(x) in Q2.30, (2^30, 2^31 - 1]; |relative error| < 3e-9.
 */
int32_t qahrs_rsqrt_mant(uint32_t m);

/**
 * @brief Madgwick gradient step (portable reference): step = bdt g / |g| in the format of bdt
 * (Q2.30 in the filter), for any int32 g (g = 0: step = 0), 0 <= bdt. g is block scaled to 14-bit
 * mantissas c (qahrs_block_scale16(g, c, 4, 14), rounded), s2 = sum c_i^2 in [2^26, 2^30],
 * k = clz(s2) & ~1 (0, 2 or 4), y = qahrs_rsqrt_mant_fast(s2 << k), kq = mul_q15x32(bdt, y >> 1),
 * step_i = mul_q15x32(kq, c_i) << k/2 (modulo 2^32).
 * qahrs_grad_step() is this, or on AVR a bit-exact kernel (port/avr/kernels/qahrs_gstep_avr.S).
 */
static inline void qahrs_grad_step_c(const int32_t g[4], int32_t bdt, int32_t step[4])
{
    int16_t c[4];
    qahrs_block_scale16(g, c, 4u, 14u);
    uint32_t s2 = 0;
    for (uint8_t i = 0; i < 4u; i++) {
        s2 += (uint32_t)qahrs_mul16(c[i], c[i]);
    }
    if (s2 == 0u) { /* g = 0: no step (the filter then needs no test of its own) */
        step[0] = step[1] = step[2] = step[3] = 0;
        return;
    }
    const uint8_t k = (uint8_t)(qahrs_clz32(s2) & 0xFEu);
    const uint16_t y = qahrs_rsqrt_mant_fast((uint32_t)qahrs_shl32((int32_t)s2, k));
    const int32_t kq = qahrs_mul_q15x32(bdt, (int16_t)(y >> 1));
    for (uint8_t i = 0; i < 4u; i++) {
        const uint32_t p = (uint32_t)qahrs_mul_q15x32(kq, c[i]);
        step[i] = (int32_t)(k == 2u ? p << 1 : (k == 0u ? p : p << 2));
    }
}
#if defined(QAHRS_GRAD_STEP_KERNEL)
#define qahrs_grad_step(g, b, s) QAHRS_GRAD_STEP_KERNEL((g), (b), (s))
#else
#define qahrs_grad_step(g, b, s) qahrs_grad_step_c((g), (b), (s))
#endif

/**
 * @brief 1/sqrt(x) for x in Q2.30 (x > 0), result in Q16.16, saturated at INT32_MAX
 * (x < 2^-32). Precise variant. @return 0 for x <= 0.
 */
fix16_t qahrs_rsqrt_q30(qahrs_q30_t x);

/** @brief sqrt(x) for x in Q2.30 (x >= 0, i.e. [0, 2)), result Q2.30 (relative error < 1e-8). */
qahrs_q30_t qahrs_sqrt_q30(qahrs_q30_t x);

/* ---- Madgwick gradient path, field-length-free MARG objective and IMU objective ----------- */

/**
 * @brief Gravity objective of the Madgwick IMU step (portable reference): f_g = r3(q) - a in
 * Q3.29 (a Q2.30 product equals twice the value in Q3.29), from six qahrs_mul_q30_24() products,
 * modulo 2^32: fg[0] = xz - wy - (a0 >> 1), fg[1] = yz + wx - (a1 >> 1),
 * fg[2] = 2^29 - xx - yy - (a2 >> 1). qahrs_imu_objective() is this, or on AVR a bit-exact
 * kernel (port/avr/kernels/qahrs_rows_avr.S, second entry).
 */
static inline void qahrs_imu_objective_c(const qahrs_quat_t *q, const int32_t a[3], int32_t fg[3])
{
    const uint32_t xz = (uint32_t)qahrs_mul_q30_24_c(q->x, q->z);
    const uint32_t wy = (uint32_t)qahrs_mul_q30_24_c(q->w, q->y);
    const uint32_t yz = (uint32_t)qahrs_mul_q30_24_c(q->y, q->z);
    const uint32_t wx = (uint32_t)qahrs_mul_q30_24_c(q->w, q->x);
    const uint32_t xx = (uint32_t)qahrs_mul_q30_24_c(q->x, q->x);
    const uint32_t yy = (uint32_t)qahrs_mul_q30_24_c(q->y, q->y);
    fg[0] = (int32_t)(xz - wy - (uint32_t)(a[0] >> 1));
    fg[1] = (int32_t)(yz + wx - (uint32_t)(a[1] >> 1));
    fg[2] = (int32_t)(0x20000000u - xx - yy - (uint32_t)(a[2] >> 1));
}
#if defined(QAHRS_AVR_KERNELS)
/** @brief AVR kernel of qahrs_imu_objective_c() (port/avr/kernels/qahrs_rows_avr.S), bit-exact. */
void qahrs_imu_objective_avr(const void *q, const int32_t *a, int32_t *fg);
#define qahrs_imu_objective(q, a, fg) qahrs_imu_objective_avr((q), (a), (fg))
#else
#define qahrs_imu_objective(q, a, fg) qahrs_imu_objective_c((q), (a), (fg))
#endif

/**
 * @brief The Newton-step correction of qahrs_rsqrt_mant_nr16_c() and qahrs_sqrt_q30_nr_c()
 * (portable reference; on AVR the macro of port/avr/kernels/qahrs_nr16.inc): d y0 / 2^16 from one
 * 16 x 16 product, (mul16su((int16_t)((d + 2) >> 2), y0) + 2^13) >> 14, d modulo 2^32.
 */
static inline int32_t qahrs_nr16_corr_c(uint32_t d, uint16_t y0)
{
    return (qahrs_mul16su((int16_t)(uint16_t)((d + 2u) >> 2), y0) + 8192) >> 14;
}

/**
 * @brief 1/sqrt of a normalised mantissa (portable reference), qahrs_rsqrt_mant() with the last
 * of its three 32 x 16 products (the correction, |d| < 2^17) as one 16 x 16 product:
 * y0 = qahrs_rsqrt_mant_fast(m), e = y0 - 2^15, x = m >> 2, t1 = x + mul_q15x32(x, e),
 * t2 = t1 + mul_q15x32(t1, e), d = 2^30 - t2, corr = (mul16su((int16_t)((d + 2) >> 2), y0)
 * + 2^13) >> 14 (= d y0 / 2^16, modulo 2^32), y1 = (y0 << 15) + corr (unsigned), saturated at
 * 2^31 - 1. Q2.30, relative error ~1e-9. On AVR inline in port/avr/kernels/qahrs_unitnr_avr.S.
 */
static inline int32_t qahrs_rsqrt_mant_nr16_c(uint32_t m)
{
    const uint16_t y0 = qahrs_rsqrt_mant_fast(m);
    const int16_t e = (int16_t)(y0 - 32768u);
    const int32_t x = (int32_t)(m >> 2);
    const int32_t t1 = (int32_t)((uint32_t)x + (uint32_t)qahrs_mul_q15x32(x, e));
    const int32_t t2 = (int32_t)((uint32_t)t1 + (uint32_t)qahrs_mul_q15x32(t1, e));
    const uint32_t d = (uint32_t)QAHRS_Q30_ONE - (uint32_t)t2;
    const int32_t corr = qahrs_nr16_corr_c(d, y0);
    const uint32_t y1 = ((uint32_t)y0 << 15) + (uint32_t)corr;
    return y1 > 0x7FFFFFFFu ? (int32_t)0x7FFFFFFF : (int32_t)y1;
}

/**
 * @brief Unit vector in Q2.30 for the Madgwick filter: the steps of qahrs_vec3_unit_q30() with
 * 24-bit final products (qahrs_mul_q30_24()) and the common factor 1/|c| from
 * qahrs_rsqrt_mant_nr16_c() (the same to ~1e-9) instead of qahrs_rsqrt_mant():
 * c = the largest |component| shifted into [2^30, 2^31) (v >> 1 for clz 0), n28 =
 * qahrs_sumsq_q28(c, 3), k = clz(n28) & ~1, y = qahrs_rsqrt_mant_nr16_c(n28 << k),
 * kk = round(y / 2^(2 - k/2)), u_i = qahrs_mul_q30_24(c_i, kk). On AVR a bit-exact kernel
 * (port/avr/kernels/qahrs_unitnr_avr.S, its own section: the THF firmware keeps only
 * qahrs_vec3_unit_q30).
 * @return QAHRS_OK, or QAHRS_ERR_DEGENERATE for a zero vector (u set to 0).
 */
int qahrs_vec3_unit_nr(const qahrs_vec3_t *v, qahrs_q30_t u[3]);

/** @brief A vector scaled by a power of two for qahrs_marg_objective_l() (see qahrs_vec3_prep()). */
typedef struct {
    int32_t c[3];  /**< the vector times 2^s, largest |component| in [2^29, 2^30] (Q2.30: [1/2, 1]) */
    uint32_t n28;  /**< qahrs_sumsq_q28(c, 3): |c|^2 in Q4.28, in [2^26, 3 * 2^28) */
} qahrs_vec3_prep_t;

/**
 * @brief Scale a Q16.16 vector by a power of two (no rounding for inputs below 2^29) and form its
 * squared length, the input of qahrs_marg_objective_l() instead of a unit vector: with
 * z = clz(OR |v_i|), c_i = v_i * 2^(z - 2) for z >= 2, else v_i >> (2 - z) (arithmetic);
 * n28 = qahrs_sumsq_q28(c, 3). No square root, no product of c. On AVR a bit-exact kernel
 * (port/avr/kernels/qahrs_prep_avr.S).
 * @return QAHRS_OK, or QAHRS_ERR_DEGENERATE for a zero vector (p zeroed).
 */
int qahrs_vec3_prep(const qahrs_vec3_t *v, qahrs_vec3_prep_t *p);

/**
 * @brief sqrt(x) for x in Q2.30 (portable reference), result Q2.30, 0 for x <= 0: one Newton
 * (Heron) step on the fast table rsqrt instead of the precise rsqrt and a full product
 * (qahrs_sqrt_q30()): k = clz(x) & ~1, t = (x << k) >> 2 (in [2^28, 2^30)),
 * y0 = qahrs_rsqrt_mant_fast(x << k), e = y0 - 2^15, s0 = t + mul_q15x32(t, e) (~ sqrt(t)),
 * r = t - mul_q30(s0, s0), s1 = s0 + ((mul16su((int16_t)((r + 2) >> 2), y0) + 2^13) >> 14)
 * (|r| < 2^17 from the table bound, modulo 2^32); sqrt(x) = s1 2^(1 - k/2) (rounded half up
 * for k >= 4). Relative error ~1e-9 (the residual of one step on a 3.2e-5 start, and the
 * rounding of r), against ~1e-8 for qahrs_sqrt_q30(); on AVR a local routine of
 * port/avr/kernels/qahrs_objl_avr.S (global entry qahrs_sqrt_q30_nr_avr, bit-exact).
 */
static inline int32_t qahrs_sqrt_q30_nr_c(int32_t x)
{
    if (x <= 0) {
        return 0;
    }
    const uint8_t k = (uint8_t)(qahrs_clz32((uint32_t)x) & 0xFEu);
    const uint32_t mm = (uint32_t)x << k;
    const uint16_t y0 = qahrs_rsqrt_mant_fast(mm);
    const int16_t e = (int16_t)(y0 - 32768u);
    const int32_t t = (int32_t)(mm >> 2);
    const int32_t s0 = (int32_t)((uint32_t)t + (uint32_t)qahrs_mul_q15x32(t, e));
    const int32_t r = (int32_t)((uint32_t)t - (uint32_t)qahrs_mul_q30(s0, s0));
    const int32_t corr = qahrs_nr16_corr_c((uint32_t)r, y0);
    const int32_t s1 = (int32_t)((uint32_t)s0 + (uint32_t)corr);
    if (k == 0u) {
        return (int32_t)((uint32_t)s1 << 1);
    }
    if (k == 2u) {
        return s1;
    }
    return qahrs_rshift_round32(s1, (uint8_t)((k >> 1) - 1u));
}
#if defined(QAHRS_AVR_KERNELS)
/** @brief AVR kernel of qahrs_sqrt_q30_nr_c() (port/avr/kernels/qahrs_objl_avr.S), bit-exact. */
int32_t qahrs_sqrt_q30_nr_avr(int32_t x);
#define qahrs_sqrt_q30_nr(x) qahrs_sqrt_q30_nr_avr(x)
#else
#define qahrs_sqrt_q30_nr(x) qahrs_sqrt_q30_nr_c(x)
#endif

/**
 * @brief Weight h / L^2 of qahrs_marg_objective_l_c() in Q2.14 (portable reference):
 * sat16(round(mul16su(h15, y2h) / 2^(18 - 2 kh))) (half up), h15 = h / 2 in Q1.15,
 * y2h = the top 16 bits of y^2 with y = qahrs_rsqrt_mant_fast(n28 << 2 kh).
 */
static inline int16_t qahrs_objl_weight_c(int16_t h15, uint16_t y2h, uint8_t kh)
{
    return qahrs_sat16(qahrs_rshift_round32(qahrs_mul16su(h15, y2h), (uint8_t)(18u - 2u * kh)));
}

/**
 * @brief MARG objective values and Jacobian weights from the UNNORMALISED field c of
 * qahrs_vec3_prep() (portable reference; L = |c| in [1/2, 1.74), domain n28 >= 2^26):
 * with r = rows 1 and 3 of R(q) (qahrs_quat_rows13), bz = sum mul_q30_24(r3_j, c_j) (= L hz),
 * bzh = bz >> 1, bxh = qahrs_sqrt_q30_nr_c(n28 - mul_q30(bzh, bzh)) (= L sqrt(hx^2 + hy^2) / 2,
 * since |h| = |c|: no unit field needed), bx = 2 bxh, bzh15, bxh15 their qahrs_q30_to_q15();
 * 1/L^2 from the fast rsqrt: kh = (clz(n28) & ~1) / 2, y = qahrs_rsqrt_mant_fast(n28 << 2 kh),
 * y2h = (y^2) >> 16, the weights wz = qahrs_objl_weight_c(bzh15, y2h, kh) (bz / L^2 = hz / L,
 * Q2.14), wx = the same of bxh15; fg_i = (r3_i >> 2) - (a_i >> 2) (Q4.28),
 * fb_i = ((mul_q30_24(bx, r1_i) + mul_q30_24(bz, r3_i)) >> 1) - (c_i >> 1) (Q3.29, = L f_b):
 * fv[i] = u_i = fg_i + mul_q15x32(fb_i, wz), fv[3 + i] = v_i = mul_q15x32(fb_i, wx) (Q4.28,
 * modulo 2^32), i.e. u = f_g + bz f_b, v = bx f_b of the unit field (f_b of m / |m|)
 * up to rounding, for any |c|: the field's length needs no precision (1/L^2 only weights the
 * small f_b against f_g, relative error ~1e-4), so m skips the precise 1/|m|.
 * qahrs_marg_objective_l() is this, or on AVR a bit-exact kernel
 * (port/avr/kernels/qahrs_objl_avr.S).
 */
static inline void qahrs_marg_objective_l_c(const qahrs_quat_t *q, const int32_t a[3],
                                            const qahrs_vec3_prep_t *p, int32_t fv[6])
{
    int32_t r[6];
    qahrs_quat_rows13(q, r);
    const int32_t *r1 = &r[0], *r3 = &r[3], *c = p->c;
    const int32_t bz = (int32_t)((uint32_t)qahrs_mul_q30_24(r3[0], c[0]) +
                                 (uint32_t)qahrs_mul_q30_24(r3[1], c[1]) +
                                 (uint32_t)qahrs_mul_q30_24(r3[2], c[2]));
    const int32_t bzh = bz >> 1;
    const int32_t bxh = qahrs_sqrt_q30_nr_c((int32_t)(p->n28 - (uint32_t)qahrs_mul_q30(bzh, bzh)));
    const int32_t bx = (int32_t)((uint32_t)bxh << 1);
    const int16_t bxh15 = qahrs_q30_to_q15(bxh), bzh15 = qahrs_q30_to_q15(bzh);
    const uint8_t kh = (uint8_t)(qahrs_clz32(p->n28) >> 1);
    const uint16_t y = qahrs_rsqrt_mant_fast(p->n28 << (uint8_t)(2u * kh));
    const uint16_t y2h = (uint16_t)(qahrs_mul16u(y, y) >> 16);
    const int16_t wz = qahrs_objl_weight_c(bzh15, y2h, kh);
    const int16_t wx = qahrs_objl_weight_c(bxh15, y2h, kh);
    for (uint8_t i = 0; i < 3u; i++) {
        const int32_t fg = (int32_t)((uint32_t)(r3[i] >> 2) - (uint32_t)(a[i] >> 2));
        const int32_t s = (int32_t)((uint32_t)qahrs_mul_q30_24(bx, r1[i]) +
                                    (uint32_t)qahrs_mul_q30_24(bz, r3[i]));
        const int32_t fb = (int32_t)((uint32_t)(s >> 1) - (uint32_t)(c[i] >> 1));
        fv[i] = (int32_t)((uint32_t)fg + (uint32_t)qahrs_mul_q15x32(fb, wz));
        fv[3u + i] = qahrs_mul_q15x32(fb, wx);
    }
}
#if defined(QAHRS_AVR_KERNELS)
/** @brief AVR kernel of qahrs_marg_objective_l_c() (port/avr/kernels/qahrs_objl_avr.S), bit-exact. */
void qahrs_marg_objective_l_avr(const void *q, const int32_t *a, const void *p, int32_t *fv);
#define qahrs_marg_objective_l(q, a, p, fv) qahrs_marg_objective_l_avr((q), (a), (p), (fv))
#else
#define qahrs_marg_objective_l(q, a, p, fv) qahrs_marg_objective_l_c((q), (a), (p), (fv))
#endif

/* ---- end of the Madgwick gradient path block ------------------------------------------------ */

/**
 * @brief Sum of squares of n int32 values divided by 2^32 (for Q2.30 inputs: the squared norm in
 * Q4.28), from 16 x 16 products only; underestimates by less than 2 LSB per value. Requires the result < 2^32.
 */
uint32_t qahrs_sumsq_q28(const int32_t *c, uint8_t n);

/** @brief 1/sqrt(n) in Q2.30 for n = n28 / 2^28 in [1/4, 16) (precise rsqrt). */
int32_t qahrs_inv_norm_q30(uint32_t n28);

/**
 * @brief Unit vector in Q1.15 (fast; error < 3 LSB = 1e-4 per component).
 * A component of exactly +1 saturates to 32767.
 * @return QAHRS_OK, or QAHRS_ERR_DEGENERATE for a zero vector (u set to 0).
 */
int qahrs_vec3_unit_q15(const qahrs_vec3_t *v, qahrs_q15_t u[3]);

/**
 * @brief Unit vector in Q2.30 (precise; error < 8 LSB = 7.5e-9 per component for any input).
 * @return QAHRS_OK, or QAHRS_ERR_DEGENERATE for a zero vector (u set to 0).
 */
int qahrs_vec3_unit_q30(const qahrs_vec3_t *v, qahrs_q30_t u[3]);

/**
 * @brief Normalise a Q16.16 vector to a Q16.16 unit vector (out may alias v).
 * @return QAHRS_OK, or QAHRS_ERR_DEGENERATE for a zero vector (out set to 0).
 */
int qahrs_vec3_normalize(const qahrs_vec3_t *v, qahrs_vec3_t *out);

/**
 * @brief Normalise a quaternion in place (any Q2.30 components, not all zero).
 * @return QAHRS_OK, or QAHRS_ERR_DEGENERATE for a zero quaternion (left unchanged).
 */
int qahrs_quat_normalize(qahrs_quat_t *q);

/**
 * @brief Normalise a quaternion whose norm is in [1/2, 4) (the filter's case), in place.
 * 8 16x16 products for the norm; for |q|^2 within 2^-7 of 1 (every filter step up to ~0.09 rad
 * per half sample) a 3rd-order series of 1/sqrt (2 products), else the precise rsqrt; then 4 Q2.30
 * products. Error < 12 LSB near 1, < 16 LSB over [1/2, 2).
 */
void qahrs_quat_renormalize(qahrs_quat_t *q);

/** @brief Hamilton product out = a * b (Q2.30; out may alias a or b). */
void qahrs_quat_mul(const qahrs_quat_t *a, const qahrs_quat_t *b, qahrs_quat_t *out);

/** @brief Conjugate (inverse of a unit quaternion); out may alias q. */
void qahrs_quat_conj(const qahrs_quat_t *q, qahrs_quat_t *out);

/** @brief Rotate a Q16.16 vector by a unit quaternion: out = q v q* (sensor -> earth). */
void qahrs_quat_rotate(const qahrs_quat_t *q, const qahrs_vec3_t *v, qahrs_vec3_t *out);

/** @brief Rotate by the inverse: out = q* v q (earth -> sensor). */
void qahrs_quat_rotate_inv(const qahrs_quat_t *q, const qahrs_vec3_t *v, qahrs_vec3_t *out);

/** @brief The identity quaternion [1, 0, 0, 0]. */
void qahrs_quat_identity(qahrs_quat_t *q);

/**
 * @brief Quaternion from Q16.16 components (not necessarily unit), normalised.
 * @return QAHRS_OK, QAHRS_ERR_DEGENERATE for a zero quaternion (q set to identity).
 */
int qahrs_quat_from_fix16(fix16_t w, fix16_t x, fix16_t y, fix16_t z, qahrs_quat_t *q);

/** @brief Components of q as Q16.16 (rounded), w, x, y, z into out[0..3]. */
void qahrs_quat_to_fix16(const qahrs_quat_t *q, fix16_t out[4]);

/**
 * @brief The four components of q as Q1.15, each exactly qahrs_q30_to_q15() (rounded half up,
 * saturated: +1.0 -> 32767), in fewer cycles (one range test per component, then a 16-bit
 * shift of the rounded word).
 */
void qahrs_quat_to_q15(const qahrs_quat_t *q, qahrs_q15_t out[4]);

/** @brief Q16.16 -> Q2.30, saturated to [-2, 2). */
qahrs_q30_t qahrs_q30_from_fix16(fix16_t x);

/** @brief Q2.30 -> Q16.16, rounded half up. */
fix16_t qahrs_fix16_from_q30(qahrs_q30_t x);

/**
 * @brief Gyro increment with 16 x 16 products (portable reference; the Madgwick filter's, see
 * qahrs_madgwick.c): q += qs (x) [0, t] - step (step may be NULL), modulo 2^32 per component.
 * t is block scaled to int16 mantissas: s = max(0, bitlength(OR (t_j ^ (t_j >> 31))) - 15) (the
 * bit length of the signed values: every t_j is in [-2^(s+15), 2^(s+15))),
 * tm_j = round(t_j / 2^s) (half up, +2^15 saturated to 32767; t_j itself when s = 0, i.e. every
 * t_j in [-2^15, 2^15) is used exactly); the four sums A_k of exact qahrs_mul16() products,
 * A_w = -(tx x + ty y + tz z), A_x = tx w + tz y - ty z, A_y = ty w - tz x + tx z,
 * A_z = tz w + ty x - tx y (tm_j for t_j, qs = [w x y z]), are formed modulo 2^32 and each
 * rounded once:
 * dq_k = round(A_k / 2^(15 - s)) (half up). Domain: t_j in [-2^30, 2^30) (s <= 15; the filter's
 * gyro clamp keeps |t_j| <= 0.75 rad); outside it the shift becomes a left shift by s - 15.
 * Error against the exact increment: <= 2^(s-1) per t_j (relative <= 2^-15 of max |t_j|) and
 * 1/2 LSB per component, against 3/2 LSB for twelve 32 x 16 products rounded one by one (the
 * filter's increment until 2026-12-21). The body of the qahrs_quat_add_gyro16() kernel
 * (port/avr/kernels/qahrs_dtheta_avr.S); no kernel entry of its own since 2026-12-21.
 */
static inline void qahrs_quat_add_dtheta16_c(qahrs_quat_t *q, const qahrs_dtheta_t *in,
                                             const int32_t *step)
{
    uint32_t m = 0;
    for (uint8_t j = 0; j < 3u; j++) {
        m |= (uint32_t)(in->t[j] ^ (in->t[j] >> 31));
    }
    const uint8_t bl = (uint8_t)(32u - qahrs_clz32(m));
    const uint8_t s = bl > 15u ? (uint8_t)(bl - 15u) : 0u;
    int16_t tm[3];
    for (uint8_t j = 0; j < 3u; j++) {
        const int32_t v = s != 0u ? qahrs_rshift_round32(in->t[j], s) : in->t[j];
        tm[j] = v > 32767 ? (int16_t)32767 : (int16_t)v;
    }
    const int16_t w = in->qs[0], x = in->qs[1], y = in->qs[2], z = in->qs[3];
#define QAHRS_M16U(a, b) ((uint32_t)qahrs_mul16((a), (b)))
    uint32_t a[4];
    a[0] = 0u - QAHRS_M16U(tm[0], x) - QAHRS_M16U(tm[1], y) - QAHRS_M16U(tm[2], z);
    a[1] = QAHRS_M16U(tm[0], w) + QAHRS_M16U(tm[2], y) - QAHRS_M16U(tm[1], z);
    a[2] = QAHRS_M16U(tm[1], w) - QAHRS_M16U(tm[2], x) + QAHRS_M16U(tm[0], z);
    a[3] = QAHRS_M16U(tm[2], w) + QAHRS_M16U(tm[1], x) - QAHRS_M16U(tm[0], y);
#undef QAHRS_M16U
    int32_t *c = &q->w;
    for (uint8_t k = 0; k < 4u; k++) {
        uint32_t d;
        if (s < 15u) {
            d = (uint32_t)qahrs_rshift_round32((int32_t)a[k], (uint8_t)(15u - s));
        } else {
            d = a[k] << (s - 15u);
        }
        if (step != NULL) {
            d -= (uint32_t)step[k];
        }
        c[k] = (int32_t)((uint32_t)c[k] + d);
    }
}

/**
 * @brief The Madgwick filter's whole gyro increment (portable reference): theta_j =
 * qahrs_mul_q16(clamp(w_j, -lim, lim), hdt) (w in Q16.16 rad/s, hdt = dt/2 in Q2.30, lim >= 0),
 * then qahrs_quat_add_dtheta16_c() with the Q1.15 copy qs and the step (may be NULL).
 * Domain: round(lim hdt / 2^16) < 2^30 (the filter's clamp: 0.75 rad). On AVR
 * qahrs_quat_add_gyro16() is a bit-exact kernel (port/avr/kernels/qahrs_dtheta_avr.S: the clamp
 * and the three products without the C glue around them).
 */
static inline void qahrs_quat_add_gyro16_c(qahrs_quat_t *q, const int16_t qs[4],
                                           const qahrs_vec3_t *w, const int32_t *step, int32_t hdt,
                                           int32_t lim)
{
    qahrs_dtheta_t d;
    const int32_t wv[3] = {w->x, w->y, w->z};
    for (uint8_t j = 0; j < 3u; j++) {
        const int32_t v = wv[j] > lim ? lim : (wv[j] < -lim ? -lim : wv[j]);
        d.t[j] = qahrs_mul_q16(v, hdt);
    }
    for (uint8_t k = 0; k < 4u; k++) {
        d.qs[k] = qs[k];
    }
    qahrs_quat_add_dtheta16_c(q, &d, step);
}
#if defined(QAHRS_AVR_KERNELS) && !defined(QAHRS_NO_DTHETA16_KERNEL)
/** @brief AVR kernel of qahrs_quat_add_gyro16_c() (port/avr/kernels/qahrs_dtheta_avr.S). */
void qahrs_quat_add_gyro16_avr(qahrs_quat_t *q, const int16_t *qs, const qahrs_vec3_t *w,
                               const int32_t *step, int32_t hdt, int32_t lim);
#define qahrs_quat_add_gyro16(q, qs, w, s, h, l) \
    qahrs_quat_add_gyro16_avr((q), (qs), (w), (s), (h), (l))
#else
#define qahrs_quat_add_gyro16(q, qs, w, s, h, l) \
    qahrs_quat_add_gyro16_c((q), (qs), (w), (s), (h), (l))
#endif

/**
 * @brief Renormalise a quaternion whose norm is near 1 (the Madgwick filter's, every step), in
 * place: e = |q|^2 - 1 (Q2.30) from the split q_i = h_i 2^16 + l_i (h_i = round(q_i / 2^16),
 * l_i = q_i mod 2^16 in [-2^15, 2^15)): 4 sum h_i^2 + round(sum h_i l_i / 2^13) +
 * round(sum lh_i^2 / 2^14) - 2^30, lh_i the signed high byte of l_i (eight exact 16 x 16 and
 * four 8 x 8 products; e to < 0.6 LSB);
 * for -2^23 < e < 2^23 (|q|^2 within 2^-7 of 1, the range of qahrs_quat_renormalize()'s series)
 * k = -e/2 + 3 e^2/8 - 5 e^3/16 (the series of 1/sqrt(1 + e) - 1, its square and cube from
 * 16 x 16 products of |e| / 2^7, |k| < 2^23) and q_i += qahrs_mul_q30(q_i, k) (exact: |q_i k| <
 * 2^53); otherwise (or for |q|^2 >= 4, q_i >= 2^31 - 2^15) qahrs_quat_renormalize().
 * Error of |q| in the series branch: k to ~2 LSB at |e| = 2^23 (the e^4 term and
 * the 16-bit e^2), under 1 LSB for |e| < 2^21 (every step but the fastest); the products
 * rounded. On AVR a bit-exact kernel (port/avr/kernels/qahrs_renorm_avr.S).
 */
void qahrs_quat_renormalize_near(qahrs_quat_t *q);
#if defined(QAHRS_AVR_KERNELS)
void qahrs_quat_renormalize_near_avr(qahrs_quat_t *q); /**< qahrs_quat_renormalize_near() kernel */
#endif

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_VEC_H */
