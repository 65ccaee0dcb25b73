/* Bench operations of the magnetometer calibration (qahrs_magcal): the per-sample costs that run
 * inside the sensor loop. The one-off solve (~1.05 M cycles) is timed by tests/magcal
 * (test_magcal_avr) instead: it runs outside the loop and would fail the per-call ODR gates. It
 * is linked here (called untimed in the setup), with qahrs_magcal_progress(), so that the flash
 * figure of this firmware is the whole module a calibrating firmware carries, not only its
 * sampling half (the result conversions, qahrs_magcal_to_model() and the like, serve every
 * firmware that applies a calibration, calibrating or not, and are not counted). */
#include "bench.h"
#include "qahrs/qahrs_magcal.h"

static qahrs_magcal_t mc;
static qahrs_magcal_work_t work;
static qahrs_magcal_result_t res;
static const qahrs_magcal_config_t cfg = QAHRS_MAGCAL_CONFIG_LSM9DS1_4GS;
static int16_t raw[3];
static int rc;

/* min_step 1: every trajectory reading that moved is accepted (the worst case per call) */
static void magcal_setup(void)
{
    qahrs_magcal_progress_t p;
    qahrs_magcal_start(&mc, 1);
    rc = qahrs_magcal_solve(&mc, &cfg, &work, &res); /* untimed: no samples yet (degenerate) */
    bench_sink(&rc, sizeof rc);
    rc = qahrs_magcal_progress(&mc, &p); /* untimed: the progress line of a calibration mode */
    bench_sink(&p, sizeof p);
}

static void load(uint16_t i)
{
    const bench_sample_t *s = bench_sample(i);
    raw[0] = s->m[0];
    raw[1] = s->m[1];
    raw[2] = s->m[2];
}

static void add_run(uint16_t i)
{
    load(i);
    QAHRS_AVRSIM_START();
    rc = qahrs_magcal_add(&mc, raw);
    QAHRS_AVRSIM_STOP();
    bench_sink(&rc, sizeof rc);
}

static void offer_run(uint16_t i)
{
    load(i);
    QAHRS_AVRSIM_START();
    rc = qahrs_magcal_offer(&mc, raw);
    QAHRS_AVRSIM_STOP();
    bench_sink(&rc, sizeof rc);
    (void)qahrs_magcal_finish(&mc); /* untimed: measured by the next ops */
}

/* one call per loop iteration, as documented: a step, and when none waited (0) the reading is
 * offered (untimed, measured by magcal_offer); over the trajectory every part is timed ~50 times */
static void step_run(uint16_t i)
{
    load(i);
    QAHRS_AVRSIM_START();
    rc = qahrs_magcal_step(&mc);
    QAHRS_AVRSIM_STOP();
    bench_sink(&rc, sizeof rc);
    if (rc == 0) {
        (void)qahrs_magcal_offer(&mc, raw); /* untimed */
    }
}

static void finish_run(uint16_t i)
{
    load(i);
    (void)qahrs_magcal_offer(&mc, raw); /* untimed */
    QAHRS_AVRSIM_START();
    rc = qahrs_magcal_finish(&mc);
    QAHRS_AVRSIM_STOP();
    bench_sink(&rc, sizeof rc);
}

void bench_group_fixed_magcal(void);
void bench_group_fixed_magcal(void)
{
    bench_run_op(PSTR("magcal_add|fixed|qahrs_magcal,qahrs_accmul_avr,@libgcc"), magcal_setup,
                 add_run);
    bench_run_op(PSTR("magcal_offer|fixed|qahrs_magcal,qahrs_accmul_avr,@libgcc"), magcal_setup,
                 offer_run);
    bench_run_op(PSTR("magcal_step|fixed|qahrs_magcal,qahrs_accmul_avr,@libgcc"), magcal_setup,
                 step_run);
    bench_run_op(PSTR("magcal_finish|fixed|qahrs_magcal,qahrs_accmul_avr,@libgcc"), magcal_setup,
                 finish_run);
}
