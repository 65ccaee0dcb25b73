/* Firmware for test_avrsim_harness: known cycle counts, data exchange, UART, stack depth, hang. */
#include <avr/io.h>
#include <stdint.h>

#include "qahrs_avrsim_fw.h"

volatile int32_t g_in[4];
volatile int32_t g_out[4];

static void uart_put(char c)
{
    while (!(UCSR0A & _BV(UDRE0))) {
    }
    UDR0 = (uint8_t)c;
}

int main(void)
{
    QAHRS_AVRSIM_CALIBRATE();
    /* 1: exactly 10 single-cycle instructions between the markers */
    QAHRS_AVRSIM_START();
    __asm__ __volatile__("nop\n\tnop\n\tnop\n\tnop\n\tnop\n\tnop\n\tnop\n\tnop\n\tnop\n\tnop" ::: "memory");
    QAHRS_AVRSIM_STOP();
    QAHRS_AVRSIM_COMMAND(1);
    /* 2: the host writes g_in, the firmware answers g_out = 3 g_in + 1 (three rounds) */
    for (uint8_t k = 0; k < 3; k++) {
        QAHRS_AVRSIM_COMMAND(2);
        for (uint8_t i = 0; i < 4; i++) {
            g_out[i] = g_in[i] * 3 + 1;
        }
    }
    /* 3: three pushes (3 bytes deep), 2 cycles each, and three pops, 2 cycles each: 12 cycles */
    QAHRS_AVRSIM_START();
    __asm__ __volatile__("push r0\n\tpush r0\n\tpush r0\n\tpop r0\n\tpop r0\n\tpop r0" ::: "memory");
    QAHRS_AVRSIM_STOP();
    QAHRS_AVRSIM_COMMAND(3);
    /* 4: UART output */
    UBRR0 = 0;
    UCSR0B = _BV(TXEN0);
    for (const char *p = "hello\n"; *p; p++) {
        uart_put(*p);
    }
    for (volatile uint16_t d = 0; d < 2000; d++) {
    }
    QAHRS_AVRSIM_COMMAND(4);
    /* 5: hang: the host must get a timeout, not hang itself */
    for (;;) {
    }
}
