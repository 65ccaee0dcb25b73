/*
 * A fake SPI bus behind qahrs_hal_t that models the LSM9DS1 register files of both dies:
 * read bit (bit 7), accel/gyro auto-increment only while CTRL_REG8.IF_ADD_INC = 1, magnetometer
 * auto-increment only when the address byte carries MS (bit 6), soft resets, read-only WHO_AM_I.
 * It logs every register write and can inject faults.
 */
#ifndef FAKE_LSM9DS1_BUS_H
#define FAKE_LSM9DS1_BUS_H

#include <stdint.h>

#include "qahrs/qahrs_hal.h"

#define FAKE_LOG_MAX 256

typedef struct {
    uint8_t die; /* 0 = AG, 1 = M */
    uint8_t reg;
    uint8_t val;
} fake_write_t;

typedef struct {
    uint8_t ag[128];
    uint8_t m[64];
    /* fault injection */
    int absent_ag; /* 1: MISO reads idle_ag for every byte on CS_AG */
    int absent_m;
    uint8_t idle_ag; /* 0xFF (pulled up) or 0x00 */
    uint8_t idle_m;
    int fail_at;        /* transfer number (1-based) that returns an error; 0 = never */
    int reset_stuck;    /* 1: SW_RESET never clears */
    int ignore_add_inc; /* 1: accel/gyro never auto-increments */
    /* observation */
    int transfers;
    uint32_t now_ms;
    fake_write_t log[FAKE_LOG_MAX];
    int nlog;
    uint8_t last_tx[32];
    uint8_t last_len;
    qahrs_cs_t last_cs;
} fake_bus_t;

void fake_bus_init(fake_bus_t *b);
void fake_bus_hal(fake_bus_t *b, qahrs_hal_t *hal);
/* Last value written to (die, reg) through the bus, or -1 if never written. */
int fake_bus_last_write(const fake_bus_t *b, uint8_t die, uint8_t reg);

#endif
