/**
 * @file app_magcal.h
 * @brief Magnetometer calibration of the example firmware (issue 7): the boot-time load of the
 * stored record (app_magcal_load.c, every build with APP_MAGCAL_LOAD = 1, the default) and the
 * calibration mode (app_magcal.c, built with APP_MAGCAL = 1).
 *
 * At boot the EEPROM record (port/avr/magcal_store.h: version and CRC) is loaded and replaces the
 * app_config.h calibration: "# magcal: calibration loaded from EEPROM" and the "M S" line; a
 * blank EEPROM, a bad CRC or version, or a record for another full scale is reported ("# magcal:
 * no stored calibration (<why>): using app_config.h") and the app_config.h calibration stays in
 * use. The record may come from the calibration mode or from the separate calibration firmware
 * (port/avr/examples/calibrate, the two-image flow on a 328P, where the mode does not fit).
 *
 * Commands of the calibration mode (APP_MAGCAL = 1):
 *   magcal          start a session: rotate the board through all headings, tilting it (the
 *                   attitude output goes on; the hard iron is then removed in software);
 *                   a progress line every 100 accepted samples
 *   magcal end      solve now (also done by itself at APP_MAGCAL_SAMPLES accepted samples)
 *   magcal stop     abandon the session (the previous calibration stays)
 *   reboot          reset through the watchdog (the stored record is then loaded as at power-up)
 * Result: "# magcal: result rc=<code> <ok|rotate more|disturbed|too few...> field=... rms_mG=...
 * unc_hard%=... unc_soft%=... axis_ratio=..."; when the gate passed, the calibration in use
 * "M S <9 x Q16.16> h <3 x counts>" and "# magcal: stored in EEPROM".
 */
#ifndef APP_MAGCAL_H
#define APP_MAGCAL_H

#include <stdint.h>

#include "app_config.h"
#include "qahrs/qahrs_magcal.h"

/** Sensitivity of the configured magnetometer full scale in micro-gauss per count (the record's
 * lsb_ugauss: a record for another full scale is not used). */
#define APP_MAG_LSB_UGAUSS                                                                         \
    (APP_MAG_FS == QAHRS_MAG_FS_4GS    ? 140u                                                      \
     : APP_MAG_FS == QAHRS_MAG_FS_8GS  ? 290u                                                      \
     : APP_MAG_FS == QAHRS_MAG_FS_12GS ? 430u                                                      \
                                       : 580u)

/**
 * @brief Use a calibration (app_set_mag_calibration): hard iron rounded to counts, S from Q2.30
 * to Q16.16 (rounded); prints it as the "M S <9 x Q16.16> h <3 x counts>" line.
 * @param s_q30 soft-iron correction S, row-major, Q2.30 (qahrs_magcal_result_t's s)
 * @param h_q16 hard-iron offset in counts, Q16.16 (qahrs_magcal_result_t's h)
 */
void app_magcal_use(const int32_t s_q30[9], const int32_t h_q16[3]);

/** @brief Load the stored calibration and report it (call once the sensor is configured). */
void app_magcal_boot(void);

/**
 * @brief Feed the magnetometer reading of this loop tick (raw counts, accel/gyro frame, with the
 * sensor's offset registers as the mode set them). Does the session's sampling; runs the solve
 * when the session ends.
 * @return 1 when it ran the solve (the loop lost ticks: restart it), else 0
 */
uint8_t app_magcal_tick(const int16_t raw_mag[3]);

/** @brief The "magcal" command. */
void app_magcal_cmd(const char *args);

/** @brief The "reboot" command (watchdog reset). */
void app_magcal_reboot(const char *args);

#endif /* APP_MAGCAL_H */
