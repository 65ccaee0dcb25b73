/**
 * @file qahrs_types.h
 * @brief Vector, quaternion and angle types of the public API.
 *
 * Frames: the earth frame is NWU (x north, y west, z up). A quaternion q maps sensor-frame
 * vectors to the earth frame, v_E = q v_S q*. Euler angles are ZYX: R = Rz(yaw) Ry(pitch) Rx(roll).
 */
#ifndef QAHRS_TYPES_H
#define QAHRS_TYPES_H

#include <fix16.h>

#include "qahrs/qahrs_fixed.h"

#ifdef __cplusplus
extern "C" {
#endif

/** @brief A 3-vector in Q16.16 (sensor readings in physical units, or raw counts). */
typedef struct {
    fix16_t x, y, z;
} qahrs_vec3_t;

/** @brief A unit quaternion in Q2.30, w first; maps sensor-frame vectors to the NWU earth frame. */
typedef struct {
    qahrs_q30_t w, x, y, z;
} qahrs_quat_t;

/** @brief Roll, pitch, yaw (ZYX) in Q16.16, radians or degrees as the producing call says. */
typedef struct {
    fix16_t roll, pitch, yaw;
} qahrs_euler_t;

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_TYPES_H */
