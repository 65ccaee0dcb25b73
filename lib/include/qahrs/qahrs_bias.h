/**
 * @file qahrs_bias.h
 * @brief Still-calibration bias averaging of raw int16 sensor samples, with motion rejection.
 *
 * Usage: qahrs_bias_reset(), then qahrs_bias_add() for each raw sample while the device rests,
 * then qahrs_bias_finish() (gyroscope, magnetometer offsets) or qahrs_bias_accel_finish()
 * (accelerometer: also removes 1 g from the axis that faces up).
 *
 * Accumulation is exact integer arithmetic: samples are centred on the first one (deviations
 * fit 17 bits), the sum is int32 and the sum of squares a 48-bit split accumulator, so up to
 * QAHRS_BIAS_MAX_SAMPLES samples of any value never overflow. The per-sample cost is a handful
 * of 16-bit operations and one 16 x 16 product per axis; the divisions and the square root are
 * in the finish step (called once). The mean is exact (rounded half up to Q16.16); the standard
 * deviation is within 2^-15 counts below 2 counts and within 2^-15 relative above.
 *
 * Spread: the result gives, per axis, the sample standard deviation (n - 1 in the denominator)
 * and the peak-to-peak range (max - min). The motion limit applies to the standard deviation:
 * noise of a resting LSM9DS1 gyroscope is a few counts, a hand-held device moves it by tens to
 * thousands.
 */
#ifndef QAHRS_BIAS_H
#define QAHRS_BIAS_H

#include <stdint.h>

#include "qahrs/qahrs_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** @brief Largest sample count one accumulator takes (the sum of deviations stays in int32). */
#define QAHRS_BIAS_MAX_SAMPLES 32768u

/** @brief Accumulator state (caller-allocated; treat as opaque). */
typedef struct {
    int16_t ref[3];    /**< first sample: the centre of the deviations */
    int16_t min[3];    /**< smallest sample per axis */
    int16_t max[3];    /**< largest sample per axis */
    int32_t sum[3];    /**< sum of (sample - ref) */
    uint32_t sq_lo[3]; /**< sum of (sample - ref)^2, low 32 bits */
    uint16_t sq_hi[3]; /**< ... and bits 32..47 */
    uint16_t n;        /**< samples so far */
} qahrs_bias_acc_t;

/** @brief Result of a calibration, all in Q16.16 raw counts. */
typedef struct {
    qahrs_vec3_t mean; /**< mean per axis (for the accelerometer variant: with 1 g removed) */
    qahrs_vec3_t std;  /**< sample standard deviation per axis */
    uint16_t range[3]; /**< max - min per axis, counts (exact; up to 65535) */
    uint16_t n;        /**< number of samples */
    int8_t up_axis; /**< accelerometer variant: +1/+2/+3 = +x/+y/+z faces up, -1.. = -x..; else 0 */
} qahrs_bias_t;

/** @brief Start a new accumulation. */
void qahrs_bias_reset(qahrs_bias_acc_t *acc);

/**
 * @brief Add one raw sample (x, y, z counts).
 * @return QAHRS_OK, QAHRS_ERR_RANGE when QAHRS_BIAS_MAX_SAMPLES samples are already in (the
 *         sample is not added), QAHRS_ERR_INVAL for NULL pointers
 */
int qahrs_bias_add(qahrs_bias_acc_t *acc, const int16_t raw[3]);

/**
 * @brief Mean and spread of the samples so far (the accumulator is not changed).
 * @param max_std largest acceptable standard deviation on any axis, Q16.16 counts; 0 = no check
 * @param out filled in whenever n >= 2, also when the motion check fails
 * @return QAHRS_OK; QAHRS_ERR_MOTION if some axis' standard deviation exceeds @p max_std;
 *         QAHRS_ERR_DEGENERATE for fewer than 2 samples; QAHRS_ERR_INVAL for NULL pointers
 */
int qahrs_bias_finish(const qahrs_bias_acc_t *acc, fix16_t max_std, qahrs_bias_t *out);

/**
 * @brief Accelerometer variant: as qahrs_bias_finish, then find the axis that faces up (largest
 * |mean|, either sign) and remove 1 g from it, so that mean is the zero-g offset.
 *
 * Assumes the device rests with one axis (close to) vertical; a tilt by alpha leaves an error of
 * g (1 - cos alpha) on that axis and g sin alpha on the others.
 * @param one_g_counts 1 g in counts, Q16.16 (qahrs_units_accel_one_g_counts()), > 0
 * @return as qahrs_bias_finish; also QAHRS_ERR_DEGENERATE if no axis reads at least half of
 *         1 g (wrong full-scale setting, or free fall), QAHRS_ERR_INVAL if one_g_counts <= 0
 */
int qahrs_bias_accel_finish(const qahrs_bias_acc_t *acc, fix16_t max_std, fix16_t one_g_counts,
                            qahrs_bias_t *out);

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_BIAS_H */
