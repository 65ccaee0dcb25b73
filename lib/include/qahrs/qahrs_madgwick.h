/**
 * @file qahrs_madgwick.h
 * @brief Madgwick gradient-descent orientation filter (IMU and MARG), fixed point.
 *
 * Derived from S. Madgwick, "An efficient orientation filter for inertial and inertial/magnetic
 * sensor arrays", 2010 (report equations), not from the widely copied MadgwickAHRS.c.
 * State is caller-allocated; gain and sample rate are runtime settings.
 *
 * Limits: beta <= rate / 4 (beta dt <= 1/4), rate >= 1 Hz; gyro components are clamped to
 * +-1.5 * rate rad/s (0.75 rad per half sample, where first-order integration has long stopped
 * being meaningful) so that no intermediate overflows. Accelerometer and magnetometer vectors may
 * use the whole Q16.16 range (block-scaled before squaring).
 * Accuracy (tests/core): against a double-precision implementation of the report with the same
 * inputs, max 0.015 deg at beta 0.033 and 0.1 (59.5..952 Hz, IMU and MARG, noisy simulated
 * motion up to 500 deg/s); pure gyro integration loses no slow rotation (0.05 deg/s for 600 s:
 * within 0.1 % of exact integration of the Q16.16 input, which itself is 0.34 % off).
 * Cost on ATmega328P @ 16 MHz (simavr, tests/core/test_core_avr): see the bench report.
 */
#ifndef QAHRS_MADGWICK_H
#define QAHRS_MADGWICK_H

#include "qahrs/qahrs_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** @brief Filter settings. */
typedef struct {
    fix16_t beta;           /**< gradient-step gain in rad/s (Q16.16), >= 0; 0 = pure gyro */
    fix16_t sample_rate_hz; /**< update rate in Hz (Q16.16), > 0, e.g. 59.5 or 952 */
} qahrs_madgwick_settings_t;

/** @brief Default settings: beta 0.1, 119 Hz. */
extern const qahrs_madgwick_settings_t qahrs_madgwick_default_settings;

/** @brief Filter state (caller-allocated; treat the members as private). */
typedef struct {
    qahrs_quat_t q;      /**< current estimate */
    int32_t beta_q;      /**< beta, internal format (see qahrs_madgwick.c) */
    int32_t half_dt_q;   /**< sample period / 2, internal fine format (see qahrs_madgwick.c) */
    int32_t aux[4];      /**< internal: reserved for error feedback */
} qahrs_madgwick_t;

/**
 * @brief Initialise the filter at the identity attitude.
 * @return QAHRS_OK, or QAHRS_ERR_INVAL for a NULL pointer, beta < 0 or a rate out of range.
 */
int qahrs_madgwick_init(qahrs_madgwick_t *f, const qahrs_madgwick_settings_t *s);

/** @brief Change gain and rate while running (keeps the attitude). Same checks as init. */
int qahrs_madgwick_set_settings(qahrs_madgwick_t *f, const qahrs_madgwick_settings_t *s);

/** @brief Set the attitude (normalised internally). @return QAHRS_ERR_DEGENERATE for a zero q. */
int qahrs_madgwick_set_quat(qahrs_madgwick_t *f, const qahrs_quat_t *q);

/**
 * @brief 6-axis update. gyro in rad/s; accel in any unit (only its direction is used).
 * A zero accelerometer vector skips the gradient step (gyro integration only).
 */
void qahrs_madgwick_update_imu(qahrs_madgwick_t *f, const qahrs_vec3_t *gyro,
                               const qahrs_vec3_t *accel);

/**
 * @brief 9-axis update. gyro in rad/s; accel and mag in any units (directions only).
 * A zero magnetometer vector falls back to the IMU update; a zero accelerometer vector skips
 * the gradient step.
 */
void qahrs_madgwick_update_marg(qahrs_madgwick_t *f, const qahrs_vec3_t *gyro,
                                const qahrs_vec3_t *accel, const qahrs_vec3_t *mag);

/** @brief The current attitude estimate (Q2.30). */
static inline const qahrs_quat_t *qahrs_madgwick_quat(const qahrs_madgwick_t *f)
{
    return &f->q;
}

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_MADGWICK_H */
