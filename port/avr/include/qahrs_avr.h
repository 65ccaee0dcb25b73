/**
 * @file qahrs_avr.h
 * @brief ATmega328P port: SPI master (mode 3, two chip selects), interrupt-driven USART,
 * millisecond tick (Timer0), fixed-rate loop timer with overrun counting (Timer1), stack
 * watermark, and the qahrs_hal_t instance that ties them to the LSM9DS1 driver.
 *
 * Pins (Arduino Uno names): SCK PB5 (D13), MISO PB4 (D12), MOSI PB3 (D11); chip selects
 * CS_A/G = PB2 (D10, the SS pin, which must be an output in master mode anyway) and CS_M = PB1
 * (D9) by default (override QAHRS_AVR_CS_AG_BIT / QAHRS_AVR_CS_M_BIT, both on port B).
 * USART0 on PD0/PD1. Timer0 is the 1 kHz tick, Timer1 the loop timer.
 */
#ifndef QAHRS_AVR_H
#define QAHRS_AVR_H

#include <stdint.h>

#include "qahrs/qahrs_hal.h"

#ifdef __cplusplus
extern "C" {
#endif

#ifndef QAHRS_AVR_CS_AG_BIT
#define QAHRS_AVR_CS_AG_BIT 2 /**< PB2 = Arduino D10 */
#endif
#ifndef QAHRS_AVR_CS_M_BIT
#define QAHRS_AVR_CS_M_BIT 1 /**< PB1 = Arduino D9 */
#endif

/* ---- SPI ---- */

/**
 * @brief SPI master, mode 3 (CPOL = 1, CPHA = 1), MSB first, both chip selects high.
 * @param clock_div F_CPU divider: 2, 4, 8, 16, 32, 64 or 128 (128 -> 125 kHz at 16 MHz, the
 * thesis setting; the LSM9DS1 allows up to 10 MHz).
 * @return 0, or -1 for a divider the hardware does not have (SPI left off).
 */
int qahrs_avr_spi_init(uint8_t clock_div);

/** @brief HAL transfer (see qahrs_hal_t::spi_transfer). ctx is unused. */
int qahrs_avr_spi_transfer(void *ctx, qahrs_cs_t cs, const uint8_t *tx, uint8_t *rx, uint8_t len);

/* ---- USART0 ---- */

/** @brief 8N1 at `baud` (double-speed mode), RX and TX interrupt driven (ring buffers). */
void qahrs_avr_uart_init(uint32_t baud);
/** @brief Queue one byte (waits only while the TX ring is full). */
void qahrs_avr_uart_putc(char c);
/** @brief Queue a NUL-terminated string from RAM. */
void qahrs_avr_uart_puts(const char *s);
/** @brief Queue a NUL-terminated string from flash (use with PSTR()). */
void qahrs_avr_uart_puts_P(const char *s);
/** @brief Next received byte, or -1 when none is waiting (never blocks). */
int qahrs_avr_uart_getc(void);
/** @brief Wait until every queued byte has left the shift register. */
void qahrs_avr_uart_flush(void);
/** @brief Print a Q16.16 value with `decimals` fraction digits (qahrs_fmt_q16). */
void qahrs_avr_uart_put_q16(int32_t v, uint8_t decimals);
/** @brief Print a signed decimal integer. */
void qahrs_avr_uart_put_i32(int32_t v);
/** @brief Print two hex digits. */
void qahrs_avr_uart_put_hex8(uint8_t v);

/* ---- time ---- */

/** @brief Start the 1 kHz Timer0 tick (enables interrupts). */
void qahrs_avr_tick_init(void);
/** @brief Milliseconds since qahrs_avr_tick_init (HAL tick_ms; ctx unused). */
uint32_t qahrs_avr_tick_ms(void *ctx);
/** @brief Time in units of 64 CPU cycles (Timer0 counts: 4 us at 16 MHz), wraps modulo 2^32
 * (every 4.8 hours at 16 MHz): for precise intervals. */
uint32_t qahrs_avr_time_64cyc(void);
/** @brief Wait at least `ms` milliseconds (HAL delay_ms; ctx unused). */
void qahrs_avr_delay_ms(void *ctx, uint16_t ms);

/* ---- fixed-rate loop (Timer1) ---- */

/**
 * @brief Start Timer1 in CTC mode at `rate_tenths_hz` / 10 Hz (for example 595 for 59.5 Hz):
 * the prescaler is the smallest of 1, 8, 64, 256, 1024 whose 16-bit compare value fits, the
 * compare value is rounded. Restarts the period now and clears the overrun counters.
 * @return 0, or -1 for a rate that cannot be produced.
 */
int qahrs_avr_loop_start(uint16_t rate_tenths_hz);

/** @brief As qahrs_avr_loop_start, for a period given in CPU cycles (for example a measured
 * sensor period). @return 0, or -1 when no prescaler fits. */
int qahrs_avr_loop_start_cycles(uint32_t period_cycles);

/** @brief The loop period in CPU cycles that qahrs_avr_loop_start() programmed. */
uint32_t qahrs_avr_loop_period_cycles(void);

/**
 * @brief Sleep (idle mode) until the next loop tick. Never blocks for longer than one period.
 * @return ticks missed since the previous call (0 when the loop kept up); they are added to
 * qahrs_avr_loop_overruns().
 */
uint16_t qahrs_avr_loop_wait(void);

/** @brief Ticks missed since qahrs_avr_loop_start() (saturates at 65535). */
uint16_t qahrs_avr_loop_overruns(void);

/** @brief Timer1 count now (0 .. compare value): time spent in the current period. */
uint16_t qahrs_avr_loop_elapsed_counts(void);

/** @brief The Timer1 compare value: one period is (top + 1) counts. */
uint16_t qahrs_avr_loop_top(void);

/**
 * @brief Loop load: call at the end of each iteration's work. Records the deepest point in the
 * period reached so far (Timer1 count; a period with an overrun counts as 100 %).
 */
void qahrs_avr_loop_mark_done(void);

/** @brief Highest load since qahrs_avr_loop_start() (or the last reset), in per mille of the
 * period; `reset` = 1 starts a new maximum. */
uint16_t qahrs_avr_loop_load_permille(uint8_t reset);

/* ---- stack watermark ---- */

/**
 * @brief Bytes of stack used at the deepest point since reset: the RAM between the end of
 * .bss/heap start and RAMEND is painted with a pattern before main() (an .init1 hook); this
 * counts from the bottom how much of the pattern is intact.
 */
uint16_t qahrs_avr_stack_peak(void);

/** @brief Size of the painted region (free RAM between .bss end and RAMEND at reset). */
uint16_t qahrs_avr_stack_region(void);

/* ---- watchdog ---- */

/**
 * @brief The reset cause saved before main() (MCUSR: bit 3 WDRF watchdog, 2 BORF brown-out,
 * 1 EXTRF external, 0 PORF power-on). The watchdog is switched off there too, so that a
 * watchdog reset does not reset again before the application has set it up.
 */
uint8_t qahrs_avr_reset_cause(void);

/** @brief Enable the watchdog with a 2 s timeout (a reset if nothing calls qahrs_avr_wdt_kick). */
void qahrs_avr_wdt_start(void);

/** @brief Reset the watchdog timer. */
void qahrs_avr_wdt_kick(void);

/* ---- HAL ---- */

/** @brief The HAL instance: SPI above, qahrs_avr_delay_ms, qahrs_avr_tick_ms. */
extern const qahrs_hal_t qahrs_avr_hal;

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_AVR_H */
