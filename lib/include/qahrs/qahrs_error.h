/**
 * @file qahrs_error.h
 * @brief Error codes shared by every qahrs module: 0 is success, failures are negative.
 *
 * Functions that can fail return `int` (one of these values). Each module may add codes in its
 * own range below; the ranges keep every code distinct so that a number printed on a UART
 * identifies its cause.
 */
#ifndef QAHRS_ERROR_H
#define QAHRS_ERROR_H

#ifdef __cplusplus
extern "C" {
#endif

/** @brief qahrs error codes. */
enum qahrs_error {
    QAHRS_OK = 0,              /**< success */
    QAHRS_ERR_INVAL = -1,      /**< an argument is out of range or a pointer is NULL */
    QAHRS_ERR_RANGE = -2,      /**< a value would overflow its fixed-point format */
    QAHRS_ERR_DEGENERATE = -3, /**< input carries no information (zero vector, too few samples) */
    QAHRS_ERR_STATE = -4,      /**< call out of sequence (not initialised, not finished) */
    QAHRS_ERR_MOTION = -5,     /**< a still calibration saw motion (spread above the limit) */

    /* -16 .. -31: HAL and sensor driver */
    QAHRS_ERR_BUS = -16,           /**< the HAL reported a transfer failure */
    QAHRS_ERR_TIMEOUT = -17,       /**< data never became ready */
    QAHRS_ERR_WHOAMI_AG = -18,     /**< accel/gyro WHO_AM_I is not 0x68 (absent or wrong part) */
    QAHRS_ERR_WHOAMI_M = -19,      /**< magnetometer WHO_AM_I is not 0x3D (absent or wrong part) */
    QAHRS_ERR_ABSENT_AG = -20,     /**< accel/gyro die does not answer (WHO_AM_I reads 0x00/0xFF) */
    QAHRS_ERR_ABSENT_M = -21,      /**< magnetometer die does not answer (WHO_AM_I reads 0x00/0xFF) */
    QAHRS_ERR_VERIFY = -22,        /**< a written sensor register did not read back */

    /* -32 .. -47: magnetometer calibration */
    QAHRS_ERR_MAGCAL_COVERAGE = -32, /**< rotate more: the samples do not determine the ellipsoid */
    QAHRS_ERR_MAGCAL_QUALITY = -33,  /**< fit rejected by the quality gate (disturbed field, noise) */
    QAHRS_ERR_MAGCAL_RECORD = -34,   /**< stored calibration record invalid (magic, version, CRC) */
};

/** @brief A short constant English description of an error code (never NULL). */
const char *qahrs_strerror(int err);

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_ERROR_H */
