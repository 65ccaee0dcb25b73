/*
 * qahrs_units: raw LSM9DS1 counts to rad/s, g, gauss for every full-scale setting, against the
 * datasheet sensitivities evaluated in double precision in this test.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <math.h>
#include <cmocka.h>

#include "qahrs/qahrs_error.h"
#include "qahrs/qahrs_units.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* LSM9DS1 datasheet, table 3 (typical sensitivities). */
static const double gyro_mdps[3] = {8.75, 17.5, 70.0};
static const double accel_mg[4] = {0.061, 0.122, 0.244, 0.732};
static const double mag_mgauss[4] = {0.14, 0.29, 0.43, 0.58};

/* The bound the header documents: 0.5 LSB of Q16.16 plus 2^-9 LSB for the 2^-40 constant. */
#define BOUND (0.5 + 1.0 / 512.0)

typedef int (*conv_fn)(int fs, const int16_t raw[3], qahrs_vec3_t *out);
static int gyro(int fs, const int16_t r[3], qahrs_vec3_t *o)
{
    return qahrs_units_gyro((qahrs_gyro_fs_t)fs, r, o);
}
static int accel(int fs, const int16_t r[3], qahrs_vec3_t *o)
{
    return qahrs_units_accel((qahrs_accel_fs_t)fs, r, o);
}
static int mag(int fs, const int16_t r[3], qahrs_vec3_t *o)
{
    return qahrs_units_mag((qahrs_mag_fs_t)fs, r, o);
}

/* Every int16 count on every axis position, for one sensor and full scale. Returns max error
 * in Q16.16 LSB. */
static double sweep(conv_fn f, int fs, double per_lsb)
{
    double worst = 0;
    for (int32_t c = -32768; c <= 32767; c++) {
        int16_t raw[3] = {(int16_t)c, (int16_t)(-1 - c), (int16_t)(c / 3)};
        qahrs_vec3_t v;
        assert_int_equal(f(fs, raw, &v), QAHRS_OK);
        fix16_t got[3] = {v.x, v.y, v.z};
        for (int j = 0; j < 3; j++) {
            double want = raw[j] * per_lsb * 65536.0;
            double err = fabs(got[j] - want);
            if (err > worst)
                worst = err;
        }
    }
    return worst;
}

static void test_gyro_every_count_every_full_scale(void **state)
{
    (void)state;
    static const int dps[3] = {245, 500, 2000};
    for (int fs = 0; fs < 3; fs++) {
        double e = sweep(gyro, fs, gyro_mdps[fs] * 1e-3 * M_PI / 180.0);
        printf("gyro  +-%4d dps: max error %.4f Q16.16 LSB (%.3g rad/s)\n", dps[fs], e,
               e / 65536.0);
        assert_true(e <= BOUND);
    }
}

static void test_accel_every_count_every_full_scale(void **state)
{
    (void)state;
    static const int g[4] = {2, 4, 8, 16};
    for (int fs = 0; fs < 4; fs++) {
        double e = sweep(accel, fs, accel_mg[fs] * 1e-3);
        printf("accel +-%2d g: max error %.4f Q16.16 LSB (%.3g g)\n", g[fs], e, e / 65536.0);
        assert_true(e <= BOUND);
    }
}

static void test_mag_every_count_every_full_scale(void **state)
{
    (void)state;
    static const int gs[4] = {4, 8, 12, 16};
    for (int fs = 0; fs < 4; fs++) {
        double e = sweep(mag, fs, mag_mgauss[fs] * 1e-3);
        printf("mag   +-%2d gauss: max error %.4f Q16.16 LSB (%.3g gauss)\n", gs[fs], e,
               e / 65536.0);
        assert_true(e <= BOUND);
    }
}

/* Full-scale count gives the nominal full scale (datasheet: +-245 dps is 28000 counts, etc.). */
static void test_full_scale_points_and_signs(void **state)
{
    (void)state;
    int16_t raw[3] = {28000, -28000, 0};
    qahrs_vec3_t v;
    assert_int_equal(qahrs_units_gyro(QAHRS_GYRO_FS_245, raw, &v), QAHRS_OK);
    assert_true(fabs(v.x / 65536.0 - 245.0 * M_PI / 180.0) < 1e-4);
    assert_int_equal(v.y, -v.x);
    assert_int_equal(v.z, 0);
    int16_t one_g[3] = {16393, 0, -16393};
    assert_int_equal(qahrs_units_accel(QAHRS_ACCEL_FS_2G, one_g, &v), QAHRS_OK);
    assert_true(fabs(v.x / 65536.0 - 1.0) < 1e-4);
    assert_int_equal(v.z, -v.x);
}

static void test_q16_input_matches_integer_input(void **state)
{
    (void)state;
    double worst = 0;
    for (int fs = 0; fs < 4; fs++) {
        for (int32_t c = -32768; c <= 32767; c += 7) {
            int16_t raw[3] = {(int16_t)c, 0, 0};
            qahrs_vec3_t a, b, cnt = {c * 65536, 0, 0};
            assert_int_equal(qahrs_units_mag((qahrs_mag_fs_t)fs, raw, &a), QAHRS_OK);
            assert_int_equal(qahrs_units_mag_q16((qahrs_mag_fs_t)fs, &cnt, &b), QAHRS_OK);
            assert_int_equal(a.x, b.x);
            if (fs < 3) {
                assert_int_equal(qahrs_units_gyro((qahrs_gyro_fs_t)fs, raw, &a), QAHRS_OK);
                assert_int_equal(qahrs_units_gyro_q16((qahrs_gyro_fs_t)fs, &cnt, &b), QAHRS_OK);
                assert_int_equal(a.x, b.x);
            }
            assert_int_equal(qahrs_units_accel((qahrs_accel_fs_t)fs, raw, &a), QAHRS_OK);
            assert_int_equal(qahrs_units_accel_q16((qahrs_accel_fs_t)fs, &cnt, &b), QAHRS_OK);
            assert_int_equal(a.x, b.x);
        }
        /* fractional counts, against double */
        for (int64_t kk = -2000000000LL; kk < 2000000000LL; kk += 99999937) {
            int32_t k = (int32_t)kk;
            qahrs_vec3_t cnt = {k, k / 3, -k}, o;
            assert_int_equal(qahrs_units_accel_q16((qahrs_accel_fs_t)fs, &cnt, &o), QAHRS_OK);
            double e = fabs(o.x - k * accel_mg[fs] * 1e-3);
            if (e > worst)
                worst = e;
        }
    }
    printf("Q16.16-count input: max error %.4f LSB\n", worst);
    assert_true(worst <= BOUND);
}

static void test_one_g_counts_and_bad_arguments(void **state)
{
    (void)state;
    for (int fs = 0; fs < 4; fs++) {
        double want = 1000.0 / accel_mg[fs] * 65536.0;
        assert_true(fabs(qahrs_units_accel_one_g_counts((qahrs_accel_fs_t)fs) - want) <= 0.5);
    }
    assert_int_equal(qahrs_units_accel_one_g_counts((qahrs_accel_fs_t)4), 0);
    int16_t raw[3] = {1, 2, 3};
    qahrs_vec3_t v = {7, 7, 7};
    assert_int_equal(qahrs_units_gyro((qahrs_gyro_fs_t)3, raw, &v), QAHRS_ERR_INVAL);
    assert_int_equal(qahrs_units_accel((qahrs_accel_fs_t)4, raw, &v), QAHRS_ERR_INVAL);
    assert_int_equal(qahrs_units_mag((qahrs_mag_fs_t)-1, raw, &v), QAHRS_ERR_INVAL);
    assert_int_equal(v.x, 7); /* untouched */
    assert_int_equal(qahrs_units_gyro(QAHRS_GYRO_FS_245, NULL, &v), QAHRS_ERR_INVAL);
    assert_int_equal(qahrs_units_mag(QAHRS_MAG_FS_4GS, raw, NULL), QAHRS_ERR_INVAL);
}

/* The per-sample fast path (qahrs_units_apply): every int16 count of every full scale against the
 * datasheet sensitivity in double. Bound (header): 0.5 + |raw| (2^-(s+1) + 2^-25) LSB, and the
 * mantissa is normalised, so the error is at most 2^-16 of the full-scale output plus 0.5 LSB. */
typedef int (*scale_fn)(int fs, qahrs_units_scale_t *sc);
static int sg(int fs, qahrs_units_scale_t *sc)
{
    return qahrs_units_scale_gyro((qahrs_gyro_fs_t)fs, sc);
}
static int sa(int fs, qahrs_units_scale_t *sc)
{
    return qahrs_units_scale_accel((qahrs_accel_fs_t)fs, sc);
}
static int sm(int fs, qahrs_units_scale_t *sc)
{
    return qahrs_units_scale_mag((qahrs_mag_fs_t)fs, sc);
}

static void fast_sweep(const char *name, scale_fn mk, int fs, double per_lsb, conv_fn exact)
{
    qahrs_units_scale_t sc;
    assert_int_equal(mk(fs, &sc), QAHRS_OK);
    assert_true(sc.m >= 32768u); /* normalised mantissa */
    assert_true(sc.s >= 9 && sc.s <= 16);
    assert_int_equal(sc.f, 1 << (16 - sc.s));
    assert_int_equal(sc.half, 1 << (sc.s - 1));
    double worst = 0, worst_exact = 0, worst_counts = 0;
    double bound_fs = 0.5 + 32768.0 * (ldexp(1.0, -(sc.s + 1)) + ldexp(1.0, -25));
    double fs_out = 32768.0 * per_lsb * 65536.0;
    for (int32_t c = -32768; c <= 32767; c++) {
        int16_t raw[3] = {(int16_t)c, (int16_t)(-1 - c), (int16_t)(c / 3)};
        qahrs_vec3_t v, x;
        qahrs_units_apply(&sc, raw, &v);
        assert_int_equal(exact(fs, raw, &x), QAHRS_OK);
        fix16_t got[3] = {v.x, v.y, v.z}, ex[3] = {x.x, x.y, x.z};
        for (int j = 0; j < 3; j++) {
            double want = raw[j] * per_lsb * 65536.0;
            double err = fabs(got[j] - want);
            double bnd = 0.5 + fabs((double)raw[j]) * (ldexp(1.0, -(sc.s + 1)) + ldexp(1.0, -25));
            assert_true(err <= bnd);
            if (err > worst)
                worst = err;
            if (fabs((double)(got[j] - ex[j])) > worst_exact)
                worst_exact = fabs((double)(got[j] - ex[j]));
        }
    }
    worst_counts = worst / (per_lsb * 65536.0);
    printf("fast %-14s s=%2u m=%5u: max error %7.3f LSB (bound %6.2f; %.2e of full scale, %.3f "
           "sensor counts), max diff to the exact function %.0f LSB\n",
           name, sc.s, sc.m, worst, bound_fs, worst / fs_out, worst_counts, worst_exact);
    assert_true(worst <= bound_fs);
    assert_true(worst / fs_out <= ldexp(1.0, -16) + 0.5 / fs_out);
}

static void test_fast_scaling_every_count_every_full_scale(void **state)
{
    (void)state;
    static const char *gn[3] = {"gyro 245dps", "gyro 500dps", "gyro 2000dps"};
    static const char *an[4] = {"accel 2g", "accel 4g", "accel 8g", "accel 16g"};
    static const char *mn[4] = {"mag 4gauss", "mag 8gauss", "mag 12gauss", "mag 16gauss"};
    for (int fs = 0; fs < 3; fs++)
        fast_sweep(gn[fs], sg, fs, gyro_mdps[fs] * 1e-3 * M_PI / 180.0, gyro);
    for (int fs = 0; fs < 4; fs++)
        fast_sweep(an[fs], sa, fs, accel_mg[fs] * 1e-3, accel);
    for (int fs = 0; fs < 4; fs++)
        fast_sweep(mn[fs], sm, fs, mag_mgauss[fs] * 1e-3, mag);
}

static void test_fast_scaling_bad_full_scale_and_constants(void **state)
{
    (void)state;
    qahrs_units_scale_t sc = {7, 7, 7, 7};
    assert_int_equal(qahrs_units_scale_gyro((qahrs_gyro_fs_t)3, &sc), QAHRS_ERR_INVAL);
    assert_int_equal(qahrs_units_scale_accel((qahrs_accel_fs_t)4, &sc), QAHRS_ERR_INVAL);
    assert_int_equal(qahrs_units_scale_mag((qahrs_mag_fs_t)-1, &sc), QAHRS_ERR_INVAL);
    assert_int_equal(sc.m, 7); /* untouched */
    assert_int_equal(qahrs_units_scale_gyro(QAHRS_GYRO_FS_245, NULL), QAHRS_ERR_INVAL);
    /* the exported magnetometer constant is the datasheet sensitivity * 2^40, rounded */
    for (int fs = 0; fs < 4; fs++) {
        double want = mag_mgauss[fs] * 1e-3 * ldexp(1.0, 40);
        assert_true(fabs((double)qahrs_units_mag_k40((qahrs_mag_fs_t)fs) - want) <= 0.5);
    }
    assert_int_equal(qahrs_units_mag_k40((qahrs_mag_fs_t)4), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_gyro_every_count_every_full_scale),
        cmocka_unit_test(test_accel_every_count_every_full_scale),
        cmocka_unit_test(test_mag_every_count_every_full_scale),
        cmocka_unit_test(test_full_scale_points_and_signs),
        cmocka_unit_test(test_q16_input_matches_integer_input),
        cmocka_unit_test(test_one_g_counts_and_bad_arguments),
        cmocka_unit_test(test_fast_scaling_every_count_every_full_scale),
        cmocka_unit_test(test_fast_scaling_bad_full_scale_and_constants),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
