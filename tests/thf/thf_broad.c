/**
 * @file thf_broad.c
 * @brief BROAD loader and error metric (see the README next to the data for the metric).
 */
#define _POSIX_C_SOURCE 200809L
#include "thf_broad.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

const char *const thf_broad_trials[] = {
    "02_undisturbed_slow_rotation_B.csv.gz",
    "07_undisturbed_fast_rotation_B.csv.gz",
    "09_undisturbed_fast_rotation_with_breaks_B.csv.gz",
    "11_undisturbed_slow_translation_B.csv.gz",
    "16_undisturbed_fast_translation_B.csv.gz",
    "25_disturbed_tapping_B.csv.gz",
    "27_disturbed_phone_vibration_B.csv.gz",
    "29_disturbed_stationary_magnet_B.csv.gz",
    "33_disturbed_attached_magnet_2cm.csv.gz",
    NULL,
};

const char *thf_broad_dir(void)
{
    const char *d = getenv("QAHRS_BROAD_DIR");
    struct stat st;
    char first[1024];
    if (!d || !*d || stat(d, &st) != 0 || !S_ISDIR(st.st_mode)) {
        return NULL;
    }
    /* a directory without the trials (e.g. an empty one) counts as absent too */
    snprintf(first, sizeof(first), "%s/%s", d, thf_broad_trials[0]);
    if (stat(first, &st) != 0) {
        return NULL;
    }
    return d;
}

static int alloc(thf_trial_t *t, size_t n)
{
    t->n = n;
    t->gyr = malloc(3 * n * sizeof(double));
    t->acc = malloc(3 * n * sizeof(double));
    t->mag = malloc(3 * n * sizeof(double));
    t->qref = malloc(4 * n * sizeof(double));
    t->move = malloc(n);
    return (t->gyr && t->acc && t->mag && t->qref && t->move) ? 0 : -1;
}

void thf_trial_free(thf_trial_t *t)
{
    free(t->gyr);
    free(t->acc);
    free(t->mag);
    free(t->qref);
    free(t->move);
    memset(t, 0, sizeof(*t));
}

int thf_trial_load(thf_trial_t *t, const char *dir, const char *name)
{
    char cmd[1024], line[1024];
    size_t cap = 65536, n = 0;
    FILE *p;
    memset(t, 0, sizeof(*t));
    snprintf(cmd, sizeof(cmd), "gzip -dc '%s/%s'", dir, name);
    p = popen(cmd, "r");
    if (!p) {
        return -1;
    }
    if (alloc(t, cap) != 0) {
        pclose(p);
        return -1;
    }
    if (!fgets(line, sizeof(line), p)) { /* header */
        pclose(p);
        return -1;
    }
    while (fgets(line, sizeof(line), p)) {
        double v[15];
        char *s = line, *e;
        int i;
        for (i = 0; i < 15; i++) {
            v[i] = strtod(s, &e); /* accepts "nan" */
            if (e == s) {
                break;
            }
            s = (*e == ',') ? e + 1 : e;
        }
        if (i < 15) {
            continue;
        }
        if (n == cap) {
            thf_trial_t bigger;
            size_t k;
            if (alloc(&bigger, 2 * cap) != 0) {
                pclose(p);
                return -1;
            }
            for (k = 0; k < n; k++) {
                memcpy(&bigger.gyr[3 * k], &t->gyr[3 * k], 3 * sizeof(double));
                memcpy(&bigger.acc[3 * k], &t->acc[3 * k], 3 * sizeof(double));
                memcpy(&bigger.mag[3 * k], &t->mag[3 * k], 3 * sizeof(double));
                memcpy(&bigger.qref[4 * k], &t->qref[4 * k], 4 * sizeof(double));
                bigger.move[k] = t->move[k];
            }
            thf_trial_free(t);
            *t = bigger;
            cap *= 2;
        }
        memcpy(&t->gyr[3 * n], &v[1], 3 * sizeof(double));
        memcpy(&t->acc[3 * n], &v[4], 3 * sizeof(double));
        memcpy(&t->mag[3 * n], &v[7], 3 * sizeof(double));
        memcpy(&t->qref[4 * n], &v[10], 4 * sizeof(double));
        t->move[n] = v[14] > 0.5;
        n++;
    }
    if (pclose(p) != 0 || n < 2) {
        thf_trial_free(t);
        return -1;
    }
    t->n = n;
    t->rate_hz = 285.714;
    return 0;
}

int thf_trial_decimate(const thf_trial_t *in, double factor, thf_trial_t *out)
{
    size_t m = (size_t)floor((double)(in->n - 1) / factor), j;
    if (factor < 1 || alloc(out, m) != 0) {
        return -1;
    }
    out->rate_hz = in->rate_hz / factor;
    for (j = 0; j < m; j++) {
        /* input sample i carries the rate over (i-1, i]; output j covers (j f, (j+1) f] */
        double a = (double)j * factor, b = (double)(j + 1) * factor, g[3] = {0, 0, 0};
        size_t i, end = (size_t)llround(b);
        int c;
        if (end >= in->n) {
            end = in->n - 1;
        }
        for (i = (size_t)floor(a) + 1; (double)i - 1 < b && i < in->n; i++) {
            double lo = fmax(a, (double)i - 1), hi = fmin(b, (double)i);
            if (hi > lo) {
                for (c = 0; c < 3; c++) {
                    g[c] += (hi - lo) * in->gyr[3 * i + c];
                }
            }
        }
        for (c = 0; c < 3; c++) {
            out->gyr[3 * j + c] = g[c] / factor;
            out->acc[3 * j + c] = in->acc[3 * end + c];
            out->mag[3 * j + c] = in->mag[3 * end + c];
        }
        memcpy(&out->qref[4 * j], &in->qref[4 * end], 4 * sizeof(double));
        out->move[j] = in->move[end];
    }
    return 0;
}

void thf_err_add(thf_err_t *e, const double q[4], const double r[4])
{
    const double c = sqrt(0.5);
    double qe[4], ee[4], w;
    int i;
    for (i = 0; i < 4; i++) {
        if (isnan(r[i])) {
            return;
        }
    }
    /* q_enu = [cos45, 0, 0, sin45] * q_nwu */
    qe[0] = c * q[0] - c * q[3];
    qe[1] = c * q[1] - c * q[2];
    qe[2] = c * q[2] + c * q[1];
    qe[3] = c * q[3] + c * q[0];
    /* e = qe * conj(r) */
    ee[0] = qe[0] * r[0] + qe[1] * r[1] + qe[2] * r[2] + qe[3] * r[3];
    ee[1] = -qe[0] * r[1] + qe[1] * r[0] - qe[2] * r[3] + qe[3] * r[2];
    ee[2] = -qe[0] * r[2] + qe[1] * r[3] + qe[2] * r[0] - qe[3] * r[1];
    ee[3] = -qe[0] * r[3] - qe[1] * r[2] + qe[2] * r[1] + qe[3] * r[0];
    w = fabs(ee[0]);
    if (w > 1) {
        w = 1;
    }
    {
        double tot = 2 * acos(w) * 180 / 3.14159265358979323846;
        double head = 2 * atan(fabs(ee[3] / ee[0])) * 180 / 3.14159265358979323846;
        double s = sqrt(ee[0] * ee[0] + ee[3] * ee[3]);
        double inc = 2 * acos(s > 1 ? 1 : s) * 180 / 3.14159265358979323846;
        e->sum_tot += tot * tot;
        e->sum_head += head * head;
        e->sum_inc += inc * inc;
        e->n++;
    }
}

double thf_err_rmse(const thf_err_t *e, int which)
{
    double s = which == 0 ? e->sum_tot : which == 1 ? e->sum_head : e->sum_inc;
    return e->n ? sqrt(s / (double)e->n) : (double)NAN;
}
