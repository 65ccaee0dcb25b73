/**
 * @file test_thf.c
 * @brief Tests of the tilt-heading filter (qahrs_thf): simulated scenarios with analytic truth
 * (rest bias, magnet, turn in a disturbed field, slow rotation), the fixed-point filter against the
 * double-precision reference on the BROAD trials, and BROAD accuracy.
 *
 * The scenarios are generated here in double precision: the true attitude is integrated exactly
 * (constant rate per step), the sensors are the true vectors in the sensor frame plus known bias
 * and Gaussian noise from a fixed-seed generator.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "../common/qahrs_test_broad.h"

#include "qahrs/qahrs_error.h"
#include "qahrs/qahrs_thf.h"
#include "thf_broad.h"
#include "thf_run.h"

#define PI  3.14159265358979323846
#define DEG (PI / 180.0)

/* ------------------------------------------------------------------ simulation */

typedef struct {
    double q[4]; /* true attitude, sensor -> NWU */
    double rate_hz;
    double bias[3];                   /* gyro bias rad/s */
    double gyro_scale;                /* 1 + scale error */
    double noise_g, noise_a, noise_m; /* std: rad/s, g, gauss */
    double field[3];                  /* earth field, gauss (NWU) */
    double dist_e[3];                 /* earth-frame field disturbance, gauss */
    uint64_t rng;
} sim_t;

static double urand(sim_t *s)
{
    s->rng = s->rng * 6364136223846793005ULL + 1442695040888963407ULL;
    return ((double)(s->rng >> 11) + 0.5) / 9007199254740992.0;
}

static double gauss(sim_t *s)
{
    double u = urand(s), v = urand(s);
    return sqrt(-2.0 * log(u)) * cos(2.0 * PI * v);
}

static void qmul(const double a[4], const double b[4], double o[4])
{
    double r[4];
    r[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    r[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    r[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    r[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
    memcpy(o, r, sizeof(r));
}

/* v_S = q* v_E q */
static void to_sensor(const double q[4], const double v[3], double o[3])
{
    double w = q[0], x = -q[1], y = -q[2], z = -q[3];
    o[0] =
        (1 - 2 * (y * y + z * z)) * v[0] + 2 * (x * y - w * z) * v[1] + 2 * (x * z + w * y) * v[2];
    o[1] =
        2 * (x * y + w * z) * v[0] + (1 - 2 * (x * x + z * z)) * v[1] + 2 * (y * z - w * x) * v[2];
    o[2] =
        2 * (x * z - w * y) * v[0] + 2 * (y * z + w * x) * v[1] + (1 - 2 * (x * x + y * y)) * v[2];
}

static void sim_init(sim_t *s, double rate_hz, int noise)
{
    memset(s, 0, sizeof(*s));
    s->q[0] = 1;
    s->rate_hz = rate_hz;
    s->gyro_scale = 1;
    if (noise) { /* LSM9DS1-like at ~119 Hz */
        s->noise_g = 0.1 * DEG;
        s->noise_a = 0.002;
        s->noise_m = 0.002;
    }
    s->field[0] = 0.5 * cos(65 * DEG);
    s->field[2] = -0.5 * sin(65 * DEG);
    s->rng = 12345;
}

static fix16_t fx(double v)
{
    return (fix16_t)floor(v * 65536.0 + 0.5);
}

/* one step with body rate w (rad/s): advance the truth, produce the sensor readings */
static void sim_step(sim_t *s, const double w[3], qahrs_vec3_t *g, qahrs_vec3_t *a, qahrs_vec3_t *m)
{
    double dt = 1.0 / s->rate_hz, n = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    double dq[4] = {1, 0, 0, 0}, up[3] = {0, 0, 1}, va[3], vm[3], fe[3];
    int i;
    if (n > 0) {
        double c = cos(n * dt / 2), sn = sin(n * dt / 2) / n;
        dq[0] = c, dq[1] = w[0] * sn, dq[2] = w[1] * sn, dq[3] = w[2] * sn;
    }
    qmul(s->q, dq, s->q);
    to_sensor(s->q, up, va);
    for (i = 0; i < 3; i++) {
        fe[i] = s->field[i] + s->dist_e[i];
    }
    to_sensor(s->q, fe, vm);
    g->x = fx(w[0] * s->gyro_scale + s->bias[0] + s->noise_g * gauss(s));
    g->y = fx(w[1] * s->gyro_scale + s->bias[1] + s->noise_g * gauss(s));
    g->z = fx(w[2] * s->gyro_scale + s->bias[2] + s->noise_g * gauss(s));
    a->x = fx(va[0] + s->noise_a * gauss(s));
    a->y = fx(va[1] + s->noise_a * gauss(s));
    a->z = fx(va[2] + s->noise_a * gauss(s));
    m->x = fx(vm[0] + s->noise_m * gauss(s));
    m->y = fx(vm[1] + s->noise_m * gauss(s));
    m->z = fx(vm[2] + s->noise_m * gauss(s));
}

static void est_q(const qahrs_thf_t *f, double q[4])
{
    const qahrs_quat_t *e = qahrs_thf_quat(f);
    q[0] = e->w / 1073741824.0;
    q[1] = e->x / 1073741824.0;
    q[2] = e->y / 1073741824.0;
    q[3] = e->z / 1073741824.0;
}

/* earth-frame error e = q_est * conj(q_true): signed heading (deg) and total angle (deg) */
static double heading_err(const qahrs_thf_t *f, const sim_t *s, double *total)
{
    double q[4], c[4] = {s->q[0], -s->q[1], -s->q[2], -s->q[3]}, e[4], w;
    est_q(f, q);
    qmul(q, c, e);
    if (e[0] < 0) {
        for (int i = 0; i < 4; i++) {
            e[i] = -e[i];
        }
    }
    w = e[0] > 1 ? 1 : e[0];
    if (total) {
        *total = 2 * acos(w) / DEG;
    }
    return 2 * atan2(e[3], e[0]) / DEG;
}

static qahrs_thf_settings_t settings(double rate_hz)
{
    qahrs_thf_settings_t s = qahrs_thf_default_settings;
    s.sample_rate_hz = fx(rate_hz);
    return s;
}

/* ------------------------------------------------------------------ API */

static void test_init_rejects_bad_settings(void **st)
{
    qahrs_thf_t f;
    qahrs_thf_settings_t s = settings(119);
    (void)st;
    assert_int_equal(qahrs_thf_init(&f, &s), QAHRS_OK);
    assert_int_equal(qahrs_thf_init(NULL, &s), QAHRS_ERR_INVAL);
    assert_int_equal(qahrs_thf_init(&f, NULL), QAHRS_ERR_INVAL);
    s.sample_rate_hz = fx(5);
    assert_int_equal(qahrs_thf_init(&f, &s), QAHRS_ERR_INVAL);
    s.sample_rate_hz = fx(2000);
    assert_int_equal(qahrs_thf_init(&f, &s), QAHRS_ERR_INVAL);
    s = settings(119);
    s.tau_acc_s = fx(-1);
    assert_int_equal(qahrs_thf_init(&f, &s), QAHRS_ERR_INVAL);
    s = settings(119);
    s.tau_mag_s = fx(0.01); /* shorter than two samples */
    assert_int_equal(qahrs_thf_init(&f, &s), QAHRS_ERR_INVAL);
    s = settings(119);
    s.mag_ref = 7;
    assert_int_equal(qahrs_thf_init(&f, &s), QAHRS_ERR_INVAL);
    s = settings(119);
    s.accel_one_g = fx(0.01);
    assert_int_equal(qahrs_thf_init(&f, &s), QAHRS_ERR_INVAL);
    printf("state size %zu bytes (host)\n", sizeof(qahrs_thf_t));
    assert_true(sizeof(qahrs_thf_t) <= 128);
}

/* the first sample sets the attitude: accelerometer exactly up, field along +x */
static void test_initial_attitude_from_first_sample(void **st)
{
    static const double rates[] = {0, 0, 0};
    double axes[][4] = {
        {1, 0, 0, 0}, {0.9, 0.3, -0.2, 0.25}, {0.1, 0.7, 0.6, -0.2}, {0.0, 0.0, 1.0, 0.0}};
    (void)st;
    for (size_t k = 0; k < sizeof(axes) / sizeof(axes[0]); k++) {
        sim_t s;
        qahrs_thf_t f;
        qahrs_thf_settings_t set = settings(119);
        qahrs_vec3_t g, a, m;
        double n = 0, tot;
        sim_init(&s, 119, 0);
        for (int i = 0; i < 4; i++) {
            n += axes[k][i] * axes[k][i];
        }
        for (int i = 0; i < 4; i++) {
            s.q[i] = axes[k][i] / sqrt(n);
        }
        assert_int_equal(qahrs_thf_init(&f, &set), QAHRS_OK);
        sim_step(&s, rates, &g, &a, &m);
        qahrs_thf_update(&f, &g, &a, &m);
        heading_err(&f, &s, &tot);
        printf("initial attitude %zu: error %.5f deg\n", k, tot);
        assert_true(tot < 0.01);
    }
}

/* ------------------------------------------------------------------ rest and bias */

static void test_rest_detects_and_recovers_bias(void **st)
{
    sim_t s;
    qahrs_thf_t f;
    qahrs_thf_settings_t set = settings(119);
    qahrs_vec3_t g, a, m, b;
    const double bias[3] = {0.8 * DEG, -1.3 * DEG, 0.45 * DEG};
    double zero[3] = {0, 0, 0}, move[3] = {0.2, -0.3, 0.5};
    int i, rest_at = -1, moving_rest = 0;
    (void)st;
    sim_init(&s, 119, 1);
    s.q[0] = cos(0.2), s.q[1] = sin(0.2) * 0.6, s.q[2] = sin(0.2) * 0.8;
    memcpy(s.bias, bias, sizeof(bias));
    assert_int_equal(qahrs_thf_init(&f, &set), QAHRS_OK);
    /* 2 s of motion, then 6 s at rest */
    for (i = 0; i < 2 * 119; i++) {
        sim_step(&s, move, &g, &a, &m);
        qahrs_thf_update(&f, &g, &a, &m);
        moving_rest += qahrs_thf_resting(&f);
    }
    for (i = 0; i < 6 * 119; i++) {
        sim_step(&s, zero, &g, &a, &m);
        qahrs_thf_update(&f, &g, &a, &m);
        if (rest_at < 0 && qahrs_thf_resting(&f)) {
            rest_at = i;
        }
    }
    qahrs_thf_gyro_bias(&f, &b);
    printf(
        "rest detected %.2f s after the motion stopped; samples flagged at rest while moving: %d\n",
        rest_at / 119.0, moving_rest);
    printf("bias true (%.4f %.4f %.4f) est (%.4f %.4f %.4f) deg/s\n", bias[0] / DEG, bias[1] / DEG,
           bias[2] / DEG, b.x / 65536.0 / DEG, b.y / 65536.0 / DEG, b.z / 65536.0 / DEG);
    assert_int_equal(moving_rest, 0);
    /* 1.5 s of stillness after the low-pass (tau 0.5 s) has forgotten the motion (~1.4 s) */
    assert_true(rest_at >= (int)(1.5 * 119) - 1 && rest_at <= (int)(3.5 * 119));
    assert_true(fabs(b.x / 65536.0 - bias[0]) < 0.02 * DEG);
    assert_true(fabs(b.y / 65536.0 - bias[1]) < 0.02 * DEG);
    assert_true(fabs(b.z / 65536.0 - bias[2]) < 0.02 * DEG);
    /* motion ends the rest flag */
    for (i = 0; i < 10; i++) {
        sim_step(&s, move, &g, &a, &m);
        qahrs_thf_update(&f, &g, &a, &m);
    }
    assert_int_equal(qahrs_thf_resting(&f), 0);
}

/* ------------------------------------------------------------------ magnetic disturbance */

/* rest 10 s, then a magnet is brought near within 0.25 s (field norm +30 %, horizontal direction
 * turned by ~45 deg) and stays 30 s: the heading must not move by more than 1 deg. */
static double magnet_run(int rejection, int *flagged)
{
    sim_t s;
    qahrs_thf_t f;
    qahrs_thf_settings_t set = settings(119);
    qahrs_vec3_t g, a, m;
    double zero[3] = {0, 0, 0}, worst = 0, F = 0.5, h = F * cos(65 * DEG);
    int i, n_ramp = 30, dist = 0;
    set.mag_rejection = (uint8_t)rejection;
    sim_init(&s, 119, 1);
    s.bias[2] = 0.5 * DEG;
    assert_int_equal(qahrs_thf_init(&f, &set), QAHRS_OK);
    for (i = 0; i < 10 * 119; i++) {
        sim_step(&s, zero, &g, &a, &m);
        qahrs_thf_update(&f, &g, &a, &m);
    }
    for (i = 0; i < 30 * 119; i++) {
        double r = i < n_ramp ? (double)(i + 1) / n_ramp : 1.0, he;
        /* d = 0.2 * field + 0.5 F west: |field + d| = F sqrt(1.2^2 + 0.5^2) = 1.3 F */
        s.dist_e[0] = r * 0.2 * h;
        s.dist_e[1] = r * 0.5 * F;
        s.dist_e[2] = r * 0.2 * s.field[2];
        sim_step(&s, zero, &g, &a, &m);
        qahrs_thf_update(&f, &g, &a, &m);
        he = fabs(heading_err(&f, &s, NULL));
        worst = he > worst ? he : worst;
        dist += qahrs_thf_mag_disturbed(&f);
    }
    if (flagged) {
        *flagged = dist;
    }
    return worst;
}

static void test_magnet_near_moves_heading_less_than_1deg(void **st)
{
    int flagged;
    double with = magnet_run(1, &flagged), without = magnet_run(0, NULL);
    (void)st;
    printf("magnet near (norm +30 %%) for 30 s: worst heading error %.3f deg with rejection, "
           "%.2f deg without; disturbed flag on %d of %d samples\n",
           with, without, flagged, 30 * 119);
    assert_true(with <= 1.0);
    assert_true(without > 10.0); /* the scenario really pulls the heading */
    assert_true(flagged > 29 * 119);
}

/* rest 10 s, field disturbed (earth-fixed offset), 360 deg turn about the vertical in 10 s with a
 * 0.5 % gyro scale error, rest 5 s, the disturbance ends; 30 s later the heading is within 2 deg */
static void test_turn_in_disturbed_field_recovers(void **st)
{
    sim_t s;
    qahrs_thf_t f;
    qahrs_thf_settings_t set = settings(119);
    qahrs_vec3_t g, a, m, ref;
    double zero[3] = {0, 0, 0}, turn[3] = {0, 0, 36 * DEG}, he_end, he_after, worst_after = 0;
    int i, dist_during = 0;
    (void)st;
    sim_init(&s, 119, 1);
    s.gyro_scale = 1.005;
    s.q[0] = cos(0.1), s.q[1] = sin(0.1); /* tilted 11.5 deg about x */
    assert_int_equal(qahrs_thf_init(&f, &set), QAHRS_OK);
    for (i = 0; i < 10 * 119; i++) {
        sim_step(&s, zero, &g, &a, &m);
        qahrs_thf_update(&f, &g, &a, &m);
    }
    s.dist_e[0] = 0.15, s.dist_e[1] = 0.1, s.dist_e[2] = 0.12;
    /* the body z axis is tilted; a body-z rate turns the sensor about a tilted axis, so use an
     * earth-vertical rate expressed in the sensor frame */
    for (i = 0; i < 10 * 119; i++) {
        double up[3] = {0, 0, 1}, wz[3];
        to_sensor(s.q, up, wz);
        turn[0] = 36 * DEG * wz[0], turn[1] = 36 * DEG * wz[1], turn[2] = 36 * DEG * wz[2];
        sim_step(&s, turn, &g, &a, &m);
        qahrs_thf_update(&f, &g, &a, &m);
        dist_during += qahrs_thf_mag_disturbed(&f);
    }
    for (i = 0; i < 5 * 119; i++) {
        sim_step(&s, zero, &g, &a, &m);
        qahrs_thf_update(&f, &g, &a, &m);
        dist_during += qahrs_thf_mag_disturbed(&f);
    }
    he_end = heading_err(&f, &s, NULL);
    s.dist_e[0] = s.dist_e[1] = s.dist_e[2] = 0;
    for (i = 0; i < 30 * 119; i++) {
        sim_step(&s, zero, &g, &a, &m);
        qahrs_thf_update(&f, &g, &a, &m);
        if (i > 20 * 119) {
            double he = fabs(heading_err(&f, &s, NULL));
            worst_after = he > worst_after ? he : worst_after;
        }
    }
    he_after = heading_err(&f, &s, NULL);
    assert_int_equal(qahrs_thf_mag_reference(&f, &ref), QAHRS_OK);
    printf("turn in disturbed field: heading error %.2f deg when the disturbance ends, %.3f deg "
           "30 s later (worst over the last 10 s %.3f); disturbed on %d of %d samples; reference "
           "field %.4f G, dip %.2f deg (true 0.5 G, 65 deg)\n",
           he_end, he_after, worst_after, dist_during, 15 * 119,
           sqrt((double)ref.x * ref.x + (double)ref.z * ref.z) / 65536.0,
           atan2(-(double)ref.z, (double)ref.x) / DEG);
    assert_true(fabs(he_end) > 0.5); /* the turn left a real error to recover from */
    assert_true(worst_after <= 2.0);
    assert_true(dist_during > 14 * 119);
}

/* ------------------------------------------------------------------ slow rotation */

/* 0.05 deg/s about the vertical for 600 s with only the gyro path (no accelerometer, no
 * magnetometer, no rest bias): the 30 deg turn must be reproduced within 1 % */
static void slow_rotation(double rate_hz, double axis_tilt)
{
    sim_t s;
    qahrs_thf_t f;
    qahrs_thf_settings_t set = settings(rate_hz);
    qahrs_vec3_t g, a, m;
    double w[3], est[4], turned, tot;
    long i, n = (long)(600 * rate_hz);
    set.tau_acc_s = 0;
    set.tau_mag_s = 0;
    set.rest_bias = 0;
    sim_init(&s, rate_hz, 0);
    w[0] = 0.05 * DEG * sin(axis_tilt), w[1] = 0, w[2] = 0.05 * DEG * cos(axis_tilt);
    assert_int_equal(qahrs_thf_init(&f, &set), QAHRS_OK);
    {
        double z[3] = {0, 0, 0};
        sim_step(&s, z, &g, &a, &m); /* start: identity */
        qahrs_thf_update(&f, &g, &a, NULL);
    }
    for (i = 0; i < n; i++) {
        sim_step(&s, w, &g, &a, &m);
        qahrs_thf_update(&f, &g, &a, NULL);
    }
    est_q(&f, est);
    turned = 2 * acos(fabs(est[0]) > 1 ? 1 : fabs(est[0])) / DEG;
    heading_err(&f, &s, &tot);
    printf("slow rotation 0.05 deg/s, 600 s at %.1f Hz (axis tilt %.0f deg): turned %.4f deg of "
           "%.4f (%.3f %%), attitude error %.4f deg\n",
           rate_hz, axis_tilt / DEG, turned, 30.0, (turned - 30) / 30 * 100, tot);
    assert_true(fabs(turned - 30.0) < 0.3);
}

static void test_slow_rotation_not_lost(void **st)
{
    (void)st;
    slow_rotation(952, 0);
    slow_rotation(119, 0);
    slow_rotation(59.5, 40 * DEG);
}

/* ------------------------------------------------------------------ BROAD */

static const char *broad_or_skip(void)
{
    const char *d = thf_broad_dir();
    if (!d) {
        QAHRS_TEST_BROAD_ABSENT("no %s in QAHRS_BROAD_DIR", thf_broad_trials[0]);
    }
    return d;
}

/* fixed point vs double reference of the same design: total RMSE within 0.05 deg per trial */
static void test_broad_fixed_matches_double(void **st)
{
    const char *dir = broad_or_skip();
    double worst = 0;
    (void)st;
    printf("%-50s %9s %9s %9s %9s\n", "trial (total RMSE deg)", "dbl-first", "fix-first",
           "dbl-learn", "fix-learn");
    for (int t = 0; thf_broad_trials[t]; t++) {
        thf_trial_t tr;
        thf_err_t e[4];
        double r[4];
        assert_int_equal(thf_trial_load(&tr, dir, thf_broad_trials[t]), 0);
        assert_int_equal(thf_run(&tr, 0, &e[0]), 0);
        assert_int_equal(thf_run(&tr, 4, &e[1]), 0);
        assert_int_equal(thf_run(&tr, 1, &e[2]), 0);
        assert_int_equal(thf_run(&tr, 5, &e[3]), 0);
        for (int v = 0; v < 4; v++) {
            r[v] = thf_err_rmse(&e[v], 0);
        }
        printf("%-50s %9.3f %9.3f %9.3f %9.3f\n", thf_broad_trials[t], r[0], r[1], r[2], r[3]);
        worst = fmax(worst, fmax(fabs(r[0] - r[1]), fabs(r[2] - r[3])));
        thf_trial_free(&tr);
    }
    printf("largest |fixed - double|: %.4f deg (limit 0.05)\n", worst);
    assert_true(worst <= 0.05);
}

/* Mean total RMSE over the nine trials, asserted against the targets. */
static void test_broad_accuracy(void **st)
{
    static const struct {
        double factor;
        int variant;
        double target, limit;
        const char *what;
    } cases[] = {
        {1.0, 4, 2.1, 2.1, "285.7 Hz, first-sample reference"},
        {1.0, 5, 2.7, 2.7, "285.7 Hz, learned reference"},
        {2.4, 4, 2.3, 2.3, "~119 Hz, first-sample reference"},
        {4.8, 4, 2.3, 2.3, "~59.5 Hz, first-sample reference"},
    };
    const char *dir = broad_or_skip();
    (void)st;
    for (size_t c = 0; c < sizeof(cases) / sizeof(cases[0]); c++) {
        double sum = 0;
        int n = 0;
        for (int t = 0; thf_broad_trials[t]; t++) {
            thf_trial_t t0, tr;
            thf_err_t e;
            assert_int_equal(thf_trial_load(&t0, dir, thf_broad_trials[t]), 0);
            if (cases[c].factor > 1) {
                assert_int_equal(thf_trial_decimate(&t0, cases[c].factor, &tr), 0);
                thf_trial_free(&t0);
            } else {
                tr = t0;
            }
            assert_int_equal(thf_run(&tr, cases[c].variant, &e), 0);
            sum += thf_err_rmse(&e, 0);
            n++;
            thf_trial_free(&tr);
        }
        printf("BROAD mean total RMSE, fixed point, %s: %.3f deg (issue target %.2f: %s; "
               "asserted <= %.2f)\n",
               cases[c].what, sum / n, cases[c].target,
               sum / n <= cases[c].target ? "met" : "NOT MET", cases[c].limit);
        assert_true(sum / n <= cases[c].limit);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_init_rejects_bad_settings),
        cmocka_unit_test(test_initial_attitude_from_first_sample),
        cmocka_unit_test(test_rest_detects_and_recovers_bias),
        cmocka_unit_test(test_magnet_near_moves_heading_less_than_1deg),
        cmocka_unit_test(test_turn_in_disturbed_field_recovers),
        cmocka_unit_test(test_slow_rotation_not_lost),
        cmocka_unit_test(test_broad_fixed_matches_double),
        cmocka_unit_test(test_broad_accuracy),
    };
    return qahrs_test_broad_exit(cmocka_run_group_tests(tests, NULL, NULL));
}
