/*
 * qahrs_bias: still-calibration averaging against a double-precision mean / sample standard
 * deviation computed in this test, overflow-freedom at the extremes, motion rejection and the
 * accelerometer 1 g removal on each of the six faces.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <math.h>
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#include <cmocka.h>

#include "qahrs/qahrs_bias.h"
#include "qahrs/qahrs_error.h"
#include "qahrs/qahrs_units.h"

static uint64_t rng_s = 0xD1B54A32D192ED03ull;
static double urand(void)
{
    rng_s ^= rng_s << 13;
    rng_s ^= rng_s >> 7;
    rng_s ^= rng_s << 17;
    return (double)(rng_s >> 11) / 9007199254740992.0;
}
static double nrand(void)
{
    return sqrt(-2.0 * log(urand() + 1e-300)) * cos(2.0 * M_PI * urand());
}

struct ref {
    double sum[3], sq[3]; /* of the samples themselves, for a two-pass reference */
    double mean[3], std[3];
    int16_t lo[3], hi[3];
    long n;
};

static void ref_finish(const int16_t (*s)[3], long n, struct ref *r)
{
    for (int j = 0; j < 3; j++) {
        double m = 0, v = 0;
        r->lo[j] = 32767;
        r->hi[j] = -32768;
        for (long i = 0; i < n; i++) {
            m += s[i][j];
            if (s[i][j] < r->lo[j])
                r->lo[j] = s[i][j];
            if (s[i][j] > r->hi[j])
                r->hi[j] = s[i][j];
        }
        m /= (double)n;
        for (long i = 0; i < n; i++)
            v += (s[i][j] - m) * (s[i][j] - m);
        r->mean[j] = m;
        r->std[j] = sqrt(v / (double)(n - 1));
    }
    r->n = n;
}

static int16_t samples[32768][3];

/* Returns worst mean / std errors in counts. */
static void run_case(long n, double worst[2], fix16_t max_std, int expect_rc)
{
    qahrs_bias_acc_t acc;
    qahrs_bias_t out;
    struct ref r;
    qahrs_bias_reset(&acc);
    for (long i = 0; i < n; i++)
        assert_int_equal(qahrs_bias_add(&acc, samples[i]), QAHRS_OK);
    ref_finish(samples, n, &r);
    assert_int_equal(qahrs_bias_finish(&acc, max_std, &out), expect_rc);
    assert_int_equal(out.n, n);
    fix16_t m[3] = {out.mean.x, out.mean.y, out.mean.z}, s[3] = {out.std.x, out.std.y, out.std.z};
    for (int j = 0; j < 3; j++) {
        double em = fabs(m[j] / 65536.0 - r.mean[j]);
        double es = fabs(s[j] / 65536.0 - r.std[j]);
        if (em > worst[0])
            worst[0] = em;
        if (es > worst[1])
            worst[1] = es;
        /* documented: within 2^-15 counts below 2 counts, 2^-15 relative above */
        assert_true(es <= 2.0 / 65536.0 + r.std[j] / 32768.0);
        assert_int_equal(out.range[j], (int32_t)r.hi[j] - r.lo[j]);
    }
}

static void test_gyro_like_noise_mean_and_std_match_double(void **state)
{
    (void)state;
    double worst[2] = {0, 0};
    static const long ns[] = {2, 3, 10, 1000, 4096, 32768};
    for (size_t k = 0; k < sizeof ns / sizeof ns[0]; k++) {
        for (int rep = 0; rep < 3; rep++) {
            double bias[3] = {urand() * 400 - 200, urand() * 60000 - 30000, -15.3};
            double sd[3] = {3.0, 0.7, 40.0};
            for (long i = 0; i < ns[k]; i++) {
                for (int j = 0; j < 3; j++) {
                    double v = floor(bias[j] + sd[j] * nrand() + 0.5);
                    samples[i][j] = (int16_t)(v > 32767 ? 32767 : v < -32768 ? -32768 : v);
                }
            }
            run_case(ns[k], worst, 0, QAHRS_OK);
        }
    }
    printf("noise cases (N = 2 .. 32768): max mean error %.3g counts, max std error %.3g counts\n",
           worst[0], worst[1]);
    assert_true(worst[0] <= 0.5 / 65536.0 + 1e-9);
}

/* The worst sums: alternating -32768 / 32767 (deviations of 65535), all -32768, all 32767,
 * first sample -32768 then all 32767, for the maximum N. */
static void test_extreme_values_at_max_samples_do_not_overflow(void **state)
{
    (void)state;
    double worst[2] = {0, 0};
    const long n = QAHRS_BIAS_MAX_SAMPLES;
    for (int pat = 0; pat < 4; pat++) {
        for (long i = 0; i < n; i++) {
            int16_t v;
            switch (pat) {
            case 0:
                v = (i & 1) ? 32767 : -32768;
                break;
            case 1:
                v = -32768;
                break;
            case 2:
                v = 32767;
                break;
            default:
                v = i == 0 ? -32768 : 32767;
                break;
            }
            samples[i][0] = v;
            samples[i][1] = (int16_t)(-1 - v);
            samples[i][2] = (int16_t)(i == 0 ? 32767 : -32768);
        }
        run_case(n, worst, 0, QAHRS_OK);
    }
    printf("extreme patterns at N = %ld: max mean error %.3g counts, max std error %.3g counts\n",
           n, worst[0], worst[1]);
    assert_true(worst[0] <= 0.5 / 65536.0 + 1e-9);
    /* one more sample is refused, not wrapped */
    qahrs_bias_acc_t acc;
    qahrs_bias_reset(&acc);
    for (long i = 0; i < n; i++)
        assert_int_equal(qahrs_bias_add(&acc, samples[i]), QAHRS_OK);
    assert_int_equal(qahrs_bias_add(&acc, samples[0]), QAHRS_ERR_RANGE);
}

static void test_motion_is_rejected_by_std_limit(void **state)
{
    (void)state;
    double worst[2] = {0, 0};
    const fix16_t limit = 10 * 65536; /* 10 counts */
    for (long i = 0; i < 1000; i++) {
        for (int j = 0; j < 3; j++)
            samples[i][j] = (int16_t)floor(12.0 + 2.0 * nrand() + 0.5);
    }
    run_case(1000, worst, limit, QAHRS_OK);
    /* a rotation in the middle of the calibration: a 300-sample bump of 2000 counts on y */
    for (long i = 350; i < 650; i++)
        samples[i][1] = (int16_t)(samples[i][1] + 2000);
    run_case(1000, worst, limit, QAHRS_ERR_MOTION);
    /* a std just below / above the limit */
    for (long i = 0; i < 1000; i++)
        samples[i][1] = (int16_t)((i & 1) ? 9 : -9); /* std ~9.0045 */
    run_case(1000, worst, limit, QAHRS_OK);
    for (long i = 0; i < 1000; i++)
        samples[i][1] = (int16_t)((i & 1) ? 11 : -11);
    run_case(1000, worst, limit, QAHRS_ERR_MOTION);
    printf("motion cases: max mean error %.3g, std error %.3g counts\n", worst[0], worst[1]);
}

static void test_accel_removes_one_g_from_the_up_axis_any_face(void **state)
{
    (void)state;
    for (int fs = 0; fs < 4; fs++) {
        fix16_t g = qahrs_units_accel_one_g_counts((qahrs_accel_fs_t)fs);
        double gc = g / 65536.0;
        for (int axis = 0; axis < 3; axis++) {
            for (int sgn = -1; sgn <= 1; sgn += 2) {
                double off[3] = {37.0, -52.0, 11.0}; /* zero-g offsets */
                qahrs_bias_acc_t acc;
                qahrs_bias_t out;
                qahrs_bias_reset(&acc);
                double mean[3] = {0, 0, 0};
                for (int i = 0; i < 1000; i++) {
                    int16_t r[3];
                    for (int j = 0; j < 3; j++) {
                        double v = off[j] + (j == axis ? sgn * gc : 0.0) + 1.5 * nrand();
                        r[j] = (int16_t)floor(v + 0.5);
                        mean[j] += r[j] / 1000.0;
                    }
                    assert_int_equal(qahrs_bias_add(&acc, r), QAHRS_OK);
                }
                assert_int_equal(qahrs_bias_accel_finish(&acc, 0, g, &out), QAHRS_OK);
                assert_int_equal(out.up_axis, sgn * (axis + 1));
                fix16_t m[3] = {out.mean.x, out.mean.y, out.mean.z};
                for (int j = 0; j < 3; j++) {
                    double want = mean[j] - (j == axis ? sgn * gc : 0.0);
                    assert_true(fabs(m[j] / 65536.0 - want) < 1e-4);
                }
            }
        }
    }
    /* free fall / wrong full scale: nothing reads 1/2 g */
    qahrs_bias_acc_t acc;
    qahrs_bias_t out;
    qahrs_bias_reset(&acc);
    int16_t r[3] = {100, -200, 300};
    for (int i = 0; i < 10; i++)
        qahrs_bias_add(&acc, r);
    assert_int_equal(
        qahrs_bias_accel_finish(&acc, 0, qahrs_units_accel_one_g_counts(QAHRS_ACCEL_FS_2G), &out),
        QAHRS_ERR_DEGENERATE);
    assert_int_equal(qahrs_bias_accel_finish(&acc, 0, 0, &out), QAHRS_ERR_INVAL);
}

static void test_too_few_samples_and_null(void **state)
{
    (void)state;
    qahrs_bias_acc_t acc;
    qahrs_bias_t out;
    int16_t r[3] = {1, 2, 3};
    qahrs_bias_reset(&acc);
    assert_int_equal(qahrs_bias_finish(&acc, 0, &out), QAHRS_ERR_DEGENERATE);
    qahrs_bias_add(&acc, r);
    assert_int_equal(qahrs_bias_finish(&acc, 0, &out), QAHRS_ERR_DEGENERATE);
    qahrs_bias_add(&acc, r);
    assert_int_equal(qahrs_bias_finish(&acc, 0, &out), QAHRS_OK);
    assert_int_equal(out.mean.y, 2 * 65536);
    assert_int_equal(out.std.y, 0);
    assert_int_equal(qahrs_bias_add(NULL, r), QAHRS_ERR_INVAL);
    assert_int_equal(qahrs_bias_add(&acc, NULL), QAHRS_ERR_INVAL);
    assert_int_equal(qahrs_bias_finish(&acc, 0, NULL), QAHRS_ERR_INVAL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_gyro_like_noise_mean_and_std_match_double),
        cmocka_unit_test(test_extreme_values_at_max_samples_do_not_overflow),
        cmocka_unit_test(test_motion_is_rejected_by_std_limit),
        cmocka_unit_test(test_accel_removes_one_g_from_the_up_axis_any_face),
        cmocka_unit_test(test_too_few_samples_and_null),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
