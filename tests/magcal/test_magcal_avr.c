/*
 * qahrs_magcal on the ATmega328P (simavr, the shipping -O2 build): bit-exact with the host on
 * whole simulated sessions (the streamed sums and the full result), and the budgets:
 * persistent RAM <= 270 B, per accepted sample <= 9,000 cycles, solve <= 4.5 M cycles, the
 * module a calibrating firmware links (link map: qahrs_magcal.c and its kernel) <= 8 KB; and
 * offer / step (the parts for a 952 Hz loop) <= 2,500 cycles each.
 *   test_magcal_avr <magcal_fw.elf> <magcal_fw.map>
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "magcal_session.h"
#include "qahrs/qahrs_magcal.h"
#include "qahrs_avrsim.h"

#define AVR_STATE_BYTES  264u /* qahrs_magcal_t without host padding */
#define AVR_RESULT_BYTES 83u  /* qahrs_magcal_result_t without host padding */

static const char *g_elf, *g_map, *g_store_elf;
static int16_t g_raw[4800][3];

typedef struct {
    uint64_t add_acc_max, add_skip_max, add_acc_sum, solve, offer_max, step_max;
    uint32_t n_acc, solve_stack, work_bytes;
    int rc;
} avr_figs_t;

static void sim_op(qahrs_avrsim_t *s, uint8_t op)
{
    assert_int_equal(qahrs_avrsim_write_sym(s, "g_op", 0, &op, 1), 0);
    assert_int_equal(qahrs_avrsim_expect(s, 200000000ull, 1), 0);
}

static void print_profile(qahrs_avrsim_t *s, const char *what)
{
    static qahrs_avrsim_fnprof_t p[256];
    size_t n = qahrs_avrsim_profile_get(s, p, 256), i;
    for (i = 0; i < n; i++) {
        if (p[i].self_cycles > 0) {
            printf("  profile %s: %-28s %12llu cycles %8llu calls\n", what, p[i].name,
                   (unsigned long long)p[i].self_cycles, (unsigned long long)p[i].calls);
        }
    }
}

/* Offer g_raw[0 .. offered) on the host and on the target, compare the sums and the solve. */
static void run_raw(size_t offered, int split, avr_figs_t *f)
{
    qahrs_magcal_t mc;
    qahrs_magcal_work_t work;
    qahrs_magcal_result_t res;
    static const qahrs_magcal_config_t cfg = QAHRS_MAGCAL_CONFIG_LSM9DS1_4GS;
    uint8_t avr_mc[AVR_STATE_BYTES], avr_res[AVR_RESULT_BYTES];
    qahrs_avrsim_t *s = qahrs_avrsim_open(g_elf, NULL, 0);
    qahrs_avrsim_stats_t st;
    int16_t rc16;
    size_t k;
    uint32_t addr, size;
    assert_non_null(s);
    memset(f, 0, sizeof(*f));
    assert_int_equal(qahrs_avrsim_symbol(s, "g_mc", &addr, &size, NULL), 0);
    assert_int_equal(size, AVR_STATE_BYTES);
    assert_int_equal(qahrs_avrsim_symbol(s, "g_work", &addr, &size, NULL), 0);
    f->work_bytes = size;
    assert_int_equal(qahrs_avrsim_expect(s, 1000000ull, 1), 0);
    sim_op(s, 3);
    if (getenv("MAGCAL_PROFILE")) {
        qahrs_avrsim_profile(s, 1);
    }
    qahrs_magcal_start(&mc, 0);
    for (k = 0; k < offered; k++) {
        int host_rc = qahrs_magcal_add(&mc, g_raw[k]);
        uint64_t cyc;
        assert_int_equal(qahrs_avrsim_write_sym(s, "g_in", 0, g_raw[k], 6), 0);
        sim_op(s, split ? 4 : 1);
        qahrs_avrsim_stats(s, &st);
        cyc = st.last;
        assert_int_equal(qahrs_avrsim_read_sym(s, "g_rc", 0, &rc16, 2), 0);
        assert_int_equal(rc16, host_rc);
        if (split) {
            unsigned parts = 0;
            if (cyc > f->offer_max) {
                f->offer_max = cyc;
            }
            for (;;) { /* one step per later loop iteration, until none waits */
                sim_op(s, 5);
                qahrs_avrsim_stats(s, &st);
                assert_int_equal(qahrs_avrsim_read_sym(s, "g_rc", 0, &rc16, 2), 0);
                if (rc16 == 0) {
                    break;
                }
                assert_int_equal(rc16, 1);
                parts++;
                cyc += st.last;
                if (st.last > f->step_max) {
                    f->step_max = st.last;
                }
            }
            assert_int_equal(parts, host_rc == 1 ? 4u : 0u);
        }
        if (host_rc == 1) {
            f->n_acc++;
            f->add_acc_sum += cyc;
            if (cyc > f->add_acc_max) {
                f->add_acc_max = cyc;
            }
        } else if (cyc > f->add_skip_max) {
            f->add_skip_max = cyc;
        }
    }
    if (getenv("MAGCAL_PROFILE")) {
        print_profile(s, "add");
        qahrs_avrsim_profile(s, 1);
    }
    assert_int_equal(qahrs_avrsim_read_sym(s, "g_mc", 0, avr_mc, AVR_STATE_BYTES), 0);
    /* same layout (no padding inside); pend[] is scratch of the split API */
    /* same layout on both (no padding); pend[] is scratch of the split API */
    assert_int_equal(sizeof(qahrs_magcal_t), AVR_STATE_BYTES);
    assert_memory_equal(avr_mc, &mc, offsetof(qahrs_magcal_t, pend));
    assert_memory_equal(avr_mc + offsetof(qahrs_magcal_t, n), &mc.n,
                        AVR_STATE_BYTES - offsetof(qahrs_magcal_t, n));
    f->rc = qahrs_magcal_solve(&mc, &cfg, &work, &res);
    qahrs_avrsim_stats_reset(s);
    qahrs_avrsim_paint_stack(s, 1);
    sim_op(s, 2);
    qahrs_avrsim_stats(s, &st);
    f->solve = st.last;
    f->solve_stack = st.stack_max;
    if (getenv("MAGCAL_PROFILE")) {
        print_profile(s, "solve");
    }
    assert_int_equal(qahrs_avrsim_read_sym(s, "g_rc", 0, &rc16, 2), 0);
    assert_int_equal(rc16, f->rc);
    assert_int_equal(qahrs_avrsim_read_sym(s, "g_res", 0, avr_res, AVR_RESULT_BYTES), 0);
    assert_memory_equal(avr_res, &res, AVR_RESULT_BYTES);
    qahrs_avrsim_close(s);
}

static void run_session(const ms_session_t *ses, uint64_t seed, int split, avr_figs_t *f)
{
    ms_rng_t rng;
    ms_sensor_t sen;
    ms_seed(&rng, seed);
    ms_random_sensor(&rng, &sen);
    ms_generate(&rng, &sen, ses, g_raw);
    run_raw(ses->offered, split, f);
}

static void print_figs(const char *name, const avr_figs_t *f)
{
    if (f->offer_max) {
        printf("[magcal-avr] %-22s split: offer max %llu, step max %llu cycles (each call; 4 steps "
               "per accepted sample)\n",
               name, (unsigned long long)f->offer_max, (unsigned long long)f->step_max);
    }
    printf("[magcal-avr] %-22s accepted %4u | add: accepted max %llu mean %.0f cycles, skipped max "
           "%llu | solve %llu cycles (%.3f s at 16 MHz), stack %u B + work area %u B, rc %d | "
           "bit-exact with host\n",
           name, f->n_acc, (unsigned long long)f->add_acc_max,
           f->n_acc ? (double)f->add_acc_sum / f->n_acc : 0.0, (unsigned long long)f->add_skip_max,
           (unsigned long long)f->solve, (double)f->solve / 16e6, f->solve_stack, f->work_bytes,
           f->rc);
    fflush(stdout);
}

/* Issue targets: accepted sample <= 9,000 cycles, solve <= 4.5 M cycles (both gated). */
static void report_targets(const avr_figs_t *f)
{
    printf("[magcal-avr] targets: per accepted sample %llu / 9000 cycles %s, solve %llu / 4500000 "
           "cycles %s\n",
           (unsigned long long)f->add_acc_max, f->add_acc_max <= 9000 ? "MET" : "NOT MET",
           (unsigned long long)f->solve, f->solve <= 4500000 ? "MET" : "NOT MET");
    assert_true(f->add_acc_max <= 9000);
    assert_true(f->solve <= 4500000);
}

static void test_hand_session_on_target(void **state)
{
    ms_session_t ses = {MS_HAND, 30, 80, 4800, 0};
    avr_figs_t f;
    (void)state;
    run_session(&ses, 3001, 0, &f);
    print_figs("hand +-30 deg, 60 s", &f);
    assert_int_equal(f.rc, QAHRS_OK);
    report_targets(&f);
}

static void test_full_session_on_target(void **state)
{
    ms_session_t ses = {MS_FULL, 0, 80, 2100, 0};
    avr_figs_t f;
    (void)state;
    run_session(&ses, 1001, 1, &f);
    print_figs("full coverage, 2047 (split)", &f);
    assert_int_equal(f.rc, QAHRS_OK);
    /* offer and the steps are what runs inside a 952 Hz loop (16,807 cycles a period), one call
     * per iteration next to the attitude pipeline (bench gate 14,000, measured 12,528): each
     * call <= 2,500 leaves the period's rest for the SPI read */
    assert_true(f.offer_max <= 2500);
    assert_true(f.step_max <= 2500);
    report_targets(&f);
}

/*
 * The solve is single-precision float (avr-libc on target, IEEE float on the host): the result
 * must still be bit-identical. More sessions of every shape (accepted ones and each gate
 * outcome), each compared byte for byte by run_session().
 */
static void test_solve_bit_exact_sessions(void **state)
{
    static const struct {
        ms_session_t ses;
        uint64_t seed;
    } cases[] = {
        {{MS_HAND, 30, 80, 4800, 0}, 3002}, {{MS_HAND, 30, 80, 4800, 0}, 3003},
        {{MS_HAND, 30, 40, 2400, 0}, 3004}, {{MS_FULL, 0, 80, 200, 0}, 1002},
        {{MS_FULL, 0, 80, 2100, 0}, 1003},  {{MS_HAND, 10, 80, 4800, 0}, 4001},
        {{MS_FLAT, 0, 80, 4800, 0}, 5001},  {{MS_FULL, 0, 80, 2100, 0.08}, 6001},
    };
    int counts[8] = {0};
    size_t i;
    avr_figs_t f;
    (void)state;
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        run_session(&cases[i].ses, cases[i].seed, 0, &f);
        counts[f.rc == QAHRS_OK                    ? 0
               : f.rc == QAHRS_ERR_DEGENERATE      ? 1
               : f.rc == QAHRS_ERR_MAGCAL_COVERAGE ? 2
               : f.rc == QAHRS_ERR_MAGCAL_QUALITY  ? 3
                                                   : 4]++;
        if (f.solve > 4500000u) {
            printf("[magcal-avr] session %u: solve %llu cycles above 4.5 M\n", (unsigned)i,
                   (unsigned long long)f.solve);
        }
        assert_true(f.solve <= 4500000u);
    }
    printf("[magcal-avr] %u more sessions bit-exact with the host (result codes: ok %d, "
           "degenerate %d, coverage %d, quality %d, other %d)\n",
           (unsigned)(sizeof cases / sizeof cases[0]), counts[0], counts[1], counts[2], counts[3],
           counts[4]);
    assert_int_equal(counts[4], 0);
}

/*
 * Arbitrary input (as test_solve_robust_to_arbitrary_input on the host): a cube of uniform
 * noise, a line, two clusters, spheres with wild outliers, tiny spheres. These reach the
 * degenerate paths of the float solve (zero or tiny divisors, inf/NaN routed to a gate); the
 * result must still be the host's byte for byte, and never pass the gate.
 */
static void test_solve_bit_exact_arbitrary(void **state)
{
    ms_rng_t rng;
    int t, counts[5] = {0};
    avr_figs_t f;
    (void)state;
    ms_seed(&rng, 777);
    for (t = 0; t < 30; t++) {
        int kind = t % 6, k, a;
        size_t n = (size_t)(60 + ms_uniform(&rng) * 2000);
        double scale = 50.0 + ms_uniform(&rng) * 16000.0, c0[3], d[3];
        for (a = 0; a < 3; a++) {
            c0[a] = (ms_uniform(&rng) - 0.5) * 20000.0;
            d[a] = ms_normal(&rng);
        }
        for (k = 0; k < (int)n; k++) {
            double v[3];
            for (a = 0; a < 3; a++) {
                double x = ms_normal(&rng), y = ms_uniform(&rng) - 0.5;
                v[a] = kind == 0   ? c0[a] + y * 2 * scale                           /* cube */
                       : kind == 1 ? c0[a] + d[a] * y * scale                        /* line */
                       : kind == 2 ? c0[a] + (k & 1 ? scale : -scale) * 0.3 + x * 30 /* clusters */
                                   : x;
            }
            if (kind >= 3) { /* sphere (wild outliers for kind 4, tiny for 5) */
                double nn = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
                double rad = kind == 5 ? 20.0 + 40.0 * ms_uniform(&rng) : scale * 0.45;
                for (a = 0; a < 3; a++) {
                    v[a] = c0[a] * 0.3 + v[a] / nn * rad;
                    if (kind == 4 && ms_uniform(&rng) < 0.05) {
                        v[a] += (ms_uniform(&rng) - 0.5) * 30000.0;
                    }
                }
            }
            for (a = 0; a < 3; a++) {
                double c = floor(v[a] + 0.5);
                g_raw[k][a] = (int16_t)(c > 32767 ? 32767 : c < -32768 ? -32768 : c);
            }
        }
        run_raw(n, 0, &f);
        counts[f.rc == QAHRS_OK                    ? 0
               : f.rc == QAHRS_ERR_DEGENERATE      ? 1
               : f.rc == QAHRS_ERR_MAGCAL_COVERAGE ? 2
               : f.rc == QAHRS_ERR_MAGCAL_QUALITY  ? 3
                                                   : 4]++;
        if (kind != 3) {
            assert_true(f.rc != QAHRS_OK); /* only the clean spheres may pass the gate */
        }
    }
    printf("[magcal-avr] 30 arbitrary-input sessions bit-exact with the host (result codes: ok %d, "
           "degenerate %d, coverage %d, quality %d, other %d)\n",
           counts[0], counts[1], counts[2], counts[3], counts[4]);
    assert_int_equal(counts[4], 0);
}

/* Module flash and static RAM from the link map: input sections of qahrs_magcal.c.obj. */
static void test_module_size(void **state)
{
    FILE *m = fopen(g_map, "r");
    char line[512], sect[256] = "";
    unsigned long flash = 0, flash_sampling = 0, flash_linked = 0, ram = 0;
    int in_map = 0;
    (void)state;
    assert_non_null(m);
    while (fgets(line, sizeof line, m)) {
        char name[256];
        unsigned long a, sz;
        if (!strncmp(line, "Linker script and memory map", 28)) {
            in_map = 1; /* from here on: sections kept in the firmware */
        }
        if (line[0] == ' ' && line[1] == '.' && sscanf(line, " %255s", name) == 1) {
            snprintf(sect, sizeof sect, "%s", name);
        }
        /* the module: its C object and its AVR kernel (the degree-3/4 sums) */
        if (strstr(line, "(qahrs_magcal.c.obj)") == NULL &&
            strstr(line, "(qahrs_accmul_avr.S.obj)") == NULL) {
            continue;
        }
        if (sscanf(line, " %255s 0x%lx 0x%lx", name, &a, &sz) == 3 && name[0] == '.') {
            snprintf(sect, sizeof sect, "%s", name);
        } else if (sscanf(line, " 0x%lx 0x%lx", &a, &sz) != 2) {
            continue;
        }
        if (!strncmp(sect, ".text", 5) || !strncmp(sect, ".progmem", 8)) {
            static const char *const sampling[] = {".text.accept",
                                                   ".text.sum_sample",
                                                   ".text.qahrs_acc_mul24_avr",
                                                   ".text.qahrs_magcal_start",
                                                   ".text.qahrs_magcal_offer",
                                                   ".text.qahrs_magcal_step",
                                                   ".text.qahrs_magcal_finish",
                                                   ".text.qahrs_magcal_add",
                                                   ".text.qahrs_magcal_progress",
                                                   ".progmem.data.high_t"};
            size_t k;
            flash += sz;
            flash_linked += in_map ? sz : 0u;
            for (k = 0; k < sizeof sampling / sizeof sampling[0]; k++) {
                if (!strcmp(sect, sampling[k])) {
                    flash_sampling += sz;
                }
            }
        } else if (in_map && (!strncmp(sect, ".data", 5) || !strncmp(sect, ".bss", 4) ||
                              !strncmp(sect, ".rodata", 7))) {
            ram += sz;
        }
    }
    fclose(m);
    /* every section of the object, used or not (the map lists discarded ones too) */
    printf("[magcal-avr] module flash %lu B (qahrs_magcal.c and its kernel qahrs_accmul_avr.S; "
           "libgcc helpers not included; "
           "sampling half %lu B, solve and the rest %lu B), static RAM %lu B, persistent state "
           "%u B (qahrs_magcal_t)\n",
           flash, flash_sampling, flash - flash_sampling, ram, AVR_STATE_BYTES);
    printf(
        "[magcal-avr] of it linked into this firmware (start, add, offer, step, finish, progress, "
        "solve): "
        "%lu B\n",
        flash_linked);
    assert_true(flash_linked > flash_sampling && flash_linked <= flash);
    assert_true(flash_sampling > 500);
    assert_true(flash > 1000);
    assert_int_equal(ram, 0);
    assert_true(AVR_STATE_BYTES + ram <= 270);
    /* issue 7: the module a calibrating firmware links (sampling, progress, solve) <= 8 KB */
    printf("[magcal-avr] target: linked module %lu / 8192 B %s\n", flash_linked,
           flash_linked <= 8192 ? "MET" : "NOT MET");
    assert_true(flash_linked <= 8192);
}

/* EEPROM store: blank EEPROM -> no calibration; save + load round trip; one corrupt byte ->
 * no calibration (and the loaded result untouched). */
static void test_eeprom_store_on_target(void **state)
{
    qahrs_avrsim_t *s = qahrs_avrsim_open(g_store_elf, NULL, 0);
    qahrs_magcal_result_t res, boot;
    uint8_t op;
    int16_t rc;
    uint16_t lsb = 140, arg, got_lsb;
    int i, j, rejected = 0;
    (void)state;
    assert_non_null(s);
    assert_int_equal(qahrs_avrsim_expect(s, 1000000ull, 1), 0);
    op = 1; /* boot */
    assert_int_equal(qahrs_avrsim_write_sym(s, "g_op", 0, &op, 1), 0);
    assert_int_equal(qahrs_avrsim_expect(s, 5000000ull, 1), 0);
    assert_int_equal(qahrs_avrsim_read_sym(s, "g_rc", 0, &rc, 2), 0);
    assert_int_equal(rc, QAHRS_ERR_MAGCAL_RECORD);
    memset(&res, 0, sizeof res);
    for (i = 0; i < 3; i++) {
        for (j = 0; j < 3; j++) {
            res.s[i][j] = (i == j ? 1 << 30 : 0) + 12345 * (i + 1) - 777 * j;
        }
        res.h[i] = -123456789 + 1000003 * i;
    }
    res.field_gauss = 31000;
    res.valid = 1;
    assert_int_equal(qahrs_avrsim_write_sym(s, "g_res", 0, &res, AVR_RESULT_BYTES), 0);
    assert_int_equal(qahrs_avrsim_write_sym(s, "g_lsb", 0, &lsb, 2), 0);
    op = 2; /* save */
    assert_int_equal(qahrs_avrsim_write_sym(s, "g_op", 0, &op, 1), 0);
    assert_int_equal(qahrs_avrsim_expect(s, 50000000ull, 1), 0);
    op = 1;
    assert_int_equal(qahrs_avrsim_write_sym(s, "g_op", 0, &op, 1), 0);
    assert_int_equal(qahrs_avrsim_expect(s, 5000000ull, 1), 0);
    assert_int_equal(qahrs_avrsim_read_sym(s, "g_rc", 0, &rc, 2), 0);
    assert_int_equal(rc, QAHRS_OK);
    assert_int_equal(qahrs_avrsim_read_sym(s, "g_boot", 0, &boot, AVR_RESULT_BYTES), 0);
    assert_int_equal(qahrs_avrsim_read_sym(s, "g_lsb", 0, &got_lsb, 2), 0);
    assert_int_equal(got_lsb, 140);
    assert_memory_equal(boot.s, res.s, sizeof res.s);
    assert_memory_equal(boot.h, res.h, sizeof res.h);
    assert_int_equal(boot.field_gauss, res.field_gauss);
    assert_int_equal(boot.valid, 1);
    for (arg = 0; arg < QAHRS_MAGCAL_RECORD_BYTES; arg += 7) {
        op = 3; /* flip a bit of byte arg */
        assert_int_equal(qahrs_avrsim_write_sym(s, "g_arg", 0, &arg, 2), 0);
        assert_int_equal(qahrs_avrsim_write_sym(s, "g_op", 0, &op, 1), 0);
        assert_int_equal(qahrs_avrsim_expect(s, 50000000ull, 1), 0);
        op = 1;
        assert_int_equal(qahrs_avrsim_write_sym(s, "g_op", 0, &op, 1), 0);
        assert_int_equal(qahrs_avrsim_expect(s, 5000000ull, 1), 0);
        assert_int_equal(qahrs_avrsim_read_sym(s, "g_rc", 0, &rc, 2), 0);
        assert_int_equal(rc, QAHRS_ERR_MAGCAL_RECORD);
        rejected++;
        op = 3; /* flip it back */
        assert_int_equal(qahrs_avrsim_write_sym(s, "g_op", 0, &op, 1), 0);
        assert_int_equal(qahrs_avrsim_expect(s, 50000000ull, 1), 0);
    }
    printf("[magcal-avr] EEPROM store: blank -> no calibration, round trip exact, %d corrupted "
           "records rejected\n",
           rejected);
    qahrs_avrsim_close(s);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_module_size),
        cmocka_unit_test(test_hand_session_on_target),
        cmocka_unit_test(test_full_session_on_target),
        cmocka_unit_test(test_solve_bit_exact_sessions),
        cmocka_unit_test(test_solve_bit_exact_arbitrary),
        cmocka_unit_test(test_eeprom_store_on_target),
    };
    if (argc < 4) {
        fprintf(stderr, "usage: %s magcal_fw.elf magcal_fw.map magcal_store_fw.elf\n", argv[0]);
        return 1;
    }
    g_elf = argv[1];
    g_map = argv[2];
    g_store_elf = argv[3];
    return cmocka_run_group_tests(tests, NULL, NULL);
}
