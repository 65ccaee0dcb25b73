/**
 * @file app.h
 * @brief Hooks of the example firmware for extensions (a magnetometer calibration mode with
 * EEPROM storage, say): the live magnetometer calibration and the sensor handle.
 */
#ifndef APP_H
#define APP_H

#include <stdint.h>

#include <fix16.h>

#include "qahrs/qahrs_lsm9ds1.h"

/** @brief The LSM9DS1 (valid once "# LSM9DS1 found" was printed). */
extern qahrs_lsm9ds1_t app_dev;

/**
 * @brief Replace the magnetometer calibration in use: the hard-iron offset in counts of the
 * configured full scale (accel/gyro frame; written to the sensor's offset registers) and the
 * soft-iron matrix (row-major, Q16.16), m = soft * (measured - hard). Starts from app_config.h.
 * @return QAHRS_OK or the driver's error from writing the offset registers
 */
int app_set_mag_calibration(const int16_t hard_counts[3], const fix16_t soft[9]);

/** @brief The calibration in use (either pointer may be NULL). */
void app_get_mag_calibration(int16_t hard_counts[3], fix16_t soft[9]);

/**
 * @brief 1: zero the sensor's hard-iron offset registers (raw readings then include the hard
 * iron, as a calibration session needs) and subtract the hard iron in software instead, so that
 * the attitude output goes on unchanged; 0: back to the offset registers.
 */
void app_mag_offset_in_software(uint8_t on);

#endif /* APP_H */
