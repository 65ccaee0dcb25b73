/* Pure gyro integration (beta = 0) of a constant 0.05 deg/s rotation for 600 s must end within 1 %
 * of 30 deg at 952, 119 and 14.9 Hz (issue 2). Analytic reference: 0.05 deg/s * 600 s = 30 deg.
 * The figures printed also show the part due to the Q16.16 gyro input itself (0.05 deg/s is
 * 57.19 LSB, so the API input is 57 LSB = 0.04983 deg/s) by integrating that exact input in double. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <cmocka.h>

#include "core_test_util.h"
#include "qahrs/qahrs_madgwick.h"

#define DEG (3.14159265358979323846 / 180.0)

static double run(double rate_hz, const double axis[3], double *ideal_deg)
{
    qahrs_madgwick_settings_t st = {0, dbl_to_fix16(rate_hz)};
    qahrs_madgwick_t f;
    assert_int_equal(qahrs_madgwick_init(&f, &st), 0);
    double n = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
    double w[3];
    qahrs_vec3_t g;
    for (int i = 0; i < 3; i++) {
        w[i] = 0.05 * DEG * axis[i] / n;
    }
    vec_from_dbl(w, &g);
    const qahrs_vec3_t a = {0, 0, 0}; /* ignored at beta = 0 */
    long steps = (long)floor(600.0 * f16_to_dbl(st.sample_rate_hz) + 0.5);
    for (long i = 0; i < steps; i++) {
        qahrs_madgwick_update_imu(&f, &g, &a);
    }
    double gd[3];
    vec_to_dbl(&g, gd);
    *ideal_deg = sqrt(gd[0] * gd[0] + gd[1] * gd[1] + gd[2] * gd[2]) / DEG *
                 ((double)steps / f16_to_dbl(st.sample_rate_hz));
    const qahrs_quat_t *q = qahrs_madgwick_quat(&f);
    double qd[4], id[4] = {1, 0, 0, 0};
    quat_fix_to_dbl(q, qd);
    /* the rotation must also be about the right axis */
    double vn = sqrt(qd[1] * qd[1] + qd[2] * qd[2] + qd[3] * qd[3]);
    double cosang = (qd[1] * gd[0] + qd[2] * gd[1] + qd[3] * gd[2]) /
                    (vn * sqrt(gd[0] * gd[0] + gd[1] * gd[1] + gd[2] * gd[2]));
    assert_true(cosang > 0.9999);
    return quat_angle_deg(qd, id);
}

static void test_gyro_only_0p05dps_600s_within_1pct(void **state)
{
    (void)state;
    const double rates[] = {952.0, 119.0, 14.9};
    const double axes[][3] = {{0, 0, 1}, {1, 0, 0}, {1, -2, 3}};
    for (size_t k = 0; k < 3; k++) {
        for (size_t a = 0; a < 3; a++) {
            double ideal;
            double ang = run(rates[k], axes[a], &ideal);
            double err = (ang - 30.0) / 30.0 * 100.0;
            printf("  %6.1f Hz axis [%g %g %g]: %.4f deg after 600 s (error %+.3f %% of 30 deg; "
                   "exact integration of the Q16.16 input gives %.4f deg, filter vs that %+.4f %%)\n",
                   rates[k], axes[a][0], axes[a][1], axes[a][2], ang, err, ideal,
                   (ang - ideal) / ideal * 100.0);
            assert_true(fabs(ang - 30.0) <= 0.3);
        }
    }
}

static void test_gyro_only_fast_rotation_matches_analytic(void **state)
{
    (void)state;
    /* 200 deg/s about z for 1.8 s = 360 deg at 952 Hz: back at identity (first-order
     * integration plus renormalisation is exact in angle to O(theta^2) per step) */
    qahrs_madgwick_settings_t st = {0, dbl_to_fix16(952.0)};
    qahrs_madgwick_t f;
    assert_int_equal(qahrs_madgwick_init(&f, &st), 0);
    double w[3] = {0, 0, 200.0 * DEG};
    qahrs_vec3_t g;
    vec_from_dbl(w, &g);
    const qahrs_vec3_t a = {0, 0, 65536};
    double qd[4], ref[4];
    long steps = 952L * 18 / 10;
    double th = f16_to_dbl(g.z) * (1.0 / f16_to_dbl(st.sample_rate_hz)) * (double)steps;
    for (long i = 0; i < steps; i++) {
        qahrs_madgwick_update_imu(&f, &g, &a);
    }
    quat_fix_to_dbl(qahrs_madgwick_quat(&f), qd);
    ref[0] = cos(th / 2);
    ref[1] = ref[2] = 0.0;
    ref[3] = sin(th / 2);
    double d = quat_angle_deg(qd, ref);
    printf("  200 deg/s for %ld steps at 952 Hz: %.5f deg from the analytic attitude\n", steps, d);
    assert_true(d < 0.02);
}

/* The norm of the state after every step (the renormalisation, qahrs_quat_renormalize_near):
 * IMU updates with gravity plus a tilted, slowly varying specific force (so that the gradient
 * step is active) and gyro rates drawn uniformly from +-R per axis, R from 0.001 to 60 rad/s
 * (up to the clamp's 0.75 rad per axis and half sample at 59.5 Hz, where |q|^2 - 1 leaves the
 * series range and the precise branch runs), at 59.5, 119 and 952 Hz, 20,000 steps each:
 * | |q| - 1 | (exact, in double, from the Q2.30 integers) must stay within 3 LSB of Q2.30 where
 * every step takes the series branch, within 12 LSB where the precise branch also runs.
 * (Measured 2026-12-21: 1.3-2.3 LSB, and 8.3-9.7 LSB with the precise branch; the former
 * qahrs_quat_renormalize() gave 8.3-9.8 LSB everywhere: its e had 4-LSB steps.) */
static void test_norm_stays_within_a_few_lsb(void **state)
{
    (void)state;
    const double rates[] = {59.5, 119.0, 952.0};
    const double ranges[] = {0.001, 0.5, 5.0, 20.0, 60.0};
    uint32_t x = 12345u;
    for (size_t k = 0; k < 3; k++) {
        for (size_t r = 0; r < 5; r++) {
            qahrs_madgwick_settings_t st = {dbl_to_fix16(0.1), dbl_to_fix16(rates[k])};
            qahrs_madgwick_t f;
            assert_int_equal(qahrs_madgwick_init(&f, &st), 0);
            double worst = 0.0;
            for (long i = 0; i < 20000; i++) {
                double w[3], acc[3];
                for (int j = 0; j < 3; j++) {
                    x ^= x << 13;
                    x ^= x >> 17;
                    x ^= x << 5;
                    w[j] = ((double)x / 4294967296.0 * 2.0 - 1.0) * ranges[r];
                }
                acc[0] = 0.3 * sin((double)i * 0.01);
                acc[1] = 0.2 * cos((double)i * 0.013);
                acc[2] = 1.0;
                qahrs_vec3_t g, a;
                vec_from_dbl(w, &g);
                vec_from_dbl(acc, &a);
                qahrs_madgwick_update_imu(&f, &g, &a);
                const qahrs_quat_t *q = qahrs_madgwick_quat(&f);
                const double n = sqrt((double)q->w * q->w + (double)q->x * q->x +
                                      (double)q->y * q->y + (double)q->z * q->z);
                const double d = fabs(n - 1073741824.0);
                if (d > worst) {
                    worst = d;
                }
            }
            /* every step in the series branch (3 (R dt/2)^2 < 2^-7, plus the gradient step's
             * radial part): e to < 0.6 LSB, k to ~2 LSB, so 3 LSB; else the precise rsqrt branch
             * of qahrs_quat_renormalize() also runs (< 12 LSB near 1, qahrs_vec.h) */
            const double th = ranges[r] / (2.0 * rates[k]);
            const double lim = 3.0 * th * th < 0.0078125 * 0.5 ? 3.0 : 12.0;
            printf("  %6.1f Hz, rates +-%6.3f rad/s: max | |q| - 1 | = %.2f LSB (Q2.30, "
                   "limit %.0f)\n",
                   rates[k], ranges[r], worst, lim);
            assert_true(worst <= lim);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_gyro_only_0p05dps_600s_within_1pct),
        cmocka_unit_test(test_gyro_only_fast_rotation_matches_analytic),
        cmocka_unit_test(test_norm_stays_within_a_few_lsb),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
