/*
 * Boot-time load of the stored magnetometer calibration (see app_magcal.h), in every build with
 * APP_MAGCAL_LOAD = 1 (the default): the EEPROM record written by the calibration mode
 * (thesis_magcal.elf) or by the separate calibration firmware (port/avr/examples/calibrate,
 * which fits a 328P) replaces the app_config.h calibration; a blank EEPROM, a bad CRC or version,
 * or a record for another full scale is reported and app_config.h stays in use.
 * Needs only the record check (port/avr/magcal_store.c qahrs_avr_magcal_read: magic, version and
 * the CRC of lib/ qahrs_magcal_store.c; the fields are read in place, no unpack, no float, no
 * solver).
 *
 * Cost (avr-size / avr-nm, 2026-12-21, against an APP_MAGCAL_LOAD=0 build of the same tree):
 * thesis.elf +854 B (26,564 -> 27,418 B), thesis_thf.elf +856 B (30,722 -> 31,578 B, 166 B under
 * the 31,744 B gate): app_magcal_use 218 B, app_magcal_boot 158 B, qahrs_avr_magcal_read 90 B,
 * the CRC of lib/ 54 B, eeprom_read_block 32 B, the messages; reading the fields in place instead
 * of qahrs_magcal_record_unpack saves its 404 B. No static RAM. Simulated two-image flow
 * (test_firmware_sim, test_record_*): the calibration firmware's record loaded by thesis.elf
 * gives 0.55 deg RMS of printed heading under a distortion unlike app_config.h's, against
 * 19.4 deg RMS without it (thesis_thf.elf: 0.25 against 19.8 deg).
 */
#include "app_config.h"

#if APP_MAGCAL_LOAD

#include <avr/pgmspace.h>
#include <string.h>

#include "app.h"
#include "app_magcal.h"
#include "magcal_store.h"
#include "qahrs/qahrs_error.h"
#include "qahrs_avr.h"

void app_magcal_use(const int32_t s_q30[9], const int32_t h_q16[3])
{
    int16_t hard[3];
    fix16_t soft[9];
    uint8_t i;
    for (i = 0; i < 9u; i++) {
        soft[i] = (fix16_t)((s_q30[i] + 8192) >> 14);
    }
    for (i = 0; i < 3u; i++) {
        hard[i] = (int16_t)((h_q16[i] + 32768L) >> 16);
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
    uint8_t rec[QAHRS_MAGCAL_RECORD_BYTES];
    int rc = qahrs_avr_magcal_read(rec);
    /* the fields in place (little-endian, as the AVR): no unpack into a qahrs_magcal_result_t */
    uint16_t lsb = (uint16_t)(rec[QAHRS_AVR_MAGCAL_REC_LSB] |
                              ((uint16_t)rec[QAHRS_AVR_MAGCAL_REC_LSB + 1u] << 8));
    uint8_t valid = (uint8_t)(rec[QAHRS_AVR_MAGCAL_REC_FLAGS] & 1u);
    if (rc == QAHRS_OK && valid && lsb == APP_MAG_LSB_UGAUSS) {
        int32_t s[9], h[3];
        memcpy(s, &rec[QAHRS_AVR_MAGCAL_REC_S], sizeof s);
        memcpy(h, &rec[QAHRS_AVR_MAGCAL_REC_H], sizeof h);
        qahrs_avr_uart_puts_P(PSTR("# magcal: calibration loaded from EEPROM\r\n"));
        app_magcal_use(s, h);
        return;
    }
    qahrs_avr_uart_puts_P(PSTR("# magcal: no stored calibration ("));
    qahrs_avr_uart_puts_P(rc != QAHRS_OK ? (rec[0] == 0xFFu ? PSTR("EEPROM blank")
                                                            : PSTR("bad CRC or version"))
                                         : PSTR("other full scale or not valid"));
    qahrs_avr_uart_puts_P(PSTR("): using app_config.h\r\n"));
}

#endif /* APP_MAGCAL_LOAD */
