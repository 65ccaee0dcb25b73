/**
 * @file qahrs_magmodel.h
 * @brief Magnetometer hard/soft-iron model m = S (u - h), fixed point, per-sample fast.
 *
 * u is the measured field (any unit, typically gauss from qahrs_units_mag()), h the hard-iron
 * offset in the same unit (Q16.16), S the 3 x 3 soft-iron matrix (row-major). S is stored as
 * 16-bit mantissas M (Q1.15) with one shared power-of-two exponent e, S = M 2^e, chosen when the
 * model is built so that the largest |S_ij| uses the full mantissa: each element is within
 * 2^-16 of the largest one (tests/conv measures at most 7.1e-4 gauss of error for |u| <= 4 gauss
 * and S up to 3.5, i.e. about 0.01 deg of heading: well below LSM9DS1 noise). An application costs
 * nine 32 x 16 products (qahrs_mul_q15x32 primitive) and no division.
 *
 * MATLAB: [A, b] = magcal(D) gives corrected = (u - b) * A with row vectors u, b. In column
 * form that is m = A^T (u - b^T): qahrs_magmodel_from_magcal() takes A and b exactly as MATLAB
 * prints them (A row-major) and builds S = A^T, h = b^T.
 */
#ifndef QAHRS_MAGMODEL_H
#define QAHRS_MAGMODEL_H

#include <stdint.h>

#include "qahrs/qahrs_types.h"
#include "qahrs/qahrs_units.h"

#ifdef __cplusplus
extern "C" {
#endif

/** @brief Magnetometer model (caller-allocated; build it with one of the init functions). */
typedef struct {
    qahrs_q15_t m[9]; /**< soft-iron mantissas, row-major, Q1.15: S_ij = m[3i+j] 2^e */
    int8_t e;         /**< shared exponent, -16..16 */
    qahrs_vec3_t h;   /**< hard-iron offset, Q16.16, same unit as u */
} qahrs_magmodel_t;

/**
 * @brief Build m = S (u - h) from S (row-major, Q16.16) and h (Q16.16).
 * @return QAHRS_OK; QAHRS_ERR_INVAL for NULL pointers; QAHRS_ERR_DEGENERATE if S is all zero
 */
int qahrs_magmodel_init(qahrs_magmodel_t *mm, const fix16_t s[9], const qahrs_vec3_t *h);

/**
 * @brief Build the model from MATLAB magcal output: corrected = (u - b) * A.
 * @param a A as MATLAB prints it, row-major: a[3 * row + col] = A(row + 1, col + 1), Q16.16
 * @param b the offset row vector b, Q16.16
 * @return as qahrs_magmodel_init
 */
int qahrs_magmodel_from_magcal(qahrs_magmodel_t *mm, const fix16_t a[9], const qahrs_vec3_t *b);

/** @brief The identity model (S = I, h = 0). */
void qahrs_magmodel_identity(qahrs_magmodel_t *mm);

/**
 * @brief Corrected field m = S (u - h), Q16.16.
 *
 * Each output is sum_j round((u_j - h_j) M_ij / 2^15) (qahrs_mul_q15x32), then scaled by 2^e (right
 * shifts round half up); for e > 0 one factor 2 is moved into (u - h) first, so S = I is
 * exact. Valid for |u_j - h_j| < 2^11 = 2048 units (use gauss, not raw counts) and outputs
 * below 2^15 units: beyond the input range the output is zero, beyond the output range it
 * saturates, and QAHRS_ERR_RANGE is returned.
 * @return QAHRS_OK, QAHRS_ERR_RANGE (see above), QAHRS_ERR_INVAL for NULL pointers
 */
int qahrs_magmodel_apply(const qahrs_magmodel_t *mm, const qahrs_vec3_t *u, qahrs_vec3_t *out);

/**
 * @brief The model with the LSM9DS1 magnetometer sensitivity folded in: raw int16 counts straight
 * to corrected gauss in one 3 x 3 product of 16 x 16-bit terms (the per-sample fast path).
 *
 * With u = k raw (k gauss per count, qahrs_units.h), m = S (u - h) = (S k) raw - S h. The model
 * keeps R = round(S k 2^16 2^s) as 16-bit integers (|R_ij| <= 16383, s the largest shift that
 * allows it, so the exact sum of three products never overflows) and c = S h (Q16.16 gauss):
 *   m_i = round((R_i0 raw_0 + R_i1 raw_1 + R_i2 raw_2) / 2^s) - c_i      (one rounding, half up)
 * Cost: nine 16 x 16 -> 32 products, no division, no per-call check (every int16 input is in
 * range: |m| < 2^29 / 2^s + |c|, checked when the model is built). On AVR an assembly kernel
 * (port/avr/kernels/qahrs_magraw_avr.S, bit-exact with qahrs_magmodel_apply_raw_c()): 434 cycles
 * worst case on the bench trajectory (S from the simulator, +-4 gauss), against 1,633 for
 * qahrs_units_mag() + qahrs_magmodel_apply(); 414..547 over the models of tests/conv/test_conv_avr.
 * Error against the double-precision m = S (k raw - h) with the S, h the model holds: at most
 * 2^-(s+1) |raw|_1 + 1 Q16.16 LSB (R rounding, final rounding, c rounding). R has 14 bits
 * for the largest element, so the relative error is at most about 2^-14 of max|S_ij| |u|_1: for
 * S = I at +-4 gauss, s = 10 and the bound is 49 LSB = 7.5e-4 gauss with all three axes at full
 * scale, 6 LSB = 1e-4 gauss for 0.5 gauss per axis (an earth field). tests/conv/test_magmodel.c
 * measures 2.8e-4 gauss worst for |u| <= 0.6 gauss per axis over S up to 3.5 and every full scale.
 */
typedef struct {
    int16_t r[9]; /**< S k 2^(16+s), row-major, |r| <= 16383 */
    uint8_t s;    /**< right shift of the row sums, 1..30 */
    fix16_t c[3]; /**< S h, Q16.16 gauss */
} qahrs_magmodel_raw_t;

/**
 * @brief Fold the magnetometer full scale into a model m = S (u - h) (u, h in gauss).
 * @param mm the model, for example from qahrs_magcal_to_model() or qahrs_magmodel_from_magcal()
 * @param fs the full scale the magnetometer runs at
 * @param raw out: the raw-count model
 * @return QAHRS_OK; QAHRS_ERR_INVAL for NULL pointers or an unknown @p fs; QAHRS_ERR_RANGE if
 *         S k cannot be represented (|S| above ~1800) or |S h| >= 2^14 gauss
 */
int qahrs_magmodel_raw_from_model(const qahrs_magmodel_t *mm, qahrs_mag_fs_t fs,
                                  qahrs_magmodel_raw_t *raw);

/**
 * @brief Build the raw-count model from S (row-major, Q16.16) and h (gauss, Q16.16) directly
 * (qahrs_magmodel_init() then qahrs_magmodel_raw_from_model()).
 * @return as qahrs_magmodel_init() and qahrs_magmodel_raw_from_model()
 */
int qahrs_magmodel_raw_init(qahrs_magmodel_raw_t *raw, const fix16_t s[9], const qahrs_vec3_t *h,
                            qahrs_mag_fs_t fs);

/**
 * @brief Corrected field in gauss (Q16.16) from raw magnetometer counts (OUT_X_M..OUT_Z_M):
 * replaces qahrs_units_mag() + qahrs_magmodel_apply(). Cannot fail; no checks on the hot path
 * (@p mr must come from a qahrs_magmodel_raw_* function, pointers valid).
 */
void qahrs_magmodel_apply_raw(const qahrs_magmodel_raw_t *mr, const int16_t raw[3],
                              qahrs_vec3_t *out);

/**
 * @brief Portable C definition of qahrs_magmodel_apply_raw() (the reference the AVR kernel
 * port/avr/kernels/qahrs_magraw_avr.S is proved bit-exact against; same results everywhere).
 */
void qahrs_magmodel_apply_raw_c(const qahrs_magmodel_raw_t *mr, const int16_t raw[3],
                                qahrs_vec3_t *out);

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_MAGMODEL_H */
