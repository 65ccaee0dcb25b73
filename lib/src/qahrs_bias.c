/**
 * @file qahrs_bias.c
 * @brief Still-calibration bias averaging (see qahrs_bias.h).
 *
 * Exactness: with d = sample - ref (|d| <= 65535), S = sum d and Q = sum d^2 (48 bits), the mean
 * is ref + S / n and the sample variance (n Q - S^2) / (n (n - 1)); both are evaluated with
 * 64-bit integers in the finish step only (n <= 2^15, so n Q < 2^63 and S^2 < 2^62).
 */
#include "qahrs/qahrs_bias.h"

#include "qahrs/qahrs_error.h"
#include "qahrs/qahrs_fixed.h"

void qahrs_bias_reset(qahrs_bias_acc_t *acc)
{
    uint8_t i;
    if (acc == 0) {
        return;
    }
    for (i = 0; i < 3; i++) {
        acc->ref[i] = 0;
        acc->min[i] = 0;
        acc->max[i] = 0;
        acc->sum[i] = 0;
        acc->sq_lo[i] = 0;
        acc->sq_hi[i] = 0;
    }
    acc->n = 0;
}

int qahrs_bias_add(qahrs_bias_acc_t *acc, const int16_t raw[3])
{
    uint8_t i;
    if (acc == 0 || raw == 0) {
        return QAHRS_ERR_INVAL;
    }
    if (acc->n >= QAHRS_BIAS_MAX_SAMPLES) {
        return QAHRS_ERR_RANGE;
    }
    if (acc->n == 0) {
        for (i = 0; i < 3; i++) {
            acc->ref[i] = raw[i];
            acc->min[i] = raw[i];
            acc->max[i] = raw[i];
        }
    }
    for (i = 0; i < 3; i++) {
        int16_t r = raw[i];
        int32_t d = (int32_t)r - (int32_t)acc->ref[i];
        uint16_t ad = (uint16_t)(d < 0 ? -d : d); /* |d| <= 65535 */
        uint32_t sq = qahrs_mul16u(ad, ad);       /* exact, < 2^32 */
        uint32_t lo = acc->sq_lo[i] + sq;
        if (lo < sq) {
            acc->sq_hi[i]++;
        }
        acc->sq_lo[i] = lo;
        acc->sum[i] += d;
        if (r < acc->min[i]) {
            acc->min[i] = r;
        }
        if (r > acc->max[i]) {
            acc->max[i] = r;
        }
    }
    acc->n++;
    return QAHRS_OK;
}

/* floor(sqrt(v)) for a 64-bit unsigned value (bitwise, no division). */
static uint32_t isqrt64(uint64_t v)
{
    uint64_t res = 0;
    uint64_t bit = (uint64_t)1 << 62;
    while (bit > v) {
        bit >>= 2;
    }
    while (bit != 0) {
        if (v >= res + bit) {
            v -= res + bit;
            res = (res >> 1) + bit;
        } else {
            res >>= 1;
        }
        bit >>= 2;
    }
    return (uint32_t)res;
}

int qahrs_bias_finish(const qahrs_bias_acc_t *acc, fix16_t max_std, qahrs_bias_t *out)
{
    uint8_t i;
    int rc = QAHRS_OK;
    fix16_t *mean, *std;
    if (acc == 0 || out == 0) {
        return QAHRS_ERR_INVAL;
    }
    if (acc->n < 2) {
        return QAHRS_ERR_DEGENERATE;
    }
    mean = &out->mean.x;
    std = &out->std.x;
    for (i = 0; i < 3; i++) {
        int64_t n = acc->n;
        int64_t s = acc->sum[i];
        uint64_t q = ((uint64_t)acc->sq_hi[i] << 32) | acc->sq_lo[i];
        /* mean = ref + s / n, rounded half up, Q16.16 */
        int64_t num = s * 65536 * 2 + n; /* 2 s 2^16 + n: floor(num / 2n) = round(s 2^16 / n) */
        int64_t den = 2 * n;
        int64_t m = num >= 0 ? num / den : -((-num + den - 1) / den);
        /* variance (n q - s^2) / (n (n - 1)) in counts^2; std = sqrt(var), Q16.16 */
        uint64_t vnum = (uint64_t)n * q - (uint64_t)(s * s);
        uint64_t vden = (uint64_t)(n * (n - 1));
        uint64_t vi = vnum / vden, vr = vnum % vden;
        /* var 2^30 = vi 2^30 + vr 2^30 / vden (vi < 2^32, vr < vden < 2^30) */
        uint64_t v30 = (vi << 30) + ((vr << 30) / vden);
        uint32_t sd15 = isqrt64(v30); /* std 2^15, <= 2^30 */
        /* the mean lies within the int16 range, so it fits Q16.16 */
        mean[i] = (fix16_t)((int64_t)acc->ref[i] * 65536 + m);
        std[i] = sd15 >= 0x40000000UL ? (fix16_t)0x7FFFFFFF : (fix16_t)(sd15 * 2u);
        out->range[i] = (uint16_t)((int32_t)acc->max[i] - (int32_t)acc->min[i]);
        if (max_std > 0 && std[i] > max_std) {
            rc = QAHRS_ERR_MOTION;
        }
    }
    out->n = acc->n;
    out->up_axis = 0;
    return rc;
}

int qahrs_bias_accel_finish(const qahrs_bias_acc_t *acc, fix16_t max_std, fix16_t one_g_counts,
                            qahrs_bias_t *out)
{
    int rc;
    uint8_t i, best = 0;
    int32_t best_abs = -1;
    fix16_t *mean;
    if (one_g_counts <= 0) {
        return QAHRS_ERR_INVAL;
    }
    rc = qahrs_bias_finish(acc, max_std, out);
    if (rc != QAHRS_OK && rc != QAHRS_ERR_MOTION) {
        return rc;
    }
    mean = &out->mean.x;
    for (i = 0; i < 3; i++) {
        uint32_t a = mean[i] < 0 ? 0u - (uint32_t)mean[i] : (uint32_t)mean[i];
        if ((int32_t)(a >> 1) > best_abs) { /* halved: |mean| may be 2^31 */
            best_abs = (int32_t)(a >> 1);
            best = i;
        }
    }
    if (best_abs < one_g_counts / 4) { /* |mean| < 1/2 g */
        return QAHRS_ERR_DEGENERATE;
    }
    if (mean[best] >= 0) {
        mean[best] -= one_g_counts;
        out->up_axis = (int8_t)(best + 1);
    } else {
        mean[best] += one_g_counts;
        out->up_axis = (int8_t)(-(int8_t)(best + 1));
    }
    return rc;
}
