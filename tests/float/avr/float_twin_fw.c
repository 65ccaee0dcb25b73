/* AVR side of test_float_twin_avr: runs the float twin (qahrs_float, as built for the bench) on
 * inputs the host writes into SRAM, one step per harness command, and leaves q and Euler angles
 * for the host to compare with the same library built for the host. */
#include <stdint.h>

#include <avr/io.h>

#include "qahrs_avrsim_fw.h"
#include "qahrs_float.h"

enum { MODE_IMU = 0, MODE_MARG = 1, MODE_INIT = 2, MODE_END = 3 };

volatile float fw_in[9];   /* gyro rad/s, accel, mag (MODE_INIT: beta, rate_hz) */
volatile float fw_out[7];  /* q w x y z, roll pitch yaw (rad) */
volatile uint8_t fw_mode;
volatile int8_t fw_rc;

int main(void)
{
    qahrs_flt_madgwick_t f;
    qahrs_flt_madgwick_init(&f, 0.1f, 100.0f);
    QAHRS_AVRSIM_CALIBRATE();
    for (;;) {
        QAHRS_AVRSIM_COMMAND(1); /* the host writes fw_in / fw_mode, then resumes */
        float g[3], a[3], m[3], rpy[3];
        for (uint8_t i = 0; i < 3; i++) {
            g[i] = fw_in[i];
            a[i] = fw_in[3 + i];
            m[i] = fw_in[6 + i];
        }
        uint8_t mode = fw_mode;
        if (mode == MODE_END) {
            break;
        }
        if (mode == MODE_INIT) {
            fw_rc = (int8_t)qahrs_flt_madgwick_init(&f, g[0], g[1]);
        } else {
            QAHRS_AVRSIM_START();
            if (mode == MODE_MARG) {
                qahrs_flt_madgwick_update_marg(&f, g, a, m);
            } else {
                qahrs_flt_madgwick_update_imu(&f, g, a);
            }
            QAHRS_AVRSIM_STOP();
        }
        qahrs_flt_quat_to_euler(f.q, rpy);
        for (uint8_t i = 0; i < 4; i++) {
            fw_out[i] = f.q[i];
        }
        for (uint8_t i = 0; i < 3; i++) {
            fw_out[4 + i] = rpy[i];
        }
    }
    QAHRS_AVRSIM_DONE();
    for (;;) {
    }
}
