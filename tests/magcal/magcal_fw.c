/* On-target (simavr) firmware for test_magcal_avr: runs qahrs_magcal_add (or _offer + _step) / _solve on readings the
 * host writes into SRAM, each call between cycle markers (exact cycles, painted stack). */
#include <stdint.h>

#include "qahrs/qahrs_magcal.h"
#include "qahrs_avrsim_fw.h"

#define OP_ADD    1u
#define OP_SOLVE  2u
#define OP_START  3u
#define OP_OFFER  4u
#define OP_STEP   5u

volatile int16_t g_in[3];
volatile uint8_t g_op;
volatile int16_t g_rc;
qahrs_magcal_t g_mc;
qahrs_magcal_work_t g_work;
qahrs_magcal_result_t g_res;
qahrs_magcal_progress_t g_prog;
static const qahrs_magcal_config_t g_cfg = QAHRS_MAGCAL_CONFIG_LSM9DS1_4GS;

int main(void)
{
    QAHRS_AVRSIM_CALIBRATE();
    for (;;) {
        uint8_t op;
        QAHRS_AVRSIM_COMMAND(1); /* host: write g_op (and g_in) */
        op = g_op;
        if (op == OP_ADD) {
            int16_t r[3];
            int rc;
            r[0] = g_in[0];
            r[1] = g_in[1];
            r[2] = g_in[2];
            QAHRS_AVRSIM_START();
            rc = qahrs_magcal_add(&g_mc, r);
            QAHRS_AVRSIM_STOP();
            g_rc = (int16_t)rc;
        } else if (op == OP_SOLVE) {
            int rc;
            QAHRS_AVRSIM_START();
            rc = qahrs_magcal_solve(&g_mc, &g_cfg, &g_work, &g_res);
            QAHRS_AVRSIM_STOP();
            g_rc = (int16_t)rc;
        } else if (op == OP_OFFER) {
            int16_t r[3];
            int rc;
            r[0] = g_in[0];
            r[1] = g_in[1];
            r[2] = g_in[2];
            QAHRS_AVRSIM_START();
            rc = qahrs_magcal_offer(&g_mc, r);
            QAHRS_AVRSIM_STOP();
            g_rc = (int16_t)rc;
        } else if (op == OP_STEP) {
            int rc;
            QAHRS_AVRSIM_START();
            rc = qahrs_magcal_step(&g_mc);
            QAHRS_AVRSIM_STOP();
            g_rc = (int16_t)rc;
        } else if (op == OP_START) {
            g_rc = (int16_t)qahrs_magcal_start(&g_mc, 0);
            (void)qahrs_magcal_progress(&g_mc, &g_prog); /* linked as in a calibration mode */
        } else {
            break;
        }
    }
    QAHRS_AVRSIM_DONE();
    for (;;) {
    }
}
