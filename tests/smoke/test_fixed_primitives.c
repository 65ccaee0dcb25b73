/* The portable primitives of qahrs_fixed.h against exact rational arithmetic in long double. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <cmocka.h>

#include "qahrs/qahrs_fixed.h"
#include "../common/qahrs_test_rng.h"

static uint32_t rng_state = 12345u;
static uint32_t rng(void)
{
    return qahrs_test_xorshift32(&rng_state);
}

/* floor(p / 2^s + 1/2) computed in long double (exact for |p| < 2^63 with 64-bit mantissa). */
static int64_t ref_round_shift(int64_t p, int s)
{
    long double x = (long double)p / ldexpl(1.0L, s);
    return (int64_t)floorl(x + 0.5L);
}

static void test_mul_q30_matches_rounded_exact_product(void **state)
{
    (void)state;
    for (int i = 0; i < 200000; i++) {
        int32_t a = (int32_t)rng(), b = (int32_t)rng();
        if (i % 4 == 0) { /* unit-range operands as the filter sees them */
            a >>= 1;
            b >>= 1;
        }
        int64_t r = ref_round_shift((int64_t)a * b, 30);
        if (r > INT32_MAX || r < INT32_MIN) {
            continue;
        }
        assert_int_equal(qahrs_mul_q30(a, b), (int32_t)r);
    }
    assert_int_equal(qahrs_mul_q30(QAHRS_Q30_ONE, QAHRS_Q30_ONE), QAHRS_Q30_ONE);
    assert_int_equal(qahrs_mul_q30(-QAHRS_Q30_ONE, QAHRS_Q30_ONE), -QAHRS_Q30_ONE);
    assert_int_equal(qahrs_mul_q30(1, 1 << 29), 1);   /* exactly one half rounds up */
    assert_int_equal(qahrs_mul_q30(-1, 1 << 29), 0);  /* -1/2 rounds up to 0 */
}

static void test_mul_q16_and_q15x32_match_rounded_exact_product(void **state)
{
    (void)state;
    for (int i = 0; i < 200000; i++) {
        int32_t a = (int32_t)rng() >> (rng() & 15), b = (int32_t)rng() >> 12;
        int64_t r = ref_round_shift((int64_t)a * b, 16);
        if (r <= INT32_MAX && r >= INT32_MIN) {
            assert_int_equal(qahrs_mul_q16(a, b), (int32_t)r);
        }
        int16_t c = (int16_t)rng();
        assert_int_equal(qahrs_mul_q15x32(a, c), (int32_t)ref_round_shift((int64_t)a * c, 15));
    }
    assert_int_equal(qahrs_mul16(INT16_MIN, INT16_MIN), 1073741824);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mul_q30_matches_rounded_exact_product),
        cmocka_unit_test(test_mul_q16_and_q15x32_match_rounded_exact_product),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
