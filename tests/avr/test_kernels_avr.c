/* On-target bit-exactness of the qahrs_fixed.h products (AVR assembly kernels, built at the
 * shipping optimisation level) and of the libfixmath functions qahrs uses: every vector is run in
 * simavr and compared with the host C reference (*_c in qahrs_fixed.h, libfixmath built for the
 * host with the same flags). >= 100,000 vectors per function: all pairs of edge values
 * (INT32_MIN/MAX, 0, +-1, 2^29/2^30/2^15/2^16 boundaries, byte patterns that stress carry chains),
 * edge x random, exact rounding ties, and random operands of random magnitude. Prints the
 * measured cycles per call (call overhead included). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include <fix16.h>

#include "qahrs/qahrs_fixed.h"
#include "qahrs_avrsim.h"

#define BATCH 64
#define NVEC 100000L

static const char *elf_path;
static int expect_kernels = -1; /* --expect-kernels=0/1: what g_kernels must be (-1: not checked) */
static qahrs_avrsim_t *sim;

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;
static uint32_t rnd(void)
{
    /* xorshift64* */
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return (uint32_t)((rng_state * 2685821657736338717ull) >> 32);
}

/* A random operand of random magnitude and sign, sometimes with long runs of 0x00/0xFF bytes. */
static int32_t rnd_operand(void)
{
    uint32_t kind = rnd() % 8;
    uint32_t v = rnd();
    if (kind < 3) {
        unsigned bits = rnd() % 33;
        v = bits >= 32 ? v : (v & ((1u << bits) - 1u));
        if (rnd() & 1) {
            v = 0u - v;
        }
    } else if (kind == 3) {
        static const uint8_t pat[] = {0x00, 0xFF, 0x80, 0x7F, 0x01, 0xFE};
        v = 0;
        for (int i = 0; i < 4; i++) {
            v |= (uint32_t)((rnd() & 1) ? pat[rnd() % sizeof pat] : (uint8_t)rnd()) << (8 * i);
        }
    }
    return (int32_t)v;
}

static const int32_t edges[] = {
    0, 1, -1, 2, -2, 3, -3, INT32_MAX, INT32_MIN, INT32_MAX - 1, INT32_MIN + 1,
    1 << 29, (1 << 29) - 1, (1 << 29) + 1, -(1 << 29), -(1 << 29) - 1, -(1 << 29) + 1,
    1 << 30, (1 << 30) - 1, -(1 << 30), -(1 << 30) + 1, -(1 << 30) - 1,
    1 << 15, (1 << 15) - 1, -(1 << 15), 1 << 16, (1 << 16) - 1, -(1 << 16), -(1 << 16) + 1,
    1 << 14, -(1 << 14), 0xFF, 0x100, -0x100, 0x7FFF, -0x7FFF, 0x8000, 0xFFFF, 0x10000,
    0x00FFFFFF, 0x01000000, -0x01000000, 0x7F7F7F7F, (int32_t)0x80808080, 0x01010101,
    (int32_t)0xFF00FF00, 0x00FF00FF, 46341 << 15, -(46341 << 15), 0x5A827999, 0x2D413CCD};
#define NEDGES ((long)(sizeof edges / sizeof edges[0]))

typedef struct {
    const char *name;
    uint8_t op;
    int b_is_q15;
    int unary;
    int32_t (*ref)(int32_t a, int32_t b);
} fn_t;

static int32_t ref_q30(int32_t a, int32_t b) { return qahrs_mul_q30_c(a, b); }
static int32_t ref_q16(int32_t a, int32_t b) { return qahrs_mul_q16_c(a, b); }
static int32_t ref_q15x32(int32_t a, int32_t b) { return qahrs_mul_q15x32_c(a, (int16_t)b); }
static int32_t ref_fmul(int32_t a, int32_t b) { return fix16_mul(a, b); }
static int32_t ref_fdiv(int32_t a, int32_t b) { return fix16_div(a, b); }
static int32_t ref_fsqrt(int32_t a, int32_t b) { (void)b; return fix16_sqrt(a); }
static int32_t ref_m16su(int32_t a, int32_t b) { return qahrs_mul16su_c((int16_t)a, (uint16_t)b); }
static int32_t ref_m16u(int32_t a, int32_t b)
{
    return (int32_t)qahrs_mul16u_c((uint16_t)a, (uint16_t)b);
}
static int32_t ref_clz(int32_t a, int32_t b) { (void)b; return qahrs_clz32_c((uint32_t)a); }
static int32_t ref_m16(int32_t a, int32_t b) { return (int32_t)(int16_t)a * (int32_t)(int16_t)b; }

/* Operand pair number i of the test sequence for `fn`. */
static void operands(const fn_t *fn, long i, int32_t *a, int32_t *b)
{
    long ne = NEDGES;
    if (i < ne * ne) {
        *a = edges[i / ne];
        *b = edges[i % ne];
    } else if (i < ne * ne + 20000) {
        /* edge x random, both orders */
        int32_t e = edges[rnd() % ne];
        int32_t r = rnd_operand();
        if (i & 1) {
            *a = e;
            *b = r;
        } else {
            *a = r;
            *b = e;
        }
    } else if (i < ne * ne + 30000) {
        /* exact rounding ties: a = 2^(s-1) times an odd b puts the product on a .5 boundary */
        int s = fn->op == 1 ? 30 : fn->op == 3 ? 15 : 16;
        *a = (int32_t)1 << (s - 1 - (int)(rnd() % 3));
        if (rnd() & 1) {
            *a = -*a;
        }
        *b = (int32_t)(rnd_operand() | 1);
    } else {
        *a = rnd_operand();
        *b = rnd_operand();
    }
    if (fn->b_is_q15) {
        *b = (int16_t)*b;
    }
    if (fn->op == 7 || fn->op == 8 || fn->op == 11) { /* 16-bit operands, both halves */
        *a = (i & 2) ? (int16_t)(*a >> 16) : (int16_t)*a;
        *b = (i & 4) ? (uint16_t)(*b >> 16) : (uint16_t)*b;
        if (fn->op == 11) {
            *b = (int16_t)*b;
        }
    }
    if (fn->op == 9) { /* Q2.30 range [-2^30, 2^30) so the exact sum of three fits int64 */
        *a >>= 1;
        *b >>= 1;
    }
}

static void check_fn(const fn_t *fn)
{
    int32_t a[BATCH], b[BATCH], r[BATCH];
    long mism = 0, done = 0;
    rng_state = 0x9E3779B97F4A7C15ull ^ fn->op;
    qahrs_avrsim_stats_reset(sim);
    while (done < NVEC) {
        uint8_t n = (uint8_t)(NVEC - done < BATCH ? NVEC - done : BATCH);
        for (uint8_t k = 0; k < n; k++) {
            operands(fn, done + k, &a[k], &b[k]);
        }
        assert_int_equal(qahrs_avrsim_write_sym(sim, "g_a", 0, a, 4u * n), 0);
        assert_int_equal(qahrs_avrsim_write_sym(sim, "g_b", 0, b, 4u * n), 0);
        assert_int_equal(qahrs_avrsim_write_sym(sim, "g_op", 0, &fn->op, 1), 0);
        assert_int_equal(qahrs_avrsim_write_sym(sim, "g_n", 0, &n, 1), 0);
        assert_int_equal(qahrs_avrsim_expect(sim, 10000000, 1), 0);
        assert_int_equal(qahrs_avrsim_read_sym(sim, "g_r", 0, r, 4u * n), 0);
        for (uint8_t k = 0; k < n; k++) {
            int32_t want;
            if (fn->op == 9) {
                uint8_t j = (uint8_t)(k + 1 < n ? k + 1 : 0);
                int32_t va[3] = {a[k], b[k], a[j]}, vb[3] = {b[k], a[k], b[j]};
                want = qahrs_dot3_q30_c(va, vb);
            } else {
                want = fn->ref(a[k], b[k]);
            }
            if (r[k] != want) {
                if (mism < 5) {
                    printf("  MISMATCH %s(0x%08x, 0x%08x): avr 0x%08x host 0x%08x\n", fn->name,
                           (unsigned)a[k], (unsigned)b[k], (unsigned)r[k], (unsigned)want);
                }
                mism++;
            }
        }
        done += n;
    }
    qahrs_avrsim_stats_t st;
    qahrs_avrsim_stats(sim, &st);
    printf("%-26s %7ld vectors, %ld mismatches; cycles/call min %llu mean %.1f max %llu\n",
           fn->name, done, mism, (unsigned long long)st.min, (double)st.sum / (double)st.count,
           (unsigned long long)st.max);
    assert_int_equal(st.count, done);
    assert_int_equal(mism, 0);
}

static int setup(void **state)
{
    (void)state;
    sim = qahrs_avrsim_open(elf_path, NULL, 0);
    if (!sim) {
        return -1;
    }
    if (qahrs_avrsim_expect(sim, 1000000, 1) != 0) {
        return -1;
    }
    /* Comparing the C reference with itself proves nothing: the build says which to expect. */
    if (qahrs_avrsim_check_kernels(sim, expect_kernels, elf_path) != 0) {
        return -1;
    }
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    qahrs_avrsim_close(sim);
    return 0;
}

static const fn_t fns[] = {
    {"qahrs_mul_q30", 1, 0, 0, ref_q30},     {"qahrs_mul_q16", 2, 0, 0, ref_q16},
    {"qahrs_mul_q15x32", 3, 1, 0, ref_q15x32}, {"fix16_mul (libfixmath)", 4, 0, 0, ref_fmul},
    {"fix16_div (libfixmath)", 5, 0, 0, ref_fdiv}, {"fix16_sqrt (libfixmath)", 6, 0, 1, ref_fsqrt},
    {"qahrs_mul16su", 7, 0, 0, ref_m16su}, {"qahrs_mul16u", 8, 0, 0, ref_m16u},
    {"qahrs_dot3_q30", 9, 0, 0, NULL}, {"qahrs_clz32", 10, 0, 1, ref_clz},
    {"qahrs_mul16", 11, 0, 0, ref_m16},
};

static void test_mul_q30_bit_exact(void **s) { (void)s; check_fn(&fns[0]); }
static void test_mul_q16_bit_exact(void **s) { (void)s; check_fn(&fns[1]); }
static void test_mul_q15x32_bit_exact(void **s) { (void)s; check_fn(&fns[2]); }
static void test_fix16_mul_host_equals_avr(void **s) { (void)s; check_fn(&fns[3]); }
static void test_fix16_div_host_equals_avr(void **s) { (void)s; check_fn(&fns[4]); }
static void test_fix16_sqrt_host_equals_avr(void **s) { (void)s; check_fn(&fns[5]); }
static void test_mul16su_bit_exact(void **s) { (void)s; check_fn(&fns[6]); }
static void test_mul16u_bit_exact(void **s) { (void)s; check_fn(&fns[7]); }
static void test_dot3_q30_bit_exact(void **s) { (void)s; check_fn(&fns[8]); }
static void test_clz32_bit_exact(void **s) { (void)s; check_fn(&fns[9]); }
static void test_mul16_bit_exact(void **s) { (void)s; check_fn(&fns[10]); }

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: %s kernels_fw.elf [--expect-kernels=0|1]\n", argv[0]);
        return 2;
    }
    elf_path = argv[1];
    if (argc > 2 && qahrs_avrsim_parse_expect_kernels(argv[2], &expect_kernels) != 0) {
        fprintf(stderr, "unknown argument '%s'\n", argv[2]);
        return 2;
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mul_q30_bit_exact),
        cmocka_unit_test(test_mul_q16_bit_exact),
        cmocka_unit_test(test_mul_q15x32_bit_exact),
        cmocka_unit_test(test_fix16_mul_host_equals_avr),
        cmocka_unit_test(test_fix16_div_host_equals_avr),
        cmocka_unit_test(test_fix16_sqrt_host_equals_avr),
        cmocka_unit_test(test_mul16su_bit_exact),
        cmocka_unit_test(test_mul16u_bit_exact),
        cmocka_unit_test(test_dot3_q30_bit_exact),
        cmocka_unit_test(test_clz32_bit_exact),
        cmocka_unit_test(test_mul16_bit_exact),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
