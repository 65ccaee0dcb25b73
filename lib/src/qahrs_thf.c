/**
 * @file qahrs_thf.c
 * @brief Tilt-heading filter, fixed point (see qahrs_thf.h for the design).
 *
 * Formats (value = raw / 2^F):
 *  q, rotation matrix, gains k, small angles          Q2.30
 *  rate for integration (omega)                        Q7.25 rad/s (+-64)
 *  rate for rest detection (glp)                       Q8.24 rad/s, inputs saturated at +-64
 *  bias                                                rad/s * 2^17 in int16 (+-0.25 rad/s)
 *  accelerometer, its low-passes                       Q6.26 g, inputs saturated at +-16 g
 *  field (scaled by 2^mag_shift at the first sample)   Q3.29, sensor components saturated at +-2
 *  field rotated to the earth frame, disturbance tests Q2.14 (int16), products Q4.28
 *  earth-frame low-pass products                       24-bit operands (qahrs_mul_q30_24)
 * Only init divides; update uses qahrs_fixed.h products, shifts and one qahrs_rsqrt_mant.
 *
 * Two builds, one result: at -O2 (benchmarks, cycle gates) the hot helpers are unrolled; a size
 * build (__OPTIMIZE_SIZE__, the example firmware's -Os) compiles compact forms (THF_COMPACT
 * below) that give bit-identical states. Evidence (2026-12-21): tests/thf/thf_digest.c (digests
 * of the whole state after each of 2,695,730 updates: BROAD trials in several modes, rates and
 * settings, random inputs, an init sweep) identical at -O2 and -Os on the host and with the code
 * before the compact forms (but for the fix of the rate-norm overflow beyond 90 rad/s, which
 * changes random runs only); test_thf_avr / test_thf_avr_os (target == host byte for byte at -O2
 * and -Os). Flash of this file on AVR: 14,071 B at -O2 (bench map; 14,657 B before), 8,477 B at
 * -Os -mcall-prologues -mstrict-X (12,047 B before; plain -Os 9,147 B, 13,127 B before); cycles
 * at -O2 12,569 / 12,749 (rest path) per 9-axis update (12,554 / 12,765 before).
 */
#include "qahrs/qahrs_thf.h"

#include <string.h>

#include "qahrs/qahrs_error.h"
#include "qahrs/qahrs_fixed.h"
#include "qahrs/qahrs_vec.h"

/* Keep cold and repeated code out of line: the update is otherwise inlined into ~13 KB on AVR. */
#if defined(__GNUC__)
#define THF_NOINLINE __attribute__((noinline))
#else
#define THF_NOINLINE
#endif
/* Start-up code (once per run) is built for size on AVR: the update's own speed is unaffected. */
#if defined(__AVR__) && defined(__GNUC__) && !defined(__clang__)
#define THF_COLD __attribute__((noinline, optimize("Os")))
#else
#define THF_COLD THF_NOINLINE
#endif

/* Size build (-Os, as the example firmware compiles lib/): compact forms of the update's
 * helpers (loops instead of unrolled code, sign masks instead of written-out products, recomputed
 * products). Each gives exactly the unrolled form's result (integer sums in another order, the
 * same products); tests/thf/thf_digest.c compares the whole state after every update of both
 * builds. The -O2 build (the benchmarks) keeps the unrolled forms. */
#if defined(__OPTIMIZE_SIZE__)
#define THF_COMPACT 1
#else
#define THF_COMPACT 0
#endif

/* small helpers used at several sites: out of line in the size build only */
#if THF_COMPACT
#define THF_SMALL THF_NOINLINE
#else
#define THF_SMALL
#endif

/* flags */
#define F_STARTED 0x01u /* attitude initialised from the accelerometer */
#define F_MAG     0x02u /* field scale and heading initialised */
#define F_HAS_REF 0x04u /* a reference field exists */
#define F_REST    0x08u /* rest detected */
#define F_DIST    0x10u /* magnetic disturbance */
#define F_LEARN   0x20u /* learn the reference */
#define F_BIAS    0x40u /* rest bias estimation enabled */
#define F_REJECT  0x80u /* disturbance rejection enabled */

#define ONE QAHRS_Q30_ONE

/* qahrs_quat_t is w, x, y, z without padding (the size build copies it as int32_t[4]) */
typedef char thf_quat_is_4_words[sizeof(qahrs_quat_t) == 4 * sizeof(int32_t) ? 1 : -1];

/* (int16_t)(x >> n) for a constant n in 9..15 when the result fits 16 bits, written with 16-bit
 * shifts: 8-bit targets shift a 32-bit word one bit per step, 16-bit halves are cheap */
#define SHR16(x, n)                                                                                \
    ((int16_t)(uint16_t)((uint16_t)((uint16_t)((uint32_t)(x) >> 16) << (16 - (n))) |               \
                         (uint16_t)((uint16_t)(x) >> (n))))

/* VQF's published thresholds in the internal formats (see qahrs_thf.h). */
/* (2 deg/s * 2^16)^2: gyro deviation, Q.16 rad/s squared */
#define REST_TH_GYRO2 5233000L
/* (0.5 / 9.80665 g * 2^18)^2: accelerometer deviation, Q.18 g squared */
#define REST_TH_ACC2 178639000L
/* 4 deg/s in Q16.16: largest still gyro reading per axis (bias clip + rest threshold) */
#define REST_MAX_RATE 4575L
/* 2 deg/s * 2^17: bias clip */
#define BIAS_CLIP 4575
/* (20 deg/s * 2^9)^2: rotation needed to accept a new field */
#define NEW_MIN_GYRO2 31941UL
/* relative norm bounds (1 - 0.1)^2 = 0.81, (1 + 0.1)^2 = 1.21: 0.19 and 0.21 in Q1.15 */
#define NORM_LO_Q15 6226
#define NORM_HI_Q15 6881
/* tan^2(10 deg) = 0.031091 in Q1.15 */
#define TAN2_DIP_Q15 1019

const qahrs_thf_settings_t qahrs_thf_default_settings = {
    .sample_rate_hz = 119L << 16,
    .accel_one_g = 1L << 16,
    .tau_acc_s = 2L << 16,
    .tau_mag_s = 9L << 16,
    .rest_bias = 1,
    .mag_rejection = 1,
    .mag_ref = QAHRS_THF_REF_FIRST_SAMPLE,
};

/* ---------------------------------------------------------------- helpers */

THF_SMALL static int32_t sat32(int32_t x, int32_t lim)
{
    return x > lim ? lim : (x < -lim ? -lim : x);
}

THF_SMALL static int16_t sat16(int32_t x)
{
    return (int16_t)(x > 32767L ? 32767L : (x < -32767L ? -32767L : x));
}

/* x << s with saturation at +-lim (s >= 0), or arithmetic x >> -s */
/* 32-bit shift by a variable count, whole bytes first (8-bit targets shift one bit per step) */
THF_SMALL static uint32_t shl_var(uint32_t x, uint8_t s)
{
    while (s >= 8) {
        x <<= 8;
        s = (uint8_t)(s - 8);
    }
    return x << s;
}

THF_SMALL static int32_t sar_var(int32_t x, uint8_t s)
{
    while (s >= 8) {
        x >>= 8;
        s = (uint8_t)(s - 8);
    }
    return x >> s;
}

THF_COLD static int32_t shl_sat(int32_t x, int8_t s, int32_t lim)
{
    int32_t l;
    if (s < 0) {
        return sat32(sar_var(x, (uint8_t)-s), lim);
    }
    l = sar_var(lim, (uint8_t)s);
    if (x > l) {
        return lim;
    }
    if (x < -l) {
        return -lim;
    }
    return (int32_t)shl_var((uint32_t)x, (uint8_t)s);
}

/* out[i] = in[i] << s (>> -s), saturated at +-lim, for three values */
#if !THF_COMPACT /* the size build calls shl_sat per component */
THF_NOINLINE static void shl_sat3(const int32_t in[3], int8_t s, int32_t lim, int32_t out[3])
{
    uint8_t i;
    if (s < 0) {
        for (i = 0; i < 3; i++) {
            out[i] = sat32(sar_var(in[i], (uint8_t)-s), lim);
        }
    } else {
        int32_t l = sar_var(lim, (uint8_t)s);
        for (i = 0; i < 3; i++) {
            int32_t x = in[i];
            out[i] = x > l ? lim : (x < -l ? -lim : (int32_t)shl_var((uint32_t)x, (uint8_t)s));
        }
    }
}
#endif

THF_SMALL static int32_t shift_signed(int32_t x, int8_t s)
{
    return s >= 0 ? (int32_t)shl_var((uint32_t)x, (uint8_t)s) : sar_var(x, (uint8_t)-s);
}

/* norm and dip of (h, v) agree with (hr, vr): all Q2.14, products Q4.28 */
THF_NOINLINE static int consistent(int16_t h, int16_t v, int16_t hr, int16_t vr)
{
    int32_t n2 = qahrs_mul16(h, h) + qahrs_mul16(v, v);
    int32_t r2 = qahrs_mul16(hr, hr) + qahrs_mul16(vr, vr);
    int32_t dot, cross, c2, d2;
    if (n2 <= r2 - qahrs_mul_q15x32(r2, NORM_LO_Q15) ||
        n2 >= r2 + qahrs_mul_q15x32(r2, NORM_HI_Q15)) {
        return 0;
    }
    dot = qahrs_mul16(h, hr) + qahrs_mul16(v, vr);
    if (dot <= 0) {
        return 0;
    }
    cross = qahrs_mul16(h, vr) - qahrs_mul16(v, hr);
    /* |dot| <= 1.1 |r|^2 here; saturate so the squares stay in range */
    dot = sat32(dot, 0x3FFFFFFFL);
    cross = sat32(cross, 0x3FFFFFFFL);
    c2 = qahrs_mul_q30_24(cross, cross); /* 24-bit operands: ample for a threshold test */
    d2 = qahrs_mul_q30_24(dot, dot);
    return c2 < qahrs_mul_q15x32(d2, TAN2_DIP_Q15);
}

/* ---------------------------------------------------------------- init */

/* k = 1 - exp(-x) for x = 1/(rate * tau) (rate, tau Q16.16), Q2.30. Init only. Every term is
 * an exact non-negative integer below 2^31 (x <= 2^29 since rate tau >= 2): 32-bit words, 64-bit
 * products and one 64-bit division. */
THF_COLD static int32_t gain(fix16_t rate, fix16_t tau)
{
    uint64_t rt = (uint64_t)(uint32_t)rate * (uint32_t)tau; /* Q32.32 */
    uint32_t x, t, k;
    uint8_t m = 0, i;
    if (tau <= 0) {
        return 0;
    }
    x = (uint32_t)(((uint64_t)1 << 62) / rt); /* Q30 */
    /* range reduction: exp(-x) = exp(-x / 2^m)^(2^m) with x / 2^m <= 1/8 */
    while (x > (1UL << 27)) {
        x >>= 1;
        m++;
    }
    /* 1 - exp(-x) = x - x^2/2 + x^3/6 - x^4/24 + x^5/120 (x <= 1/8: error < 3e-9) */
    k = 0;
    t = x;
    for (i = 1; i <= 5; i++) {
        k = (i & 1) ? k + t : k - t;
        t = (uint32_t)(((uint64_t)t * x) >> 30) / (uint8_t)(i + 1);
    }
    if (m > 0) {
        uint32_t e = (1UL << 30) - k;
        for (i = 0; i < m; i++) {
            e = (uint32_t)(((uint64_t)e * e) >> 30);
        }
        k = (1UL << 30) - e;
    }
    return (int32_t)k;
}

/* the same gain in Q1.15, rounded */
THF_COLD static int16_t gain15(fix16_t rate, fix16_t tau)
{
    return (int16_t)((gain(rate, tau) + (1L << 14)) >> 15);
}

/* a time constant shorter than two samples (rate tau < 2) is not meaningful; 0 is "off" */
THF_COLD static int tau_too_short(fix16_t tau, fix16_t rate)
{
    return tau > 0 && (uint64_t)(uint32_t)tau * (uint32_t)rate < ((uint64_t)2 << 32);
}

THF_COLD int qahrs_thf_init(qahrs_thf_t *f, const qahrs_thf_settings_t *s)
{
    fix16_t rate;
    uint32_t g, rn;
    int8_t p;
    if (!f || !s) {
        return QAHRS_ERR_INVAL;
    }
    rate = s->sample_rate_hz;
    if (rate < (10L << 16) || rate > (1000L << 16) || s->accel_one_g < (1L << 11) ||
        s->tau_acc_s < 0 || s->tau_mag_s < 0 || s->mag_ref > QAHRS_THF_REF_LEARN ||
        tau_too_short(s->tau_acc_s, rate) || tau_too_short(s->tau_mag_s, rate)) {
        return QAHRS_ERR_INVAL;
    }
    /* every low-pass, sum, count, the bias, the reference and the field copies start at 0 */
    memset(f, 0, sizeof *f);
    f->q.w = ONE;
    f->k_rest = gain15(rate, (fix16_t)(1L << 15)); /* 0.5 s */
    f->k_cur = gain15(rate, (fix16_t)3277);        /* 0.05 s */
    f->k_acc = gain(rate, s->tau_acc_s);
    f->k_mag = gain(rate, s->tau_mag_s);
    f->k_ref = gain(rate, (fix16_t)(20L << 16));
    /* dt / 2 * 2^35 = 2^34 / rate = 2^50 / rate_raw */
    f->half_dt = (int32_t)(((uint64_t)1 << 50) / (uint32_t)rate);
    /* accelerometer: shift so that one g lies in (2^25, 2^26], then acc_r = 2^56 / (g << p) */
    g = (uint32_t)s->accel_one_g;
    p = 0;
    while (g > (1UL << 26)) {
        g >>= 1;
        p--;
    }
    while (g <= (1UL << 25)) {
        g <<= 1;
        p++;
    }
    f->acc_shift = p;
    f->acc_r = (int32_t)(((uint64_t)1 << 56) / g);
    /* sample counts */
    /* 0.5 s in samples, rounded; every other duration is a multiple of it: rest 1.5 s = 3,
     * new field 20 s = 40, rejection 60 s = 120, learning 5 s = 10 (at most 60,000 samples) */
    f->und_n = (uint16_t)(((uint32_t)rate + (1UL << 16)) >> 17);
    /* block: the power of two nearest (in log) to 1.8 s: 2^b with 1.8 rate in [2^(b-.5), 2^(b+.5))
     */
    rn = ((uint32_t)rate * 18u / 10u) >> 16; /* samples in 1.8 s (18 rate < 2^31) */
    f->block_shift = 4;                      /* >= 16 samples (10 Hz: 18) */
    /* compare rn^2 against 2^(2b+1) to round log2 to the nearest integer (rn <= 1800) */
    while (rn * rn >= (1UL << (2 * f->block_shift + 1))) {
        f->block_shift++;
    }
    f->flags = (uint8_t)((s->mag_ref == QAHRS_THF_REF_LEARN ? F_LEARN : 0) |
                         (s->rest_bias ? F_BIAS : 0) | (s->mag_rejection ? F_REJECT : 0));
    return QAHRS_OK;
}

/* ---------------------------------------------------------------- start-up */

/* Q16.16 rad/s -> Q8.24, saturated at +-(2^30 - 2^22) (+-63.75 rad/s: 2 g24 - bias fits) */
THF_SMALL static int32_t g24_of(int32_t g)
{
    if (g >= (1L << 22) - (1L << 14)) {
        return ONE - (1L << 22);
    }
    if (g <= -((1L << 22) - (1L << 14))) {
        return -(ONE - (1L << 22));
    }
    return (int32_t)((uint32_t)g << 8);
}

THF_COLD static void start_tilt(qahrs_thf_t *f, const qahrs_vec3_t *gyro, const qahrs_vec3_t *accel,
                                const int32_t a[3])
{
    /* q = normalise([1 + u_z, u_y, -u_x, 0]) (halved) rotates the unit accelerometer u onto +z */
    qahrs_q30_t u[3];
    uint8_t i;
    f->glp[0] = g24_of(gyro->x);
    f->glp[1] = g24_of(gyro->y);
    f->glp[2] = g24_of(gyro->z);
    if (qahrs_vec3_unit_q30(accel, u) != QAHRS_OK) {
        return;
    }
    if (u[2] < -(ONE - (ONE >> 20))) {
        /* upside down: 180 deg about x */
        f->q.w = 0;
        f->q.x = ONE;
        f->q.y = f->q.z = 0;
    } else {
        f->q.w = (ONE >> 1) + (u[2] >> 1);
        f->q.x = u[1] >> 1;
        f->q.y = -(u[0] >> 1);
        f->q.z = 0;
        qahrs_quat_normalize(&f->q);
    }
    for (i = 0; i < 3; i++) {
        f->alp[i] = a[i];
    }
    f->flags |= F_STARTED;
}

/* choose the field scale from the first sample: largest component into [2^27, 2^28) Q3.29,
 * i.e. [1/4, 1/2): the norm is then below 0.87; components saturate at +-2, 4 to 8 times the
 * first sample's largest one, and the Q2.14 copies of the disturbance test keep 13-15 bits */
THF_COLD static void start_mag_scale(qahrs_thf_t *f, const qahrs_vec3_t *mag)
{
    int32_t c[3] = {mag->x, mag->y, mag->z}, mx = 0;
    int8_t l = 0;
    uint8_t i;
    for (i = 0; i < 3; i++) {
        int32_t v = c[i] < 0 ? -(c[i] + 1) : c[i];
        mx = v > mx ? v : mx;
    }
    while ((mx >> l) > 1) {
        l++;
    }
    f->mag_shift = (int8_t)(27 - l);
}

/* Q3.29 -> Q2.14, saturated at +-2 (tests on the high word only) */
THF_SMALL static int16_t q14_of(int32_t v)
{
    int16_t h = (int16_t)((uint32_t)v >> 16);
    return h >= 0x4000 ? 32767 : (h < -0x4000 ? -32768 : SHR16(v, 15));
}

/* first magnetometer sample: field scale, heading (horizontal field along +x), reference field */
THF_COLD static void start_heading(qahrs_thf_t *f, const qahrs_vec3_t *mag)
{
    qahrs_vec3_t e;
    qahrs_q30_t u[3];
    qahrs_quat_t qh;
    int32_t hx, hy, hq, v;
    start_mag_scale(f, mag);
    qahrs_quat_rotate(&f->q, mag, &e); /* earth-frame field in the input's precision */
    v = shl_sat(e.z, f->mag_shift, ONE);
    e.z = 0;
    if (qahrs_vec3_unit_q30(&e, u) != QAHRS_OK) {
        return; /* field vertical: no heading information yet */
    }
    hx = shl_sat(e.x, f->mag_shift, ONE);
    hy = shl_sat(e.y, f->mag_shift, ONE);
    hq = qahrs_mul_q30(hx, u[0]) + qahrs_mul_q30(hy, u[1]); /* |horizontal field|, Q3.29 */
    /* rotate by -psi about z: q_h = [cos psi/2, 0, 0, -sin psi/2], i.e. normalise
     * [1 + cos, 0, 0, -sin] (cos >= 0) or [sin, 0, 0, cos - 1] (halved: 1 + cos may reach 2) */
    qh.x = qh.y = 0;
    if (u[0] >= 0) {
        qh.w = (ONE >> 1) + (u[0] >> 1);
        qh.z = -(u[1] >> 1);
    } else {
        qh.w = u[1] >> 1;
        qh.z = (u[0] >> 1) - (ONE >> 1);
    }
    qahrs_quat_normalize(&qh);
    qahrs_quat_mul(&qh, &f->q, &f->q);
    f->flags |= F_MAG;
    f->ref_h = hq;
    f->ref_v = v;
    f->cand_h = f->cur_h = q14_of(hq);
    f->cand_v = f->cur_v = q14_of(v);
    f->cand_count = 1;
    if (!(f->flags & F_LEARN)) {
        f->flags |= F_HAS_REF;
        f->und_count = f->und_n; /* a trusted reference: undisturbed from the start */
    }
}

/* ---------------------------------------------------------------- update helpers */

/* deviation >> 8 to int16, saturated at -16384 .. 16383 (so three squares fit); the range test
 * on the high word */
THF_SMALL static int16_t dev16(int32_t d)
{
    int16_t h = (int16_t)((uint32_t)d >> 16);
    return h >= 0x40 ? 16383 : (h < -0x40 ? -16384 : (int16_t)(d >> 8));
}

/* field (Q16.16, any unit) -> scaled Q2.14: v * 2^s, rounded, saturated at +-32767. For the
 * usual -16 <= s < 0: round(v / 2^-s) = vh c + (vl c + 2^15) / 2^16 (floor) with c = 2^(16 + s),
 * two 16 x 16 products instead of a variable shift. */
#if THF_COMPACT
/* compact form: the shifts only (the products below give the same round half up of v / 2^-s;
 * for s >= 0, shl_sat with the limit 32767 is the same saturated shift) */
static void mag_q14(const qahrs_vec3_t *mag, int8_t s, int16_t o[3])
{
    const int32_t in[3] = {mag->x, mag->y, mag->z};
    uint8_t i;
    for (i = 0; i < 3; i++) {
        int32_t x = in[i];
        if (s < 0) {
            x = sar_var(x, (uint8_t)(-s - 1));
            x = sat16((x >> 1) + (x & 1)); /* rounded half up, no overflow */
        } else {
            x = shl_sat(x, s, 32767L);
        }
        o[i] = (int16_t)x;
    }
}
#else
THF_NOINLINE static void mag_q14(const qahrs_vec3_t *mag, int8_t s, int16_t o[3])
{
    const int32_t in[3] = {mag->x, mag->y, mag->z};
    uint8_t i;
    if (s < 0 && s >= -16) {
        uint16_t c = (uint16_t)(1u << (uint8_t)(16 + s)); /* 2^(16 + s) <= 2^15 */
        for (i = 0; i < 3; i++) {
            int32_t x = in[i];
            int32_t r = qahrs_mul16su((int16_t)((uint32_t)x >> 16), c) +
                        (int32_t)((qahrs_mul16u((uint16_t)x, c) + 0x8000UL) >> 16);
            o[i] = sat16(r);
        }
        return;
    }
    for (i = 0; i < 3; i++) {
        int32_t x = in[i];
        if (s < 0) {
            x = sar_var(x, (uint8_t)(-s - 1));
            x = (x >> 1) + (x & 1); /* rounded half up, no overflow */
            o[i] = sat16(x);
        } else {
            int32_t l = 32767L >> s;
            o[i] = x > l ? 32767 : (x < -l ? -32767 : (int16_t)shl_var((uint32_t)x, (uint8_t)s));
        }
    }
}
#endif

/* q (Q2.30, |q_i| <= 1) -> Q1.15, floor; +1.0 saturates to 32767 */
THF_NOINLINE static void quat15(const int32_t q[4], int16_t o[4])
{
    uint8_t i;
    for (i = 0; i < 4; i++) {
        int32_t v = q[i];
        int16_t h = (int16_t)((uint32_t)v >> 16);
        o[i] = h >= 0x4000 ? 32767 : (h < -0x4000 ? -32768 : SHR16(v, 15));
    }
}

#if THF_COMPACT
/*
 * Quaternion increments with q in Q1.15 for the products (relative error < 3e-5 of the
 * increment), compact form: q[i] += sum_j -+ v[j] q15[i ^ (j + 1)], the sign of term (i, j) being
 * bit 3 i + j of neg. q (x) [0, h] (gyro step, body frame) and [0, p] (x) q (earth-frame
 * correction) differ only in the signs of the cross-product terms.
 */
#define QINC_BODY_NEG 0x317u  /* q0: -h0 q1 - h1 q2 - h2 q3; q1: -h1 q3; q2: -h2 q1; q3: -h0 q2 */
#define QINC_EARTH_NEG 0x467u /* q0: -p0 q1 - p1 q2 - p2 q3; q1: -p2 q2; q2: -p0 q3; q3: -p1 q1 */
static void qinc_mask(int32_t q[4], const int16_t q15[4], const int32_t v[3], uint16_t neg)
{
    uint8_t i, j;
    for (i = 0; i < 4; i++) {
        int32_t d = 0;
        for (j = 0; j < 3; j++) {
            int32_t t = qahrs_mul_q15x32(v[j], q15[i ^ (j + 1u)]);
            d = (neg & 1u) ? d - t : d + t;
            neg >>= 1;
        }
        q[i] += d;
    }
}
#define qinc_body(q, q15, h) qinc_mask((q), (q15), (h), QINC_BODY_NEG)
#define qinc(q, q15, p)      qinc_mask((q), (q15), (p), QINC_EARTH_NEG)
#else
/*
 * Quaternion increments with q in Q1.15 for the products (relative error < 3e-5 of the
 * increment). q += q (x) [0, h]: the gyro step (body frame), all three components present.
 */
THF_NOINLINE static void qinc_body(int32_t q[4], const int16_t q15[4], const int32_t h[3])
{
    q[0] -= qahrs_mul_q15x32(h[0], q15[1]) + qahrs_mul_q15x32(h[1], q15[2]) +
            qahrs_mul_q15x32(h[2], q15[3]);
    q[1] += qahrs_mul_q15x32(h[0], q15[0]) - qahrs_mul_q15x32(h[1], q15[3]) +
            qahrs_mul_q15x32(h[2], q15[2]);
    q[2] += qahrs_mul_q15x32(h[1], q15[0]) - qahrs_mul_q15x32(h[2], q15[1]) +
            qahrs_mul_q15x32(h[0], q15[3]);
    q[3] += qahrs_mul_q15x32(h[2], q15[0]) - qahrs_mul_q15x32(h[0], q15[2]) +
            qahrs_mul_q15x32(h[1], q15[1]);
}

/* q += [0, p] (x) q: earth-frame small rotation by 2p; zero components of p cost nothing */
THF_NOINLINE static void qinc(int32_t q[4], const int16_t q15[4], const int32_t p[3])
{
    int32_t dw = 0, dx = 0, dy = 0, dz = 0, t;
    /* [-p.q_v, p q_w + p x q_v] */
    if ((t = p[0]) != 0) {
        dw -= qahrs_mul_q15x32(t, q15[1]);
        dx += qahrs_mul_q15x32(t, q15[0]);
        dy -= qahrs_mul_q15x32(t, q15[3]);
        dz += qahrs_mul_q15x32(t, q15[2]);
    }
    if ((t = p[1]) != 0) {
        dw -= qahrs_mul_q15x32(t, q15[2]);
        dx += qahrs_mul_q15x32(t, q15[3]);
        dy += qahrs_mul_q15x32(t, q15[0]);
        dz -= qahrs_mul_q15x32(t, q15[1]);
    }
    if ((t = p[2]) != 0) {
        dw -= qahrs_mul_q15x32(t, q15[3]);
        dx -= qahrs_mul_q15x32(t, q15[2]);
        dy += qahrs_mul_q15x32(t, q15[1]);
        dz += qahrs_mul_q15x32(t, q15[0]);
    }
    q[0] += dw;
    q[1] += dx;
    q[2] += dy;
    q[3] += dz;
}
#endif

/* q * (3 - |q|^2) / 2: one Newton step towards |q| = 1 (q is always close to unit here).
 * |q|^2 from 16-bit halves: q = hi 2^16 + lo, q^2 / 2^30 = 4 hi^2 + hi (lo/2) / 2^12 (+ < 4 LSB);
 * the cross sum is taken to 2^-26 (its high word times 16): |q| settles within 2e-8 of 1 */
#if THF_COMPACT
static void renorm(int32_t q[4])
{
    int32_t sq = 0, cross = 0, e;
    uint8_t i;
    for (i = 0; i < 4; i++) {
        int32_t v = q[i];
        int16_t h = (int16_t)((uint32_t)v >> 16);
        sq += qahrs_mul16(h, h);
        cross += qahrs_mul16(h, (int16_t)((uint16_t)v >> 1));
    }
    e = (ONE - sq * 4 - (int32_t)((uint32_t)(int32_t)(int16_t)((uint32_t)cross >> 16) << 4)) >> 1;
    for (i = 0; i < 4; i++) {
        int32_t v = q[i];
        if ((uint32_t)(e + 0x2000L) < 0x4000UL) {
            v += qahrs_mul16((int16_t)((uint32_t)v >> 16), (int16_t)((uint16_t)e << 2)) >> 16;
        } else {
            v += qahrs_mul_q30(v, e);
        }
        q[i] = v;
    }
}
#else
THF_NOINLINE static void renorm(int32_t q[4])
{
    int16_t h0 = (int16_t)((uint32_t)q[0] >> 16), h1 = (int16_t)((uint32_t)q[1] >> 16);
    int16_t h2 = (int16_t)((uint32_t)q[2] >> 16), h3 = (int16_t)((uint32_t)q[3] >> 16);
    int32_t sq =
        qahrs_mul16(h0, h0) + qahrs_mul16(h1, h1) + qahrs_mul16(h2, h2) + qahrs_mul16(h3, h3);
    int32_t cross = qahrs_mul16(h0, (int16_t)((uint16_t)q[0] >> 1)) +
                    qahrs_mul16(h1, (int16_t)((uint16_t)q[1] >> 1)) +
                    qahrs_mul16(h2, (int16_t)((uint16_t)q[2] >> 1)) +
                    qahrs_mul16(h3, (int16_t)((uint16_t)q[3] >> 1));
    int16_t ch = (int16_t)((uint32_t)cross >> 16);
    /* (1 - |q|^2) / 2 in Q2.30 */
    int32_t e = (ONE - sq * 4 - (int32_t)((uint32_t)(int32_t)ch << 4)) >> 1;
    if ((uint32_t)(e + 0x2000L) < 0x4000UL) {
        /* -2^13 <= e < 2^13: q_i e / 2^30 ~= (q_i in Q2.14) (4 e) / 2^16 (within 1 LSB) */
        int16_t e4 = (int16_t)((uint16_t)e << 2);
        q[0] += qahrs_mul16(h0, e4) >> 16;
        q[1] += qahrs_mul16(h1, e4) >> 16;
        q[2] += qahrs_mul16(h2, e4) >> 16;
        q[3] += qahrs_mul16(h3, e4) >> 16;
    } else {
        q[0] += qahrs_mul_q30(q[0], e);
        q[1] += qahrs_mul_q30(q[1], e);
        q[2] += qahrs_mul_q30(q[2], e);
        q[3] += qahrs_mul_q30(q[3], e);
    }
}
#endif

/* 1 - 2 s in Q1.15 (floor) for s = sum of two squares in Q2.30, 0 <= s < 1 (+1.0 saturates to
 * 32767); 16-bit arithmetic on the high word */
THF_SMALL static int16_t diag15(int32_t s)
{
    uint16_t d = (uint16_t)SHR16(s + 0x3FFFL, 14); /* 2 s in Q1.15, ceil: floor of 1 - 2 s */
    if (d == 0) { /* s = 0: +1.0 saturates; s within 2^-16 of 1: ceil wrapped, -1.0 */
        return (int16_t)((uint32_t)s >> 16) == 0 ? 32767 : -32768;
    }
    return (int16_t)(uint16_t)(0x8000u - d);
}

/* 2 v in Q1.15 (floor) for a Q2.30 v in [-1/2, 1/2], saturated (the floored Q1.15 factors may
 * step a few LSB past 1/2) */
THF_SMALL static int16_t off15(int32_t v)
{
    int16_t h = (int16_t)((uint32_t)v >> 16);
    return h >= 0x2000 ? 32767 : (h < -0x2000 ? -32768 : SHR16(v, 14));
}

/* rotation matrix (sensor to earth) from q in Q1.15; entries Q1.15 (+1.0 saturates to 32767) */
#if THF_COMPACT
/* compact form, the same sums: r_ii = 1 - 2 (v_a^2 + v_c^2) over the two other axes a < c;
 * r_ij = 2 (v_i v_j -+ w v_k), k the third axis, minus where j follows i cyclically (xy - wz,
 * yz - wx, zx - wy). Indices into q (w, x, y, z); products through one call site each. */
THF_NOINLINE static int32_t qq(const int16_t q[4], uint8_t a, uint8_t b)
{
    return qahrs_mul16(q[a], q[b]);
}

static void rot_matrix15(const int16_t q[4], int16_t r[9])
{
    uint8_t i, j;
    for (i = 1; i <= 3; i++) {
        for (j = 1; j <= 3; j++) {
            uint8_t a = i, b = j, c = 0, d = (uint8_t)(6 - i - j);
            int32_t e, t;
            if (i == j) {
                a = b = (uint8_t)(i == 1 ? 2 : 1);
                c = d = (uint8_t)(i == 3 ? 2 : 3);
            }
            e = qq(q, a, b);
            t = qq(q, c, d);
            if (i == j) {
                *r++ = diag15(e + t);
            } else {
                *r++ = off15((uint8_t)(j - i) == 1u || (uint8_t)(i - j) == 2u ? e - t : e + t);
            }
        }
    }
}
#else
THF_NOINLINE static void rot_matrix15(const int16_t q[4], int16_t r[9])
{
    const int16_t w = q[0], x = q[1], y = q[2], z = q[3];
    int32_t xx = qahrs_mul16(x, x), yy = qahrs_mul16(y, y), zz = qahrs_mul16(z, z);
    int32_t xy = qahrs_mul16(x, y), xz = qahrs_mul16(x, z), yz = qahrs_mul16(y, z);
    int32_t wx = qahrs_mul16(w, x), wy = qahrs_mul16(w, y), wz = qahrs_mul16(w, z);
    /* products are Q2.30; |q| <= 1 keeps every sum of two squares below 1 and |xy - wz| etc.
     * within 1/2 */
    r[0] = diag15(yy + zz);
    r[1] = off15(xy - wz);
    r[2] = off15(xz + wy);
    r[3] = off15(xy + wz);
    r[4] = diag15(xx + zz);
    r[5] = off15(yz - wx);
    r[6] = off15(xz - wy);
    r[7] = off15(yz + wx);
    r[8] = diag15(xx + yy);
}
#endif

/* first-order low-pass steps y += k (x - y): Q1.15 gain, and Q2.30 gain with 24-bit operands */
THF_SMALL static void lp15(int32_t *y, int32_t x, int16_t k)
{
    *y += qahrs_mul_q15x32(x - *y, k);
}

THF_SMALL static void lp24(int32_t *y, int32_t x, int32_t k)
{
    *y += qahrs_mul_q30_24(k, x - *y);
}

/* 1. rest detection and gyro bias; returns nothing, updates f; w = bias-corrected rate Q7.25 */
THF_NOINLINE static void rest_and_bias(qahrs_thf_t *f, const qahrs_vec3_t *gyro, const int32_t a[3],
                                       int32_t w[3])
{
    const int32_t gr[3] = {gyro->x, gyro->y, gyro->z};
    int16_t kr = f->k_rest;                      /* Q1.15 */
    uint16_t rest_n = (uint16_t)(f->und_n * 3u); /* 1.5 s */
    int32_t dg = 0, da = 0;
    uint8_t still = (f->flags & F_BIAS) != 0, i;
    for (i = 0; i < 3; i++) {
        int32_t g24 = g24_of(gr[i]);
        int16_t d;
        lp15(&f->glp[i], g24, kr);
        lp15(&f->alp[i], a[i], kr);
        d = dev16(g24 - f->glp[i]); /* Q.16 rad/s, +-0.25 */
        dg += qahrs_mul16(d, d);
        d = dev16(a[i] - f->alp[i]); /* Q.18 g, +-0.0625 */
        da += qahrs_mul16(d, d);
        if (gr[i] > REST_MAX_RATE || gr[i] < -REST_MAX_RATE) {
            still = 0;
        }
        /* Q7.25: 2 * (Q8.24, saturated at +-64 rad/s) - bias * 2^8 */
        w[i] = 2 * g24 - (int32_t)((uint32_t)(int32_t)f->bias[i] << 8);
    }
    if (dg >= REST_TH_GYRO2 || da >= REST_TH_ACC2) {
        still = 0;
    }
    if (!still) {
        f->rest_count = 0;
        f->bsum[0] = f->bsum[1] = f->bsum[2] = 0;
        f->flags &= (uint8_t)~F_REST;
    } else if (++f->rest_count >= rest_n) {
        uint16_t nb = (uint16_t)(1U << f->block_shift);
        f->flags |= F_REST;
        for (i = 0; i < 3; i++) {
            f->bsum[i] += gr[i];
        }
        if ((uint16_t)(f->rest_count - rest_n + 1) == nb) {
            /* block mean, Q16.16 -> rad/s * 2^17, rounded */
            uint8_t sh = (uint8_t)(f->block_shift - 1); /* block_shift >= 4 */
            for (i = 0; i < 3; i++) {
                int32_t b = (f->bsum[i] + ((int32_t)1 << (sh - 1))) >> sh;
                f->bias[i] = (int16_t)sat32(b, BIAS_CLIP);
                f->bsum[i] = 0;
            }
            f->rest_count = (uint16_t)(f->rest_count - nb);
        }
    }
}

/* y + k (x - y), Q1.15 gain, rounded, saturated */
static int16_t smooth16(int16_t y, int16_t x, int16_t k)
{
    /* 0 <= k < 1 keeps y + k d between y and x: no saturation after the sum */
    int16_t d = sat16((int32_t)x - y);
    return (int16_t)(y + SHR16(qahrs_mul16(d, k) + (1L << 14), 15));
}

/* 4. magnetic disturbance test; returns the heading gain to use (0 = no correction) */
THF_NOINLINE static int32_t mag_gain(qahrs_thf_t *f, int32_t hq, int32_t v, const int32_t w[3])
{
    const uint16_t und_n = f->und_n;
    int32_t k = f->k_mag;
    int16_t h16, v16;
    uint8_t i;
    if (!(f->flags & F_REJECT)) {
        return k;
    }
    /* the tests use the field smoothed with tau 0.05 s (Q2.14) */
    f->cur_h = smooth16(f->cur_h, q14_of(hq), f->k_cur);
    f->cur_v = smooth16(f->cur_v, q14_of(v), f->k_cur);
    h16 = f->cur_h;
    v16 = f->cur_v;
    hq = (int32_t)((uint32_t)(int32_t)h16 << 15); /* smoothed, back in Q3.29 */
    v = (int32_t)((uint32_t)(int32_t)v16 << 15);
    /* consistent with the reference for 0.5 s in a row: undisturbed (VQF's minimum undisturbed
     * time); until then still treated as disturbed */
    if ((f->flags & F_HAS_REF) && consistent(h16, v16, q14_of(f->ref_h), q14_of(f->ref_v))) {
        if (f->und_count < und_n) {
            f->und_count++;
        }
    } else {
        f->und_count = 0;
    }
    if (f->und_count >= und_n) {
        f->flags &= (uint8_t)~F_DIST;
        f->reject_count = f->reject_count > 2 ? (uint16_t)(f->reject_count - 2) : 0;
        lp24(&f->ref_h, hq, f->k_ref);
        lp24(&f->ref_v, v, f->k_ref);
        f->cand_count = 0;
        return k;
    }
    f->flags |= F_DIST;
    if (!(f->flags & F_HAS_REF)) {
        k = 0;
    } else if (f->reject_count < (uint16_t)(und_n * 120u)) { /* 60 s */
        f->reject_count++;
        k = 0;
    } else {
        k >>= 1;
    }
    if (f->cand_count > 0 && consistent(h16, v16, f->cand_h, f->cand_v)) {
        uint32_t wn = 0; /* up to 3 * 32767^2: unsigned */
        for (i = 0; i < 3; i++) {
            int16_t wi = sat16(w[i] >> 16); /* Q.9 */
            wn += (uint32_t)qahrs_mul16(wi, wi);
        }
        if ((!(f->flags & F_HAS_REF) || wn > NEW_MIN_GYRO2) && f->cand_count < 0xFFFFu) {
            f->cand_count++;
        }
    } else {
        f->cand_h = h16;
        f->cand_v = v16;
        f->cand_count = 1;
    }
    if (f->cand_count >= (uint16_t)(und_n * ((f->flags & F_HAS_REF) ? 40u : 10u))) {
        f->ref_h = hq;
        f->ref_v = v;
        f->flags = (uint8_t)((f->flags | F_HAS_REF) & ~F_DIST);
        f->reject_count = 0;
        f->cand_count = 0;
        f->und_count = und_n;
        k = f->k_mag;
    }
    return k;
}

/* ---------------------------------------------------------------- update */

void qahrs_thf_update(qahrs_thf_t *f, const qahrs_vec3_t *gyro, const qahrs_vec3_t *accel,
                      const qahrs_vec3_t *mag)
{
    const int32_t ain[3] = {accel->x, accel->y, accel->z};
    int32_t a[3], w[3], q[4], p[3];
    int16_t q15[4], r[9];
    uint8_t have_acc = ain[0] != 0 || ain[1] != 0 || ain[2] != 0;
    uint8_t have_mag = mag && (mag->x != 0 || mag->y != 0 || mag->z != 0);
    uint8_t started = f->flags & F_STARTED;
    uint8_t i;

    /* accelerometer in Q6.26 g, saturated at +-16 g */
#if THF_COMPACT
    for (i = 0; i < 3; i++) {
        int32_t x = shl_sat(ain[i], f->acc_shift, 0x3FFFFFFFL);
        a[i] = f->acc_r != ONE ? sat32(qahrs_mul_q30(x, f->acc_r), ONE) : x;
    }
#else
    shl_sat3(ain, f->acc_shift, 0x3FFFFFFFL, a);
    if (f->acc_r != ONE) { /* accel_one_g a power of two (1 g, counts at +-2 g...): no product */
        for (i = 0; i < 3; i++) {
            a[i] = sat32(qahrs_mul_q30(a[i], f->acc_r), ONE);
        }
    }
#endif
    if (!started) {
        if (!have_acc) {
            return;
        }
        /* the first sample sets the attitude and the low-passes; its rate belongs to the
         * interval before that attitude, so it is not integrated */
        start_tilt(f, gyro, accel, a);
    }
    if (have_mag && !(f->flags & F_MAG)) { /* first field (first sample or after 6-axis ones) */
        start_heading(f, mag);
    }
    if (!started) {
        return;
    }

    /* 1. rest detection and gyro bias */
    rest_and_bias(f, gyro, a, w);

#if THF_COMPACT
    memcpy(q, &f->q, sizeof q);
#else
    q[0] = f->q.w;
    q[1] = f->q.x;
    q[2] = f->q.y;
    q[3] = f->q.z;
#endif

    /* 2. strapdown integration: q = q (x) [1 - |h|^2/2, h (1 - |h|^2/6)], h = omega dt / 2 */
    quat15(q, q15);
    {
        int16_t h16[3], t;
        int32_t h2 = 0;
        for (i = 0; i < 3; i++) {
            p[i] = qahrs_mul_q30(w[i], f->half_dt); /* h, Q2.30 rad, |h| < 0.4 */
            h16[i] = SHR16(p[i], 15);
            h2 += qahrs_mul16(h16[i], h16[i]); /* |h|^2 Q2.30 */
        }
        t = SHR16(h2 + (1L << 14), 15); /* |h|^2 in Q1.15 (< 0.5) */
        if (t != 0) {
            /* the second- and third-order terms are small: 16-bit factors suffice (errors below
             * 2^-15 of |h|^2 / 2, i.e. < 1.3e-6 rad per step at 0.29 rad per step) */
            int16_t t6 = SHR16(qahrs_mul16(t, 5461), 15); /* |h|^2 / 6 */
            int16_t t2 = (int16_t)(t >> 1);               /* |h|^2 / 2 */
            for (i = 0; i < 3; i++) {
                p[i] -= qahrs_mul16(h16[i], t6);
            }
            for (i = 0; i < 4; i++) {
                q[i] -= qahrs_mul16(q15[i], t2);
            }
        }
        qinc_body(q, q15, p);
    }
    /* both vectors are rotated with the integrated q, before this step's corrections (which are
     * below 1e-3 rad); Q1.15 matrix: errors below 1e-4 rad in the rotated vectors */
    quat15(q, q15);
    rot_matrix15(q15, r);
    p[0] = p[1] = p[2] = 0; /* the correction: half rotation vector, earth frame, Q2.30 */

    /* 3. inclination */
    if (f->k_acc > 0 && have_acc) {
        int32_t ah[2], c0, c1, k = f->k_acc;
        for (i = 0; i < 2; i++) {
            const int16_t *ri = &r[3 * i];
            ah[i] = qahrs_mul_q15x32(a[0], ri[0]) + qahrs_mul_q15x32(a[1], ri[1]) +
                    qahrs_mul_q15x32(a[2], ri[2]);
            /* 24-bit operands (resolution 2^-18 g and 2^-22 in k) suffice for the low-pass */
            lp24(&f->s1[i], ah[i], k);
            lp24(&f->s2[i], f->s1[i], k);
        }
        c0 = qahrs_mul_q30_24(k, f->s2[0]); /* Q6.26 */
        c1 = qahrs_mul_q30_24(k, f->s2[1]);
        /* rotation vector phi = (c1, -c0, 0) rad; half of it in Q2.30 is (c1, -c0) * 8 */
        p[0] = c1 * 8;
        p[1] = -c0 * 8;
        /* the filter state lives in the earth frame: rotate it with the correction */
        f->s1[0] -= c0;
        f->s1[1] -= c1;
        f->s2[0] -= c0;
        f->s2[1] -= c1;
    }

    /* 4. heading */
    if (have_mag && f->k_mag > 0) {
        /* field scaled Q2.14 (13-15 bits kept), rotated to the earth frame: Q1.15 x Q2.14 sums
         * are scaled Q3.29 */
        int16_t m16[3];
        int32_t me[3], h2;
        int16_t mx16, my16;
        mag_q14(mag, (int8_t)(f->mag_shift - 15), m16);
        for (i = 0; i < 3; i++) {
            const int16_t *ri = &r[3 * i];
            me[i] = qahrs_mul16(ri[0], m16[0]) + qahrs_mul16(ri[1], m16[1]) +
                    qahrs_mul16(ri[2], m16[2]);
        }
        mx16 = q14_of(me[0]);
        my16 = q14_of(me[1]);                                   /* Q2.14 */
        /* Q4.28; both components at -32768 (a field saturated beyond -2 on both horizontal
         * axes) make 2^31: summed unsigned (no overflow), skipped like a zero field */
        h2 = (int32_t)((uint32_t)qahrs_mul16(mx16, mx16) + (uint32_t)qahrs_mul16(my16, my16));
        if (h2 > 0) {
            /* 1/h: M = h2 * 4^j in [2^30, 2^32); y = 2^15 / sqrt(M / 2^32) (3e-5) */
            uint32_t mm = (uint32_t)h2;
            int8_t sh = 0;
            int16_t y;
            int32_t hq, sn, k;
            while (mm < 0x40000000UL) {
                mm <<= 2;
                sh++;
            }
            y = (int16_t)(qahrs_rsqrt_mant_fast(mm) >> 1);
            /* P / h in P's format = mul_q15x32(P, y) * 2^(j - 1); h in Q3.29, sin in Q2.30 */
            hq = shift_signed(qahrs_mul_q15x32(h2, y), sh);
            sn = sat32(shift_signed(qahrs_mul_q15x32(me[1], y), sh), ONE);
            k = mag_gain(f, hq, me[2], w);
            if (k > 0) {
                /* about the earth vertical: pz = -k sin / 2 */
                p[2] = -(qahrs_mul_q30(k, sn) >> 1);
            }
        }
    }
    if (p[0] != 0 || p[1] != 0 || p[2] != 0) {
        qinc(q, q15, p);
    }

    /* 5. normalise */
    renorm(q);
#if THF_COMPACT
    memcpy(&f->q, q, sizeof q);
#else
    f->q.w = q[0];
    f->q.x = q[1];
    f->q.y = q[2];
    f->q.z = q[3];
#endif
}

/* ---------------------------------------------------------------- accessors */

int qahrs_thf_resting(const qahrs_thf_t *f)
{
    return (f->flags & F_REST) ? 1 : 0;
}

int qahrs_thf_mag_disturbed(const qahrs_thf_t *f)
{
    return (f->flags & F_DIST) ? 1 : 0;
}

void qahrs_thf_gyro_bias(const qahrs_thf_t *f, qahrs_vec3_t *b)
{
    /* 2^17 -> 2^16, rounded */
    b->x = ((int32_t)f->bias[0] + 1) >> 1;
    b->y = ((int32_t)f->bias[1] + 1) >> 1;
    b->z = ((int32_t)f->bias[2] + 1) >> 1;
}

THF_COLD int qahrs_thf_set_gyro_bias(qahrs_thf_t *f, const qahrs_vec3_t *b)
{
    int32_t c[3] = {b->x, b->y, b->z};
    int i;
    for (i = 0; i < 3; i++) {
        if (c[i] > (BIAS_CLIP >> 1) || c[i] < -(BIAS_CLIP >> 1)) {
            return QAHRS_ERR_RANGE;
        }
    }
    for (i = 0; i < 3; i++) {
        f->bias[i] = (int16_t)(c[i] * 2);
    }
    return QAHRS_OK;
}

THF_COLD int qahrs_thf_mag_reference(const qahrs_thf_t *f, qahrs_vec3_t *field)
{
    int8_t s = (int8_t)-f->mag_shift;
    if (!(f->flags & F_HAS_REF)) {
        return QAHRS_ERR_STATE;
    }
    /* scaled Q3.29 -> Q16.16 in the caller's unit: >> mag_shift (s in -27 .. 4) */
    field->x = shift_signed(f->ref_h, s);
    field->y = 0;
    field->z = shift_signed(f->ref_v, s);
    return QAHRS_OK;
}
