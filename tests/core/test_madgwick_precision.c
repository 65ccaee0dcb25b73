/* Fixed-point Madgwick (qahrs) against the double-precision report reference (same settings, same
 * Q16.16 inputs) on the project simulator's trajectories, with sensor noise and bias:
 * static, slow rotation, 90-degree steps, vigorous motion up to 500 deg/s; IMU and MARG;
 * 59.5, 119 and 952 Hz. Requirement (issue 2): max angle difference <= 0.1 deg, RMS <= 0.05 deg. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <cmocka.h>

#include "core_test_util.h"
#include "qahrs/qahrs_madgwick.h"
#include "qahrs_sim.h"
#include "ref_madgwick_double.h"

#define MAX_DEG 0.1
#define RMS_DEG 0.05

typedef struct {
    double max_deg, rms_deg;
} cmp_result_t;

static const char *scenario_name(qahrs_sim_scenario_t s)
{
    switch (s) {
    case QAHRS_SIM_STATIC: return "static";
    case QAHRS_SIM_SLOW_ROTATION: return "slow rotation";
    case QAHRS_SIM_STEPS_90: return "90-deg steps";
    case QAHRS_SIM_VIGOROUS: return "vigorous 500dps";
    default: return "?";
    }
}

static cmp_result_t run_case(qahrs_sim_scenario_t sc, double rate, double duration, int marg,
                             double beta, uint32_t seed)
{
    qahrs_sim_config_t c;
    qahrs_sim_default_config(&c, sc, rate, duration);
    c.seed = seed;
    c.noise = 1;
    c.gyro_bias_dps[0] = 0.3;
    c.gyro_bias_dps[1] = -0.2;
    c.gyro_bias_dps[2] = 0.15;
    c.accel_bias_g[0] = 0.004;
    c.accel_bias_g[1] = -0.003;
    c.accel_bias_g[2] = 0.002;
    if (sc == QAHRS_SIM_VIGOROUS) {
        c.rate_dps = 500.0;
    }
    size_t n = qahrs_sim_count(&c);
    qahrs_sim_sample_t *s = malloc(n * sizeof *s);
    assert_non_null(s);
    assert_int_equal(qahrs_sim_generate(&c, s, n), (long)n);

    qahrs_madgwick_settings_t st = {dbl_to_fix16(beta), dbl_to_fix16(rate)};
    qahrs_madgwick_t f;
    assert_int_equal(qahrs_madgwick_init(&f, &st), 0);
    ref_madgwick_t r;
    /* same settings: the double filter uses exactly the Q16.16 values the fixed one was given */
    ref_madgwick_init(&r, f16_to_dbl(st.beta), f16_to_dbl(st.sample_rate_hz));

    double sum2 = 0.0, mx = 0.0;
    for (size_t i = 0; i < n; i++) {
        qahrs_vec3_t g, a, m;
        double gd[3], ad[3], md[3];
        vec_from_dbl(s[i].gyro, &g);
        vec_from_dbl(s[i].accel, &a);
        vec_from_dbl(s[i].mag, &m);
        vec_to_dbl(&g, gd);
        vec_to_dbl(&a, ad);
        vec_to_dbl(&m, md);
        if (marg) {
            qahrs_madgwick_update_marg(&f, &g, &a, &m);
            ref_madgwick_marg(&r, gd, ad, md);
        } else {
            qahrs_madgwick_update_imu(&f, &g, &a);
            ref_madgwick_imu(&r, gd, ad);
        }
        double qf[4];
        quat_fix_to_dbl(qahrs_madgwick_quat(&f), qf);
        double d = quat_angle_deg(qf, r.q);
        sum2 += d * d;
        if (d > mx) {
            mx = d;
        }
    }
    free(s);
    cmp_result_t res = {mx, sqrt(sum2 / (double)n)};
    return res;
}

static void check_all(int marg)
{
    const qahrs_sim_scenario_t sc[] = {QAHRS_SIM_STATIC, QAHRS_SIM_SLOW_ROTATION, QAHRS_SIM_STEPS_90,
                                       QAHRS_SIM_VIGOROUS};
    const double rates[] = {59.5, 119.0, 952.0};
    const double betas[] = {0.033, 0.1};
    double worst_max = 0.0, worst_rms = 0.0;
    for (size_t b = 0; b < sizeof betas / sizeof betas[0]; b++) {
        for (size_t i = 0; i < sizeof sc / sizeof sc[0]; i++) {
            for (size_t k = 0; k < sizeof rates / sizeof rates[0]; k++) {
                double dur = rates[k] > 500.0 ? 40.0 : 120.0;
                cmp_result_t r = run_case(sc[i], rates[k], dur, marg, betas[b], 1000u + (uint32_t)i);
                printf("  %-4s beta %.2f %-16s %6.1f Hz %5.0f s: max %.4f deg, RMS %.4f deg\n",
                       marg ? "MARG" : "IMU", betas[b], scenario_name(sc[i]), rates[k], dur,
                       r.max_deg, r.rms_deg);
                if (r.max_deg > worst_max) {
                    worst_max = r.max_deg;
                }
                if (r.rms_deg > worst_rms) {
                    worst_rms = r.rms_deg;
                }
            }
        }
    }
    printf("  %s worst: max %.4f deg (limit %.2f), RMS %.4f deg (limit %.2f)\n",
           marg ? "MARG" : "IMU", worst_max, MAX_DEG, worst_rms, RMS_DEG);
    assert_true(worst_max <= MAX_DEG);
    assert_true(worst_rms <= RMS_DEG);
}

/* Informational: at a high gain and a low rate (beta dt large) the normalised-gradient step makes
 * the filter itself sensitive to tiny perturbations near convergence. Print how far two DOUBLE
 * filters drift apart when one gets rounding-sized (2^-30) noise added every step, next to fixed-vs-double, to show the limit. */
static void test_high_gain_sensitivity_is_reported(void **state)
{
    (void)state;
    const double rates[] = {59.5, 119.0, 952.0};
    for (int marg = 0; marg < 2; marg++) {
        for (size_t k = 0; k < 3; k++) {
            qahrs_sim_config_t c;
            qahrs_sim_default_config(&c, QAHRS_SIM_VIGOROUS, rates[k], 60.0);
            c.seed = 77u;
            c.noise = 1;
            c.rate_dps = 500.0;
            size_t n = qahrs_sim_count(&c);
            qahrs_sim_sample_t *s = malloc(n * sizeof *s);
            assert_non_null(s);
            assert_int_equal(qahrs_sim_generate(&c, s, n), (long)n);
            ref_madgwick_t a, b;
            ref_madgwick_init(&a, 0.5, rates[k]);
            ref_madgwick_init(&b, 0.5, rates[k]);
            double mx = 0.0;
            uint32_t lcg = 12345u;
            for (size_t i = 0; i < n; i++) {
                for (int j = 0; j < 4; j++) { /* +-2^-30 per component and step: rounding-sized */
                    lcg = lcg * 1664525u + 1013904223u;
                    b.q[j] += ((double)(lcg >> 8) / 16777216.0 - 0.5) * 2.0 / 1073741824.0;
                }
                if (marg) {
                    ref_madgwick_marg(&a, s[i].gyro, s[i].accel, s[i].mag);
                    ref_madgwick_marg(&b, s[i].gyro, s[i].accel, s[i].mag);
                } else {
                    ref_madgwick_imu(&a, s[i].gyro, s[i].accel);
                    ref_madgwick_imu(&b, s[i].gyro, s[i].accel);
                }
                double d = quat_angle_deg(a.q, b.q);
                mx = d > mx ? d : mx;
            }
            free(s);
            cmp_result_t r = run_case(QAHRS_SIM_VIGOROUS, rates[k], 60.0, marg, 0.5, 77u);
            printf("  beta 0.5 %s %6.1f Hz: double vs double(+-2^-30 noise per step) max %.4f deg; fixed vs double "
                   "max %.4f deg, RMS %.4f deg (not asserted)\n",
                   marg ? "MARG" : "IMU ", rates[k], mx, r.max_deg, r.rms_deg);
        }
    }
}

static void test_imu_fixed_matches_double_within_0p1_deg(void **state)
{
    (void)state;
    check_all(0);
}

static void test_marg_fixed_matches_double_within_0p1_deg(void **state)
{
    (void)state;
    check_all(1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_imu_fixed_matches_double_within_0p1_deg),
        cmocka_unit_test(test_marg_fixed_matches_double_within_0p1_deg),
        cmocka_unit_test(test_high_gain_sensitivity_is_reported),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
