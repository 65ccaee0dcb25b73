/* Checks the simavr harness (bench/harness) against a firmware with known cycle counts,
 * SRAM data exchange by symbol, UART output, a 3-byte stack excursion and a hang. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include <cmocka.h>

#include "qahrs_avrsim.h"

static const char *elf_path;

static void test_harness_protocol(void **state)
{
    (void)state;
    qahrs_avrsim_t *s = qahrs_avrsim_open(elf_path, NULL, 0);
    assert_non_null(s);
    qahrs_avrsim_paint_stack(s, 1);

    assert_int_equal(qahrs_avrsim_expect(s, 100000, 1), 0);
    qahrs_avrsim_stats_t st;
    qahrs_avrsim_stats(s, &st);
    printf("marker overhead %u cycle(s); 10 nops measured as %llu cycles\n",
           qahrs_avrsim_overhead(s), (unsigned long long)st.last);
    assert_int_equal(qahrs_avrsim_overhead(s), 1);
    assert_int_equal(st.last, 10);

    for (int k = 0; k < 3; k++) {
        assert_int_equal(qahrs_avrsim_expect(s, 100000, 2), 0);
        if (k > 0) {
            int32_t out[4];
            assert_int_equal(qahrs_avrsim_read_sym(s, "g_out", 0, out, sizeof out), 0);
            for (int i = 0; i < 4; i++) {
                assert_int_equal(out[i], (int32_t)(1000 * k + i - 7) * 3 + 1);
            }
        }
        int32_t in[4];
        for (int i = 0; i < 4; i++) {
            in[i] = 1000 * (k + 1) + i - 7;
        }
        assert_int_equal(qahrs_avrsim_write_sym(s, "g_in", 0, in, sizeof in), 0);
    }
    assert_int_equal(qahrs_avrsim_expect(s, 100000, 3), 0);
    int32_t out[4];
    assert_int_equal(qahrs_avrsim_read_sym(s, "g_out", 0, out, sizeof out), 0);
    assert_int_equal(out[3], (3000 + 3 - 7) * 3 + 1);
    qahrs_avrsim_stats(s, &st);
    printf("push/pop x3: %llu cycles, stack depth %u bytes\n", (unsigned long long)st.last,
           st.stack_max);
    assert_int_equal(st.last, 12);
    assert_int_equal(st.stack_max, 3);
    assert_int_equal(st.count, 2);
    assert_int_equal(st.min, 10);
    assert_int_equal(st.max, 12);

    /* out-of-bounds symbol access is refused */
    assert_int_equal(qahrs_avrsim_read_sym(s, "g_out", 12, out, 8), -1);
    assert_int_equal(qahrs_avrsim_read_sym(s, "no_such_symbol", 0, out, 4), -1);

    assert_int_equal(qahrs_avrsim_expect(s, 1000000, 4), 0);
    size_t n = 0;
    const char *u = qahrs_avrsim_uart(s, &n);
    printf("uart: \"%.*s\"\n", (int)(n && u[n - 1] == '\n' ? n - 1 : n), u);
    assert_string_equal(u, "hello\n");

    uint8_t code = 0;
    assert_int_equal(qahrs_avrsim_run(s, 200000, &code), QAHRS_AVRSIM_TIMEOUT);
    qahrs_avrsim_close(s);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: %s harness_fw.elf\n", argv[0]);
        return 2;
    }
    elf_path = argv[1];
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_harness_protocol)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
