/**
 * @file thf_ref.c
 * @brief Floating-point reference of the tilt-heading filter. Compiled twice: -DTHF_REF_FLOAT
 * selects float, otherwise double. See thf_ref.h; the design is the one of issue 6.
 */
#include <math.h>

#ifdef THF_REF_FLOAT
#include "thf_ref_flt.h"
#define THF_REAL float
#define THF_PFX  thf_flt_
#define R(x)     x##f
#define SQRT     sqrtf
#define EXPM1    expm1f
#else
#include "thf_ref_dbl.h"
#define THF_REAL double
#define THF_PFX  thf_dbl_
#define R(x)     x
#define SQRT     sqrt
#define EXPM1    expm1
#endif

typedef THF_REAL real;

/* VQF's published thresholds (Laidig & Seel 2023), fixed, not tuned. */
#define DEG             R(0.017453292519943295)
#define REST_TH_GYRO    (R(2.0) * DEG)        /* rad/s */
#define REST_TH_ACC     (R(0.5) / R(9.80665)) /* g */
#define REST_TIME       R(1.5)                /* s */
#define REST_TAU        R(0.5)                /* s */
#define BIAS_CLIP       (R(2.0) * DEG)        /* rad/s */
#define BLOCK_TIME      R(1.8)                /* s, rounded to a power-of-two sample count */
#define MAG_NORM_TH     R(0.1)                /* relative */
#define MAG_DIP_TH      (R(10.0) * DEG)
#define MAG_REJECT_TIME R(60.0)
#define MAG_REF_TAU     R(20.0)
#define MAG_NEW_TIME    R(20.0)
#define MAG_NEW_FIRST   R(5.0)
#define MAG_NEW_MIN_GYR (R(20.0) * DEG)
#define MAG_CURRENT_TAU R(0.05) /* s, smoothing of the field for the tests */
#define MAG_MIN_UNDIST  R(0.5)  /* s, consistent field needed before the correction resumes */

static real gain(real tau, real dt)
{
    return tau > 0 ? -EXPM1(-dt / tau) : 0;
}

void THF_N(default_settings)(THF_N(settings_t) * s, real rate_hz)
{
    s->rate_hz = rate_hz;
    s->tau_acc = R(2.0);
    s->tau_mag = R(9.0);
    s->rest_bias = 1;
    s->mag_rejection = 1;
    s->learn_ref = 0;
}

void THF_N(init)(THF_N(t) * f, const THF_N(settings_t) * s)
{
    int i;
    f->s = *s;
    f->dt = 1 / s->rate_hz;
    f->k_rest = gain(REST_TAU, f->dt);
    f->k_acc = gain(s->tau_acc, f->dt);
    f->k_mag = gain(s->tau_mag, f->dt);
    f->k_ref = gain(MAG_REF_TAU, f->dt);
    f->k_cur = gain(MAG_CURRENT_TAU, f->dt);
    /* every duration is a multiple of 0.5 s: counted as multiples of one rounded sample count
     * (as the fixed-point filter does, whose state keeps only that count) */
    f->und_n = lround((double)(MAG_MIN_UNDIST * s->rate_hz));
    f->rest_n = lround((double)(REST_TIME / MAG_MIN_UNDIST)) * f->und_n;
    f->block_n = 1L << lround(log2((double)(BLOCK_TIME * s->rate_hz)));
    f->reject_n = lround((double)(MAG_REJECT_TIME / MAG_MIN_UNDIST)) * f->und_n;
    f->new_n = lround((double)(MAG_NEW_TIME / MAG_MIN_UNDIST)) * f->und_n;
    f->first_n = lround((double)(MAG_NEW_FIRST / MAG_MIN_UNDIST)) * f->und_n;
    f->started = 0;
    f->q[0] = 1;
    f->q[1] = f->q[2] = f->q[3] = 0;
    for (i = 0; i < 3; i++) {
        f->bias[i] = f->bsum[i] = 0;
    }
    f->rest_count = f->bcount = 0;
    f->rest = 0;
    f->has_ref = 0;
    f->disturbed = 0;
    f->reject_count = f->cand_count = f->und_count = 0;
    f->ref_h = f->ref_v = f->cand_h = f->cand_v = 0;
}

static void qmul(const real a[4], const real b[4], real o[4])
{
    real r[4];
    r[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    r[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    r[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    r[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
    o[0] = r[0], o[1] = r[1], o[2] = r[2], o[3] = r[3];
}

static void qnorm(real q[4])
{
    real n = SQRT(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    q[0] /= n, q[1] /= n, q[2] /= n, q[3] /= n;
}

/* v_E = q v_S q* */
static void rotate(const real q[4], const real v[3], real o[3])
{
    real w = q[0], x = q[1], y = q[2], z = q[3];
    o[0] =
        (1 - 2 * (y * y + z * z)) * v[0] + 2 * (x * y - w * z) * v[1] + 2 * (x * z + w * y) * v[2];
    o[1] =
        2 * (x * y + w * z) * v[0] + (1 - 2 * (x * x + z * z)) * v[1] + 2 * (y * z - w * x) * v[2];
    o[2] =
        2 * (x * z - w * y) * v[0] + 2 * (y * z + w * x) * v[1] + (1 - 2 * (x * x + y * y)) * v[2];
}

/* same norm (10 %) and dip (10 deg) */
static int consistent(real h, real v, real hr, real vr)
{
    real n2 = h * h + v * v, nr2 = hr * hr + vr * vr;
    real lo = (1 - MAG_NORM_TH) * (1 - MAG_NORM_TH), hi = (1 + MAG_NORM_TH) * (1 + MAG_NORM_TH);
    real dot = h * hr + v * vr, cross = h * vr - v * hr;
    real t = (real)tan((double)MAG_DIP_TH);
    return n2 > lo * nr2 && n2 < hi * nr2 && dot > 0 && cross * cross < t * t * dot * dot;
}

static void start(THF_N(t) * f, const real a[3], const real *m)
{
    real an = SQRT(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    real u[3] = {a[0] / an, a[1] / an, a[2] / an};
    real me[3];
    int i;
    if (1 + u[2] < R(1e-6)) {
        f->q[0] = 0, f->q[1] = 1, f->q[2] = 0, f->q[3] = 0;
    } else {
        f->q[0] = 1 + u[2], f->q[1] = u[1], f->q[2] = -u[0], f->q[3] = 0;
        qnorm(f->q);
    }
    if (m) {
        real h;
        rotate(f->q, m, me);
        h = SQRT(me[0] * me[0] + me[1] * me[1]);
        if (h > 0) {
            real qh[4] = {1 + me[0] / h, 0, 0, -me[1] / h};
            if (qh[0] < R(1e-6)) {
                qh[0] = 0, qh[3] = 1;
            }
            qnorm(qh);
            qmul(qh, f->q, f->q);
            f->ref_h = h, f->ref_v = me[2];
            f->cand_h = h, f->cand_v = me[2];
            f->cur_h = h, f->cur_v = me[2];
            f->has_ref = !f->s.learn_ref;
            f->und_count = f->has_ref ? f->und_n : 0; /* a trusted reference: undisturbed */
            f->cand_count = 1;
        }
    }
    for (i = 0; i < 3; i++) {
        f->alp[i] = a[i];
    }
    for (i = 0; i < 2; i++) {
        f->s1[i] = f->s2[i] = 0;
    }
}

void THF_N(update)(THF_N(t) * f, const real g[3], const real a[3], const real *m)
{
    int i;
    real w[3], hv[3], h2, dq[4], ae[3], me[3], phi[2];
    if (!f->started) {
        /* the first sample sets the attitude; its rate is not integrated */
        start(f, a, m);
        for (i = 0; i < 3; i++) {
            f->glp[i] = g[i];
        }
        f->started = 1;
        return;
    }
    /* 1. rest detection and gyro bias (block mean over a power-of-two block) */
    {
        real dg = 0, da = 0;
        int still;
        for (i = 0; i < 3; i++) {
            f->glp[i] += f->k_rest * (g[i] - f->glp[i]);
            f->alp[i] += f->k_rest * (a[i] - f->alp[i]);
            dg += (g[i] - f->glp[i]) * (g[i] - f->glp[i]);
            da += (a[i] - f->alp[i]) * (a[i] - f->alp[i]);
        }
        still = dg < REST_TH_GYRO * REST_TH_GYRO && da < REST_TH_ACC * REST_TH_ACC;
        for (i = 0; i < 3; i++) {
            still = still && fabs((double)g[i]) < (double)(BIAS_CLIP + REST_TH_GYRO);
        }
        if (!still || !f->s.rest_bias) {
            f->rest_count = 0;
            f->bcount = 0;
            f->bsum[0] = f->bsum[1] = f->bsum[2] = 0;
            f->rest = 0;
        } else if (++f->rest_count >= f->rest_n) {
            f->rest = 1;
            for (i = 0; i < 3; i++) {
                f->bsum[i] += g[i];
            }
            if (++f->bcount == f->block_n) {
                for (i = 0; i < 3; i++) {
                    real b = f->bsum[i] / (real)f->block_n;
                    f->bias[i] = b > BIAS_CLIP ? BIAS_CLIP : (b < -BIAS_CLIP ? -BIAS_CLIP : b);
                    f->bsum[i] = 0;
                }
                f->bcount = 0;
            }
        }
    }
    /* 2. strapdown integration, third-order step */
    for (i = 0; i < 3; i++) {
        w[i] = g[i] - f->bias[i];
        hv[i] = w[i] * f->dt / 2;
    }
    h2 = hv[0] * hv[0] + hv[1] * hv[1] + hv[2] * hv[2];
    dq[0] = 1 - h2 / 2;
    for (i = 0; i < 3; i++) {
        dq[i + 1] = hv[i] * (1 - h2 / 6);
    }
    qmul(f->q, dq, f->q);
    /* 3. inclination: earth-frame accelerometer low-pass (two sections), linear correction.
     * Both vectors are rotated with the integrated q, before this step's corrections. */
    rotate(f->q, a, ae);
    if (m) {
        rotate(f->q, m, me);
    }
    if (f->k_acc > 0) {
        real k = f->k_acc;
        for (i = 0; i < 2; i++) {
            f->s1[i] += k * (ae[i] - f->s1[i]);
            f->s2[i] += k * (f->s1[i] - f->s2[i]);
        }
        phi[0] = k * f->s2[1];
        phi[1] = -k * f->s2[0];
        dq[0] = 1, dq[1] = phi[0] / 2, dq[2] = phi[1] / 2, dq[3] = 0;
        qmul(dq, f->q, f->q);
        /* the state lives in the earth frame: rotate it with the correction */
        {
            real c0 = k * f->s2[0], c1 = k * f->s2[1];
            f->s1[0] -= c0, f->s1[1] -= c1;
            f->s2[0] -= c0, f->s2[1] -= c1;
        }
    }
    /* 4. heading: rotate about the earth vertical only; disturbance rejection */
    if (m && f->k_mag > 0) {
        real hi = SQRT(me[0] * me[0] + me[1] * me[1]);
        real k = f->k_mag, h, v;
        /* the tests use the field smoothed with tau 0.05 s */
        f->cur_h += f->k_cur * (hi - f->cur_h);
        f->cur_v += f->k_cur * (me[2] - f->cur_v);
        h = f->cur_h;
        v = f->cur_v;
        if (hi > 0) {
            if (f->s.mag_rejection) {
                /* consistent with the reference for 0.5 s in a row: undisturbed (VQF's
                 * minimum undisturbed time); until then still treated as disturbed */
                if (f->has_ref && consistent(h, v, f->ref_h, f->ref_v)) {
                    f->und_count += f->und_count < f->und_n;
                } else {
                    f->und_count = 0;
                }
                if (f->und_count >= f->und_n && f->und_n > 0) {
                    f->disturbed = 0;
                    f->reject_count = f->reject_count > 2 ? f->reject_count - 2 : 0;
                    f->ref_h += f->k_ref * (h - f->ref_h);
                    f->ref_v += f->k_ref * (v - f->ref_v);
                    f->cand_count = 0;
                } else {
                    real wn2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
                    f->disturbed = 1;
                    if (!f->has_ref) {
                        k = 0;
                    } else if (f->reject_count < f->reject_n) {
                        f->reject_count++;
                        k = 0;
                    } else {
                        k = k / 2;
                    }
                    if (f->cand_count > 0 && consistent(h, v, f->cand_h, f->cand_v)) {
                        if (!f->has_ref || wn2 > MAG_NEW_MIN_GYR * MAG_NEW_MIN_GYR) {
                            f->cand_count++;
                        }
                    } else {
                        f->cand_h = h, f->cand_v = v;
                        f->cand_count = 1;
                    }
                    if (f->cand_count >= (f->has_ref ? f->new_n : f->first_n)) {
                        f->ref_h = h, f->ref_v = v;
                        f->has_ref = 1;
                        f->disturbed = 0;
                        f->reject_count = 0;
                        f->cand_count = 0;
                        f->und_count = f->und_n;
                        k = f->k_mag;
                    }
                }
            }
            dq[0] = 1, dq[1] = 0, dq[2] = 0, dq[3] = -k * me[1] / hi / 2;
            qmul(dq, f->q, f->q);
        }
    }
    /* 5. normalise */
    qnorm(f->q);
}
