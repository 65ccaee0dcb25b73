/* The float twin as compiled for the ATmega328P (avr-gcc -O2, avr-libc math), run in simavr on
 * simulated sensor data, against the same source compiled for the host (float and double).
 * argv[1] is the firmware ELF (tests/float/avr/float_twin_fw.c from the nested AVR build). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "qahrs_avrsim.h"
#include "qahrs_float.h"
#include "qahrs_sim.h"

#define MAX_STEP_CYCLES 2000000u

static const char *elf;

static qahrs_sim_quat_t qf(const float q[4])
{
    qahrs_sim_quat_t r = {q[0], q[1], q[2], q[3]};
    return r;
}

static qahrs_sim_quat_t qd(const double q[4])
{
    qahrs_sim_quat_t r = {q[0], q[1], q[2], q[3]};
    return r;
}

/* one firmware step: write inputs and mode, resume, wait for the next command */
static void fw_step(qahrs_avrsim_t *s, uint8_t mode, const float in[9], float out[7])
{
    assert_int_equal(qahrs_avrsim_write_sym(s, "fw_in", 0, in, 9 * sizeof(float)), 0);
    assert_int_equal(qahrs_avrsim_write_sym(s, "fw_mode", 0, &mode, 1), 0);
    assert_int_equal(qahrs_avrsim_expect(s, MAX_STEP_CYCLES, 1), 0);
    assert_int_equal(qahrs_avrsim_read_sym(s, "fw_out", 0, out, 7 * sizeof(float)), 0);
}

static void run_case(int marg)
{
    qahrs_avrsim_t *s = qahrs_avrsim_open(elf, NULL, 0);
    if (s == NULL) {
        fail_msg("cannot load %s (is the nested AVR build done?)", elf);
    }
    assert_int_equal(qahrs_avrsim_expect(s, MAX_STEP_CYCLES, 1), 0);

    const float beta = 0.1f, rate = 119.0f;
    float in[9] = {beta, rate, 0, 0, 0, 0, 0, 0, 0}, out[7];
    fw_step(s, 2, in, out);
    int8_t rc = -9;
    assert_int_equal(qahrs_avrsim_read_sym(s, "fw_rc", 0, &rc, 1), 0);
    assert_int_equal(rc, 0);
    qahrs_avrsim_stats_reset(s);

    qahrs_sim_config_t c;
    qahrs_sim_default_config(&c, QAHRS_SIM_VIGOROUS, 119.0, 8.0);
    c.noise = 1;
    c.gyro_bias_dps[2] = 0.4;
    size_t n = qahrs_sim_count(&c);
    qahrs_sim_sample_t *smp = malloc(n * sizeof(*smp));
    assert_non_null(smp);
    assert_int_equal(qahrs_sim_generate(&c, smp, n), (long)n);

    qahrs_flt_madgwick_t hf;
    qahrs_dbl_madgwick_t hd;
    qahrs_flt_madgwick_init(&hf, beta, rate);
    qahrs_dbl_madgwick_init(&hd, (double)beta, (double)rate);
    double worst_f = 0, worst_d = 0, worst_e = 0;
    size_t identical = 0;
    for (size_t k = 0; k < n; k++) {
        for (int i = 0; i < 3; i++) {
            in[i] = (float)smp[k].gyro[i];
            in[3 + i] = (float)smp[k].accel[i];
            in[6 + i] = (float)smp[k].mag[i];
        }
        if (k == n / 3) { /* fallbacks: a zero accelerometer, then a zero magnetometer */
            in[3] = in[4] = in[5] = 0.0f;
        } else if (k == n / 3 + 1) {
            in[6] = in[7] = in[8] = 0.0f;
        }
        fw_step(s, (uint8_t)marg, in, out);
        double g[3], a[3], m[3];
        for (int i = 0; i < 3; i++) {
            g[i] = (double)in[i];
            a[i] = (double)in[3 + i];
            m[i] = (double)in[6 + i];
        }
        if (marg) {
            qahrs_flt_madgwick_update_marg(&hf, &in[0], &in[3], &in[6]);
            qahrs_dbl_madgwick_update_marg(&hd, g, a, m);
        } else {
            qahrs_flt_madgwick_update_imu(&hf, &in[0], &in[3]);
            qahrs_dbl_madgwick_update_imu(&hd, g, a);
        }
        worst_f = fmax(worst_f, qahrs_sim_angle_deg(qf(out), qf(hf.q)));
        identical += memcmp(out, hf.q, sizeof(hf.q)) == 0;
        worst_d = fmax(worst_d, qahrs_sim_angle_deg(qf(out), qd(hd.q)));
        float rpy[3];
        qahrs_flt_quat_to_euler(out, rpy); /* host conversion of the AVR's q vs the AVR's own */
        if (fabs((double)rpy[1]) < 1.5) {  /* away from the lock: angles well conditioned */
            for (int i = 0; i < 3; i++) {
                double d = fabs((double)rpy[i] - (double)out[4 + i]) * 180.0 / 3.14159265358979;
                worst_e = fmax(worst_e, fmin(d, 360.0 - d));
            }
        }
    }
    qahrs_avrsim_stats_t st;
    qahrs_avrsim_stats(s, &st);
    printf("AVR float %s, vigorous 119 Hz, %zu steps: q bit-identical to host float in %zu, "
           "max difference %.3g deg; vs host double max %.3g deg; AVR Euler vs host Euler of the same q max %.3g deg; "
           "update %llu..%llu cycles (informational; the bench owns speed figures)\n",
           marg ? "MARG" : "IMU ", n, identical, worst_f, worst_d, worst_e, (unsigned long long)st.min,
           (unsigned long long)st.max);
    assert_int_equal(st.count, (uint32_t)n);
    assert_true(worst_f < 1e-4); /* same IEEE binary32 operations; only libm calls may differ */
    assert_true(worst_d < 0.01);
    assert_true(worst_e < 0.001);

    float end[9] = {0};
    uint8_t mode = 3;
    assert_int_equal(qahrs_avrsim_write_sym(s, "fw_in", 0, end, sizeof(end)), 0);
    assert_int_equal(qahrs_avrsim_write_sym(s, "fw_mode", 0, &mode, 1), 0);
    assert_int_equal(qahrs_avrsim_expect(s, MAX_STEP_CYCLES, QAHRS_AVRSIM_CMD_DONE), 0);
    qahrs_avrsim_close(s);
    free(smp);
}

static void test_avr_float_imu_matches_host(void **state)
{
    (void)state;
    run_case(0);
}

static void test_avr_float_marg_matches_host(void **state)
{
    (void)state;
    run_case(1);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_float_twin_avr <float_twin_fw.elf>\n");
        return 1;
    }
    elf = argv[1];
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_avr_float_imu_matches_host),
        cmocka_unit_test(test_avr_float_marg_matches_host),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
