/* Watchdog: last-resort recovery should anything ever block (nothing is meant to). */
#include <avr/io.h>
#include <avr/wdt.h>

#include "qahrs_avr.h"

static uint8_t reset_cause __attribute__((section(".noinit")));

/* .init3 runs before .data/.bss are set up: save and clear MCUSR and stop the watchdog, which
 * stays enabled (with its shortest timeout) after a watchdog reset. */
void qahrs_avr_wdt_init3(void) __attribute__((naked, used, section(".init3")));
void qahrs_avr_wdt_init3(void)
{
    reset_cause = MCUSR;
    MCUSR = 0;
    wdt_disable();
}

uint8_t qahrs_avr_reset_cause(void)
{
    return reset_cause;
}

void qahrs_avr_wdt_start(void)
{
    wdt_enable(WDTO_2S);
}

void qahrs_avr_wdt_kick(void)
{
    wdt_reset();
}
