/**
 * @file qahrs_units.c
 * @brief LSM9DS1 raw counts to physical units (see qahrs_units.h for the rounding rule).
 */
#include "qahrs/qahrs_units.h"

#include <stddef.h>

#include "qahrs/qahrs_error.h"
#include "qahrs/qahrs_fixed.h"
#include "qahrs/qahrs_port.h"

/*
 * K = round(k * 2^40), k = units per LSB (datasheet typical sensitivity). Gyro k includes
 * pi/180 (dps -> rad/s). All K < 2^31, so K >> 16 < 2^15 fits an int16 multiplier.
 */
static const uint32_t QAHRS_PROGMEM gyro_k[3] = {
    167913358UL,  /* 8.75 mdps/LSB  */
    335826716UL,  /* 17.5 mdps/LSB  */
    1343306865UL, /* 70 mdps/LSB    */
};
static const uint32_t QAHRS_PROGMEM accel_k[4] = {
    67070209UL,  /* 0.061 mg/LSB */
    134140419UL, /* 0.122 mg/LSB */
    268280837UL, /* 0.244 mg/LSB */
    804842512UL, /* 0.732 mg/LSB */
};
static const uint32_t QAHRS_PROGMEM mag_k[4] = {
    153931628UL, /* 0.14 mgauss/LSB */
    318858372UL, /* 0.29 mgauss/LSB */
    472790000UL, /* 0.43 mgauss/LSB */
    637716744UL, /* 0.58 mgauss/LSB */
};
/* round(1000 / (mg/LSB) * 2^16): counts per g, Q16.16. */
static const uint32_t QAHRS_PROGMEM accel_one_g[4] = {
    1074360656UL,
    537180328UL,
    268590164UL,
    89530055UL,
};

/*
 * floor((raw * K + 2^23) / 2^24) with K = hi * 2^16 + lo, from two 16 x 16 -> 32 products:
 * raw*K = P*2^16 + L, and floor((P*2^16 + L + 2^23) / 2^24) = floor((P + floor(L/2^16) + 2^7) /
 * 2^8) because P and 2^7 are integers. |P| <= 32768 * 20497 < 2^30, so the sum cannot overflow.
 */
static inline fix16_t scale_s16(int16_t raw, uint16_t hi, uint16_t lo)
{
    int32_t p = qahrs_mul16su(raw, hi);
    int32_t l = qahrs_mul16su(raw, lo);
    return (fix16_t)((p + (l >> 16) + (int32_t)128) >> 8);
}

static void scale3(const int16_t raw[3], uint32_t k, qahrs_vec3_t *out)
{
    uint16_t hi = (uint16_t)(k >> 16);
    uint16_t lo = (uint16_t)(k & 0xFFFFu);
    fix16_t *o = &out->x;
    uint8_t i;
    for (i = 0; i < 3; i++) { /* a loop: fewer live registers than unrolled on AVR */
        o[i] = scale_s16(raw[i], hi, lo);
    }
}

/* floor((c * K + 2^39) / 2^40): calibration-time path, 64-bit products are acceptable here. */
static fix16_t scale_q16(fix16_t c, uint32_t k)
{
    int64_t p = (int64_t)c * (int64_t)k + ((int64_t)1 << 39);
    return (fix16_t)(p >> 40);
}

/* One implementation behind the three Q16.16-count functions (small code: it is also in the AVR
 * firmware's flash). tab/n: the sensor's constant table and its number of full scales. */
static int convert(const uint32_t *tab, uint8_t n, unsigned fs, const qahrs_vec3_t *cnt,
                   qahrs_vec3_t *out)
{
    uint32_t k;
    if (out == 0 || cnt == 0 || fs >= n) {
        return QAHRS_ERR_INVAL;
    }
    k = QAHRS_PGM_READ_U32(&tab[fs]);
    {
        fix16_t x = scale_q16(cnt->x, k), y = scale_q16(cnt->y, k), z = scale_q16(cnt->z, k);
        out->x = x;
        out->y = y;
        out->z = z;
    }
    return QAHRS_OK;
}

int qahrs_units_gyro(qahrs_gyro_fs_t fs, const int16_t raw[3], qahrs_vec3_t *out)
{
    if (raw == 0 || out == 0 || (unsigned)fs > (unsigned)QAHRS_GYRO_FS_2000) {
        return QAHRS_ERR_INVAL;
    }
    scale3(raw, QAHRS_PGM_READ_U32(&gyro_k[fs]), out); /* per-sample path: no detour */
    return QAHRS_OK;
}

int qahrs_units_accel(qahrs_accel_fs_t fs, const int16_t raw[3], qahrs_vec3_t *out)
{
    if (raw == 0 || out == 0 || (unsigned)fs > (unsigned)QAHRS_ACCEL_FS_16G) {
        return QAHRS_ERR_INVAL;
    }
    scale3(raw, QAHRS_PGM_READ_U32(&accel_k[fs]), out); /* per-sample path: no detour */
    return QAHRS_OK;
}

int qahrs_units_mag(qahrs_mag_fs_t fs, const int16_t raw[3], qahrs_vec3_t *out)
{
    if (raw == 0 || out == 0 || (unsigned)fs > (unsigned)QAHRS_MAG_FS_16GS) {
        return QAHRS_ERR_INVAL;
    }
    scale3(raw, QAHRS_PGM_READ_U32(&mag_k[fs]), out); /* per-sample path: no detour */
    return QAHRS_OK;
}

int qahrs_units_gyro_q16(qahrs_gyro_fs_t fs, const qahrs_vec3_t *counts, qahrs_vec3_t *out)
{
    return counts == 0 ? QAHRS_ERR_INVAL : convert(gyro_k, 3, (unsigned)fs, counts, out);
}

int qahrs_units_accel_q16(qahrs_accel_fs_t fs, const qahrs_vec3_t *counts, qahrs_vec3_t *out)
{
    return counts == 0 ? QAHRS_ERR_INVAL : convert(accel_k, 4, (unsigned)fs, counts, out);
}

int qahrs_units_mag_q16(qahrs_mag_fs_t fs, const qahrs_vec3_t *counts, qahrs_vec3_t *out)
{
    return counts == 0 ? QAHRS_ERR_INVAL : convert(mag_k, 4, (unsigned)fs, counts, out);
}

fix16_t qahrs_units_accel_one_g_counts(qahrs_accel_fs_t fs)
{
    if ((unsigned)fs > (unsigned)QAHRS_ACCEL_FS_16G) {
        return 0;
    }
    return (fix16_t)QAHRS_PGM_READ_U32(&accel_one_g[fs]);
}

/* m = round(K 2^(s - 24)) with the largest s <= 16 that keeps m <= 65535 (K < 2^31: s >= 9). */
static int make_scale(const uint32_t *tab, uint8_t n, unsigned fs, qahrs_units_scale_t *sc)
{
    uint32_t k;
    uint8_t s;
    if (sc == 0 || fs >= n) {
        return QAHRS_ERR_INVAL;
    }
    k = QAHRS_PGM_READ_U32(&tab[fs]);
    for (s = 16; s >= 9; s--) { /* the datasheet constants give 9..14; s = 9 always fits */
        uint8_t sh = (uint8_t)(24u - s);
        uint32_t m = sh == 0 ? k : ((k >> (sh - 1u)) + 1u) >> 1;
        if (m <= 65535u) {
            sc->m = (uint16_t)m;
            sc->s = s;
            sc->half = (uint16_t)(1u << (s - 1u));
            sc->f = (uint8_t)(1u << (16u - s));
            return QAHRS_OK;
        }
    }
    return QAHRS_ERR_INVAL; /* not reached for the datasheet constants */
}

int qahrs_units_scale_gyro(qahrs_gyro_fs_t fs, qahrs_units_scale_t *sc)
{
    return make_scale(gyro_k, 3, (unsigned)fs, sc);
}

int qahrs_units_scale_accel(qahrs_accel_fs_t fs, qahrs_units_scale_t *sc)
{
    return make_scale(accel_k, 4, (unsigned)fs, sc);
}

int qahrs_units_scale_mag(qahrs_mag_fs_t fs, qahrs_units_scale_t *sc)
{
    return make_scale(mag_k, 4, (unsigned)fs, sc);
}

/* round(raw m / 2^s), half up, = floor((raw m + 2^(s-1)) / 2^8 / 2^(s-8)): the first shift is a
 * byte move, the rest (1..8 bits) a short loop; no overflow: raw m + 2^(s-1) < 2^31 for s <= 16. */
static inline fix16_t scale1(int16_t raw, uint16_t m, uint16_t half, uint8_t s8)
{
    int32_t t = (qahrs_mul16su(raw, m) + (int32_t)half) >> 8;
    while (s8--) {
        t >>= 1;
    }
    return (fix16_t)t;
}

void qahrs_units_apply_c(const qahrs_units_scale_t *sc, const int16_t raw[3], qahrs_vec3_t *out)
{
    const uint16_t m = sc->m, half = sc->half;
    const uint8_t s8 = (uint8_t)(sc->s - 8u);
    out->x = scale1(raw[0], m, half, s8);
    out->y = scale1(raw[1], m, half, s8);
    out->z = scale1(raw[2], m, half, s8);
}

uint32_t qahrs_units_mag_k40(qahrs_mag_fs_t fs)
{
    if ((unsigned)fs > (unsigned)QAHRS_MAG_FS_16GS) {
        return 0;
    }
    return QAHRS_PGM_READ_U32(&mag_k[fs]);
}

#if defined(QAHRS_AVR_KERNELS)
/* port/avr/kernels/qahrs_units_avr.S: bit-exact with qahrs_units_apply_c; it reads the struct by
 * byte offsets (m at 0, half at 2, s at 4, f at 5: avr-gcc does not pad). */
void qahrs_units_apply_avr(const qahrs_units_scale_t *sc, const int16_t *raw, qahrs_vec3_t *out);
_Static_assert(offsetof(qahrs_units_scale_t, half) == 2 && offsetof(qahrs_units_scale_t, s) == 4 &&
                   offsetof(qahrs_units_scale_t, f) == 5,
               "qahrs_units_avr.S assumes this layout");

void qahrs_units_apply(const qahrs_units_scale_t *sc, const int16_t raw[3], qahrs_vec3_t *out)
{
    qahrs_units_apply_avr(sc, raw, out);
}
#else
void qahrs_units_apply(const qahrs_units_scale_t *sc, const int16_t raw[3], qahrs_vec3_t *out)
{
    qahrs_units_apply_c(sc, raw, out);
}
#endif
