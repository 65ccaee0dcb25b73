/* Bench operations of the tilt-heading filter (qahrs_thf.h): the 9-axis and 6-axis update on the
 * bench trajectory, the update on the paths a plain trajectory does not reach (magnetic
 * disturbance with its candidate test; rest detection with bias block completion), and the first
 * update after init, which also computes the initial attitude (once per start; timed separately
 * as thf_first_update, the other ops run it untimed in their setup). The whole per-sample pipeline
 * with this filter is in ops_fixed_thf_pipeline.c (its own firmware: with the calibration it does
 * not fit in 32 KB next to these ops). */
#include <string.h>

#include "bench.h"
#include "bench_inputs.h"
#include "bench_rest.h"
#include "qahrs/qahrs_thf.h"
#include "qahrs/qahrs_types.h"

static qahrs_thf_t thf;
static qahrs_vec3_t tg, ta, tm;

#define THF_COMPONENTS "qahrs_thf,qahrs_vec,qahrs_mul_avr,@libgcc"

static void load(uint16_t i)
{
    const bench_sample_t *s = bench_sample(i);
    bench_q16_from_raw(s->g, BENCH_K24_GYRO, &tg.x);
    bench_q16_from_raw(s->a, BENCH_K24_ACCEL, &ta.x);
    bench_q16_from_raw(s->m, BENCH_K24_MAG, &tm.x);
}

static void setup_rate(fix16_t rate)
{
    qahrs_thf_settings_t st = qahrs_thf_default_settings;
    st.sample_rate_hz = rate;
    qahrs_thf_init(&thf, &st);
    load(0);
    qahrs_thf_update(&thf, &tg, &ta, &tm); /* start-up (initial attitude), untimed */
}

static void setup(void)
{
    setup_rate(fix16_from_int(BENCH_RATE_HZ));
}

static void marg_run(uint16_t i)
{
    load(i);
    QAHRS_AVRSIM_START();
    qahrs_thf_update(&thf, &tg, &ta, &tm);
    QAHRS_AVRSIM_STOP();
    bench_sink(&thf.q, sizeof thf.q);
}

static void imu_run(uint16_t i)
{
    load(i);
    QAHRS_AVRSIM_START();
    qahrs_thf_update(&thf, &tg, &ta, NULL);
    QAHRS_AVRSIM_STOP();
    bench_sink(&thf.q, sizeof thf.q);
}

/* from vector 32 on, a hard-iron-like offset of about half the field on every axis: the field's
 * norm and dip disagree with the reference, so every update runs the rejection and candidate
 * tests */
static void disturbed_run(uint16_t i)
{
    load(i);
    if (i >= 32) {
        tm.x += fix16_from_int(1) / 4;
        tm.y -= fix16_from_int(1) / 5;
        tm.z += fix16_from_int(1) / 4;
    }
    QAHRS_AVRSIM_START();
    qahrs_thf_update(&thf, &tg, &ta, &tm);
    QAHRS_AVRSIM_STOP();
    bench_sink(&thf.q, sizeof thf.q);
}

/* at 59.5 Hz: rest after 89 samples, a 128-sample bias block completes within the 256 vectors */
static void rest_setup(void)
{
    setup_rate(fix16_from_int(119) / 2);
}

/* a still sensor with noise (bench_rest.h), every vector different */
static void rest_run(uint16_t i)
{
    int16_t g[3], a[3], m[3];
    bench_rest_raw(i, g, a, m);
    bench_q16_from_raw(g, BENCH_K24_GYRO, &tg.x);
    bench_q16_from_raw(a, BENCH_K24_ACCEL, &ta.x);
    bench_q16_from_raw(m, BENCH_K24_MAG, &tm.x);
    QAHRS_AVRSIM_START();
    qahrs_thf_update(&thf, &tg, &ta, &tm);
    QAHRS_AVRSIM_STOP();
    bench_sink(&thf.q, sizeof thf.q);
}

/* the first update after init: initial attitude from the accelerometer and field, then one step */
static void first_run(uint16_t i)
{
    qahrs_thf_settings_t st = qahrs_thf_default_settings;
    st.sample_rate_hz = fix16_from_int(BENCH_RATE_HZ);
    qahrs_thf_init(&thf, &st);
    load(i);
    QAHRS_AVRSIM_START();
    qahrs_thf_update(&thf, &tg, &ta, &tm);
    QAHRS_AVRSIM_STOP();
    bench_sink(&thf.q, sizeof thf.q);
}

void bench_group_fixed_thf(void);
void bench_group_fixed_thf(void)
{
    bench_run_op(PSTR("thf_marg|fixed|" THF_COMPONENTS), setup, marg_run);
    bench_run_op(PSTR("thf_imu|fixed|" THF_COMPONENTS), setup, imu_run);
    bench_run_op(PSTR("thf_marg_disturbed|fixed|" THF_COMPONENTS), setup, disturbed_run);
    bench_run_op(PSTR("thf_marg_rest|fixed|" THF_COMPONENTS), rest_setup, rest_run);
    bench_run_op(PSTR("thf_first_update|fixed|" THF_COMPONENTS), NULL, first_run);
}
