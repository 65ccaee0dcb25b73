/**
 * @file qahrs_units.h
 * @brief LSM9DS1 raw counts to physical units (rad/s, g, gauss) for every full-scale setting.
 *
 * Sensitivities are the typical values of the LSM9DS1 datasheet (table 3):
 *  - gyroscope  245 / 500 / 2000 dps:   8.75 / 17.5 / 70 mdps/LSB  -> output rad/s
 *  - accelerometer 2 / 4 / 8 / 16 g:    0.061 / 0.122 / 0.244 / 0.732 mg/LSB -> output g
 *  - magnetometer 4 / 8 / 12 / 16 gauss: 0.14 / 0.29 / 0.43 / 0.58 mgauss/LSB -> output gauss
 *
 * The enums are dense indices (0, 1, 2, ...), NOT register bit patterns; the LSM9DS1 driver maps
 * them to its CTRL register fields.
 *
 * Rounding: each output component is round-half-up(raw * k * 2^16) computed as
 * floor((raw * K + 2^23) / 2^24) with K = round(k * 2^40) (k = units per LSB). The constant K is
 * within 0.5 of k * 2^40, so for |raw| <= 32768 the result differs from the correctly rounded
 * Q16.16 value only when the exact value lies within 2^-9 LSB of a rounding boundary; the error
 * against the exact product is at most 0.5 + 2^-9 Q16.16 LSB. The hot-path functions use only
 * 16 x 16 -> 32-bit products (no division, no 64-bit arithmetic).
 */
#ifndef QAHRS_UNITS_H
#define QAHRS_UNITS_H

#include <stdint.h>

#include "qahrs/qahrs_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** @brief Gyroscope full scale (dense index, not the FS_G register bits). */
typedef enum {
    QAHRS_GYRO_FS_245 = 0,  /**< +-245 dps, 8.75 mdps/LSB */
    QAHRS_GYRO_FS_500 = 1,  /**< +-500 dps, 17.5 mdps/LSB */
    QAHRS_GYRO_FS_2000 = 2, /**< +-2000 dps, 70 mdps/LSB */
} qahrs_gyro_fs_t;

/** @brief Accelerometer full scale (dense index, not the FS_XL register bits). */
typedef enum {
    QAHRS_ACCEL_FS_2G = 0,  /**< +-2 g, 0.061 mg/LSB */
    QAHRS_ACCEL_FS_4G = 1,  /**< +-4 g, 0.122 mg/LSB */
    QAHRS_ACCEL_FS_8G = 2,  /**< +-8 g, 0.244 mg/LSB */
    QAHRS_ACCEL_FS_16G = 3, /**< +-16 g, 0.732 mg/LSB */
} qahrs_accel_fs_t;

/** @brief Magnetometer full scale (dense index, not the FS register bits). */
typedef enum {
    QAHRS_MAG_FS_4GS = 0,  /**< +-4 gauss, 0.14 mgauss/LSB */
    QAHRS_MAG_FS_8GS = 1,  /**< +-8 gauss, 0.29 mgauss/LSB */
    QAHRS_MAG_FS_12GS = 2, /**< +-12 gauss, 0.43 mgauss/LSB */
    QAHRS_MAG_FS_16GS = 3, /**< +-16 gauss, 0.58 mgauss/LSB */
} qahrs_mag_fs_t;

/**
 * @brief Raw gyroscope counts to rad/s (Q16.16).
 * @param fs full scale the sensor is configured for
 * @param raw x, y, z counts as read from OUT_X_G..OUT_Z_G
 * @param out angular rate in rad/s, Q16.16
 * @return QAHRS_OK, or QAHRS_ERR_INVAL for a NULL pointer or an unknown @p fs (out untouched)
 */
int qahrs_units_gyro(qahrs_gyro_fs_t fs, const int16_t raw[3], qahrs_vec3_t *out);

/**
 * @brief Raw accelerometer counts to g (Q16.16).
 * @return QAHRS_OK, or QAHRS_ERR_INVAL for a NULL pointer or an unknown @p fs (out untouched)
 */
int qahrs_units_accel(qahrs_accel_fs_t fs, const int16_t raw[3], qahrs_vec3_t *out);

/**
 * @brief Raw magnetometer counts to gauss (Q16.16).
 * @return QAHRS_OK, or QAHRS_ERR_INVAL for a NULL pointer or an unknown @p fs (out untouched)
 */
int qahrs_units_mag(qahrs_mag_fs_t fs, const int16_t raw[3], qahrs_vec3_t *out);

/**
 * @brief As qahrs_units_gyro for counts already in Q16.16 (for example a bias mean from
 * qahrs_bias.h). Not meant for the per-sample path (uses 64-bit products). Every int32 input
 * is in range. Rounding: round-half-up(counts * K / 2^40), K as above (error <= 0.5 + 2^-9 LSB).
 */
int qahrs_units_gyro_q16(qahrs_gyro_fs_t fs, const qahrs_vec3_t *counts, qahrs_vec3_t *out);

/** @brief As qahrs_units_gyro_q16, for accelerometer counts in Q16.16 -> g. */
int qahrs_units_accel_q16(qahrs_accel_fs_t fs, const qahrs_vec3_t *counts, qahrs_vec3_t *out);

/** @brief As qahrs_units_gyro_q16, for magnetometer counts in Q16.16 -> gauss. */
int qahrs_units_mag_q16(qahrs_mag_fs_t fs, const qahrs_vec3_t *counts, qahrs_vec3_t *out);

/**
 * @brief Per-sample fast scaling of one sensor: out = round(raw * m / 2^s), one 16 x 16 -> 32
 * product per axis (built once by qahrs_units_scale_gyro() / _accel() / _mag()).
 *
 * m is the sensitivity (Q16.16 output LSB per count) as a 16-bit mantissa, m in [2^15, 2^16),
 * m = round(K 2^(s - 24)) with K the 2^-40 constant of the exact functions above, and s the
 * largest shift that keeps m below 2^16. Rounding half up. Error against the exact datasheet
 * product raw * k * 2^16 (Q16.16 LSB): at most 0.5 + |raw| (2^-(s+1) + 2^-25), i.e. below
 * 2^-16 of the full-scale output plus half an LSB. Bounds (Q16.16 LSB): gyro 245 / 500 / 2000
 * dps: s = 12 / 11 / 9, <= 4.6 / 8.6 / 32.6 (7e-5 / 1.3e-4 / 5e-4 rad/s; at 2000 dps 0.4 of one
 * sensor count); accel 2 / 4 / 8 / 16 g: s = 14 / 13 / 12 / 10, <= 1.6 / 2.6 / 4.6 / 16.6 (at most
 * 0.02 sensor counts); mag 4 / 8 / 12 / 16 gauss: s = 12 / 11 / 11 / 10, <= 4.6 / 8.6 / 8.6 /
 * 16.6 (at most 0.05 sensor counts). tests/conv/test_units.c checks every int16
 * count against double and prints the measured maxima. Use the exact functions above where
 * half an LSB matters (calibration), this one per sample. On AVR an assembly kernel
 * (port/avr/kernels/qahrs_units_avr.S, bit-exact with qahrs_units_apply_c()) takes 195 cycles
 * per sensor (three axes, any input and full scale), against ~340 for the exact functions.
 */
typedef struct {
    uint16_t m;    /**< mantissa, Q16.16 output LSB per count times 2^s */
    uint16_t half; /**< 2^(s-1), the rounding term */
    uint8_t s;     /**< right shift, 9..16 */
    uint8_t f;     /**< 2^(16-s), 1..128 (the AVR kernel shifts by multiplying with it) */
} qahrs_units_scale_t;

/**
 * @brief Build the fast gyroscope scaling (counts -> rad/s, Q16.16) for one full scale.
 * @return QAHRS_OK, or QAHRS_ERR_INVAL for a NULL pointer or an unknown @p fs (sc untouched)
 */
int qahrs_units_scale_gyro(qahrs_gyro_fs_t fs, qahrs_units_scale_t *sc);

/** @brief As qahrs_units_scale_gyro, accelerometer counts -> g. */
int qahrs_units_scale_accel(qahrs_accel_fs_t fs, qahrs_units_scale_t *sc);

/** @brief As qahrs_units_scale_gyro, magnetometer counts -> gauss (see also
 * qahrs_magmodel_raw_init(), which folds this into the hard/soft-iron correction). */
int qahrs_units_scale_mag(qahrs_mag_fs_t fs, qahrs_units_scale_t *sc);

/**
 * @brief Per-sample scaling: out_i = round(raw_i * sc->m / 2^sc->s) (see qahrs_units_scale_t).
 * No checks on the hot path: every input is in range; @p sc must come from a qahrs_units_scale_*
 * function (which validates the full scale) and the pointers must be valid.
 */
void qahrs_units_apply(const qahrs_units_scale_t *sc, const int16_t raw[3], qahrs_vec3_t *out);

/**
 * @brief Portable C definition of qahrs_units_apply() (the reference the AVR kernel
 * port/avr/kernels/qahrs_units_avr.S is proved bit-exact against; same results everywhere).
 */
void qahrs_units_apply_c(const qahrs_units_scale_t *sc, const int16_t raw[3], qahrs_vec3_t *out);

/**
 * @brief The exact constant behind the magnetometer conversion: K = round(k 2^40), k in gauss
 * per count (for building derived models such as qahrs_magmodel_raw_t).
 * @return K, or 0 for an unknown @p fs
 */
uint32_t qahrs_units_mag_k40(qahrs_mag_fs_t fs);

/**
 * @brief Counts that correspond to 1 g at this accelerometer full scale, Q16.16
 * (1000 / (mg/LSB), for example 16393.44 at +-2 g), rounded to nearest; 0 for an unknown @p fs.
 * Feed it to qahrs_bias_accel_finish().
 */
fix16_t qahrs_units_accel_one_g_counts(qahrs_accel_fs_t fs);

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_UNITS_H */
