/*
 * Magnetometer calibration (qahrs_magcal): exactness of the streamed sums, degenerate input,
 * heading accuracy over simulated sessions (100 each), and the quality gate.
 * Reference: the true field and distortion of the generator (double precision), not the code.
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

#include "magcal_session.h"
#if defined(MAGCAL_HAVE_SIM) && MAGCAL_HAVE_SIM
#include "qahrs_sim.h"
#endif
#include "qahrs/qahrs_magcal.h"
#include "qahrs/qahrs_magmodel.h"
#include "qahrs/qahrs_units.h"

#define SESSIONS 100
#define MAXOFF   4800

static int16_t g_raw[MAXOFF][3];
static const qahrs_magcal_config_t g_cfg = QAHRS_MAGCAL_CONFIG_LSM9DS1_4GS;

typedef struct {
    int rc;
    double heading_rms;
    qahrs_magcal_result_t res;
    uint16_t n;
} outcome_t;

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double pct(double *v, int n, double p)
{
    qsort(v, (size_t)n, sizeof(double), cmp_d);
    return v[(int)floor(p * (n - 1) + 0.5)];
}

static void result_to_double(const qahrs_magcal_result_t *r, double S[3][3], double h[3])
{
    int i, j;
    for (i = 0; i < 3; i++) {
        for (j = 0; j < 3; j++) {
            S[i][j] = r->s[i][j] / 1073741824.0;
        }
        h[i] = r->h[i] / 65536.0;
    }
}

static int g_varied; /* 1: random field 0.25..0.65 G and dip 0..75 deg instead of 0.5 G / 65 */

static outcome_t run_session(uint64_t seed, const ms_session_t *ses, double eval_tilt)
{
    ms_rng_t rng;
    ms_sensor_t sen;
    qahrs_magcal_t mc;
    qahrs_magcal_work_t work;
    outcome_t o;
    size_t k;
    memset(&o, 0, sizeof(o));
    ms_seed(&rng, seed);
    ms_random_sensor(&rng, &sen);
    if (g_varied) {
        double f = 0.25 + 0.4 * ms_uniform(&rng);
        int i;
        for (i = 0; i < 3; i++) {
            sen.h[i] *= f / sen.field;
        }
        sen.field = f;
        sen.dip_deg = 75.0 * ms_uniform(&rng);
    }
    ms_generate(&rng, &sen, ses, g_raw);
    qahrs_magcal_start(&mc, 0);
    for (k = 0; k < ses->offered; k++) {
        int rc = qahrs_magcal_add(&mc, g_raw[k]);
        assert_true(rc >= 0);
    }
    o.n = mc.n;
    o.rc = qahrs_magcal_solve(&mc, &g_cfg, &work, &o.res);
    if (o.rc == QAHRS_OK || o.rc == QAHRS_ERR_MAGCAL_COVERAGE || o.rc == QAHRS_ERR_MAGCAL_QUALITY) {
        double S[3][3], h[3];
        result_to_double(&o.res, S, h);
        o.heading_rms = ms_heading_rms(&sen, S, h, eval_tilt);
    } else {
        o.heading_rms = 180.0;
    }
    return o;
}

typedef struct {
    const char *name;
    ms_session_t ses;
    double eval_tilt;
    double med_max, p90_max; /* <0: not an accuracy case */
    int expect_reject;       /* 1: every session must be rejected by the gate */
} scenario_t;

static double g_worst_accepted = 0.0;

static void run_scenario(const scenario_t *sc, uint64_t seed0)
{
    double hr[SESSIONS], hr_acc[SESSIONS];
    int n_acc = 0, n_cov = 0, n_qual = 0, n_other = 0, n_literal = 0, i;
    double nsum = 0;
    double unc_h = 0, unc_s = 0, rms = 0, unc_ha = 0, unc_sa = 0;
    for (i = 0; i < SESSIONS; i++) {
        outcome_t o = run_session(seed0 + (uint64_t)i, &sc->ses, sc->eval_tilt);
        hr[i] = o.heading_rms;
        nsum += o.n;
        if (o.rc == QAHRS_OK) {
            hr_acc[n_acc++] = o.heading_rms;
            if (o.heading_rms > g_worst_accepted) {
                g_worst_accepted = o.heading_rms;
            }
            assert_true(o.res.valid);
            /* the literal rule: <= 1 % along the mean field direction too (not gated,
             * see qahrs_magcal.h) */
            if (o.res.hard_unc_axial_pct <= ((fix16_t)1 << 16) &&
                o.res.soft_unc_axial_pct <= ((fix16_t)1 << 16)) {
                n_literal++;
            }
        } else if (o.rc == QAHRS_ERR_MAGCAL_COVERAGE) {
            n_cov++;
        } else if (o.rc == QAHRS_ERR_MAGCAL_QUALITY) {
            n_qual++;
        } else {
            n_other++;
        }
        unc_h += o.res.hard_unc_pct / 65536.0;
        unc_s += o.res.soft_unc_pct / 65536.0;
        unc_ha += o.res.hard_unc_axial_pct / 65536.0;
        unc_sa += o.res.soft_unc_axial_pct / 65536.0;
        if (getenv("MAGCAL_VERBOSE")) {
            printf(
                "  %3d rc %3d n %4u head %.3f unc h %.2f s %.2f ax h %.2f s %.2f rms %.2f F %.3f "
                "ratio %.2f\n",
                i, o.rc, o.n, o.heading_rms, o.res.hard_unc_pct / 65536.0,
                o.res.soft_unc_pct / 65536.0, o.res.hard_unc_axial_pct / 65536.0,
                o.res.soft_unc_axial_pct / 65536.0, o.res.rms_mgauss / 65536.0,
                o.res.field_gauss / 65536.0, o.res.axis_ratio / 65536.0);
        }
        rms += o.res.rms_mgauss / 65536.0;
    }
    {
        double med = pct(hr, SESSIONS, 0.5), p90 = pct(hr, SESSIONS, 0.9), mx = hr[SESSIONS - 1];
        double worst_acc = 0;
        for (i = 0; i < n_acc; i++) {
            if (hr_acc[i] > worst_acc) {
                worst_acc = hr_acc[i];
            }
        }
        printf("[magcal] %-26s n=%6.0f heading RMS median %.3f p90 %.3f max %.3f deg | gate: "
               "ok %3d coverage %3d quality %3d other %d, worst accepted %.3f deg | mean unc "
               "hard %.2f%% soft %.2f%% (along the mean field: %.2f%% %.2f%%) rms %.2f mG | "
               "accepted that also meet <= 1 %% along the field (literal issue rule): %d\n",
               sc->name, nsum / SESSIONS, med, p90, mx, n_acc, n_cov, n_qual, n_other, worst_acc,
               unc_h / SESSIONS, unc_s / SESSIONS, unc_ha / SESSIONS, unc_sa / SESSIONS,
               rms / SESSIONS, n_literal);
        fflush(stdout);
        if (sc->med_max > 0) {
            assert_true(med <= sc->med_max);
            assert_true(p90 <= sc->p90_max);
        }
        assert_true(worst_acc <= 2.0);
        if (sc->expect_reject) {
            assert_int_equal(n_acc, 0);
        }
    }
}

static void test_full_coverage_heading(void **state)
{
    scenario_t sc = {"full coverage (2047)", {MS_FULL, 0, 80, 2047, 0}, 30, 0.10, 0.15, 0};
    (void)state;
    run_scenario(&sc, 1000);
}

static void test_full_coverage_200_samples(void **state)
{
    scenario_t sc = {"full coverage (200)", {MS_FULL, 0, 80, 200, 0}, 30, 0.20, 1e9, 0};
    (void)state;
    run_scenario(&sc, 2000);
}

static void test_hand_style_heading(void **state)
{
    scenario_t sc = {"hand +-30 deg, 60 s", {MS_HAND, 30, 80, 4800, 0}, 30, 0.6, 1.0, 0};
    (void)state;
    run_scenario(&sc, 3000);
}

static void test_gate_rejects_flat(void **state)
{
    scenario_t sc = {"flat (heading only)", {MS_FLAT, 0, 80, 3200, 0}, 0, -1, -1, 1};
    (void)state;
    run_scenario(&sc, 4000);
}

static void test_gate_rejects_band10(void **state)
{
    scenario_t sc = {"band +-10 deg", {MS_HAND, 10, 80, 3200, 0}, 10, -1, -1, 1};
    (void)state;
    run_scenario(&sc, 5000);
}

static void test_gate_rejects_disturbed(void **state)
{
    scenario_t sc = {"magnet 80 mG mid-session", {MS_FULL, 0, 80, 2047, 0.08}, 30, -1, -1, 1};
    (void)state;
    run_scenario(&sc, 6000);
}

static void test_varied_field_and_dip(void **state)
{
    scenario_t full = {"full, 0.25-0.65 G, dip 0-75", {MS_FULL, 0, 80, 2047, 0}, 30, 0.15, 0.30, 0};
    scenario_t hand = {"hand, 0.25-0.65 G, dip 0-75", {MS_HAND, 30, 80, 4800, 0}, 30, -1, -1, 0};
    (void)state;
    g_varied = 1;
    run_scenario(&full, 7000);
    run_scenario(&hand, 8000);
    g_varied = 0;
}

#if defined(MAGCAL_HAVE_SIM) && MAGCAL_HAVE_SIM
/* The project simulator's by-hand session (qahrs_sim HAND_ROTATION, its own motion model and
 * 2 mgauss noise), with this test's random soft and hard iron and 0.14 mgauss/LSB quantisation. */
static void test_hand_rotation_project_simulator(void **state)
{
    static qahrs_sim_sample_t smp[9601];
    const qahrs_magcal_config_t cfg = {140u, {2000u, 2000u, 2000u}};
    double hr[SESSIONS], worst_acc = 0.0, nsum = 0.0;
    int i, n_acc = 0;
    (void)state;
    for (i = 0; i < SESSIONS; i++) {
        ms_rng_t rng;
        ms_sensor_t sen;
        qahrs_sim_config_t c;
        qahrs_magcal_t mc;
        qahrs_magcal_work_t work;
        qahrs_magcal_result_t res;
        long n, k;
        int rc, a, b;
        ms_seed(&rng, 9000 + (uint64_t)i);
        ms_random_sensor(&rng, &sen);
        qahrs_sim_default_config(&c, QAHRS_SIM_HAND_ROTATION, 80.0, 120.0);
        c.seed = 100u + (uint32_t)i;
        c.tilt_deg = 30.0;
        c.noise = 1;
        for (a = 0; a < 3; a++) {
            c.hard_iron_gauss[a] = sen.h[a];
            for (b = 0; b < 3; b++) {
                c.soft_iron[a][b] = sen.w[a][b];
            }
        }
        sen.field = c.field_gauss;
        sen.dip_deg = c.dip_deg;
        n = qahrs_sim_generate(&c, smp, sizeof smp / sizeof smp[0]);
        assert_true(n > 9000);
        qahrs_magcal_start(&mc, 0);
        for (k = 0; k < n; k++) {
            int16_t raw[3];
            for (a = 0; a < 3; a++) {
                raw[a] = (int16_t)floor(smp[k].mag[a] / sen.lsb + 0.5);
            }
            assert_true(qahrs_magcal_add(&mc, raw) >= 0);
        }
        nsum += mc.n;
        rc = qahrs_magcal_solve(&mc, &cfg, &work, &res);
        assert_true(rc == QAHRS_OK || rc == QAHRS_ERR_MAGCAL_COVERAGE ||
                    rc == QAHRS_ERR_MAGCAL_QUALITY);
        {
            double S[3][3], h[3];
            result_to_double(&res, S, h);
            hr[i] = ms_heading_rms(&sen, S, h, 30);
        }
        if (rc == QAHRS_OK) {
            n_acc++;
            if (hr[i] > worst_acc) {
                worst_acc = hr[i];
            }
        }
    }
    {
        double med = pct(hr, SESSIONS, 0.5), p90 = pct(hr, SESSIONS, 0.9);
        printf("[magcal] %-26s n=%6.0f heading RMS median %.3f p90 %.3f max %.3f deg | gate: ok "
               "%3d, worst accepted %.3f deg\n",
               "qahrs_sim HAND_ROTATION 120s", nsum / SESSIONS, med, p90, hr[SESSIONS - 1], n_acc,
               worst_acc);
        if (worst_acc > g_worst_accepted) {
            g_worst_accepted = worst_acc;
        }
        assert_true(med <= 0.6);
        assert_true(p90 <= 1.0);
        assert_true(worst_acc <= 2.0);
    }
}
#endif

static void test_gate_worst_accepted(void **state)
{
    (void)state;
    printf("[magcal] worst heading RMS of any accepted session so far: %.3f deg (limit 2)\n",
           g_worst_accepted);
    assert_true(g_worst_accepted <= 2.0);
}

/* The sums equal the exact integer moments (computed here independently) and do not depend on
 * the order of the samples after the first. */
static void test_sums_exact_and_order_independent(void **state)
{
    ms_rng_t rng;
    ms_sensor_t sen;
    ms_session_t ses = {MS_FULL, 0, 80, 500, 0};
    qahrs_magcal_t a, b;
    int64_t ref[35];
    int k, i;
    (void)state;
    ms_seed(&rng, 77);
    ms_random_sensor(&rng, &sen);
    ms_generate(&rng, &sen, &ses, g_raw);
    qahrs_magcal_start(&a, 1);
    qahrs_magcal_start(&b, 1);
    for (k = 0; k < 500; k++) {
        assert_int_equal(qahrs_magcal_add(&a, g_raw[k]), 1);
    }
    assert_int_equal(qahrs_magcal_add(&b, g_raw[0]), 1);
    for (k = 499; k >= 1; k--) {
        assert_int_equal(qahrs_magcal_add(&b, g_raw[k]), 1);
    }
    assert_memory_equal(a.s4, b.s4, sizeof(a.s4));
    assert_memory_equal(a.s3, b.s3, sizeof(a.s3));
    assert_memory_equal(a.s2, b.s2, sizeof(a.s2));
    assert_memory_equal(a.s1, b.s1, sizeof(a.s1));
    memset(ref, 0, sizeof(ref));
    for (k = 0; k < 500; k++) {
        int64_t u[3];
        int idx = 0, d, ea, eb;
        for (i = 0; i < 3; i++) {
            u[i] = (int64_t)llround(((double)g_raw[k][i] - g_raw[0][i]) / 16.0 + 1e-9);
        }
        for (d = 0; d <= 4; d++) {
            for (ea = d; ea >= 0; ea--) {
                for (eb = d - ea; eb >= 0; eb--) {
                    int ec = d - ea - eb;
                    int64_t p = 1;
                    for (i = 0; i < ea; i++)
                        p *= u[0];
                    for (i = 0; i < eb; i++)
                        p *= u[1];
                    for (i = 0; i < ec; i++)
                        p *= u[2];
                    ref[idx++] += p;
                }
            }
        }
    }
    assert_int_equal(a.n, 500);
    for (i = 0; i < 3; i++)
        assert_true(ref[1 + i] == a.s1[i]);
    for (i = 0; i < 6; i++)
        assert_true(ref[4 + i] == a.s2[i]);
    for (i = 0; i < 10; i++)
        assert_true(ref[10 + i] == (int64_t)a.s3[i].hi * 4294967296LL + a.s3[i].lo);
    for (i = 0; i < 15; i++)
        assert_true(ref[20 + i] == (int64_t)a.s4[i].hi * 4294967296LL + a.s4[i].lo);
    printf("[magcal] state size %zu bytes on this host\n", sizeof(qahrs_magcal_t));
}

/* The sampling in parts (offer, then one step per loop iteration) gives the sums, count and
 * coverage of qahrs_magcal_add() for the same readings, with skipped and out-of-range readings in
 * the stream; 4 parts per accepted sample; while one waits, offer() skips and solve() refuses. */
static void test_parts_equal_add(void **state)
{
    ms_rng_t rng;
    ms_sensor_t sen;
    ms_session_t ses = {MS_HAND, 30, 80, 1200, 0};
    qahrs_magcal_t a, b;
    qahrs_magcal_work_t w;
    qahrs_magcal_result_t res;
    const qahrs_magcal_config_t cfg = QAHRS_MAGCAL_CONFIG_LSM9DS1_4GS;
    int k, accepted = 0, skipped = 0, ranged = 0;
    (void)state;
    ms_seed(&rng, 4321);
    ms_random_sensor(&rng, &sen);
    ms_generate(&rng, &sen, &ses, g_raw);
    for (k = 100; k < 1200; k += 97) { /* a dwell (skipped) and a reading out of range */
        g_raw[k][0] = g_raw[k - 1][0];
        g_raw[k][1] = g_raw[k - 1][1];
        g_raw[k][2] = g_raw[k - 1][2];
        if (k % 2 == 0) {
            g_raw[k + 1][1] = (int16_t)(g_raw[0][1] + (g_raw[0][1] > 0 ? -16400 : 16400));
        }
    }
    qahrs_magcal_start(&a, 0);
    qahrs_magcal_start(&b, 0);
    for (k = 0; k < 1200; k++) {
        int rc_a = qahrs_magcal_add(&a, g_raw[k]);
        int rc_b = qahrs_magcal_offer(&b, g_raw[k]);
        int parts = 0;
        assert_int_equal(rc_b, rc_a);
        if (rc_b == 1) {
            assert_int_equal(qahrs_magcal_offer(&b, g_raw[(k + 7) % 1200]), 0); /* waits */
            assert_int_equal(qahrs_magcal_solve(&b, &cfg, &w, &res), QAHRS_ERR_STATE);
            while (qahrs_magcal_step(&b) == 1) {
                parts++;
            }
            accepted++;
        }
        skipped += rc_b == 0;
        ranged += rc_b == QAHRS_ERR_RANGE;
        assert_int_equal(parts, rc_b == 1 ? 4 : 0);
        assert_int_equal(qahrs_magcal_step(&b), 0);
    }
    assert_true(accepted > 200 && skipped > 5 && ranged > 3);
    assert_memory_equal(a.s1, b.s1, sizeof(a.s1));
    assert_memory_equal(a.s2, b.s2, sizeof(a.s2));
    assert_memory_equal(a.s34, b.s34, sizeof(a.s34));
    assert_int_equal(a.n, b.n);
    assert_int_equal(a.bins, b.bins);
    assert_int_equal(a.rejected, b.rejected);
    assert_memory_equal(a.last, b.last, sizeof(a.last));
    /* finish() does what is left: one step, then the rest */
    assert_int_equal(qahrs_magcal_offer(&b, g_raw[5]), 1);
    assert_int_equal(qahrs_magcal_step(&b), 1);
    assert_int_equal(qahrs_magcal_finish(&b), 1);
    assert_int_equal(qahrs_magcal_finish(&b), 0);
    assert_int_equal(qahrs_magcal_add(&a, g_raw[5]), 1);
    assert_memory_equal(a.s34, b.s34, sizeof(a.s34));
    assert_int_equal(qahrs_magcal_step(NULL), QAHRS_ERR_INVAL);
    assert_int_equal(qahrs_magcal_finish(NULL), QAHRS_ERR_INVAL);
    assert_int_equal(qahrs_magcal_offer(NULL, g_raw[0]), QAHRS_ERR_INVAL);
    assert_int_equal(qahrs_magcal_offer(&b, NULL), QAHRS_ERR_INVAL);
    printf("[magcal] in parts: %d accepted (4 steps each), %d skipped, %d out of range: the same "
           "sums as add()\n",
           accepted, skipped, ranged);
}

static void test_acceptance_rule(void **state)
{
    qahrs_magcal_t mc;
    int16_t r[3] = {1000, -2000, 3000};
    (void)state;
    qahrs_magcal_start(&mc, 0);
    assert_int_equal(mc.min_step, 143);
    assert_int_equal(qahrs_magcal_add(&mc, r), 1);
    r[0] += 142;
    assert_int_equal(qahrs_magcal_add(&mc, r), 0); /* below 20 mG on every axis */
    r[1] -= 143;
    assert_int_equal(qahrs_magcal_add(&mc, r), 1);
    r[2] = 3000 + 16400; /* beyond 16 * 1023.5 counts from the first reading */
    assert_int_equal(qahrs_magcal_add(&mc, r), QAHRS_ERR_RANGE);
    assert_int_equal(mc.n, 2);
    assert_int_equal(qahrs_magcal_add(NULL, r), QAHRS_ERR_INVAL);
}

static void test_degenerate_input(void **state)
{
    qahrs_magcal_t mc;
    qahrs_magcal_work_t w;
    qahrs_magcal_result_t res;
    int16_t r[3];
    int k;
    (void)state;
    /* too few */
    qahrs_magcal_start(&mc, 0);
    for (k = 0; k < 20; k++) {
        r[0] = (int16_t)(3000 * cos(k * 0.3));
        r[1] = (int16_t)(3000 * sin(k * 0.3));
        r[2] = (int16_t)(200 * k);
        qahrs_magcal_add(&mc, r);
    }
    assert_int_equal(qahrs_magcal_solve(&mc, &g_cfg, &w, &res), QAHRS_ERR_DEGENERATE);
    /* identical samples */
    qahrs_magcal_start(&mc, 0);
    r[0] = 100, r[1] = 200, r[2] = 300;
    for (k = 0; k < 500; k++) {
        qahrs_magcal_add(&mc, r);
    }
    assert_int_equal(mc.n, 1);
    assert_int_equal(qahrs_magcal_solve(&mc, &g_cfg, &w, &res), QAHRS_ERR_DEGENERATE);
    /* identical samples with min_step 1 (all accepted? no: nothing moved) */
    /* planar: a circle in the z = const plane */
    qahrs_magcal_start(&mc, 0);
    for (k = 0; k < 400; k++) {
        r[0] = (int16_t)floor(3500 * cos(k * 0.05) + 0.5);
        r[1] = (int16_t)floor(3500 * sin(k * 0.05) + 0.5);
        r[2] = -2000;
        qahrs_magcal_add(&mc, r);
    }
    assert_true(mc.n > 100);
    assert_int_equal(qahrs_magcal_solve(&mc, &g_cfg, &w, &res), QAHRS_ERR_DEGENERATE);
    /* planar but tilted (x + y + z = const): not an ellipsoid either */
    qahrs_magcal_start(&mc, 0);
    for (k = 0; k < 400; k++) {
        double c = 3500 * cos(k * 0.05), s = 3500 * sin(k * 0.05);
        r[0] = (int16_t)floor(c / sqrt(2) + s / sqrt(6) + 0.5);
        r[1] = (int16_t)floor(-c / sqrt(2) + s / sqrt(6) + 0.5);
        r[2] = (int16_t)floor(-2 * s / sqrt(6) + 0.5);
        qahrs_magcal_add(&mc, r);
    }
    k = qahrs_magcal_solve(&mc, &g_cfg, &w, &res);
    printf("[magcal] tilted plane -> %d (%s)\n", k, qahrs_strerror(k));
    assert_true(k == QAHRS_ERR_DEGENERATE || k == QAHRS_ERR_MAGCAL_COVERAGE);
    assert_int_equal(qahrs_magcal_solve(NULL, &g_cfg, &w, &res), QAHRS_ERR_INVAL);
}

/* Arbitrary input never crashes, overflows (UBSan) or yields an unexplained code: uniform noise
 * in a cube, a line, two clusters, a sphere plus wild outliers, tiny and huge spheres. */
static void test_solve_robust_to_arbitrary_input(void **state)
{
    ms_rng_t rng;
    qahrs_magcal_t mc;
    qahrs_magcal_work_t w;
    qahrs_magcal_result_t res;
    int t, k, counts[64] = {0};
    (void)state;
    ms_seed(&rng, 555);
    for (t = 0; t < 600; t++) {
        int kind = t % 6, n = 30 + (int)(ms_uniform(&rng) * 2100), rc;
        double scale = 50.0 + ms_uniform(&rng) * 16000.0;
        double c0[3], d[3];
        for (k = 0; k < 3; k++) {
            c0[k] = (ms_uniform(&rng) - 0.5) * 20000.0;
            d[k] = ms_normal(&rng);
        }
        qahrs_magcal_start(&mc, (uint16_t)(1 + (t % 3) * 100));
        for (k = 0; k < n; k++) {
            double v[3];
            int16_t r[3];
            int a;
            for (a = 0; a < 3; a++) {
                double x = ms_normal(&rng), y = ms_uniform(&rng) - 0.5;
                switch (kind) {
                case 0:
                    v[a] = c0[a] + y * 2 * scale;
                    break; /* cube */
                case 1:
                    v[a] = c0[a] + d[a] * y * scale;
                    break; /* line */
                case 2:
                    v[a] = c0[a] + (k & 1 ? scale : -scale) * 0.3 + x * 30;
                    break; /* clusters */
                default:
                    v[a] = x;
                    break;
                }
            }
            if (kind >= 3) { /* sphere (with outliers for kind 4, tiny for 5) */
                double nn = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
                double rad = kind == 5 ? 20.0 + 40.0 * ms_uniform(&rng) : scale * 0.45;
                for (a = 0; a < 3; a++) {
                    v[a] = c0[a] * 0.3 + v[a] / nn * rad;
                    if (kind == 4 && ms_uniform(&rng) < 0.05) {
                        v[a] += (ms_uniform(&rng) - 0.5) * 30000.0;
                    }
                }
            }
            for (a = 0; a < 3; a++) {
                double c = floor(v[a] + 0.5);
                r[a] = (int16_t)(c > 32767 ? 32767 : c < -32768 ? -32768 : c);
            }
            rc = qahrs_magcal_add(&mc, r);
            assert_true(rc == 0 || rc == 1 || rc == QAHRS_ERR_RANGE);
        }
        rc = qahrs_magcal_solve(&mc, &g_cfg, &w, &res);
        assert_true(rc == QAHRS_OK || rc == QAHRS_ERR_DEGENERATE ||
                    rc == QAHRS_ERR_MAGCAL_COVERAGE || rc == QAHRS_ERR_MAGCAL_QUALITY);
        assert_int_equal(res.valid, rc == QAHRS_OK);
        if (kind != 3) {
            assert_true(rc != QAHRS_OK); /* only the clean spheres may pass the gate */
        }
        counts[-rc]++;
    }
    printf("[magcal] 600 arbitrary sessions: ok %d, degenerate %d, coverage %d, quality %d\n",
           counts[0], counts[-QAHRS_ERR_DEGENERATE], counts[-QAHRS_ERR_MAGCAL_COVERAGE],
           counts[-QAHRS_ERR_MAGCAL_QUALITY]);
}

/* apply() and the MATLAB form agree with the result read in double precision. */
static void test_apply_and_matlab_form(void **state)
{
    ms_session_t ses = {MS_FULL, 0, 80, 2047, 0};
    outcome_t o = run_session(42, &ses, 30);
    double S[3][3], h[3];
    fix16_t m[3], A[3][3], b[3];
    int16_t raw[3] = {1234, -4321, 2222};
    int i, j;
    (void)state;
    assert_int_equal(o.rc, QAHRS_OK);
    result_to_double(&o.res, S, h);
    assert_int_equal(qahrs_magcal_apply(&o.res, &g_cfg, raw, m), QAHRS_OK);
    assert_int_equal(qahrs_magcal_to_matlab(&o.res, &g_cfg, A, b), QAHRS_OK);
    for (i = 0; i < 3; i++) {
        double ref = 0, mat = 0;
        for (j = 0; j < 3; j++) {
            ref += S[i][j] * (raw[j] - h[j]) * 0.14e-3;
            /* MATLAB: corrected(row) = (u - b) * A, column i */
            mat += (raw[j] * 0.14e-3 - b[j] / 65536.0) * (A[j][i] / 65536.0);
        }
        assert_true(fabs(m[i] / 65536.0 - ref) < 3e-5);
        assert_true(fabs(mat - ref) < 2e-4);
    }
    {
        /* the core's model built from the result, fed with qahrs_units_mag() gauss */
        qahrs_magmodel_t mm;
        qahrs_vec3_t u, out;
        assert_int_equal(qahrs_magcal_to_model(&o.res, &g_cfg, &mm), QAHRS_OK);
        qahrs_units_mag(QAHRS_MAG_FS_4GS, raw, &u);
        assert_int_equal(qahrs_magmodel_apply(&mm, &u, &out), QAHRS_OK);
        for (i = 0; i < 3; i++) {
            double ref = 0;
            for (j = 0; j < 3; j++) {
                ref += S[i][j] * (raw[j] - h[j]) * 0.14e-3;
            }
            assert_true(fabs((&out.x)[i] / 65536.0 - ref) < 1e-4);
        }
    }
    {
        double det = S[0][0] * (S[1][1] * S[2][2] - S[1][2] * S[2][1]) -
                     S[0][1] * (S[1][0] * S[2][2] - S[1][2] * S[2][0]) +
                     S[0][2] * (S[1][0] * S[2][1] - S[1][1] * S[2][0]);
        assert_true(fabs(det - 1.0) < 1e-4);
        assert_true(fabs(S[0][1] - S[1][0]) < 1e-6);
    }
    printf("[magcal] field %.4f G (true 0.5 x det(W)^(1/3)), rms %.2f mG (noise %.2f), unc hard "
           "%.3f%% soft %.3f%%, axis ratio %.3f\n",
           o.res.field_gauss / 65536.0, o.res.rms_mgauss / 65536.0, o.res.noise_mgauss / 65536.0,
           o.res.hard_unc_pct / 65536.0, o.res.soft_unc_pct / 65536.0, o.res.axis_ratio / 65536.0);
}

/* CRC against the published check value; record round trip; every single corrupted byte and a
 * wrong version are refused. */
static void test_record_roundtrip_and_crc(void **state)
{
    static const uint8_t check[] = "123456789";
    ms_session_t ses = {MS_FULL, 0, 80, 500, 0};
    outcome_t o = run_session(43, &ses, 30);
    uint8_t rec[QAHRS_MAGCAL_RECORD_BYTES], bad[QAHRS_MAGCAL_RECORD_BYTES];
    qahrs_magcal_result_t back;
    uint16_t lsb = 0;
    unsigned k;
    (void)state;
    assert_int_equal(qahrs_magcal_crc16(check, 9), 0x29B1); /* CRC-16/CCITT-FALSE check */
    assert_int_equal(o.rc, QAHRS_OK);
    assert_int_equal(qahrs_magcal_record_pack(&o.res, 140, rec), QAHRS_OK);
    assert_int_equal(qahrs_magcal_record_unpack(rec, &back, &lsb), QAHRS_OK);
    assert_int_equal(lsb, 140);
    assert_memory_equal(back.s, o.res.s, sizeof back.s);
    assert_memory_equal(back.h, o.res.h, sizeof back.h);
    assert_int_equal(back.field_gauss, o.res.field_gauss);
    assert_int_equal(back.valid, 1);
    for (k = 0; k < QAHRS_MAGCAL_RECORD_BYTES; k++) {
        memcpy(bad, rec, sizeof bad);
        bad[k] ^= 0x01;
        assert_int_equal(qahrs_magcal_record_unpack(bad, &back, &lsb), QAHRS_ERR_MAGCAL_RECORD);
    }
    memcpy(bad, rec, sizeof bad);
    bad[2] = QAHRS_MAGCAL_RECORD_VERSION + 1;
    {
        uint16_t crc = qahrs_magcal_crc16(bad, QAHRS_MAGCAL_RECORD_BYTES - 2);
        bad[58] = (uint8_t)crc;
        bad[59] = (uint8_t)(crc >> 8);
    }
    assert_int_equal(qahrs_magcal_record_unpack(bad, &back, &lsb), QAHRS_ERR_MAGCAL_RECORD);
    memset(bad, 0xFF, sizeof bad); /* blank EEPROM */
    assert_int_equal(qahrs_magcal_record_unpack(bad, &back, &lsb), QAHRS_ERR_MAGCAL_RECORD);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sums_exact_and_order_independent),
        cmocka_unit_test(test_parts_equal_add),
        cmocka_unit_test(test_acceptance_rule),
        cmocka_unit_test(test_degenerate_input),
        cmocka_unit_test(test_apply_and_matlab_form),
        cmocka_unit_test(test_record_roundtrip_and_crc),
        cmocka_unit_test(test_solve_robust_to_arbitrary_input),
        cmocka_unit_test(test_full_coverage_heading),
        cmocka_unit_test(test_full_coverage_200_samples),
        cmocka_unit_test(test_hand_style_heading),
        cmocka_unit_test(test_gate_rejects_flat),
        cmocka_unit_test(test_gate_rejects_band10),
        cmocka_unit_test(test_gate_rejects_disturbed),
        cmocka_unit_test(test_varied_field_and_dip),
#if defined(MAGCAL_HAVE_SIM) && MAGCAL_HAVE_SIM
        cmocka_unit_test(test_hand_rotation_project_simulator),
#endif
        cmocka_unit_test(test_gate_worst_accepted),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
