/**
 * @file qahrs_magcal_store.c
 * @brief Calibration record (version + CRC) for EEPROM or any byte store (see qahrs_magcal.h).
 */
#include "qahrs/qahrs_magcal.h"

uint16_t qahrs_magcal_crc16(const uint8_t *p, uint16_t n)
{
    uint16_t crc = 0xFFFFu;
    while (n--) {
        uint8_t b;
        crc ^= (uint16_t)((uint16_t)*p++ << 8);
        for (b = 0; b < 8u; b++) {
            crc = (crc & 0x8000u) ? (uint16_t)((crc << 1) ^ 0x1021u) : (uint16_t)(crc << 1);
        }
    }
    return crc;
}

static void put32(uint8_t *p, int32_t v)
{
    uint32_t u = (uint32_t)v;
    uint8_t i;
    for (i = 0; i < 4u; i++) {
        p[i] = (uint8_t)(u & 0xFFu);
        u >>= 8;
    }
}

static int32_t get32(const uint8_t *p)
{
    uint32_t u = 0;
    uint8_t i;
    for (i = 4u; i-- > 0u;) {
        u = (u << 8) | p[i];
    }
    return (int32_t)u;
}

int qahrs_magcal_record_pack(const qahrs_magcal_result_t *res, uint16_t lsb_ugauss,
                             uint8_t rec[QAHRS_MAGCAL_RECORD_BYTES])
{
    uint8_t i;
    uint16_t crc;
    if (res == 0 || rec == 0) {
        return QAHRS_ERR_INVAL;
    }
    rec[0] = 'Q';
    rec[1] = 'M';
    rec[2] = QAHRS_MAGCAL_RECORD_VERSION;
    rec[3] = (uint8_t)(res->valid ? 1u : 0u);
    rec[4] = (uint8_t)(lsb_ugauss & 0xFFu);
    rec[5] = (uint8_t)(lsb_ugauss >> 8);
    for (i = 0; i < 9u; i++) {
        put32(&rec[6u + 4u * i], res->s[i / 3u][i % 3u]);
    }
    for (i = 0; i < 3u; i++) {
        put32(&rec[42u + 4u * i], res->h[i]);
    }
    put32(&rec[54], res->field_gauss);
    crc = qahrs_magcal_crc16(rec, QAHRS_MAGCAL_RECORD_BYTES - 2u);
    rec[58] = (uint8_t)(crc & 0xFFu);
    rec[59] = (uint8_t)(crc >> 8);
    return QAHRS_OK;
}

int qahrs_magcal_record_unpack(const uint8_t rec[QAHRS_MAGCAL_RECORD_BYTES],
                               qahrs_magcal_result_t *res, uint16_t *lsb_ugauss)
{
    uint8_t i;
    uint16_t crc;
    uint8_t *p;
    if (rec == 0 || res == 0 || lsb_ugauss == 0) {
        return QAHRS_ERR_INVAL;
    }
    crc = qahrs_magcal_crc16(rec, QAHRS_MAGCAL_RECORD_BYTES - 2u);
    if (rec[0] != 'Q' || rec[1] != 'M' || rec[2] != QAHRS_MAGCAL_RECORD_VERSION ||
        rec[58] != (uint8_t)(crc & 0xFFu) || rec[59] != (uint8_t)(crc >> 8)) {
        return QAHRS_ERR_MAGCAL_RECORD;
    }
    p = (uint8_t *)res;
    for (i = 0; i < sizeof(*res); i++) {
        p[i] = 0u;
    }
    res->valid = (uint8_t)(rec[3] & 1u);
    *lsb_ugauss = (uint16_t)(rec[4] | ((uint16_t)rec[5] << 8));
    for (i = 0; i < 9u; i++) {
        res->s[i / 3u][i % 3u] = get32(&rec[6u + 4u * i]);
    }
    for (i = 0; i < 3u; i++) {
        res->h[i] = get32(&rec[42u + 4u * i]);
    }
    res->field_gauss = get32(&rec[54]);
    return QAHRS_OK;
}
