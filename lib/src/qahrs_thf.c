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
 *  field in the disturbance tests                      Q2.14 (int16), products Q4.28
 * Only init divides; update uses qahrs_fixed.h products, shifts and one qahrs_rsqrt_mant.
 */
#include "qahrs/qahrs_thf.h"

#include "qahrs/qahrs_error.h"
#include "qahrs/qahrs_fixed.h"
#include "qahrs/qahrs_vec.h"

/* Keep cold and repeated code out of line: the update is otherwise inlined into ~13 KB on AVR. */
#if defined(__GNUC__)
#define THF_NOINLINE __attribute__((noinline))
#else
#define THF_NOINLINE
#endif

/* flags */
#define F_STARTED  0x01u /* attitude initialised from the accelerometer */
#define F_MAG      0x02u /* field scale and heading initialised */
#define F_HAS_REF  0x04u /* a reference field exists */
#define F_REST     0x08u /* rest detected */
#define F_DIST     0x10u /* magnetic disturbance */
#define F_LEARN    0x20u /* learn the reference */
#define F_BIAS     0x40u /* rest bias estimation enabled */
#define F_REJECT   0x80u /* disturbance rejection enabled */

#define ONE QAHRS_Q30_ONE

/* (int16_t)(x >> n) for a constant n in 9..15 when the result fits 16 bits, written with 16-bit
 * shifts: 8-bit targets shift a 32-bit word one bit per step, 16-bit halves are cheap */
#define SHR16(x, n)                                                                              \
    ((int16_t)(uint16_t)((uint16_t)((uint16_t)((uint32_t)(x) >> 16) << (16 - (n))) |            \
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
#define NEW_MIN_GYRO2 31941L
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

static int32_t sat32(int32_t x, int32_t lim)
{
    return x > lim ? lim : (x < -lim ? -lim : x);
}

static int16_t sat16(int32_t x)
{
    return (int16_t)(x > 32767L ? 32767L : (x < -32767L ? -32767L : x));
}

/* x << s with saturation at +-lim (s >= 0), or arithmetic x >> -s */
THF_NOINLINE static int32_t shl_sat(int32_t x, int8_t s, int32_t lim)
{
    if (s < 0) {
        return sat32(x >> (-s), lim);
    }
    if (x > (lim >> s)) {
        return lim;
    }
    if (x < -(lim >> s)) {
        return -lim;
    }
    return (int32_t)((uint32_t)x << s);
}

/*
 * 1/sqrt(x) for x = X / 2^28 (Q4.28, X > 0). With M = X * 4^j in [2^30, 2^32) and
 * Y = qahrs_rsqrt_mant(M) = 2^30 / sqrt(M / 2^32), 1/sqrt(x) = Y / 2^30 * 2^(j - 2).
 * Returns Y and sets *sh = j - 1, so that for an operand P in any format F
 *   P / sqrt(x) in format F   = mul_q30(P, Y) * 2^(sh - 1)
 *   P / sqrt(x) in format F+1 = mul_q30(P, Y) * 2^sh       (e.g. Q3.29 in, Q2.30 out).
 */
static int32_t rsqrt_q28(int32_t x, int8_t *sh)
{
    uint32_t m = (uint32_t)x;
    int8_t j = 0;
    while (m < 0x40000000UL) {
        m <<= 2;
        j++;
    }
    *sh = (int8_t)(j - 1);
    return qahrs_rsqrt_mant(m);
}

static int32_t shift_signed(int32_t x, int8_t s)
{
    return s >= 0 ? (int32_t)((uint32_t)x << s) : x >> (-s);
}




/* q * (3 - |q|^2) / 2: one Newton step towards |q| = 1 (q is always close to unit here) */
static void renorm(qahrs_quat_t *q)
{
    int32_t n = qahrs_mul_q30(q->w, q->w) + qahrs_mul_q30(q->x, q->x) +
                qahrs_mul_q30(q->y, q->y) + qahrs_mul_q30(q->z, q->z);
    int32_t c = ONE + ((ONE - n) >> 1);
    q->w = qahrs_mul_q30(q->w, c);
    q->x = qahrs_mul_q30(q->x, c);
    q->y = qahrs_mul_q30(q->y, c);
    q->z = qahrs_mul_q30(q->z, c);
}

/* full normalisation of a quaternion of any length (start-up only) */
THF_NOINLINE static void normalize_full(qahrs_quat_t *q)
{
    /* bring the largest component near 1/2 first so that the squares cannot overflow */
    int32_t a[4] = {q->w, q->x, q->y, q->z}, mx = 0, n, y;
    int8_t sh;
    int i;
    for (i = 0; i < 4; i++) {
        int32_t v = a[i] < 0 ? -a[i] : a[i];
        mx = v > mx ? v : mx;
    }
    if (mx == 0) {
        return;
    }
    while (mx < (ONE >> 2)) {
        for (i = 0; i < 4; i++) {
            a[i] *= 2;
        }
        mx *= 2;
    }
    while (mx >= ONE) {
        for (i = 0; i < 4; i++) {
            a[i] >>= 1;
        }
        mx >>= 1;
    }
    /* n = |a|^2 in Q4.28 (|a| <= 2) */
    n = 0;
    for (i = 0; i < 4; i++) {
        n += qahrs_mul_q30(a[i], a[i]) >> 2;
    }
    y = rsqrt_q28(n, &sh);
    /* P * (1 / sqrt(n)) in P's format is mul_q30(P, y) * 2^(sh - 1) (see rsqrt_q28) */
    q->w = shift_signed(qahrs_mul_q30(a[0], y), (int8_t)(sh - 1));
    q->x = shift_signed(qahrs_mul_q30(a[1], y), (int8_t)(sh - 1));
    q->y = shift_signed(qahrs_mul_q30(a[2], y), (int8_t)(sh - 1));
    q->z = shift_signed(qahrs_mul_q30(a[3], y), (int8_t)(sh - 1));
    renorm(q);
}

/* out = q v q* with full-precision products (start-up only); v, out Q3.29 */
THF_NOINLINE static void rotate30(const qahrs_quat_t *q, const int32_t v[3], int32_t o[3])
{
    int32_t xx = qahrs_mul_q30(q->x, q->x), yy = qahrs_mul_q30(q->y, q->y);
    int32_t zz = qahrs_mul_q30(q->z, q->z), xy = qahrs_mul_q30(q->x, q->y);
    int32_t xz = qahrs_mul_q30(q->x, q->z), yz = qahrs_mul_q30(q->y, q->z);
    int32_t wx = qahrs_mul_q30(q->w, q->x), wy = qahrs_mul_q30(q->w, q->y);
    int32_t wz = qahrs_mul_q30(q->w, q->z);
    int32_t r[9];
    uint8_t i;
    r[0] = ONE - (yy + zz) - (yy + zz);
    r[1] = (xy - wz) * 2;
    r[2] = (xz + wy) * 2;
    r[3] = (xy + wz) * 2;
    r[4] = ONE - (xx + zz) - (xx + zz);
    r[5] = (yz - wx) * 2;
    r[6] = (xz - wy) * 2;
    r[7] = (yz + wx) * 2;
    r[8] = ONE - (xx + yy) - (xx + yy);
    for (i = 0; i < 3; i++) {
        o[i] = qahrs_mul_q30(r[3 * i], v[0]) + qahrs_mul_q30(r[3 * i + 1], v[1]) +
               qahrs_mul_q30(r[3 * i + 2], v[2]);
    }
}

/* product a (x) b into out (start-up only) */
THF_NOINLINE static void qmul(const qahrs_quat_t *a, const qahrs_quat_t *b, qahrs_quat_t *o)
{
    qahrs_quat_t r;
    r.w = qahrs_mul_q30(a->w, b->w) - qahrs_mul_q30(a->x, b->x) - qahrs_mul_q30(a->y, b->y) -
          qahrs_mul_q30(a->z, b->z);
    r.x = qahrs_mul_q30(a->w, b->x) + qahrs_mul_q30(a->x, b->w) + qahrs_mul_q30(a->y, b->z) -
          qahrs_mul_q30(a->z, b->y);
    r.y = qahrs_mul_q30(a->w, b->y) - qahrs_mul_q30(a->x, b->z) + qahrs_mul_q30(a->y, b->w) +
          qahrs_mul_q30(a->z, b->x);
    r.z = qahrs_mul_q30(a->w, b->z) + qahrs_mul_q30(a->x, b->y) - qahrs_mul_q30(a->y, b->x) +
          qahrs_mul_q30(a->z, b->w);
    *o = r;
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
    c2 = qahrs_mul_q30(cross, cross);
    d2 = qahrs_mul_q30(dot, dot);
    return c2 < qahrs_mul_q15x32(d2, TAN2_DIP_Q15);
}

/* ---------------------------------------------------------------- init */

/* k = 1 - exp(-x) for x = 1/(rate * tau) (rate, tau Q16.16), Q2.30. Init only. */
THF_NOINLINE static int32_t gain(fix16_t rate, fix16_t tau)
{
    uint64_t rt = (uint64_t)(uint32_t)rate * (uint32_t)tau; /* Q32.32 */
    int64_t x, e, t, k;
    int m = 0, i;
    if (tau <= 0) {
        return 0;
    }
    x = (int64_t)(((uint64_t)1 << 62) / rt); /* Q30 */
    /* range reduction: exp(-x) = exp(-x / 2^m)^(2^m) with x / 2^m <= 1/8 */
    while (x > ((int64_t)1 << 27)) {
        x >>= 1;
        m++;
    }
    /* 1 - exp(-x) = x - x^2/2 + x^3/6 - x^4/24 + x^5/120 (x <= 1/8: error < 3e-9) */
    k = 0;
    t = x;
    for (i = 1; i <= 5; i++) {
        k += (i & 1) ? t : -t;
        t = (t * x) >> 30;
        t /= i + 1;
    }
    if (m > 0) {
        e = ((int64_t)1 << 30) - k;
        for (i = 0; i < m; i++) {
            e = (e * e) >> 30;
        }
        k = ((int64_t)1 << 30) - e;
    }
    return (int32_t)k;
}

int qahrs_thf_init(qahrs_thf_t *f, const qahrs_thf_settings_t *s)
{
    fix16_t rate;
    uint32_t g, rn;
    int32_t half_dt;
    int8_t p;
    int i;
    if (!f || !s) {
        return QAHRS_ERR_INVAL;
    }
    rate = s->sample_rate_hz;
    if (rate < (10L << 16) || rate > (1000L << 16) || s->accel_one_g < (1L << 11) ||
        s->tau_acc_s < 0 || s->tau_mag_s < 0 || s->mag_ref > QAHRS_THF_REF_LEARN) {
        return QAHRS_ERR_INVAL;
    }
    /* a time constant shorter than two samples is not meaningful */
    if ((s->tau_acc_s > 0 && (int64_t)s->tau_acc_s * rate < ((int64_t)2 << 32)) ||
        (s->tau_mag_s > 0 && (int64_t)s->tau_mag_s * rate < ((int64_t)2 << 32))) {
        return QAHRS_ERR_INVAL;
    }
    for (i = 0; i < 3; i++) {
        f->glp[i] = f->alp[i] = f->bsum[i] = 0;
        f->bias[i] = 0;
    }
    f->q.w = ONE;
    f->q.x = f->q.y = f->q.z = 0;
    f->s1[0] = f->s1[1] = f->s2[0] = f->s2[1] = 0;
    f->ref_h = f->ref_v = 0;
    f->cand_h = f->cand_v = 0;
    f->k_rest = (gain(rate, (fix16_t)(1L << 15)) + (1L << 14)) >> 15; /* 0.5 s, Q1.15 */
    f->k_acc = gain(rate, s->tau_acc_s);
    f->k_mag = gain(rate, s->tau_mag_s);
    f->k_ref = gain(rate, (fix16_t)(20L << 16));
    /* dt / 2 * 2^35 = 2^34 / rate = 2^50 / rate_raw */
    half_dt = (int32_t)(((uint64_t)1 << 50) / (uint32_t)rate);
    f->half_dt = half_dt;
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
    f->rest_n = (uint16_t)(((uint32_t)rate * 3 + (1UL << 16)) >> 17);     /* 1.5 s */
    f->reject_n = (uint16_t)(((uint32_t)(rate >> 4) * 60 + (1UL << 11)) >> 12); /* 60 s */
    f->new_n = (uint16_t)(((uint32_t)(rate >> 4) * 20 + (1UL << 11)) >> 12);    /* 20 s */
    /* block: the power of two nearest (in log) to 1.8 s: 2^b with 1.8 rate in [2^(b-.5), 2^(b+.5)) */
    rn = (uint32_t)(((uint64_t)(uint32_t)rate * 18 / 10) >> 16); /* samples in 1.8 s */
    f->block_shift = 4; /* >= 16 samples (10 Hz: 18) */
    /* compare rn^2 against 2^(2b+1) to round log2 to the nearest integer */
    while ((uint64_t)rn * rn >= ((uint64_t)1 << (2 * f->block_shift + 1))) {
        f->block_shift++;
    }
    f->rest_count = f->reject_count = f->cand_count = 0;
    f->mag_shift = 0;
    f->flags = 0;
    if (s->mag_ref == QAHRS_THF_REF_LEARN) {
        f->flags |= F_LEARN;
    }
    if (s->rest_bias) {
        f->flags |= F_BIAS;
    }
    if (s->mag_rejection) {
        f->flags |= F_REJECT;
    }
    return QAHRS_OK;
}

/* ---------------------------------------------------------------- start-up */

THF_NOINLINE static void start_tilt(qahrs_thf_t *f, const int32_t a[3])
{
    /* q = normalise([|a| + a_z, a_y, -a_x, 0]) rotates a onto +z; |a| via rsqrt */
    int32_t n2, y, an;
    int8_t sh;
    int32_t b[3];
    int i;
    for (i = 0; i < 3; i++) {
        b[i] = a[i] >> 2; /* <= 2^28: small enough to square as Q2.30 numbers */
    }
    /* treat b as Q2.30 numbers (scale irrelevant): |b|^2 in Q4.28 */
    n2 = (qahrs_mul_q30(b[0], b[0]) >> 2) + (qahrs_mul_q30(b[1], b[1]) >> 2) +
         (qahrs_mul_q30(b[2], b[2]) >> 2);
    if (n2 <= 0) {
        return;
    }
    y = rsqrt_q28(n2, &sh);
    an = shift_signed(qahrs_mul_q30(n2, y), sh); /* |b| in Q3.29 */
    an *= 2;                                      /* Q2.30 */
    if (an + b[2] < (an >> 20)) {
        /* upside down: 180 deg about x */
        f->q.w = 0;
        f->q.x = ONE;
        f->q.y = f->q.z = 0;
    } else {
        f->q.w = an + b[2];
        f->q.x = b[1];
        f->q.y = -b[0];
        f->q.z = 0;
        normalize_full(&f->q);
    }
    for (i = 0; i < 3; i++) {
        f->alp[i] = a[i];
    }
    f->flags |= F_STARTED;
}

/* choose the field scale from the first sample: largest component into [2^27, 2^28) Q3.29,
 * i.e. [1/4, 1/2): the norm is then below 0.87; components saturate at +-2, 4 to 8 times the
 * first sample's largest one, and the Q2.14 copies of the disturbance test keep 13-15 bits */
THF_NOINLINE static void start_mag_scale(qahrs_thf_t *f, const qahrs_vec3_t *mag)
{
    int32_t c[3] = {mag->x, mag->y, mag->z}, mx = 0;
    int8_t l = 0;
    int i;
    for (i = 0; i < 3; i++) {
        int32_t v = c[i] < 0 ? -(c[i] + 1) : c[i];
        mx = v > mx ? v : mx;
    }
    while ((mx >> l) > 1) {
        l++;
    }
    f->mag_shift = (int8_t)(27 - l);
}

/* ---------------------------------------------------------------- update */

/* q to Q1.15 (floor; |q_i| <= 1 so only +1.0 itself saturates) */
/* Q16.16 rad/s -> Q8.24, saturated at +-(2^30 - 2^22) (+-63.75 rad/s: 2 g24 - bias fits) */
static int32_t g24_of(int32_t g)
{
    if (g >= (1L << 22) - (1L << 14)) {
        return ONE - (1L << 22);
    }
    if (g <= -((1L << 22) - (1L << 14))) {
        return -(ONE - (1L << 22));
    }
    return (int32_t)((uint32_t)g << 8);
}

/* deviation >> 8 to int16, saturated at +-16383 (so three squares fit) */
static int16_t dev16(int32_t d)
{
    return d >= (16383L << 8) ? 16383 : (d <= -(16383L << 8) ? -16383 : (int16_t)(d >> 8));
}

/* Q3.29 -> Q2.14, saturated at +-2 */
static int16_t q14_of(int32_t v)
{
    return v >= ONE - (1L << 15) ? 32767 : (v <= -ONE ? -32768 : SHR16(v, 15));
}

static int16_t q15_of(int32_t v)
{
    return v >= ONE ? 32767 : SHR16(v, 15);
}

static int16_t diag15(int32_t v)
{
    return v >= ONE ? 32767 : (v <= -ONE ? -32768 : SHR16(v, 15));
}

static int16_t off15(int32_t v)
{
    return v >= (ONE >> 1) ? 32767 : (v <= -(ONE >> 1) ? -32768 : SHR16(v, 14));
}

/* rotation matrix (sensor to earth) from q in Q1.15; entries Q1.15 (+1.0 saturates to 32767) */
THF_NOINLINE static void rot_matrix15(const int16_t q[4], int16_t r[9])
{
    int32_t xx = qahrs_mul16(q[1], q[1]), yy = qahrs_mul16(q[2], q[2]);
    int32_t zz = qahrs_mul16(q[3], q[3]), xy = qahrs_mul16(q[1], q[2]);
    int32_t xz = qahrs_mul16(q[1], q[3]), yz = qahrs_mul16(q[2], q[3]);
    int32_t wx = qahrs_mul16(q[0], q[1]), wy = qahrs_mul16(q[0], q[2]);
    int32_t wz = qahrs_mul16(q[0], q[3]);
    /* products are Q2.30; 2 p in Q2.30 is p >> 14 in Q1.15; |q| <= 1 keeps 1 - 2 s in [-1, 1]
     * and |p| <= 1/2 (+1.0 saturates to 32767) */
    r[0] = diag15(ONE - (yy + zz) - (yy + zz));
    r[1] = off15(xy - wz);
    r[2] = off15(xz + wy);
    r[3] = off15(xy + wz);
    r[4] = diag15(ONE - (xx + zz) - (xx + zz));
    r[5] = off15(yz - wx);
    r[6] = off15(xz - wy);
    r[7] = off15(yz + wx);
    r[8] = diag15(ONE - (xx + yy) - (xx + yy));
}

/* row . v, v in any 32-bit format (result in the same format) */
static int32_t dot15(const int16_t *r, const int32_t v[3])
{
    return qahrs_mul_q15x32(v[0], r[0]) + qahrs_mul_q15x32(v[1], r[1]) +
           qahrs_mul_q15x32(v[2], r[2]);
}

/* first magnetometer sample: heading (field along +x) and reference field, precise */
THF_NOINLINE static void start_heading(qahrs_thf_t *f, const int32_t m[3])
{
    int32_t me[3], hq, sn, yp, cs, h2p;
    qahrs_quat_t qh;
    int8_t s2;
    /* initial heading: rotate by -psi about z, q_h = [cos psi/2, 0, 0, -sin psi/2]
     * = normalise([1 + cos, 0, 0, -sin]) (cos >= 0) or ([sin, 0, 0, cos - 1]), the
     * form that stays well conditioned (halved: 1 + cos may reach 2) */
    rotate30(&f->q, m, me); /* precise earth-frame field, once */
    h2p = qahrs_mul_q30(me[0], me[0]) + qahrs_mul_q30(me[1], me[1]);
    yp = rsqrt_q28(h2p > 0 ? h2p : 1, &s2); /* precise, once */
    hq = shift_signed(qahrs_mul_q30(h2p, yp), s2); /* |horizontal field|, Q3.29 */
    cs = sat32(shift_signed(qahrs_mul_q30(me[0], yp), s2), ONE);
    sn = sat32(shift_signed(qahrs_mul_q30(me[1], yp), s2), ONE);
    qh.x = qh.y = 0;
    if (cs >= 0) {
        qh.w = (ONE >> 1) + (cs >> 1);
        qh.z = -(sn >> 1);
    } else {
        qh.w = sn >> 1;
        qh.z = (cs >> 1) - (ONE >> 1);
    }
    normalize_full(&qh);
    qmul(&qh, &f->q, &f->q);
    f->flags |= F_MAG;
    f->ref_h = hq;
    f->ref_v = me[2];
    f->cand_h = q14_of(hq);
    f->cand_v = q14_of(me[2]);
    f->cand_count = 1;
    if (!(f->flags & F_LEARN)) {
        f->flags |= F_HAS_REF;
    }
}

void qahrs_thf_update(qahrs_thf_t *f, const qahrs_vec3_t *gyro, const qahrs_vec3_t *accel,
                      const qahrs_vec3_t *mag)
{
    int32_t a[3], w[3], me[3] = {0, 0, 0}, m[3];
    int16_t q15[4], r[9];
    uint8_t have_acc = accel->x != 0 || accel->y != 0 || accel->z != 0;
    uint8_t have_mag = mag && (mag->x != 0 || mag->y != 0 || mag->z != 0);
    uint8_t i;

    /* accelerometer in Q6.26 g, saturated at +-16 g */
    a[0] = sat32(qahrs_mul_q30(shl_sat(accel->x, f->acc_shift, 0x3FFFFFFFL), f->acc_r), ONE);
    a[1] = sat32(qahrs_mul_q30(shl_sat(accel->y, f->acc_shift, 0x3FFFFFFFL), f->acc_r), ONE);
    a[2] = sat32(qahrs_mul_q30(shl_sat(accel->z, f->acc_shift, 0x3FFFFFFFL), f->acc_r), ONE);
    if (!(f->flags & F_STARTED)) {
        if (!have_acc) {
            return;
        }
        start_tilt(f, a);
        f->glp[0] = g24_of(gyro->x);
        f->glp[1] = g24_of(gyro->y);
        f->glp[2] = g24_of(gyro->z);
    }

    /* 1. rest detection and gyro bias */
    {
        const int32_t gr[3] = {gyro->x, gyro->y, gyro->z};
        int16_t kr = (int16_t)f->k_rest; /* Q1.15 */
        int32_t dg = 0, da = 0;
        uint8_t still = (f->flags & F_BIAS) != 0;
        for (i = 0; i < 3; i++) {
            int32_t g24 = g24_of(gr[i]);
            int16_t d;
            f->glp[i] += qahrs_mul_q15x32(g24 - f->glp[i], kr);
            f->alp[i] += qahrs_mul_q15x32(a[i] - f->alp[i], kr);
            d = dev16(g24 - f->glp[i]); /* Q.16 rad/s, +-0.25 */
            dg += qahrs_mul16(d, d);
            d = dev16(a[i] - f->alp[i]); /* Q.18 g, +-0.0625 */
            da += qahrs_mul16(d, d);
            if (gr[i] > REST_MAX_RATE || gr[i] < -REST_MAX_RATE) {
                still = 0;
            }
        }
        if (dg >= REST_TH_GYRO2 || da >= REST_TH_ACC2) {
            still = 0;
        }
        if (!still) {
            f->rest_count = 0;
            f->bsum[0] = f->bsum[1] = f->bsum[2] = 0;
            f->flags &= (uint8_t)~F_REST;
        } else if (++f->rest_count >= f->rest_n) {
            f->flags |= F_REST;
            f->bsum[0] += gr[0];
            f->bsum[1] += gr[1];
            f->bsum[2] += gr[2];
            if ((uint16_t)(f->rest_count - f->rest_n + 1) == (uint16_t)(1U << f->block_shift)) {
                /* block mean, Q16.16 -> rad/s * 2^17, rounded */
                uint8_t sh = (uint8_t)(f->block_shift - 1); /* block_shift >= 4 */
                for (i = 0; i < 3; i++) {
                    int32_t b = (f->bsum[i] + ((int32_t)1 << (sh - 1))) >> sh;
                    f->bias[i] = (int16_t)sat32(b, BIAS_CLIP);
                    f->bsum[i] = 0;
                }
                f->rest_count = (uint16_t)(f->rest_count - (1U << f->block_shift));
            }
        }
        /* Q7.25: 2 * (Q8.24, saturated at +-64 rad/s) - bias * 2^8 */
        for (i = 0; i < 3; i++) {
            w[i] = 2 * g24_of(gr[i]) - (int32_t)((uint32_t)(int32_t)f->bias[i] << 8);
        }
    }

    /* 2. strapdown integration: q = q (x) [1 - |h|^2/2, h (1 - |h|^2/6)], h = omega dt / 2.
     * The increments use q in Q1.15 (a relative error below 3e-5 of each increment). */
    q15[0] = q15_of(f->q.w);
    q15[1] = q15_of(f->q.x);
    q15[2] = q15_of(f->q.y);
    q15[3] = q15_of(f->q.z);
    {
        int32_t h[3], h2;
        int16_t h16[3], t;
        for (i = 0; i < 3; i++) {
            h[i] = qahrs_mul_q30(w[i], f->half_dt); /* Q2.30 rad, |h| < 0.4 */
            h16[i] = SHR16(h[i], 15);
        }
        h2 = qahrs_mul16(h16[0], h16[0]) + qahrs_mul16(h16[1], h16[1]) +
             qahrs_mul16(h16[2], h16[2]); /* |h|^2 Q2.30 */
        t = SHR16(h2 + (1L << 14), 15); /* |h|^2 in Q1.15 (< 0.5) */
        if (t != 0) {
            int16_t t6 = SHR16(qahrs_mul16(t, 5461), 15); /* |h|^2 / 6 */
            int16_t t2 = (int16_t)(t >> 1);                    /* |h|^2 / 2 */
            for (i = 0; i < 3; i++) {
                h[i] -= qahrs_mul_q15x32(h[i], t6);
            }
            f->q.w -= qahrs_mul_q15x32(f->q.w, t2);
            f->q.x -= qahrs_mul_q15x32(f->q.x, t2);
            f->q.y -= qahrs_mul_q15x32(f->q.y, t2);
            f->q.z -= qahrs_mul_q15x32(f->q.z, t2);
        }
        f->q.w += -qahrs_mul_q15x32(h[0], q15[1]) - qahrs_mul_q15x32(h[1], q15[2]) -
                  qahrs_mul_q15x32(h[2], q15[3]);
        f->q.x += qahrs_mul_q15x32(h[0], q15[0]) + qahrs_mul_q15x32(h[2], q15[2]) -
                  qahrs_mul_q15x32(h[1], q15[3]);
        f->q.y += qahrs_mul_q15x32(h[1], q15[0]) - qahrs_mul_q15x32(h[2], q15[1]) +
                  qahrs_mul_q15x32(h[0], q15[3]);
        f->q.z += qahrs_mul_q15x32(h[2], q15[0]) + qahrs_mul_q15x32(h[1], q15[1]) -
                  qahrs_mul_q15x32(h[0], q15[2]);
    }
    /* rotation with the integrated q (in Q1.15: errors below 1e-4 rad in the rotated vectors) */
    q15[0] = q15_of(f->q.w);
    q15[1] = q15_of(f->q.x);
    q15[2] = q15_of(f->q.y);
    q15[3] = q15_of(f->q.z);
    rot_matrix15(q15, r);

    /* field: scaled Q3.29, saturated at +-1; first sample sets scale, heading and reference */
    if (have_mag) {
        if (!(f->flags & F_MAG)) {
            start_mag_scale(f, mag);
        }
        m[0] = shl_sat(mag->x, f->mag_shift, ONE);
        m[1] = shl_sat(mag->y, f->mag_shift, ONE);
        m[2] = shl_sat(mag->z, f->mag_shift, ONE);
        me[0] = dot15(&r[0], m);
        me[1] = dot15(&r[3], m);
        me[2] = dot15(&r[6], m);
    }

    /* 3. inclination */
    if (f->k_acc > 0 && have_acc) {
        int32_t ax = dot15(&r[0], a), ay = dot15(&r[3], a);
        int32_t k = f->k_acc, c0, c1, px, py;
        f->s1[0] += qahrs_mul_q30(k, ax - f->s1[0]);
        f->s1[1] += qahrs_mul_q30(k, ay - f->s1[1]);
        f->s2[0] += qahrs_mul_q30(k, f->s1[0] - f->s2[0]);
        f->s2[1] += qahrs_mul_q30(k, f->s1[1] - f->s2[1]);
        c0 = qahrs_mul_q30(k, f->s2[0]); /* Q6.26 */
        c1 = qahrs_mul_q30(k, f->s2[1]);
        /* rotation vector phi = (c1, -c0, 0) rad; half of it in Q2.30 is (c1, -c0) * 8.
         * q += [0, px, py, 0] (x) q */
        px = c1 * 8;
        py = -c0 * 8;
        f->q.w += -qahrs_mul_q15x32(px, q15[1]) - qahrs_mul_q15x32(py, q15[2]);
        f->q.x += qahrs_mul_q15x32(px, q15[0]) + qahrs_mul_q15x32(py, q15[3]);
        f->q.y += -qahrs_mul_q15x32(px, q15[3]) + qahrs_mul_q15x32(py, q15[0]);
        f->q.z += qahrs_mul_q15x32(px, q15[2]) - qahrs_mul_q15x32(py, q15[1]);
        f->s1[0] -= c0;
        f->s1[1] -= c1;
        f->s2[0] -= c0;
        f->s2[1] -= c1;
        if (have_mag) { /* me += phi x me, phi = 2 (px, py, 0); me in Q2.14 for the product */
            int16_t x = q14_of(me[0]), y = q14_of(me[1]), z = q14_of(me[2]);
            me[0] += 2 * qahrs_mul_q15x32(py, z);
            me[1] -= 2 * qahrs_mul_q15x32(px, z);
            me[2] += 2 * (qahrs_mul_q15x32(px, y) - qahrs_mul_q15x32(py, x));
        }
    }

    /* 4. heading */
    if (have_mag) {
        int16_t mx16 = q14_of(me[0]), my16 = q14_of(me[1]); /* Q2.14 */
        int32_t h2 = qahrs_mul16(mx16, mx16) + qahrs_mul16(my16, my16);     /* Q4.28 */
        if (h2 > 0) {
            /* 1/h: M = h2 * 4^j in [2^30, 2^32); y = 2^15 / sqrt(M / 2^32) (3e-5) */
            uint32_t mm = (uint32_t)h2;
            int8_t sh = -1;
            int16_t y;
            int32_t hq, sn, k = f->k_mag;
            while (mm < 0x40000000UL) {
                mm <<= 2;
                sh++;
            }
            y = (int16_t)(qahrs_rsqrt_mant_fast(mm) >> 1);
            /* P / h in P's format = mul_q15x32(P, y) * 2^sh; h in Q3.29, sin in Q2.30 */
            hq = shift_signed(qahrs_mul_q15x32(h2, y), (int8_t)(sh + 1));
            sn = sat32(shift_signed(qahrs_mul_q15x32(me[1], y), (int8_t)(sh + 1)), ONE);
            if (!(f->flags & F_MAG)) {
                start_heading(f, m);
                k = 0;
            } else if (f->flags & F_REJECT) {
                int16_t h16 = q14_of(hq), v16 = q14_of(me[2]);
                if ((f->flags & F_HAS_REF) &&
                    consistent(h16, v16, q14_of(f->ref_h), q14_of(f->ref_v))) {
                    f->flags &= (uint8_t)~F_DIST;
                    f->reject_count = f->reject_count > 2 ? (uint16_t)(f->reject_count - 2) : 0;
                    f->ref_h += qahrs_mul_q30(f->k_ref, hq - f->ref_h);
                    f->ref_v += qahrs_mul_q30(f->k_ref, me[2] - f->ref_v);
                    f->cand_count = 0;
                } else {
                    f->flags |= F_DIST;
                    if (!(f->flags & F_HAS_REF)) {
                        k = 0;
                    } else if (f->reject_count < f->reject_n) {
                        f->reject_count++;
                        k = 0;
                    } else {
                        k >>= 1;
                    }
                    if (f->cand_count > 0 && consistent(h16, v16, f->cand_h, f->cand_v)) {
                        int32_t wn = 0;
                        for (i = 0; i < 3; i++) {
                            int16_t wi = sat16(w[i] >> 16); /* Q.9 */
                            wn += qahrs_mul16(wi, wi);
                        }
                        if (!(f->flags & F_HAS_REF) || wn > NEW_MIN_GYRO2) {
                            if (f->cand_count < 0xFFFFu) {
                                f->cand_count++;
                            }
                        }
                    } else {
                        f->cand_h = h16;
                        f->cand_v = v16;
                        f->cand_count = 1;
                    }
                    if (f->cand_count >=
                        ((f->flags & F_HAS_REF) ? f->new_n : (uint16_t)(f->new_n >> 2))) {
                        f->ref_h = hq;
                        f->ref_v = me[2];
                        f->flags = (uint8_t)((f->flags | F_HAS_REF) & ~F_DIST);
                        f->reject_count = 0;
                        f->cand_count = 0;
                        k = f->k_mag;
                    }
                }
            }
            if (k > 0) {
                /* q += [0, 0, 0, pz] (x) q, pz = -k sin / 2 */
                int32_t pz = -(qahrs_mul_q30(k, sn) >> 1);
                f->q.w -= qahrs_mul_q15x32(pz, q15[3]);
                f->q.x -= qahrs_mul_q15x32(pz, q15[2]);
                f->q.y += qahrs_mul_q15x32(pz, q15[1]);
                f->q.z += qahrs_mul_q15x32(pz, q15[0]);
            }
        }
    }

    /* 5. normalise */
    renorm(&f->q);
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

int qahrs_thf_set_gyro_bias(qahrs_thf_t *f, const qahrs_vec3_t *b)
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

int qahrs_thf_mag_reference(const qahrs_thf_t *f, qahrs_vec3_t *field)
{
    int8_t s = (int8_t)-f->mag_shift;
    if (!(f->flags & F_HAS_REF)) {
        return QAHRS_ERR_STATE;
    }
    /* scaled Q3.29 -> Q16.16 in the caller's unit: >> mag_shift */
    field->x = s >= 0 ? (int32_t)((uint32_t)f->ref_h << s) : f->ref_h >> (-s);
    field->y = 0;
    field->z = s >= 0 ? (int32_t)((uint32_t)f->ref_v << s) : f->ref_v >> (-s);
    return QAHRS_OK;
}
