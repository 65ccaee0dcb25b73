/*
 * The example firmware's calibration-mode sampling at every loop rate it can run at (14.9 ..
 * 952 Hz), on the host, against double-precision truth: does the loop rate change the quality of
 * the calibration a by-hand session gives?
 *
 * Replayed here as app_magcal_tick() (port/avr/examples/thesis/app_magcal.c) does it, with the
 * same lib/ code (qahrs_magcal is bit-exact between host and AVR): every loop tick reads the
 * latest magnetometer sample (the LSM9DS1's own 80 Hz, hard iron included: offset registers 0)
 * and either offers it (qahrs_magcal_offer) or, when the previous tick accepted one, sums it
 * (qahrs_magcal_finish); the session ends at APP_MAGCAL_SAMPLES accepted samples or
 * at "magcal end" after 120 s of rotation. The magnetometer data of a session are the same at
 * every rate (qahrs_sim HAND_ROTATION at 80 Hz, +-45 deg tilt, test_firmware_sim's distortion
 * and noise), so only the offer pattern differs: 30 sessions per rate.
 * Checked per rate, with issue 7's figures for hand-style sessions: every session passes the
 * gate, heading RMS (all headings, level and 30 deg tilts) median <= 0.6 deg, 90th percentile
 * <= 1.0 deg, none worse than 2 deg.
 * Measured 2026-12-21 (heading RMS median / 90th percentile / max, mean accepted samples):
 * 14.9 Hz 0.314 / 0.472 / 0.651 deg (811), 59.5 Hz 0.232 / 0.470 / 0.666 (1462), 119 Hz and
 * faster 0.244 / 0.431 / 0.612 (1477; from 119 Hz on, a loop faster than the 80 Hz
 * magnetometer, the sessions come out identical). No rate dependence beyond sampling noise;
 * test_firmware_sim checks the real firmware at 59.5 and 119 Hz in simavr.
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

#include "app_config.h"
#include "heading_check.h"
#include "qahrs/qahrs_magcal.h"
#include "qahrs_sim.h"

#define MAG_HZ     80.0   /* APP_MAG_ODR */
#define LSB_GAUSS  0.00014 /* +-4 gauss */
#define T_START    2.0    /* "magcal" sent (the board at rest until then) */
#define T_HAND     120.0  /* rotation by hand; "magcal end" 0.5 s before its end */
#define N_SESSIONS 30

/* still T_START s (level), then T_HAND s by hand; the magnetometer's samples at 80 Hz */
static qahrs_sim_sample_t *session_data(uint32_t seed, size_t *n_out)
{
    qahrs_sim_config_t c[2];
    size_t n[2];
    qahrs_sim_default_config(&c[0], QAHRS_SIM_STATIC, MAG_HZ, T_START);
    qahrs_sim_default_config(&c[1], QAHRS_SIM_HAND_ROTATION, MAG_HZ, T_HAND);
    for (int k = 0; k < 2; k++) {
        c[k].noise = 1;
        hc_other_iron(&c[k]); /* test_firmware_sim's distortion (heading_check.c) */
        c[k].seed = seed + (uint32_t)k;
        c[k].q0 = (qahrs_sim_quat_t){1, 0, 0, 0};
        n[k] = qahrs_sim_count(&c[k]);
    }
    qahrs_sim_sample_t *s = calloc(n[0] + n[1], sizeof *s);
    assert_non_null(s);
    assert_int_equal(qahrs_sim_generate(&c[0], s, n[0]), (long)n[0]);
    assert_int_equal(qahrs_sim_generate(&c[1], s + n[0], n[1]), (long)n[1]);
    *n_out = n[0] + n[1];
    return s;
}

/* raw counts in accel/gyro axes as the driver returns them (die X reversed and back) */
static void raw_counts(const qahrs_sim_sample_t *s, int16_t raw[3])
{
    raw[0] = (int16_t)-floor(-s->mag[0] / LSB_GAUSS + 0.5);
    raw[1] = (int16_t)floor(s->mag[1] / LSB_GAUSS + 0.5);
    raw[2] = (int16_t)floor(s->mag[2] / LSB_GAUSS + 0.5);
}

/* the session at loop rate `hz`, as app_magcal_tick() runs it; returns the solve's code */
static int run_session(const qahrs_sim_sample_t *s, size_t n, double hz, qahrs_magcal_result_t *r,
                       long *ticks)
{
    static const qahrs_magcal_config_t cfg = {140u, {3200u, 3200u, 4100u}}; /* as app_magcal.c */
    qahrs_magcal_t mc;
    qahrs_magcal_work_t work;
    assert_int_equal(qahrs_magcal_start(&mc, 0), 0);
    *ticks = 0;
    for (long j = (long)ceil(T_START * hz); (double)j / hz < T_START + T_HAND - 0.5; j++) {
        size_t k = (size_t)floor((double)j / hz * MAG_HZ); /* latest magnetometer sample */
        int16_t raw[3];
        qahrs_magcal_progress_t p;
        assert_true(k < n);
        raw_counts(&s[k], raw);
        (*ticks)++;
        if (qahrs_magcal_finish(&mc) == 0) {
            (void)qahrs_magcal_offer(&mc, raw);
            continue;
        }
        assert_int_equal(qahrs_magcal_progress(&mc, &p), 0);
        if (p.accepted >= APP_MAGCAL_SAMPLES || p.full) {
            break;
        }
    }
    (void)qahrs_magcal_finish(&mc);
    memset(r, 0, sizeof *r);
    return qahrs_magcal_solve(&mc, &cfg, &work, r);
}

/* Heading RMS (deg) of m = S (raw - h) against the sessions' distortion and field (qahrs_sim's
 * default), headings 0..350 step 10 at level and 30 deg roll or pitch either way (heading_check.c,
 * as test_firmware_sim checks the device's calibration) */
static double heading_rms(const qahrs_magcal_result_t *r)
{
    qahrs_sim_config_t c;
    double S[3][3], h[3];
    qahrs_sim_default_config(&c, QAHRS_SIM_HAND_ROTATION, MAG_HZ, T_HAND);
    hc_other_iron(&c);
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            S[i][j] = r->s[i][j] / 1073741824.0;
        }
        h[i] = r->h[i] / 65536.0;
    }
    return hc_heading_rms(&c, S, h, 30.0);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static void test_session_quality_at_every_loop_rate(void **state)
{
    (void)state;
    static const double rates[] = {14.9, 59.5, 119.0, 238.0, 476.0, 952.0};
    enum { NR = sizeof rates / sizeof rates[0] };
    static double rms[NR][N_SESSIONS];
    static double acc[NR], ended[NR];
    for (int s = 0; s < N_SESSIONS; s++) {
        size_t n;
        qahrs_sim_sample_t *data = session_data(500u + 10u * (uint32_t)s, &n);
        for (int i = 0; i < NR; i++) {
            qahrs_magcal_result_t r;
            long ticks;
            int rc = run_session(data, n, rates[i], &r, &ticks);
            if (rc != QAHRS_OK) {
                printf("  %.1f Hz, session %d: solve rc=%d\n", rates[i], s, rc);
            }
            assert_int_equal(rc, QAHRS_OK);
            rms[i][s] = heading_rms(&r);
            acc[i] += r.n;
            ended[i] += (double)ticks / rates[i];
        }
        free(data);
    }
    printf("  loop Hz | accepted (mean) | session s (mean) | heading RMS median  p90    max\n");
    for (int i = 0; i < NR; i++) {
        qsort(rms[i], N_SESSIONS, sizeof rms[i][0], cmp_double);
        double med = rms[i][N_SESSIONS / 2], p90 = rms[i][(N_SESSIONS * 9) / 10];
        double mx = rms[i][N_SESSIONS - 1];
        printf("  %7.1f | %15.0f | %16.1f | %18.3f %6.3f %6.3f\n", rates[i], acc[i] / N_SESSIONS,
               ended[i] / N_SESSIONS, med, p90, mx);
        assert_true(med <= 0.6);
        assert_true(p90 <= 1.0);
        assert_true(mx <= 2.0);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_session_quality_at_every_loop_rate),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
