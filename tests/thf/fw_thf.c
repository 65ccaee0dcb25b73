/*
 * On-target firmware for test_thf_avr: runs qahrs_thf on inputs the host writes and exposes the
 * whole filter state after every update, so the host can compare it byte for byte with its own
 * build. Protocol: COMMAND(1) = ready; the host writes g_op (0 end, 1 init with g_set,
 * 2 update with g_in, 3 6-axis update) and the inputs; each update is timed between markers.
 */
#include <avr/io.h>
#include <stdint.h>
#include <string.h>

#include "qahrs_avrsim_fw.h"

#include "qahrs/qahrs_thf.h"

volatile uint8_t g_op;
volatile qahrs_thf_settings_t g_set;
volatile int32_t g_in[9];
volatile int8_t g_rc;
qahrs_thf_t g_state;

int main(void)
{
    QAHRS_AVRSIM_CALIBRATE();
    for (;;) {
        qahrs_vec3_t g, a, m;
        QAHRS_AVRSIM_COMMAND(1);
        uint8_t op = g_op;
        if (op == 0) {
            break;
        }
        if (op == 1) {
            qahrs_thf_settings_t s;
            memcpy(&s, (const void *)&g_set, sizeof s);
            g_rc = (int8_t)qahrs_thf_init(&g_state, &s);
            continue;
        }
        g.x = g_in[0], g.y = g_in[1], g.z = g_in[2];
        a.x = g_in[3], a.y = g_in[4], a.z = g_in[5];
        m.x = g_in[6], m.y = g_in[7], m.z = g_in[8];
        QAHRS_AVRSIM_START();
        qahrs_thf_update(&g_state, &g, &a, op == 2 ? &m : NULL);
        QAHRS_AVRSIM_STOP();
    }
    QAHRS_AVRSIM_DONE();
    for (;;) {
    }
}
