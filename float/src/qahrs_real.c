/**
 * @file qahrs_real.c
 * @brief The float twin, written once for a real type R. Compiled twice:
 *   QAHRS_REAL_DOUBLE=0 -> R = float,  prefix qahrs_flt_ (library qahrs_float)
 *   QAHRS_REAL_DOUBLE=1 -> R = double, prefix qahrs_dbl_ (library qahrs_double)
 * Algorithms: see qahrs_float.h. Every constant is written as RC(x) so that the float build does
 * no double arithmetic (-Wdouble-promotion) and the double build keeps full precision.
 */
#include "qahrs_float.h"

#include <float.h>
#include <math.h>
#include <stddef.h>

#ifndef QAHRS_REAL_DOUBLE
#error "define QAHRS_REAL_DOUBLE to 0 (float) or 1 (double)"
#endif

#if QAHRS_REAL_DOUBLE
typedef double R;
#define FN(n)    qahrs_dbl_##n
#define T(n)     qahrs_dbl_##n##_t
#define RSQRT(x) sqrt(x)
#define RATAN2   atan2
#define RFABS    fabs
#define R_EPS    DBL_EPSILON
#else
typedef float R;
#define FN(n)    qahrs_flt_##n
#define T(n)     qahrs_flt_##n##_t
#define RSQRT(x) sqrtf(x)
#define RATAN2   atan2f
#define RFABS    r_fabs /* avr-libc maps fabsf to the double fabs */
#define R_EPS    FLT_EPSILON
#endif

#define RC(x)    ((R)(x))
#define R_PI     RC(3.14159265358979323846)
#define R_RAD2DEG RC(57.295779513082320876798)

#if !QAHRS_REAL_DOUBLE
static inline float r_fabs(float x)
{
    return x < 0.0f ? -x : x;
}
#endif

/* error codes (same values as qahrs_error.h; this twin does not depend on lib/) */
#define ERR_INVAL      (-1)
#define ERR_DEGENERATE (-3)

/* ---------------------------------------------------------------------------------------------- */
/* Madgwick                                                                                       */

int FN(madgwick_init)(T(madgwick) * f, R beta, R rate_hz)
{
    if (f == NULL || !(beta >= RC(0)) || !(rate_hz > RC(0))) {
        return ERR_INVAL;
    }
    f->q[0] = RC(1);
    f->q[1] = f->q[2] = f->q[3] = RC(0);
    f->beta = beta;
    f->dt = RC(1) / rate_hz;
    return 0;
}

int FN(madgwick_set_quat)(T(madgwick) * f, const R q[4])
{
    if (f == NULL || q == NULL) {
        return ERR_INVAL;
    }
    R n = RSQRT(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (!(n > RC(0))) {
        return ERR_DEGENERATE;
    }
    for (int i = 0; i < 4; i++) {
        f->q[i] = q[i] / n;
    }
    return 0;
}

/* One filter step. m == NULL: IMU form. */
static void madgwick_step(T(madgwick) * f, const R g[3], const R a[3], const R m[3])
{
    const R q1 = f->q[0], q2 = f->q[1], q3 = f->q[2], q4 = f->q[3];
    const R gx = g[0], gy = g[1], gz = g[2];

    /* 1. rate of change from the gyroscope: qdot = 1/2 q (x) [0 g] */
    R qd1 = RC(0.5) * (-q2 * gx - q3 * gy - q4 * gz);
    R qd2 = RC(0.5) * (q1 * gx + q3 * gz - q4 * gy);
    R qd3 = RC(0.5) * (q1 * gy - q2 * gz + q4 * gx);
    R qd4 = RC(0.5) * (q1 * gz + q2 * gy - q3 * gx);

    /* 2. gradient step */
    R an2 = a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
    if (an2 > RC(0)) {
        R ai = RC(1) / RSQRT(an2); /* one division, then products (AVR: div 473, mul 131) */
        R ax = a[0] * ai, ay = a[1] * ai, az = a[2] * ai;

        /* gravity: f_g = R^T [0 0 1] - a (report eq. 25), J_g (eq. 26) */
        R f1 = RC(2) * (q2 * q4 - q1 * q3) - ax;
        R f2 = RC(2) * (q1 * q2 + q3 * q4) - ay;
        R f3 = RC(2) * (RC(0.5) - q2 * q2 - q3 * q3) - az;
        R s1 = -RC(2) * q3 * f1 + RC(2) * q2 * f2;
        R s2 = RC(2) * q4 * f1 + RC(2) * q1 * f2 - RC(4) * q2 * f3;
        R s3 = -RC(2) * q1 * f1 + RC(2) * q4 * f2 - RC(4) * q3 * f3;
        R s4 = RC(2) * q2 * f1 + RC(2) * q3 * f2;

        R mn2 = (m != NULL) ? m[0] * m[0] + m[1] * m[1] + m[2] * m[2] : RC(0);
        if (mn2 > RC(0)) {
            R mi = RC(1) / RSQRT(mn2);
            R mx = m[0] * mi, my = m[1] * mi, mz = m[2] * mi;

            /* reference direction of the field (report 3.4): h = R(q) m, b = [|h_xy| 0 hz] */
            R hx = RC(2) * (mx * (RC(0.5) - q3 * q3 - q4 * q4) + my * (q2 * q3 - q1 * q4) +
                            mz * (q2 * q4 + q1 * q3));
            R hy = RC(2) * (mx * (q2 * q3 + q1 * q4) + my * (RC(0.5) - q2 * q2 - q4 * q4) +
                            mz * (q3 * q4 - q1 * q2));
            R hz = RC(2) * (mx * (q2 * q4 - q1 * q3) + my * (q3 * q4 + q1 * q2) +
                            mz * (RC(0.5) - q2 * q2 - q3 * q3));
            R bx = RSQRT(hx * hx + hy * hy);
            R bz = hz;
            R bx2 = RC(2) * bx, bz2 = RC(2) * bz, bx4 = RC(4) * bx, bz4 = RC(4) * bz;

            /* field: f_b = R^T b - m (eq. 29), J_b (eq. 30) */
            R f4 = bx2 * (RC(0.5) - q3 * q3 - q4 * q4) + bz2 * (q2 * q4 - q1 * q3) - mx;
            R f5 = bx2 * (q2 * q3 - q1 * q4) + bz2 * (q1 * q2 + q3 * q4) - my;
            R f6 = bx2 * (q1 * q3 + q2 * q4) + bz2 * (RC(0.5) - q2 * q2 - q3 * q3) - mz;
            s1 += -bz2 * q3 * f4 + (-bx2 * q4 + bz2 * q2) * f5 + bx2 * q3 * f6;
            s2 += bz2 * q4 * f4 + (bx2 * q3 + bz2 * q1) * f5 + (bx2 * q4 - bz4 * q2) * f6;
            s3 += (-bx4 * q3 - bz2 * q1) * f4 + (bx2 * q2 + bz2 * q4) * f5 +
                  (bx2 * q1 - bz4 * q3) * f6;
            s4 += (-bx4 * q4 + bz2 * q2) * f4 + (-bx2 * q1 + bz2 * q3) * f5 + bx2 * q2 * f6;
        }

        R sn2 = s1 * s1 + s2 * s2 + s3 * s3 + s4 * s4;
        if (sn2 > RC(0)) {
            R k = f->beta / RSQRT(sn2);
            qd1 -= k * s1;
            qd2 -= k * s2;
            qd3 -= k * s3;
            qd4 -= k * s4;
        }
    }

    /* 3. integrate and normalise */
    R n1 = q1 + qd1 * f->dt, n2 = q2 + qd2 * f->dt, n3 = q3 + qd3 * f->dt, n4 = q4 + qd4 * f->dt;
    R ni = RC(1) / RSQRT(n1 * n1 + n2 * n2 + n3 * n3 + n4 * n4);
    f->q[0] = n1 * ni;
    f->q[1] = n2 * ni;
    f->q[2] = n3 * ni;
    f->q[3] = n4 * ni;
}

void FN(madgwick_update_imu)(T(madgwick) * f, const R g[3], const R a[3])
{
    madgwick_step(f, g, a, NULL);
}

void FN(madgwick_update_marg)(T(madgwick) * f, const R g[3], const R a[3], const R m[3])
{
    madgwick_step(f, g, a, m);
}

/* ---------------------------------------------------------------------------------------------- */
/* Attitude representations                                                                       */

void FN(quat_to_matrix)(const R q[4], R r[9])
{
    const R w = q[0], x = q[1], y = q[2], z = q[3];
    r[0] = RC(1) - RC(2) * (y * y + z * z);
    r[1] = RC(2) * (x * y - w * z);
    r[2] = RC(2) * (x * z + w * y);
    r[3] = RC(2) * (x * y + w * z);
    r[4] = RC(1) - RC(2) * (x * x + z * z);
    r[5] = RC(2) * (y * z - w * x);
    r[6] = RC(2) * (x * z - w * y);
    r[7] = RC(2) * (y * z + w * x);
    r[8] = RC(1) - RC(2) * (x * x + y * y);
}

void FN(quat_gravity)(const R q[4], R up[3])
{
    const R w = q[0], x = q[1], y = q[2], z = q[3];
    up[0] = RC(2) * (x * z - w * y);
    up[1] = RC(2) * (y * z + w * x);
    up[2] = RC(1) - RC(2) * (x * x + y * y);
}

void FN(quat_to_euler)(const R q[4], R rpy[3])
{
    const R w = q[0], x = q[1], y = q[2], z = q[3];
    /* R = Rz(yaw) Ry(pitch) Rx(roll): r31 = -sin pitch, r32 = cos p sin roll, r33 = cos p cos roll,
     * r21 = cos p sin yaw, r11 = cos p cos yaw */
    R sp = RC(2) * (w * y - x * z);
    R r32 = RC(2) * (y * z + w * x);
    R r33 = RC(1) - RC(2) * (x * x + y * y);
    R r21 = RC(2) * (x * y + w * z);
    R r11 = RC(1) - RC(2) * (y * y + z * z);
    if (RFABS(sp) >= RC(1) - RC(4) * RC(R_EPS)) {
        /* gimbal lock: only yaw - sign(p) roll is defined; put it all in yaw (roll = 0), read from
         * r12 = -sin(yaw), r22 = cos(yaw) of Rz(yaw) Ry(+-90) */
        R r12 = RC(2) * (x * y - w * z);
        R r22 = RC(1) - RC(2) * (x * x + z * z);
        rpy[0] = RC(0);
        rpy[1] = sp > RC(0) ? RC(0.5) * R_PI : -RC(0.5) * R_PI;
        rpy[2] = RATAN2(-r12, r22);
        return;
    }
    rpy[0] = RATAN2(r32, r33);
    /* atan2 form: accurate near +-90 deg where asin(sp) is ill-conditioned */
    rpy[1] = RATAN2(sp, RSQRT(r32 * r32 + r33 * r33));
    rpy[2] = RATAN2(r21, r11);
}

void FN(quat_to_euler_deg)(const R q[4], R rpy[3])
{
    FN(quat_to_euler)(q, rpy);
    for (int i = 0; i < 3; i++) {
        rpy[i] *= R_RAD2DEG;
    }
}

/* ---------------------------------------------------------------------------------------------- */
/* LSM9DS1 units (datasheet typical sensitivities)                                                */

R FN(units_gyro_per_lsb)(int fs)
{
    /* mdps/LSB -> rad/s per LSB */
    static const R k[3] = {RC(8.75e-3 * 3.14159265358979323846 / 180.0),
                           RC(17.5e-3 * 3.14159265358979323846 / 180.0),
                           RC(70e-3 * 3.14159265358979323846 / 180.0)};
    return (fs >= 0 && fs < 3) ? k[fs] : RC(0);
}

R FN(units_accel_per_lsb)(int fs)
{
    static const R k[4] = {RC(0.061e-3), RC(0.122e-3), RC(0.244e-3), RC(0.732e-3)};
    return (fs >= 0 && fs < 4) ? k[fs] : RC(0);
}

R FN(units_mag_per_lsb)(int fs)
{
    static const R k[4] = {RC(0.14e-3), RC(0.29e-3), RC(0.43e-3), RC(0.58e-3)};
    return (fs >= 0 && fs < 4) ? k[fs] : RC(0);
}

static int scale3(R k, const int16_t raw[3], R out[3])
{
    if (!(k > RC(0)) || raw == NULL || out == NULL) {
        return ERR_INVAL;
    }
    for (int i = 0; i < 3; i++) {
        out[i] = (R)raw[i] * k;
    }
    return 0;
}

int FN(units_gyro)(int fs, const int16_t raw[3], R out[3])
{
    return scale3(FN(units_gyro_per_lsb)(fs), raw, out);
}

int FN(units_accel)(int fs, const int16_t raw[3], R out[3])
{
    return scale3(FN(units_accel_per_lsb)(fs), raw, out);
}

int FN(units_mag)(int fs, const int16_t raw[3], R out[3])
{
    return scale3(FN(units_mag_per_lsb)(fs), raw, out);
}

/* ---------------------------------------------------------------------------------------------- */
/* Magnetometer model                                                                             */

void FN(magcal_identity)(T(magcal) * c)
{
    for (int i = 0; i < 9; i++) {
        c->s[i] = (i % 4 == 0) ? RC(1) : RC(0);
    }
    c->h[0] = c->h[1] = c->h[2] = RC(0);
}

void FN(magcal_from_matlab)(T(magcal) * c, const R a[9], const R b[3])
{
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            c->s[3 * i + j] = a[3 * j + i]; /* S = A^T */
        }
        c->h[i] = b[i];
    }
}

void FN(magcal_apply)(const T(magcal) * c, const R u[3], R m[3])
{
    R d0 = u[0] - c->h[0], d1 = u[1] - c->h[1], d2 = u[2] - c->h[2];
    R r0 = c->s[0] * d0 + c->s[1] * d1 + c->s[2] * d2;
    R r1 = c->s[3] * d0 + c->s[4] * d1 + c->s[5] * d2;
    R r2 = c->s[6] * d0 + c->s[7] * d1 + c->s[8] * d2;
    m[0] = r0;
    m[1] = r1;
    m[2] = r2;
}

/* ---------------------------------------------------------------------------------------------- */
/* Bias averaging                                                                                 */

void FN(bias_reset)(T(bias) * b)
{
    for (int i = 0; i < 3; i++) {
        b->sum[i] = 0;
        b->first[i] = 0;
        b->min[i] = INT16_MAX;
        b->max[i] = INT16_MIN;
        b->sumsq[i] = RC(0);
    }
    b->n = 0;
}

int FN(bias_add)(T(bias) * b, const int16_t raw[3])
{
    if (b->n == UINT16_MAX) {
        return ERR_INVAL;
    }
    for (int i = 0; i < 3; i++) {
        if (b->n == 0) {
            b->first[i] = raw[i];
        }
        /* offsets from the first sample keep the sum small for a still device; a sum that would
         * leave int32 (only possible with wildly moving data) is refused */
        int32_t d = (int32_t)raw[i] - (int32_t)b->first[i];
        int64_t s = (int64_t)b->sum[i] + d;
        if (s > INT32_MAX || s < INT32_MIN) {
            return ERR_INVAL;
        }
        b->sum[i] = (int32_t)s;
        b->sumsq[i] += (R)d * (R)d;
        if (raw[i] < b->min[i]) {
            b->min[i] = raw[i];
        }
        if (raw[i] > b->max[i]) {
            b->max[i] = raw[i];
        }
    }
    b->n++;
    return 0;
}

int FN(bias_finish)(const T(bias) * b, T(bias_result) * out)
{
    if (b == NULL || out == NULL) {
        return ERR_INVAL;
    }
    if (b->n == 0) {
        return ERR_DEGENERATE;
    }
    R n = (R)b->n;
    for (int i = 0; i < 3; i++) {
        R md = (R)b->sum[i] / n; /* mean of (raw - first) */
        R var = b->sumsq[i] / n - md * md;
        out->mean[i] = (R)b->first[i] + md;
        out->stddev[i] = var > RC(0) ? RSQRT(var) : RC(0);
        out->ptp[i] = (int32_t)b->max[i] - (int32_t)b->min[i];
    }
    out->up_axis = 0;
    return 0;
}

int FN(bias_finish_accel)(const T(bias) * b, R one_g_counts, T(bias_result) * out)
{
    int rc = FN(bias_finish)(b, out);
    if (rc != 0) {
        return rc;
    }
    if (!(one_g_counts > RC(0))) {
        return ERR_INVAL;
    }
    int k = 0;
    for (int i = 1; i < 3; i++) {
        if (RFABS(out->mean[i]) > RFABS(out->mean[k])) {
            k = i;
        }
    }
    if (out->mean[k] >= RC(0)) {
        out->mean[k] -= one_g_counts;
        out->up_axis = k + 1;
    } else {
        out->mean[k] += one_g_counts;
        out->up_axis = -(k + 1);
    }
    return 0;
}
