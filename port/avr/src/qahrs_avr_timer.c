/* Timer0: 1 kHz millisecond tick. Timer1: the fixed-rate loop with overrun counting. */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/pgmspace.h>
#include <avr/sleep.h>
#include <avr/wdt.h>
#include <util/atomic.h>

#include "qahrs_avr.h"

static volatile uint32_t ms_now;
static volatile uint16_t loop_ticks;
static uint16_t loop_seen;
static uint16_t loop_overruns;
static uint32_t loop_period;
static uint16_t loop_top;      /* OCR1A */
static uint16_t loop_max_busy; /* deepest Timer1 count at the end of an iteration */
static uint8_t loop_late;      /* an overrun happened since the last load reset */

ISR(TIMER0_COMPA_vect)
{
    ms_now++;
}

void qahrs_avr_tick_init(void)
{
    /* CTC, prescaler 64, 250 counts: 16 MHz / 64 / 250 = 1 kHz. */
    TCCR0A = _BV(WGM01);
    OCR0A = (uint8_t)(F_CPU / 64u / 1000u - 1u);
    TCNT0 = 0;
    TIMSK0 = _BV(OCIE0A);
    TCCR0B = _BV(CS01) | _BV(CS00);
    sei();
}

uint32_t qahrs_avr_tick_ms(void *ctx)
{
    uint32_t t;
    (void)ctx;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE)
    {
        t = ms_now;
    }
    return t;
}

void qahrs_avr_delay_ms(void *ctx, uint16_t ms)
{
    uint32_t t0 = qahrs_avr_tick_ms(ctx);
    /* +1: the first tick may come at once, so wait for ms full ticks after it */
    while ((uint32_t)(qahrs_avr_tick_ms(ctx) - t0) <= ms) {
        wdt_reset(); /* a delay is not a hang */
    }
}

ISR(TIMER1_COMPA_vect)
{
    loop_ticks++;
}

/* Period = num / den cycles: counts = round(num / (den * prescaler)) for the smallest prescaler
 * whose compare value fits 16 bits (num < 2^32). */
static int loop_start(uint32_t num, uint32_t den)
{
    /* prescalers 1, 8, 64, 256, 1024 as shifts (in flash: a RAM table costs RAM); CS12:CS10 =
     * index + 1 */
    static const uint8_t presc_log2[5] PROGMEM = {0u, 3u, 6u, 8u, 10u};
    uint32_t counts = 0;
    uint8_t i, sh = 0;
    if (den == 0u) {
        return -1;
    }
    for (i = 0; i < 5u; i++) {
        uint32_t d;
        sh = pgm_read_byte(&presc_log2[i]);
        d = den << sh;
        counts = (num + d / 2u) / d;
        if (counts >= 2u && counts <= 65536u) {
            break;
        }
    }
    if (i == 5u) {
        return -1;
    }
    TCCR1B = 0; /* stop */
    TCCR1A = 0;
    TCNT1 = 0;
    OCR1A = (uint16_t)(counts - 1u);
    loop_top = (uint16_t)(counts - 1u);
    loop_max_busy = 0;
    loop_late = 0;
    TIFR1 = _BV(OCF1A);
    TIMSK1 = _BV(OCIE1A);
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE)
    {
        loop_ticks = 0;
    }
    loop_seen = 0;
    loop_overruns = 0;
    loop_period = counts << sh;
    TCCR1B = (uint8_t)(_BV(WGM12) | (i + 1u)); /* CTC on OCR1A, start */
    return 0;
}

int qahrs_avr_loop_start(uint16_t rate_tenths_hz)
{
    /* period = F_CPU * 10 / rate_tenths cycles (F_CPU * 10 < 2^32) */
    return loop_start((uint32_t)F_CPU * 10u, rate_tenths_hz);
}

int qahrs_avr_loop_start_cycles(uint32_t period_cycles)
{
    return loop_start(period_cycles, 1u);
}

uint32_t qahrs_avr_time_64cyc(void)
{
    uint32_t ms;
    uint8_t t, pending;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE)
    {
        ms = ms_now;
        t = TCNT0;
        pending = (uint8_t)(TIFR0 & _BV(OCF0A));
    }
    if (pending && t < (uint8_t)(F_CPU / 128000u)) {
        ms++; /* the compare match happened but its interrupt has not run yet */
    }
    return ms * (uint32_t)(F_CPU / 64000u) + t; /* Timer0 counts per ms: F_CPU / 64 / 1000 */
}

uint32_t qahrs_avr_loop_period_cycles(void)
{
    return loop_period;
}

uint16_t qahrs_avr_loop_wait(void)
{
    uint16_t now, missed;
    set_sleep_mode(SLEEP_MODE_IDLE);
    for (;;) {
        cli();
        now = loop_ticks;
        if (now != loop_seen) {
            sei();
            break;
        }
        sleep_enable();
        sei(); /* the instruction after SEI runs first: no wake-up is lost */
        sleep_cpu();
        sleep_disable();
    }
    wdt_reset(); /* the loop is alive */
    missed = (uint16_t)(now - loop_seen - 1u);
    if (missed != 0u) {
        loop_late = 1;
    }
    loop_seen = now;
    if ((uint16_t)(loop_overruns + missed) < loop_overruns) {
        loop_overruns = 0xFFFFu;
    } else {
        loop_overruns = (uint16_t)(loop_overruns + missed);
    }
    return missed;
}

uint16_t qahrs_avr_loop_overruns(void)
{
    return loop_overruns;
}

uint16_t qahrs_avr_loop_elapsed_counts(void)
{
    uint16_t t;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE)
    {
        t = TCNT1;
    }
    return t;
}

uint16_t qahrs_avr_loop_top(void)
{
    return loop_top;
}

void qahrs_avr_loop_mark_done(void)
{
    uint16_t t = qahrs_avr_loop_elapsed_counts();
    if (t > loop_max_busy) {
        loop_max_busy = t;
    }
}

uint16_t qahrs_avr_loop_load_permille(uint8_t reset)
{
    uint16_t r = loop_late ? 1000u
                           : (uint16_t)(((uint32_t)loop_max_busy * 1000u + loop_top / 2u) /
                                        ((uint32_t)loop_top + 1u));
    if (reset) {
        loop_max_busy = 0;
        loop_late = 0;
    }
    return r;
}
