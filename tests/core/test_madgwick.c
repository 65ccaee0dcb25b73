/* Madgwick filter behaviour: settings validation, runtime rate/gain, fall-backs for zero vectors,
 * convergence to the true attitude, and the widely copied MadgwickAHRS.c bx/bz error: that code
 * differs from the report's (double) filter, qahrs matches the report. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <cmocka.h>

#include "core_test_util.h"
#include "qahrs/qahrs_error.h"
#include "qahrs/qahrs_madgwick.h"
#include "qahrs_sim.h"
#include "ref_madgwick_double.h"

static void test_settings_are_validated(void **state)
{
    (void)state;
    qahrs_madgwick_t f;
    qahrs_madgwick_settings_t s = {dbl_to_fix16(0.1), dbl_to_fix16(119.0)};
    assert_int_equal(qahrs_madgwick_init(NULL, &s), QAHRS_ERR_INVAL);
    assert_int_equal(qahrs_madgwick_init(&f, NULL), QAHRS_ERR_INVAL);
    s.beta = -1;
    assert_int_equal(qahrs_madgwick_init(&f, &s), QAHRS_ERR_INVAL);
    s.beta = dbl_to_fix16(0.1);
    s.sample_rate_hz = dbl_to_fix16(0.5);
    assert_int_equal(qahrs_madgwick_init(&f, &s), QAHRS_ERR_INVAL);
    s.sample_rate_hz = dbl_to_fix16(10.0);
    s.beta = dbl_to_fix16(2.6); /* beta dt > 1/4 */
    assert_int_equal(qahrs_madgwick_init(&f, &s), QAHRS_ERR_INVAL);
    s.beta = dbl_to_fix16(2.5);
    assert_int_equal(qahrs_madgwick_init(&f, &s), QAHRS_OK);
    assert_int_equal(qahrs_madgwick_init(&f, &qahrs_madgwick_default_settings), QAHRS_OK);
    assert_int_equal(qahrs_madgwick_quat(&f)->w, QAHRS_Q30_ONE);
    /* internal formats: dt/2 and beta dt in Q2.30, against double */
    assert_true(fabs(q30_to_dbl(f.half_dt_q) - 0.5 / 119.0) < 1e-9);
    assert_true(fabs(q30_to_dbl(f.beta_q) - f16_to_dbl(6554) / 119.0) < 1e-9);
    qahrs_quat_t z = {0, 0, 0, 0};
    assert_int_equal(qahrs_madgwick_set_quat(&f, &z), QAHRS_ERR_DEGENERATE);
    qahrs_quat_t q = {QAHRS_Q30_ONE / 2, QAHRS_Q30_ONE / 2, 0, 0};
    assert_int_equal(qahrs_madgwick_set_quat(&f, &q), QAHRS_OK);
    assert_true(fabs(q30_to_dbl(qahrs_madgwick_quat(&f)->w) - sqrt(0.5)) < 1e-8);
}

static void test_rate_is_a_runtime_setting(void **state)
{
    (void)state;
    /* 90 deg/s about z for one second, at 59.5 Hz and at 952 Hz, then switched while running */
    const double rates[] = {59.5, 952.0};
    qahrs_madgwick_t f;
    for (int k = 0; k < 2; k++) {
        qahrs_madgwick_settings_t s = {0, dbl_to_fix16(rates[k])};
        assert_int_equal(qahrs_madgwick_init(&f, &s), QAHRS_OK);
        double w[3] = {0, 0, 90.0 * 3.14159265358979323846 / 180.0};
        qahrs_vec3_t g, a = {0, 0, 65536};
        vec_from_dbl(w, &g);
        long n = (long)floor(rates[k] + 0.5);
        for (long i = 0; i < n; i++) {
            qahrs_madgwick_update_imu(&f, &g, &a);
        }
        double qd[4], ref[4] = {cos(3.14159265358979323846 / 4), 0, 0, sin(3.14159265358979323846 / 4)};
        quat_fix_to_dbl(qahrs_madgwick_quat(&f), qd);
        /* n samples at the Q16.16 rate: (n / rate_q) * w_q */
        double th = f16_to_dbl(g.z) * (double)n / f16_to_dbl(s.sample_rate_hz);
        ref[0] = cos(th / 2);
        ref[3] = sin(th / 2);
        double d = quat_angle_deg(qd, ref);
        printf("  %.1f Hz: 90 deg/s for 1 s ends %.5f deg from the analytic attitude\n", rates[k], d);
        assert_true(d < 0.01);
    }
    qahrs_madgwick_settings_t s2 = {dbl_to_fix16(0.2), dbl_to_fix16(238.0)};
    qahrs_quat_t before = *qahrs_madgwick_quat(&f);
    assert_int_equal(qahrs_madgwick_set_settings(&f, &s2), QAHRS_OK);
    assert_memory_equal(&before, qahrs_madgwick_quat(&f), sizeof before);
    assert_true(fabs(q30_to_dbl(f.half_dt_q) - 0.5 / 238.0) < 1e-9);
}

static void test_zero_accel_is_gyro_only_and_zero_mag_is_imu(void **state)
{
    (void)state;
    qahrs_madgwick_settings_t s = {dbl_to_fix16(0.3), dbl_to_fix16(100.0)};
    qahrs_madgwick_settings_t s0 = {0, dbl_to_fix16(100.0)};
    qahrs_madgwick_t a, b, c, d;
    const qahrs_vec3_t g = {3000, -2000, 5000}, acc = {10000, -3000, 60000}, zero = {0, 0, 0};
    const qahrs_vec3_t mag = {20000, 1000, -30000};
    qahrs_madgwick_init(&a, &s);
    qahrs_madgwick_init(&b, &s0);
    qahrs_madgwick_init(&c, &s);
    qahrs_madgwick_init(&d, &s);
    for (int i = 0; i < 500; i++) {
        qahrs_madgwick_update_marg(&a, &g, &zero, &mag); /* zero accel: gyro only */
        qahrs_madgwick_update_imu(&b, &g, &acc);         /* beta 0: gyro only */
        qahrs_madgwick_update_marg(&c, &g, &acc, &zero); /* zero mag: IMU */
        qahrs_madgwick_update_imu(&d, &g, &acc);
    }
    assert_memory_equal(&a.q, &b.q, sizeof a.q);
    assert_memory_equal(&c.q, &d.q, sizeof c.q);
    /* and the double reference agrees that zero accel means gyro only */
    ref_madgwick_t r;
    ref_madgwick_init(&r, 0.3, 100.0);
    double gd[3], md[3], zd[3] = {0, 0, 0};
    vec_to_dbl(&g, gd);
    vec_to_dbl(&mag, md);
    for (int i = 0; i < 500; i++) {
        ref_madgwick_marg(&r, gd, zd, md);
    }
    double qd[4];
    quat_fix_to_dbl(&a.q, qd);
    assert_true(quat_angle_deg(qd, r.q) < 0.001);
}

static void test_extreme_inputs_keep_a_unit_quaternion(void **state)
{
    (void)state;
    /* full-range Q16.16 sensor values (sanitizers catch any overflow), at the lowest and a
     * high rate and the largest allowed gain: the state must stay a unit quaternion */
    const int32_t ext[] = {INT32_MIN, INT32_MAX, -1, 1, 0, 65536, -32767 * 65536};
    const double rates[] = {1.0, 14.9, 952.0};
    for (int r = 0; r < 3; r++) {
        qahrs_madgwick_settings_t s = {0, dbl_to_fix16(rates[r])};
        s.beta = s.sample_rate_hz / 4; /* the largest gain allowed */
        qahrs_madgwick_t f;
        assert_int_equal(qahrs_madgwick_init(&f, &s), QAHRS_OK);
        for (int i = 0; i < 7 * 7 * 7 * 3; i++) {
            const qahrs_vec3_t g = {ext[i % 7], ext[(i / 7) % 7], ext[(i / 49) % 7]};
            const qahrs_vec3_t a = {ext[(i / 3) % 7], ext[(i / 5) % 7], ext[(i / 11) % 7]};
            const qahrs_vec3_t m = {ext[(i / 13) % 7], ext[(i / 2) % 7], ext[(i / 17) % 7]};
            if (i % 2) {
                qahrs_madgwick_update_marg(&f, &g, &a, &m);
            } else {
                qahrs_madgwick_update_imu(&f, &g, &a);
            }
            double q[4];
            quat_fix_to_dbl(qahrs_madgwick_quat(&f), q);
            double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
            assert_true(fabs(n - 1.0) < 1e-7);
        }
    }
}

static double run_marg(qahrs_sim_scenario_t sc, double rate, double beta, int which,
                       const qahrs_sim_sample_t *s, size_t n, double *max_vs_truth)
{
    /* which: 0 fixed qahrs, 1 copied code; returns max difference against the report reference */
    qahrs_madgwick_settings_t st = {dbl_to_fix16(beta), dbl_to_fix16(rate)};
    qahrs_madgwick_t f;
    qahrs_madgwick_init(&f, &st);
    ref_madgwick_t ref, cp;
    ref_madgwick_init(&ref, f16_to_dbl(st.beta), f16_to_dbl(st.sample_rate_hz));
    ref_madgwick_init(&cp, f16_to_dbl(st.beta), f16_to_dbl(st.sample_rate_hz));
    (void)sc;
    double mx = 0.0, mt = 0.0;
    for (size_t i = 0; i < n; i++) {
        qahrs_vec3_t g, a, m;
        double gd[3], ad[3], md[3], q[4];
        vec_from_dbl(s[i].gyro, &g);
        vec_from_dbl(s[i].accel, &a);
        vec_from_dbl(s[i].mag, &m);
        vec_to_dbl(&g, gd);
        vec_to_dbl(&a, ad);
        vec_to_dbl(&m, md);
        ref_madgwick_marg(&ref, gd, ad, md);
        if (which == 0) {
            qahrs_madgwick_update_marg(&f, &g, &a, &m);
            quat_fix_to_dbl(qahrs_madgwick_quat(&f), q);
        } else {
            copied_madgwick_marg(&cp, gd, ad, md);
            for (int k = 0; k < 4; k++) {
                q[k] = cp.q[k];
            }
        }
        double d = quat_angle_deg(q, ref.q);
        mx = d > mx ? d : mx;
        if (i > n / 2) { /* after convergence */
            double t[4] = {s[i].q.w, s[i].q.x, s[i].q.y, s[i].q.z};
            double e = quat_angle_deg(q, t);
            mt = e > mt ? e : mt;
        }
    }
    *max_vs_truth = mt;
    return mx;
}

static void test_copied_code_bx_bz_error_differs_from_report_qahrs_does_not(void **state)
{
    (void)state;
    /* Converge from identity to a real attitude (heading 150 deg), then move vigorously. */
    const qahrs_sim_scenario_t sc[] = {QAHRS_SIM_STATIC, QAHRS_SIM_MULTI_AXIS};
    const char *name[] = {"static (converging from identity)", "multi-axis motion"};
    for (int k = 0; k < 2; k++) {
        qahrs_sim_config_t c;
        qahrs_sim_default_config(&c, sc[k], 119.0, 60.0);
        c.q0.w = cos(75.0 * 3.14159265358979323846 / 180.0);
        c.q0.x = 0.0;
        c.q0.y = 0.0;
        c.q0.z = sin(75.0 * 3.14159265358979323846 / 180.0);
        c.noise = 1;
        size_t n = qahrs_sim_count(&c);
        qahrs_sim_sample_t *s = malloc(n * sizeof *s);
        assert_non_null(s);
        assert_int_equal(qahrs_sim_generate(&c, s, n), (long)n);
        double t_fix, t_cp;
        double d_fix = run_marg(sc[k], 119.0, 0.1, 0, s, n, &t_fix);
        double d_cp = run_marg(sc[k], 119.0, 0.1, 1, s, n, &t_cp);
        printf("  %s, 119 Hz, beta 0.1: vs report double: qahrs max %.4f deg, copied code max "
               "%.3f deg; vs truth after 30 s: qahrs %.3f, copied %.3f deg\n",
               name[k], d_fix, d_cp, t_fix, t_cp);
        free(s);
        assert_true(d_fix < 0.01);
        assert_true(d_cp > 1.0);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_settings_are_validated),
        cmocka_unit_test(test_rate_is_a_runtime_setting),
        cmocka_unit_test(test_zero_accel_is_gyro_only_and_zero_mag_is_imu),
        cmocka_unit_test(test_extreme_inputs_keep_a_unit_quaternion),
        cmocka_unit_test(test_copied_code_bx_bz_error_differs_from_report_qahrs_does_not),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
