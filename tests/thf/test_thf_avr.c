/**
 * @file test_thf_avr.c
 * @brief qahrs_thf on the ATmega328P (simavr, shipping optimisation level) against the host
 * build: the whole filter state must be identical byte for byte after every update. Inputs: a
 * simulated sequence (rest, rotation, magnet, learned reference) and, when the BROAD data are
 * present, two trials decimated by 10 (rest phases, disturbances, fast motion). Prints the cycle
 * figures and the per-function profile of the update.
 * Usage: test_thf_avr <fw_thf.elf>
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

#include "../common/qahrs_test_broad.h"

#include "qahrs/qahrs_thf.h"
#include "qahrs_avrsim.h"
#include "thf_broad.h"

static const char *elf_path;
static qahrs_avrsim_t *sim;

static fix16_t fx(double v)
{
    double r = floor(v * 65536.0 + 0.5);
    return (fix16_t)(r > 2147483647.0 ? 2147483647.0 : (r < -2147483648.0 ? -2147483648.0 : r));
}

static void target_init(const qahrs_thf_settings_t *s)
{
    uint8_t op = 1;
    int8_t rc = -99;
    assert_int_equal(qahrs_avrsim_write_sym(sim, "g_op", 0, &op, 1), 0);
    /* the AVR layout has no padding: four Q16.16 words then three bytes */
    uint8_t buf[19];
    memcpy(buf, &s->sample_rate_hz, 4);
    memcpy(buf + 4, &s->accel_one_g, 4);
    memcpy(buf + 8, &s->tau_acc_s, 4);
    memcpy(buf + 12, &s->tau_mag_s, 4);
    buf[16] = s->rest_bias;
    buf[17] = s->mag_rejection;
    buf[18] = s->mag_ref;
    assert_int_equal(qahrs_avrsim_write_sym(sim, "g_set", 0, buf, sizeof buf), 0);
    assert_int_equal(qahrs_avrsim_expect(sim, 100000000, 1), 0);
    assert_int_equal(qahrs_avrsim_read_sym(sim, "g_rc", 0, &rc, 1), 0);
    assert_int_equal(rc, 0);
}

/* one update on both; returns 0 when the states are identical */
static int step(qahrs_thf_t *host, const qahrs_vec3_t *g, const qahrs_vec3_t *a,
                const qahrs_vec3_t *m)
{
    uint8_t op = m ? 2 : 3, buf[sizeof(qahrs_thf_t)];
    int32_t in[9] = {g->x, g->y, g->z, a->x, a->y, a->z, 0, 0, 0};
    if (m) {
        in[6] = m->x, in[7] = m->y, in[8] = m->z;
    }
    assert_int_equal(qahrs_avrsim_write_sym(sim, "g_op", 0, &op, 1), 0);
    assert_int_equal(qahrs_avrsim_write_sym(sim, "g_in", 0, in, sizeof in), 0);
    assert_int_equal(qahrs_avrsim_expect(sim, 10000000, 1), 0);
    qahrs_thf_update(host, g, a, m);
    assert_int_equal(qahrs_avrsim_read_sym(sim, "g_state", 0, buf, sizeof buf), 0);
    if (memcmp(buf, host, sizeof buf) != 0) {
        static int shown;
        const uint8_t *h = (const uint8_t *)host;
        for (size_t k = 0; k < sizeof buf && shown < 8; k++) {
            if (buf[k] != h[k]) {
                printf("  state byte %zu: target 0x%02x host 0x%02x\n", k, buf[k], h[k]);
                shown++;
            }
        }
        return 1;
    }
    return 0;
}

static int setup(void **st)
{
    (void)st;
    sim = qahrs_avrsim_open(elf_path, NULL, 0);
    if (!sim) {
        return -1;
    }
    qahrs_avrsim_profile(sim, 1);
    return qahrs_avrsim_expect(sim, 10000000, 1);
}

static int teardown(void **st)
{
    qahrs_avrsim_stats_t stats;
    qahrs_avrsim_fnprof_t prof[64];
    size_t n, i;
    uint8_t op = 0;
    (void)st;
    qahrs_avrsim_stats(sim, &stats);
    printf("update on target: %llu calls, min %llu mean %.0f max %llu cycles (max includes the "
           "start-up of each run)\n",
           (unsigned long long)stats.count, (unsigned long long)stats.min,
           stats.count ? (double)stats.sum / (double)stats.count : 0.0,
           (unsigned long long)stats.max);
    n = stats.count ? qahrs_avrsim_profile_get(sim, prof, 64) : 0;
    printf("profile (self cycles per update call):\n");
    for (i = 0; i < n; i++) {
        if (prof[i].self_cycles > stats.count * 50) {
            printf("  %-28s %8.0f  (%.2f calls)\n", prof[i].name,
                   (double)prof[i].self_cycles / (double)stats.count,
                   (double)prof[i].calls / (double)stats.count);
        }
    }
    qahrs_avrsim_write_sym(sim, "g_op", 0, &op, 1);
    qahrs_avrsim_run(sim, 1000000, NULL);
    qahrs_avrsim_close(sim);
    return 0;
}

static void test_state_size_on_target(void **st)
{
    uint32_t addr, size;
    (void)st;
    assert_int_equal(qahrs_avrsim_symbol(sim, "g_state", &addr, &size, NULL), 0);
    printf("qahrs_thf_t on the ATmega328P: %u bytes (host %zu)\n", size, sizeof(qahrs_thf_t));
    assert_true(size <= 128);
    assert_int_equal(size, sizeof(qahrs_thf_t)); /* same layout: the byte comparison is valid */
}

/* simulated: rest 3 s, rotation, a magnet, rest again; 9-axis and 6-axis; both reference modes */
static void test_simulated_bit_exact(void **st)
{
    static const uint8_t modes[2] = {QAHRS_THF_REF_FIRST_SAMPLE, QAHRS_THF_REF_LEARN};
    (void)st;
    for (int mi = 0; mi < 2; mi++) {
        qahrs_thf_settings_t s = qahrs_thf_default_settings;
        qahrs_thf_t host;
        long n = 0, bad = -1;
        s.sample_rate_hz = fx(59.5);
        s.mag_ref = modes[mi];
        assert_int_equal(qahrs_thf_init(&host, &s), 0);
        target_init(&s);
        for (long i = 0; i < 59.5 * 40; i++) {
            double t = i / 59.5, wz = (t > 3 && t < 13) ? 0.9 : 0.0,
                   wx = (t > 5 && t < 8) ? 0.4 : 0;
            double ang = t > 3 ? 0.9 * (fmin(t, 13) - 3) : 0;
            double dist = (t > 20 && t < 32) ? 0.3 : 0.0;
            qahrs_vec3_t g = {fx(wx + 0.01), fx(-0.004), fx(wz + 0.006)};
            qahrs_vec3_t a = {fx(0.05 * sin(ang)), fx(0.05 * cos(ang)), fx(0.998)};
            qahrs_vec3_t m = {fx(0.21 * cos(ang) + dist), fx(-0.21 * sin(ang)), fx(-0.45 + dist)};
            if (step(&host, &g, &a, (i % 7 == 3) ? NULL : &m) != 0 && bad < 0) {
                bad = i;
            }
            n++;
        }
        printf("simulated, %s reference: %ld updates, first state difference at %ld\n",
               mi ? "learned" : "first-sample", n, bad);
        assert_int_equal(bad, -1);
    }
}

/* BROAD trials decimated by 10 (~28.6 Hz): real rest phases, disturbances and fast motion */
static void test_broad_bit_exact(void **st)
{
    static const struct {
        int trial;
        uint8_t mode;
    } runs[] = {
        {8, QAHRS_THF_REF_FIRST_SAMPLE}, {5, QAHRS_THF_REF_LEARN}, {1, QAHRS_THF_REF_FIRST_SAMPLE}};
    const char *dir = thf_broad_dir();
    (void)st;
    if (!dir) {
        QAHRS_TEST_BROAD_ABSENT("no %s in QAHRS_BROAD_DIR", thf_broad_trials[0]);
    }
    for (size_t r = 0; r < sizeof(runs) / sizeof(runs[0]); r++) {
        thf_trial_t t0, t;
        qahrs_thf_settings_t s = qahrs_thf_default_settings;
        qahrs_thf_t host;
        long bad = -1;
        assert_int_equal(thf_trial_load(&t0, dir, thf_broad_trials[runs[r].trial]), 0);
        assert_int_equal(thf_trial_decimate(&t0, 10.0, &t), 0);
        thf_trial_free(&t0);
        s.sample_rate_hz = fx(t.rate_hz);
        s.accel_one_g = fx(9.80665);
        s.mag_ref = runs[r].mode;
        assert_int_equal(qahrs_thf_init(&host, &s), 0);
        target_init(&s);
        for (size_t i = 0; i < t.n; i++) {
            qahrs_vec3_t g = {fx(t.gyr[3 * i]), fx(t.gyr[3 * i + 1]), fx(t.gyr[3 * i + 2])};
            qahrs_vec3_t a = {fx(t.acc[3 * i]), fx(t.acc[3 * i + 1]), fx(t.acc[3 * i + 2])};
            qahrs_vec3_t m = {fx(t.mag[3 * i]), fx(t.mag[3 * i + 1]), fx(t.mag[3 * i + 2])};
            if (step(&host, &g, &a, &m) != 0 && bad < 0) {
                bad = (long)i;
            }
        }
        printf("BROAD %s /10 (%zu updates, %s reference): first state difference at %ld\n",
               thf_broad_trials[runs[r].trial], t.n, runs[r].mode ? "learned" : "first-sample",
               bad);
        thf_trial_free(&t);
        assert_int_equal(bad, -1);
    }
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_state_size_on_target),
        cmocka_unit_test(test_simulated_bit_exact),
        cmocka_unit_test(test_broad_bit_exact),
    };
    if (argc < 2) {
        fprintf(stderr, "usage: %s fw_thf.elf\n", argv[0]);
        return 2;
    }
    elf_path = argv[1];
    return qahrs_test_broad_exit(cmocka_run_group_tests(tests, setup, teardown));
}
