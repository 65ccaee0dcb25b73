/**
 * @file qahrs_float.h
 * @brief The float twin of qahrs: the same algorithms as the fixed-point library, in floating
 * point, for comparison (accuracy on the host, speed on AVR).
 *
 * One source (float/src/qahrs_real.c) is compiled twice:
 *  - library `qahrs_float`:  R = float,  functions and types `qahrs_flt_*` (host and AVR);
 *  - library `qahrs_double`: R = double, functions and types `qahrs_dbl_*` (host only; it is the
 *    reference the fixed-point code is tested against, written independently of it).
 * The declarations are in qahrs_float_api.h (expanded here once per type); for example
 *
 *     qahrs_dbl_madgwick_t f;
 *     qahrs_dbl_madgwick_init(&f, 0.1, 119.0);
 *     qahrs_dbl_madgwick_update_marg(&f, gyro_rad_s, accel, mag);
 *     qahrs_dbl_quat_to_euler_deg(f.q, rpy);
 *
 * Frames as everywhere in qahrs: earth NWU, q = (w, x, y, z) maps sensor vectors to earth,
 * v_E = q v_S q*; a still accelerometer reads +1 g on the axis that points up (gravity reference
 * [0 0 1]); magnetic reference [bx 0 bz] (bz < 0 in the northern hemisphere).
 *
 * Madgwick filter (S. Madgwick, "An efficient orientation filter for inertial and
 * inertial/magnetic sensor arrays", 2010), one step with period dt, previous estimate q:
 *   1. qdot = 1/2 q (x) [0 g]
 *   2. if a != 0: a <- a/|a|; objective f_g = R(q)^T [0 0 1] - a with Jacobian J_g (report eq. 25-26)
 *      MARG with m != 0: m <- m/|m|; h = R(q) m; b = [sqrt(hx^2+hy^2), 0, hz];
 *      f_b = R(q)^T b - m with Jacobian J_b (eq. 29-30); objective stacked [f_g; f_b]
 *      s = J^T f; if s != 0: qdot -= beta s/|s|
 *   3. q <- (q + qdot dt) / |q + qdot dt|
 * Note b's x component is sqrt(hx^2+hy^2) and enters f_b and J_b as 2 bx: the widely copied
 * MadgwickAHRS.c labels this value _2bx and so uses bx where the report has 2 bx.
 */
#ifndef QAHRS_FLOAT_H
#define QAHRS_FLOAT_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define QAHRS_FLT_R     float
#define QAHRS_FLT_FN(n) qahrs_flt_##n
#define QAHRS_FLT_T(n)  qahrs_flt_##n##_t
#include "qahrs_float_api.h"
#undef QAHRS_FLT_R
#undef QAHRS_FLT_FN
#undef QAHRS_FLT_T

#define QAHRS_FLT_R     double
#define QAHRS_FLT_FN(n) qahrs_dbl_##n
#define QAHRS_FLT_T(n)  qahrs_dbl_##n##_t
#include "qahrs_float_api.h"
#undef QAHRS_FLT_R
#undef QAHRS_FLT_FN
#undef QAHRS_FLT_T

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_FLOAT_H */
