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
        int16_t r = raw[i], ref = acc->ref[i];
        /* |r - ref| <= 65535 in 16-bit unsigned arithmetic, the sign kept apart */
        uint8_t neg = r < ref;
        uint16_t ad =
            neg ? (uint16_t)((uint16_t)ref - (uint16_t)r) : (uint16_t)((uint16_t)r - (uint16_t)ref);
        uint32_t sq = qahrs_mul16u(ad, ad); /* exact, < 2^32 */
        uint32_t lo = acc->sq_lo[i] + sq;
        if (lo < sq) {
            acc->sq_hi[i]++;
        }
        acc->sq_lo[i] = lo;
        if (neg) {
            acc->sum[i] -= ad;
        } else {
            acc->sum[i] += ad;
        }
        if (r < acc->min[i]) {
            acc->min[i] = r;
        } else if (r > acc->max[i]) {
            acc->max[i] = r;
        }
    }
    acc->n++;
    return QAHRS_OK;
}

/* floor(sqrt(v)) of a 32-bit value (bitwise, no division). */
static uint32_t isqrt32(uint32_t v)
{
    uint32_t res = 0, bit = (uint32_t)1 << 30;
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
    return res;
}

/* sqrt(v) for v < 2^62, from 32 significant bits: exact floor below 2^32, else within 2^-15. */
static uint32_t sqrt64(uint64_t v)
{
    uint8_t k = 0;
    while (v >> 32) {
        v >>= 2;
        k++;
    }
    return isqrt32((uint32_t)v) << k;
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
        int32_t n = acc->n;
        int32_t sm = acc->sum[i];
        /* mean = ref + sm / n, rounded half up, Q16.16, in 32-bit arithmetic: sm = qt n + r with
         * 0 <= r < n (floor), mean 2^16 = (ref + qt) 2^16 + round(r 2^16 / n), r 2^17 < 2^32 */
        int32_t qt = sm / n, r = sm % n;
        if (r < 0) {
            r += n;
            qt--;
        }
        {
            uint32_t frac = ((uint32_t)r * 131072u + (uint32_t)n) / (2u * (uint32_t)n);
            /* the mean lies within the int16 range, so it fits Q16.16 */
            mean[i] =
                (fix16_t)((int32_t)((uint32_t)((int32_t)acc->ref[i] + qt) << 16) + (int32_t)frac);
        }
        {
            /* variance (n q - s^2) / (n (n - 1)) in counts^2 (64-bit: n q < 2^63, s^2 < 2^62) */
            uint64_t q = ((uint64_t)acc->sq_hi[i] << 32) | acc->sq_lo[i];
            uint64_t vnum = (uint64_t)n * q - (uint64_t)((int64_t)sm * sm);
            uint32_t vden = (uint32_t)n * (uint32_t)(n - 1);
            uint64_t vi = vnum / vden;
            uint32_t vr = (uint32_t)(vnum % vden);
            /* var 2^30 = vi 2^30 + vr 2^30 / vden (vi < 2^32, vr < vden < 2^30) */
            uint64_t v30 = (vi << 30) + (((uint64_t)vr << 30) / vden);
            uint32_t sd15 = sqrt64(v30); /* std 2^15, <= 2^30 */
            std[i] = sd15 >= 0x40000000UL ? (fix16_t)0x7FFFFFFF : (fix16_t)(sd15 * 2u);
        }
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
