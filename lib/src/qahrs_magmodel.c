/**
 * @file qahrs_magmodel.c
 * @brief Magnetometer hard/soft-iron model (see qahrs_magmodel.h).
 */
#include "qahrs/qahrs_magmodel.h"

#include <stddef.h>

#include "qahrs/qahrs_error.h"
#include "qahrs/qahrs_fixed.h"

#if defined(__GNUC__)
#define QAHRS_NOINLINE                                                                             \
    __attribute__((noinline)) /* keeps avr-gcc from spilling the inlined rows                      \
                               */
#else
#define QAHRS_NOINLINE
#endif

#define D_LIMIT ((int32_t)1 << 27) /* |u - h| < 2^11 units, Q16.16 */

int qahrs_magmodel_init(qahrs_magmodel_t *mm, const fix16_t s[9], const qahrs_vec3_t *h)
{
    uint32_t big = 0;
    int8_t e;
    uint8_t i;
    if (mm == 0 || s == 0 || h == 0) {
        return QAHRS_ERR_INVAL;
    }
    for (i = 0; i < 9; i++) {
        uint32_t a = s[i] < 0 ? 0u - (uint32_t)s[i] : (uint32_t)s[i];
        if (a > big) {
            big = a;
        }
    }
    if (big == 0) {
        return QAHRS_ERR_DEGENERATE;
    }
    /* Smallest e with round(big 2^(15 - 16 - e)) <= 32767, i.e. M = round(S_q16 / 2^(1 + e)). */
    for (e = -16; e < 16; e++) {
        int8_t sh = (int8_t)(1 + e);
        uint32_t m = sh >= 0 ? (big + ((uint32_t)1 << sh >> 1)) >> sh : big << -sh;
        if (sh < 0 && big >= ((uint32_t)1 << (31 + sh))) {
            continue; /* would overflow the shift */
        }
        if (m <= 32767u) {
            break;
        }
    }
    for (i = 0; i < 9; i++) {
        int8_t sh = (int8_t)(1 + e);
        int32_t v = s[i];
        int32_t m;
        if (sh > 0) {
            m = (int32_t)(((int64_t)v + ((int64_t)1 << (sh - 1))) >> sh);
        } else {
            m = (int32_t)((int64_t)v * ((int64_t)1 << -sh));
        }
        mm->m[i] = (qahrs_q15_t)(m > 32767 ? 32767 : m < -32768 ? -32768 : m);
    }
    mm->e = e;
    mm->h = *h;
    return QAHRS_OK;
}

int qahrs_magmodel_from_magcal(qahrs_magmodel_t *mm, const fix16_t a[9], const qahrs_vec3_t *b)
{
    fix16_t s[9];
    uint8_t r, c;
    if (a == 0) {
        return QAHRS_ERR_INVAL;
    }
    for (r = 0; r < 3; r++) {
        for (c = 0; c < 3; c++) {
            s[3 * r + c] = a[3 * c + r]; /* S = A^T */
        }
    }
    return qahrs_magmodel_init(mm, s, b);
}

void qahrs_magmodel_identity(qahrs_magmodel_t *mm)
{
    static const fix16_t id[9] = {65536, 0, 0, 0, 65536, 0, 0, 0, 65536};
    static const qahrs_vec3_t zero = {0, 0, 0};
    (void)qahrs_magmodel_init(mm, id, &zero);
}

/* x 2^e, saturated at +-(2^31 - 1); right shifts round half up. Sets *bad on saturation. */
static QAHRS_NOINLINE fix16_t scale_exp(int32_t x, int8_t e, uint8_t *bad)
{
    if (e == 0) {
        return x;
    }
    if (e > 0) {
        int32_t lim = (int32_t)0x7FFFFFFF >> e;
        if (x > lim || x < -lim) {
            *bad = 1;
            return x > 0 ? (fix16_t)0x7FFFFFFF : (fix16_t)-0x7FFFFFFF;
        }
        return (fix16_t)(int32_t)((uint32_t)x << e);
    }
    {
        uint8_t sh = (uint8_t)-e;
        return (fix16_t)((x + ((int32_t)1 << (sh - 1))) >> sh);
    }
}

/* One row: sum_j round(M_j d_j / 2^15) (|d| < 2^28, so the sum < 1.5 2^28 cannot overflow). */
static QAHRS_NOINLINE int32_t row(const qahrs_q15_t *m, const int32_t d[3])
{
    return qahrs_mul_q15x32(d[0], m[0]) + qahrs_mul_q15x32(d[1], m[1]) +
           qahrs_mul_q15x32(d[2], m[2]);
}

/* a - b, and whether it left [-D_LIMIT, D_LIMIT] or wrapped (modular, no signed overflow). */
static int32_t diff(int32_t a, int32_t b, uint8_t *bad)
{
    int32_t d = (int32_t)((uint32_t)a - (uint32_t)b);
    if (((a ^ b) & (a ^ d)) < 0 || d >= D_LIMIT || d <= -D_LIMIT) {
        *bad = 1;
    }
    return d;
}

int qahrs_magmodel_apply(const qahrs_magmodel_t *mm, const qahrs_vec3_t *u, qahrs_vec3_t *out)
{
    int32_t d0, d1, d2;
    uint8_t bad = 0;
    int8_t e;
    if (mm == 0 || u == 0 || out == 0) {
        return QAHRS_ERR_INVAL;
    }
    d0 = diff(u->x, mm->h.x, &bad);
    d1 = diff(u->y, mm->h.y, &bad);
    d2 = diff(u->z, mm->h.z, &bad);
    if (bad) {
        out->x = out->y = out->z = 0;
        return QAHRS_ERR_RANGE;
    }
    e = mm->e;
    if (e > 0) {
        /* move one factor 2 into d: one bit more precision, and exact for S = I (M = 2^14) */
        d0 *= 2;
        d1 *= 2;
        d2 *= 2;
        e--;
    }
    {
        int32_t d[3] = {d0, d1, d2};
        fix16_t *o = &out->x;
        uint8_t i;
        for (i = 0; i < 3; i++) {
            int32_t r = row(&mm->m[3 * i], d);
            o[i] = e == 0 ? r : scale_exp(r, e, &bad);
        }
    }
    return bad ? QAHRS_ERR_RANGE : QAHRS_OK;
}

/* round(x 2^sh) for int64 x, half up (sh < 0: right shift; sh > 0: |x| small enough). */
static int64_t round_shift64(int64_t x, int8_t sh)
{
    if (sh >= 0) {
        return x * ((int64_t)1 << sh);
    }
    return (x + ((int64_t)1 << (-sh - 1))) >> -sh;
}

int qahrs_magmodel_raw_from_model(const qahrs_magmodel_t *mm, qahrs_mag_fs_t fs,
                                  qahrs_magmodel_raw_t *raw)
{
    uint32_t k;
    int32_t big = 0;
    int8_t s;
    uint8_t i, j;
    if (mm == 0 || raw == 0) {
        return QAHRS_ERR_INVAL;
    }
    k = qahrs_units_mag_k40(fs);
    if (k == 0 || mm->e < -16 || mm->e > 16) {
        return QAHRS_ERR_INVAL;
    }
    for (i = 0; i < 9; i++) {
        int32_t a = mm->m[i] < 0 ? -(int32_t)mm->m[i] : (int32_t)mm->m[i];
        if (a > big) {
            big = a;
        }
    }
    /* S_ij k 2^(16+s) = M_ij 2^(e-15) K 2^-40 2^(16+s) = M_ij K 2^(e+s-39); largest s <= 30 with
     * round(big K 2^(e+s-39)) <= 16383 (|M K| < 2^46, so every intermediate fits int64). */
    for (s = 30; s >= 1; s--) {
        if (round_shift64((int64_t)big * (int64_t)k, (int8_t)(mm->e + s - 39)) <= 16383) {
            break;
        }
    }
    if (s < 1) {
        return QAHRS_ERR_RANGE;
    }
    for (i = 0; i < 3; i++) {
        /* c_i = sum_j M_ij 2^(e-15) h_j, exact sum (|M h| < 2^46), one rounding */
        int64_t acc = 0;
        const int32_t *h = &mm->h.x;
        for (j = 0; j < 3; j++) {
            acc += (int64_t)mm->m[3 * i + j] * (int64_t)h[j];
        }
        acc = round_shift64(acc, (int8_t)(mm->e - 15));
        if (acc >= ((int64_t)1 << 30) || acc <= -((int64_t)1 << 30)) {
            return QAHRS_ERR_RANGE;
        }
        raw->c[i] = (fix16_t)acc;
    }
    for (i = 0; i < 9; i++) {
        raw->r[i] =
            (int16_t)round_shift64((int64_t)mm->m[i] * (int64_t)k, (int8_t)(mm->e + s - 39));
    }
    raw->s = (uint8_t)s;
    return QAHRS_OK;
}

int qahrs_magmodel_raw_init(qahrs_magmodel_raw_t *raw, const fix16_t s[9], const qahrs_vec3_t *h,
                            qahrs_mag_fs_t fs)
{
    qahrs_magmodel_t mm;
    int rc = qahrs_magmodel_init(&mm, s, h);
    return rc != QAHRS_OK ? rc : qahrs_magmodel_raw_from_model(&mm, fs, raw);
}

/* |r| <= 16383 and |raw| <= 32768: each product < 2^29, the sum of three < 1.5 2^29. */
void qahrs_magmodel_apply_raw_c(const qahrs_magmodel_raw_t *mr, const int16_t raw[3],
                                qahrs_vec3_t *out)
{
    const int16_t x = raw[0], y = raw[1], z = raw[2];
    const int16_t *r = mr->r;
    const int32_t half = qahrs_shl32(1, (uint8_t)(mr->s - 1u));
    const uint8_t byte = mr->s >= 8u; /* shift a whole byte first (a move) */
    const uint8_t bits = (uint8_t)(byte ? mr->s - 8u : mr->s); /* then bit by bit */
    fix16_t *o = &out->x;
    uint8_t i;
    for (i = 0; i < 3; i++, r += 3) {
        /* round half up: floor((acc + 2^(s-1)) / 2^s); |acc| < 1.5 2^29, no overflow */
        int32_t t = qahrs_mul16(x, r[0]) + qahrs_mul16(y, r[1]) + qahrs_mul16(z, r[2]) + half;
        uint8_t n = bits;
        if (byte) {
            t >>= 8;
        }
        while (n--) {
            t >>= 1;
        }
        o[i] = t - mr->c[i];
    }
}

#if defined(QAHRS_AVR_KERNELS)
/* port/avr/kernels/qahrs_magraw_avr.S: bit-exact with qahrs_magmodel_apply_raw_c; it reads the
 * struct by byte offsets (r at 0, s at 18, c at 19: avr-gcc does not pad). */
void qahrs_magmodel_apply_raw_avr(const qahrs_magmodel_raw_t *mr, const int16_t *raw,
                                  qahrs_vec3_t *out);
_Static_assert(offsetof(qahrs_magmodel_raw_t, s) == 18 && offsetof(qahrs_magmodel_raw_t, c) == 19,
               "qahrs_magraw_avr.S assumes this layout");

void qahrs_magmodel_apply_raw(const qahrs_magmodel_raw_t *mr, const int16_t raw[3],
                              qahrs_vec3_t *out)
{
    qahrs_magmodel_apply_raw_avr(mr, raw, out);
}
#else
void qahrs_magmodel_apply_raw(const qahrs_magmodel_raw_t *mr, const int16_t raw[3],
                              qahrs_vec3_t *out)
{
    qahrs_magmodel_apply_raw_c(mr, raw, out);
}
#endif
