/**
 * @file thf_run.c
 * @brief Variant runner for the BROAD evaluation (reference and fixed-point filter).
 */
#include "thf_run.h"

#include <math.h>
#include <string.h>

#include "thf_ref_dbl.h"
#include "thf_ref_flt.h"
#ifdef THF_HAVE_FIXED
#include "qahrs/qahrs_thf.h"
#endif

#define G_SI 9.80665

static const char *const names[THF_RUN_VARIANTS] = {"dbl-first", "dbl-learn", "flt-first",
                                                    "flt-learn", "fix-first", "fix-learn"};

const char *thf_run_variant_name(int v)
{
    return (v >= 0 && v < THF_RUN_VARIANTS) ? names[v] : "?";
}

#ifdef THF_HAVE_FIXED
static fix16_t to_fix(double x)
{
    double r = floor(x * 65536.0 + 0.5);
    if (r > 2147483647.0) {
        r = 2147483647.0;
    }
    if (r < -2147483648.0) {
        r = -2147483648.0;
    }
    return (fix16_t)r;
}
#endif

int thf_run_q(const thf_trial_t *t, int v, thf_err_t *e, double *q_out)
{
    size_t i;
    memset(e, 0, sizeof(*e));
    if (v == 0 || v == 1) {
        thf_dbl_settings_t s;
        thf_dbl_t f;
        thf_dbl_default_settings(&s, t->rate_hz);
        s.learn_ref = v == 1;
        thf_dbl_init(&f, &s);
        for (i = 0; i < t->n; i++) {
            double a[3] = {t->acc[3 * i] / G_SI, t->acc[3 * i + 1] / G_SI,
                           t->acc[3 * i + 2] / G_SI};
            thf_dbl_update(&f, &t->gyr[3 * i], a, &t->mag[3 * i]);
            if (t->move[i]) {
                thf_err_add(e, f.q, &t->qref[4 * i]);
            }
            if (q_out) {
                memcpy(&q_out[4 * i], f.q, sizeof(f.q));
            }
        }
        return 0;
    }
    if (v == 2 || v == 3) {
        thf_flt_settings_t s;
        thf_flt_t f;
        thf_flt_default_settings(&s, (float)t->rate_hz);
        s.learn_ref = v == 3;
        thf_flt_init(&f, &s);
        for (i = 0; i < t->n; i++) {
            float g[3], a[3], m[3];
            double q[4];
            int c;
            for (c = 0; c < 3; c++) {
                g[c] = (float)t->gyr[3 * i + c];
                a[c] = (float)(t->acc[3 * i + c] / G_SI);
                m[c] = (float)t->mag[3 * i + c];
            }
            thf_flt_update(&f, g, a, m);
            for (c = 0; c < 4; c++) {
                q[c] = (double)f.q[c];
            }
            if (t->move[i]) {
                thf_err_add(e, q, &t->qref[4 * i]);
            }
            if (q_out) {
                memcpy(&q_out[4 * i], q, sizeof(q));
            }
        }
        return 0;
    }
#ifdef THF_HAVE_FIXED
    if (v == 4 || v == 5) {
        qahrs_thf_settings_t s = qahrs_thf_default_settings;
        qahrs_thf_t f;
        s.sample_rate_hz = to_fix(t->rate_hz);
        s.accel_one_g = to_fix(G_SI);
        s.mag_ref = v == 5 ? QAHRS_THF_REF_LEARN : QAHRS_THF_REF_FIRST_SAMPLE;
        if (qahrs_thf_init(&f, &s) != 0) {
            return -1;
        }
        for (i = 0; i < t->n; i++) {
            qahrs_vec3_t g = {to_fix(t->gyr[3 * i]), to_fix(t->gyr[3 * i + 1]),
                              to_fix(t->gyr[3 * i + 2])};
            qahrs_vec3_t a = {to_fix(t->acc[3 * i]), to_fix(t->acc[3 * i + 1]),
                              to_fix(t->acc[3 * i + 2])};
            qahrs_vec3_t m = {to_fix(t->mag[3 * i]), to_fix(t->mag[3 * i + 1]),
                              to_fix(t->mag[3 * i + 2])};
            const qahrs_quat_t *qq;
            double q[4];
            qahrs_thf_update(&f, &g, &a, &m);
            qq = qahrs_thf_quat(&f);
            q[0] = qq->w / 1073741824.0;
            q[1] = qq->x / 1073741824.0;
            q[2] = qq->y / 1073741824.0;
            q[3] = qq->z / 1073741824.0;
            if (t->move[i]) {
                thf_err_add(e, q, &t->qref[4 * i]);
            }
            if (q_out) {
                memcpy(&q_out[4 * i], q, sizeof(q));
            }
        }
        return 0;
    }
#endif
    return -1;
}
