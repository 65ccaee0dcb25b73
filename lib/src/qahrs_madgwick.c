/**
 * @file qahrs_madgwick.c
 * @brief Madgwick gradient-descent filter (IMU and MARG) in mixed-precision fixed point.
 *
 * Derived from S. Madgwick, "An efficient orientation filter for inertial and inertial/magnetic
 * sensor arrays" (2010), report equations:
 *   f_g(q, a)    = q* [0 0 1] q - a                           (gravity objective)
 *   f_b(q, b, m) = q* b q - m,  b = [sqrt(hx^2 + hy^2), 0, hz], h = q m q*  (field objective)
 *   grad = J_g^T f_g (+ J_b^T f_b),  qdot = 1/2 q (x) [0 w] - beta grad / |grad|,
 *   q <- normalise(q + qdot dt).
 * With R = R(q) (sensor -> earth), q* d q = R^T d, so f_g = r3 - a and f_b = bx r1 + bz r3 - m
 * (r1, r3: first and third rows of R). Writing J_x = d r1/dq and J_z = d r3/dq, the Jacobian of
 * f_b is bx J_x + bz J_z and the whole gradient factors as
 *   grad = J_z^T (f_g + bz f_b) + J_x^T (bx f_b)
 * which needs 20 products instead of the 36 of the expanded report form.
 *
 * Precision split (see qahrs_formats.h):
 *  - The gradient only sets a direction (it is normalised and scaled by beta dt), so it is formed
 *    from Q1.15 copies of q, a and m with exact 16 x 16 -> 32 products. The objective values
 *    are block-scaled (common power of two) to 12-bit mantissas before the Jacobian products, so
 *    that their direction keeps ~12 significant bits however small they are near convergence.
 *  - The attitude is Q2.30. The gyro increment theta = w dt/2 is Q2.30 (dt/2 is kept in Q2.30:
 *    563,940 LSB at 952 Hz, versus 34 LSB in Q16.16), the product q (x) theta uses 32 x 16
 *    products, the state is renormalised every step with a precise rsqrt (error < 1e-8).
 *  - Nothing in the per-sample path divides or uses 64-bit arithmetic in C; products go through
 *    the qahrs_fixed.h primitives.
 */
#include "qahrs/qahrs_madgwick.h"

#include <stddef.h>

#include "qahrs/qahrs_error.h"
#include "qahrs/qahrs_vec.h"

/* Internal state fields (qahrs_madgwick_t):
 *   beta_q    = beta * dt            Q2.30, <= 1/4 (checked by the settings)
 *   half_dt_q = dt / 2               Q2.30
 *   aux[0]    = gyro clamp 1.5 * rate (Q16.16 rad/s): |w dt/2| <= 0.75 rad per axis, so that
 *               no intermediate can overflow; first-order integration is meaningless beyond.
 *   aux[1]    = beta (Q16.16), aux[2] = rate (Q16.16): the settings as given.  aux[3]: unused. */

const qahrs_madgwick_settings_t qahrs_madgwick_default_settings = {
    (fix16_t)6554,    /* 0.1 rad/s */
    (fix16_t)7798784, /* 119 Hz */
};

/* round(a * 2^s / d) by restoring long division (init only; no 64-bit division in the library).
 * The caller guarantees that the result fits in 31 bits. */
static uint32_t udiv_shift_round(uint32_t a, uint8_t s, uint32_t d)
{
    uint32_t r = 0, q = 0;
    for (int8_t i = (int8_t)(31 + s + 1); i >= 0; i--) {
        uint32_t bit = 0;
        if (i >= (int8_t)(s + 1)) {
            bit = (a >> (uint8_t)(i - (int8_t)(s + 1))) & 1u;
        }
        uint32_t carry = r >> 31;
        r = (r << 1) | bit;
        q <<= 1;
        if (carry != 0u || r >= d) {
            r -= d;
            q |= 1u;
        }
    }
    return (q + 1u) >> 1;
}

int qahrs_madgwick_set_settings(qahrs_madgwick_t *f, const qahrs_madgwick_settings_t *s)
{
    if (f == NULL || s == NULL || s->beta < 0 || s->sample_rate_hz < fix16_one) {
        return QAHRS_ERR_INVAL;
    }
    /* beta dt <= 1/4 keeps every intermediate of the update inside Q2.30. */
    if (s->beta > s->sample_rate_hz / 4) {
        return QAHRS_ERR_INVAL;
    }
    uint32_t rate = (uint32_t)s->sample_rate_hz;
    f->half_dt_q = (int32_t)udiv_shift_round(1u, 45u, rate);         /* 2^30 / (2 rate) */
    f->beta_q = (int32_t)udiv_shift_round((uint32_t)s->beta, 30u, rate); /* 2^30 beta / rate */
    uint32_t lim = rate + (rate >> 1);
    f->aux[0] = lim > 0x7FFFFFFFu ? (int32_t)0x7FFFFFFF : (int32_t)lim;
    f->aux[1] = s->beta;
    f->aux[2] = s->sample_rate_hz;
    f->aux[3] = 0;
    return QAHRS_OK;
}

int qahrs_madgwick_init(qahrs_madgwick_t *f, const qahrs_madgwick_settings_t *s)
{
    if (f == NULL) {
        return QAHRS_ERR_INVAL;
    }
    int rc = qahrs_madgwick_set_settings(f, s);
    if (rc != QAHRS_OK) {
        return rc;
    }
    qahrs_quat_identity(&f->q);
    return QAHRS_OK;
}

int qahrs_madgwick_set_quat(qahrs_madgwick_t *f, const qahrs_quat_t *q)
{
    if (f == NULL || q == NULL) {
        return QAHRS_ERR_INVAL;
    }
    qahrs_quat_t t = *q;
    if (qahrs_quat_normalize(&t) != QAHRS_OK) {
        return QAHRS_ERR_DEGENERATE;
    }
    f->q = t;
    return QAHRS_OK;
}

/* Block scale n int32 values by a common power of two so that the largest |value| < 2^12.
 * Returns 0 when all are zero. */
static uint8_t block_to_q12(const int32_t *in, int16_t *out, uint8_t n)
{
    uint32_t m = 0;
    for (uint8_t i = 0; i < n; i++) {
        m |= qahrs_abs32(in[i]);
    }
    if (m == 0u) {
        return 0u;
    }
    int8_t s = (int8_t)((32 - (int8_t)qahrs_clz32(m)) - 12); /* |in >> s| < 2^12 */
    for (uint8_t i = 0; i < n; i++) {
        out[i] = (int16_t)(s > 0 ? in[i] >> s : qahrs_shl32(in[i], (uint8_t)-s));
    }
    return 1u;
}

/* Normalise a 4-vector of int32 to Q1.15. Returns 0 for a zero vector. */
static uint8_t unit4_q15(const int32_t *g, int16_t *out)
{
    uint32_t m = qahrs_abs32(g[0]) | qahrs_abs32(g[1]) | qahrs_abs32(g[2]) | qahrs_abs32(g[3]);
    if (m == 0u) {
        return 0u;
    }
    /* largest |component| into [2^13, 2^14]: sum of squares < 2^30 */
    int8_t s = (int8_t)((32 - (int8_t)qahrs_clz32(m)) - 14);
    int16_t a[4];
    uint32_t s2 = 0;
    for (uint8_t i = 0; i < 4u; i++) {
        a[i] = (int16_t)(s > 0 ? g[i] >> s : qahrs_shl32(g[i], (uint8_t)-s));
        s2 += (uint32_t)qahrs_mul16(a[i], a[i]);
    }
    uint8_t k = (uint8_t)(qahrs_clz32(s2) & 0xFEu); /* 2, 4 or 6 */
    uint16_t y = qahrs_rsqrt_mant_fast(s2 << k);
    uint8_t sh = (uint8_t)(16u - (k >> 1));
    for (uint8_t i = 0; i < 4u; i++) {
        out[i] = qahrs_sat16(qahrs_rshift_round32(qahrs_mul16su(a[i], y), sh));
    }
    return 1u;
}

/* sqrt of x in Q2.30 (x in [0, 2)), result Q1.15 saturated, ~15 bits (fast table only). */
static int16_t sqrt_q30_to_q15(int32_t x)
{
    if (x <= 0) {
        return 0;
    }
    uint8_t k = (uint8_t)(qahrs_clz32((uint32_t)x) & 0xFEu);
    uint32_t mm = (uint32_t)x << k;
    uint16_t y = qahrs_rsqrt_mant_fast(mm);
    /* sqrt(mm/2^32) = (mm/2^32) y/2^15, Q1.15 in [2^14, 2^15) */
    int32_t s15 = (int32_t)((qahrs_mul16u((uint16_t)(mm >> 16), y) + 0x8000u) >> 16);
    if (k == 0u) {
        return qahrs_sat16(s15 << 1);
    }
    if (k == 2u) {
        return qahrs_sat16(s15);
    }
    return (int16_t)qahrs_rshift_round32(s15, (uint8_t)((k >> 1) - 1u));
}

/* J_z^T u (halved): the gradient of u . r3(q) over q, Q1.15 q and u (|u| < 2^13). */
static void jz_t(const int16_t *q, const int16_t *u, int32_t *g)
{
    const int16_t w = q[0], x = q[1], y = q[2], z = q[3];
    const int16_t u2x2 = (int16_t)(u[2] * 2);
    g[0] = qahrs_mul16(x, u[1]) - qahrs_mul16(y, u[0]);
    g[1] = qahrs_mul16(z, u[0]) + qahrs_mul16(w, u[1]) - qahrs_mul16(x, u2x2);
    g[2] = qahrs_mul16(z, u[1]) - qahrs_mul16(w, u[0]) - qahrs_mul16(y, u2x2);
    g[3] = qahrs_mul16(x, u[0]) + qahrs_mul16(y, u[1]);
}

/* IMU gradient direction: grad f_g, normalised to Q1.15. Returns 0 if it vanishes. */
static uint8_t grad_imu(const int16_t *q, const int16_t *a, int16_t *ghat)
{
    const int16_t w = q[0], x = q[1], y = q[2];
    int32_t fg[3];
    int16_t u[3];
    int32_t g[4];
    /* f_g = r3 - a, Q3.29 (a Q1.15 << 14); products of Q1.15 are Q2.30 = 2 * value in Q3.29 */
    fg[0] = qahrs_mul16(x, q[3]) - qahrs_mul16(w, y) - qahrs_shl32(a[0], 14);
    fg[1] = qahrs_mul16(y, q[3]) + qahrs_mul16(w, x) - qahrs_shl32(a[1], 14);
    fg[2] = (int32_t)0x20000000L - qahrs_mul16(x, x) - qahrs_mul16(y, y) - qahrs_shl32(a[2], 14);
    if (!block_to_q12(fg, u, 3)) {
        return 0u;
    }
    jz_t(q, u, g);
    return unit4_q15(g, ghat);
}

/* MARG gradient direction, normalised to Q1.15. Returns 0 if it vanishes. */
static uint8_t grad_marg(const int16_t *q, const int16_t *a, const int16_t *m, int16_t *ghat)
{
    const int16_t w = q[0], x = q[1], y = q[2], z = q[3];
    const int32_t xx = qahrs_mul16(x, x), yy = qahrs_mul16(y, y), zz = qahrs_mul16(z, z);
    const int32_t xy = qahrs_mul16(x, y), xz = qahrs_mul16(x, z), yz = qahrs_mul16(y, z);
    const int32_t wx = qahrs_mul16(w, x), wy = qahrs_mul16(w, y), wz = qahrs_mul16(w, z);
    const int32_t half = (int32_t)0x20000000L; /* 1/2 in Q2.30 = 1 in Q3.29 */
    /* Rows of R in Q3.29 (each entry is a sum of Q2.30 products = twice the value) */
    const int32_t r1[3] = {half - yy - zz, xy - wz, xz + wy};
    const int32_t r2[3] = {xy + wz, half - xx - zz, yz - wx};
    const int32_t r3[3] = {xz - wy, yz + wx, half - xx - yy};
    int16_t s1[3], s2[3], s3[3];
    for (uint8_t i = 0; i < 3u; i++) { /* Q3.29 -> Q1.15, rounded, saturated */
        s1[i] = qahrs_sat16(qahrs_rshift_round32(r1[i], 14));
        s2[i] = qahrs_sat16(qahrs_rshift_round32(r2[i], 14));
        s3[i] = qahrs_sat16(qahrs_rshift_round32(r3[i], 14));
    }
    /* h = R m (earth frame field), Q2.30 */
    const int32_t hx = qahrs_mul16(s1[0], m[0]) + qahrs_mul16(s1[1], m[1]) + qahrs_mul16(s1[2], m[2]);
    const int32_t hy = qahrs_mul16(s2[0], m[0]) + qahrs_mul16(s2[1], m[1]) + qahrs_mul16(s2[2], m[2]);
    const int32_t hz = qahrs_mul16(s3[0], m[0]) + qahrs_mul16(s3[1], m[1]) + qahrs_mul16(s3[2], m[2]);
    const int16_t hx15 = qahrs_q30_to_q15(hx), hy15 = qahrs_q30_to_q15(hy);
    const int16_t bz = qahrs_q30_to_q15(hz);
    const int16_t bx = sqrt_q30_to_q15(qahrs_mul16(hx15, hx15) + qahrs_mul16(hy15, hy15));
    /* f_g = r3 - a, f_b = bx r1 + bz r3 - m, both Q3.29 */
    int32_t f[6];
    for (uint8_t i = 0; i < 3u; i++) {
        f[i] = r3[i] - qahrs_shl32(a[i], 14);
        f[3u + i] = ((qahrs_mul16(bx, s1[i]) + qahrs_mul16(bz, s3[i])) >> 1) - qahrs_shl32(m[i], 14);
    }
    int16_t fs[6];
    if (!block_to_q12(f, fs, 6)) {
        return 0u;
    }
    /* u = f_g + bz f_b (|u| < 2^13), v = bx f_b (|v| < 2^12), same block scale */
    int16_t u[3], v[3];
    for (uint8_t i = 0; i < 3u; i++) {
        u[i] = (int16_t)(fs[i] + qahrs_rshift_round32(qahrs_mul16(bz, fs[3u + i]), 15));
        v[i] = (int16_t)qahrs_rshift_round32(qahrs_mul16(bx, fs[3u + i]), 15);
    }
    int32_t g[4];
    jz_t(q, u, g);
    /* + J_x^T v (halved): r1 = [1 - 2(y^2 + z^2), 2(xy - wz), 2(xz + wy)] */
    const int16_t v0x2 = (int16_t)(v[0] * 2);
    g[0] += qahrs_mul16(y, v[2]) - qahrs_mul16(z, v[1]);
    g[1] += qahrs_mul16(y, v[1]) + qahrs_mul16(z, v[2]);
    g[2] += qahrs_mul16(x, v[1]) + qahrs_mul16(w, v[2]) - qahrs_mul16(y, v0x2);
    g[3] += qahrs_mul16(x, v[2]) - qahrs_mul16(w, v[1]) - qahrs_mul16(z, v0x2);
    return unit4_q15(g, ghat);
}

static int32_t clamp_gyro(int32_t w, int32_t lim)
{
    return w > lim ? lim : (w < -lim ? -lim : w);
}

/* q <- normalise(q + q (x) [0, w dt/2] - beta dt ghat) */
static void integrate(qahrs_madgwick_t *f, const qahrs_vec3_t *gyro, const int16_t *qs,
                      const int16_t *ghat)
{
    const int32_t lim = f->aux[0], hdt = f->half_dt_q;
    const int32_t tx = qahrs_mul_q16(clamp_gyro(gyro->x, lim), hdt); /* Q2.30 rad */
    const int32_t ty = qahrs_mul_q16(clamp_gyro(gyro->y, lim), hdt);
    const int32_t tz = qahrs_mul_q16(clamp_gyro(gyro->z, lim), hdt);
    const int16_t w = qs[0], x = qs[1], y = qs[2], z = qs[3];
    int32_t dw = -(qahrs_mul_q15x32(tx, x) + qahrs_mul_q15x32(ty, y) + qahrs_mul_q15x32(tz, z));
    int32_t dx = qahrs_mul_q15x32(tx, w) + qahrs_mul_q15x32(tz, y) - qahrs_mul_q15x32(ty, z);
    int32_t dy = qahrs_mul_q15x32(ty, w) - qahrs_mul_q15x32(tz, x) + qahrs_mul_q15x32(tx, z);
    int32_t dz = qahrs_mul_q15x32(tz, w) + qahrs_mul_q15x32(ty, x) - qahrs_mul_q15x32(tx, y);
    if (ghat != NULL) {
        const int32_t bdt = f->beta_q;
        dw -= qahrs_mul_q15x32(bdt, ghat[0]);
        dx -= qahrs_mul_q15x32(bdt, ghat[1]);
        dy -= qahrs_mul_q15x32(bdt, ghat[2]);
        dz -= qahrs_mul_q15x32(bdt, ghat[3]);
    }
    f->q.w += dw;
    f->q.x += dx;
    f->q.y += dy;
    f->q.z += dz;
    qahrs_quat_renormalize(&f->q);
}

static void quat_q15(const qahrs_quat_t *q, int16_t *qs)
{
    qs[0] = qahrs_q30_to_q15(q->w);
    qs[1] = qahrs_q30_to_q15(q->x);
    qs[2] = qahrs_q30_to_q15(q->y);
    qs[3] = qahrs_q30_to_q15(q->z);
}

void qahrs_madgwick_update_imu(qahrs_madgwick_t *f, const qahrs_vec3_t *gyro,
                               const qahrs_vec3_t *accel)
{
    int16_t qs[4], a[3], ghat[4];
    uint8_t have = 0;
    quat_q15(&f->q, qs);
    if (f->beta_q != 0 && qahrs_vec3_unit_q15(accel, a) == QAHRS_OK) {
        have = grad_imu(qs, a, ghat);
    }
    integrate(f, gyro, qs, have ? ghat : NULL);
}

void qahrs_madgwick_update_marg(qahrs_madgwick_t *f, const qahrs_vec3_t *gyro,
                                const qahrs_vec3_t *accel, const qahrs_vec3_t *mag)
{
    int16_t qs[4], a[3], m[3], ghat[4];
    uint8_t have = 0;
    quat_q15(&f->q, qs);
    if (f->beta_q != 0 && qahrs_vec3_unit_q15(accel, a) == QAHRS_OK) {
        if (qahrs_vec3_unit_q15(mag, m) == QAHRS_OK) {
            have = grad_marg(qs, a, m, ghat);
        } else {
            have = grad_imu(qs, a, ghat);
        }
    }
    integrate(f, gyro, qs, have ? ghat : NULL);
}
