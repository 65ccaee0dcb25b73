/* ATmega EEPROM store of the magnetometer calibration record (see magcal_store.h). */
#include "magcal_store.h"

#include <avr/eeprom.h>

#include "qahrs/qahrs_error.h"

int qahrs_avr_magcal_save(const qahrs_magcal_result_t *res, uint16_t lsb_ugauss)
{
    uint8_t rec[QAHRS_MAGCAL_RECORD_BYTES];
    int rc = qahrs_magcal_record_pack(res, lsb_ugauss, rec);
    if (rc != QAHRS_OK) {
        return rc;
    }
    eeprom_update_block(rec, (void *)(uintptr_t)QAHRS_AVR_MAGCAL_EEPROM_ADDR, sizeof rec);
    return QAHRS_OK;
}

int qahrs_avr_magcal_load(qahrs_magcal_result_t *res, uint16_t *lsb_ugauss)
{
    uint8_t rec[QAHRS_MAGCAL_RECORD_BYTES];
    eeprom_read_block(rec, (const void *)(uintptr_t)QAHRS_AVR_MAGCAL_EEPROM_ADDR, sizeof rec);
    return qahrs_magcal_record_unpack(rec, res, lsb_ugauss);
}

int qahrs_avr_magcal_read(uint8_t rec[QAHRS_MAGCAL_RECORD_BYTES])
{
    uint16_t crc;
    eeprom_read_block(rec, (const void *)(uintptr_t)QAHRS_AVR_MAGCAL_EEPROM_ADDR,
                      QAHRS_MAGCAL_RECORD_BYTES);
    crc = qahrs_magcal_crc16(rec, QAHRS_MAGCAL_RECORD_BYTES - 2u);
    if (rec[0] != 'Q' || rec[1] != 'M' || rec[2] != QAHRS_MAGCAL_RECORD_VERSION ||
        rec[QAHRS_MAGCAL_RECORD_BYTES - 2u] != (uint8_t)(crc & 0xFFu) ||
        rec[QAHRS_MAGCAL_RECORD_BYTES - 1u] != (uint8_t)(crc >> 8)) {
        return QAHRS_ERR_MAGCAL_RECORD;
    }
    return QAHRS_OK;
}
