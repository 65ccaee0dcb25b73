/**
 * @file qahrs_port_avr.h
 * @brief AVR system shim for lib/ (see qahrs_port.h): tables in flash, read with LPM.
 */
#ifndef QAHRS_PORT_AVR_H
#define QAHRS_PORT_AVR_H

#include <avr/pgmspace.h>

#define QAHRS_PROGMEM              PROGMEM
#define QAHRS_PGM_READ_U8(addr)    pgm_read_byte(addr)
#define QAHRS_PGM_READ_U16(addr)   pgm_read_word(addr)
#define QAHRS_PGM_READ_U32(addr)   pgm_read_dword(addr)

#endif /* QAHRS_PORT_AVR_H */
