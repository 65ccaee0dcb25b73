/* One interface over every implementation of the filters (qahrs_replay.h). */
#include "qahrs_replay.h"

#include <math.h>
#include <stdarg.h>
#include <string.h>

#if QAHRS_REPLAY_HAVE_FIXED
#include "qahrs/qahrs_error.h"
#include "qahrs/qahrs_euler.h"
#include "qahrs/qahrs_madgwick.h"
#endif
#if QAHRS_REPLAY_HAVE_FLOAT
#include "qahrs_float.h"
#endif

static const char *const impl_names[QAHRS_IMPL_COUNT] = {"fixed", "float", "double", "ref"};
static const char *const filter_names[QAHRS_FILTER_COUNT] = {"imu", "marg"};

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

int qahrs_impl_available(qahrs_impl_t impl)
{
    switch (impl) {
    case QAHRS_IMPL_FIXED:
        return QAHRS_REPLAY_HAVE_FIXED;
    case QAHRS_IMPL_FLOAT:
    case QAHRS_IMPL_DOUBLE:
        return QAHRS_REPLAY_HAVE_FLOAT;
    case QAHRS_IMPL_REF:
        return 1;
    default:
        return 0;
    }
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
#if QAHRS_REPLAY_HAVE_FIXED

static int to_fix16(qahrs_engine_t *e, double v, const char *what, fix16_t *out)
{
    if (!(fabs(v) < QAHRS_REPLAY_FIX16_MAX))
        return fail(e,
                    "%s value %g does not fit Q16.16 (|x| < %.0f); scale accelerometer/magnetometer "
                    "with --accel-scale/--mag-scale (only their direction matters)",
                    what, v, QAHRS_REPLAY_FIX16_MAX);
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

static int fixed_settings(qahrs_engine_t *e, qahrs_madgwick_settings_t *s)
{
    double rate = 1.0 / e->dt;
    if (to_fix16(e, e->beta, "beta", &s->beta) || to_fix16(e, rate, "sample rate", &s->sample_rate_hz))
        return -1;
    return 0;
}
#endif

/* ------------------------------------------------------------------ common */

int qahrs_engine_init(qahrs_engine_t *e, qahrs_impl_t impl, qahrs_filter_t filter, double beta,
                      double dt)
{
    memset(e, 0, sizeof *e);
    e->impl = impl;
    e->filter = filter;
    e->beta = beta;
    e->dt = dt;
    if ((unsigned)impl >= QAHRS_IMPL_COUNT || (unsigned)filter >= QAHRS_FILTER_COUNT)
        return fail(e, "unknown implementation or filter");
    if (!qahrs_impl_available(impl))
        return fail(e, "implementation '%s' is not built into this binary", impl_names[impl]);
    if (!(beta >= 0.0) || !isfinite(beta))
        return fail(e, "beta %g must be >= 0", beta);
    if (!(dt > 0.0) || !isfinite(dt))
        return fail(e, "sample period %g s must be > 0", dt);
    switch (impl) {
#if QAHRS_REPLAY_HAVE_FIXED
    case QAHRS_IMPL_FIXED: {
        qahrs_madgwick_settings_t s;
        if (fixed_settings(e, &s))
            return -1;
        int rc = qahrs_madgwick_init((&e->s.fixed), &s);
        if (rc != 0)
            return fail(e, "qahrs_madgwick_init: %s (beta %g, rate %g Hz)", qahrs_strerror(rc),
                        beta, 1.0 / dt);
        return 0;
    }
#endif
#if QAHRS_REPLAY_HAVE_FLOAT
    case QAHRS_IMPL_FLOAT:
        if (qahrs_flt_madgwick_init((&e->s.flt), (float)beta,
                                    (float)(1.0 / dt)))
            return fail(e, "qahrs_flt_madgwick_init refused beta %g, rate %g Hz", beta, 1.0 / dt);
        /* the period itself, not 1/(1/dt) rounded twice */
        ((&e->s.flt))->dt = (float)dt;
        return 0;
    case QAHRS_IMPL_DOUBLE:
        if (qahrs_dbl_madgwick_init((&e->s.dbl), beta, 1.0 / dt))
            return fail(e, "qahrs_dbl_madgwick_init refused beta %g, rate %g Hz", beta, 1.0 / dt);
        ((&e->s.dbl))->dt = dt;
        return 0;
#endif
    case QAHRS_IMPL_REF:
        qahrs_ref_init((&e->s.ref), beta, dt);
        return 0;
    default:
        return fail(e, "implementation '%s' is not built into this binary", impl_names[impl]);
    }
}

int qahrs_engine_set_dt(qahrs_engine_t *e, double dt)
{
    if (!(dt > 0.0) || !isfinite(dt))
        return fail(e, "sample period %g s must be > 0", dt);
    if (dt == e->dt)
        return 0;
    e->dt = dt;
    switch (e->impl) {
#if QAHRS_REPLAY_HAVE_FIXED
    case QAHRS_IMPL_FIXED: {
        qahrs_madgwick_settings_t s;
        if (fixed_settings(e, &s))
            return -1;
        int rc = qahrs_madgwick_set_settings((&e->s.fixed), &s);
        if (rc != 0)
            return fail(e, "qahrs_madgwick_set_settings: %s (rate %g Hz)", qahrs_strerror(rc),
                        1.0 / dt);
        return 0;
    }
#endif
#if QAHRS_REPLAY_HAVE_FLOAT
    case QAHRS_IMPL_FLOAT:
        ((&e->s.flt))->dt = (float)dt;
        return 0;
    case QAHRS_IMPL_DOUBLE:
        ((&e->s.dbl))->dt = dt;
        return 0;
#endif
    case QAHRS_IMPL_REF:
        ((&e->s.ref))->dt = dt;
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
    switch (e->impl) {
#if QAHRS_REPLAY_HAVE_FIXED
    case QAHRS_IMPL_FIXED: {
        const qahrs_quat_t qf = {(qahrs_q30_t)lrint(q[0] / n * 1073741824.0),
                                 (qahrs_q30_t)lrint(q[1] / n * 1073741824.0),
                                 (qahrs_q30_t)lrint(q[2] / n * 1073741824.0),
                                 (qahrs_q30_t)lrint(q[3] / n * 1073741824.0)};
        int rc = qahrs_madgwick_set_quat((&e->s.fixed), &qf);
        if (rc != 0)
            return fail(e, "qahrs_madgwick_set_quat: %s", qahrs_strerror(rc));
        return 0;
    }
#endif
#if QAHRS_REPLAY_HAVE_FLOAT
    case QAHRS_IMPL_FLOAT: {
        const float qf[4] = {(float)(q[0] / n), (float)(q[1] / n), (float)(q[2] / n),
                             (float)(q[3] / n)};
        if (qahrs_flt_madgwick_set_quat((&e->s.flt), qf))
            return fail(e, "qahrs_flt_madgwick_set_quat refused the attitude");
        return 0;
    }
    case QAHRS_IMPL_DOUBLE: {
        const double qd[4] = {q[0] / n, q[1] / n, q[2] / n, q[3] / n};
        if (qahrs_dbl_madgwick_set_quat((&e->s.dbl), qd))
            return fail(e, "qahrs_dbl_madgwick_set_quat refused the attitude");
        return 0;
    }
#endif
    case QAHRS_IMPL_REF: {
        qahrs_ref_madgwick_t *f = (&e->s.ref);
        for (int i = 0; i < 4; i++)
            f->q[i] = q[i] / n;
        return 0;
    }
    default:
        return fail(e, "bad engine");
    }
}

int qahrs_engine_update(qahrs_engine_t *e, const double g[3], const double a[3], const double m[3])
{
    switch (e->impl) {
#if QAHRS_REPLAY_HAVE_FIXED
    case QAHRS_IMPL_FIXED: {
        qahrs_vec3_t gf, af, mf;
        qahrs_madgwick_t *f = (&e->s.fixed);
        if (vec_fix16(e, g, "gyroscope", &gf) || vec_fix16(e, a, "accelerometer", &af))
            return -1;
        if (e->filter == QAHRS_FILTER_MARG) {
            if (vec_fix16(e, m, "magnetometer", &mf))
                return -1;
            qahrs_madgwick_update_marg(f, &gf, &af, &mf);
        } else {
            qahrs_madgwick_update_imu(f, &gf, &af);
        }
        return 0;
    }
#endif
#if QAHRS_REPLAY_HAVE_FLOAT
    case QAHRS_IMPL_FLOAT: {
        qahrs_flt_madgwick_t *f = (&e->s.flt);
        const float gf[3] = {(float)g[0], (float)g[1], (float)g[2]};
        const float af[3] = {(float)a[0], (float)a[1], (float)a[2]};
        const float mf[3] = {(float)m[0], (float)m[1], (float)m[2]};
        if (e->filter == QAHRS_FILTER_MARG)
            qahrs_flt_madgwick_update_marg(f, gf, af, mf);
        else
            qahrs_flt_madgwick_update_imu(f, gf, af);
        return 0;
    }
    case QAHRS_IMPL_DOUBLE: {
        qahrs_dbl_madgwick_t *f = (&e->s.dbl);
        if (e->filter == QAHRS_FILTER_MARG)
            qahrs_dbl_madgwick_update_marg(f, g, a, m);
        else
            qahrs_dbl_madgwick_update_imu(f, g, a);
        return 0;
    }
#endif
    case QAHRS_IMPL_REF: {
        qahrs_ref_madgwick_t *f = (&e->s.ref);
        if (e->filter == QAHRS_FILTER_MARG)
            qahrs_ref_update_marg(f, g, a, m);
        else
            qahrs_ref_update_imu(f, g, a);
        return 0;
    }
    default:
        return fail(e, "bad engine");
    }
}

void qahrs_engine_quat(const qahrs_engine_t *e, double q[4])
{
    switch (e->impl) {
#if QAHRS_REPLAY_HAVE_FIXED
    case QAHRS_IMPL_FIXED: {
        const qahrs_quat_t *qf = qahrs_madgwick_quat((&e->s.fixed));
        q[0] = qf->w / 1073741824.0;
        q[1] = qf->x / 1073741824.0;
        q[2] = qf->y / 1073741824.0;
        q[3] = qf->z / 1073741824.0;
        return;
    }
#endif
#if QAHRS_REPLAY_HAVE_FLOAT
    case QAHRS_IMPL_FLOAT: {
        const float *qf = ((&e->s.flt))->q;
        for (int i = 0; i < 4; i++)
            q[i] = (double)qf[i];
        return;
    }
    case QAHRS_IMPL_DOUBLE:
        memcpy(q, ((&e->s.dbl))->q, 4 * sizeof q[0]);
        return;
#endif
    case QAHRS_IMPL_REF:
        memcpy(q, ((&e->s.ref))->q, 4 * sizeof q[0]);
        return;
    default:
        q[0] = q[1] = q[2] = q[3] = NAN;
        return;
    }
}

void qahrs_engine_euler_deg(const qahrs_engine_t *e, double rpy[3])
{
    switch (e->impl) {
#if QAHRS_REPLAY_HAVE_FIXED
    case QAHRS_IMPL_FIXED: {
        qahrs_euler_t eu;
        qahrs_quat_to_euler_deg(qahrs_madgwick_quat((&e->s.fixed)), &eu);
        rpy[0] = eu.roll / 65536.0;
        rpy[1] = eu.pitch / 65536.0;
        rpy[2] = eu.yaw / 65536.0;
        return;
    }
#endif
#if QAHRS_REPLAY_HAVE_FLOAT
    case QAHRS_IMPL_FLOAT: {
        float r[3];
        qahrs_flt_quat_to_euler_deg(((&e->s.flt))->q, r);
        for (int i = 0; i < 3; i++)
            rpy[i] = (double)r[i];
        return;
    }
    case QAHRS_IMPL_DOUBLE:
        qahrs_dbl_quat_to_euler_deg(((&e->s.dbl))->q, rpy);
        return;
#endif
    default: {
        double q[4];
        qahrs_engine_quat(e, q);
        qahrs_replay_euler_deg(q, rpy);
        return;
    }
    }
}
