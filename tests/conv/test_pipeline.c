/*
 * The per-sample pipeline a user runs on raw LSM9DS1 counts, two ways: the exactly rounded unit
 * functions + the Q16.16 magnetometer model (qahrs_units_* + qahrs_magmodel_apply) and the fast
 * path (qahrs_units_apply + qahrs_magmodel_apply_raw, what the bench's `pipeline` op times), both
 * into the fixed Madgwick MARG filter, against the double-precision twin fed with the same counts
 * converted and calibrated in double (the reference), and against the simulator's true attitude.
 * The fast path must not cost accuracy: its attitude stays within a small fraction of a degree of
 * the double reference, like the exact path.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <math.h>
#include <cmocka.h>

#include "qahrs/qahrs_error.h"
#include "qahrs/qahrs_madgwick.h"
#include "qahrs/qahrs_magmodel.h"
#include "qahrs/qahrs_units.h"
#include "qahrs_float.h"
#include "qahrs_sim.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static int16_t raw16(double v, double lsb)
{
    double c = floor(v / lsb + 0.5);
    return (int16_t)(c > 32767 ? 32767 : c < -32768 ? -32768 : c);
}

static qahrs_sim_quat_t from_fixed(const qahrs_quat_t *q)
{
    qahrs_sim_quat_t r = {q->w / 1073741824.0, q->x / 1073741824.0, q->y / 1073741824.0,
                          q->z / 1073741824.0};
    return r;
}

static void run(double rate, qahrs_gyro_fs_t gfs, double g_lsb, qahrs_accel_fs_t afs, double a_lsb,
                qahrs_mag_fs_t mfs, double m_lsb)
{
    qahrs_sim_config_t c;
    qahrs_sim_default_config(&c, QAHRS_SIM_MULTI_AXIS, rate, 60.0);
    c.seed = 777;
    c.noise = 1;
    c.hard_iron_gauss[0] = 0.21;
    c.hard_iron_gauss[1] = -0.13;
    c.hard_iron_gauss[2] = 0.08;
    static const double soft[3][3] = {{1.05, 0.03, -0.02}, {0.03, 0.96, 0.04}, {-0.02, 0.04, 1.01}};
    /* the calibration undoing it: S = soft^-1 (computed here in double), h */
    double S[9];
    {
        const double(*m)[3] = soft;
        double d = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
                   m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                   m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) {
                int i1 = (j + 1) % 3, i2 = (j + 2) % 3, j1 = (i + 1) % 3, j2 = (i + 2) % 3;
                S[3 * i + j] = (m[i1][j1] * m[i2][j2] - m[i1][j2] * m[i2][j1]) / d;
            }
    }
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            c.soft_iron[i][j] = soft[i][j];
    size_t n = qahrs_sim_count(&c);
    qahrs_sim_sample_t *s = calloc(n, sizeof *s);
    assert_non_null(s);
    assert_true(qahrs_sim_generate(&c, s, n) == (long)n);

    fix16_t Sq[9];
    for (int i = 0; i < 9; i++)
        Sq[i] = (fix16_t)llround(S[i] * 65536.0);
    qahrs_vec3_t hq = {(fix16_t)llround(0.21 * 65536.0), (fix16_t)llround(-0.13 * 65536.0),
                       (fix16_t)llround(0.08 * 65536.0)};
    qahrs_magmodel_t mm;
    qahrs_magmodel_raw_t mr;
    qahrs_units_scale_t sg, sa;
    assert_int_equal(qahrs_magmodel_init(&mm, Sq, &hq), QAHRS_OK);
    assert_int_equal(qahrs_magmodel_raw_from_model(&mm, mfs, &mr), QAHRS_OK);
    assert_int_equal(qahrs_units_scale_gyro(gfs, &sg), QAHRS_OK);
    assert_int_equal(qahrs_units_scale_accel(afs, &sa), QAHRS_OK);

    qahrs_madgwick_settings_t st = {(fix16_t)llround(0.1 * 65536.0),
                                    (fix16_t)llround(rate * 65536.0)};
    qahrs_madgwick_t fe, ff;
    qahrs_dbl_madgwick_t fd;
    assert_int_equal(qahrs_madgwick_init(&fe, &st), QAHRS_OK);
    assert_int_equal(qahrs_madgwick_init(&ff, &st), QAHRS_OK);
    assert_int_equal(qahrs_dbl_madgwick_init(&fd, 0.1, rate), 0);

    double max_exact = 0, max_fast = 0, max_between = 0, truth_fast = 0, truth_dbl = 0;
    for (size_t k = 0; k < n; k++) {
        int16_t g[3], a[3], m[3];
        for (int j = 0; j < 3; j++) {
            g[j] = raw16(s[k].gyro[j] * 180.0 / M_PI, g_lsb);
            a[j] = raw16(s[k].accel[j], a_lsb);
            m[j] = raw16(s[k].mag[j], m_lsb);
        }
        /* exact path */
        qahrs_vec3_t gu, au, mu, mc;
        assert_int_equal(qahrs_units_gyro(gfs, g, &gu), QAHRS_OK);
        assert_int_equal(qahrs_units_accel(afs, a, &au), QAHRS_OK);
        assert_int_equal(qahrs_units_mag(mfs, m, &mu), QAHRS_OK);
        assert_int_equal(qahrs_magmodel_apply(&mm, &mu, &mc), QAHRS_OK);
        qahrs_madgwick_update_marg(&fe, &gu, &au, &mc);
        /* fast path */
        qahrs_vec3_t gf, af, mf;
        qahrs_units_apply(&sg, g, &gf);
        qahrs_units_apply(&sa, a, &af);
        qahrs_magmodel_apply_raw(&mr, m, &mf);
        qahrs_madgwick_update_marg(&ff, &gf, &af, &mf);
        /* double reference: datasheet sensitivities, calibration with the typed S, h */
        double gd[3], ad[3], md[3], ud[3];
        for (int j = 0; j < 3; j++) {
            gd[j] = g[j] * g_lsb * M_PI / 180.0;
            ad[j] = a[j] * a_lsb;
            ud[j] = m[j] * m_lsb - (&hq.x)[j] / 65536.0;
        }
        for (int i = 0; i < 3; i++)
            md[i] = Sq[3 * i] / 65536.0 * ud[0] + Sq[3 * i + 1] / 65536.0 * ud[1] +
                    Sq[3 * i + 2] / 65536.0 * ud[2];
        qahrs_dbl_madgwick_update_marg(&fd, gd, ad, md);
        qahrs_sim_quat_t qd = {fd.q[0], fd.q[1], fd.q[2], fd.q[3]};
        double ee = qahrs_sim_angle_deg(from_fixed(qahrs_madgwick_quat(&fe)), qd);
        double ef = qahrs_sim_angle_deg(from_fixed(qahrs_madgwick_quat(&ff)), qd);
        double eb = qahrs_sim_angle_deg(from_fixed(qahrs_madgwick_quat(&fe)),
                                        from_fixed(qahrs_madgwick_quat(&ff)));
        max_exact = ee > max_exact ? ee : max_exact;
        max_fast = ef > max_fast ? ef : max_fast;
        max_between = eb > max_between ? eb : max_between;
        if (s[k].t > 10.0) { /* after convergence from the identity start */
            double tf = qahrs_sim_angle_deg(from_fixed(qahrs_madgwick_quat(&ff)), s[k].q);
            double td = qahrs_sim_angle_deg(qd, s[k].q);
            truth_fast = tf > truth_fast ? tf : truth_fast;
            truth_dbl = td > truth_dbl ? td : truth_dbl;
        }
    }
    printf("%6.1f Hz, %zu samples: max vs double reference: exact path %.4f deg, fast path %.4f "
           "deg; between the paths %.4f deg; vs truth (t > 10 s): fast %.3f deg, double %.3f deg\n",
           rate, n, max_exact, max_fast, max_between, truth_fast, truth_dbl);
    /* the fixed filter's own figure (tests/accuracy) is a few hundredths of a degree; the fast
     * path's unit and calibration rounding (<= 0.4 sensor counts) must stay in that class */
    assert_true(max_fast <= 0.1);
    assert_true(max_fast <= max_exact + 0.02);
    assert_true(fabs(truth_fast - truth_dbl) <= 0.1);
    free(s);
}

static void test_fast_path_attitude_matches_double_119hz(void **state)
{
    (void)state;
    run(119.0, QAHRS_GYRO_FS_500, 0.0175, QAHRS_ACCEL_FS_4G, 0.000122, QAHRS_MAG_FS_4GS, 0.00014);
}

static void test_fast_path_attitude_matches_double_952hz_2000dps(void **state)
{
    (void)state;
    run(952.0, QAHRS_GYRO_FS_2000, 0.070, QAHRS_ACCEL_FS_8G, 0.000244, QAHRS_MAG_FS_8GS, 0.00029);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fast_path_attitude_matches_double_119hz),
        cmocka_unit_test(test_fast_path_attitude_matches_double_952hz_2000dps),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
