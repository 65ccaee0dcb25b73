/**
 * @file qahrs_port.h
 * @brief The overridable system shim: the only way lib/ reaches platform features.
 *
 * lib/ includes no platform header. A port defines QAHRS_PORT_HEADER (for example
 * -DQAHRS_PORT_HEADER="qahrs_port_avr.h") to supply, before the fallbacks below:
 *  - QAHRS_PROGMEM: attribute that places a const table in program memory;
 *  - QAHRS_PGM_READ_U8/U16/U32(addr): read a table entry placed with QAHRS_PROGMEM.
 * Without a port header, tables are ordinary const data and reads are plain loads.
 */
#ifndef QAHRS_PORT_H
#define QAHRS_PORT_H

#include <stdint.h>

#ifdef QAHRS_PORT_HEADER
#include QAHRS_PORT_HEADER
#endif

#ifndef QAHRS_PROGMEM
#define QAHRS_PROGMEM
#endif
#ifndef QAHRS_PGM_READ_U8
#define QAHRS_PGM_READ_U8(addr) (*(const uint8_t *)(addr))
#endif
#ifndef QAHRS_PGM_READ_U16
#define QAHRS_PGM_READ_U16(addr) (*(const uint16_t *)(addr))
#endif
#ifndef QAHRS_PGM_READ_U32
#define QAHRS_PGM_READ_U32(addr) (*(const uint32_t *)(addr))
#endif

#endif /* QAHRS_PORT_H */
