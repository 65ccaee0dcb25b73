/* Bench operations: the whole per-sample pipeline with the tilt-heading filter (qahrs_thf.h), issue
 * 6's "scale, calibrate, update, Euler", on the fastest documented path (as the Madgwick `pipeline`
 * op): raw gyro/accel counts -> rad/s and g (qahrs_units_apply), raw magnetometer counts ->
 * calibrated gauss (qahrs_magmodel_apply_raw, the bench trajectory's hard/soft-iron model), the
 * filter update, Euler angles. Timed on the three update paths: the moving trajectory, a magnetic
 * disturbance (rejection and candidate tests) and a still sensor (rest detection, bias block
 * completion); the gate is on the worst of them. Its own firmware: with the calibration the ops do
 * not fit in 32 KB next to the filter-only ops of ops_fixed_thf.c. */
#include <string.h>

#include "bench.h"
#include "bench_inputs.h"
#include "bench_rest.h"
#include "qahrs/qahrs_euler.h"
#include "qahrs/qahrs_magmodel.h"
#include "qahrs/qahrs_thf.h"
#include "qahrs/qahrs_types.h"
#include "qahrs/qahrs_units.h"

static qahrs_thf_t thf;
static qahrs_vec3_t tg, ta, tm;
static qahrs_euler_t te;
static qahrs_units_scale_t sc_g, sc_a;
static qahrs_magmodel_raw_t mm_raw;

static void setup_rate(fix16_t rate)
{
    /* the calibration as a device loads it from storage: the raw-count model built on the host
       (BENCH_MAGCAL_RAW4, bench_gen); with qahrs_magmodel_init + qahrs_magmodel_raw_from_model
       (~1.7 KB, setup only) this firmware would not fit in 32 KB */
    static const qahrs_magmodel_raw_t mr = BENCH_MAGCAL_RAW4;
    mm_raw = mr;
    qahrs_units_scale_gyro(QAHRS_GYRO_FS_500, &sc_g);
    qahrs_units_scale_accel(QAHRS_ACCEL_FS_4G, &sc_a);

    qahrs_thf_settings_t st = qahrs_thf_default_settings;
    st.sample_rate_hz = rate;
    qahrs_thf_init(&thf, &st);
    const bench_sample_t *s = bench_sample(0);
    qahrs_units_apply(&sc_g, s->g, &tg);
    qahrs_units_apply(&sc_a, s->a, &ta);
    qahrs_magmodel_apply_raw(&mm_raw, s->m, &tm);
    qahrs_thf_update(&thf, &tg, &ta, &tm); /* start-up (initial attitude), untimed */
}

static void setup(void)
{
    setup_rate(fix16_from_int(BENCH_RATE_HZ));
}

/* 59.5 Hz, as thf_marg_rest: rest after 89 samples, a 128-sample bias block completes within the
 * 256 vectors */
static void rest_setup(void)
{
    setup_rate(fix16_from_int(119) / 2);
}

static void pipeline_raw(const int16_t g[3], const int16_t a[3], const int16_t m[3])
{
    QAHRS_AVRSIM_START();
    qahrs_units_apply(&sc_g, g, &tg);
    qahrs_units_apply(&sc_a, a, &ta);
    qahrs_magmodel_apply_raw(&mm_raw, m, &tm);
    qahrs_thf_update(&thf, &tg, &ta, &tm);
    qahrs_quat_to_euler(&thf.q, &te);
    QAHRS_AVRSIM_STOP();
    bench_sink(&te, sizeof te);
}

static void pipeline_run(uint16_t i)
{
    const bench_sample_t *s = bench_sample(i);
    pipeline_raw(s->g, s->a, s->m);
}

/* the disturbed path, as thf_marg_disturbed: from vector 32 on, about +0.25 / -0.2 / +0.25 gauss
 * added to the raw field, so norm and dip disagree with the reference on every update */
static void pipeline_disturbed_run(uint16_t i)
{
    const bench_sample_t *s = bench_sample(i);
    int16_t m[3];
    memcpy(m, s->m, sizeof m);
    if (i >= 32) {
        m[0] = (int16_t)(m[0] + 1786); /* 0.25 gauss at 0.00014 gauss per count */
        m[1] = (int16_t)(m[1] - 1429);
        m[2] = (int16_t)(m[2] + 1786);
    }
    pipeline_raw(s->g, s->a, m);
}

/* the rest path: a still sensor with noise (bench_rest.h), every vector different */
static void pipeline_rest_run(uint16_t i)
{
    int16_t g[3], a[3], m[3];
    bench_rest_raw(i, g, a, m);
    pipeline_raw(g, a, m);
}

#define THF_PIPE_COMPONENTS                                                                        \
    "qahrs_units,qahrs_units_avr,qahrs_magmodel,qahrs_magraw_avr,qahrs_thf,qahrs_euler,qahrs_vec," \
    "qahrs_mul_avr,@libfixmath,@libgcc"

void bench_group_fixed_thf_pipeline(void);
void bench_group_fixed_thf_pipeline(void)
{
    bench_run_op(PSTR("thf_pipeline|fixed|" THF_PIPE_COMPONENTS), setup, pipeline_run);
    bench_run_op(PSTR("thf_pipeline_disturbed|fixed|" THF_PIPE_COMPONENTS), setup,
                 pipeline_disturbed_run);
    bench_run_op(PSTR("thf_pipeline_rest|fixed|" THF_PIPE_COMPONENTS), rest_setup,
                 pipeline_rest_run);
}
