/* Bench operations: the arithmetic primitives one call at a time (call overhead included), on
 * operands derived from the trajectory. Keys shared with ops_float_prim.c for the comparison. */
#include <fix16.h>

#include "bench.h"
#include "bench_inputs.h"
#include "qahrs/qahrs_fixed.h"

static volatile int32_t va, vb, va30, vb30, vr;
static volatile int16_t vs;

/* operands: Q16.16 values of the sample (gyro rad/s, accel g, mag gauss) and their Q2.30 scaling */
static void load(uint16_t i)
{
    const bench_sample_t *s = bench_sample(i);
    int32_t a[3], m[3];
    bench_q16_from_raw(s->a, BENCH_K24_ACCEL, a);
    bench_q16_from_raw(s->m, BENCH_K24_MAG, m);
    va = a[i % 3];
    vb = m[(i + 1) % 3];
    vs = s->g[i % 3];
    va30 = va * 16384; /* Q16.16 -> Q2.30 (|value| < 2 here) */
    vb30 = vb * 16384;
}

#define PRIM_RUN(name, expr)              \
    static void name(uint16_t i)          \
    {                                     \
        load(i);                          \
        int32_t x = va, y = vb;           \
        int32_t x30 = va30, y30 = vb30;   \
        int16_t z = vs;                   \
        (void)x;                          \
        (void)y;                          \
        (void)x30;                        \
        (void)y30;                        \
        (void)z;                          \
        QAHRS_AVRSIM_START();             \
        int32_t r = (expr);               \
        QAHRS_AVRSIM_STOP();              \
        vr = r;                           \
    }

PRIM_RUN(run_q30, qahrs_mul_q30(x30, y30))
PRIM_RUN(run_q16, qahrs_mul_q16(x, y))
PRIM_RUN(run_q15x32, qahrs_mul_q15x32(x30, z))
PRIM_RUN(run_m16, qahrs_mul16((int16_t)x, z))
PRIM_RUN(run_fmul, fix16_mul(x, y))
PRIM_RUN(run_fdiv, fix16_div(x, y | 1))
PRIM_RUN(run_fsqrt, fix16_sqrt(x < 0 ? -x : x))

void bench_group_fixed_prim(void);
void bench_group_fixed_prim(void)
{
    bench_run_op(PSTR("prim_mul_q30|fixed|qahrs_mul_avr"), NULL, run_q30);
    bench_run_op(PSTR("prim_mul_q16|fixed|qahrs_mul_avr"), NULL, run_q16);
    bench_run_op(PSTR("prim_mul_q15x32|fixed|qahrs_mul_avr"), NULL, run_q15x32);
    bench_run_op(PSTR("prim_mul16|fixed|"), NULL, run_m16);
    bench_run_op(PSTR("prim_fix16_mul|fixed|@libfixmath"), NULL, run_fmul);
    bench_run_op(PSTR("prim_div|fixed|@libfixmath,@libgcc"), NULL, run_fdiv);
    bench_run_op(PSTR("prim_sqrt|fixed|@libfixmath,@libgcc"), NULL, run_fsqrt);
}
