/* Bench operations: avr-libc float arithmetic one call at a time, on the same operands as
 * ops_fixed_prim.c (as floats), for the fixed-vs-float comparison of the primitives. */
#include <math.h>

#include "bench.h"
#include "bench_inputs.h"

static volatile float va, vb, vr;

static void load(uint16_t i)
{
    const bench_sample_t *s = bench_sample(i);
    float a[3], m[3];
    bench_flt_from_raw(s->a, (float)BENCH_ACCEL_LSB_G, a);
    bench_flt_from_raw(s->m, (float)BENCH_MAG_LSB_GAUSS, m);
    va = a[i % 3];
    vb = m[(i + 1) % 3];
}

#define PRIM_RUN(name, expr)     \
    static void name(uint16_t i) \
    {                            \
        load(i);                 \
        float x = va, y = vb;    \
        (void)y;                 \
        QAHRS_AVRSIM_START();    \
        float r = (expr);        \
        QAHRS_AVRSIM_STOP();     \
        vr = r;                  \
    }

PRIM_RUN(run_mul, x * y)
PRIM_RUN(run_div, x / y)
PRIM_RUN(run_sqrt, sqrtf(fabsf(x)))
PRIM_RUN(run_atan2, atan2f(x, y))

void bench_group_float_prim(void);
void bench_group_float_prim(void)
{
    bench_run_op(PSTR("prim_mul_q16|float|@libm,@libgcc"), NULL, run_mul);
    bench_run_op(PSTR("prim_div|float|@libm,@libgcc"), NULL, run_div);
    bench_run_op(PSTR("prim_sqrt|float|@libm,@libgcc"), NULL, run_sqrt);
    bench_run_op(PSTR("prim_atan2|float|@libm,@libgcc"), NULL, run_atan2);
}
