/*
 * Boot-time load of the stored magnetometer calibration (see app_magcal.h), in every build with
 * APP_MAGCAL_LOAD = 1 (the default): the EEPROM record written by the calibration mode
 * (thesis_magcal.elf) or by the separate calibration firmware (tests/magcal/magcal_device_fw.c,
 * which fits a 328P) replaces the app_config.h calibration; a blank EEPROM, a bad CRC or version,
 * or a record for another full scale is reported and app_config.h stays in use.
 * Needs only the record code (port/avr/magcal_store.c, lib/ qahrs_magcal_store.c: CRC and
 * unpack, no float, no solver).
 *
 * Cost (avr-size / avr-nm, 2026-12-21): thesis.elf 26,316 -> 27,532 B (+1,216: record unpack
 * 404 B and CRC 54 B of lib/, app_magcal_use 212 B, app_magcal_boot 142 B, load and EEPROM
 * access 100 B, the messages), thesis_thf.elf 30,474 -> 31,688 B (56 B under the 31,744 B gate),
 * no static RAM, peak stack 525 -> 527 B. Simulated two-image flow (test_firmware_sim,
 * test_record_*): the calibration firmware's record loaded by thesis.elf gives 0.55 deg RMS of
 * printed heading under a distortion unlike app_config.h's, against 19.4 deg RMS without it.
 */
#include "app_config.h"

#if APP_MAGCAL_LOAD

#include <avr/eeprom.h>
#include <avr/pgmspace.h>

#include "app.h"
#include "app_magcal.h"
#include "magcal_store.h"
#include "qahrs/qahrs_error.h"
#include "qahrs_avr.h"

void app_magcal_use(const qahrs_magcal_result_t *r)
{
    const int32_t *s = &r->s[0][0]; /* row-major: no division by 3 for the indices */
    int16_t hard[3];
    fix16_t soft[9];
    uint8_t i;
    for (i = 0; i < 9u; i++) {
        soft[i] = (fix16_t)((s[i] + 8192) >> 14);
    }
    for (i = 0; i < 3u; i++) {
        hard[i] = (int16_t)((r->h[i] + 32768L) >> 16);
    }
    (void)app_set_mag_calibration(hard, soft);
    qahrs_avr_uart_puts_P(PSTR("M S"));
    for (i = 0; i < 9u; i++) {
        qahrs_avr_uart_putc(' ');
        qahrs_avr_uart_put_q16(soft[i], 5);
    }
    qahrs_avr_uart_puts_P(PSTR(" h"));
    for (i = 0; i < 3u; i++) {
        qahrs_avr_uart_putc(' ');
        qahrs_avr_uart_put_i32(hard[i]);
    }
    qahrs_avr_uart_puts_P(PSTR("\r\n"));
}

void app_magcal_boot(void)
{
    qahrs_magcal_result_t r;
    uint16_t lsb = 0;
    int rc = qahrs_avr_magcal_load(&r, &lsb);
    if (rc == QAHRS_OK && r.valid && lsb == APP_MAG_LSB_UGAUSS) {
        qahrs_avr_uart_puts_P(PSTR("# magcal: calibration loaded from EEPROM\r\n"));
        app_magcal_use(&r);
        return;
    }
    qahrs_avr_uart_puts_P(PSTR("# magcal: no stored calibration ("));
    qahrs_avr_uart_puts_P(
        rc != QAHRS_OK
            ? (eeprom_read_byte((const uint8_t *)(uintptr_t)QAHRS_AVR_MAGCAL_EEPROM_ADDR) == 0xFFu
                   ? PSTR("EEPROM blank")
                   : PSTR("bad CRC or version"))
            : PSTR("other full scale or not valid"));
    qahrs_avr_uart_puts_P(PSTR("): using app_config.h\r\n"));
}

#endif /* APP_MAGCAL_LOAD */
