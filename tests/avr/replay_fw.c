/* Firmware for test_host_equals_avr: the fixed Madgwick filter (IMU and MARG) as shipped for
 * AVR, fed batches of Q16.16 samples by the host; it returns every output quaternion. */
#include <stdint.h>

#include "qahrs/qahrs_euler.h"
#include "qahrs/qahrs_madgwick.h"
#include "qahrs_avrsim_fw.h"

#define RB 16

volatile uint8_t g_cmd; /* 1 init(g_beta, g_rate), 2 IMU batch, 3 MARG batch, 0 stop */
volatile uint8_t g_n;
volatile int8_t g_rc;
volatile int32_t g_beta, g_rate;
volatile qahrs_vec3_t g_g[RB], g_a[RB], g_m[RB];
volatile qahrs_quat_t g_q[RB];
volatile qahrs_euler_t g_e[RB]; /* Euler angles (degrees) of every output quaternion */

static qahrs_madgwick_t filt;

int main(void)
{
    QAHRS_AVRSIM_CALIBRATE();
    for (;;) {
        QAHRS_AVRSIM_COMMAND(1);
        uint8_t cmd = g_cmd, n = g_n;
        if (cmd == 0 || n > RB) {
            break;
        }
        if (cmd == 1) {
            qahrs_madgwick_settings_t s = {g_beta, g_rate};
            g_rc = (int8_t)qahrs_madgwick_init(&filt, &s);
            continue;
        }
        for (uint8_t i = 0; i < n; i++) {
            qahrs_vec3_t g = {g_g[i].x, g_g[i].y, g_g[i].z};
            qahrs_vec3_t a = {g_a[i].x, g_a[i].y, g_a[i].z};
            qahrs_vec3_t m = {g_m[i].x, g_m[i].y, g_m[i].z};
            if (cmd == 2) {
                QAHRS_AVRSIM_START();
                qahrs_madgwick_update_imu(&filt, &g, &a);
                QAHRS_AVRSIM_STOP();
            } else {
                QAHRS_AVRSIM_START();
                qahrs_madgwick_update_marg(&filt, &g, &a, &m);
                QAHRS_AVRSIM_STOP();
            }
            const qahrs_quat_t *q = qahrs_madgwick_quat(&filt);
            g_q[i].w = q->w;
            g_q[i].x = q->x;
            g_q[i].y = q->y;
            g_q[i].z = q->z;
            qahrs_euler_t e;
            qahrs_quat_to_euler_deg(q, &e);
            g_e[i].roll = e.roll;
            g_e[i].pitch = e.pitch;
            g_e[i].yaw = e.yaw;
        }
    }
    QAHRS_AVRSIM_DONE();
    for (;;) {
    }
}
