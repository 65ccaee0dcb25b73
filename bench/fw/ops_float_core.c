/* Bench operations of the float twin (qahrs_float, avr-libc float): same keys as the fixed ops so
 * the report puts them side by side. */
#include "bench.h"
#include "bench_inputs.h"
#include "qahrs_float.h"

#define GYRO_FS 1  /* +-500 dps */
#define ACCEL_FS 1 /* +-4 g */
#define MAG_FS 0   /* +-4 gauss */

static float fg[3], fa[3], fm[3], fu[3], fq[4], frpy[3];
static qahrs_flt_madgwick_t filt;
static qahrs_flt_bias_t bias;
static qahrs_flt_magcal_t cal;

static void load_filter_inputs(uint16_t i)
{
    const bench_sample_t *s = bench_sample(i);
    bench_flt_from_raw(s->g, (float)(BENCH_GYRO_LSB_DPS * BENCH_PI / 180.0), fg);
    bench_flt_from_raw(s->a, (float)BENCH_ACCEL_LSB_G, fa);
    bench_flt_from_raw(s->m, (float)BENCH_MAG_LSB_GAUSS, fm);
}

static void bias_setup(void)
{
    qahrs_flt_bias_reset(&bias);
}

static void bias_run(uint16_t i)
{
    const bench_sample_t *s = bench_sample(i);
    QAHRS_AVRSIM_START();
    qahrs_flt_bias_add(&bias, s->g);
    QAHRS_AVRSIM_STOP();
}

static void units_run(uint16_t i)
{
    const bench_sample_t *s = bench_sample(i);
    QAHRS_AVRSIM_START();
    qahrs_flt_units_gyro(GYRO_FS, s->g, fg);
    qahrs_flt_units_accel(ACCEL_FS, s->a, fa);
    qahrs_flt_units_mag(MAG_FS, s->m, fm);
    QAHRS_AVRSIM_STOP();
    bench_sink(fm, sizeof fm);
}

static void cal_setup(void)
{
    static const float a[9] = BENCH_MAGCAL_S;
    static const float b[3] = BENCH_MAGCAL_H;
    qahrs_flt_magcal_from_matlab(&cal, a, b);
}

static void cal_run(uint16_t i)
{
    load_filter_inputs(i);
    QAHRS_AVRSIM_START();
    qahrs_flt_magcal_apply(&cal, fm, fu);
    QAHRS_AVRSIM_STOP();
    bench_sink(fu, sizeof fu);
}

static void filter_setup(void)
{
    qahrs_flt_madgwick_init(&filt, 0.1f, (float)BENCH_RATE_HZ);
}

static void imu_run(uint16_t i)
{
    load_filter_inputs(i);
    QAHRS_AVRSIM_START();
    qahrs_flt_madgwick_update_imu(&filt, fg, fa);
    QAHRS_AVRSIM_STOP();
}

static void marg_run(uint16_t i)
{
    load_filter_inputs(i);
    QAHRS_AVRSIM_START();
    qahrs_flt_madgwick_update_marg(&filt, fg, fa, fm);
    QAHRS_AVRSIM_STOP();
}

static void euler_run(uint16_t i)
{
    int16_t q[4];
    bench_truth_q15(i, q);
    for (uint8_t k = 0; k < 4; k++) {
        fq[k] = (float)q[k] * (1.0f / 32768.0f);
    }
    QAHRS_AVRSIM_START();
    qahrs_flt_quat_to_euler(fq, frpy);
    QAHRS_AVRSIM_STOP();
    bench_sink(frpy, sizeof frpy);
}

static void pipeline_run(uint16_t i)
{
    const bench_sample_t *s = bench_sample(i);
    QAHRS_AVRSIM_START();
    qahrs_flt_units_gyro(GYRO_FS, s->g, fg);
    qahrs_flt_units_accel(ACCEL_FS, s->a, fa);
    qahrs_flt_units_mag(MAG_FS, s->m, fm);
    qahrs_flt_magcal_apply(&cal, fm, fu);
    qahrs_flt_madgwick_update_marg(&filt, fg, fa, fu);
    qahrs_flt_quat_to_euler(filt.q, frpy);
    QAHRS_AVRSIM_STOP();
    bench_sink(frpy, sizeof frpy);
}

static void pipeline_setup(void)
{
    cal_setup();
    filter_setup();
}

void bench_group_float_core(void);
void bench_group_float_core(void)
{
    bench_run_op(PSTR("bias_accumulate|float|qahrs_real,@libm,@libgcc"), bias_setup, bias_run);
    bench_run_op(PSTR("units_scale|float|qahrs_real,@libm,@libgcc"), NULL, units_run);
    bench_run_op(PSTR("mag_calibrate|float|qahrs_real,@libm,@libgcc"), cal_setup, cal_run);
    bench_run_op(PSTR("madgwick_imu|float|qahrs_real,@libm,@libgcc"), filter_setup, imu_run);
    bench_run_op(PSTR("madgwick_marg|float|qahrs_real,@libm,@libgcc"), filter_setup, marg_run);
    bench_run_op(PSTR("quat_to_euler|float|qahrs_real,@libm,@libgcc"), NULL, euler_run);
    bench_run_op(PSTR("pipeline|float|qahrs_real,@libm,@libgcc"), pipeline_setup, pipeline_run);
}
