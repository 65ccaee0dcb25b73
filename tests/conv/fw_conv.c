/*
 * On-target firmware for test_conv_avr: runs the conversion modules on inputs the host writes,
 * timing each call between simavr markers. Protocol: COMMAND(1) = ready for the next request
 * (host writes g_op and the inputs); g_op 0 ends the run.
 */
#include <avr/io.h>
#include <stdint.h>
#include <string.h>

#include "qahrs_avrsim_fw.h"

#include "qahrs/qahrs_euler.h"
#include "qahrs/qahrs_units.h"
#include "qahrs/qahrs_magmodel.h"
#include "qahrs/qahrs_bias.h"

static qahrs_magmodel_t mm;
static qahrs_magmodel_raw_t mr;
static qahrs_bias_acc_t acc;

volatile uint8_t g_op;
volatile uint8_t g_fs;
volatile int32_t g_in[12];
volatile int32_t g_out[12];

int main(void)
{
    QAHRS_AVRSIM_CALIBRATE();
    for (;;) {
        int32_t in[12], out[12];
        QAHRS_AVRSIM_COMMAND(1);
        uint8_t op = g_op, fs = g_fs;
        if (op == 0) {
            break;
        }
        for (uint8_t i = 0; i < 12; i++) {
            in[i] = g_in[i];
            out[i] = 0;
        }
        switch (op) {
        case 1: {
            qahrs_quat_t q;
            qahrs_euler_t e;
            memcpy(&q, in, sizeof q);
            QAHRS_AVRSIM_START();
            qahrs_quat_to_euler(&q, &e);
            QAHRS_AVRSIM_STOP();
            memcpy(out, &e, sizeof e);
            break;
        }
        case 2: {
            qahrs_quat_t q;
            qahrs_euler_t e;
            memcpy(&q, in, sizeof q);
            QAHRS_AVRSIM_START();
            qahrs_quat_to_euler_deg(&q, &e);
            QAHRS_AVRSIM_STOP();
            memcpy(out, &e, sizeof e);
            break;
        }
        case 3: {
            qahrs_quat_t q;
            memcpy(&q, in, sizeof q);
            QAHRS_AVRSIM_START();
            qahrs_quat_to_matrix(&q, (qahrs_q30_t *)out);
            QAHRS_AVRSIM_STOP();
            break;
        }
        case 4:
        case 5:
        case 6: {
            int16_t raw[3] = {(int16_t)in[0], (int16_t)in[1], (int16_t)in[2]};
            qahrs_vec3_t v;
            int rc;
            QAHRS_AVRSIM_START();
            if (op == 4) {
                rc = qahrs_units_gyro((qahrs_gyro_fs_t)fs, raw, &v);
            } else if (op == 5) {
                rc = qahrs_units_accel((qahrs_accel_fs_t)fs, raw, &v);
            } else {
                rc = qahrs_units_mag((qahrs_mag_fs_t)fs, raw, &v);
            }
            QAHRS_AVRSIM_STOP();
            memcpy(out, &v, sizeof v);
            out[3] = rc;
            break;
        }
        case 7: { /* build the magnetometer model from magcal A (9) and b (3), untimed */
            qahrs_vec3_t b = {in[9], in[10], in[11]};
            out[0] = qahrs_magmodel_from_magcal(&mm, in, &b);
            break;
        }
        case 8: { /* apply it */
            qahrs_vec3_t u = {in[0], in[1], in[2]}, m;
            int rc;
            QAHRS_AVRSIM_START();
            rc = qahrs_magmodel_apply(&mm, &u, &m);
            QAHRS_AVRSIM_STOP();
            memcpy(out, &m, sizeof m);
            out[3] = rc;
            break;
        }
        case 9:
            qahrs_bias_reset(&acc);
            break;
        case 10: { /* one bias sample */
            int16_t raw[3] = {(int16_t)in[0], (int16_t)in[1], (int16_t)in[2]};
            QAHRS_AVRSIM_START();
            out[0] = qahrs_bias_add(&acc, raw);
            QAHRS_AVRSIM_STOP();
            break;
        }
        case 11: { /* finish: mean, std, range, n (accelerometer variant if fs != 0) */
            qahrs_bias_t b;
            int rc;
            QAHRS_AVRSIM_START();
            rc = fs ? qahrs_bias_accel_finish(&acc, in[0], in[1], &b)
                    : qahrs_bias_finish(&acc, in[0], &b);
            QAHRS_AVRSIM_STOP();
            out[0] = rc;
            memcpy(&out[1], &b.mean, sizeof b.mean);
            memcpy(&out[4], &b.std, sizeof b.std);
            out[7] = b.range[0];
            out[8] = b.range[1];
            out[9] = b.range[2];
            out[10] = b.n;
            out[11] = b.up_axis;
            break;
        }
        case 12: { /* fast units: build the scale for sensor in[3] (untimed), apply it (timed) */
            int16_t raw[3] = {(int16_t)in[0], (int16_t)in[1], (int16_t)in[2]};
            qahrs_units_scale_t sc = {0, 0, 0, 0};
            qahrs_vec3_t v = {0, 0, 0};
            int rc = in[3] == 0   ? qahrs_units_scale_gyro((qahrs_gyro_fs_t)fs, &sc)
                     : in[3] == 1 ? qahrs_units_scale_accel((qahrs_accel_fs_t)fs, &sc)
                                  : qahrs_units_scale_mag((qahrs_mag_fs_t)fs, &sc);
            if (rc == 0) {
                QAHRS_AVRSIM_START();
                qahrs_units_apply(&sc, raw, &v);
                QAHRS_AVRSIM_STOP();
            }
            memcpy(out, &v, sizeof v);
            out[3] = rc;
            out[4] = sc.m;
            out[5] = sc.half;
            out[6] = sc.s;
            out[7] = sc.f;
            break;
        }
        case 13: { /* raw-count model from the model of op 7 at full scale fs, untimed */
            out[0] = qahrs_magmodel_raw_from_model(&mm, (qahrs_mag_fs_t)fs, &mr);
            out[1] = mr.s;
            memcpy(&out[2], mr.c, sizeof mr.c);
            memcpy(&out[5], mr.r, sizeof mr.r);
            break;
        }
        case 14: { /* apply it to raw counts */
            int16_t raw[3] = {(int16_t)in[0], (int16_t)in[1], (int16_t)in[2]};
            qahrs_vec3_t m;
            QAHRS_AVRSIM_START();
            qahrs_magmodel_apply_raw(&mr, raw, &m);
            QAHRS_AVRSIM_STOP();
            memcpy(out, &m, sizeof m);
            break;
        }
        case 15: { /* kernel proof: in[0] vectors from an on-target xorshift (seed in[1]) through
                    * qahrs_magmodel_apply_raw (AVR kernel) and qahrs_magmodel_apply_raw_c;
                    * out[0] = mismatches, out[1..3] = the first mismatching input */
            uint32_t x = (uint32_t)in[1] | 1u;
            int32_t n = in[0], bad = 0;
            for (int32_t k = 0; k < n; k++) {
                int16_t raw[3];
                qahrs_vec3_t a, b;
                for (uint8_t j = 0; j < 3; j++) {
                    x ^= x << 13;
                    x ^= x >> 17;
                    x ^= x << 5;
                    uint8_t mode = (uint8_t)(k & 7);
                    int16_t v = (int16_t)(x >> 8);
                    raw[j] = mode == 0   ? ((x & 1) ? 32767 : -32768) /* full scale */
                             : mode == 1 ? (int16_t)(v >> 10)         /* near zero */
                             : mode == 2 ? (int16_t)(v >> 3)          /* earth field */
                                         : v;
                }
                qahrs_magmodel_apply_raw(&mr, raw, &a);
                qahrs_magmodel_apply_raw_c(&mr, raw, &b);
                if (a.x != b.x || a.y != b.y || a.z != b.z) {
                    if (bad == 0) {
                        out[1] = raw[0];
                        out[2] = raw[1];
                        out[3] = raw[2];
                    }
                    bad++;
                }
            }
            out[0] = bad;
            break;
        }
        case 16: { /* kernel proof for qahrs_units_apply: sensor in[2], in[0] vectors from an
                    * on-target xorshift (seed in[1]); out[0] = mismatches, out[1..3] the first */
            qahrs_units_scale_t sc = {0, 0, 0, 0};
            int rc = in[2] == 0   ? qahrs_units_scale_gyro((qahrs_gyro_fs_t)fs, &sc)
                     : in[2] == 1 ? qahrs_units_scale_accel((qahrs_accel_fs_t)fs, &sc)
                                  : qahrs_units_scale_mag((qahrs_mag_fs_t)fs, &sc);
            uint32_t x = (uint32_t)in[1] | 1u;
            int32_t n = rc == 0 ? in[0] : 0, bad = 0;
            for (int32_t k = 0; k < n; k++) {
                int16_t raw[3];
                qahrs_vec3_t a, b;
                for (uint8_t j = 0; j < 3; j++) {
                    x ^= x << 13;
                    x ^= x >> 17;
                    x ^= x << 5;
                    uint8_t mode = (uint8_t)(k & 7);
                    int16_t v = (int16_t)(x >> 8);
                    raw[j] = mode == 0   ? ((x & 1) ? 32767 : -32768)
                             : mode == 1 ? (int16_t)(v >> 10)
                                         : v;
                }
                qahrs_units_apply(&sc, raw, &a);
                qahrs_units_apply_c(&sc, raw, &b);
                if (a.x != b.x || a.y != b.y || a.z != b.z) {
                    if (bad == 0) {
                        out[1] = raw[0];
                        out[2] = raw[1];
                        out[3] = raw[2];
                    }
                    bad++;
                }
            }
            out[0] = rc == 0 ? bad : -1;
            break;
        }
        default:
            break;
        }
        for (uint8_t i = 0; i < 12; i++) {
            g_out[i] = out[i];
        }
    }
    QAHRS_AVRSIM_DONE();
    for (;;) {
    }
}
