/*
 * The thesis application, done right: ATmega328P + LSM9DS1 over SPI, still calibration of the
 * gyro and (resting level) the accelerometer with a motion check, magnetometer hard/soft-iron
 * correction from app_config.h, fixed-point Madgwick MARG (or, with APP_FILTER = APP_FILTER_THF,
 * the tilt-heading filter of qahrs_thf.h) at the configured ODR on a Timer1 fixed-rate loop,
 * roll/pitch/yaw (optionally quaternion, raw counts, temperature) on the UART. With APP_MAGCAL = 1
 * also the on-device magnetometer calibration mode, its result in EEPROM (app_magcal.h).
 *
 * Nothing hangs: a missing or wrong sensor is reported and retried every second, a sensor lost
 * while running is reported and re-initialised, a tick without a fresh sample is skipped and
 * counted (late= in the status line), a late loop is counted and reported as an overrun and the
 * loop goes on.
 *
 * UART lines (115200 8N1): lines starting with '#' are messages; data lines are
 *   A <n> <roll> <pitch> <yaw>        degrees, ZYX, earth frame NWU
 *   Q <n> <w> <x> <y> <z>             quaternion sensor -> NWU
 *   R <n> <gx> <gy> <gz> <ax> <ay> <az> <mx> <my> <mz>   raw counts (mag in accel/gyro axes)
 *   T <n> <degC>
 *   S t=<ms> n=<n> ovr=<overruns> late=<missing samples> load=<peak % of the period used>
 *     stack=<peak>/<region> temp=<degC>
 * where n counts gyro samples read since reset.
 *
 * Size (avr-gcc 5.4, 2026-12-21; tests/firmware gates flash <= 31,744 B = the Uno's 32,256 less
 * 512 B, and static RAM + measured stack peak <= 1,792 B): see the figures in CMakeLists.txt.
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/pgmspace.h>
#include <stdint.h>

#include <fix16.h>

#include "app.h"
#include "app_cmd.h"
#include "app_config.h"
#if APP_MAGCAL_LOAD
#include "app_magcal.h"
#endif
#include "qahrs/qahrs_bias.h"
#include "qahrs/qahrs_error.h"
#include "qahrs/qahrs_euler.h"
#include "qahrs/qahrs_fixed.h"
#include "qahrs/qahrs_lsm9ds1.h"
#include "qahrs/qahrs_units.h"
#if APP_FILTER == APP_FILTER_THF
#include "qahrs/qahrs_thf.h"
#elif APP_HAVE_MADGWICK
#include "qahrs/qahrs_madgwick.h"
#endif
#include "qahrs_avr.h"

#define OUT_EULER 0x01u
#define OUT_QUAT  0x02u
#define OUT_RAW   0x04u
#define OUT_TEMP  0x08u

/* Magnetometer sensitivity in gauss/LSB for the configured full scale (for the offset
 * registers, which take counts). */
#define MAG_LSB_GAUSS                                                                              \
    (APP_MAG_FS == QAHRS_MAG_FS_4GS    ? 0.00014                                                   \
     : APP_MAG_FS == QAHRS_MAG_FS_8GS  ? 0.00029                                                   \
     : APP_MAG_FS == QAHRS_MAG_FS_12GS ? 0.00043                                                   \
                                       : 0.00058)
#define COUNTS(g) ((int16_t)((g) >= 0 ? (g) / MAG_LSB_GAUSS + 0.5 : (g) / MAG_LSB_GAUSS - 0.5))

/* The magnetometer calibration in use: starts from app_config.h, replaceable at run time
 * (app_set_mag_calibration). */
static int16_t mag_hard_counts[3] = {COUNTS(APP_MAG_HARD_X), COUNTS(APP_MAG_HARD_Y),
                                     COUNTS(APP_MAG_HARD_Z)};
static fix16_t mag_soft[9] = {
    F16(APP_MAG_SOFT_XX), F16(APP_MAG_SOFT_XY), F16(APP_MAG_SOFT_XZ),
    F16(APP_MAG_SOFT_YX), F16(APP_MAG_SOFT_YY), F16(APP_MAG_SOFT_YZ),
    F16(APP_MAG_SOFT_ZX), F16(APP_MAG_SOFT_ZY), F16(APP_MAG_SOFT_ZZ),
};

typedef struct {
    int16_t g[3], a[3], m[3];
} raw_t;

qahrs_lsm9ds1_t app_dev;
static qahrs_lsm9ds1_odr_t odr = APP_ODR;
static uint8_t out_sel = APP_OUT_DEFAULT;
static uint8_t want_cal;
static uint8_t mag_sw_offset;   /* 1: hard iron subtracted in software (offset registers 0) */
static const int16_t zero3[3] = {0, 0, 0};
static uint8_t sensor_ready;    /* the sensor is configured and the loop timer runs */
static uint32_t nsamples;       /* gyro samples read since reset (printed as n) */
static uint16_t late;           /* ticks skipped: no fresh sample in time */
static uint16_t stale_run;      /* consecutive ticks without a fresh sample */
static uint32_t sensor_period;  /* measured CPU cycles per sensor sample (0: use the nominal) */
static qahrs_vec3_t gyro_bias;  /* rad/s */
static qahrs_vec3_t accel_bias; /* g */
static raw_t last_raw;
#if APP_FILTER == APP_FILTER_THF
static qahrs_thf_t filt;
#define HAVE_FILTER 1
#elif APP_HAVE_MADGWICK
static qahrs_madgwick_t filt;
#define HAVE_FILTER 1
#else
#define HAVE_FILTER 0
#endif

static void puts_P(const char *s)
{
    qahrs_avr_uart_puts_P(s);
}

static void sp(void)
{
    qahrs_avr_uart_putc(' ');
}

static void nl(void)
{
    puts_P(PSTR("\r\n"));
}

/* " <v>" with `dec` decimals, for each of n values */
static void sp_q16s(const fix16_t *v, uint8_t n, uint8_t dec)
{
    while (n--) {
        sp();
        qahrs_avr_uart_put_q16(*v++, dec);
    }
}

static void sp_q16(fix16_t v, uint8_t dec)
{
    sp_q16s(&v, 1, dec);
}

/* a label (flash) and a decimal integer */
static void say_i32(const char *label, int32_t v)
{
    puts_P(label);
    qahrs_avr_uart_put_i32(v);
}

static uint32_t now_ms(void)
{
    return qahrs_avr_tick_ms(0);
}

/* 1 (and *last = t) when `period` ms have passed since *last */
static uint8_t due(uint32_t *last, uint32_t t, uint16_t period)
{
    if ((uint32_t)(t - *last) < period) {
        return 0;
    }
    *last = t;
    return 1;
}

static void print_err(int err)
{
    say_i32(PSTR(" (error "), err);
    puts_P(PSTR(")"));
}

/* ---- sensor ---- */

static void measure_odr(void);

/*
 * One sample per loop tick. The loop timer and the sensor run on different oscillators (the
 * LSM9DS1's ODR is not exact), so the sample of a tick may come a little before or after it:
 * wait for fresh gyro and accel data for at most a quarter of the period, then give up on this
 * tick (QAHRS_ERR_TIMEOUT, counted in `late`) instead of eating the next tick's time. A slow
 * sensor thus costs a skipped tick now and then, never an overrun.
 */
static int read_raw(raw_t *r)
{
    const uint8_t ready = QAHRS_LSM9DS1_STATUS_GDA | QAHRS_LSM9DS1_STATUS_XLDA;
    const uint16_t limit = qahrs_avr_loop_top() / 4u;
    uint8_t st;
    int err;
    for (;;) {
        err = qahrs_lsm9ds1_status_ag(&app_dev, &st);
        if (err != QAHRS_OK) {
            return err;
        }
        if ((st & ready) == ready) {
            break;
        }
        if (qahrs_avr_loop_elapsed_counts() > limit) {
            late++;
            stale_run++;
            return QAHRS_ERR_TIMEOUT;
        }
    }
    stale_run = 0;
    err = qahrs_lsm9ds1_read_gyro_raw(&app_dev, r->g);
    if (err == QAHRS_OK) {
        nsamples++;
        err = qahrs_lsm9ds1_read_accel_raw(&app_dev, r->a);
    }
    if (err == QAHRS_OK) {
        err = qahrs_lsm9ds1_read_mag_raw(&app_dev, r->m);
    }
    return err;
}

/* A whole second of ticks without data: the sensor stopped (reset by a glitch, say). */
static uint8_t no_data_for_1s(void)
{
    return stale_run >= qahrs_lsm9ds1_odr_tenths_hz(odr) / 10u;
}

static void sensor_config(qahrs_lsm9ds1_config_t *c)
{
    *c = qahrs_lsm9ds1_default_config;
    c->odr = odr;
    c->gyro_fs = APP_GYRO_FS;
    c->accel_fs = APP_ACCEL_FS;
    c->mag_fs = APP_MAG_FS;
    c->mag_odr = APP_MAG_ODR;
    c->timeout_ms = APP_SENSOR_TIMEOUT_MS;
}

static void report_init_error(int err)
{
    static const char m_absent_ag[] PROGMEM =
        "LSM9DS1 not found: accel/gyro WHO_AM_I reads 0x";
    static const char t_absent_ag[] PROGMEM =
        " (expected 0x68). Check power, SPI wiring and CS_A/G on D10";
    static const char m_absent_m[] PROGMEM =
        "LSM9DS1 magnetometer not answering: WHO_AM_I_M reads 0x";
    static const char t_absent_m[] PROGMEM = " (expected 0x3D). Check CS_M on D9 and SDO_M";
    static const char m_wrong_ag[] PROGMEM = "wrong sensor: accel/gyro WHO_AM_I is 0x";
    static const char t_wrong_ag[] PROGMEM = ", an LSM9DS1 reads 0x68";
    static const char m_wrong_m[] PROGMEM = "wrong sensor: magnetometer WHO_AM_I is 0x";
    static const char t_wrong_m[] PROGMEM = ", an LSM9DS1 reads 0x3D";
    const char *msg = PSTR("LSM9DS1 initialisation failed"), *tail = 0;
    uint8_t id = app_dev.whoami_ag;
    switch (err) {
    case QAHRS_ERR_ABSENT_AG:
        msg = m_absent_ag;
        tail = t_absent_ag;
        break;
    case QAHRS_ERR_ABSENT_M:
        msg = m_absent_m;
        tail = t_absent_m;
        id = app_dev.whoami_m;
        break;
    case QAHRS_ERR_WHOAMI_AG:
        msg = m_wrong_ag;
        tail = t_wrong_ag;
        break;
    case QAHRS_ERR_WHOAMI_M:
        msg = m_wrong_m;
        tail = t_wrong_m;
        id = app_dev.whoami_m;
        break;
    default:
        break;
    }
    puts_P(PSTR("# ERROR: "));
    puts_P(msg);
    if (tail) {
        qahrs_avr_uart_put_hex8(id);
        puts_P(tail);
    }
    print_err(err);
    puts_P(PSTR(". Retrying in 1 s.\r\n"));
}

static void wait_ms_polling(uint16_t ms)
{
    uint32_t t0 = now_ms();
    while ((uint32_t)(now_ms() - t0) < ms) {
        qahrs_avr_wdt_kick();
        app_cmd_poll();
    }
}

static void sensor_start(void)
{
    qahrs_lsm9ds1_config_t c;
    int err;
    for (;;) {
        sensor_config(&c);
        err = qahrs_lsm9ds1_init(&app_dev, &qahrs_avr_hal, &c);
        if (err == QAHRS_OK) {
            err = qahrs_lsm9ds1_set_mag_offset(&app_dev, mag_sw_offset ? zero3 : mag_hard_counts);
        }
        if (err == QAHRS_OK) {
            break;
        }
        report_init_error(err);
        wait_ms_polling(1000);
    }
    sensor_ready = 1;
    puts_P(PSTR("# LSM9DS1 found (WHO_AM_I 0x68 / 0x3D), configured\r\n"));
    measure_odr();
}

static const char no_data_1s[] PROGMEM = "no sensor data for 1 s";

/* The sensor stopped answering or delivering (the message says so): configure it again
 * (retrying every second). */
static void sensor_restart(void)
{
    puts_P(PSTR("; re-initialising\r\n"));
    stale_run = 0;
    sensor_ready = 0;
    sensor_start();
}

static uint32_t nominal_period(void)
{
    return (uint32_t)F_CPU * 10u / qahrs_lsm9ds1_odr_tenths_hz(odr);
}

/* The sample rate the loop and the filter use: the measured one, else the nominal ODR. */
static fix16_t sample_rate_hz(void)
{
    uint32_t p = sensor_period ? sensor_period : nominal_period();
    return (fix16_t)((((uint64_t)F_CPU << 16) + p / 2u) / p);
}

/*
 * The LSM9DS1's ODR comes from its own oscillator, not from the AVR's crystal. Measure it with
 * Timer0 (64-cycle resolution) over 32 samples at up to 59.5 Hz (0.54 s there), 32 << k samples
 * at 59.5 * 2^k Hz (0.54 s at every faster rate), so that the loop timer and the filter's dt follow
 * the real rate. Each end of the measurement is late by up to one status read (16 bits at the
 * 125 kHz SPI clock: 2,048 cycles), at most 0.05 % of the 0.54 s; 32 samples only would give up
 * to 0.8 % at 952 Hz (0.4 % seen in the simulation), beyond the 0.25 % within which the nominal
 * rate is kept. The accelerometer's XLDA bit paces it (the gyro's data stays for the loop).
 */
static void measure_odr(void)
{
    static const char nominal_tail[] PROGMEM = ": using the nominal rate\r\n";
    const uint32_t nominal = nominal_period();
    const uint8_t k = odr > QAHRS_LSM9DS1_ODR_59_5 ? (uint8_t)(odr - QAHRS_LSM9DS1_ODR_59_5) : 0u;
    const uint16_t periods = (uint16_t)(32u << k);
    uint32_t t0 = 0, t = 0, p;
    int16_t a[3];
    uint16_t n;
    sensor_period = 0;
    for (n = 0; n <= periods; n++) {
        qahrs_avr_wdt_kick();
        if (qahrs_lsm9ds1_read_accel_raw(&app_dev, a) != QAHRS_OK ||
            qahrs_lsm9ds1_wait_ag(&app_dev, QAHRS_LSM9DS1_STATUS_XLDA) != QAHRS_OK) {
            puts_P(PSTR("# sensor ODR not measured (no data)"));
            puts_P(nominal_tail);
            return;
        }
        t = qahrs_avr_time_64cyc();
        if (n == 0u) {
            t0 = t;
        }
    }
    p = ((t - t0) * 2u) >> k; /* (32 << k) periods of 64-cycle units */
    if (p < nominal - nominal / 20u || p > nominal + nominal / 20u) {
        puts_P(PSTR("# sensor ODR measured more than 5 % off"));
        puts_P(nominal_tail);
        return;
    }
    /* within 0.25 % (several times the measurement jitter) the nominal rate is kept: results then
     * do not depend on the jitter, and builds of different speed compute the same bits */
    if (p >= nominal - nominal / 400u && p <= nominal + nominal / 400u) {
        p = nominal;
    }
    sensor_period = p;
    puts_P(PSTR("# sensor ODR measured"));
    sp_q16(sample_rate_hz(), 3);
    puts_P(PSTR(" Hz (nominal "));
    qahrs_avr_uart_put_q16(qahrs_lsm9ds1_odr_hz(odr), 1);
    puts_P(PSTR("): loop and filter follow it\r\n"));
}

/* Start the fixed-rate loop right after a fresh sample, so that each tick finds data ready. */
static void loop_sync(void)
{
    int16_t a[3];
    (void)qahrs_lsm9ds1_read_accel_raw(&app_dev, a); /* clear XLDA, then wait for the next one */
    (void)qahrs_lsm9ds1_wait_ag(&app_dev, QAHRS_LSM9DS1_STATUS_XLDA);
    (void)qahrs_avr_loop_start_cycles(sensor_period ? sensor_period : nominal_period());
}

/* ---- still calibration ---- */

static void report_motion(uint8_t sensor, uint8_t axis, const char *what, fix16_t value,
                          fix16_t limit, int16_t at)
{
    static const char n_gyro[] PROGMEM = "gyro ";
    static const char n_accel[] PROGMEM = "accel ";
    static const char n_mag[] PROGMEM = "mag ";
    static const char *const names[3] PROGMEM = {n_gyro, n_accel, n_mag};
    puts_P(PSTR("# calibration FAILED: motion detected ("));
    puts_P((const char *)pgm_read_word(&names[sensor]));
    qahrs_avr_uart_putc((char)('x' + axis));
    sp();
    puts_P(what);
    sp_q16(value, 1);
    puts_P(PSTR(" counts > limit"));
    sp_q16(limit, 1);
    say_i32(PSTR(" after "), at);
    puts_P(PSTR(" samples). Keep the device still; retrying.\r\n"));
}

/* Motion check of one accumulator: standard deviation and peak-to-peak range per axis. */
static int still(const qahrs_bias_acc_t *acc, uint8_t sensor, fix16_t max_std, uint16_t max_range,
                 qahrs_bias_t *b)
{
    const fix16_t *sd = &b->std.x;
    uint8_t k;
    int err = qahrs_bias_finish(acc, 0, b);
    if (err != QAHRS_OK) {
        return err;
    }
    for (k = 0; k < 3; k++) {
        if (sd[k] > max_std) {
            report_motion(sensor, k, PSTR("std"), sd[k], max_std, (int16_t)b->n);
            return QAHRS_ERR_MOTION;
        }
        if (b->range[k] > max_range) {
            uint16_t r = b->range[k] > 32767u ? 32767u : b->range[k];
            report_motion(sensor, k, PSTR("range"), (fix16_t)((int32_t)r * 65536L),
                          (fix16_t)((int32_t)max_range * 65536L), (int16_t)b->n);
            return QAHRS_ERR_MOTION;
        }
    }
    return QAHRS_OK;
}

static int check_still(const qahrs_bias_acc_t acc[3], qahrs_bias_t b[3])
{
    int err = still(&acc[0], 0, F16(APP_CAL_GYRO_STD), APP_CAL_GYRO_SPREAD, &b[0]);
    if (err == QAHRS_OK) {
        err = still(&acc[1], 1, F16(APP_CAL_ACCEL_STD), APP_CAL_ACCEL_SPREAD, &b[1]);
    }
    if (err == QAHRS_OK) {
        err = still(&acc[2], 2, F16(APP_CAL_MAG_STD), APP_CAL_MAG_SPREAD, &b[2]);
    }
    return err;
}

/* The thesis' accelerometer calibration: resting level, the mean minus 1 g on the vertical axis
 * is the zero-g offset. A tilt cannot be told from an offset, so the offset is only taken when
 * the two horizontal axes read within APP_CAL_ACCEL_MAX_LEVEL counts of zero (beyond any LSM9DS1
 * offset: the device must be tilted); otherwise it is skipped with a message. */
static void accel_level_offset(const qahrs_bias_acc_t *acc, qahrs_bias_t *b)
{
    const fix16_t lim = F16(APP_CAL_ACCEL_MAX_LEVEL);
    fix16_t *mean = &b->mean.x;
    uint8_t k, up;
    int err = qahrs_bias_accel_finish(acc, 0, qahrs_units_accel_one_g_counts(APP_ACCEL_FS), b);
    up = (uint8_t)((b->up_axis < 0 ? -b->up_axis : b->up_axis) - 1);
    for (k = 0; err == QAHRS_OK && k < 3; k++) {
        if (k != up && (mean[k] > lim || mean[k] < -lim)) {
            err = QAHRS_ERR_RANGE;
        }
    }
    if (err != QAHRS_OK) {
        puts_P(PSTR("# accel offset not calibrated: the device does not rest level (counts"));
        sp_q16s(mean, 3, 0);
        puts_P(PSTR(")\r\n"));
        return;
    }
    (void)qahrs_units_accel_q16(APP_ACCEL_FS, &b->mean, &accel_bias);
    for (k = 0; k < 3; k++) {
        mean[k] = qahrs_mul_q16((&accel_bias.x)[k], F16(1000));
    }
    puts_P(PSTR("# accel offset (mg)"));
    sp_q16s(mean, 3, 1);
    nl();
}

/* Still calibration with qahrs_bias: gyro bias (and optionally the accelerometer zero-g offset);
 * the magnetometer is accumulated only for the motion check (it sees a constant-rate turn about
 * the vertical that leaves gyro and accelerometer constant). Motion is checked every 16
 * samples, so a moving device is reported at once instead of after the whole window. */
static int calibrate(void)
{
    qahrs_bias_acc_t acc[3];
    qahrs_bias_t b[3];
    raw_t r;
    int16_t i;
    int err;
    puts_P(PSTR("# calibrating gyro"));
    if (APP_CAL_ACCEL_LEVEL) {
        puts_P(PSTR(" and accel (if level)"));
    }
    puts_P(PSTR(": keep the device still ("));
    qahrs_avr_uart_put_i32(APP_CAL_SAMPLES);
    puts_P(PSTR(" samples)\r\n"));
    qahrs_bias_reset(&acc[0]);
    qahrs_bias_reset(&acc[1]);
    qahrs_bias_reset(&acc[2]);
    loop_sync();
    for (i = -APP_CAL_DISCARD; i < APP_CAL_SAMPLES; i++) {
        (void)qahrs_avr_loop_wait();
        err = read_raw(&r);
        app_cmd_poll();
        if (err == QAHRS_ERR_TIMEOUT) {
            if (no_data_for_1s()) {
                puts_P(PSTR("# calibration FAILED: "));
                puts_P(no_data_1s);
                sensor_restart();
                return err;
            }
            i--; /* no fresh sample this tick: take the next one */
            continue;
        }
        if (err != QAHRS_OK) {
            return err;
        }
        if (i < 0) {
            continue;
        }
        (void)qahrs_bias_add(&acc[0], r.g);
        (void)qahrs_bias_add(&acc[1], r.a);
        (void)qahrs_bias_add(&acc[2], r.m);
        if ((i & 15) == 15) {
            err = check_still(acc, b);
            if (err != QAHRS_OK) {
                return err;
            }
        }
    }
    err = check_still(acc, b);
    if (err != QAHRS_OK) {
        return err;
    }
    (void)qahrs_units_gyro_q16(APP_GYRO_FS, &b[0].mean, &gyro_bias);
    accel_bias.x = accel_bias.y = accel_bias.z = 0;
    if (APP_CAL_ACCEL_LEVEL) {
        accel_level_offset(&acc[1], &b[1]);
    }
    {
        fix16_t mrad[3];
        uint8_t k;
        for (k = 0; k < 3; k++) {
            mrad[k] = qahrs_mul_q16((&gyro_bias.x)[k], F16(1000));
        }
        puts_P(PSTR("# calibration done: gyro bias (mrad/s)"));
        sp_q16s(mrad, 3, 2);
    }
    puts_P(PSTR(", gyro noise (counts)"));
    sp_q16s(&b[0].std.x, 3, 1);
    nl();
    return QAHRS_OK;
}

/* ---- filter ---- */

#if APP_FILTER == APP_FILTER_THF
/* (Re)start the THF at the current sample rate: it takes its attitude from the next sample
 * (accelerometer up, field heading), so a rate change costs no convergence time. */
static void filter_start(void)
{
    qahrs_thf_settings_t s = qahrs_thf_default_settings;
    s.sample_rate_hz = sample_rate_hz();
    s.accel_one_g = F16(1);
    s.tau_acc_s = F16(APP_THF_TAU_ACC);
    s.tau_mag_s = F16(APP_THF_TAU_MAG);
    (void)qahrs_thf_init(&filt, &s);
}

/* the sample rate changed (odr command) */
static void filter_rate_changed(void)
{
    filter_start();
}

#define filter_update(g, a, m) qahrs_thf_update(&filt, g, a, m)
#define filter_quat()          qahrs_thf_quat(&filt)
#elif APP_HAVE_MADGWICK
static void filter_settings(fix16_t beta)
{
    qahrs_madgwick_settings_t s;
    s.beta = beta;
    s.sample_rate_hz = sample_rate_hz();
    (void)qahrs_madgwick_set_settings(&filt, &s);
}

/* from the identity with the warm-up gain (fast convergence) */
static void filter_start(void)
{
    qahrs_madgwick_settings_t s;
    s.beta = F16(APP_BETA_WARMUP);
    s.sample_rate_hz = sample_rate_hz();
    (void)qahrs_madgwick_init(&filt, &s);
}

static void filter_rate_changed(void)
{
    filter_settings(F16(APP_BETA));
}

#define filter_update(g, a, m) qahrs_madgwick_update_marg(&filt, g, a, m)
#define filter_quat()          qahrs_madgwick_quat(&filt)
#else
static void filter_start(void)
{
}

static void filter_rate_changed(void)
{
}
#endif

static void to_units(const raw_t *r, qahrs_vec3_t *g, qahrs_vec3_t *a, qahrs_vec3_t *m)
{
    qahrs_vec3_t mg;
    int16_t c[3];
    uint8_t i;
    (void)qahrs_units_gyro(APP_GYRO_FS, r->g, g);
    (void)qahrs_units_accel(APP_ACCEL_FS, r->a, a);
    for (i = 0; i < 3; i++) {
        (&g->x)[i] -= (&gyro_bias.x)[i];
        (&a->x)[i] -= (&accel_bias.x)[i];
        /* hard iron: removed by the sensor's offset registers, or here during a magnetometer
         * calibration session (the registers are 0 then) */
        c[i] = mag_sw_offset ? (int16_t)(r->m[i] - mag_hard_counts[i]) : r->m[i];
    }
    (void)qahrs_units_mag(APP_MAG_FS, c, &mg);
    for (i = 0; i < 3; i++) {
        const fix16_t *row = &mag_soft[3 * i];
        (&m->x)[i] = qahrs_mul_q16(row[0], mg.x) + qahrs_mul_q16(row[1], mg.y) +
                     qahrs_mul_q16(row[2], mg.z);
    }
}

int app_set_mag_calibration(const int16_t hard_counts[3], const fix16_t soft[9])
{
    uint8_t i;
    for (i = 0; i < 9; i++) {
        mag_soft[i] = soft[i];
    }
    for (i = 0; i < 3; i++) {
        mag_hard_counts[i] = hard_counts[i];
    }
    return sensor_ready && !mag_sw_offset ? qahrs_lsm9ds1_set_mag_offset(&app_dev, mag_hard_counts)
                                           : QAHRS_OK;
}

void app_mag_offset_in_software(uint8_t on)
{
    mag_sw_offset = on;
    if (sensor_ready) {
        (void)qahrs_lsm9ds1_set_mag_offset(&app_dev, on ? zero3 : mag_hard_counts);
    }
}

void app_get_mag_calibration(int16_t hard_counts[3], fix16_t soft[9])
{
    uint8_t i;
    for (i = 0; hard_counts != 0 && i < 3; i++) {
        hard_counts[i] = mag_hard_counts[i];
    }
    for (i = 0; soft != 0 && i < 9; i++) {
        soft[i] = mag_soft[i];
    }
}

/* ---- output ---- */

static void print_n(char tag)
{
    qahrs_avr_uart_putc(tag);
    sp();
    qahrs_avr_uart_put_i32((int32_t)nsamples);
}

static void print_temp_value(void)
{
    int16_t t;
    if (qahrs_lsm9ds1_read_temp_raw(&app_dev, &t) == QAHRS_OK) {
        qahrs_avr_uart_put_q16(qahrs_lsm9ds1_temp_to_degc(t), 2);
    } else {
        puts_P(PSTR("?"));
    }
}

static void print_outputs(void)
{
    uint8_t k;
#if HAVE_FILTER
    const qahrs_quat_t *q = filter_quat();
    if (out_sel & OUT_EULER) {
        qahrs_euler_t e;
        qahrs_quat_to_euler_deg(q, &e);
        print_n('A');
        sp_q16s(&e.roll, 3, 2); /* roll, pitch, yaw */
        nl();
    }
    if (out_sel & OUT_QUAT) {
        print_n('Q');
        /* Q2.30 -> Q16.16 for printing, rounded (4 decimals are honest at 2^-16) */
        for (k = 0; k < 4; k++) {
            sp_q16(((&q->w)[k] + 8192) >> 14, 4);
        }
        nl();
    }
#endif
    if (out_sel & OUT_RAW) {
        print_n('R');
        for (k = 0; k < 9; k++) {
            sp();
            qahrs_avr_uart_put_i32(k < 3   ? last_raw.g[k]
                                   : k < 6 ? last_raw.a[k - 3]
                                           : last_raw.m[k - 6]);
        }
        nl();
    }
    if (out_sel & OUT_TEMP) {
        print_n('T');
        sp();
        print_temp_value();
        nl();
    }
}

static void print_status(void)
{
    say_i32(PSTR("S t="), (int32_t)now_ms());
    say_i32(PSTR(" n="), (int32_t)nsamples);
    say_i32(PSTR(" ovr="), qahrs_avr_loop_overruns());
    say_i32(PSTR(" late="), late);
    puts_P(PSTR(" load="));
    qahrs_avr_uart_put_q16((fix16_t)((int32_t)qahrs_avr_loop_load_permille(1) * 65536L / 10), 1);
    qahrs_avr_uart_putc('%');
    say_i32(PSTR(" stack="), qahrs_avr_stack_peak());
    say_i32(PSTR("/"), qahrs_avr_stack_region());
    puts_P(PSTR(" temp="));
    print_temp_value();
    nl();
}

/* ---- commands ---- */

static void cmd_help(const char *args);

static void cmd_odr(const char *args)
{
    int32_t v = app_cmd_parse_tenths(args);
    uint8_t i;
    for (i = QAHRS_LSM9DS1_ODR_14_9; i <= QAHRS_LSM9DS1_ODR_952; i++) {
        if (v == qahrs_lsm9ds1_odr_tenths_hz((qahrs_lsm9ds1_odr_t)i)) {
            break;
        }
    }
    if (i > QAHRS_LSM9DS1_ODR_952) {
        puts_P(PSTR("# odr: use 14.9, 59.5, 119, 238, 476 or 952\r\n"));
        return;
    }
    odr = (qahrs_lsm9ds1_odr_t)i;
    if (!sensor_ready) {
        puts_P(PSTR("# odr "));
        qahrs_avr_uart_put_q16(qahrs_lsm9ds1_odr_hz(odr), 1);
        puts_P(PSTR(" Hz from the start\r\n"));
        return;
    }
    if (qahrs_lsm9ds1_set_odr(&app_dev, odr) != QAHRS_OK) {
        puts_P(PSTR("# odr: sensor write failed\r\n"));
    }
    measure_odr();
    filter_rate_changed();
    loop_sync();
    puts_P(PSTR("# odr "));
    qahrs_avr_uart_put_q16(qahrs_lsm9ds1_odr_hz(odr), 1);
    say_i32(PSTR(" Hz, loop period "), (int32_t)qahrs_avr_loop_period_cycles());
    puts_P(PSTR(" cycles\r\n"));
}

static void cmd_out(const char *args)
{
    uint8_t sel = 0;
    for (; *args != '\0'; args++) {
        sel |= *args == 'a'   ? OUT_EULER
               : *args == 'q' ? OUT_QUAT
               : *args == 'r' ? OUT_RAW
               : *args == 't' ? OUT_TEMP
                              : 0u;
    }
    out_sel = sel;
}

static void cmd_cal(const char *args)
{
    (void)args;
    want_cal = 1;
}

static void cmd_stat(const char *args)
{
    (void)args;
    print_status();
}

static const char name_help[] PROGMEM = "help";
static const char name_odr[] PROGMEM = "odr";
static const char name_out[] PROGMEM = "out";
static const char name_cal[] PROGMEM = "cal";
static const char name_stat[] PROGMEM = "stat";
#if APP_MAGCAL
static const char name_magcal[] PROGMEM = "magcal";
static const char name_reboot[] PROGMEM = "reboot";
#endif

const app_cmd_t app_cmds[] PROGMEM = {
    {name_help, cmd_help},     {name_odr, cmd_odr},          {name_out, cmd_out},
    {name_cal, cmd_cal},       {name_stat, cmd_stat},
#if APP_MAGCAL
    {name_magcal, app_magcal_cmd}, {name_reboot, app_magcal_reboot},
#endif
};
const uint8_t app_ncmds = sizeof(app_cmds) / sizeof(app_cmds[0]);

static void cmd_help(const char *args)
{
    (void)args;
    puts_P(PSTR("# commands: odr <14.9|59.5|119|238|476|952>, out <a|q|r|t...>, cal, stat"));
#if APP_MAGCAL
    puts_P(PSTR(", magcal [end|stop], reboot"));
#endif
    nl();
}

/* ---- main ---- */

int main(void)
{
    uint32_t t_print, t_status, t_ovr_msg, t_id;
    uint16_t ovr_reported = 0;
#if APP_FILTER == APP_FILTER_MADGWICK && APP_HAVE_MADGWICK
    uint16_t warm;
#endif
    qahrs_avr_tick_init();
    qahrs_avr_uart_init(APP_BAUD);
    (void)qahrs_avr_spi_init(APP_SPI_DIV);
#if APP_FILTER == APP_FILTER_THF
    puts_P(PSTR("\r\n# qahrs thesis example: LSM9DS1 + fixed-point tilt-heading filter (THF)\r\n"));
#else
    puts_P(PSTR("\r\n# qahrs thesis example: LSM9DS1 + fixed-point Madgwick MARG\r\n"));
#endif
    if (qahrs_avr_reset_cause() & _BV(WDRF)) {
        puts_P(PSTR("# NOTE: restarted by the watchdog (something blocked for 2 s)\r\n"));
    }
    qahrs_avr_wdt_start(); /* last resort: every wait in this firmware is bounded */
#if !HAVE_FILTER
    puts_P(PSTR("# NOTE: built without the Madgwick filter (qahrs_madgwick.c missing)\r\n"));
#endif
    wait_ms_polling(APP_BOOT_CMD_MS);
    sensor_start();
#if APP_MAGCAL_LOAD
    app_magcal_boot();
#endif
    while (calibrate() != QAHRS_OK) {
        wait_ms_polling(500);
    }
    filter_start();
#if APP_FILTER == APP_FILTER_MADGWICK && APP_HAVE_MADGWICK
    /* warm-up length in samples (not ms: the filter's behaviour must not depend on code speed) */
    warm = (uint16_t)((uint32_t)APP_WARMUP_MS * qahrs_lsm9ds1_odr_tenths_hz(odr) / 10000u);
#endif
    puts_P(PSTR("# running at "));
    qahrs_avr_uart_put_q16(qahrs_lsm9ds1_odr_hz(odr), 1);
    puts_P(PSTR(" Hz\r\n"));
    t_print = t_status = t_ovr_msg = t_id = now_ms();
    loop_sync();
    for (;;) {
        qahrs_vec3_t g, a, m;
        uint32_t t;
        int err;
        (void)qahrs_avr_loop_wait();
        err = read_raw(&last_raw);
        if (err == QAHRS_ERR_TIMEOUT) { /* no fresh sample this tick (counted in late=) */
            if (no_data_for_1s()) {
                puts_P(PSTR("# ERROR: "));
                puts_P(no_data_1s);
                sensor_restart();
                loop_sync();
            }
            app_cmd_poll();
            continue;
        }
        if (err != QAHRS_OK) {
            puts_P(PSTR("# sensor read failed"));
            print_err(err);
            nl();
            continue;
        }
        to_units(&last_raw, &g, &a, &m);
#if HAVE_FILTER
        filter_update(&g, &a, &m);
#endif
#if APP_MAGCAL
        if (app_magcal_tick(last_raw.m)) { /* the solve ran: about 0.3 s without samples */
            loop_sync();
        }
#endif
        t = now_ms();
#if APP_FILTER == APP_FILTER_MADGWICK && APP_HAVE_MADGWICK
        if (warm != 0 && --warm == 0) {
            filter_settings(F16(APP_BETA));
        }
#endif
        if (due(&t_print, t, APP_PRINT_MS)) {
            print_outputs();
        }
        if (qahrs_avr_loop_overruns() != ovr_reported && due(&t_ovr_msg, t, 1000u)) {
            say_i32(PSTR("# overrun: the loop missed "),
                    (int32_t)(qahrs_avr_loop_overruns() - ovr_reported));
            ovr_reported = qahrs_avr_loop_overruns();
            say_i32(PSTR(" tick(s), total "), ovr_reported);
            say_i32(PSTR(" (period "), (int32_t)qahrs_avr_loop_period_cycles());
            puts_P(PSTR(" cycles)\r\n"));
        }
        qahrs_avr_loop_mark_done(); /* end of the sample: read, filter, output queued */
        if (due(&t_status, t, APP_STATUS_MS)) {
            print_status();
        }
        if (due(&t_id, t, APP_ID_CHECK_MS)) {
            /* a sensor that drops off the bus (connector, power) is noticed and re-initialised
             * instead of feeding 0xFF bytes to the filter */
            err = qahrs_lsm9ds1_check_id(&app_dev, &qahrs_avr_hal);
            if (err != QAHRS_OK) {
                puts_P(PSTR("# ERROR: sensor lost"));
                print_err(err);
                sensor_restart();
                loop_sync();
            }
        }
        app_cmd_poll();
        if (want_cal) {
            want_cal = 0;
            while (calibrate() != QAHRS_OK) {
                wait_ms_polling(500);
            }
            loop_sync();
        }
    }
}
