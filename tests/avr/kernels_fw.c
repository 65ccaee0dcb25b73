/* Firmware for test_kernels_avr: applies one primitive to a batch of operands the host streams in
 * (qahrs_fixed.h products as shipped, i.e. the AVR kernels when QAHRS_AVR_KERNELS is set, and the
 * libfixmath functions qahrs uses, as built with the project's flags), timing every call. */
#include <fix16.h>
#include <stdint.h>

#include "qahrs/qahrs_fixed.h"
#include "qahrs_avrsim_fw.h"

#define KFW_BATCH 64

/* 0 stop, 1 mul_q30, 2 mul_q16, 3 mul_q15x32, 4 fix16_mul, 5 fix16_div, 6 fix16_sqrt,
 * 7 mul16su, 8 mul16u, 9 dot3_q30 (a = {a_i, b_i, a_i+1}, b = {b_i, a_i, b_i+1}), 10 clz32,
 * 11 mul16 */
volatile uint8_t g_op;
volatile uint8_t g_n;       /* operands in this batch */
volatile uint8_t g_kernels; /* 1 when built with the assembly kernels */
volatile int32_t g_a[KFW_BATCH];
volatile int32_t g_b[KFW_BATCH];
volatile int32_t g_r[KFW_BATCH];

int main(void)
{
#if defined(QAHRS_AVR_KERNELS)
    g_kernels = 1;
#endif
    QAHRS_AVRSIM_CALIBRATE();
    for (;;) {
        QAHRS_AVRSIM_COMMAND(1); /* host: write g_op, g_n, g_a, g_b; read g_r of the last batch */
        uint8_t op = g_op;
        uint8_t n = g_n;
        if (op == 0 || n > KFW_BATCH) {
            break;
        }
        for (uint8_t i = 0; i < n; i++) {
            int32_t a = g_a[i];
            int32_t b = g_b[i];
            int32_t r;
            switch (op) {
            case 1:
                QAHRS_AVRSIM_START();
                r = qahrs_mul_q30(a, b);
                QAHRS_AVRSIM_STOP();
                break;
            case 2:
                QAHRS_AVRSIM_START();
                r = qahrs_mul_q16(a, b);
                QAHRS_AVRSIM_STOP();
                break;
            case 3:
                QAHRS_AVRSIM_START();
                r = qahrs_mul_q15x32(a, (int16_t)b);
                QAHRS_AVRSIM_STOP();
                break;
            case 4:
                QAHRS_AVRSIM_START();
                r = fix16_mul(a, b);
                QAHRS_AVRSIM_STOP();
                break;
            case 5:
                QAHRS_AVRSIM_START();
                r = fix16_div(a, b);
                QAHRS_AVRSIM_STOP();
                break;
            case 6:
                QAHRS_AVRSIM_START();
                r = fix16_sqrt(a);
                QAHRS_AVRSIM_STOP();
                break;
            case 7:
                QAHRS_AVRSIM_START();
                r = qahrs_mul16su((int16_t)a, (uint16_t)b);
                QAHRS_AVRSIM_STOP();
                break;
            case 8:
                QAHRS_AVRSIM_START();
                r = (int32_t)qahrs_mul16u((uint16_t)a, (uint16_t)b);
                QAHRS_AVRSIM_STOP();
                break;
            case 9: {
                uint8_t j = (uint8_t)(i + 1 < n ? i + 1 : 0);
                int32_t va[3] = {a, b, g_a[j]};
                int32_t vb[3] = {b, a, g_b[j]};
                QAHRS_AVRSIM_START();
                r = qahrs_dot3_q30(va, vb);
                QAHRS_AVRSIM_STOP();
                break;
            }
            case 11:
                QAHRS_AVRSIM_START();
                r = qahrs_mul16((int16_t)a, (int16_t)b);
                QAHRS_AVRSIM_STOP();
                break;
            default:
                QAHRS_AVRSIM_START();
                r = qahrs_clz32((uint32_t)a);
                QAHRS_AVRSIM_STOP();
                break;
            }
            g_r[i] = r;
        }
    }
    QAHRS_AVRSIM_DONE();
    for (;;) {
    }
}
