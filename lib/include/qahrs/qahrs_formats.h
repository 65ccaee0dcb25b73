/**
 * @file qahrs_formats.h
 * @brief Every number format used in qahrs, in one place, with the explicit conversions.
 *
 * Notation: Qm.n is a two's-complement integer x representing x / 2^n, with m integer bits
 * including the sign (m + n = word size). "LSB" below is 2^-n. All conversions between formats
 * are explicit function or macro calls (listed with each format); nothing relies on C integer
 * promotion (int is 16 bits on AVR). Right shifts of negative values are arithmetic; rounding
 * is half up, floor(x + 1/2), unless a conversion says "floor".
 *
 * | name     | C type        | range            | resolution (LSB)    | used for                    |
 * |----------|---------------|------------------|---------------------|-----------------------------|
 * | Q16.16   | fix16_t       | [-32768, 32768)  | 1.53e-5             | the public API: sensor      |
 * |          | (libfixmath)  |                  |                     | values in physical units    |
 * |          |               |                  |                     | (rad/s, g, gauss), angles,  |
 * |          |               |                  |                     | beta, sample rate           |
 * | Q2.30    | qahrs_q30_t   | [-2, 2)          | 9.31e-10            | unit quaternions (state),   |
 * |          | (int32_t)     |                  |                     | unit vectors, rotation      |
 * |          |               |                  |                     | matrices, dt/2, beta*dt     |
 * | Q1.15    | qahrs_q15_t   | [-1, 1)          | 3.05e-5             | low-precision copies of q   |
 * |          | (int16_t)     | (+1 -> 32767)    |                     | for Jacobians; fast unit    |
 * |          |               |                  |                     | vectors                     |
 * | uQ1.15   | uint16_t      | [0, 2)           | 3.05e-5             | fast rsqrt result and table |
 * | Q3.29    | int32_t       | [-4, 4)          | 1.86e-9             | Madgwick objective values   |
 * |          |               |                  |                     | f_g, f_b (|f| <= 2)         |
 * | Q4.28    | uint32_t      | [0, 16)          | 3.73e-9             | squared norms of Q2.30      |
 * |          |               |                  |                     | vectors (qahrs_sumsq_q28)   |
 * | mantissa | uint32_t      | [2^30, 2^32)     | x = m / 2^32        | rsqrt argument, x in [1/4,1)|
 * | block    | int16/int32 + | common power of  | 13..15 significant  | Jacobian and gradient-step  |
 * |          | exponent      | two per vector   | bits, any magnitude | operands (qahrs_madgwick.c) |
 *
 * Q16.16 (`fix16_t`)
 *   Public inputs and outputs. 1.0 = 65536. Sensor vectors may use the whole range: every
 *   normalisation accepts components up to +-32767 (and INT32_MIN) without overflow.
 *   Conversions: qahrs_q30_from_fix16() (saturates at +-2), qahrs_fix16_from_q30() (rounded),
 *   libfixmath's fix16_from_int / fix16_to_int for integers.
 *   Example precision: 0.05 deg/s = 57.19 LSB in rad/s, so the API itself quantises such a rate by
 *   0.34 % (tests/core/test_madgwick_gyro_precision.c prints this part separately).
 *
 * Q2.30 (`qahrs_q30_t`)
 *   Attitude state and every unit quantity. 1.0 = 0x40000000 (QAHRS_Q30_ONE). A unit quaternion
 *   component is in [-1, 1]; the headroom to 2 absorbs one filter step before renormalisation.
 *   Products: qahrs_mul_q30() (Q2.30 x Q2.30 -> Q2.30), qahrs_dot3_q30() (one rounding).
 *   Q2.30 x Q16.16 through qahrs_mul_q30() gives Q16.16 (used by qahrs_quat_rotate()).
 *   Q16.16 x Q2.30 through qahrs_mul_q16() gives Q2.30 (gyro increment w * dt/2).
 *   Conversions: qahrs_q30_to_q15() (rounded, saturated), qahrs_fix16_from_q30(),
 *   qahrs_q30_from_fix16(), qahrs_quat_from_fix16() / qahrs_quat_to_fix16().
 *   Sample period: the filter keeps dt/2 in Q2.30 (563,940 LSB at 952 Hz; Q16.16 would give 34 LSB for 34.42,
 *   a 1.2 % rate error) and beta*dt in Q2.30. Both are computed once by
 *   qahrs_madgwick_set_settings() (division at init only, by shift-subtract long division).
 *
 * Q1.15 (`qahrs_q15_t`)
 *   16-bit copies where a direction is enough (Jacobian factors). +1.0 is not representable and
 *   saturates to 32767 (error 2^-15). Products: qahrs_mul16() (exact, Q2.30 result),
 *   qahrs_mul_q15x32() (32-bit x Q1.15 -> format of the 32-bit operand).
 *
 * Q3.29 / Q4.28
 *   Intermediate formats with headroom: an objective value f = r - a of two unit vectors lies in
 *   [-2, 2], which Q2.30 cannot hold; a Q2.30 product of two Q1.15 or Q2.30 values read as Q3.29
 *   is twice the value (this is how 2 q_i q_j terms are formed without a shift). Squared norms of
 *   Q2.30 vectors come out of qahrs_sumsq_q28() in Q4.28 and go into qahrs_inv_norm_q30().
 *
 * Reciprocal square root
 *   qahrs_rsqrt_mant_fast(m): m in [2^30, 2^32) is x = m / 2^32 in [1/4, 1); result uQ1.15,
 *   relative error < 3.2e-5. qahrs_rsqrt_mant(m): Q2.30, < 3e-9 (one Newton step).
 *   Callers normalise the argument with an even shift from qahrs_clz32() so that the result
 *   scales by an exact power of two.
 *
 * Block floating point (internal to qahrs_madgwick.c)
 *   A group of values shares one power of two chosen from the leading-zero count of the largest
 *   |value| (qahrs_scale_pow2_round()); the mantissas are rounded, never floored: a floor bias of
 *   -1/2 LSB on every component points in a fixed direction and integrates into a slow rotation.
 *
 * Adding a format: add a row to the table and a paragraph above (name, C type, range,
 * resolution, where it is used, which functions convert to and from it), keep the name in the
 * Qm.n notation, and add the conversion helper next to the others in qahrs_fixed.h or
 * qahrs_vec.h so that no module converts by a bare shift.
 */
#ifndef QAHRS_FORMATS_H
#define QAHRS_FORMATS_H

#include "qahrs/qahrs_fixed.h"

#ifdef __cplusplus
extern "C" {
#endif

#define QAHRS_FIX16_ONE ((int32_t)0x00010000L) /**< 1.0 in Q16.16 */
#define QAHRS_Q15_MAX   ((int16_t)0x7FFF)      /**< largest Q1.15 value, 1 - 2^-15 */
#define QAHRS_Q29_ONE   ((int32_t)0x20000000L) /**< 1.0 in Q3.29 */
#define QAHRS_Q28_ONE   ((uint32_t)0x10000000uL) /**< 1.0 in Q4.28 */

/** @brief Q1.15 -> Q2.30 (exact). */
static inline qahrs_q30_t qahrs_q30_from_q15(qahrs_q15_t x)
{
    return (qahrs_q30_t)((int32_t)x * 32768L);
}

/** @brief Q2.30 -> Q3.29 (floor; one bit of resolution less, range doubled). */
static inline int32_t qahrs_q29_from_q30(qahrs_q30_t x)
{
    return x >> 1;
}

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_FORMATS_H */
