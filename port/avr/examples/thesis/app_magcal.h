/**
 * @file app_magcal.h
 * @brief Magnetometer calibration mode of the example firmware (issue 7; built with APP_MAGCAL=1).
 *
 * At boot the EEPROM record (port/avr/magcal_store.h: version and CRC) is loaded and replaces the
 * app_config.h calibration; a blank EEPROM, a bad CRC or version, or a record for another full
 * scale is reported and the app_config.h calibration stays in use.
 *
 * Commands:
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
