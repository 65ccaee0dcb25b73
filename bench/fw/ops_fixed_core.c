/* Bench operations of the fixed-point library (qahrs): per sample costs of the compute pipeline.
 * Ops whose module is not built yet report "missing" (BENCH_HAVE_<module> comes from the build). */
#include <string.h>

#include "bench.h"
#include "bench_inputs.h"
#include "qahrs/qahrs_types.h"
#if BENCH_HAVE_MADGWICK
#include "qahrs/qahrs_madgwick.h"
#endif
#if BENCH_HAVE_EULER
#include "qahrs/qahrs_euler.h"
#endif
#if BENCH_HAVE_UNITS
#include "qahrs/qahrs_units.h"
#endif
#if BENCH_HAVE_BIAS
#include "qahrs/qahrs_bias.h"
#endif
#if BENCH_HAVE_MAGMODEL
#include "qahrs/qahrs_magmodel.h"
#endif

static qahrs_vec3_t in_g, in_a, in_m;
static qahrs_quat_t in_q;
static qahrs_euler_t out_e;

static void load_filter_inputs(uint16_t i)
{
    const bench_sample_t *s = bench_sample(i);
    bench_q16_from_raw(s->g, BENCH_K24_GYRO, &in_g.x);
    bench_q16_from_raw(s->a, BENCH_K24_ACCEL, &in_a.x);
    bench_q16_from_raw(s->m, BENCH_K24_MAG, &in_m.x);
}

#if BENCH_HAVE_BIAS
static qahrs_bias_acc_t bias;

static void bias_setup(void)
{
    qahrs_bias_reset(&bias);
}

static void bias_run(uint16_t i)
{
    const bench_sample_t *s = bench_sample(i);
    QAHRS_AVRSIM_START();
    qahrs_bias_add(&bias, s->g);
    QAHRS_AVRSIM_STOP();
}
#endif

#if BENCH_HAVE_UNITS
static void units_run(uint16_t i)
{
    const bench_sample_t *s = bench_sample(i);
    QAHRS_AVRSIM_START();
    qahrs_units_gyro(QAHRS_GYRO_FS_500, s->g, &in_g);
    qahrs_units_accel(QAHRS_ACCEL_FS_4G, s->a, &in_a);
    qahrs_units_mag(QAHRS_MAG_FS_4GS, s->m, &in_m);
    QAHRS_AVRSIM_STOP();
    bench_sink(&in_m, sizeof in_m);
}
#endif

#if BENCH_HAVE_UNITS
static qahrs_units_scale_t sc_g, sc_a, sc_m;

static void units_fast_setup(void)
{
    qahrs_units_scale_gyro(QAHRS_GYRO_FS_500, &sc_g);
    qahrs_units_scale_accel(QAHRS_ACCEL_FS_4G, &sc_a);
    qahrs_units_scale_mag(QAHRS_MAG_FS_4GS, &sc_m);
}

/* the per-sample path: one 16 x 16 product per axis (qahrs_units_apply) */
static void units_fast_run(uint16_t i)
{
    const bench_sample_t *s = bench_sample(i);
    QAHRS_AVRSIM_START();
    qahrs_units_apply(&sc_g, s->g, &in_g);
    qahrs_units_apply(&sc_a, s->a, &in_a);
    qahrs_units_apply(&sc_m, s->m, &in_m);
    QAHRS_AVRSIM_STOP();
    bench_sink(&in_m, sizeof in_m);
}
#endif

#if BENCH_HAVE_MADGWICK
static qahrs_madgwick_t filt;

static void filter_setup(void)
{
    qahrs_madgwick_settings_t st = {fix16_from_int(1) / 10, fix16_from_int(BENCH_RATE_HZ)};
    qahrs_madgwick_init(&filt, &st);
}

static void imu_run(uint16_t i)
{
    load_filter_inputs(i);
    QAHRS_AVRSIM_START();
    qahrs_madgwick_update_imu(&filt, &in_g, &in_a);
    QAHRS_AVRSIM_STOP();
}

static void marg_run(uint16_t i)
{
    load_filter_inputs(i);
    QAHRS_AVRSIM_START();
    qahrs_madgwick_update_marg(&filt, &in_g, &in_a, &in_m);
    QAHRS_AVRSIM_STOP();
}
#endif

#if BENCH_HAVE_EULER
static void euler_run(uint16_t i)
{
    int16_t q[4];
    bench_truth_q15(i, q);
    in_q.w = (int32_t)q[0] * 32768; /* Q1.15 -> Q2.30 */
    in_q.x = (int32_t)q[1] * 32768;
    in_q.y = (int32_t)q[2] * 32768;
    in_q.z = (int32_t)q[3] * 32768;
    QAHRS_AVRSIM_START();
    qahrs_quat_to_euler(&in_q, &out_e);
    QAHRS_AVRSIM_STOP();
    bench_sink(&out_e, sizeof out_e);
}
#endif

#if BENCH_HAVE_MAGMODEL
static qahrs_magmodel_t mm;
static qahrs_vec3_t out_m;

static void cal_setup(void)
{
    static const fix16_t sq[9] = BENCH_MAGCAL_S_Q16;
    static const fix16_t hq[3] = BENCH_MAGCAL_H_Q16;
    qahrs_vec3_t h = {hq[0], hq[1], hq[2]};
    qahrs_magmodel_init(&mm, sq, &h);
}

static qahrs_magmodel_raw_t mm_raw;

static void cal_raw_setup(void)
{
    cal_setup();
    qahrs_magmodel_raw_from_model(&mm, QAHRS_MAG_FS_4GS, &mm_raw);
}

/* raw magnetometer counts -> corrected gauss in one step (replaces units_mag + apply) */
static void cal_raw_run(uint16_t i)
{
    const bench_sample_t *s = bench_sample(i);
    QAHRS_AVRSIM_START();
    qahrs_magmodel_apply_raw(&mm_raw, s->m, &out_m);
    QAHRS_AVRSIM_STOP();
    bench_sink(&out_m, sizeof out_m);
}

static void cal_run(uint16_t i)
{
    load_filter_inputs(i);
    QAHRS_AVRSIM_START();
    qahrs_magmodel_apply(&mm, &in_m, &out_m);
    QAHRS_AVRSIM_STOP();
    bench_sink(&out_m, sizeof out_m);
}
#endif

#if BENCH_HAVE_UNITS && BENCH_HAVE_MAGMODEL && BENCH_HAVE_MADGWICK && BENCH_HAVE_EULER
static void pipeline_setup(void)
{
    cal_raw_setup();
    units_fast_setup();
    filter_setup();
}

/* one sample, the fastest documented path: raw counts -> rad/s and g (qahrs_units_apply), raw
 * magnetometer counts -> corrected gauss (qahrs_magmodel_apply_raw) -> MARG -> Euler */
static void pipeline_run(uint16_t i)
{
    const bench_sample_t *s = bench_sample(i);
    QAHRS_AVRSIM_START();
    qahrs_units_apply(&sc_g, s->g, &in_g);
    qahrs_units_apply(&sc_a, s->a, &in_a);
    qahrs_magmodel_apply_raw(&mm_raw, s->m, &out_m);
    qahrs_madgwick_update_marg(&filt, &in_g, &in_a, &out_m);
    qahrs_quat_to_euler(qahrs_madgwick_quat(&filt), &out_e);
    QAHRS_AVRSIM_STOP();
    bench_sink(&out_e, sizeof out_e);
}

/* the same with the exactly rounded unit functions and the Q16.16 magnetometer model */
static void pipeline_exact_run(uint16_t i)
{
    const bench_sample_t *s = bench_sample(i);
    QAHRS_AVRSIM_START();
    qahrs_units_gyro(QAHRS_GYRO_FS_500, s->g, &in_g);
    qahrs_units_accel(QAHRS_ACCEL_FS_4G, s->a, &in_a);
    qahrs_units_mag(QAHRS_MAG_FS_4GS, s->m, &in_m);
    qahrs_magmodel_apply(&mm, &in_m, &out_m);
    qahrs_madgwick_update_marg(&filt, &in_g, &in_a, &out_m);
    qahrs_quat_to_euler(qahrs_madgwick_quat(&filt), &out_e);
    QAHRS_AVRSIM_STOP();
    bench_sink(&out_e, sizeof out_e);
}
#endif

void bench_group_fixed_core(void);
void bench_group_fixed_core(void)
{
#if BENCH_HAVE_BIAS
    bench_run_op(PSTR("bias_accumulate|fixed|qahrs_bias,@libgcc"), bias_setup, bias_run);
#else
    bench_missing(PSTR("bias_accumulate|fixed|qahrs_bias"));
#endif
#if BENCH_HAVE_UNITS
    bench_run_op(PSTR("units_scale|fixed|qahrs_units,@libgcc"), NULL, units_run);
    bench_run_op(PSTR("units_fast|fixed|qahrs_units,qahrs_units_avr,@libgcc"), units_fast_setup,
                 units_fast_run);
#else
    bench_missing(PSTR("units_scale|fixed|qahrs_units,@libgcc"));
#endif
#if BENCH_HAVE_MAGMODEL
    bench_run_op(PSTR("mag_calibrate|fixed|qahrs_magmodel,@libgcc"), cal_setup, cal_run);
    bench_run_op(PSTR("mag_calibrate_raw|fixed|qahrs_magmodel,qahrs_magraw_avr,@libgcc"),
                 cal_raw_setup, cal_raw_run);
#else
    bench_missing(PSTR("mag_calibrate|fixed|qahrs_magmodel"));
#endif
#if BENCH_HAVE_MADGWICK
    bench_run_op(
        PSTR("madgwick_imu|fixed|qahrs_madgwick,qahrs_vec,qahrs_mul_avr,@libfixmath,@libgcc"),
        filter_setup, imu_run);
    bench_run_op(
        PSTR("madgwick_marg|fixed|qahrs_madgwick,qahrs_vec,qahrs_mul_avr,@libfixmath,@libgcc"),
        filter_setup, marg_run);
#else
    bench_missing(PSTR("madgwick_imu|fixed|qahrs_madgwick"));
    bench_missing(PSTR("madgwick_marg|fixed|qahrs_madgwick"));
#endif
#if BENCH_HAVE_EULER
    bench_run_op(
        PSTR("quat_to_euler|fixed|qahrs_euler,qahrs_vec,qahrs_mul_avr,@libfixmath,@libgcc"), NULL,
        euler_run);
#else
    bench_missing(PSTR("quat_to_euler|fixed|qahrs_euler"));
#endif
#define PIPE_DESC                                                                                  \
    "pipeline|fixed|qahrs_units,qahrs_units_avr,qahrs_magmodel,qahrs_magraw_avr,qahrs_madgwick,"   \
    "qahrs_euler,qahrs_vec,"                                                                       \
    "qahrs_mul_avr,@libfixmath,@libgcc"
#if BENCH_HAVE_UNITS && BENCH_HAVE_MAGMODEL && BENCH_HAVE_MADGWICK && BENCH_HAVE_EULER
    bench_run_op(PSTR(PIPE_DESC), pipeline_setup, pipeline_run);
    bench_run_op(PSTR("pipeline_exact|fixed|qahrs_units,qahrs_magmodel,qahrs_madgwick,qahrs_euler,"
                      "qahrs_vec,qahrs_mul_avr,@libfixmath,@libgcc"),
                 pipeline_setup, pipeline_exact_run);
#else
    bench_missing(PSTR(PIPE_DESC));
#endif
}
