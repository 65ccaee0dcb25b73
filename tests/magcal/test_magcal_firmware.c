/*
 * On-device magnetometer calibration, end to end in simulation: the calibration firmware
 * (port/avr/examples/calibrate, ATmega328P in simavr) against the virtual LSM9DS1 (sim/vlsm9ds1) fed by
 * the project simulator's by-hand session (qahrs_sim HAND_ROTATION with its default +-45 deg
 * tilt, 120 s, magnetometer noise 3.5 mgauss) through a random hard iron (up to 3x the field)
 * and soft iron (10-20 %, coupled):
 *  - blank EEPROM at boot: "no calibration" reported;
 *  - "cal" over the UART, 120 s of rotation, "end": progress lines, the solve on the device, the
 *    result stored in EEPROM; the heading RMS of the device's S and h (evaluated here against the
 *    true distortion, with the true gravity for tilt compensation, over all headings at tilts up
 *    to 30 deg) within 1 deg;
 *  - "reboot" (watchdog reset): the record is loaded at boot and is the one stored;
 *  - an EEPROM holding a record with a bad CRC: "no calibration" reported at boot.
 * Seed 4201 (MCF_SEED overrides). Measured while writing this test, seeds 4201/4203/4204/4205:
 * 0.36/0.29/0.34/0.46 deg; the same sessions at only +-30 deg tilt gave 1.41/1.19/0.77/0.16 deg
 * (the offset along the field is then poorly determined, see qahrs_magcal.h): tilt more.
 *   test_magcal_firmware <calibrate.elf> <calibrate_corrupt.elf>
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
#include "qahrs_sim.h"
#include "vlsm9ds1.h"

#define TRAJ_RATE 80.0
#define SESSION_S 120.0 /* the by-hand rotation, then "end" */

static const char *g_elf, *g_elf_corrupt;
static uint64_t g_seed = 4201;

static void dump_tail(const vlsm9ds1_t *v)
{
    size_t len;
    const char *u = vlsm9ds1_uart(v, &len);
    fprintf(stderr, "---- UART (last 1500 bytes) ----\n%s\n----\n",
            len > 1500 ? u + len - 1500 : u);
}

/* run (at most dt more simulated seconds) until a line holding `needle` arrived after offset
 * `from`; its offset or -1 */
static long run_until(vlsm9ds1_t *v, const char *needle, size_t from, double dt)
{
    size_t len;
    const char *u, *p;
    if (vlsm9ds1_run_until(v, needle, from, vlsm9ds1_time(v) + dt) != 1) {
        dump_tail(v);
        return -1;
    }
    u = vlsm9ds1_uart(v, &len);
    p = strstr(u + from, needle);
    return p ? (long)(p - u) : -1;
}

/* parse the "M S <9> h <3>" line at or after offset `from` */
static int parse_cal(const vlsm9ds1_t *v, size_t from, double S[3][3], double h[3], char *line,
                     size_t line_size)
{
    size_t len;
    const char *u = vlsm9ds1_uart(v, &len);
    const char *p = strstr(u + from, "M S ");
    const char *e;
    if (p == NULL || (e = strchr(p, '\r')) == NULL) {
        return -1;
    }
    snprintf(line, line_size, "%.*s", (int)(e - p), p);
    return sscanf(p, "M S %lf %lf %lf %lf %lf %lf %lf %lf %lf h %lf %lf %lf", &S[0][0], &S[0][1],
                  &S[0][2], &S[1][0], &S[1][1], &S[1][2], &S[2][0], &S[2][1], &S[2][2], &h[0],
                  &h[1], &h[2]) == 12
               ? 0
               : -1;
}

static qahrs_sim_sample_t *hand_session(uint64_t seed, ms_sensor_t *sen, size_t *n_out)
{
    ms_rng_t rng;
    qahrs_sim_config_t c;
    qahrs_sim_sample_t *smp;
    size_t n;
    int a, b;
    ms_seed(&rng, seed);
    ms_random_sensor(&rng, sen);
    qahrs_sim_default_config(&c, QAHRS_SIM_HAND_ROTATION, TRAJ_RATE, SESSION_S + 2.0);
    c.seed = (uint32_t)seed;
    /* the simulator's default by-hand tilt range (45 deg) */
    c.noise = 1;
    /* the LSM9DS1 magnetometer noise the firmware's config assumes (3.2 / 3.2 / 4.1 mgauss):
     * the simulator has one figure for the three axes, their RMS */
    c.mag_noise_gauss = 0.0035;
    for (a = 0; a < 3; a++) {
        c.hard_iron_gauss[a] = sen->h[a];
        for (b = 0; b < 3; b++) {
            c.soft_iron[a][b] = sen->w[a][b];
        }
    }
    sen->field = c.field_gauss;
    sen->dip_deg = c.dip_deg;
    n = qahrs_sim_count(&c);
    smp = calloc(n, sizeof *smp);
    assert_non_null(smp);
    assert_int_equal(qahrs_sim_generate(&c, smp, n), (long)n);
    *n_out = n;
    return smp;
}

static void test_calibration_mode_stores_and_boot_loads(void **state)
{
    ms_sensor_t sen;
    size_t n, len;
    qahrs_sim_sample_t *smp = hand_session(g_seed, &sen, &n);
    vlsm9ds1_t *v = vlsm9ds1_open(g_elf, NULL);
    double S[3][3], h[3], S2[3][3], h2[3], hr, t0;
    char cal[256], cal2[256];
    long at, res_at;
    (void)state;
    assert_non_null(v);
    vlsm9ds1_set_trajectory(v, smp, n, TRAJ_RATE);
    at = run_until(v, "# magcal: ready", 0, 3.0);
    assert_true(at >= 0);
    assert_non_null(strstr(vlsm9ds1_uart(v, &len), "# magcal: no calibration (EEPROM blank)"));
    t0 = vlsm9ds1_time(v);
    vlsm9ds1_send(v, "cal\n");
    assert_int_equal(vlsm9ds1_run(v, SESSION_S), 0);
    vlsm9ds1_send(v, "end\n");
    res_at = run_until(v, "# magcal: result", (size_t)at, 2.0);
    assert_true(res_at >= 0);
    assert_true(run_until(v, "# magcal: stored in EEPROM", (size_t)res_at, 10.0) >= 0);
    {
        const char *u = vlsm9ds1_uart(v, &len);
        const char *e = strchr(u + res_at, '\r');
        printf("[magcal-fw] %.*s\n", e ? (int)(e - (u + res_at)) : 80, u + res_at);
        assert_non_null(strstr(u + at, "# magcal: progress n=500 coverage="));
        assert_non_null(strstr(u + res_at, "rc=0 ok"));
    }
    assert_int_equal(parse_cal(v, (size_t)res_at, S, h, cal, sizeof cal), 0);
    hr = ms_heading_rms(&sen, S, h, 30.0);
    printf("[magcal-fw] on-device session: %.1f s simulated, true hard iron %.0f %.0f %.0f counts, "
           "device h %.1f %.1f %.1f | heading RMS with the device's calibration %.3f deg "
           "(limit 1)\n",
           vlsm9ds1_time(v) - t0, sen.h[0] / sen.lsb, sen.h[1] / sen.lsb, sen.h[2] / sen.lsb, h[0],
           h[1], h[2], hr);
    assert_true(hr <= 1.0);

    /* watchdog reset: the stored record is loaded at boot */
    at = (long)len;
    vlsm9ds1_send(v, "reboot\n");
    at = run_until(v, "# magcal: calibration loaded from EEPROM", (size_t)at, 4.0);
    assert_true(at >= 0);
    assert_true(run_until(v, "# magcal: ready", (size_t)at, 2.0) >= 0); /* the M line is complete */
    assert_int_equal(parse_cal(v, (size_t)at, S2, h2, cal2, sizeof cal2), 0);
    assert_string_equal(cal, cal2);
    printf("[magcal-fw] after reboot: record loaded from EEPROM, identical to the stored one\n");
    vlsm9ds1_close(v);
    free(smp);
}

static void test_corrupt_record_reported_at_boot(void **state)
{
    ms_sensor_t sen;
    size_t n, len;
    qahrs_sim_sample_t *smp = hand_session(4202, &sen, &n);
    vlsm9ds1_t *v = vlsm9ds1_open(g_elf_corrupt, NULL);
    (void)state;
    assert_non_null(v);
    vlsm9ds1_set_trajectory(v, smp, n, TRAJ_RATE);
    assert_true(run_until(v, "# magcal: ready", 0, 3.0) >= 0);
    assert_non_null(strstr(vlsm9ds1_uart(v, &len),
                           "# magcal: no calibration (stored record corrupt: bad CRC or version)"));
    assert_null(strstr(vlsm9ds1_uart(v, &len), "calibration loaded"));
    printf("[magcal-fw] EEPROM record with a bad CRC: \"no calibration\" reported at boot\n");
    vlsm9ds1_close(v);
    free(smp);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_corrupt_record_reported_at_boot),
        cmocka_unit_test(test_calibration_mode_stores_and_boot_loads),
    };
    if (argc < 3) {
        fprintf(stderr, "usage: %s calibrate.elf calibrate_corrupt.elf\n", argv[0]);
        return 2;
    }
    g_elf = argv[1];
    g_elf_corrupt = argv[2];
    if (getenv("MCF_SEED")) {
        g_seed = (uint64_t)atoll(getenv("MCF_SEED"));
    }
    return cmocka_run_group_tests(tests, NULL, NULL);
}
