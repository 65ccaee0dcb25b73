/*
 * The unmodified thesis firmware ELF (argv[1]) in simavr against the virtual LSM9DS1:
 *  - attitude within 2 deg of the truth on a multi-axis trajectory after convergence;
 *  - at run time, "odr 952" over the UART asks for a rate the loop cannot sustain: overruns are
 *    counted and reported while the loop goes on (the firmware is not modified: the rate is a
 *    runtime setting of the same binary, as on the bench);
 *  - no sensor, a wrong WHO_AM_I, a dead magnetometer: a clear message, retried, no hang;
 *  - motion during the still calibration is detected and reported.
 * Every build loads the stored magnetometer calibration at boot (APP_MAGCAL_LOAD): blank and
 * corrupt EEPROM reported; with --record-fw <calibrate.elf> also the two-image flow of a
 * 328P: the separate calibration firmware (tests/magcal) runs its by-hand session, the record it
 * stores is put into this firmware's EEPROM, loaded at boot, and the heading is within 1 deg RMS
 * of the truth under a distortion unlike app_config.h's, at 59.5 and at 119 Hz (and far off with
 * a blank EEPROM or with the record's CRC broken, which is reported).
 * With --magcal (a build with APP_MAGCAL=1), also the calibration mode: a too short session
 * rejected and not stored; a by-hand session at 59.5 Hz and at 119 Hz, the record stored and
 * loaded after a reboot, and the heading within 1 deg of the truth afterwards (turns within
 * 30 deg of level; the session covers +-45 deg).
 * QAHRS_TEST_FILTER='<pattern>' in the environment runs the matching cases only (cmocka's test
 * filter, e.g. '*119hz*').
 * The trajectory is made by qahrs_sim with noise, gyro bias and the hard/soft-iron distortion
 * that the firmware's app_config.h calibration undoes (S_dist = APP_MAG_SOFT^-1).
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
#include <fcntl.h>
#include <gelf.h>
#include <unistd.h>

#include "app_config.h"
#include "qahrs/qahrs_magcal.h"
#include "heading_check.h"
#include "qahrs_sim.h"
#include "vlsm9ds1.h"

/* trajectory and firmware rate of the current test (59.5 Hz is the firmware default) */
static double g_rate = 59.5;
#define RATE g_rate
#define DEG  (3.14159265358979323846 / 180.0)

static const char *g_elf;
static const char *g_elf_other; /* optional: the same firmware built at another -O level */
static int g_other_too_big;     /* g_elf_other given but too big for the part: not compared */
static int g_skipped; /* cases skipped: exit 77 (ctest SKIP_RETURN_CODE) when nothing failed */
static uint32_t g_flash_bytes; /* > 0: the ELF is larger than the part: simulated bigger flash */

/* vlsm9ds1_open with the test's flash size */
static vlsm9ds1_t *open_fw(const char *elf, const vlsm9ds1_options_t *opt)
{
    vlsm9ds1_options_t o;
    if (opt) {
        o = *opt;
    } else {
        vlsm9ds1_default_options(&o);
    }
    o.flash_bytes = g_flash_bytes;
    return vlsm9ds1_open(elf, &o);
}

/* ---- trajectories ---- */

static void inv3(const double a[3][3], double r[3][3])
{
    double det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
                 a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
                 a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    r[0][0] = (a[1][1] * a[2][2] - a[1][2] * a[2][1]) / det;
    r[0][1] = (a[0][2] * a[2][1] - a[0][1] * a[2][2]) / det;
    r[0][2] = (a[0][1] * a[1][2] - a[0][2] * a[1][1]) / det;
    r[1][0] = (a[1][2] * a[2][0] - a[1][0] * a[2][2]) / det;
    r[1][1] = (a[0][0] * a[2][2] - a[0][2] * a[2][0]) / det;
    r[1][2] = (a[0][2] * a[1][0] - a[0][0] * a[1][2]) / det;
    r[2][0] = (a[1][0] * a[2][1] - a[1][1] * a[2][0]) / det;
    r[2][1] = (a[0][1] * a[2][0] - a[0][0] * a[2][1]) / det;
    r[2][2] = (a[0][0] * a[1][1] - a[0][1] * a[1][0]) / det;
}

/* Sensor errors: LSM9DS1-like noise, a gyro bias the still calibration must remove, and the
 * iron distortion whose inverse is the firmware's configured calibration. */
static void sensor_errors(qahrs_sim_config_t *c)
{
    const double soft[3][3] = {{APP_MAG_SOFT_XX, APP_MAG_SOFT_XY, APP_MAG_SOFT_XZ},
                               {APP_MAG_SOFT_YX, APP_MAG_SOFT_YY, APP_MAG_SOFT_YZ},
                               {APP_MAG_SOFT_ZX, APP_MAG_SOFT_ZY, APP_MAG_SOFT_ZZ}};
    c->noise = 1;
    c->gyro_bias_dps[0] = 0.8;
    c->gyro_bias_dps[1] = -0.5;
    c->gyro_bias_dps[2] = 0.3;
    /* a zero-g offset that tilts the estimate by about 2 deg unless it is calibrated */
    c->accel_bias_g[0] = 0.030;
    c->accel_bias_g[1] = -0.020;
    c->accel_bias_g[2] = 0.040;
    c->hard_iron_gauss[0] = APP_MAG_HARD_X;
    c->hard_iron_gauss[1] = APP_MAG_HARD_Y;
    c->hard_iron_gauss[2] = APP_MAG_HARD_Z;
    inv3(soft, c->soft_iron);
}

/* the samples of `c`, allocated (free() them) */
static qahrs_sim_sample_t *gen_samples(const qahrs_sim_config_t *c, size_t *n)
{
    *n = qahrs_sim_count(c);
    qahrs_sim_sample_t *s = calloc(*n, sizeof *s);
    assert_non_null(s);
    assert_int_equal(qahrs_sim_generate(c, s, *n), (long)*n);
    return s;
}

/* still for t_still seconds, then `motion` for t_move seconds, continuous in attitude */
static qahrs_sim_sample_t *make_traj(qahrs_sim_scenario_t motion, double t_still, double t_move,
                                     size_t *n_out)
{
    qahrs_sim_config_t cm, cs;
    qahrs_sim_default_config(&cm, motion, RATE, t_move);
    sensor_errors(&cm);
    cm.seed = 7;
    size_t nm;
    qahrs_sim_sample_t *mv = gen_samples(&cm, &nm);

    qahrs_sim_default_config(&cs, QAHRS_SIM_STATIC, RATE, t_still);
    sensor_errors(&cs);
    cs.seed = 8;
    cs.q0 = mv[0].q; /* rest where the motion starts */
    size_t ns = qahrs_sim_count(&cs);
    qahrs_sim_sample_t *all = calloc(ns + nm, sizeof *all);
    assert_non_null(all);
    assert_int_equal(qahrs_sim_generate(&cs, all, ns), (long)ns);
    for (size_t i = 0; i < nm; i++) {
        all[ns + i] = mv[i];
        all[ns + i].t = (double)(ns + i) / RATE;
    }
    free(mv);
    *n_out = ns + nm;
    return all;
}

/* ---- UART parsing ---- */

static size_t count(const char *hay, const char *needle)
{
    size_t n = 0;
    for (const char *p = hay; (p = strstr(p, needle)) != NULL; p++) {
        n++;
    }
    return n;
}

static void dump_tail(const vlsm9ds1_t *v, size_t max)
{
    size_t len;
    const char *u = vlsm9ds1_uart(v, &len);
    fprintf(stderr, "---- UART (last %zu bytes) ----\n%s\n----\n", max,
            len > max ? u + len - max : u);
}

/* Run until a line containing `needle` (after `from`) has been received completely.
 * @return pointer to the match in the UART buffer, or NULL. */
static const char *run_until_line(vlsm9ds1_t *v, const char *needle, size_t from, double t_max)
{
    if (vlsm9ds1_run_until(v, needle, from, t_max) != 1) {
        return NULL;
    }
    for (;;) {
        const char *u = vlsm9ds1_uart(v, NULL);
        const char *m = strstr(u + from, needle);
        if (m && strchr(m + 1, '\n')) {
            return m;
        }
        if (vlsm9ds1_time(v) > t_max + 1.0 || vlsm9ds1_run(v, vlsm9ds1_time(v) + 0.005) != 0) {
            return NULL;
        }
    }
}

/* run_until_line() that must succeed: on failure the last `tail` bytes of the UART go to stderr
 * and the test fails. */
static const char *expect_line(vlsm9ds1_t *v, const char *needle, size_t from, double t_max,
                               size_t tail)
{
    const char *line = run_until_line(v, needle, from, t_max);
    if (!line) {
        dump_tail(v, tail);
    }
    assert_non_null(line);
    return line;
}

/* ---- shared run of tests (a) and (c) ---- */

static vlsm9ds1_t *g_run;
static qahrs_sim_sample_t *g_traj;
static size_t g_ntraj;

/* Run the multi-axis trajectory at `rate` (boot_cmd selects it when not the default), check the
 * attitude after convergence, the loop rate and the bus. Leaves the simulation in g_run. */
static void run_attitude_opt(double rate, const char *boot_cmd, double t_still, double t_move,
                             const vlsm9ds1_options_t *opt)
{
    g_rate = rate;
    g_traj = make_traj(QAHRS_SIM_MULTI_AXIS, t_still, t_move, &g_ntraj);
    g_run = open_fw(g_elf, opt);
    assert_non_null(g_run);
    vlsm9ds1_set_trajectory(g_run, g_traj, g_ntraj, RATE);
    if (boot_cmd) {
        vlsm9ds1_send(g_run, boot_cmd); /* read in the firmware's 100 ms boot command window */
    }
    int found = vlsm9ds1_run_until(g_run, "# running", 0, t_still);
    if (found != 1) {
        dump_tail(g_run, 2000);
    }
    assert_int_equal(found, 1);
    double t_run = vlsm9ds1_time(g_run);
    size_t reads_run = vlsm9ds1_gyro_reads(g_run);
    printf("  %.1f Hz: calibration done, filter running at t = %.2f s\n", rate, t_run);
    {
        const char *u0 = vlsm9ds1_uart(g_run, NULL);
        const char *off = strstr(u0, "# accel offset (mg)");
        assert_non_null(off); /* rests level: the thesis' accel calibration applies */
        const char *e0 = strchr(off, '\r');
        printf("  %.*s (trajectory: 30.0 -20.0 40.0)\n", e0 ? (int)(e0 - off) : 60, off);
    }
    assert_int_equal(vlsm9ds1_run(g_run, t_still + t_move - 0.5), 0);
    double loop_hz =
        (double)(vlsm9ds1_gyro_reads(g_run) - reads_run) / (vlsm9ds1_time(g_run) - t_run);
    double sensor_hz = rate * (opt ? opt->odr_scale : 1.0);
    printf("  samples read at %.3f Hz (sensor really at %.3f Hz, nominal %.1f Hz)\n", loop_hz,
           sensor_hz, rate);
    /* the loop runs at the sensor's measured rate */
    assert_true(fabs(loop_hz - sensor_hz) < 0.002 * sensor_hz);

    size_t len;
    const char *u = vlsm9ds1_uart(g_run, &len);
    const char *p = u;
    double sum2 = 0, worst = 0, worst_t = 0;
    long lines = 0, used = 0;
    while ((p = strstr(p, "\nA ")) != NULL) {
        long n;
        double r, pt, y;
        p++;
        if (sscanf(p, "A %ld %lf %lf %lf", &n, &r, &pt, &y) != 4) {
            continue;
        }
        lines++;
        long idx = vlsm9ds1_served(g_run, (size_t)n);
        assert_true(idx >= 0);
        double t = (double)idx / RATE;
        if (t < t_still + 1.0) {
            continue; /* convergence: warm-up at rest, then the first second of motion */
        }
        qahrs_sim_quat_t qe = hc_euler_to_quat(r * DEG, pt * DEG, y * DEG);
        double e = qahrs_sim_angle_deg(qe, g_traj[idx].q);
        sum2 += e * e;
        used++;
        if (e > worst) {
            worst = e;
            worst_t = t;
        }
    }
    printf("  %ld attitude lines, %ld during motion: RMS %.3f deg, max %.3f deg (t = %.2f s)\n",
           lines, used, used ? sqrt(sum2 / (double)used) : 0.0, worst, worst_t);
    if (!(used > 5.0 * (t_move - 2.0) && worst < 2.0)) {
        dump_tail(g_run, 1500);
    }
    assert_true(used > 5.0 * (t_move - 2.0)); /* 10 lines/s are printed */
    assert_true(worst < 2.0);
    assert_int_equal(count(u, "# overrun"), 0);
    {
        /* the loop's peak load (share of the period from the tick to the end of the sample's
         * work, worst over each 5 s status window) once the filter runs */
        double peak = -1.0;
        for (const char *q = strstr(u, "# running"); q && (q = strstr(q, "\nS t=")) != NULL; q++) {
            const char *l = strstr(q, " load=");
            if (l) {
                peak = fmax(peak, strtod(l + 6, NULL));
            }
        }
        printf("  loop load at %.1f Hz: peak %.1f %% of the period (status lines)\n", rate, peak);
        assert_true(peak > 0.0 && peak < 100.0);
    }

    uint64_t bytes;
    uint32_t viol;
    vlsm9ds1_bus_stats(g_run, &bytes, &viol);
    printf("  %llu SPI bytes, %u protocol violations, %zu gyro reads\n", (unsigned long long)bytes,
           viol, vlsm9ds1_gyro_reads(g_run));
    assert_int_equal(viol, 0);
    int mode = -1;
    uint32_t hz = vlsm9ds1_spi_clock_hz(g_run, &mode);
    printf("  SPI mode %d at %u Hz (F_CPU / %d)\n", mode, (unsigned)hz, (int)(16000000u / hz));
    assert_int_equal(mode, 3);
    assert_int_equal(hz, 16000000u / APP_SPI_DIV);
    /* the watchdog runs (WDTCSR 0x60: WDE, 2 s) and never fired: one banner in the whole run */
    uint8_t wdtcsr = vlsm9ds1_avr_data(g_run, 0x60);
    printf("  watchdog: WDTCSR 0x%02X, %zu start-up banner(s) in %.1f s\n", wdtcsr,
           count(u, "# qahrs thesis example"), vlsm9ds1_time(g_run));
    assert_int_equal(wdtcsr & 0x2F, 0x0F); /* WDE | WDP2:0 = 0111 (2 s), WDP3 = 0 */
    assert_int_equal(count(u, "# qahrs thesis example"), 1);
}

static void run_attitude(double rate, const char *boot_cmd, double t_still, double t_move)
{
    run_attitude_opt(rate, boot_cmd, t_still, t_move, NULL);
}

/* The LSM9DS1's ODR comes from its own oscillator: 1.5 % slow or fast against the AVR's crystal.
 * The firmware measures the real rate at start-up; loop and filter follow it: no overruns, no
 * skipped ticks, no loss of accuracy. */
static void test_sensor_oscillator_off_by_1_5_percent(void **state)
{
    (void)state;
    const double scale[2] = {0.985, 1.015};
    for (int i = 0; i < 2; i++) {
        vlsm9ds1_options_t o;
        vlsm9ds1_default_options(&o);
        o.odr_scale = scale[i];
        run_attitude_opt(59.5, NULL, 22.0, 20.0, &o);
        size_t from;
        vlsm9ds1_uart(g_run, &from);
        vlsm9ds1_send(g_run, "stat\n");
        const char *st = run_until_line(g_run, "S t=", from, vlsm9ds1_time(g_run) + 1.0);
        assert_non_null(st);
        long ovr = strtol(strstr(st, "ovr=") + 4, NULL, 10);
        long late = strtol(strstr(st, "late=") + 5, NULL, 10);
        printf("  sensor x%.3f: overruns %ld, ticks without a fresh sample %ld\n", scale[i], ovr,
               late);
        assert_int_equal(ovr, 0);
        assert_true(late <= 2); /* the loop follows the measured rate: (almost) no skipped tick */
        vlsm9ds1_close(g_run);
        g_run = NULL;
        free(g_traj);
        g_traj = NULL;
    }
}

static void test_attitude_within_2deg_of_truth_on_multi_axis_motion(void **state)
{
    (void)state;
    run_attitude(59.5, NULL, 22.0, 40.0); /* the firmware's default rate (the thesis') */
}

static void test_attitude_at_119hz_selected_at_boot(void **state)
{
    (void)state;
    run_attitude(119.0, "odr 119\n", 12.0, 30.0);
}

/* Continues the 119 Hz run: the sensor drops off the bus for 2.5 s, then comes back (a power-on
 * reset): the loss is reported, the firmware retries without hanging and resumes by itself. */
static void test_sensor_lost_while_running_is_reported_and_recovered(void **state)
{
    (void)state;
    assert_non_null(g_run);
    size_t from;
    vlsm9ds1_uart(g_run, &from);
    double t0 = vlsm9ds1_time(g_run);
    vlsm9ds1_set_absent(g_run, 1);
    const char *lost = run_until_line(g_run, "# ERROR: sensor lost", from, t0 + 2.0);
    assert_non_null(lost);
    double t_lost = vlsm9ds1_time(g_run);
    assert_int_equal(vlsm9ds1_run(g_run, t0 + 2.5), 0);
    const char *u = vlsm9ds1_uart(g_run, NULL);
    size_t retries = count(u + from, "LSM9DS1 not found");
    vlsm9ds1_set_absent(g_run, 0);
    size_t from2;
    vlsm9ds1_uart(g_run, &from2);
    assert_non_null(run_until_line(g_run, "# LSM9DS1 found", from2, t0 + 5.0));
    double t_back = vlsm9ds1_time(g_run);
    assert_non_null(run_until_line(g_run, "\nA ", from2, t0 + 6.0));
    const char *eol = strchr(lost, '\r');
    printf("  unplugged at %.2f s: '%.*s' after %.2f s, %zu retry reports; replugged at %.2f s, "
           "running again at %.2f s\n",
           t0, eol ? (int)(eol - lost) : 60, lost, t_lost - t0, retries, t0 + 2.5, t_back);
    assert_true(retries >= 1);
    vlsm9ds1_close(g_run);
    g_run = NULL;
    free(g_traj);
    g_traj = NULL;
}

/* Raw counts on the UART against the trajectory: full scales, the magnetometer's axis
 * alignment and the hard-iron offset registers, end to end. */
static void check_raw_line(const char *line)
{
    long n;
    long c[9];
    assert_int_equal(sscanf(line, "R %ld %ld %ld %ld %ld %ld %ld %ld %ld %ld", &n, &c[0], &c[1],
                            &c[2], &c[3], &c[4], &c[5], &c[6], &c[7], &c[8]),
                     10);
    long idx = vlsm9ds1_served(g_run, (size_t)n);
    assert_true(idx >= 0);
    const qahrs_sim_sample_t *t = &g_traj[idx];
    const double hard[3] = {APP_MAG_HARD_X, APP_MAG_HARD_Y, APP_MAG_HARD_Z};
    double worst_g = 0, worst_a = 0, worst_m = 0;
    for (int i = 0; i < 3; i++) {
        double g = t->gyro[i] * 180.0 / 3.14159265358979323846 / 0.00875; /* 8.75 mdps/LSB */
        double a = t->accel[i] / 0.000061;                                /* 0.061 mg/LSB */
        worst_g = fmax(worst_g, fabs((double)c[i] - g));
        worst_a = fmax(worst_a, fabs((double)c[3 + i] - a));
    }
    /* the magnetometer is read at its own 80 Hz: compare with the trajectory samples around */
    worst_m = 1e9;
    for (long j = idx - 2; j <= idx + 2; j++) {
        if (j < 0 || (size_t)j >= g_ntraj) {
            continue;
        }
        double w = 0;
        for (int i = 0; i < 3; i++) {
            w = fmax(w, fabs((double)c[6 + i] - (g_traj[j].mag[i] - hard[i]) / 0.00014));
        }
        worst_m = fmin(worst_m, w);
    }
    printf("  raw line n=%ld: |counts - truth| gyro %.2f, accel %.2f, mag %.2f (offset regs)\n", n,
           worst_g, worst_a, worst_m);
    assert_true(worst_g <= 1.0 && worst_a <= 1.0);
    assert_true(worst_m <= 3.0); /* hard-iron rounding to counts: +-1 per term */
}

static void test_overrun_reported_when_loop_cannot_keep_up(void **state)
{
    (void)state;
    assert_non_null(g_run); /* continues the run of the attitude test */
    size_t from;
    vlsm9ds1_uart(g_run, &from);
    vlsm9ds1_send(g_run, "stat\n");
    const char *s = run_until_line(g_run, "S t=", from, vlsm9ds1_time(g_run) + 1.0);
    long ovr = -1, stack = -1, region = -1;
    assert_non_null(s);
    assert_non_null(strstr(s, "ovr="));
    ovr = strtol(strstr(s, "ovr=") + 4, NULL, 10);
    stack = strtol(strstr(s, "stack=") + 6, NULL, 10);
    region = strtol(strchr(strstr(s, "stack="), '/') + 1, NULL, 10);
    printf("  at %.1f Hz: overruns %ld; peak stack %ld B of the %ld B above .data/.bss "
           "(painted at reset, measured since: start-up, calibration, filter, printing)\n",
           g_rate, ovr, stack, region);
    assert_int_equal(ovr, 0);
    assert_true(stack > 0 && stack + 256 < region); /* at least 256 B never touched */
    double temp = strtod(strstr(s, "temp=") + 5, NULL);
    printf("  temperature %.2f degC (virtual die at 30.00)\n", temp);
    assert_true(fabs(temp - 30.0) < 0.07);

    vlsm9ds1_uart(g_run, &from);
    vlsm9ds1_send(g_run, "out ar\n");
    const char *raw = run_until_line(g_run, "\nR ", from, vlsm9ds1_time(g_run) + 1.0);
    assert_non_null(raw);
    check_raw_line(raw + 1);

    vlsm9ds1_uart(g_run, &from);
    vlsm9ds1_send(g_run, "odr 952\n");
    double t0 = vlsm9ds1_time(g_run);
    (void)expect_line(g_run, "# overrun: ", from, t0 + 3.0, 1500);
    printf("  odr 952 sent at t = %.2f s, overrun reported at t = %.2f s\n", t0,
           vlsm9ds1_time(g_run));
    /* the loop goes on: attitude lines keep coming and further overruns are counted */
    vlsm9ds1_uart(g_run, &from);
    assert_int_equal(vlsm9ds1_run(g_run, vlsm9ds1_time(g_run) + 2.0), 0);
    const char *u = vlsm9ds1_uart(g_run, NULL);
    printf("  in the next 2 s: %zu attitude lines, %zu overrun reports\n", count(u + from, "\nA "),
           count(u + from, "# overrun: "));
    assert_true(count(u + from, "\nA ") >= 10);
    assert_true(count(u + from, "# overrun: ") >= 1);
    {
        const char *last = NULL;
        for (const char *q = u; (q = strstr(q, "# overrun: ")) != NULL; q++) {
            last = q;
        }
        const char *eol = strchr(last, '\r');
        printf("  last report: %.*s\n", eol ? (int)(eol - last) : 60, last);
    }
}

/* Continues the run: every ODR the sensor has, selected at run time, programs the sensor's
 * CTRL_REG1_G rate field and a Timer1 period equal to the sensor's measured sample period (the
 * virtual sensor runs at exactly F_CPU / ODR here; measurement jitter < 5e-4). */
static void test_loop_period_follows_every_odr(void **state)
{
    (void)state;
    static const struct {
        const char *cmd;
        double hz;
        unsigned code;
    } odrs[] = {{"odr 14.9\n", 14.9, 1}, {"odr 59.5\n", 59.5, 2}, {"odr 119\n", 119.0, 3},
                {"odr 238\n", 238.0, 4}, {"odr 476\n", 476.0, 5}, {"odr 952\n", 952.0, 6}};
    assert_non_null(g_run);
    for (size_t i = 0; i < sizeof odrs / sizeof odrs[0]; i++) {
        size_t from;
        vlsm9ds1_uart(g_run, &from);
        vlsm9ds1_send(g_run, odrs[i].cmd);
        const char *m = run_until_line(g_run, " Hz, loop period ", from,
                                       vlsm9ds1_time(g_run) + 4.0); /* 32 samples are measured */
        assert_non_null(m);
        long cycles = strtol(m + strlen(" Hz, loop period "), NULL, 10);
        double want = 16e6 / odrs[i].hz;
        printf("  %-9.1f Hz: loop period %ld cycles (F_CPU / ODR = %.1f, error %.1e), CTRL_REG1_G "
               "0x%02X\n",
               odrs[i].hz, cycles, want, fabs((double)cycles - want) / want,
               vlsm9ds1_reg(g_run, 0, 0x10));
        assert_true(fabs((double)cycles - want) / want < 1e-4); /* nominal (within 0.25 %) */
        assert_int_equal(vlsm9ds1_reg(g_run, 0, 0x10) >> 5, odrs[i].code);
    }
    vlsm9ds1_close(g_run);
    g_run = NULL;
    free(g_traj);
}

/* ---- sensor missing / wrong ---- */

static void expect_message(const vlsm9ds1_options_t *o, const char *msg, const char *what)
{
    size_t ntraj;
    qahrs_sim_sample_t *traj = make_traj(QAHRS_SIM_STATIC, 5.0, 1.0, &ntraj);
    vlsm9ds1_t *v = open_fw(g_elf, o);
    assert_non_null(v);
    vlsm9ds1_set_trajectory(v, traj, ntraj, RATE);
    assert_int_equal(vlsm9ds1_run(v, 3.5), 0);
    const char *u = vlsm9ds1_uart(v, NULL);
    size_t n = count(u, msg);
    const char *line = strstr(u, "# ERROR");
    const char *eol = line ? strchr(line, '\r') : NULL;
    printf("  %s: %zu reports in 3.5 s: %.*s\n", what, n, eol ? (int)(eol - line) : 0,
           line ? line : "");
    if (n < 3) {
        dump_tail(v, 1000);
    }
    assert_true(n >= 3); /* reported and retried every second: no hang */
    assert_null(strstr(u, "calibrating"));
    /* the firmware stays responsive while it retries */
    size_t from;
    vlsm9ds1_uart(v, &from);
    vlsm9ds1_send(v, "help\n");
    assert_int_equal(vlsm9ds1_run_until(v, "# commands:", from, 5.0), 1);
    vlsm9ds1_close(v);
    free(traj);
}

static void test_absent_sensor_reported_no_hang(void **state)
{
    (void)state;
    vlsm9ds1_options_t o;
    vlsm9ds1_default_options(&o);
    o.absent = 1;
    expect_message(&o, "LSM9DS1 not found: accel/gyro WHO_AM_I reads 0xFF", "no sensor");
}

static void test_wrong_whoami_reported_no_hang(void **state)
{
    (void)state;
    vlsm9ds1_options_t o;
    vlsm9ds1_default_options(&o);
    o.whoami_ag = 0x69;
    expect_message(&o, "wrong sensor: accel/gyro WHO_AM_I is 0x69", "wrong accel/gyro");
    vlsm9ds1_default_options(&o);
    o.whoami_m = 0x00;
    expect_message(&o, "magnetometer not answering: WHO_AM_I_M reads 0x00", "dead magnetometer");
}

/* Resting tilted, the thesis' level accelerometer calibration would turn the tilt into an
 * "offset": the firmware skips it and says so, and still runs. */
static void test_tilted_rest_skips_accel_offset(void **state)
{
    (void)state;
    qahrs_sim_config_t c;
    g_rate = 59.5;
    qahrs_sim_default_config(&c, QAHRS_SIM_STATIC, RATE, 22.0); /* default q0: tilted */
    sensor_errors(&c);
    size_t n;
    qahrs_sim_sample_t *traj = gen_samples(&c, &n);
    vlsm9ds1_t *v = open_fw(g_elf, NULL);
    assert_non_null(v);
    vlsm9ds1_set_trajectory(v, traj, n, RATE);
    const char *line = expect_line(v, "# accel offset not calibrated", 0, 20.0, 1000);
    const char *eol = strchr(line, '\r');
    printf("  %.*s\n", eol ? (int)(eol - line) : 80, line);
    assert_non_null(run_until_line(v, "# running", 0, 21.0));
    vlsm9ds1_close(v);
    free(traj);
}

/* ---- motion during calibration ---- */

static void expect_motion_detected(double ax, double ay, double az, double dps, const char *what)
{
    qahrs_sim_config_t c;
    qahrs_sim_default_config(&c, QAHRS_SIM_CONST_RATE, RATE, 12.0);
    sensor_errors(&c);
    c.rate_dps = dps;
    c.axis[0] = ax;
    c.axis[1] = ay;
    c.axis[2] = az;
    c.q0 = (qahrs_sim_quat_t){1, 0, 0, 0}; /* level: the z axis is vertical */
    size_t n;
    qahrs_sim_sample_t *traj = gen_samples(&c, &n);
    vlsm9ds1_t *v = open_fw(g_elf, NULL);
    assert_non_null(v);
    vlsm9ds1_set_trajectory(v, traj, n, RATE);
    const char *line = expect_line(v, "# calibration FAILED: motion detected", 0, 10.0, 1000);
    const char *u = vlsm9ds1_uart(v, NULL);
    const char *eol = strchr(line, '\r');
    printf("  %s, t = %.2f s: %.*s\n", what, vlsm9ds1_time(v), eol ? (int)(eol - line) : 80, line);
    assert_null(strstr(u, "# running"));
    assert_null(strstr(u, "calibration done"));
    vlsm9ds1_close(v);
    free(traj);
}

static void test_motion_during_calibration_detected(void **state)
{
    (void)state;
    /* a slow tilting turn (the accelerometer sees it) and a slow turn about the vertical axis at
     * a constant rate (gyro and accelerometer are constant: only the magnetometer sees it) */
    expect_motion_detected(1.0, 0.4, 0.0, 8.0, "slow tilt");
    expect_motion_detected(0.0, 0.0, 1.0, 5.0, "constant-rate turn about the vertical");
}

/* Run `elf` on `traj` with quaternion and Euler output; return the UART text (malloc'ed). */
static char *run_capture(const char *elf, const qahrs_sim_sample_t *traj, size_t n, double t_end)
{
    vlsm9ds1_options_t o;
    vlsm9ds1_default_options(&o);
    o.mag_sync = 1; /* inputs must not depend on the builds' different timing */
    vlsm9ds1_t *v = open_fw(elf, &o);
    assert_non_null(v);
    vlsm9ds1_set_trajectory(v, traj, n, RATE);
    vlsm9ds1_send(v, "out aq\n");
    assert_int_equal(vlsm9ds1_run(v, t_end), 0);
    size_t len;
    const char *u = vlsm9ds1_uart(v, &len);
    char *copy = malloc(len + 1);
    assert_non_null(copy);
    memcpy(copy, u, len + 1);
    vlsm9ds1_close(v);
    return copy;
}

/* Fixed-point code must give the same bits whatever the optimisation level: the -O2 and -Os
 * builds (known avr-gcc 5.4 trouble spot) must print identical A/Q lines for every sample both
 * printed. The two builds print at slightly different samples (different speed), hence "both".
 * The same check compares the calibration build (thesis_magcal.elf: the portable C primitives
 * instead of the AVR kernels, -fno-inline, LTO) with thesis.elf. */
static void test_o2_and_os_builds_print_identical_attitudes(void **state)
{
    (void)state;
    if (!g_elf_other) {
        if (g_other_too_big) {
            printf("SKIP: the -O2 build does not fit the part: no -O2 vs -Os comparison\n");
            g_skipped++;
        }
        skip();
    }
    g_rate = 59.5;
    size_t n;
    qahrs_sim_sample_t *traj = make_traj(QAHRS_SIM_MULTI_AXIS, 22.0, 12.0, &n);
    char *a = run_capture(g_elf, traj, n, 33.5);
    char *b = run_capture(g_elf_other, traj, n, 33.5);
    long common = 0, differ = 0;
    /* every "A n ..." / "Q n ..." line of build a, looked up by its first two fields in b */
    for (const char *p = a; (p = strchr(p, '\n')) != NULL;) {
        p++;
        if ((p[0] != 'A' && p[0] != 'Q') || p[1] != ' ') {
            continue;
        }
        const char *eol = strchr(p, '\r');
        const char *sp2 = strchr(p + 2, ' ');
        if (!eol || !sp2 || sp2 > eol) {
            continue;
        }
        char key[40];
        snprintf(key, sizeof key, "\n%.*s ", (int)(sp2 - p), p); /* "\nA 1016 " */
        const char *q = strstr(b, key);
        if (!q) {
            continue;
        }
        q++;
        const char *qe = strchr(q, '\r');
        common++;
        if (!qe || qe - q != eol - p || memcmp(p, q, (size_t)(eol - p)) != 0) {
            if (differ++ < 3) {
                printf("  differs: '%.*s' vs '%.*s'\n", (int)(eol - p), p, qe ? (int)(qe - q) : 0,
                       q);
            }
        }
    }
    printf("  %ld A/Q lines printed by both builds for the same sample, %ld differ\n", common,
           differ);
    assert_true(common >= 50);
    assert_int_equal(differ, 0);
    free(a);
    free(b);
    free(traj);
}

/* ---- magnetometer calibration mode (thesis_magcal.elf, issue 7) ---- */

/* An iron distortion unlike app_config.h's (which the firmware uses until it has calibrated):
 * symmetric soft iron with 8-15 % scale and coupling, hard iron of about the field's size. */
static void other_iron(qahrs_sim_config_t *c)
{
    sensor_errors(c);
    hc_other_iron(c); /* heading_check.c: shared with test_magcal_loop_rates */
}

/* Tilt of the sensor's z axis from the earth's up, degrees. */
static double tilt_deg(qahrs_sim_quat_t q)
{
    double c = 1.0 - 2.0 * (q.x * q.x + q.y * q.y);
    return acos(c > 1.0 ? 1.0 : c < -1.0 ? -1.0 : c) / DEG;
}

/* still (gyro calibration, level), a by-hand calibration session (+-45 deg tilt), then turns
 * through all headings at up to 30 deg of tilt (where the heading is checked), each segment
 * starting where the previous one ends. The tilt of a HAND_ROTATION segment is relative to its
 * start attitude (qahrs_sim.h): the session therefore lasts at least t_hand s and ends at its
 * least tilted sample of the next 4 s (the tilt swings through 0 every 2-3 s; < 1 deg there), so
 * that the turns that follow stay within ~30 deg of level. (Ending it at t_hand exactly, as
 * before 2026-12-21, started them up to 45 deg tilted: the checked heading then covered 10-70 deg
 * of tilt, beyond the session's own +-45 deg.) */
static qahrs_sim_sample_t *make_magcal_traj(double t_still, double t_hand, double t_move,
                                            size_t *n_hand_end, size_t *n_out)
{
    const qahrs_sim_scenario_t kind[3] = {QAHRS_SIM_STATIC, QAHRS_SIM_HAND_ROTATION,
                                          QAHRS_SIM_HAND_ROTATION};
    const double len[3] = {t_still, t_hand, t_move};
    qahrs_sim_sample_t *all = NULL;
    size_t n = 0;
    qahrs_sim_quat_t q = {1, 0, 0, 0};
    for (int k = 0; k < 3; k++) {
        qahrs_sim_config_t c;
        if (len[k] <= 0.0) { /* segment left out */
            if (k == 1) {
                *n_hand_end = n;
            }
            continue;
        }
        qahrs_sim_default_config(&c, kind[k], RATE, len[k] + (k == 1 ? 4.0 : 0.0));
        other_iron(&c);
        c.seed = 31u + (uint32_t)k;
        c.q0 = q;
        if (k == 2) {
            c.tilt_deg = 30.0;
        }
        size_t m = qahrs_sim_count(&c);
        all = realloc(all, (n + m) * sizeof *all);
        assert_non_null(all);
        assert_int_equal(qahrs_sim_generate(&c, all + n, m), (long)m);
        if (k == 1) { /* end the session at its least tilted sample after t_hand */
            size_t best = (size_t)(len[1] * RATE);
            for (size_t i = best; i < m; i++) {
                if (tilt_deg(all[n + i].q) < tilt_deg(all[n + best].q)) {
                    best = i;
                }
            }
            m = best + 1;
            assert_true(tilt_deg(all[n + best].q) < 1.0);
        }
        for (size_t i = 0; i < m; i++) {
            all[n + i].t = (double)(n + i) / RATE;
        }
        n += m;
        q = all[n - 1].q;
        if (k == 1) {
            *n_hand_end = n;
        }
    }
    *n_out = n;
    return all;
}

/* Heading RMS (deg) of the device's calibration m = S (raw - h) against the true distortion
 * (heading_check.c) at level and 30 deg tilts, where the heading is checked. */
static double cal_heading_rms(const qahrs_sim_config_t *c, const double S[3][3],
                              const double h_counts[3])
{
    return hc_heading_rms(c, S, h_counts, 30.0);
}

static int parse_m_line(const char *u, double S[3][3], double h[3])
{
    const char *p = strstr(u, "M S ");
    if (!p) {
        return -1;
    }
    return sscanf(p, "M S %lf %lf %lf %lf %lf %lf %lf %lf %lf h %lf %lf %lf", &S[0][0], &S[0][1],
                  &S[0][2], &S[1][0], &S[1][1], &S[1][2], &S[2][0], &S[2][1], &S[2][2], &h[0],
                  &h[1], &h[2]) == 12
               ? 0
               : -1;
}

static double wrap180(double a)
{
    while (a > 180.0) {
        a -= 360.0;
    }
    while (a < -180.0) {
        a += 360.0;
    }
    return a;
}

/* Heading error of the printed attitude lines after UART offset `from` whose sample index is at
 * least `first`: the rotation about the earth vertical of the attitude error q_est q^-1 (its twist
 * about z), apart from any tilt error. RMS in deg; *worst, *used as counted; *tilt_max the
 * largest true tilt (deg) at those lines. */
static double printed_heading_rms(const vlsm9ds1_t *v, const qahrs_sim_sample_t *traj, size_t from,
                                  size_t first, double *worst, long *used, double *tilt_max)
{
    const char *u = vlsm9ds1_uart(v, NULL);
    double sum2 = 0;
    *worst = 0;
    *used = 0;
    *tilt_max = 0;
    for (const char *p = u + from; (p = strstr(p, "\nA ")) != NULL;) {
        long k;
        double ro, pi, ya;
        p++;
        if (sscanf(p, "A %ld %lf %lf %lf", &k, &ro, &pi, &ya) != 4) {
            continue;
        }
        long idx = vlsm9ds1_served(v, (size_t)k);
        assert_true(idx >= 0);
        if ((size_t)idx < first) {
            continue;
        }
        const qahrs_sim_quat_t q = traj[idx].q;
        const qahrs_sim_quat_t qi = {q.w, -q.x, -q.y, -q.z};
        const qahrs_sim_quat_t d =
            qahrs_sim_qmul(hc_euler_to_quat(ro * DEG, pi * DEG, ya * DEG), qi);
        double e = fabs(wrap180(2.0 * atan2(d.z, d.w) / DEG));
        sum2 += e * e;
        (*used)++;
        *worst = fmax(*worst, e);
        *tilt_max = fmax(*tilt_max, tilt_deg(q));
    }
    return *used ? sqrt(sum2 / (double)*used) : 99.0;
}

/* ---- the two-image flow on a 328P: calibration firmware, then the attitude firmware ---- */

static const char *g_record_fw; /* port/avr/examples/calibrate's calibrate.elf, or NULL */
static uint8_t g_record[QAHRS_MAGCAL_RECORD_BYTES];
static int g_have_record;

/* The calibration firmware's own session on the virtual LSM9DS1 (its magnetometer at 80 Hz):
 * "cal", 120 s of by-hand rotation (+-45 deg tilt) with other_iron()'s distortion, "end"; the
 * record it leaves in EEPROM (once per run of this program). Without --record-fw the calling
 * test is skipped (cmocka's skip() leaves the test from here). */
static void device_record(void)
{
    if (!g_record_fw) {
        printf("  no --record-fw (the calibration firmware): not run\n");
        skip();
    }
    if (g_have_record) {
        return;
    }
    const double rate = 80.0, t_session = 120.0;
    qahrs_sim_config_t c;
    qahrs_sim_default_config(&c, QAHRS_SIM_HAND_ROTATION, rate, t_session + 4.0);
    other_iron(&c);
    c.seed = 41u;
    size_t n;
    qahrs_sim_sample_t *smp = gen_samples(&c, &n);
    vlsm9ds1_t *v = vlsm9ds1_open(g_record_fw, NULL);
    assert_non_null(v);
    vlsm9ds1_set_trajectory(v, smp, n, rate);
    (void)expect_line(v, "# magcal: ready", 0, 3.0, 1000);
    size_t from;
    vlsm9ds1_uart(v, &from);
    vlsm9ds1_send(v, "cal\n");
    assert_int_equal(vlsm9ds1_run(v, t_session), 0);
    vlsm9ds1_send(v, "end\n");
    const char *res = expect_line(v, "# magcal: result", from, t_session + 2.0, 1500);
    const char *eol = strchr(res, '\r');
    printf("  calibration firmware (%s), %.0f s by hand: %.*s\n", g_record_fw, t_session,
           eol ? (int)(eol - res) : 120, res);
    assert_non_null(strstr(res, "rc=0 ok"));
    assert_non_null(run_until_line(v, "# magcal: stored in EEPROM", from, t_session + 10.0));
    assert_int_equal(vlsm9ds1_eeprom(v, 0, g_record, sizeof g_record, 0), 0);
    vlsm9ds1_close(v);
    free(smp);

    /* the stored calibration against the true distortion (host unpack, double precision) */
    qahrs_magcal_result_t r;
    uint16_t lsb = 0;
    assert_int_equal(qahrs_magcal_record_unpack(g_record, &r, &lsb), 0);
    assert_int_equal(lsb, 140);
    assert_int_equal(r.valid, 1);
    double S[3][3], h[3];
    for (int i = 0; i < 3; i++) {
        h[i] = r.h[i] / 65536.0;
        for (int j = 0; j < 3; j++) {
            S[i][j] = r.s[i][j] / 1073741824.0;
        }
    }
    double rms = cal_heading_rms(&c, S, h);
    printf("  record: heading RMS %.3f deg against the true distortion (level and 30 deg tilts)\n",
           rms);
    assert_true(rms < 1.0);
    g_have_record = 1;
}

/* Boot the attitude firmware (g_elf) at `rate` (boot_cmd selects it when not the default) with
 * `rec` in its EEPROM (NULL: blank) on 22 s at rest and `t_move` s of turns through all headings
 * at up to 30 deg tilt with other_iron()'s distortion; returns the heading RMS of the printed
 * attitude from 3 s into the turns, the boot message in msg. */
static double boot_with_record_at(double rate, const char *boot_cmd, const uint8_t *rec,
                                  double t_move, char *msg, size_t msg_size)
{
    const double t_still = 22.0;
    size_t n, n_hand_end;
    g_rate = rate;
    qahrs_sim_sample_t *traj = make_magcal_traj(t_still, 0.0, t_move, &n_hand_end, &n);
    vlsm9ds1_t *v = open_fw(g_elf, NULL);
    assert_non_null(v);
    vlsm9ds1_set_trajectory(v, traj, n, RATE);
    if (boot_cmd) {
        vlsm9ds1_send(v, boot_cmd); /* read in the firmware's 100 ms boot command window */
    }
    if (rec) {
        assert_int_equal(vlsm9ds1_eeprom(v, 0, (uint8_t *)(uintptr_t)rec,
                                         QAHRS_MAGCAL_RECORD_BYTES, 1),
                         0);
    }
    const char *m = expect_line(v, "# magcal: ", 0, 2.0, 1000);
    const char *eol = strchr(m, '\r');
    snprintf(msg, msg_size, "%.*s", eol ? (int)(eol - m) : 100, m);
    assert_non_null(run_until_line(v, "# running", 0, t_still));
    double S[3][3], h[3];
    if (strstr(msg, "calibration loaded")) {
        /* the calibration in use ("M" line) is the record as the library's unpack reads it on
         * the host (the firmware reads the fields in place), S rounded to Q16.16, h to counts */
        qahrs_magcal_result_t r;
        uint16_t lsb = 0;
        assert_int_equal(qahrs_magcal_record_unpack(rec, &r, &lsb), 0);
        assert_int_equal(parse_m_line(vlsm9ds1_uart(v, NULL), S, h), 0);
        for (int i = 0; i < 3; i++) {
            assert_true(h[i] == floor(r.h[i] / 65536.0 + 0.5));
            for (int j = 0; j < 3; j++) {
                assert_true(fabs(S[i][j] - r.s[i][j] / 1073741824.0) <= 0.5 / 65536.0 + 1e-5);
            }
        }
    } else {
        assert_int_equal(parse_m_line(vlsm9ds1_uart(v, NULL), S, h), -1); /* nothing replaced */
    }
    assert_int_equal(vlsm9ds1_run(v, (double)n / RATE - 0.5), 0);
    double worst, tilt_max;
    long used;
    double rms = printed_heading_rms(v, traj, 0, n_hand_end + (size_t)(3.0 * RATE), &worst, &used,
                                     &tilt_max);
    printf("  %.1f Hz, %s\n    -> heading RMS %.3f deg, max %.3f deg (%ld lines, %.0f s of turns, "
           "tilt <= %.1f deg)\n",
           rate, msg, rms, worst, used, t_move - 3.0, tilt_max);
    assert_true(used > 5.0 * (t_move - 5.0));
    assert_true(tilt_max <= 31.0);
    vlsm9ds1_close(v);
    free(traj);
    return rms;
}

static double boot_with_record(const uint8_t *rec, double t_move, char *msg, size_t msg_size)
{
    return boot_with_record_at(59.5, NULL, rec, t_move, msg, msg_size);
}

/* The record the calibration firmware stored, put into the attitude firmware's EEPROM: loaded at
 * boot, the heading within 1 deg RMS of the truth under a distortion unlike app_config.h's; the
 * same run with a blank EEPROM (app_config.h's calibration) is far worse. */
static void test_record_from_calibration_fw_loaded_heading_within_1deg(void **state)
{
    (void)state;
    device_record();
    char msg[128];
    double rms = boot_with_record(g_record, 30.0, msg, sizeof msg);
    assert_non_null(strstr(msg, "# magcal: calibration loaded from EEPROM"));
    assert_true(rms < 1.0);
    double rms_blank = boot_with_record(NULL, 30.0, msg, sizeof msg);
    assert_non_null(strstr(msg, "(EEPROM blank)"));
    printf("  with the record %.3f deg RMS, with app_config.h's calibration %.3f deg RMS\n", rms,
           rms_blank);
    assert_true(rms_blank > 5.0 && rms_blank > 5.0 * rms);
}

/* The same record loaded by the attitude firmware running at 119 Hz (selected at boot). */
static void test_record_from_calibration_fw_loaded_119hz_heading_within_1deg(void **state)
{
    (void)state;
    device_record();
    char msg[128];
    double rms = boot_with_record_at(119.0, "odr 119\n", g_record, 30.0, msg, sizeof msg);
    assert_non_null(strstr(msg, "# magcal: calibration loaded from EEPROM"));
    assert_true(rms < 1.0);
}

/* The same record with one byte flipped: reported (bad CRC), not used: the heading is the one of
 * app_config.h's calibration (as with a blank EEPROM). */
static void test_record_bad_crc_reported_config_used(void **state)
{
    (void)state;
    device_record();
    uint8_t bad[QAHRS_MAGCAL_RECORD_BYTES];
    memcpy(bad, g_record, sizeof bad);
    bad[30] ^= 0x04u; /* inside S */
    char msg[128];
    double rms = boot_with_record(bad, 30.0, msg, sizeof msg);
    assert_non_null(strstr(msg, "# magcal: no stored calibration (bad CRC"));
    assert_non_null(strstr(msg, "using app_config.h"));
    assert_true(rms > 5.0);
}

static void test_magcal_blank_eeprom_reported_at_boot(void **state)
{
    (void)state;
    size_t n;
    g_rate = 59.5;
    qahrs_sim_sample_t *traj = make_traj(QAHRS_SIM_STATIC, 3.0, 1.0, &n);
    vlsm9ds1_t *v = open_fw(g_elf, NULL);
    assert_non_null(v);
    vlsm9ds1_set_trajectory(v, traj, n, RATE);
    const char *m = expect_line(v, "# magcal: no stored calibration", 0, 2.0, 1000);
    const char *eol = strchr(m, '\r');
    printf("  %.*s\n", eol ? (int)(eol - m) : 80, m);
    assert_non_null(strstr(m, "(EEPROM blank)"));
    vlsm9ds1_close(v);
    free(traj);
}

/* A bad CRC in the stored record: reported at boot, the app_config.h calibration stays. */
static void test_magcal_bad_crc_reported_at_boot(void **state)
{
    (void)state;
    size_t n;
    g_rate = 59.5;
    qahrs_sim_sample_t *traj = make_traj(QAHRS_SIM_STATIC, 3.0, 1.0, &n);
    vlsm9ds1_t *v = open_fw(g_elf, NULL);
    assert_non_null(v);
    vlsm9ds1_set_trajectory(v, traj, n, RATE);
    /* a valid record (identity S, zero h, gate passed) with one payload byte flipped */
    qahrs_magcal_result_t r;
    memset(&r, 0, sizeof r);
    r.s[0][0] = r.s[1][1] = r.s[2][2] = (int32_t)1 << 30;
    r.field_gauss = 1 << 15;
    r.valid = 1;
    uint8_t rec[QAHRS_MAGCAL_RECORD_BYTES];
    assert_int_equal(qahrs_magcal_record_pack(&r, 140, rec), 0);
    rec[20] ^= 0x01u;
    assert_int_equal(vlsm9ds1_eeprom(v, 0, rec, sizeof rec, 1), 0);
    const char *m = expect_line(v, "# magcal: no stored calibration", 0, 2.0, 1000);
    const char *eol = strchr(m, '\r');
    printf("  %.*s\n", eol ? (int)(eol - m) : 80, m);
    assert_non_null(strstr(m, "bad CRC"));
    assert_null(strstr(vlsm9ds1_uart(v, NULL), "M S "));
    vlsm9ds1_close(v);
    free(traj);
}

/* A session ended after 3 s of rotation: the gate rejects it, nothing is stored (the EEPROM
 * stays blank) and the attitude output goes on. */
static void test_magcal_short_session_rejected_not_stored(void **state)
{
    (void)state;
    size_t n, n_hand_end;
    g_rate = 59.5;
    qahrs_sim_sample_t *traj = make_magcal_traj(22.0, 10.0, 5.0, &n_hand_end, &n);
    vlsm9ds1_t *v = open_fw(g_elf, NULL);
    assert_non_null(v);
    vlsm9ds1_set_trajectory(v, traj, n, RATE);
    assert_non_null(run_until_line(v, "# running", 0, 22.0));
    size_t from;
    vlsm9ds1_uart(v, &from);
    vlsm9ds1_send(v, "magcal\n");
    assert_int_equal(vlsm9ds1_run(v, vlsm9ds1_time(v) + 3.0), 0);
    vlsm9ds1_send(v, "magcal end\n");
    const char *res = expect_line(v, "# magcal: result", from, vlsm9ds1_time(v) + 2.0, 1500);
    const char *eol = strchr(res, '\r');
    printf("  3 s of rotation: %.*s\n", eol ? (int)(eol - res) : 120, res);
    assert_null(strstr(res, " ok"));
    assert_non_null(run_until_line(v, "# magcal: not stored", from, vlsm9ds1_time(v) + 1.0));
    uint8_t rec[QAHRS_MAGCAL_RECORD_BYTES];
    assert_int_equal(vlsm9ds1_eeprom(v, 0, rec, sizeof rec, 0), 0);
    for (size_t i = 0; i < sizeof rec; i++) {
        assert_int_equal(rec[i], 0xFF); /* still blank */
    }
    size_t from2;
    vlsm9ds1_uart(v, &from2);
    assert_non_null(run_until_line(v, "\nA ", from2, vlsm9ds1_time(v) + 1.0));
    vlsm9ds1_close(v);
    free(traj);
}

/* The whole flow at `rate` (boot_cmd selects it when not the default): boot (no record), still
 * calibration, "magcal", 120 s of by-hand rotation with progress lines, "magcal end" (or the
 * session ends by itself at APP_MAGCAL_SAMPLES), the solve on the device, the record in EEPROM;
 * then the device's calibration against the true distortion, and the heading of the printed
 * attitude while the board turns through all headings at up to 30 deg of tilt (checked), against
 * the truth (both within 1 deg RMS); then "reboot": the record is loaded at boot.
 * Measured 2026-12-21 (thesis_magcal.elf): 59.5 Hz: 14 progress lines, calibration 0.285 deg
 * RMS (0.647 at 60 deg tilts, not checked), printed heading 0.576 deg RMS (max 1.362), peak load
 * 48.1 %; 119 Hz: 15 progress lines (ends by itself at 1500 samples), calibration 0.539 deg
 * (1.272 at 60 deg), printed heading 0.530 deg RMS (max 1.305), peak load 82.9 %. Until
 * 2026-12-21 the turns started where the session ended (up to 45 deg tilted: 10-70 deg of tilt)
 * and the 119 Hz run printed 1.412 deg RMS: the calibration's own error at those tilts, not the
 * rate (test_magcal_loop_rates: the same quality at every loop rate). */
static void magcal_session_flow(double rate, const char *boot_cmd)
{
    const double t_still = 22.0, t_hand = 120.0, t_move = 40.0;
    size_t n, n_hand_end;
    g_rate = rate;
    qahrs_sim_sample_t *traj = make_magcal_traj(t_still, t_hand, t_move, &n_hand_end, &n);
    vlsm9ds1_t *v = open_fw(g_elf, NULL);
    assert_non_null(v);
    vlsm9ds1_set_trajectory(v, traj, n, RATE);
    if (boot_cmd) {
        vlsm9ds1_send(v, boot_cmd); /* read in the firmware's 100 ms boot command window */
    }
    assert_non_null(run_until_line(v, "# running", 0, t_still));
    size_t from;
    vlsm9ds1_uart(v, &from);
    vlsm9ds1_send(v, "magcal\n");
    assert_non_null(run_until_line(v, "# magcal: calibration mode", from, t_still + 1.0));
    double t_start = vlsm9ds1_time(v);
    /* rotate until the end of the hand segment (the session may end by itself before) */
    assert_int_equal(vlsm9ds1_run(v, (double)n_hand_end / RATE - 0.5), 0);
    const char *u = vlsm9ds1_uart(v, NULL);
    size_t progress = count(u + from, "# magcal: progress n=");
    if (!strstr(u + from, "# magcal: solving")) {
        vlsm9ds1_send(v, "magcal end\n");
    }
    const char *res =
        expect_line(v, "# magcal: result", from, (double)n_hand_end / RATE + 2.0, 2000);
    const char *eol = strchr(res, '\r');
    printf("  session from t = %.1f s: %zu progress lines; %.*s\n", t_start, progress,
           eol ? (int)(eol - res) : 120, res);
    assert_true(progress >= 5);
    assert_non_null(strstr(res, " ok"));
    {
        /* the loop's peak load while the session samples (offer/finish on every tick) */
        const char *end = strstr(u + from, "# magcal: solving");
        double peak = -1.0;
        for (const char *q = u + from; (q = strstr(q, "\nS t=")) != NULL && (!end || q < end);
             q++) {
            const char *l = strstr(q, " load=");
            if (l) {
                peak = fmax(peak, strtod(l + 6, NULL));
            }
        }
        printf("  loop load during the session at %.1f Hz: peak %.1f %% of the period\n", RATE,
               peak);
        assert_true(peak > 0.0 && peak < 100.0); /* an overrun reads 100 % */
    }
    assert_non_null(run_until_line(v, "# magcal: stored in EEPROM", from, vlsm9ds1_time(v) + 1.0));

    /* the stack peak now includes the solve (its work area is on the stack) */
    {
        size_t f2;
        vlsm9ds1_uart(v, &f2);
        vlsm9ds1_send(v, "stat\n");
        const char *st = run_until_line(v, "S t=", f2, vlsm9ds1_time(v) + 1.0);
        assert_non_null(st);
        long stack = strtol(strstr(st, "stack=") + 6, NULL, 10);
        long region = strtol(strchr(strstr(st, "stack="), '/') + 1, NULL, 10);
        printf("  peak stack after the solve %ld B of the %ld B above .data/.bss (static RAM "
               "%ld B): %ld B of the 2048 never touched\n",
               stack, region, 2048 - region, region - stack);
        assert_true(stack > 0 && stack + 256 < region); /* at least 256 B never touched */
    }

    /* the device's calibration against the true distortion */
    double S[3][3], h[3];
    u = vlsm9ds1_uart(v, NULL);
    assert_int_equal(parse_m_line(u + from, S, h), 0);
    qahrs_sim_config_t c;
    qahrs_sim_default_config(&c, QAHRS_SIM_STATIC, RATE, 1.0);
    other_iron(&c);
    double rms_cal = cal_heading_rms(&c, S, h);
    printf("  device calibration vs true distortion: heading RMS %.3f deg (level and 30 deg "
           "tilts, all headings; at 60 deg tilts, beyond the session's +-45 deg and not checked: "
           "%.3f deg)\n",
           rms_cal, hc_heading_rms(&c, S, h, 60.0));
    assert_true(rms_cal < 1.0);

    /* the record in EEPROM, read back and checked on the host */
    uint8_t rec[QAHRS_MAGCAL_RECORD_BYTES];
    qahrs_magcal_result_t r;
    uint16_t lsb = 0;
    assert_int_equal(vlsm9ds1_eeprom(v, 0, rec, sizeof rec, 0), 0);
    assert_int_equal(qahrs_magcal_record_unpack(rec, &r, &lsb), 0);
    assert_int_equal(lsb, 140);
    assert_int_equal(r.valid, 1);
    for (int i = 0; i < 3; i++) {
        assert_true(fabs(r.h[i] / 65536.0 - h[i]) <= 0.5);
        for (int j = 0; j < 3; j++) {
            assert_true(fabs(r.s[i][j] / 1073741824.0 - S[i][j]) < 2e-5);
        }
    }

    /* the printed heading during the motion that follows, after 10 s of convergence */
    assert_int_equal(vlsm9ds1_run(v, (double)n / RATE - 0.5), 0);
    double worst, tilt_max;
    long used;
    double rms_head = printed_heading_rms(v, traj, from, n_hand_end + (size_t)(10.0 * RATE), &worst,
                                          &used, &tilt_max);
    printf("  heading of the printed attitude at %.1f Hz during %ld s of turns (all headings, tilt "
           "<= %.1f deg) after the session (twist about the vertical of the attitude error): RMS "
           "%.3f deg, max %.3f deg (%ld lines)\n",
           RATE, (long)(t_move - 10.0), tilt_max, rms_head, worst, used);
    assert_true(used > 5.0 * (t_move - 12.0));
    assert_true(tilt_max <= 31.0); /* the turns start level (make_magcal_traj) */
    assert_true(rms_head < 1.0);

    /* reboot: the stored record is loaded at boot */
    vlsm9ds1_uart(v, &from);
    vlsm9ds1_send(v, "reboot\n");
    (void)expect_line(v, "# magcal: calibration loaded from EEPROM", from, vlsm9ds1_time(v) + 4.0,
                      1500);
    double S2[3][3], h2[3];
    assert_non_null(run_until_line(v, "M S ", from, vlsm9ds1_time(v) + 1.0));
    assert_int_equal(parse_m_line(vlsm9ds1_uart(v, NULL) + from, S2, h2), 0);
    printf("  after the reboot: record loaded, S and h as stored\n");
    assert_memory_equal(S, S2, sizeof S);
    assert_memory_equal(h, h2, sizeof h);
    vlsm9ds1_close(v);
    free(traj);
}

static void test_magcal_session_stored_loaded_heading_within_1deg(void **state)
{
    (void)state;
    magcal_session_flow(59.5, NULL);
}

/* The same flow at 119 Hz (selected at boot). */
static void test_magcal_session_119hz_stored_loaded_heading_within_1deg(void **state)
{
    (void)state;
    magcal_session_flow(119.0, "odr 119\n");
}

/* Bytes of flash an ELF occupies (loadable segments below the data space at 0x800000). */
static long flash_bytes(const char *path)
{
    long total = -1;
    int fd = open(path, O_RDONLY);
    if (fd < 0 || elf_version(EV_CURRENT) == EV_NONE) {
        if (fd >= 0) {
            close(fd);
        }
        return -1;
    }
    Elf *e = elf_begin(fd, ELF_C_READ, NULL);
    size_t n = 0;
    if (e && elf_getphdrnum(e, &n) == 0) {
        total = 0;
        for (size_t i = 0; i < n; i++) {
            GElf_Phdr ph;
            if (gelf_getphdr(e, (int)i, &ph) && ph.p_type == PT_LOAD) {
                /* .text at 0, .data loaded from flash (LMA) but placed at 0x800100 */
                total += (long)ph.p_filesz;
            }
        }
    }
    if (e) {
        elf_end(e);
    }
    close(fd);
    return total;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: %s [--skip-if-too-big] [--magcal] [--record-fw calibrate.elf] "
                "thesis.elf [thesis_o2.elf]\n",
                argv[0]);
        return 2;
    }
    int skip_if_too_big = 0, magcal = 0;
    if (argc > 2 && strcmp(argv[1], "--skip-if-too-big") == 0) {
        skip_if_too_big = 1;
        argv++;
        argc--;
    }
    if (argc > 2 && strcmp(argv[1], "--magcal") == 0) {
        magcal = 1; /* the firmware has the calibration mode (APP_MAGCAL=1): its tests too */
        argv++;
        argc--;
    }
    if (argc > 3 && strcmp(argv[1], "--record-fw") == 0) {
        g_record_fw = argv[2]; /* the calibration firmware: the two-image flow */
        argv += 2;
        argc -= 2;
    }
    g_elf = argv[1];
    g_elf_other = argc > 2 ? argv[2] : NULL;
    long fl = flash_bytes(g_elf);
    printf("firmware %s: %ld bytes of flash\n", g_elf, fl);
    if (fl > 32768) {
        /* larger than the ATmega328P: it cannot run on the part */
        if (!skip_if_too_big) {
            printf("%s: larger than the part's 32768 B of flash: FAILED\n", g_elf);
            return 1;
        }
        /* a variant that does not fit yet: its functions are still tested, on a simulated part
         * with 64 KB of flash; a pass is reported as skipped (exit 77), a failure fails */
        printf("%s: larger than the part's 32768 B of flash: run on a simulated part with 64 KB "
               "of flash (functional test only; exit 77 if it passes)\n",
               g_elf);
        g_flash_bytes = 65536u;
        g_skipped++;
    }
    if (g_elf_other && flash_bytes(g_elf_other) > 32768) {
        printf("%s is larger than 32768 B: the build comparison is skipped (exit 77 at the end)\n",
               g_elf_other);
        g_elf_other = NULL;
        g_other_too_big = 1;
    }
    FILE *f = fopen(g_elf, "rb");
    if (!f) {
        fprintf(stderr, "firmware ELF '%s' not found (nested AVR build missing?)\n", g_elf);
        return 1;
    }
    fclose(f);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_absent_sensor_reported_no_hang),
        cmocka_unit_test(test_wrong_whoami_reported_no_hang),
        cmocka_unit_test(test_motion_during_calibration_detected),
        cmocka_unit_test(test_tilted_rest_skips_accel_offset),
        cmocka_unit_test(test_sensor_oscillator_off_by_1_5_percent),
        cmocka_unit_test(test_attitude_at_119hz_selected_at_boot),
        cmocka_unit_test(test_sensor_lost_while_running_is_reported_and_recovered),
        cmocka_unit_test(test_attitude_within_2deg_of_truth_on_multi_axis_motion),
        cmocka_unit_test(test_overrun_reported_when_loop_cannot_keep_up),
        cmocka_unit_test(test_loop_period_follows_every_odr),
        cmocka_unit_test(test_o2_and_os_builds_print_identical_attitudes),
    };
    /* every build loads the stored record at boot (APP_MAGCAL_LOAD) */
    const struct CMUnitTest record_tests[] = {
        cmocka_unit_test(test_magcal_blank_eeprom_reported_at_boot),
        cmocka_unit_test(test_magcal_bad_crc_reported_at_boot),
        cmocka_unit_test(test_record_from_calibration_fw_loaded_heading_within_1deg),
        cmocka_unit_test(test_record_from_calibration_fw_loaded_119hz_heading_within_1deg),
        cmocka_unit_test(test_record_bad_crc_reported_config_used),
    };
    const struct CMUnitTest magcal_tests[] = {
        cmocka_unit_test(test_magcal_short_session_rejected_not_stored),
        cmocka_unit_test(test_magcal_session_stored_loaded_heading_within_1deg),
        cmocka_unit_test(test_magcal_session_119hz_stored_loaded_heading_within_1deg),
    };
    int failed = 0;
    if (getenv("QAHRS_TEST_FILTER")) { /* e.g. QAHRS_TEST_FILTER='*119hz*': those cases only */
        cmocka_set_test_filter(getenv("QAHRS_TEST_FILTER"));
    }
    if (magcal) {
        failed += cmocka_run_group_tests_name("firmware_sim_magcal", magcal_tests, NULL, NULL);
    }
    failed += cmocka_run_group_tests_name("firmware_sim_record", record_tests, NULL, NULL);
    failed += cmocka_run_group_tests_name("firmware_sim", tests, NULL, NULL);
    if (failed == 0 && g_skipped) {
        printf("%d case(s) skipped: exit 77 (ctest: skipped)\n", g_skipped);
        return 77;
    }
    return failed;
}
