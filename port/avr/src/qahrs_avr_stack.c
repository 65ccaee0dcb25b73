/* Stack watermark: paint free RAM before main(), count the untouched pattern later. */
#include <avr/io.h>
#include <stdint.h>

#include "qahrs_avr.h"

#define PAINT 0xC5u

extern uint8_t __heap_start; /* end of .bss (no heap is used) */

/* Runs from .init1: before .data/.bss setup and before any stack frame exists (SP = RAMEND). */
void qahrs_avr_stack_paint(void) __attribute__((naked, used, section(".init1")));
void qahrs_avr_stack_paint(void)
{
    __asm__ volatile("    ldi r30, lo8(__heap_start)\n"
                     "    ldi r31, hi8(__heap_start)\n"
                     "    ldi r24, %0\n"
                     "    ldi r25, hi8(%1)\n"
                     "1:  st Z+, r24\n"
                     "    cpi r30, lo8(%1)\n"
                     "    cpc r31, r25\n"
                     "    brlo 1b\n"
                     "    breq 1b\n"
                     :
                     : "i"(PAINT), "i"(RAMEND)
                     : "r24", "r25", "r30", "r31", "memory");
}

uint16_t qahrs_avr_stack_region(void)
{
    return (uint16_t)(RAMEND + 1u - (uint16_t)&__heap_start);
}

uint16_t qahrs_avr_stack_peak(void)
{
    const uint8_t *p = &__heap_start;
    const uint8_t *end = (const uint8_t *)(RAMEND + 1u);
    while (p < end && *p == PAINT) {
        p++;
    }
    return (uint16_t)(end - p);
}
