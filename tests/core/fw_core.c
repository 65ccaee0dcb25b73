/*
 * On-target firmware for test_core_avr: runs the core modules (rsqrt, normalisation, Madgwick)
 * on inputs the host writes, timing each call between simavr markers.
 * Protocol: COMMAND(1) = ready (host writes g_op and g_in); g_op 0 ends the run.
 */
#include <stdint.h>

#include "qahrs_avrsim_fw.h"

#include "qahrs/qahrs_madgwick.h"
#include "qahrs/qahrs_vec.h"

static qahrs_madgwick_t filt;

volatile uint8_t g_op;
volatile int32_t g_in[10];
volatile int32_t g_out[6];

int main(void)
{
    QAHRS_AVRSIM_CALIBRATE();
    for (;;) {
        int32_t in[10], out[6] = {0, 0, 0, 0, 0, 0};
        QAHRS_AVRSIM_COMMAND(1);
        uint8_t op = g_op;
        if (op == 0) {
            break;
        }
        for (uint8_t i = 0; i < 10; i++) {
            in[i] = g_in[i];
        }
        const qahrs_vec3_t g = {in[0], in[1], in[2]}, a = {in[3], in[4], in[5]},
                           m = {in[6], in[7], in[8]};
        switch (op) {
        case 1: { /* init: beta, rate */
            qahrs_madgwick_settings_t s = {in[0], in[1]};
            out[4] = qahrs_madgwick_init(&filt, &s);
            break;
        }
        case 2:
            QAHRS_AVRSIM_START();
            qahrs_madgwick_update_marg(&filt, &g, &a, &m);
            QAHRS_AVRSIM_STOP();
            break;
        case 3:
            QAHRS_AVRSIM_START();
            qahrs_madgwick_update_imu(&filt, &g, &a);
            QAHRS_AVRSIM_STOP();
            break;
        case 4: {
            qahrs_q30_t u[3];
            QAHRS_AVRSIM_START();
            out[4] = qahrs_vec3_unit_q30(&g, u);
            QAHRS_AVRSIM_STOP();
            out[0] = u[0];
            out[1] = u[1];
            out[2] = u[2];
            break;
        }
        case 5: {
            qahrs_q15_t u[3];
            QAHRS_AVRSIM_START();
            out[4] = qahrs_vec3_unit_q15(&g, u);
            QAHRS_AVRSIM_STOP();
            out[0] = u[0];
            out[1] = u[1];
            out[2] = u[2];
            break;
        }
        case 6:
            QAHRS_AVRSIM_START();
            out[0] = qahrs_rsqrt_mant((uint32_t)in[0]);
            QAHRS_AVRSIM_STOP();
            break;
        case 7: {
            qahrs_quat_t q = {in[0], in[1], in[2], in[3]};
            QAHRS_AVRSIM_START();
            out[4] = qahrs_quat_normalize(&q);
            QAHRS_AVRSIM_STOP();
            out[0] = q.w;
            out[1] = q.x;
            out[2] = q.y;
            out[3] = q.z;
            break;
        }
        default:
            break;
        }
        if (op == 1 || op == 2 || op == 3) {
            const qahrs_quat_t *q = qahrs_madgwick_quat(&filt);
            out[0] = q->w;
            out[1] = q->x;
            out[2] = q->y;
            out[3] = q->z;
        }
        for (uint8_t i = 0; i < 6; i++) {
            g_out[i] = out[i];
        }
    }
    QAHRS_AVRSIM_DONE();
    for (;;) {
    }
}
