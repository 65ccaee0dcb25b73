/*
 * qahrs_magmodel: m = S (u - h) against double precision, and the MATLAB magcal form
 * corrected = (u - b) * A (row vectors, evaluated in double in this test) built with
 * qahrs_magmodel_from_magcal(). A is deliberately non-symmetric so a transposition error shows.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <math.h>
#include <cmocka.h>

#include "qahrs/qahrs_error.h"
#include "qahrs/qahrs_magmodel.h"

static uint64_t rng_s = 0x8CB92BA72F3D8DD7ull;
static double urand(void)
{
    rng_s ^= rng_s << 13;
    rng_s ^= rng_s >> 7;
    rng_s ^= rng_s << 17;
    return (double)(rng_s >> 11) / 9007199254740992.0;
}

static fix16_t f16(double v)
{
    return (fix16_t)llround(v * 65536.0);
}

/* Documented error bound: mantissa rounding (2^(e-16) per element, times |d|_1) plus three
 * product roundings and the final shift (2^e LSB each), plus one LSB. */
static double bound_units(double amax, const double d[3])
{
    int e = (int)ceil(log2(amax * (1.0 + 1e-12) + 1e-300));
    /* init picks the smallest e with |M| <= 32767: e = ceil(log2(amax)) or one more; the
     * doubling of d for e > 0 gives the bit back, so 2^(e - 16) per element holds */
    double l1 = fabs(d[0]) + fabs(d[1]) + fabs(d[2]);
    return l1 * ldexp(1.0, e - 16) + (3.0 * ldexp(1.0, e) + 1.0) / 65536.0;
}

static void test_magcal_form_matches_row_vector_double_reference(void **state)
{
    (void)state;
    double worst_rel = 0, worst_abs = 0;
    for (int trial = 0; trial < 400; trial++) {
        /* soft iron: scale between 0.02 (uT -> unit field) and 3 (gauss), plus shear */
        double scale = trial % 4 == 0 ? 0.02 : trial % 4 == 1 ? 3.0 : 0.6 + urand();
        double A[9], b[3];
        fix16_t Aq[9];
        qahrs_vec3_t bq;
        double amax = 0;
        for (int i = 0; i < 9; i++) {
            double v = scale * ((i % 4 == 0 ? 1.0 : 0.0) + 0.3 * (urand() - 0.5));
            Aq[i] = f16(v);
            A[i] = Aq[i] / 65536.0; /* the reference uses exactly what the code gets */
            if (fabs(A[i]) > amax)
                amax = fabs(A[i]);
        }
        for (int j = 0; j < 3; j++)
            b[j] = (urand() - 0.5) * 2.0;
        bq.x = f16(b[0]), bq.y = f16(b[1]), bq.z = f16(b[2]);
        b[0] = bq.x / 65536.0, b[1] = bq.y / 65536.0, b[2] = bq.z / 65536.0;

        qahrs_magmodel_t mm, mm2;
        assert_int_equal(qahrs_magmodel_from_magcal(&mm, Aq, &bq), QAHRS_OK);
        /* the same model built from S = A^T, h = b^T gives identical bits */
        fix16_t S[9];
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++)
                S[3 * r + c] = Aq[3 * c + r];
        assert_int_equal(qahrs_magmodel_init(&mm2, S, &bq), QAHRS_OK);

        for (int k = 0; k < 200; k++) {
            double u[3];
            qahrs_vec3_t uq, o, o2;
            for (int j = 0; j < 3; j++)
                u[j] = (urand() - 0.5) * 8.0; /* +-4 gauss */
            uq.x = f16(u[0]), uq.y = f16(u[1]), uq.z = f16(u[2]);
            u[0] = uq.x / 65536.0, u[1] = uq.y / 65536.0, u[2] = uq.z / 65536.0;
            double d[3] = {u[0] - b[0], u[1] - b[1], u[2] - b[2]};
            /* MATLAB: corrected = (u - b) * A, row vector times matrix */
            double want[3];
            for (int c = 0; c < 3; c++)
                want[c] = d[0] * A[0 * 3 + c] + d[1] * A[1 * 3 + c] + d[2] * A[2 * 3 + c];
            int rc = qahrs_magmodel_apply(&mm, &uq, &o);
            if (fabs(want[0]) >= 32767 || fabs(want[1]) >= 32767 || fabs(want[2]) >= 32767)
                continue;
            assert_int_equal(rc, QAHRS_OK);
            assert_int_equal(qahrs_magmodel_apply(&mm2, &uq, &o2), QAHRS_OK);
            assert_int_equal(o.x, o2.x);
            assert_int_equal(o.y, o2.y);
            assert_int_equal(o.z, o2.z);
            double got[3] = {o.x / 65536.0, o.y / 65536.0, o.z / 65536.0};
            double bnd = bound_units(amax, d);
            double nrm = sqrt(want[0] * want[0] + want[1] * want[1] + want[2] * want[2]);
            for (int c = 0; c < 3; c++) {
                double e = fabs(got[c] - want[c]);
                assert_true(e <= bnd);
                if (e > worst_abs)
                    worst_abs = e;
                if (nrm > 0.05 && e / nrm > worst_rel)
                    worst_rel = e / nrm;
            }
        }
    }
    printf("magcal form vs double (u - b) * A: max error %.3g units, %.3g of |m| "
           "(A scales 0.02 .. 3, |u| <= 4)\n",
           worst_abs, worst_rel);
}

static void test_identity_and_pure_offset_are_exact(void **state)
{
    (void)state;
    qahrs_magmodel_t mm;
    qahrs_magmodel_identity(&mm);
    qahrs_vec3_t u = {12345, -67890, 1 << 20}, o;
    assert_int_equal(qahrs_magmodel_apply(&mm, &u, &o), QAHRS_OK);
    /* identity mantissa is 2^14 with e = 1: products are exact halves */
    assert_int_equal(o.x, u.x);
    assert_int_equal(o.y, u.y);
    assert_int_equal(o.z, u.z);
    static const fix16_t I[9] = {65536, 0, 0, 0, 65536, 0, 0, 0, 65536};
    qahrs_vec3_t h = {65536, -32768, 7};
    assert_int_equal(qahrs_magmodel_init(&mm, I, &h), QAHRS_OK);
    assert_int_equal(qahrs_magmodel_apply(&mm, &u, &o), QAHRS_OK);
    assert_int_equal(o.x, u.x - h.x);
    assert_int_equal(o.y, u.y - h.y);
    assert_int_equal(o.z, u.z - h.z);
}

static void test_range_limits_and_bad_arguments(void **state)
{
    (void)state;
    qahrs_magmodel_t mm;
    static const fix16_t Z[9] = {0};
    static const fix16_t big[9] = {200 * 65536, 0, 0, 0, 200 * 65536, 0, 0, 0, 200 * 65536};
    qahrs_vec3_t h = {0, 0, 0}, o;
    assert_int_equal(qahrs_magmodel_init(&mm, Z, &h), QAHRS_ERR_DEGENERATE);
    assert_int_equal(qahrs_magmodel_init(NULL, big, &h), QAHRS_ERR_INVAL);
    assert_int_equal(qahrs_magmodel_from_magcal(&mm, NULL, &h), QAHRS_ERR_INVAL);
    /* |u - h| >= 8192 units is refused */
    qahrs_magmodel_identity(&mm);
    qahrs_vec3_t far = {2048 * 65536, 0, 0}, near = {2047 * 65536, 0, 0};
    assert_int_equal(qahrs_magmodel_apply(&mm, &far, &o), QAHRS_ERR_RANGE);
    assert_int_equal(qahrs_magmodel_apply(&mm, &near, &o), QAHRS_OK);
    assert_int_equal(o.x, near.x);
    /* wrap-around of u - h is caught: u = +30000, h = -30000 */
    qahrs_vec3_t h2 = {-30000 * 65536, 0, 0}, u2 = {30000 * 65536, 0, 0};
    static const fix16_t I[9] = {65536, 0, 0, 0, 65536, 0, 0, 0, 65536};
    assert_int_equal(qahrs_magmodel_init(&mm, I, &h2), QAHRS_OK);
    assert_int_equal(qahrs_magmodel_apply(&mm, &u2, &o), QAHRS_ERR_RANGE);
    /* output overflow saturates and reports */
    assert_int_equal(qahrs_magmodel_init(&mm, big, &h), QAHRS_OK);
    qahrs_vec3_t u3 = {1000 * 65536, -1000 * 65536, 65536}; /* 200 x 1000 > 32767 */
    assert_int_equal(qahrs_magmodel_apply(&mm, &u3, &o), QAHRS_ERR_RANGE);
    assert_int_equal(o.x, 0x7FFFFFFF);
    assert_int_equal(o.y, -0x7FFFFFFF);
    assert_true(fabs(o.z / 65536.0 - 200.0) < 0.01);
    assert_int_equal(qahrs_magmodel_apply(&mm, NULL, &o), QAHRS_ERR_INVAL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_magcal_form_matches_row_vector_double_reference),
        cmocka_unit_test(test_identity_and_pure_offset_are_exact),
        cmocka_unit_test(test_range_limits_and_bad_arguments),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
