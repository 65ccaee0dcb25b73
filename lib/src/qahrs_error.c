#include "qahrs/qahrs_error.h"

const char *qahrs_strerror(int err)
{
    switch (err) {
    case QAHRS_OK: return "ok";
    case QAHRS_ERR_INVAL: return "invalid argument";
    case QAHRS_ERR_RANGE: return "value out of fixed-point range";
    case QAHRS_ERR_DEGENERATE: return "degenerate input";
    case QAHRS_ERR_STATE: return "call out of sequence";
    case QAHRS_ERR_MOTION: return "motion during still calibration";
    case QAHRS_ERR_BUS: return "bus transfer failed";
    case QAHRS_ERR_TIMEOUT: return "sensor data not ready (timeout)";
    case QAHRS_ERR_WHOAMI_AG: return "accel/gyro WHO_AM_I mismatch (sensor absent?)";
    case QAHRS_ERR_WHOAMI_M: return "magnetometer WHO_AM_I mismatch (sensor absent?)";
    case QAHRS_ERR_ABSENT_AG: return "accel/gyro does not answer (WHO_AM_I reads 0x00/0xFF)";
    case QAHRS_ERR_ABSENT_M: return "magnetometer does not answer (WHO_AM_I reads 0x00/0xFF)";
    case QAHRS_ERR_VERIFY: return "sensor register did not read back";
    case QAHRS_ERR_MAGCAL_COVERAGE: return "magnetometer calibration: rotate more";
    case QAHRS_ERR_MAGCAL_QUALITY: return "magnetometer calibration: fit rejected (disturbed?)";
    case QAHRS_ERR_MAGCAL_RECORD: return "stored magnetometer calibration invalid (CRC/version)";
    default: return "unknown error";
    }
}
