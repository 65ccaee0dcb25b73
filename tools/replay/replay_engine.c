/* One interface over every implementation of the filters (qahrs_replay.h). */
#include "qahrs_replay.h"

#include <math.h>
#include <stdarg.h>
#include <string.h>

#if QAHRS_REPLAY_HAVE_FIXED || QAHRS_REPLAY_HAVE_THF_FIXED
#include "qahrs/qahrs_error.h"
#include "qahrs/qahrs_euler.h"
#endif

#ifndef QAHRS_REPLAY_HAVE_THF_FIXED
#define QAHRS_REPLAY_HAVE_THF_FIXED 0
#endif
#ifndef QAHRS_REPLAY_HAVE_THF_REF
#define QAHRS_REPLAY_HAVE_THF_REF 0
#endif

#define Q30 1073741824.0

static const char *const impl_names[QAHRS_IMPL_COUNT] = {"fixed", "float", "double", "ref"};
static const char *const filter_names[QAHRS_FILTER_COUNT] = {"imu", "marg", "thf", "thf-learn"};

const char *qahrs_impl_name(qahrs_impl_t impl)
{
    return (unsigned)impl < QAHRS_IMPL_COUNT ? impl_names[impl] : "?";
}

const char *qahrs_filter_name(qahrs_filter_t filter)
{
    return (unsigned)filter < QAHRS_FILTER_COUNT ? filter_names[filter] : "?";
}

int qahrs_impl_parse(const char *s)
{
    for (int i = 0; i < QAHRS_IMPL_COUNT; i++)
        if (strcmp(s, impl_names[i]) == 0)
            return i;
    return -1;
}

int qahrs_filter_parse(const char *s)
{
    for (int i = 0; i < QAHRS_FILTER_COUNT; i++)
        if (strcmp(s, filter_names[i]) == 0)
            return i;
    return -1;
}

static int is_thf(qahrs_filter_t f)
{
    return f == QAHRS_FILTER_THF || f == QAHRS_FILTER_THF_LEARN;
}

int qahrs_filter_self_starting(qahrs_filter_t filter)
{
    return is_thf(filter);
}

int qahrs_filter_available(qahrs_impl_t impl, qahrs_filter_t filter)
{
    if ((unsigned)filter >= QAHRS_FILTER_COUNT)
        return 0;
    switch (impl) {
    case QAHRS_IMPL_FIXED:
        return is_thf(filter) ? QAHRS_REPLAY_HAVE_THF_FIXED : QAHRS_REPLAY_HAVE_FIXED;
    case QAHRS_IMPL_FLOAT:
    case QAHRS_IMPL_DOUBLE:
        return is_thf(filter) ? QAHRS_REPLAY_HAVE_THF_REF : QAHRS_REPLAY_HAVE_FLOAT;
    case QAHRS_IMPL_REF:
        return !is_thf(filter);
    default:
        return 0;
    }
}

int qahrs_impl_available(qahrs_impl_t impl)
{
    for (int f = 0; f < QAHRS_FILTER_COUNT; f++)
        if (qahrs_filter_available(impl, (qahrs_filter_t)f))
            return 1;
    return 0;
}

void qahrs_engine_default_config(qahrs_engine_cfg_t *c)
{
    c->beta = 0.1;
    c->dt = 0.01;
    c->accel_one_g = 1.0;
}

static int fail(qahrs_engine_t *e, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

static int fail(qahrs_engine_t *e, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e->err, sizeof e->err, fmt, ap);
    va_end(ap);
    return -1;
}

/* ------------------------------------------------------------------ fixed point (lib/) */
#if QAHRS_REPLAY_HAVE_FIXED || QAHRS_REPLAY_HAVE_THF_FIXED
/* out-of-range hints name what the user can change: accelerometer and magnetometer can be rescaled
 * (only their direction matters), the gyroscope cannot (its rate is integrated as is), the sample
 * rate comes from the t column's step (or --rate/--dt) */
static int to_fix16(qahrs_engine_t *e, double v, const char *what, fix16_t *out)
{
    if (!(fabs(v) < QAHRS_REPLAY_FIX16_MAX)) {
        if (strcmp(what, "gyroscope") == 0)
            return fail(e,
                        "gyroscope value %g does not fit Q16.16 (|x| < %.0f rad/s); the gyroscope "
                        "cannot be rescaled (its rate is integrated as is): the gx..gz columns "
                        "must be rad/s",
                        v, QAHRS_REPLAY_FIX16_MAX);
        if (strcmp(what, "sample rate") == 0)
            return fail(e,
                        "sample period %g s (the t step, or --rate/--dt) is a rate of %g Hz, which "
                        "does not fit Q16.16 (< %.0f Hz): t must be in seconds and strictly "
                        "increasing by the sample period",
                        e->cfg.dt, v, QAHRS_REPLAY_FIX16_MAX);
        if (strncmp(what, "accelerometer", 13) == 0 || strcmp(what, "magnetometer") == 0)
            return fail(e,
                        "%s value %g does not fit Q16.16 (|x| < %.0f); scale it with "
                        "--accel-scale/--mag-scale (only its direction matters)",
                        what, v, QAHRS_REPLAY_FIX16_MAX);
        return fail(e, "%s value %g does not fit Q16.16 (|x| < %.0f)", what, v,
                    QAHRS_REPLAY_FIX16_MAX);
    }
    *out = (fix16_t)lrint(v * 65536.0);
    return 0;
}

static int vec_fix16(qahrs_engine_t *e, const double v[3], const char *what, qahrs_vec3_t *out)
{
    if (to_fix16(e, v[0], what, &out->x) || to_fix16(e, v[1], what, &out->y) ||
        to_fix16(e, v[2], what, &out->z))
        return -1;
    return 0;
}

static void quat_from_q30(const qahrs_quat_t *qf, double q[4])
{
    q[0] = qf->w / Q30;
    q[1] = qf->x / Q30;
    q[2] = qf->y / Q30;
    q[3] = qf->z / Q30;
}
#endif

#if QAHRS_REPLAY_HAVE_FIXED
static int madgwick_settings(qahrs_engine_t *e, qahrs_madgwick_settings_t *s)
{
    double rate = 1.0 / e->cfg.dt;
    if (to_fix16(e, e->cfg.beta, "beta", &s->beta) ||
        to_fix16(e, rate, "sample rate", &s->sample_rate_hz))
        return -1;
    return 0;
}
#endif

/* ------------------------------------------------------------------ init */

static int init_madgwick(qahrs_engine_t *e)
{
    const double beta = e->cfg.beta, dt = e->cfg.dt;
    switch (e->impl) {
#if QAHRS_REPLAY_HAVE_FIXED
    case QAHRS_IMPL_FIXED: {
        qahrs_madgwick_settings_t s;
        if (madgwick_settings(e, &s))
            return -1;
        int rc = qahrs_madgwick_init(&e->s.fixed, &s);
        if (rc != 0)
            return fail(e, "qahrs_madgwick_init: %s (beta %g, rate %g Hz)", qahrs_strerror(rc),
                        beta, 1.0 / dt);
        return 0;
    }
#endif
#if QAHRS_REPLAY_HAVE_FLOAT
    case QAHRS_IMPL_FLOAT:
        if (qahrs_flt_madgwick_init(&e->s.flt, (float)beta, (float)(1.0 / dt)))
            return fail(e, "qahrs_flt_madgwick_init refused beta %g, rate %g Hz", beta, 1.0 / dt);
        e->s.flt.dt = (float)dt; /* the period itself, not 1/(1/dt) rounded twice */
        return 0;
    case QAHRS_IMPL_DOUBLE:
        if (qahrs_dbl_madgwick_init(&e->s.dbl, beta, 1.0 / dt))
            return fail(e, "qahrs_dbl_madgwick_init refused beta %g, rate %g Hz", beta, 1.0 / dt);
        e->s.dbl.dt = dt;
        return 0;
#endif
    case QAHRS_IMPL_REF:
        qahrs_ref_init(&e->s.ref, beta, dt);
        return 0;
    default:
        return fail(e, "bad engine");
    }
}

static int init_thf(qahrs_engine_t *e)
{
    const int learn = e->filter == QAHRS_FILTER_THF_LEARN;
    const double rate = 1.0 / e->cfg.dt;
    switch (e->impl) {
#if QAHRS_REPLAY_HAVE_THF_FIXED
    case QAHRS_IMPL_FIXED: {
        qahrs_thf_settings_t s = qahrs_thf_default_settings;
        if (to_fix16(e, rate, "sample rate", &s.sample_rate_hz) ||
            to_fix16(e, e->cfg.accel_one_g, "accelerometer 1 g", &s.accel_one_g))
            return -1;
        s.mag_ref = (uint8_t)(learn ? QAHRS_THF_REF_LEARN : QAHRS_THF_REF_FIRST_SAMPLE);
        int rc = qahrs_thf_init(&e->s.thf_fixed, &s);
        if (rc != 0)
            return fail(e, "qahrs_thf_init: %s (rate %g Hz, 1 g = %g)", qahrs_strerror(rc), rate,
                        e->cfg.accel_one_g);
        return 0;
    }
#endif
#if QAHRS_REPLAY_HAVE_THF_REF
    case QAHRS_IMPL_FLOAT: {
        thf_flt_settings_t s;
        thf_flt_default_settings(&s, (float)rate);
        s.learn_ref = learn;
        thf_flt_init(&e->s.thf_flt, &s);
        return 0;
    }
    case QAHRS_IMPL_DOUBLE: {
        thf_dbl_settings_t s;
        thf_dbl_default_settings(&s, rate);
        s.learn_ref = learn;
        thf_dbl_init(&e->s.thf_dbl, &s);
        return 0;
    }
#endif
    default:
        (void)learn;
        (void)rate;
        return fail(e, "bad engine");
    }
}

int qahrs_engine_init(qahrs_engine_t *e, qahrs_impl_t impl, qahrs_filter_t filter,
                      const qahrs_engine_cfg_t *cfg)
{
    memset(e, 0, sizeof *e);
    e->impl = impl;
    e->filter = filter;
    e->cfg = *cfg;
    if ((unsigned)impl >= QAHRS_IMPL_COUNT || (unsigned)filter >= QAHRS_FILTER_COUNT)
        return fail(e, "unknown implementation or filter");
    if (!qahrs_filter_available(impl, filter))
        return fail(e, "filter '%s' of implementation '%s' is not built into this binary",
                    filter_names[filter], impl_names[impl]);
    if (!(cfg->beta >= 0.0) || !isfinite(cfg->beta))
        return fail(e, "beta %g must be >= 0", cfg->beta);
    if (!(cfg->dt > 0.0) || !isfinite(cfg->dt))
        return fail(e, "sample period %g s must be > 0", cfg->dt);
    if (!(cfg->accel_one_g > 0.0) || !isfinite(cfg->accel_one_g))
        return fail(e, "accelerometer 1 g value %g must be > 0", cfg->accel_one_g);
    return is_thf(filter) ? init_thf(e) : init_madgwick(e);
}

int qahrs_engine_set_dt(qahrs_engine_t *e, double dt)
{
    if (!(dt > 0.0) || !isfinite(dt))
        return fail(e, "sample period %g s must be > 0", dt);
    if (dt == e->cfg.dt)
        return 0;
    if (is_thf(e->filter)) {
        if (fabs(dt - e->cfg.dt) > 0.01 * e->cfg.dt)
            return fail(e,
                        "sample period %g s differs from the first one (%g s) by more than 1 %%: "
                        "the tilt-heading filter needs a constant rate (give --rate to impose one)",
                        dt, e->cfg.dt);
        return 0;
    }
    e->cfg.dt = dt;
    switch (e->impl) {
#if QAHRS_REPLAY_HAVE_FIXED
    case QAHRS_IMPL_FIXED: {
        qahrs_madgwick_settings_t s;
        if (madgwick_settings(e, &s))
            return -1;
        int rc = qahrs_madgwick_set_settings(&e->s.fixed, &s);
        if (rc != 0)
            return fail(e, "qahrs_madgwick_set_settings: %s (rate %g Hz)", qahrs_strerror(rc),
                        1.0 / dt);
        return 0;
    }
#endif
#if QAHRS_REPLAY_HAVE_FLOAT
    case QAHRS_IMPL_FLOAT:
        e->s.flt.dt = (float)dt;
        return 0;
    case QAHRS_IMPL_DOUBLE:
        e->s.dbl.dt = dt;
        return 0;
#endif
    case QAHRS_IMPL_REF:
        e->s.ref.dt = dt;
        return 0;
    default:
        return fail(e, "bad engine");
    }
}

int qahrs_engine_set_quat(qahrs_engine_t *e, const double q[4])
{
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (!(n > 0.0) || !isfinite(n))
        return fail(e, "attitude quaternion is zero or not finite");
    if (is_thf(e->filter))
        return fail(e, "the tilt-heading filter sets its own initial attitude");
    switch (e->impl) {
#if QAHRS_REPLAY_HAVE_FIXED
    case QAHRS_IMPL_FIXED: {
        const qahrs_quat_t qf = {
            (qahrs_q30_t)lrint(q[0] / n * Q30), (qahrs_q30_t)lrint(q[1] / n * Q30),
            (qahrs_q30_t)lrint(q[2] / n * Q30), (qahrs_q30_t)lrint(q[3] / n * Q30)};
        int rc = qahrs_madgwick_set_quat(&e->s.fixed, &qf);
        if (rc != 0)
            return fail(e, "qahrs_madgwick_set_quat: %s", qahrs_strerror(rc));
        return 0;
    }
#endif
#if QAHRS_REPLAY_HAVE_FLOAT
    case QAHRS_IMPL_FLOAT: {
        const float qf[4] = {(float)(q[0] / n), (float)(q[1] / n), (float)(q[2] / n),
                             (float)(q[3] / n)};
        if (qahrs_flt_madgwick_set_quat(&e->s.flt, qf))
            return fail(e, "qahrs_flt_madgwick_set_quat refused the attitude");
        return 0;
    }
    case QAHRS_IMPL_DOUBLE: {
        const double qd[4] = {q[0] / n, q[1] / n, q[2] / n, q[3] / n};
        if (qahrs_dbl_madgwick_set_quat(&e->s.dbl, qd))
            return fail(e, "qahrs_dbl_madgwick_set_quat refused the attitude");
        return 0;
    }
#endif
    case QAHRS_IMPL_REF:
        for (int i = 0; i < 4; i++)
            e->s.ref.q[i] = q[i] / n;
        return 0;
    default:
        return fail(e, "bad engine");
    }
}

/* ------------------------------------------------------------------ update */

static int update_thf(qahrs_engine_t *e, const double g[3], const double a[3], const double m[3])
{
    const double mz = (m[0] == 0.0 && m[1] == 0.0 && m[2] == 0.0) ? 1 : 0;
    switch (e->impl) {
#if QAHRS_REPLAY_HAVE_THF_FIXED
    case QAHRS_IMPL_FIXED: {
        qahrs_vec3_t gf, af, mf;
        if (vec_fix16(e, g, "gyroscope", &gf) || vec_fix16(e, a, "accelerometer", &af) ||
            vec_fix16(e, m, "magnetometer", &mf))
            return -1;
        qahrs_thf_update(&e->s.thf_fixed, &gf, &af, mz ? NULL : &mf);
        return 0;
    }
#endif
#if QAHRS_REPLAY_HAVE_THF_REF
    case QAHRS_IMPL_FLOAT: {
        const double k = 1.0 / e->cfg.accel_one_g;
        const float gf[3] = {(float)g[0], (float)g[1], (float)g[2]};
        const float af[3] = {(float)(a[0] * k), (float)(a[1] * k), (float)(a[2] * k)};
        const float mf[3] = {(float)m[0], (float)m[1], (float)m[2]};
        thf_flt_update(&e->s.thf_flt, gf, af, mz ? NULL : mf);
        return 0;
    }
    case QAHRS_IMPL_DOUBLE: {
        const double k = 1.0 / e->cfg.accel_one_g;
        const double ag[3] = {a[0] * k, a[1] * k, a[2] * k};
        thf_dbl_update(&e->s.thf_dbl, g, ag, mz ? NULL : m);
        return 0;
    }
#endif
    default:
        (void)g;
        (void)a;
        (void)mz;
        return fail(e, "bad engine");
    }
}

int qahrs_engine_update(qahrs_engine_t *e, const double g[3], const double a[3], const double m[3])
{
    if (is_thf(e->filter))
        return update_thf(e, g, a, m);
    const int marg = e->filter == QAHRS_FILTER_MARG;
    switch (e->impl) {
#if QAHRS_REPLAY_HAVE_FIXED
    case QAHRS_IMPL_FIXED: {
        qahrs_vec3_t gf, af, mf;
        if (vec_fix16(e, g, "gyroscope", &gf) || vec_fix16(e, a, "accelerometer", &af))
            return -1;
        if (marg) {
            if (vec_fix16(e, m, "magnetometer", &mf))
                return -1;
            qahrs_madgwick_update_marg(&e->s.fixed, &gf, &af, &mf);
        } else {
            qahrs_madgwick_update_imu(&e->s.fixed, &gf, &af);
        }
        return 0;
    }
#endif
#if QAHRS_REPLAY_HAVE_FLOAT
    case QAHRS_IMPL_FLOAT: {
        const float gf[3] = {(float)g[0], (float)g[1], (float)g[2]};
        const float af[3] = {(float)a[0], (float)a[1], (float)a[2]};
        const float mf[3] = {(float)m[0], (float)m[1], (float)m[2]};
        if (marg)
            qahrs_flt_madgwick_update_marg(&e->s.flt, gf, af, mf);
        else
            qahrs_flt_madgwick_update_imu(&e->s.flt, gf, af);
        return 0;
    }
    case QAHRS_IMPL_DOUBLE:
        if (marg)
            qahrs_dbl_madgwick_update_marg(&e->s.dbl, g, a, m);
        else
            qahrs_dbl_madgwick_update_imu(&e->s.dbl, g, a);
        return 0;
#endif
    case QAHRS_IMPL_REF:
        if (marg)
            qahrs_ref_update_marg(&e->s.ref, g, a, m);
        else
            qahrs_ref_update_imu(&e->s.ref, g, a);
        return 0;
    default:
        (void)marg;
        return fail(e, "bad engine");
    }
}

/* ------------------------------------------------------------------ outputs */

void qahrs_engine_quat(const qahrs_engine_t *e, double q[4])
{
    if (is_thf(e->filter)) {
        switch (e->impl) {
#if QAHRS_REPLAY_HAVE_THF_FIXED
        case QAHRS_IMPL_FIXED:
            quat_from_q30(qahrs_thf_quat(&e->s.thf_fixed), q);
            return;
#endif
#if QAHRS_REPLAY_HAVE_THF_REF
        case QAHRS_IMPL_FLOAT:
            for (int i = 0; i < 4; i++)
                q[i] = (double)e->s.thf_flt.q[i];
            return;
        case QAHRS_IMPL_DOUBLE:
            memcpy(q, e->s.thf_dbl.q, 4 * sizeof q[0]);
            return;
#endif
        default:
            q[0] = q[1] = q[2] = q[3] = NAN;
            return;
        }
    }
    switch (e->impl) {
#if QAHRS_REPLAY_HAVE_FIXED
    case QAHRS_IMPL_FIXED:
        quat_from_q30(qahrs_madgwick_quat(&e->s.fixed), q);
        return;
#endif
#if QAHRS_REPLAY_HAVE_FLOAT
    case QAHRS_IMPL_FLOAT:
        for (int i = 0; i < 4; i++)
            q[i] = (double)e->s.flt.q[i];
        return;
    case QAHRS_IMPL_DOUBLE:
        memcpy(q, e->s.dbl.q, 4 * sizeof q[0]);
        return;
#endif
    case QAHRS_IMPL_REF:
        memcpy(q, e->s.ref.q, 4 * sizeof q[0]);
        return;
    default:
        q[0] = q[1] = q[2] = q[3] = NAN;
        return;
    }
}

void qahrs_engine_euler_deg(const qahrs_engine_t *e, double rpy[3])
{
    /* Each implementation's own conversion: lib/'s fixed-point one for the fixed filters, the
     * float twin's for float/double; the tools' double one for the rest. */
#if QAHRS_REPLAY_HAVE_FIXED || QAHRS_REPLAY_HAVE_THF_FIXED
    if (e->impl == QAHRS_IMPL_FIXED) {
        const qahrs_quat_t *qf = NULL;
#if QAHRS_REPLAY_HAVE_FIXED
        if (!is_thf(e->filter))
            qf = qahrs_madgwick_quat(&e->s.fixed);
#endif
#if QAHRS_REPLAY_HAVE_THF_FIXED
        if (is_thf(e->filter))
            qf = qahrs_thf_quat(&e->s.thf_fixed);
#endif
        if (qf) {
            qahrs_euler_t eu;
            qahrs_quat_to_euler_deg(qf, &eu);
            rpy[0] = eu.roll / 65536.0;
            rpy[1] = eu.pitch / 65536.0;
            rpy[2] = eu.yaw / 65536.0;
            return;
        }
    }
#endif
    double q[4];
    qahrs_engine_quat(e, q);
#if QAHRS_REPLAY_HAVE_FLOAT
    if (e->impl == QAHRS_IMPL_FLOAT) {
        const float qf[4] = {(float)q[0], (float)q[1], (float)q[2], (float)q[3]};
        float r[3];
        qahrs_flt_quat_to_euler_deg(qf, r);
        for (int i = 0; i < 3; i++)
            rpy[i] = (double)r[i];
        return;
    }
    if (e->impl == QAHRS_IMPL_DOUBLE) {
        qahrs_dbl_quat_to_euler_deg(q, rpy);
        return;
    }
#endif
    qahrs_replay_euler_deg(q, rpy);
}
