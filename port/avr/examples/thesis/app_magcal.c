/*
 * Magnetometer calibration mode of the example firmware (see app_magcal.h): qahrs_magcal on the
 * raw magnetometer counts read by the main loop, the result stored in EEPROM (magcal_store.c);
 * the boot-time load is app_magcal_load.c (in every build). Only built with APP_MAGCAL=1.
 *
 * RAM: the 264-byte session state is static; the solve's work area (qahrs_magcal_work_t, 670 B
 * on 2026-12-21) lives on the stack of solve() only while it runs (nothing else deep is on the
 * stack then: the main loop calls it), so it costs no static RAM; the measured stack peak
 * (status line) includes it: 980 B after a solve, with 690 B of static RAM (simulation,
 * test_firmware_sim --magcal, 2026-12-21; 1,037 + 692 B in the qahrs_small build).
 *
 * Measured (tests/firmware, 2026-12-21): a 120 s by-hand session (qahrs_sim HAND_ROTATION,
 * +-45 deg tilt, soft iron 8-12 % with coupling, hard iron 0.44 gauss) at 59.5 Hz gives 14
 * progress lines, "rc=0 ok", a calibration whose heading RMS against the true distortion is
 * 0.285 deg (all headings, level and 30 deg tilt), and 0.576 deg RMS heading of the printed
 * attitude afterwards (turns within 30 deg of level); the loop's peak load during the session is
 * 48.1 % of the period. At 119 Hz: 15 progress lines (the session ends by itself at
 * APP_MAGCAL_SAMPLES: offers come twice as often), 0.539 deg, 0.530 deg, peak load 82.9 %.
 * A by-hand session (+-45 deg) fixes the calibration poorly along the field direction: at 60 deg
 * of tilt the same calibrations give 0.647 / 1.272 deg (not a matter of the rate: replayed on the
 * host, tests/firmware/test_magcal_loop_rates, this sampling gives the same quality from 14.9 to
 * 952 Hz, heading RMS median 0.23-0.31 deg over 30 sessions each).
 * Flash 0.4 KB for this file in thesis_magcal.elf's LTO build (solve 120 B, tick 194 B, command
 * 96 B) and the messages; the load and the "M" line are in app_magcal_load.c; the whole
 * thesis_magcal.elf does not fit the part yet (see CMakeLists.txt).
 */
#include "app_magcal.h"

#include <avr/pgmspace.h>
#include <string.h>

#include "app.h"
#include "app_config.h"
#include "magcal_report.h"
#include "magcal_store.h"
#include "qahrs/qahrs_error.h"
#include "qahrs/qahrs_magcal.h"
#include "qahrs_avr.h"

static qahrs_magcal_t mc;
static uint8_t state; /* 0 idle, 1 sampling, 2 solve requested */
static uint16_t next_progress;

static void say(const char *s)
{
    qahrs_avr_uart_puts_P(s);
}

/* The solve, with its work area on the stack (670 bytes, only while it runs). */
static __attribute__((noinline)) void solve(void)
{
    static const qahrs_magcal_config_t cfg = {APP_MAG_LSB_UGAUSS, {3200u, 3200u, 4100u}};
    qahrs_magcal_work_t work;
    qahrs_magcal_result_t r;
    int rc;
    memset(&r, 0, sizeof r); /* printed even when the solve stops early */
    say(PSTR("# magcal: solving\r\n"));
    qahrs_avr_wdt_kick();
    rc = qahrs_magcal_solve(&mc, &cfg, &work, &r);
    qahrs_avr_wdt_kick();
    app_mag_offset_in_software(0); /* back to the offset registers (the old or the new values) */
    qahrs_avr_magcal_print_result(rc, &r);
    if (rc != QAHRS_OK) {
        say(PSTR("# magcal: not stored; the previous calibration stays\r\n"));
        return;
    }
    app_magcal_use(&r.s[0][0], r.h);
    if (qahrs_avr_magcal_save(&r, APP_MAG_LSB_UGAUSS) == QAHRS_OK) {
        say(PSTR("# magcal: stored in EEPROM\r\n"));
    }
}

uint8_t app_magcal_tick(const int16_t raw_mag[3])
{
    qahrs_magcal_progress_t p;
    if (state == 0u) {
        return 0;
    }
    if (state == 1u) {
        /* offer() now (the acceptance rule, ~0.6 k cycles), its sums with finish() on the next
         * tick (~7.7 k): plenty at this firmware's rates (<= 119 Hz). A 952 Hz loop would call
         * qahrs_magcal_step() once per tick instead (<= 2.1 k cycles each, 4 per sample). */
        if (qahrs_magcal_finish(&mc) == 0) {
            (void)qahrs_magcal_offer(&mc, raw_mag);
            return 0;
        }
        (void)qahrs_magcal_progress(&mc, &p);
        if (p.accepted >= next_progress || p.full) {
            qahrs_avr_magcal_print_progress(&p);
            next_progress = (uint16_t)(next_progress + 100u);
        }
        if (p.accepted < APP_MAGCAL_SAMPLES && !p.full) {
            return 0;
        }
    }
    (void)qahrs_magcal_finish(&mc); /* a sample offered last tick */
    state = 0;
    solve();
    return 1;
}

void app_magcal_cmd(const char *args)
{
    if (args[0] == 'e') { /* end */
        if (state == 1u) {
            state = 2;
        }
        return;
    }
    if (args[0] == 's') { /* stop */
        if (state != 0u) {
            state = 0;
            app_mag_offset_in_software(0);
            say(PSTR("# magcal: stopped; the previous calibration stays\r\n"));
        }
        return;
    }
    /* raw readings must include the hard iron: the offset registers are zeroed and the firmware
     * removes the offset in software until the session ends */
    app_mag_offset_in_software(1);
    (void)qahrs_magcal_start(&mc, 0);
    next_progress = 100u;
    state = 1;
    say(PSTR("# magcal: calibration mode: rotate the board through all headings, tilting it; "
             "'magcal end' to finish\r\n"));
}

void app_magcal_reboot(const char *args)
{
    (void)args;
    say(PSTR("# rebooting\r\n"));
    qahrs_avr_uart_flush();
    for (;;) { /* the watchdog (2 s) resets */
    }
}
