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

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_MAGMODEL_H */
