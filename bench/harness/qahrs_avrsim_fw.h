/**
 * @file qahrs_avrsim_fw.h
 * @brief Firmware side of the simavr harness protocol (see qahrs_avrsim.h). AVR code only.
 *
 *   QAHRS_AVRSIM_CALIBRATE();           // once at start: measures the marker overhead
 *   QAHRS_AVRSIM_START();  work();  QAHRS_AVRSIM_STOP();   // one timed interval
 *   QAHRS_AVRSIM_COMMAND(3);            // stop the host's run(); it returns code 3
 *   QAHRS_AVRSIM_DONE();                // end of firmware
 *
 * Markers write r1 (always zero in avr-gcc code) so no register load sits between them; the
 * memory clobber keeps loads/stores on their side of the marker.
 */
#ifndef QAHRS_AVRSIM_FW_H
#define QAHRS_AVRSIM_FW_H

#include <avr/io.h>

#define QAHRS_AVRSIM_START() \
    __asm__ __volatile__("out %0, __zero_reg__" ::"I"(_SFR_IO_ADDR(GPIOR1)) : "memory")
#define QAHRS_AVRSIM_STOP() \
    __asm__ __volatile__("out %0, __zero_reg__" ::"I"(_SFR_IO_ADDR(GPIOR2)) : "memory")
#define QAHRS_AVRSIM_COMMAND(code)                                                        \
    __asm__ __volatile__("out %0, %1" ::"I"(_SFR_IO_ADDR(GPIOR0)), "r"((unsigned char)(code)) \
                         : "memory")
#define QAHRS_AVRSIM_CALIBRATE() \
    do {                         \
        QAHRS_AVRSIM_START();    \
        QAHRS_AVRSIM_STOP();     \
        QAHRS_AVRSIM_COMMAND(0xFE); \
    } while (0)
#define QAHRS_AVRSIM_DONE() QAHRS_AVRSIM_COMMAND(0xFF)

/** Keep a value alive / opaque to the optimiser (forces it into a register). */
#define QAHRS_AVRSIM_OPAQUE(v) __asm__ __volatile__("" : "+r"(v))

#endif /* QAHRS_AVRSIM_FW_H */
