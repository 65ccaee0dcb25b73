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

/** @name Byte offsets of the record's fields (layout: qahrs_magcal.h; little-endian as the AVR)
 * @{ */
#define QAHRS_AVR_MAGCAL_REC_FLAGS 3u  /**< bit 0: the quality gate passed */
#define QAHRS_AVR_MAGCAL_REC_LSB   4u  /**< u16 lsb_ugauss */
#define QAHRS_AVR_MAGCAL_REC_S     6u  /**< 9 x i32, S in Q2.30, row-major */
#define QAHRS_AVR_MAGCAL_REC_H     42u /**< 3 x i32, h in counts Q16.16 */
/** @} */

/**
 * @brief Read the record and check its magic, version and CRC only, without unpacking it (the
 * fields are then read in place at the offsets above): the small loader of the attitude
 * firmware, 0.4 KB less than qahrs_avr_magcal_load() (no qahrs_magcal_record_unpack).
 * @return QAHRS_OK; QAHRS_ERR_MAGCAL_RECORD (blank, other version or bad CRC: no calibration)
 */
int qahrs_avr_magcal_read(uint8_t rec[QAHRS_MAGCAL_RECORD_BYTES]);

#endif
