/*
 * The core modules on the target (simavr, ATmega328P, shipping optimisation level): every result
 * must be bit-identical to the host build of the same code (host tests cannot see AVR
 * miscompiles or kernel mismatches), and the exact cycle counts and stack depth are printed.
 * Inputs: the project simulator's trajectories (vigorous and multi-axis motion, noise, bias)
 * and random / extreme vectors.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "core_test_util.h"
#include "qahrs_avrsim.h"
#include "qahrs_sim.h"
#include "qahrs/qahrs_madgwick.h"
#include "qahrs/qahrs_vec.h"
#include "../common/qahrs_test_rng.h"

static const char *elf_path;
static qahrs_avrsim_t *sim;

static int setup(void **state)
{
    (void)state;
    sim = qahrs_avrsim_open(elf_path, NULL, 0);
    if (!sim) {
        return -1;
    }
    qahrs_avrsim_paint_stack(sim, 1);
    assert_int_equal(qahrs_avrsim_expect(sim, 10000000, 1), 0);
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    uint8_t op = 0;
    qahrs_avrsim_write_sym(sim, "g_op", 0, &op, 1);
    qahrs_avrsim_close(sim);
    return 0;
}

static void request(uint8_t op, const int32_t in[10], int32_t out[6])
{
    assert_int_equal(qahrs_avrsim_write_sym(sim, "g_op", 0, &op, 1), 0);
    assert_int_equal(qahrs_avrsim_write_sym(sim, "g_in", 0, in, 10 * sizeof(int32_t)), 0);
    assert_int_equal(qahrs_avrsim_expect(sim, 10000000, 1), 0);
    assert_int_equal(qahrs_avrsim_read_sym(sim, "g_out", 0, out, 6 * sizeof(int32_t)), 0);
}

static void print_stats(const char *what)
{
    qahrs_avrsim_stats_t st;
    qahrs_avrsim_stats(sim, &st);
    printf("  %-34s %5u calls: cycles min %6llu mean %8.1f max %6llu, stack %u B\n", what,
           (unsigned)st.count, (unsigned long long)st.min,
           st.count ? (double)st.sum / st.count : 0.0, (unsigned long long)st.max,
           (unsigned)st.stack_max);
    qahrs_avrsim_stats_reset(sim);
}

static void run_filter(int marg, qahrs_sim_scenario_t sc, double rate, double beta)
{
    qahrs_sim_config_t c;
    qahrs_sim_default_config(&c, sc, rate, 3.0);
    c.noise = 1;
    c.seed = 99u;
    c.gyro_bias_dps[2] = 0.4;
    size_t n = qahrs_sim_count(&c);
    qahrs_sim_sample_t *s = malloc(n * sizeof *s);
    assert_non_null(s);
    assert_int_equal(qahrs_sim_generate(&c, s, n), (long)n);
    qahrs_madgwick_settings_t st = {dbl_to_fix16(beta), dbl_to_fix16(rate)};
    qahrs_madgwick_t f;
    assert_int_equal(qahrs_madgwick_init(&f, &st), 0);
    int32_t in[10] = {st.beta, st.sample_rate_hz}, out[6];
    request(1, in, out);
    assert_int_equal(out[4], 0);
    qahrs_avrsim_stats_reset(sim);
    for (size_t i = 0; i < n; i++) {
        qahrs_vec3_t g, a, m;
        vec_from_dbl(s[i].gyro, &g);
        vec_from_dbl(s[i].accel, &a);
        vec_from_dbl(s[i].mag, &m);
        int32_t v[10] = {g.x, g.y, g.z, a.x, a.y, a.z, m.x, m.y, m.z, 0};
        if (i % 97 == 5) { /* exercise the fall-backs too */
            v[6] = v[7] = v[8] = 0;
        }
        const qahrs_vec3_t m2 = {v[6], v[7], v[8]};
        if (marg) {
            qahrs_madgwick_update_marg(&f, &g, &a, &m2);
        } else {
            qahrs_madgwick_update_imu(&f, &g, &a);
        }
        request(marg ? 2 : 3, v, out);
        const qahrs_quat_t *q = qahrs_madgwick_quat(&f);
        assert_int_equal(out[0], q->w);
        assert_int_equal(out[1], q->x);
        assert_int_equal(out[2], q->y);
        assert_int_equal(out[3], q->z);
    }
    free(s);
    char name[80];
    snprintf(name, sizeof name, "madgwick_%s %s %.0f Hz", marg ? "marg" : "imu",
             sc == QAHRS_SIM_VIGOROUS ? "vigorous" : "multi-axis", rate);
    print_stats(name);
}

static void test_madgwick_on_target_is_bit_exact_with_host(void **state)
{
    (void)state;
    run_filter(1, QAHRS_SIM_MULTI_AXIS, 119.0, 0.1);
    run_filter(1, QAHRS_SIM_VIGOROUS, 59.5, 0.1);
    run_filter(0, QAHRS_SIM_MULTI_AXIS, 119.0, 0.1);
    run_filter(0, QAHRS_SIM_VIGOROUS, 952.0, 0.05);
}

static uint32_t rng_state = 88172645u;
static uint32_t rng(void)
{
    return qahrs_test_xorshift32(&rng_state);
}

static void test_vec_on_target_is_bit_exact_with_host(void **state)
{
    (void)state;
    int32_t in[10] = {0}, out[6];
    const int32_t ext[] = {INT32_MIN, INT32_MAX, -32767 * 65536, 0, 1, -1, 65536};
    for (int op = 4; op <= 7; op++) {
        for (int t = 0; t < 600; t++) {
            for (int i = 0; i < 4; i++) {
                in[i] = (int32_t)rng() >> (rng() % 28);
                if (t < 49 && i < 3) {
                    in[i] = ext[(t / (i == 0 ? 1 : (i == 1 ? 7 : 49))) % 7];
                }
            }
            if (op == 6) {
                in[0] = (int32_t)(rng() | 0x40000000u);
            }
            request((uint8_t)op, in, out);
            const qahrs_vec3_t v = {in[0], in[1], in[2]};
            if (op == 4) {
                qahrs_q30_t u[3];
                assert_int_equal(out[4], qahrs_vec3_unit_q30(&v, u));
                assert_int_equal(out[0], u[0]);
                assert_int_equal(out[1], u[1]);
                assert_int_equal(out[2], u[2]);
            } else if (op == 5) {
                qahrs_q15_t u[3];
                assert_int_equal(out[4], qahrs_vec3_unit_q15(&v, u));
                assert_int_equal(out[0], u[0]);
                assert_int_equal(out[1], u[1]);
                assert_int_equal(out[2], u[2]);
            } else if (op == 6) {
                assert_int_equal(out[0], qahrs_rsqrt_mant((uint32_t)in[0]));
            } else {
                qahrs_quat_t q = {in[0], in[1], in[2], in[3]};
                assert_int_equal(out[4], qahrs_quat_normalize(&q));
                assert_int_equal(out[0], q.w);
                assert_int_equal(out[3], q.z);
            }
        }
        const char *names[] = {"vec3_unit_q30", "vec3_unit_q15", "rsqrt_mant", "quat_normalize"};
        print_stats(names[op - 4]);
    }
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: %s fw_core.elf\n", argv[0]);
        return 2;
    }
    elf_path = argv[1];
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_madgwick_on_target_is_bit_exact_with_host),
        cmocka_unit_test(test_vec_on_target_is_bit_exact_with_host),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
