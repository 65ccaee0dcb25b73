/*
 * Calibration firmware for an Uno (ATmega328P + LSM9DS1, the thesis board and wiring,
 * port/avr/README.md): the on-device magnetometer calibration flow as a program of its own,
 * because the module (8.0 KB linked plus 1.3 KB of float routines, see qahrs_magcal.h) does not
 * fit next to the ~30 KB thesis firmware. Tested against the virtual LSM9DS1 in simavr
 * (tests/magcal/test_magcal_firmware, and tests/firmware's two-image flow).
 *
 * Boot: load the EEPROM record (port/avr/magcal_store.c, version + CRC) and report it, or report
 * "no calibration" (blank, other version, bad CRC). UART commands (115200 8N1, one per line):
 *   cal     start a session: hard-iron offset registers zeroed, the magnetometer read at its
 *           80 Hz, a progress line every 100 accepted samples, the solve on "end" or when the
 *           session is full (2047 accepted samples), the result printed and, when the gate
 *           passed, stored in EEPROM;
 *   end     solve now;
 *   reboot  reset through the watchdog (the record is then loaded as at power-up).
 * Lines: "# magcal ..." messages; "M S <9 x Q16> h <3 x counts>" the calibration in use.
 * Built twice: plain, and with MCF_PRELOAD_CORRUPT (an EEPROM image holding a record whose CRC
 * does not match, for the bad-CRC boot). Flash 16.8 KB of 32 KB, RAM 1.3 KB of 2 KB (the solve's
 * 670-byte work area is static here; measured 2026-12-21).
 */
#include <avr/eeprom.h>
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/pgmspace.h>
#include <stdint.h>

#include "magcal_report.h"
#include "magcal_store.h"
#include "qahrs/qahrs_error.h"
#include "qahrs/qahrs_lsm9ds1.h"
#include "qahrs/qahrs_magcal.h"
#include "qahrs_avr.h"

#if defined(MCF_PRELOAD_CORRUPT)
/* a record of version 1 with S = identity, h = 0, whose CRC does not match (last bytes) */
EEMEM __attribute__((used)) const uint8_t mcf_preload[QAHRS_MAGCAL_RECORD_BYTES] = {
    'Q', 'M', 1, 1, 140, 0, 0, 0, 0, 0x40, [58] = 0x12, [59] = 0x34};
#endif

#define TARGET_SAMPLES QAHRS_MAGCAL_MAX_SAMPLES

static qahrs_lsm9ds1_t dev;
static qahrs_magcal_t mc;
static qahrs_magcal_work_t work;
static qahrs_magcal_result_t res;
static const qahrs_magcal_config_t cfg = QAHRS_MAGCAL_CONFIG_LSM9DS1_4GS;
static char line[16];
static uint8_t len;

static void say(const char *s)
{
    qahrs_avr_uart_puts_P(s);
}

/* one command line, or 0 while none is complete */
static uint8_t get_line(void)
{
    int c;
    while ((c = qahrs_avr_uart_getc()) >= 0) {
        if (c == '\r' || c == '\n') {
            line[len] = '\0';
            len = 0;
            return line[0] != '\0';
        }
        if (len < sizeof line - 1u) {
            line[len++] = (char)c;
        }
    }
    return 0;
}

static uint8_t is(const char *cmd_P)
{
    return strcmp_P(line, cmd_P) == 0;
}

static void print_cal(const qahrs_magcal_result_t *r)
{
    uint8_t i;
    say(PSTR("M S"));
    for (i = 0; i < 9u; i++) {
        qahrs_avr_uart_putc(' ');
        qahrs_avr_uart_put_q16((int32_t)(r->s[i / 3u][i % 3u] >> 14), 5); /* Q30 -> Q16 */
    }
    say(PSTR(" h"));
    for (i = 0; i < 3u; i++) {
        qahrs_avr_uart_putc(' ');
        qahrs_avr_uart_put_q16(r->h[i], 2);
    }
    say(PSTR("\r\n"));
}

static void session(void)
{
    static const int16_t zero[3] = {0, 0, 0};
    qahrs_magcal_progress_t p;
    int rc;
    uint16_t next = 100u;
    /* raw readings include the hard iron: the offset registers must not remove part of it */
    if (qahrs_lsm9ds1_set_mag_offset(&dev, zero) != QAHRS_OK) {
        say(PSTR("# magcal: sensor error\r\n"));
        return;
    }
    (void)qahrs_magcal_start(&mc, 0);
    say(PSTR("# magcal: calibration mode: rotate the board through all headings, tilting\r\n"));
    for (;;) {
        uint8_t st = 0;
        int16_t raw[3];
        qahrs_avr_wdt_kick();
        if (get_line() && is(PSTR("end"))) {
            break;
        }
        if (qahrs_lsm9ds1_status_m(&dev, &st) != QAHRS_OK || (st & 0x08u) == 0u) {
            continue; /* ZYXDA: a new reading */
        }
        if (qahrs_lsm9ds1_read_mag_raw(&dev, raw) != QAHRS_OK) {
            continue;
        }
        /* the add (<= 6.6 k cycles) fits this 80 Hz loop; a faster loop would offer()/step() */
        (void)qahrs_magcal_add(&mc, raw);
        (void)qahrs_magcal_progress(&mc, &p);
        if (p.accepted >= next || p.full) {
            qahrs_avr_magcal_print_progress(&p);
            next = (uint16_t)(next + 100u);
        }
        if (p.accepted >= TARGET_SAMPLES || p.full) {
            break;
        }
    }
    say(PSTR("# magcal: solving\r\n"));
    rc = qahrs_magcal_solve(&mc, &cfg, &work, &res);
    qahrs_avr_magcal_print_result(rc, &res);
    if (rc == QAHRS_OK) {
        print_cal(&res);
        if (qahrs_avr_magcal_save(&res, cfg.lsb_ugauss) == QAHRS_OK) {
            say(PSTR("# magcal: stored in EEPROM\r\n"));
        }
    }
}

int main(void)
{
    qahrs_lsm9ds1_config_t c;
    uint16_t lsb = 0;
    (void)qahrs_avr_reset_cause(); /* also switches a pending watchdog off */
    qahrs_avr_tick_init();
    qahrs_avr_uart_init(115200u);
    (void)qahrs_avr_spi_init(4u);
    sei();
    say(PSTR("# magcal device firmware\r\n"));
    if (qahrs_avr_magcal_load(&res, &lsb) == QAHRS_OK && res.valid) {
        say(PSTR("# magcal: calibration loaded from EEPROM\r\n"));
        print_cal(&res);
    } else {
        /* which case, for the user (and the test): an erased EEPROM reads 0xFF */
        say(eeprom_read_byte((const uint8_t *)(uintptr_t)QAHRS_AVR_MAGCAL_EEPROM_ADDR) == 0xFFu
                ? PSTR("# magcal: no calibration (EEPROM blank): uncalibrated\r\n")
                : PSTR("# magcal: no calibration (stored record corrupt: bad CRC or version): "
                       "uncalibrated\r\n"));
    }
    c = qahrs_lsm9ds1_default_config;
    c.mag_fs = QAHRS_MAG_FS_4GS;
    qahrs_avr_wdt_start(); /* kicked by every loop below; "reboot" stops kicking */
    while (qahrs_lsm9ds1_init(&dev, &qahrs_avr_hal, &c) != QAHRS_OK) {
        say(PSTR("# magcal: LSM9DS1 not found, retrying\r\n"));
        qahrs_avr_wdt_kick();
        qahrs_avr_delay_ms(0, 1000u);
    }
    say(PSTR("# magcal: ready (commands: cal, end, reboot)\r\n"));
    for (;;) {
        qahrs_avr_wdt_kick();
        if (!get_line()) {
            continue;
        }
        if (is(PSTR("cal"))) {
            session();
        } else if (is(PSTR("reboot"))) {
            say(PSTR("# magcal: rebooting\r\n"));
            qahrs_avr_uart_flush();
            for (;;) {
            }
        }
    }
}
