/**
 * @file magcal_store.h
 * @brief ATmega EEPROM store of the magnetometer calibration (qahrs_magcal record: version and
 * CRC). Load it at boot; a missing or corrupt record means "no calibration" (report it).
 * Not part of the qahrs_avr library: add magcal_store.c to the firmware that uses it.
 */
#ifndef QAHRS_AVR_MAGCAL_STORE_H
#define QAHRS_AVR_MAGCAL_STORE_H

#include <stdint.h>

#include "qahrs/qahrs_magcal.h"

#ifndef QAHRS_AVR_MAGCAL_EEPROM_ADDR
#define QAHRS_AVR_MAGCAL_EEPROM_ADDR 0u /**< byte address of the 60-byte record */
#endif

/** @brief Write the record (eeprom_update: unchanged bytes are not rewritten). */
int qahrs_avr_magcal_save(const qahrs_magcal_result_t *res, uint16_t lsb_ugauss);

/**
 * @brief Read and check the record.
 * @return QAHRS_OK; QAHRS_ERR_MAGCAL_RECORD (blank, other version or bad CRC: no calibration)
 */
int qahrs_avr_magcal_load(qahrs_magcal_result_t *res, uint16_t *lsb_ugauss);

#endif
