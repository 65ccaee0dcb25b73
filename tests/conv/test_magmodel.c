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
#include <stdlib.h>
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

/* ---- Raw-count model (qahrs_magmodel_apply_raw): datasheet sensitivity folded in ---- */
static const double mag_gauss_per_lsb[4] = {0.14e-3, 0.29e-3, 0.43e-3, 0.58e-3};

/* Reference in double: m = S (k raw - h) with the S = M 2^(e-15) and h the model holds. Returns
 * the error in Q16.16 LSB of component c and stores the documented bound in *bnd. */
static double raw_err(const qahrs_magmodel_t *mm, const qahrs_magmodel_raw_t *mr, int fs,
                      const int16_t raw[3], const qahrs_vec3_t *o, int c, double *bnd)
{
    double k = mag_gauss_per_lsb[fs];
    const int32_t *h = &mm->h.x;
    double want = 0, l1 = 0, srow = 0;
    for (int j = 0; j < 3; j++) {
        double sij = ldexp((double)mm->m[3 * c + j], mm->e - 15);
        want += sij * (k * raw[j] - h[j] / 65536.0);
        l1 += fabs((double)raw[j]);
        srow += fabs(sij) * fabs((double)raw[j]);
    }
    /* R rounding 2^-(s+1) per count, c and final rounding 1 LSB, K's own rounding (2^-41 k
     * relative to k 2^40 >= 1.5e8) far below: 1e-8 relative */
    *bnd = ldexp(1.0, -(mr->s + 1)) * l1 + 1.0 + 1e-8 * srow * k * 65536.0;
    const fix16_t *got = &o->x;
    return fabs(got[c] - want * 65536.0);
}

static void test_raw_model_matches_double_every_full_scale(void **state)
{
    (void)state;
    double worst = 0, worst_earth = 0, worst_vs_two_step = 0, worst_vs_input = 0;
    for (int trial = 0; trial < 400; trial++) {
        int fs = trial % 4;
        double scale = trial % 5 == 0 ? 3.5 : 0.5 + urand();
        fix16_t S[9];
        double Sd[9];
        for (int i = 0; i < 9; i++) {
            Sd[i] = scale * ((i % 4 == 0 ? 1.0 : 0.0) + 0.4 * (urand() - 0.5));
            S[i] = f16(Sd[i]);
        }
        qahrs_vec3_t h = {f16((urand() - 0.5) * 2.0), f16((urand() - 0.5) * 2.0),
                          f16((urand() - 0.5) * 2.0)};
        qahrs_magmodel_t mm;
        qahrs_magmodel_raw_t mr, mr2;
        assert_int_equal(qahrs_magmodel_init(&mm, S, &h), QAHRS_OK);
        assert_int_equal(qahrs_magmodel_raw_from_model(&mm, (qahrs_mag_fs_t)fs, &mr), QAHRS_OK);
        assert_int_equal(qahrs_magmodel_raw_init(&mr2, S, &h, (qahrs_mag_fs_t)fs), QAHRS_OK);
        assert_memory_equal(mr.r, mr2.r, sizeof mr.r); /* fields: padding may differ */
        assert_int_equal(mr.s, mr2.s);
        assert_memory_equal(mr.c, mr2.c, sizeof mr.c);
        int rmax = 0;
        for (int i = 0; i < 9; i++)
            rmax = abs(mr.r[i]) > rmax ? abs(mr.r[i]) : rmax;
        assert_true(rmax <= 16383 && rmax > 8191); /* the largest element uses 14 bits */
        for (int n = 0; n < 300; n++) {
            int16_t raw[3];
            int earth = n >= 8 && n % 2; /* |u| <= 0.6 gauss per axis: the earth's field */
            for (int j = 0; j < 3; j++) {
                double lim = earth ? 0.6 / mag_gauss_per_lsb[fs] : 32768.0;
                int32_t v = (int32_t)floor((urand() * 2.0 - 1.0) * lim);
                raw[j] = (int16_t)(v > 32767 ? 32767 : v < -32768 ? -32768 : v);
            }
            if (n < 8) { /* the extremes: every sign pattern of full scale */
                for (int j = 0; j < 3; j++)
                    raw[j] = (n >> j) & 1 ? 32767 : -32768;
            }
            qahrs_vec3_t o, u, o2;
            qahrs_magmodel_apply_raw(&mr, raw, &o);
            /* the two-step path (exact units, then the Q16.16 model) agrees closely */
            assert_int_equal(qahrs_units_mag((qahrs_mag_fs_t)fs, raw, &u), QAHRS_OK);
            int rc2 = qahrs_magmodel_apply(&mm, &u, &o2);
            for (int c = 0; c < 3; c++) {
                double bnd, e = raw_err(&mm, &mr, fs, raw, &o, c, &bnd);
                assert_true(e <= bnd);
                if (e > worst)
                    worst = e;
                if (earth && e > worst_earth)
                    worst_earth = e;
                if (rc2 == QAHRS_OK) {
                    double d2 = fabs((double)((&o.x)[c] - (&o2.x)[c]));
                    if (d2 > worst_vs_two_step)
                        worst_vs_two_step = d2;
                }
                /* against the S and h the user typed (includes the model's mantissa rounding) */
                double want = 0;
                for (int j = 0; j < 3; j++)
                    want += S[3 * c + j] / 65536.0 *
                            (mag_gauss_per_lsb[fs] * raw[j] - (&h.x)[j] / 65536.0);
                double ei = fabs((&o.x)[c] / 65536.0 - want);
                /* model mantissa 2^-16 and R 2^-14 relative to the largest |S_ij|, times |u|_1 */
                double smax = 0, ul1 = 0;
                for (int j = 0; j < 9; j++)
                    smax = fabs(S[j] / 65536.0) > smax ? fabs(S[j] / 65536.0) : smax;
                for (int j = 0; j < 3; j++)
                    ul1 += fabs(mag_gauss_per_lsb[fs] * raw[j]) + fabs((&h.x)[j] / 65536.0);
                assert_true(ei <= (ldexp(1.0, -14) + ldexp(1.0, -16)) * smax * ul1 + 2.0 / 65536.0);
                if (ei / (smax * ul1) > worst_vs_input)
                    worst_vs_input = ei / (smax * ul1);
            }
        }
    }
    printf("raw-count model vs double S (k raw - h): max error %.1f LSB = %.3g gauss (all counts, "
           "S up to 3.5, every full scale); %.1f LSB = %.3g gauss for |u| <= 0.6 gauss\n",
           worst, worst / 65536.0, worst_earth, worst_earth / 65536.0);
    printf(
        "  vs the two-step path (units_mag + apply): max difference %.1f LSB; vs the typed S, h: "
        "%.3g of max|S_ij| (|u|_1 + |h|_1)\n",
        worst_vs_two_step, worst_vs_input);
}

/* Every int16 count on every axis with the largest multipliers the model allows in every row
 * and alternating signs: the exact row sums reach their limit (UBSan would see an overflow). */
static void test_raw_model_every_count_at_the_range_limit(void **state)
{
    (void)state;
    static const fix16_t S[9] = {65536, -65536, 65536, -65536, 65536, 65536, 65536, 65536, -65536};
    qahrs_vec3_t h = {f16(0.3), f16(-0.2), f16(0.1)};
    double worst = 0;
    for (int fs = 0; fs < 4; fs++) {
        qahrs_magmodel_t mm;
        qahrs_magmodel_raw_t mr;
        assert_int_equal(qahrs_magmodel_init(&mm, S, &h), QAHRS_OK);
        assert_int_equal(qahrs_magmodel_raw_from_model(&mm, (qahrs_mag_fs_t)fs, &mr), QAHRS_OK);
        for (int32_t c = -32768; c <= 32767; c++) {
            int16_t raw[3] = {(int16_t)c, (int16_t)(-1 - c), (int16_t)c};
            qahrs_vec3_t o;
            qahrs_magmodel_apply_raw(&mr, raw, &o);
            for (int k = 0; k < 3; k++) {
                double bnd, e = raw_err(&mm, &mr, fs, raw, &o, k, &bnd);
                assert_true(e <= bnd);
                if (e > worst)
                    worst = e;
            }
        }
    }
    printf("raw-count model, every count at the range limit: max error %.1f LSB (%.3g gauss)\n",
           worst, worst / 65536.0);
}

static void test_raw_model_identity_matches_units_and_bad_arguments(void **state)
{
    (void)state;
    qahrs_magmodel_t mm;
    qahrs_magmodel_raw_t mr;
    qahrs_magmodel_identity(&mm);
    assert_int_equal(qahrs_magmodel_raw_from_model(&mm, QAHRS_MAG_FS_4GS, &mr), QAHRS_OK);
    assert_int_equal(mr.s, 10);
    assert_int_equal(mr.r[1], 0);
    assert_int_equal(mr.c[0], 0);
    double worst = 0;
    for (int32_t c = -32768; c <= 32767; c += 3) {
        int16_t raw[3] = {(int16_t)c, 0, 0};
        qahrs_vec3_t o, u;
        qahrs_magmodel_apply_raw(&mr, raw, &o);
        assert_int_equal(qahrs_units_mag(QAHRS_MAG_FS_4GS, raw, &u), QAHRS_OK);
        assert_int_equal(o.y, 0);
        assert_int_equal(o.z, 0);
        double e = fabs((double)(o.x - u.x));
        if (e > worst)
            worst = e;
    }
    printf("identity raw model vs qahrs_units_mag: max difference %.0f LSB\n", worst);
    assert_true(worst <= 0.5 * 32768.0 / 1024.0 + 1.0);
    /* bad arguments */
    static const fix16_t I[9] = {65536, 0, 0, 0, 65536, 0, 0, 0, 65536};
    static const fix16_t huge[9] = {30000 * 65536, 0, 0, 0, 1, 0, 0, 0, 1};
    qahrs_vec3_t h0 = {0, 0, 0}, hbig = {30000 * 65536, 0, 0};
    assert_int_equal(qahrs_magmodel_raw_from_model(NULL, QAHRS_MAG_FS_4GS, &mr), QAHRS_ERR_INVAL);
    assert_int_equal(qahrs_magmodel_raw_from_model(&mm, QAHRS_MAG_FS_4GS, NULL), QAHRS_ERR_INVAL);
    assert_int_equal(qahrs_magmodel_raw_from_model(&mm, (qahrs_mag_fs_t)4, &mr), QAHRS_ERR_INVAL);
    assert_int_equal(qahrs_magmodel_raw_init(&mr, I, &h0, (qahrs_mag_fs_t)-1), QAHRS_ERR_INVAL);
    assert_int_equal(qahrs_magmodel_raw_init(&mr, huge, &h0, QAHRS_MAG_FS_16GS), QAHRS_ERR_RANGE);
    assert_int_equal(qahrs_magmodel_raw_init(&mr, I, &hbig, QAHRS_MAG_FS_4GS), QAHRS_ERR_RANGE);
    static const fix16_t Z[9] = {0};
    assert_int_equal(qahrs_magmodel_raw_init(&mr, Z, &h0, QAHRS_MAG_FS_4GS), QAHRS_ERR_DEGENERATE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_magcal_form_matches_row_vector_double_reference),
        cmocka_unit_test(test_identity_and_pure_offset_are_exact),
        cmocka_unit_test(test_range_limits_and_bad_arguments),
        cmocka_unit_test(test_raw_model_matches_double_every_full_scale),
        cmocka_unit_test(test_raw_model_every_count_at_the_range_limit),
        cmocka_unit_test(test_raw_model_identity_matches_units_and_bad_arguments),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
