/* The port's decimal formatter against the C library's printf (double precision reference). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "qahrs_fmt.h"

static void check_q16(int32_t v, uint8_t d)
{
    char got[QAHRS_FMT_BUF], want[64];
    uint8_t n = qahrs_fmt_q16(got, v, d);
    double x = (double)v / 65536.0;
    /* printf rounds the exact binary value half-to-even; the formatter rounds ties half away
     * from zero. Ties are exact in double (x * 10^d has at most 49 significant bits), and the
     * next Q16.16 value is 2^-16 away, so nudging a tie by 1e-10 selects the away-from-zero
     * result without touching any other value. */
    double scaled = x;
    for (uint8_t i = 0; i < d; i++) {
        scaled *= 10.0;
    }
    double fr = scaled - (double)(long long)scaled;
    if (fr == 0.5 || fr == -0.5) {
        x += x > 0 ? 1e-10 : -1e-10;
    }
    snprintf(want, sizeof want, "%.*f", d, x);
    if (strcmp(want, "-0") == 0 || strncmp(want, "-0.", 3) == 0) {
        int zero = 1;
        for (const char *p = want + 1; *p; p++) {
            zero &= *p == '0' || *p == '.';
        }
        if (zero) {
            memmove(want, want + 1, strlen(want));
        }
    }
    if (strcmp(got, want) != 0) {
        fail_msg("v=%ld d=%u: got '%s' want '%s'", (long)v, d, got, want);
    }
    assert_int_equal(n, strlen(got));
}

static void test_q16_matches_printf_everywhere(void **state)
{
    (void)state;
    uint32_t x = 12345u;
    long count = 0;
    for (uint8_t d = 0; d <= 5; d++) {
        check_q16(0, d);
        check_q16(INT32_MAX, d);
        check_q16(INT32_MIN, d);
        check_q16(1, d);
        check_q16(-1, d);
        check_q16(32768, d);
        check_q16(-32768, d);
        for (int32_t v = -70000; v <= 70000; v += 7) {
            check_q16(v, d);
            count++;
        }
        for (int i = 0; i < 200000; i++) {
            x = x * 1664525u + 1013904223u; /* LCG over the whole range */
            check_q16((int32_t)x, d);
            count++;
        }
    }
    printf("  %ld values x digits agree with printf\n", count);
}

static void test_integers_and_hex(void **state)
{
    (void)state;
    char b[QAHRS_FMT_BUF], w[32];
    const int32_t vals[] = {0, 1, -1, 9, 10, -10, 123456789, INT32_MAX, INT32_MIN};
    for (size_t i = 0; i < sizeof vals / sizeof vals[0]; i++) {
        qahrs_fmt_i32(b, vals[i]);
        snprintf(w, sizeof w, "%ld", (long)vals[i]);
        assert_string_equal(b, w);
    }
    qahrs_fmt_u32(b, 4294967295u);
    assert_string_equal(b, "4294967295");
    qahrs_fmt_hex8(b, 0x3D);
    assert_string_equal(b, "3D");
    qahrs_fmt_hex8(b, 0xF0);
    assert_string_equal(b, "F0");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_q16_matches_printf_everywhere),
        cmocka_unit_test(test_integers_and_hex),
    };
    return cmocka_run_group_tests_name("fmt", tests, NULL, NULL);
}
