/* qahrs_vec: rsqrt accuracy over the whole mantissa range, the table against double,
 * overflow-free normalisation at the extremes, zero vectors, quaternion operations and format
 * conversions, all against double precision computed here. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <cmocka.h>

#include "core_test_util.h"
#include "qahrs/qahrs_error.h"
#include "qahrs/qahrs_formats.h"
#include "qahrs/qahrs_vec.h"
#include "../common/qahrs_test_rng.h"

static uint32_t rng_state = 2463534242u;
static uint32_t rng(void)
{
    return qahrs_test_xorshift32(&rng_state);
}

static void test_rsqrt_fast_and_precise_relative_error_over_full_range(void **state)
{
    (void)state;
    double worst_fast = 0.0, worst_prec = 0.0;
    for (uint64_t m = 1uLL << 30; m < (1uLL << 32); m += 997) {
        double x = (double)m / 4294967296.0, ref = 1.0 / sqrt(x);
        double ef = fabs((double)qahrs_rsqrt_mant_fast((uint32_t)m) / 32768.0 - ref) / ref;
        double ep = fabs((double)qahrs_rsqrt_mant((uint32_t)m) / 1073741824.0 - ref) / ref;
        worst_fast = ef > worst_fast ? ef : worst_fast;
        worst_prec = ep > worst_prec ? ep : worst_prec;
    }
    printf("  rsqrt fast: max relative error %.3g (%.1f bits); precise: %.3g (%.1f bits)\n",
           worst_fast, -log2(worst_fast), worst_prec, -log2(worst_prec));
    assert_true(worst_fast < 3.2e-5);
    assert_true(worst_prec < 3e-9);
}

static void test_rsqrt_q30_and_sqrt_q30_against_double(void **state)
{
    (void)state;
    double we = 0.0, ws = 0.0;
    for (int i = 0; i < 200000; i++) {
        int32_t x = (int32_t)(rng() >> 1);
        if (i % 3 == 0) {
            x >>= rng() % 30;
        }
        if (x <= 0) {
            continue;
        }
        double xv = q30_to_dbl(x);
        double r = 1.0 / sqrt(xv);
        if (r < 32767.0) {
            double e = fabs(f16_to_dbl(qahrs_rsqrt_q30(x)) - r) / r;
            /* Q16.16 output resolution adds 2^-17 absolute */
            e = e - 0.5 / 65536.0 / r;
            we = e > we ? e : we;
        }
        double sv = q30_to_dbl(qahrs_sqrt_q30(x)), sr = sqrt(xv);
        double es = fabs(sv - sr) - 1.0 / 1073741824.0; /* minus 1 LSB of resolution */
        es = es / sr;
        ws = es > ws ? es : ws;
    }
    printf("  rsqrt_q30 max relative error beyond output rounding %.3g; sqrt_q30 %.3g\n", we, ws);
    assert_true(we < 1e-8);
    assert_true(ws < 1e-8);
    assert_int_equal(qahrs_rsqrt_q30(0), 0);
    assert_int_equal(qahrs_rsqrt_q30(-5), 0);
    assert_int_equal(qahrs_sqrt_q30(0), 0);
    assert_int_equal(qahrs_rsqrt_q30(QAHRS_Q30_ONE), 65536);
}

static void check_unit(const qahrs_vec3_t *v, double *e15, double *e30, double *e24)
{
    double d[3] = {(double)v->x, (double)v->y, (double)v->z};
    double n = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    qahrs_q15_t u15[3];
    qahrs_q30_t u30[3], u24[3];
    assert_int_equal(qahrs_vec3_unit_q15(v, u15), QAHRS_OK);
    assert_int_equal(qahrs_vec3_unit_q30(v, u30), QAHRS_OK);
    assert_int_equal(qahrs_vec3_unit_nr(v, u24), QAHRS_OK);
    for (int i = 0; i < 3; i++) {
        double ref = d[i] / n;
        double a = fabs((double)u15[i] / 32768.0 - ref), b = fabs(q30_to_dbl(u30[i]) - ref);
        double c = fabs(q30_to_dbl(u24[i]) - ref);
        *e15 = a > *e15 ? a : *e15;
        *e30 = b > *e30 ? b : *e30;
        *e24 = c > *e24 ? c : *e24;
    }
}

static void test_normalise_never_overflows_and_is_accurate(void **state)
{
    (void)state;
    double e15 = 0.0, e30 = 0.0, e24 = 0.0;
    const int32_t ext[] = {INT32_MIN, -INT32_MAX, 32767 * 65536, -32767 * 65536, 1,
                           -1,        0,          65536,         12345,          1 << 30};
    for (size_t i = 0; i < sizeof ext / sizeof ext[0]; i++) {
        for (size_t j = 0; j < sizeof ext / sizeof ext[0]; j++) {
            for (size_t k = 0; k < sizeof ext / sizeof ext[0]; k++) {
                qahrs_vec3_t v = {ext[i], ext[j], ext[k]};
                if (v.x == 0 && v.y == 0 && v.z == 0) {
                    continue;
                }
                check_unit(&v, &e15, &e30, &e24);
            }
        }
    }
    for (int i = 0; i < 300000; i++) {
        qahrs_vec3_t v = {(int32_t)rng(), (int32_t)rng(), (int32_t)rng()};
        uint32_t s = rng() % 31;
        v.x >>= s;
        v.y >>= (s + rng() % 4) % 31;
        v.z >>= s;
        if (v.x == 0 && v.y == 0 && v.z == 0) {
            continue;
        }
        check_unit(&v, &e15, &e30, &e24);
    }
    printf("  unit vector max component error: Q1.15 %.3g (%.2f LSB), Q2.30 %.3g (%.2f LSB)\n", e15,
           e15 * 32768.0, e30, e30 * 1073741824.0);
    assert_true(e15 < 3.0 / 32768.0);
    assert_true(e30 < 8.0 / 1073741824.0);
    /* The Madgwick filter's unit vector (24-bit products, 1/|c| by qahrs_rsqrt_mant_nr16_c, 1e-9
     * of 1/|c| from the precise one): the dropped low bytes of c and 1/|c| cost
     * < (2^31 + 2^30) / 2^22 = 768 LSB beyond the precise version's 8 */
    printf("  unit vector (24-bit products, qahrs_vec3_unit_nr) max component error %.3g "
           "(%.1f LSB)\n",
           e24, e24 * 1073741824.0);
    assert_true(e24 < 777.0 / 1073741824.0);
}

static void test_zero_vector_is_degenerate_not_divided(void **state)
{
    (void)state;
    const qahrs_vec3_t z = {0, 0, 0};
    qahrs_q15_t u15[3] = {1, 1, 1};
    qahrs_q30_t u30[3] = {1, 1, 1};
    qahrs_vec3_t o = {1, 1, 1};
    assert_int_equal(qahrs_vec3_unit_q15(&z, u15), QAHRS_ERR_DEGENERATE);
    assert_int_equal(qahrs_vec3_unit_q30(&z, u30), QAHRS_ERR_DEGENERATE);
    assert_int_equal(u30[0] | u30[1] | u30[2], 0);
    u30[0] = u30[1] = u30[2] = 1;
    assert_int_equal(qahrs_vec3_unit_nr(&z, u30), QAHRS_ERR_DEGENERATE);
    assert_int_equal(qahrs_vec3_normalize(&z, &o), QAHRS_ERR_DEGENERATE);
    for (int i = 0; i < 3; i++) {
        assert_int_equal(u15[i], 0);
        assert_int_equal(u30[i], 0);
    }
    assert_int_equal(o.x, 0);
    qahrs_quat_t q = {0, 0, 0, 0};
    assert_int_equal(qahrs_quat_normalize(&q), QAHRS_ERR_DEGENERATE);
    qahrs_quat_t q2;
    assert_int_equal(qahrs_quat_from_fix16(0, 0, 0, 0, &q2), QAHRS_ERR_DEGENERATE);
    assert_int_equal(q2.w, QAHRS_Q30_ONE);
}

static void rand_quat(double q[4])
{
    double n = 0.0;
    for (int i = 0; i < 4; i++) {
        q[i] = (double)(int32_t)rng() / 2147483648.0;
        n += q[i] * q[i];
    }
    n = sqrt(n);
    for (int i = 0; i < 4; i++) {
        q[i] /= n;
    }
}

static void to_fixq(const double d[4], qahrs_quat_t *q)
{
    q->w = dbl_to_q30(d[0]);
    q->x = dbl_to_q30(d[1]);
    q->y = dbl_to_q30(d[2]);
    q->z = dbl_to_q30(d[3]);
}

static void test_quat_normalize_mul_rotate_against_double(void **state)
{
    (void)state;
    double en = 0.0, em = 0.0, er = 0.0, ef = 0.0;
    for (int t = 0; t < 100000; t++) {
        double a[4], b[4];
        rand_quat(a);
        rand_quat(b);
        /* normalise a scaled, non-unit copy (any scale, any Q2.30 value) */
        double sc = ldexp(1.0, -(int)(rng() % 20)) * (0.5 + (double)(rng() % 1000) / 700.0);
        qahrs_quat_t qa = {dbl_to_q30(a[0] * sc), dbl_to_q30(a[1] * sc), dbl_to_q30(a[2] * sc),
                           dbl_to_q30(a[3] * sc)};
        double in[4], nn = 0.0; /* reference: the quantised input, normalised in double */
        quat_fix_to_dbl(&qa, in);
        for (int i = 0; i < 4; i++) {
            nn += in[i] * in[i];
        }
        nn = sqrt(nn);
        assert_int_equal(qahrs_quat_normalize(&qa), QAHRS_OK);
        double qd[4];
        quat_fix_to_dbl(&qa, qd);
        for (int i = 0; i < 4; i++) {
            double e = fabs(qd[i] - in[i] / nn);
            en = e > en ? e : en;
        }
        qahrs_quat_t fa, fb, fo;
        to_fixq(a, &fa);
        to_fixq(b, &fb);
        qahrs_quat_mul(&fa, &fb, &fo);
        double ref[4] = {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
                         a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
                         a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
                         a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
        quat_fix_to_dbl(&fo, qd);
        for (int i = 0; i < 4; i++) {
            double e = fabs(qd[i] - ref[i]);
            em = e > em ? e : em;
        }
        /* rotate v (Q16.16, |v| up to 1000) and back */
        double v[3] = {(double)(int32_t)rng() / 2147483648.0 * 577.0,
                       (double)(int32_t)rng() / 2147483648.0 * 577.0,
                       (double)(int32_t)rng() / 2147483648.0 * 577.0};
        qahrs_vec3_t fv, fr, fi;
        vec_from_dbl(v, &fv);
        double vq[4] = {0, f16_to_dbl(fv.x), f16_to_dbl(fv.y), f16_to_dbl(fv.z)}, t1[4], t2[4];
        double ac[4] = {a[0], -a[1], -a[2], -a[3]};
        /* q v q* in double */
        t1[0] = a[0] * vq[0] - a[1] * vq[1] - a[2] * vq[2] - a[3] * vq[3];
        t1[1] = a[0] * vq[1] + a[1] * vq[0] + a[2] * vq[3] - a[3] * vq[2];
        t1[2] = a[0] * vq[2] - a[1] * vq[3] + a[2] * vq[0] + a[3] * vq[1];
        t1[3] = a[0] * vq[3] + a[1] * vq[2] - a[2] * vq[1] + a[3] * vq[0];
        t2[1] = t1[0] * ac[1] + t1[1] * ac[0] + t1[2] * ac[3] - t1[3] * ac[2];
        t2[2] = t1[0] * ac[2] - t1[1] * ac[3] + t1[2] * ac[0] + t1[3] * ac[1];
        t2[3] = t1[0] * ac[3] + t1[1] * ac[2] - t1[2] * ac[1] + t1[3] * ac[0];
        qahrs_quat_rotate(&fa, &fv, &fr);
        double rd[3];
        vec_to_dbl(&fr, rd);
        for (int i = 0; i < 3; i++) {
            double e = fabs(rd[i] - t2[i + 1]);
            er = e > er ? e : er;
        }
        qahrs_quat_rotate_inv(&fa, &fr, &fi);
        vec_to_dbl(&fi, rd);
        double vd[3];
        vec_to_dbl(&fv, vd);
        for (int i = 0; i < 3; i++) {
            double e = fabs(rd[i] - vd[i]);
            ef = e > ef ? e : ef;
        }
    }
    printf(
        "  quat_normalize max err %.3g (%.2f LSB Q2.30); quat_mul %.3g (%.2f LSB); rotate |v|<1000 "
        "%.3g (%.2f LSB Q16.16); rotate+inverse round trip %.3g\n",
        en, en * 1073741824.0, em, em * 1073741824.0, er, er * 65536.0, ef);
    assert_true(en < 8.0 / 1073741824.0);
    assert_true(em < 4.0 / 1073741824.0);
    assert_true(er < 6.0 / 65536.0);
    assert_true(ef < 12.0 / 65536.0);
}

/* qahrs_quat_renormalize: series path (|q|^2 - 1 < 2^-7) and rsqrt path, norms 1/2 .. 2 */
static void test_quat_renormalize_near_one_and_far(void **state)
{
    (void)state;
    double e_near = 0.0, e_far = 0.0;
    for (int t = 0; t < 200000; t++) {
        double a[4];
        rand_quat(a);
        double sc = (t % 2) ? 1.0 + ((double)(rng() % 20001) - 10000.0) / 10000.0 * 0.0045
                            : 0.71 + (double)(rng() % 10000) / 10000.0 * 1.27;
        qahrs_quat_t q = {dbl_to_q30(a[0] * sc), dbl_to_q30(a[1] * sc), dbl_to_q30(a[2] * sc),
                          dbl_to_q30(a[3] * sc)};
        double in[4], nn = 0.0, o[4];
        quat_fix_to_dbl(&q, in);
        for (int i = 0; i < 4; i++) {
            nn += in[i] * in[i];
        }
        nn = sqrt(nn);
        qahrs_quat_renormalize(&q);
        quat_fix_to_dbl(&q, o);
        for (int i = 0; i < 4; i++) {
            double e = fabs(o[i] - in[i] / nn);
            if (t % 2) {
                e_near = e > e_near ? e : e_near;
            } else {
                e_far = e > e_far ? e : e_far;
            }
        }
    }
    printf(
        "  quat_renormalize max component error: |q| within 0.45%% of 1 (series) %.3g (%.2f LSB), "
        "|q| in [0.71, 1.98] %.3g (%.2f LSB)\n",
        e_near, e_near * 1073741824.0, e_far, e_far * 1073741824.0);
    assert_true(e_near < 12.0 / 1073741824.0);
    assert_true(e_far < 16.0 / 1073741824.0);
}

static void test_conversions_and_from_fix16(void **state)
{
    (void)state;
    assert_int_equal(qahrs_q30_from_fix16(65536), QAHRS_Q30_ONE);
    assert_int_equal(qahrs_q30_from_fix16(-65536), -QAHRS_Q30_ONE);
    assert_int_equal(qahrs_q30_from_fix16(0x20000), INT32_MAX);  /* 2.0 saturates */
    assert_int_equal(qahrs_q30_from_fix16(-0x20000), INT32_MIN); /* -2.0 is representable */
    assert_int_equal(qahrs_q30_from_fix16(-0x7FFFFFFF), INT32_MIN);
    assert_int_equal(qahrs_fix16_from_q30(QAHRS_Q30_ONE), 65536);
    assert_int_equal(qahrs_fix16_from_q30(8192), 1);  /* half an LSB rounds up */
    assert_int_equal(qahrs_fix16_from_q30(-8192), 0); /* -1/2 rounds up to 0 */
    assert_int_equal(qahrs_fix16_from_q30(-8193), -1);
    /* a huge, non-unit quaternion in Q16.16 (no saturation of the direction) */
    qahrs_quat_t q;
    assert_int_equal(qahrs_quat_from_fix16(1000 * 65536, 999 * 65536, 0, -5 * 65536, &q), QAHRS_OK);
    double n = sqrt(1000.0 * 1000.0 + 999.0 * 999.0 + 25.0);
    assert_true(fabs(q30_to_dbl(q.w) - 1000.0 / n) < 4e-9);
    assert_true(fabs(q30_to_dbl(q.x) - 999.0 / n) < 4e-9);
    assert_true(fabs(q30_to_dbl(q.z) + 5.0 / n) < 4e-9);
    fix16_t o[4];
    qahrs_quat_to_fix16(&q, o);
    assert_true(abs(o[0] - dbl_to_fix16(1000.0 / n)) <= 1);
    qahrs_quat_t c;
    qahrs_quat_conj(&q, &c);
    assert_int_equal(c.x, -q.x);
    assert_int_equal(c.w, q.w);
}

static void test_clz_and_rounding_helpers(void **state)
{
    (void)state;
    assert_int_equal(qahrs_clz32(0), 32);
    assert_int_equal(qahrs_clz32(1), 31);
    assert_int_equal(qahrs_clz32(0x80000000u), 0);
    for (int i = 0; i < 100000; i++) {
        uint32_t x = rng() >> (rng() % 32);
        int n = 0;
        while (n < 32 && !(x & (0x80000000u >> n))) {
            n++;
        }
        assert_int_equal(qahrs_clz32(x), n);
        int32_t v = (int32_t)rng();
        uint8_t s = (uint8_t)(1 + rng() % 31);
        assert_int_equal(qahrs_rshift_round32(v, s),
                         (int32_t)floor((double)v / ldexp(1.0, s) + 0.5));
    }
    assert_int_equal(qahrs_q30_to_q15(QAHRS_Q30_ONE), 32767); /* +1 saturates */
    assert_int_equal(qahrs_q30_to_q15(-QAHRS_Q30_ONE), -32768);
    assert_int_equal(qahrs_q30_from_q15(-32768), -QAHRS_Q30_ONE);
    assert_int_equal(qahrs_q30_from_q15(16384), QAHRS_Q30_ONE / 2);
    assert_int_equal(qahrs_q29_from_q30(QAHRS_Q30_ONE), QAHRS_Q29_ONE); /* 1.0 stays 1.0 */
    assert_int_equal(qahrs_q29_from_q30(-3), -2);
    assert_int_equal(QAHRS_Q28_ONE, 1u << 28);
    assert_int_equal(qahrs_sat16(40000), 32767);
    assert_int_equal(qahrs_sat16(-40000), -32768);
}

static void test_quat_to_q15_equals_q30_to_q15(void **state)
{
    (void)state;
    const int32_t edge[] = {INT32_MIN,   INT32_MAX,  0,          1,           -1,
                            0x3FFFC000,  0x3FFFBFFF, 0x40000000, -0x40004000, -0x40004001,
                            -0x40000000, 0x4000,     0x3FFF,     -0x4000,     -0x4001,
                            0x7FFF,      0x8000,     -0x8000,    0xC000,      -0xC000};
    long n = 0;
    for (long i = 0; i < 400000; i++) {
        const long ne = (long)(sizeof edge / sizeof edge[0]);
        int32_t v[4];
        for (int k = 0; k < 4; k++) {
            v[k] = i < ne ? edge[(i + k) % ne] : (int32_t)rng() >> (rng() % 20);
            if (i >= ne && (rng() & 7) == 0) {
                v[k] = (int32_t)((uint32_t)edge[rng() % (uint32_t)ne] + rng() % 5u - 2u);
            }
        }
        const qahrs_quat_t q = {v[0], v[1], v[2], v[3]};
        qahrs_q15_t out[4];
        qahrs_quat_to_q15(&q, out);
        for (int k = 0; k < 4; k++) {
            assert_int_equal(out[k], qahrs_q30_to_q15(v[k]));
            n++;
        }
    }
    printf("  qahrs_quat_to_q15 == qahrs_q30_to_q15 on %ld components (edges, ties, random)\n", n);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rsqrt_fast_and_precise_relative_error_over_full_range),
        cmocka_unit_test(test_rsqrt_q30_and_sqrt_q30_against_double),
        cmocka_unit_test(test_normalise_never_overflows_and_is_accurate),
        cmocka_unit_test(test_zero_vector_is_degenerate_not_divided),
        cmocka_unit_test(test_quat_normalize_mul_rotate_against_double),
        cmocka_unit_test(test_quat_renormalize_near_one_and_far),
        cmocka_unit_test(test_conversions_and_from_fix16),
        cmocka_unit_test(test_clz_and_rounding_helpers),
        cmocka_unit_test(test_quat_to_q15_equals_q30_to_q15),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
