/**
 * @file qahrs_euler.h
 * @brief Quaternion to Euler angles (ZYX), rotation matrix and gravity direction, fixed point.
 *
 * Euler angles: R = Rz(yaw) Ry(pitch) Rx(roll) maps sensor to earth (NWU). Roll and yaw are in
 * [-180, 180] deg (wrapped to [-pi, pi) inside; +180 appears by output rounding only), pitch in
 * [-90, 90] deg. The conversion works on ratios of quaternion
 * component sums (see qahrs_euler.c), so q need not be exactly unit (any norm up to sqrt(2); the
 * sign of q does not matter) and no 32-bit division or 64-bit arithmetic is used.
 *
 * Accuracy (tests/conv/test_euler.c, against double precision over a 2 x 2 x 1 deg grid, 10^6
 * random orientations and scaled/negated quaternions, |pitch| <= 89.9 deg): max error 0.0043 deg
 * on any angle, degree or radian output (goal 0.01 deg). In gimbal lock (one quaternion pair below
 * 2^-17 of the other, i.e. within about 0.001 deg of +-90) pitch is exactly +-90 deg, roll is 0 and
 * yaw carries the rotation about the vertical (yaw -+ roll is what the orientation determines
 * there).
 *
 * Cost on ATmega328P @ 16 MHz (tests/conv/test_conv_avr, simavr, -O2, bit-exact with the host):
 * worst case 2058 cycles (radians) / 2314 (degrees) over random, near-lock, non-unit and
 * adversarial inputs; the float conversion with avr-libc takes about 10k.
 */
#ifndef QAHRS_EULER_H
#define QAHRS_EULER_H

#include "qahrs/qahrs_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/**
 * @brief Roll, pitch, yaw in radians (Q16.16) of a unit quaternion (ZYX convention).
 * Pitch is clamped at exactly +-pi/2 (102944) in gimbal lock, with roll and yaw still finite.
 * The zero quaternion gives all angles 0.
 */
void qahrs_quat_to_euler(const qahrs_quat_t *q, qahrs_euler_t *out);

/** @brief As qahrs_quat_to_euler, in degrees (Q16.16; pitch exactly +-90 * 65536 in lock). */
void qahrs_quat_to_euler_deg(const qahrs_quat_t *q, qahrs_euler_t *out);

/** @brief Rotation matrix R (row-major, Q2.30) with v_E = R v_S (within 5 LSB of double for a
 * unit q; nine qahrs_mul_q30 products). */
void qahrs_quat_to_matrix(const qahrs_quat_t *q, qahrs_q30_t r[9]);

/** @brief The earth's up direction in the sensor frame (unit vector, Q2.30): R^T [0 0 1]. */
void qahrs_quat_gravity(const qahrs_quat_t *q, qahrs_q30_t up_sensor[3]);

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_EULER_H */
