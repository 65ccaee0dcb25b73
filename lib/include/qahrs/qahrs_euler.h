/**
 * @file qahrs_euler.h
 * @brief Quaternion to Euler angles (ZYX), rotation matrix and gravity direction, fixed point.
 */
#ifndef QAHRS_EULER_H
#define QAHRS_EULER_H

#include "qahrs/qahrs_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/**
 * @brief Roll, pitch, yaw in radians (Q16.16) of a unit quaternion (ZYX convention).
 * Pitch is clamped at exactly +-pi/2 in gimbal lock, with roll and yaw still finite.
 */
void qahrs_quat_to_euler(const qahrs_quat_t *q, qahrs_euler_t *out);

/** @brief As qahrs_quat_to_euler, in degrees (Q16.16). */
void qahrs_quat_to_euler_deg(const qahrs_quat_t *q, qahrs_euler_t *out);

/** @brief Rotation matrix R (row-major, Q2.30) with v_E = R v_S. */
void qahrs_quat_to_matrix(const qahrs_quat_t *q, qahrs_q30_t r[9]);

/** @brief The earth's up direction in the sensor frame (unit vector, Q2.30): R^T [0 0 1]. */
void qahrs_quat_gravity(const qahrs_quat_t *q, qahrs_q30_t up_sensor[3]);

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_EULER_H */
