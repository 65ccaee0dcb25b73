/**
 * @file app_config.h
 * @brief Every setting of the thesis example firmware in one place.
 *
 * Plain numeric macros only (no AVR header): the simulation tests include this file too, so the
 * virtual sensor and the firmware agree on the rate, the full scales and the magnetometer
 * calibration without copies.
 */
#ifndef APP_CONFIG_H
#define APP_CONFIG_H

#include "qahrs/qahrs_lsm9ds1.h"

/* ---- sensor ---- */
/** Gyro/accel output data rate: THE one place to change the loop rate. The Timer1 loop period,
 * the filter's sample rate and the sensor's ODR all follow it (and the "odr" serial command
 * changes all three together at run time). 59.5 Hz is the thesis rate. */
#define APP_ODR      QAHRS_LSM9DS1_ODR_59_5
#define APP_GYRO_FS  QAHRS_GYRO_FS_245
#define APP_ACCEL_FS QAHRS_ACCEL_FS_2G
#define APP_MAG_FS   QAHRS_MAG_FS_4GS
#define APP_MAG_ODR  QAHRS_LSM9DS1_MODR_80
/** WHO_AM_I is re-checked this often while running: a lost sensor is reported and re-initialised.
 */
#define APP_ID_CHECK_MS 1000
/** Data-ready wait limit in ms (longer than two periods at 14.9 Hz; nothing waits forever). */
#define APP_SENSOR_TIMEOUT_MS 150

/* ---- bus and serial ---- */
/** SPI clock = F_CPU / APP_SPI_DIV: 128 -> 125 kHz (the thesis setting). */
#define APP_SPI_DIV 128
#define APP_BAUD    115200UL

/* ---- still calibration of gyro and accelerometer ---- */
/** Samples averaged (the thesis used 1000). */
#define APP_CAL_SAMPLES 1000
/** Samples discarded first (gyro turn-on transient). */
#define APP_CAL_DISCARD 10
/** Motion check (qahrs_bias), every 16 samples and at the end: the calibration is rejected as
 * soon as, on any axis, the standard deviation or the peak-to-peak range exceeds its limit, in
 * counts. Gyro (+-245 dps, 8.75 mdps/LSB): std 60 (0.5 dps), range 400 (3.5 dps). Accel (+-2 g,
 * 0.061 mg/LSB): std 120 (7 mg), range 800 (49 mg). Magnetometer (+-4 gauss, 0.14 mgauss/LSB):
 * std 60 (8 mgauss), range 300 (42 mgauss, about 11 deg of heading at 0.21 gauss horizontal
 * field). A resting LSM9DS1 shows std of about 15 / 25 / 15 counts. The magnetometer catches a
 * slow turn about the vertical at a constant rate, which neither gyro nor accelerometer sees. */
#define APP_CAL_GYRO_STD     60
#define APP_CAL_GYRO_SPREAD  400
#define APP_CAL_ACCEL_STD    120
#define APP_CAL_ACCEL_SPREAD 800
#define APP_CAL_MAG_STD      60
#define APP_CAL_MAG_SPREAD   300
/** Accelerometer zero-g offset, the thesis method: 1 = when the device rests level (one axis
 * vertical, the other two within APP_CAL_ACCEL_MAX_LEVEL counts of zero), offset = mean - 1 g on
 * the vertical axis (qahrs_bias_accel_finish); resting tilted, the offset is not taken (a tilt
 * cannot be told from an offset) and a message says so. 0 = gyro bias only. */
#define APP_CAL_ACCEL_LEVEL 1
/** 2460 counts at +-2 g = 150 mg: beyond the LSM9DS1's zero-g offset (+-90 mg typical), so
 * more means tilt (about 8.6 deg). */
#define APP_CAL_ACCEL_MAX_LEVEL 2460

/* ---- magnetometer calibration (offline ellipsoid fit, accel/gyro frame, gauss) ----
 * Model: measured = S_dist * true + h. The firmware writes h to the sensor's hard-iron offset
 * registers (the sensor subtracts it) and multiplies by APP_MAG_SOFT = S_dist^-1 in software:
 * m = APP_MAG_SOFT * (measured - h). */
#define APP_MAG_HARD_X  0.080
#define APP_MAG_HARD_Y  (-0.120)
#define APP_MAG_HARD_Z  0.045
#define APP_MAG_SOFT_XX 0.950
#define APP_MAG_SOFT_XY 0.020
#define APP_MAG_SOFT_XZ (-0.010)
#define APP_MAG_SOFT_YX 0.020
#define APP_MAG_SOFT_YY 1.040
#define APP_MAG_SOFT_YZ 0.015
#define APP_MAG_SOFT_ZX (-0.010)
#define APP_MAG_SOFT_ZY 0.015
#define APP_MAG_SOFT_ZZ 0.990

/* ---- stored magnetometer calibration and calibration mode (issue 7) ---- */
/** 1 (default): at boot the EEPROM record (port/avr/magcal_store.h: version + CRC, written by
 * the calibration mode or by the separate calibration firmware port/avr/examples/calibrate)
 * replaces the calibration below; blank, corrupt or for another full scale: reported, the
 * numbers below stay (app_magcal.h). 0: the numbers below only. APP_MAGCAL = 1 implies it. */
#ifndef APP_MAGCAL_LOAD
#define APP_MAGCAL_LOAD 1
#endif
/** 1: the "magcal" serial command (on-device hard/soft-iron calibration, qahrs_magcal.h), the
 * result stored in EEPROM (and loaded at boot, as APP_MAGCAL_LOAD does); CMake builds it as
 * thesis_magcal.elf. 0: the app_config.h calibration only. */
#ifndef APP_MAGCAL
#define APP_MAGCAL 0
#endif
#if APP_MAGCAL && !APP_MAGCAL_LOAD
#undef APP_MAGCAL_LOAD
#define APP_MAGCAL_LOAD 1
#endif
/** Accepted samples at which a session ends by itself ("magcal end" ends it earlier); by hand,
 * about 1000 give a heading RMS around 0.4 deg (qahrs_magcal.h). */
#define APP_MAGCAL_SAMPLES 1500u

/* ---- filter ---- */
/** The attitude filter: APP_FILTER_MADGWICK (the thesis' filter, default) or APP_FILTER_THF (the
 * tilt-heading filter, qahrs_thf.h: rest-phase gyro bias, magnetic disturbance rejection). A
 * compile-time choice (one filter's code in flash): CMake builds thesis.elf (Madgwick) and
 * thesis_thf.elf (THF); -DAPP_FILTER=... (or the CMake cache variable QAHRS_APP_FILTER, which
 * sets it for thesis.elf / thesis_o2.elf) selects it for a build of your own. Measured in the
 * simulated firmware (test_firmware_sim, multi-axis motion at 59.5 Hz after convergence,
 * 2026-12-21): Madgwick 0.41 deg RMS (0.84 max), THF 0.24 deg RMS (0.58 max); at 119 Hz 0.26 and
 * 0.16 deg RMS. */
#define APP_FILTER_MADGWICK 0
#define APP_FILTER_THF      1
#ifndef APP_FILTER
#define APP_FILTER APP_FILTER_MADGWICK
#endif
/** Madgwick gain in rad/s after the warm-up, and during the warm-up (fast convergence from the
 * identity start). */
#define APP_BETA        0.10
#define APP_BETA_WARMUP 2.5
#define APP_WARMUP_MS   3000
/** THF time constants in s: inclination (each of its two low-pass sections) and heading
 * correction (the library's defaults; the THF starts from the first sample's attitude, no
 * warm-up). */
#define APP_THF_TAU_ACC 2.0
#define APP_THF_TAU_MAG 9.0

/* ---- output ---- */
/** Attitude line period in ms. */
#define APP_PRINT_MS 100
/** Status line period in ms (overruns, stack, temperature). */
#define APP_STATUS_MS 5000
/** Default output selection: bit 0 roll/pitch/yaw, 1 quaternion, 2 raw counts, 3 temperature
 * (the "out" command changes it at run time). */
#define APP_OUT_DEFAULT 0x01u
/** After reset, commands are read for this long before the sensor is started. */
#define APP_BOOT_CMD_MS 100

#endif /* APP_CONFIG_H */
