/**
 * @file qahrs_thf.h
 * @brief Tilt-heading filter (THF): a fixed-point 9-axis orientation filter with rest-phase gyro
 * bias estimation, an inertial-frame accelerometer low-pass for the inclination and a
 * heading-only magnetometer correction with magnetic disturbance rejection.
 *
 * One update does, in this order (earth frame NWU, q maps sensor to earth):
 *  1. Rest detection: gyro and accelerometer are low-passed (tau 0.5 s); the sensor is still while
 *     |g - g_lp| < 2 deg/s, |a - a_lp| < 0.05 g and every gyro axis reads below 4 deg/s. After
 *     1.5 s of stillness the gyro is summed over a power-of-two block (~1.8 s) and the bias is set
 *     to the block mean (clipped to +-2 deg/s); the block restarts when stillness ends.
 *  2. Strapdown integration of the bias-corrected rate (third-order quaternion step).
 *  3. Inclination: the accelerometer, rotated into the earth frame, passes two first-order
 *     low-pass sections (tau_acc each); q is rotated about the horizontal earth axes by
 *     k(tau_acc) times the horizontal components of the filtered vector (a correction linear in
 *     the acceleration); the filter state is rotated with every correction.
 *  4. Heading: the magnetometer, rotated into the earth frame, corrects q about the earth
 *     vertical only (never tilts) by k(tau_mag) times the sine of the horizontal field's heading
 *     error. While the field's norm (10 %) or dip (10 deg) disagrees with the reference field the
 *     correction stops (at most 60 s, then half gain). The reference tracks an undisturbed field
 *     (tau 20 s) and is replaced by a new consistent field seen for 20 s of rotation faster than
 *     20 deg/s. The tests use the field smoothed with tau 0.05 s; after a disturbance the field
 *     must agree for 0.5 s in a row before the correction resumes (VQF's minimum undisturbed
 *     time; it keeps short spells of agreement inside a disturbance from pulling the heading).
 *  5. Normalisation of q.
 * k(tau) = 1 - exp(-dt/tau) is computed once by qahrs_thf_init. The thresholds are VQF's
 * published values (D. Laidig, T. Seel, "VQF: Highly accurate IMU orientation estimation with
 * bias estimation and magnetic disturbance rejection", Information Fusion 91, 2023); they are
 * fixed, not settings. Initial attitude: from the first sample (accelerometer exactly up,
 * horizontal field along +x).
 *
 * Per update: no division, no trigonometry, one reciprocal square root; all products through
 * qahrs_fixed.h. Internal formats: q Q2.30; rate Q7.25 rad/s; accelerometer Q6.26 in g; field
 * Q3.29 scaled by a power of two fixed at the first magnetometer sample (so uT, gauss or raw
 * counts all work; components saturate at 4 to 8 times the first field's largest component),
 * rotated to the earth frame from a rounded 16-bit copy (Q2.14, 13-15 significant bits).
 *
 * Limits: sample rate 10 .. 1000 Hz; accelerometer within +-16 g (saturated beyond);
 * gyro within +-64 rad/s (saturated); gyro bias estimate +-2 deg/s (calibrate a larger offset
 * first, e.g. with the still-average of the calibration module, or seed it with
 * qahrs_thf_set_gyro_bias up to that range). By design (as in VQF) a rotation slower than
 * 2 deg/s that lasts longer than 1.5 s with a still accelerometer is taken for bias, up to the
 * +-2 deg/s clip; set rest_bias = 0 where that matters (turntables).
 *
 * Measured (tests/thf, bench/fw/ops_fixed_thf.c): BROAD, nine trials, mean total RMSE 2.02 deg
 * at 285.7 Hz (first-sample or learned reference), 2.03 deg at ~119 Hz, 2.17 deg at ~59.5 Hz;
 * within 0.015 deg of the double-precision reference on every trial and rate; the AVR build
 * leaves a state identical byte for byte to the host build's, at -O2 and at -Os. ATmega328P at
 * -O2 (worst case, cycles): 9-axis update 12,749 (rest path; 12,569 otherwise), 6-axis 8,794,
 * first update (initial attitude) 16,704; whole pipeline (raw-count scaling, magnetometer
 * calibration, update, Euler angles) 15,482 on its worst (rest) path (bench, 2026-12-21).
 * Flash (qahrs_thf.c, 2026-12-21): 14,071 B at -O2 (bench link map); 8,477 B at -Os
 * -mcall-prologues -mstrict-X (the example firmware's build of lib/; 9,147 B at plain -Os),
 * where compact forms of the update's helpers are compiled (same results). 128-byte state.
 */
#ifndef QAHRS_THF_H
#define QAHRS_THF_H

#include <stdint.h>

#include "qahrs/qahrs_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** @brief Where the magnetic reference field (norm and dip) comes from. */
typedef enum {
    QAHRS_THF_REF_FIRST_SAMPLE = 0, /**< trust the first sample's field (start known clean) */
    QAHRS_THF_REF_LEARN = 1,        /**< learn it: the first field that stays consistent for 5 s
                                         (no heading correction until then) */
} qahrs_thf_ref_mode_t;

/** @brief Filter settings. */
typedef struct {
    fix16_t sample_rate_hz; /**< update rate, 10 .. 1000 Hz (Q16.16) */
    fix16_t accel_one_g;    /**< what the accelerometer reads at 1 g in the caller's unit:
                                 1.0 for g, 9.80665 for m/s^2, counts per g for raw; >= 1/32 */
    fix16_t tau_acc_s;      /**< inclination time constant of each section, s (0 = off) */
    fix16_t tau_mag_s;      /**< heading correction time constant, s (0 = off) */
    uint8_t rest_bias;      /**< 1: estimate the gyro bias in rest phases */
    uint8_t mag_rejection;  /**< 1: magnetic disturbance rejection */
    uint8_t mag_ref;        /**< a qahrs_thf_ref_mode_t */
} qahrs_thf_settings_t;

/** @brief Defaults: 119 Hz, accelerometer in g, tau_acc 2 s, tau_mag 9 s, rest bias on,
 * rejection on, first-sample reference. */
extern const qahrs_thf_settings_t qahrs_thf_default_settings;

/** @brief Filter state, 128 bytes on AVR (caller-allocated; treat the members as private). */
typedef struct {
    /* ordered for AVR: most members the update reads outside loops lie within 64 bytes of the
     * start, where ldd/std reach them from the state pointer directly (displacement 0..63) */
    qahrs_quat_t q;       /**< attitude, Q2.30 */
    int32_t s1[2], s2[2]; /**< earth-frame horizontal accelerometer low-pass sections, Q6.26 g */
    int32_t k_acc, k_mag, k_ref; /**< gains k(tau), Q2.30 */
    int32_t half_dt;             /**< dt/2, scaled 2^35 */
    int32_t acc_r;               /**< accelerometer to Q6.26 g: (a << acc_shift) * acc_r / 2^30 */
    uint8_t block_shift;         /**< log2 of the rest block length */
    int8_t acc_shift;            /**< see acc_r */
    int8_t mag_shift;            /**< Q16.16 field << mag_shift (>> if negative) = scaled Q3.29 */
    uint8_t flags;               /**< internal flags */
    uint16_t und_n;              /**< 0.5 s in samples (1.5 s, 5 s, 20 s, 60 s: 3, 10, 40, 120 x) */
    int16_t cur_h, cur_v;        /**< field smoothed for the tests (tau 0.05 s), scaled Q2.14 */
    uint16_t und_count;          /**< samples in a row the field agreed with the reference */
    uint16_t reject_count;       /**< samples of heading rejection */
    uint16_t cand_count;         /**< samples the candidate field has been seen */
    int16_t cand_h, cand_v;      /**< candidate new reference field, scaled Q2.14 */
    int16_t k_rest, k_cur;       /**< gains k(0.5 s), k(0.05 s), Q1.15 */
    uint16_t rest_count;         /**< still samples (minus completed blocks) */
    int16_t bias[3];             /**< gyro bias, rad/s * 2^17 */
    int32_t ref_h, ref_v; /**< reference field: horizontal and vertical (up) part, scaled Q3.29 */
    int32_t glp[3];       /**< gyro low-pass (rest detection), Q8.24 rad/s */
    int32_t alp[3];       /**< accelerometer low-pass (rest detection), Q6.26 g */
    int32_t bsum[3];      /**< rest block sum of the gyro, Q16.16 rad/s */
} qahrs_thf_t;

/**
 * @brief Initialise (attitude is set from the first update's accelerometer and magnetometer).
 * May divide (64-bit) to compute the gains; update never does.
 * @return QAHRS_OK, or QAHRS_ERR_INVAL for a NULL pointer, a rate outside 10 .. 1000 Hz,
 * accel_one_g < 1/32, a negative or too short (< 2/rate) time constant or an unknown mag_ref.
 */
int qahrs_thf_init(qahrs_thf_t *f, const qahrs_thf_settings_t *s);

/**
 * @brief One update. gyro in rad/s (Q16.16); accel in the unit of accel_one_g; mag in any
 * unit (Q16.16: uT, gauss or counts), or NULL (or a zero vector) for a 6-axis update.
 * A zero accelerometer vector skips the inclination correction (and, on the first call,
 * delays the start).
 */
void qahrs_thf_update(qahrs_thf_t *f, const qahrs_vec3_t *gyro, const qahrs_vec3_t *accel,
                      const qahrs_vec3_t *mag);

/** @brief The current attitude estimate (Q2.30, sensor to NWU earth). */
static inline const qahrs_quat_t *qahrs_thf_quat(const qahrs_thf_t *f)
{
    return &f->q;
}

/** @brief 1 while the sensor is detected at rest (1.5 s still), else 0. */
int qahrs_thf_resting(const qahrs_thf_t *f);

/** @brief 1 while the magnetic field disagrees with the reference (heading correction reduced
 * or stopped), else 0. */
int qahrs_thf_mag_disturbed(const qahrs_thf_t *f);

/** @brief The current gyro bias estimate, rad/s (Q16.16). */
void qahrs_thf_gyro_bias(const qahrs_thf_t *f, qahrs_vec3_t *bias);

/** @brief Seed the bias (rad/s, each axis within +-2 deg/s). @return QAHRS_ERR_RANGE beyond. */
int qahrs_thf_set_gyro_bias(qahrs_thf_t *f, const qahrs_vec3_t *bias);

/**
 * @brief The reference field in the NWU earth frame, in the magnetometer's unit (Q16.16):
 * (horizontal, 0, vertical-up); dip = atan2(-z, x).
 * @return QAHRS_OK, or QAHRS_ERR_STATE when there is none yet (learning, or no magnetometer).
 */
int qahrs_thf_mag_reference(const qahrs_thf_t *f, qahrs_vec3_t *field);

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_THF_H */
