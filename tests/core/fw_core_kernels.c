/*
 * Firmware for test_core_kernels_avr: applies one of the speed kernels added for the Madgwick
 * filter to a batch of operands the host streams in, timing every call (as shipped: the AVR
 * assembly kernel when QAHRS_AVR_KERNELS is set, else the portable C reference).
 * Ops: 0 stop, 1 qahrs_mul_q30_24, 2 qahrs_sumsq_q28 of {a_i, b_i, a_i+1, b_i+1}, first
 * 1 + (i mod 4) values, 3 qahrs_quat_rows13 of q = {a_i, b_i, a_i+1, b_i+1}: entry i mod 6,
 * 5 qahrs_block_scale16 of n_i = 1 + (i mod 6) values a_(i+t), bits = 1 + (i / 6) mod 15:
 * checksum sum_t (2t + 1) out_t (mod 2^32; any single wrong mantissa changes it),
 * 6 qahrs_rsqrt_mant_fast(a_i | 2^30), 7 qahrs_rsqrt_mant(a_i | 2^30), 8 qahrs_vec3_unit_q30 of
 * {a_i >> (b_i & 31), b_i, a_i+1 >> (b_i+1 & 31)}: checksum of u (odd weights) + 7 * status,
 * 9 qahrs_quat_renormalize of {a_i, b_i, a_i+1, b_i+1}: checksum of q (odd weights),
 * 10 qahrs_quat_rows13_grad with q = 16-bit halves of a_i, b_i, uv = halves of a_i+1, b_i+1,
 * a_i+2, with_v = i & 1: checksum of g (odd weights),
 * 12 qahrs_grad_step with g = {a_i, b_i, a_i+1, b_i+1} (all four = a_i when i mod 7 = 3; g_0 = 1
 * for an all-zero g from the operands; g = 0 when i mod 61 = 7), bdt = a_i+2: checksum of step
 * (odd weights),
 * 13 qahrs_quat_to_q15 of q = {a_i, b_i, a_i+1, b_i+1}: checksum of the four (odd weights),
 * 16 qahrs_quat_add_gyro16 with hdt = 2^16 and lim = 2^30 - 1, so that theta = w exactly (the
 * body qahrs_quat_add_dtheta16_c on any t of its domain), q, qs, step as op 18,
 * w_j = {a_i+2, b_i+2, a_i+3} sign-extended from bit 30 ([-2^30, 2^30)): checksum of q,
 * 17 qahrs_quat_renormalize_near, operands and checksum as op 9,
 * 18 qahrs_quat_add_gyro16 with q = {a_i, b_i, a_i+1, b_i+1}, qs = 16-bit halves of b_i+3, a_i+4,
 * step = {b_i+4, a_i+5, b_i+5, a_i+6} when i & 1, else NULL, w = {a_i+2, b_i+2, a_i+3},
 * hdt = b_i+5 >> (2 + (b_i+5 & 15)) (unsigned), lim = a_i+5 >> max(1, bitlength(hdt) - 13)
 * (unsigned; so that lim hdt / 2^16 < 2^29, inside the kernel's domain): checksum of q (odd
 * weights). (Ops 11, 14 and 15, the kernels of qahrs_quat_add_dtheta, qahrs_marg_objective and
 * qahrs_vec3_unit_q30_24, went with those functions on 2026-12-21; the numbers stay free.)
 * Ops 40..42 (gradient path, fw_grad_ops() below): 40 qahrs_imu_objective with
 * q = {a_i, b_i, a_i+1, b_i+1}, a = {a_i+2, b_i+2, a_i+3}: checksum of fg (odd weights),
 * 41 qahrs_vec3_prep, operands as op 8: checksum of c, n28 (odd weights) + 9 * status,
 * 42 qahrs_marg_objective_l with q, a as op 40 and p = {{b_i+3, a_i+4, b_i+4}, a_i+5 | 2^26}
 * (the domain n28 >= 2^26; odd i: p = qahrs_vec3_prep of that vector if not zero, a realistic
 * c and n28): checksum of the six outputs,
 * 43 qahrs_sqrt_q30_nr(a_i), 44 qahrs_vec3_unit_nr, operands and checksum as op 8,
 * 45 qahrs_acc_mul24 with p, q = a_i, b_i sign-extended from bit 23 (the domain [-2^23, 2^23))
 * and s = {a_i+1, b_i+1}: checksum lo + 3 hi of the sum.
 */
#include <stdint.h>

#include "qahrs_avrsim_fw.h"

#include "qahrs/qahrs_vec.h"

#define KFW_BATCH 64

volatile uint8_t g_op;
volatile uint8_t g_n;
volatile uint8_t g_kernels; /* 1 when built with the assembly kernels */
volatile int32_t g_a[KFW_BATCH];
volatile int32_t g_b[KFW_BATCH];
volatile int32_t g_r[KFW_BATCH];

/* The gradient-path ops 40..42 (see the header); element i of a batch of n. */
static int32_t fw_grad_ops(uint8_t op, uint8_t i, uint8_t n)
{
#define KFW_AT(k) ((uint8_t)((i + (k)) % n))
    const qahrs_quat_t q = {g_a[i], g_b[i], g_a[KFW_AT(1u)], g_b[KFW_AT(1u)]};
    const int32_t va[3] = {g_a[KFW_AT(2u)], g_b[KFW_AT(2u)], g_a[KFW_AT(3u)]};
    uint32_t sum = 0;
    if (op == 40) {
        int32_t fg[3];
        QAHRS_AVRSIM_START();
        qahrs_imu_objective(&q, va, fg);
        QAHRS_AVRSIM_STOP();
        for (uint8_t t = 0; t < 3u; t++) {
            sum += (uint32_t)(2u * t + 1u) * (uint32_t)fg[t];
        }
    } else if (op == 41) {
        const uint8_t j = (uint8_t)(i + 1u < n ? i + 1u : 0u);
        const qahrs_vec3_t v = {g_a[i] >> ((uint32_t)g_b[i] & 31u), g_b[i],
                                g_a[j] >> ((uint32_t)g_b[j] & 31u)};
        qahrs_vec3_prep_t p;
        QAHRS_AVRSIM_START();
        const int rc = qahrs_vec3_prep(&v, &p);
        QAHRS_AVRSIM_STOP();
        sum = (uint32_t)p.c[0] + 3u * (uint32_t)p.c[1] + 5u * (uint32_t)p.c[2] + 7u * p.n28 +
              9u * (uint32_t)rc;
    } else if (op == 44) {
        const uint8_t j = (uint8_t)(i + 1u < n ? i + 1u : 0u);
        const qahrs_vec3_t v = {g_a[i] >> ((uint32_t)g_b[i] & 31u), g_b[i],
                                g_a[j] >> ((uint32_t)g_b[j] & 31u)};
        int32_t u[3];
        QAHRS_AVRSIM_START();
        const int rc = qahrs_vec3_unit_nr(&v, u);
        QAHRS_AVRSIM_STOP();
        sum = (uint32_t)u[0] + 3u * (uint32_t)u[1] + 5u * (uint32_t)u[2] + 7u * (uint32_t)rc;
    } else if (op == 45) {
        const int32_t x = (int32_t)((uint32_t)g_a[i] << 8) >> 8;
        const int32_t y = (int32_t)((uint32_t)g_b[i] << 8) >> 8;
        qahrs_sum64_t sm = {(uint32_t)g_a[KFW_AT(1u)], g_b[KFW_AT(1u)]};
        QAHRS_AVRSIM_START();
        qahrs_acc_mul24(&sm, &x, &y);
        QAHRS_AVRSIM_STOP();
        sum = sm.lo + 3u * (uint32_t)sm.hi;
    } else if (op == 43) {
        QAHRS_AVRSIM_START();
        sum = (uint32_t)qahrs_sqrt_q30_nr(g_a[i]);
        QAHRS_AVRSIM_STOP();
    } else if (op == 42) {
        qahrs_vec3_prep_t p = {{g_b[KFW_AT(3u)], g_a[KFW_AT(4u)], g_b[KFW_AT(4u)]},
                               (uint32_t)g_a[KFW_AT(5u)] | 0x04000000u};
        if (i & 1u) {
            const qahrs_vec3_t v = {p.c[0], p.c[1], p.c[2]};
            qahrs_vec3_prep_t pp;
            if (qahrs_vec3_prep(&v, &pp) == 0) {
                p = pp;
            }
        }
        int32_t fv[6];
        QAHRS_AVRSIM_START();
        qahrs_marg_objective_l(&q, va, &p, fv);
        QAHRS_AVRSIM_STOP();
        for (uint8_t t = 0; t < 6u; t++) {
            sum += (uint32_t)(2u * t + 1u) * (uint32_t)fv[t];
        }
    }
#undef KFW_AT
    return (int32_t)sum;
}

int main(void)
{
#if defined(QAHRS_AVR_KERNELS)
    g_kernels = 1;
#endif
    QAHRS_AVRSIM_CALIBRATE();
    for (;;) {
        QAHRS_AVRSIM_COMMAND(1);
        uint8_t op = g_op;
        uint8_t n = g_n;
        if (op == 0 || n > KFW_BATCH) {
            break;
        }
        for (uint8_t i = 0; i < n; i++) {
            int32_t a = g_a[i], b = g_b[i], r = 0;
            if (op >= 40u) {
                r = fw_grad_ops(op, i, n);
            } else if (op == 1) {
                QAHRS_AVRSIM_START();
                r = qahrs_mul_q30_24(a, b);
                QAHRS_AVRSIM_STOP();
            } else if (op == 2) {
                const uint8_t j = (uint8_t)(i + 1u < n ? i + 1u : 0u);
                const int32_t v[4] = {a, b, g_a[j], g_b[j]};
                const uint8_t k = (uint8_t)(1u + (i & 3u));
                QAHRS_AVRSIM_START();
                r = (int32_t)qahrs_sumsq_q28(v, k);
                QAHRS_AVRSIM_STOP();
            } else if (op == 3) {
                const uint8_t j = (uint8_t)(i + 1u < n ? i + 1u : 0u);
                const qahrs_quat_t q = {a, b, g_a[j], g_b[j]};
                int32_t rr[6];
                QAHRS_AVRSIM_START();
                qahrs_quat_rows13(&q, rr);
                QAHRS_AVRSIM_STOP();
                /* all six entries, weighted (mod 2^32), as the host computes them */
                uint32_t sum = 0;
                for (uint8_t t = 0; t < 6u; t++) {
                    sum += (uint32_t)(2u * t + 1u) * (uint32_t)rr[t];
                }
                r = (int32_t)sum;
            } else if (op == 5) {
                int32_t in[6];
                int16_t out[6];
                const uint8_t k = (uint8_t)(1u + i % 6u), bits = (uint8_t)(1u + (i / 6u) % 15u);
                for (uint8_t t = 0; t < k; t++) {
                    in[t] = g_a[(uint8_t)((i + t) % n)];
                }
                QAHRS_AVRSIM_START();
                qahrs_block_scale16(in, out, k, bits);
                QAHRS_AVRSIM_STOP();
                uint32_t sum = 0;
                for (uint8_t t = 0; t < k; t++) {
                    sum += (uint32_t)(2u * t + 1u) * (uint32_t)(int32_t)out[t];
                }
                r = (int32_t)sum;
            } else if (op == 6) {
                QAHRS_AVRSIM_START();
                r = qahrs_rsqrt_mant_fast((uint32_t)a | 0x40000000u);
                QAHRS_AVRSIM_STOP();
            } else if (op == 8) {
                const uint8_t j = (uint8_t)(i + 1u < n ? i + 1u : 0u);
                const qahrs_vec3_t v = {a >> ((uint32_t)b & 31u), b,
                                        g_a[j] >> ((uint32_t)g_b[j] & 31u)};
                int32_t u[3];
                QAHRS_AVRSIM_START();
                const int rc = qahrs_vec3_unit_q30(&v, u);
                QAHRS_AVRSIM_STOP();
                r = (int32_t)((uint32_t)u[0] + 3u * (uint32_t)u[1] + 5u * (uint32_t)u[2] +
                              7u * (uint32_t)rc);
            } else if (op == 9) {
                const uint8_t j = (uint8_t)(i + 1u < n ? i + 1u : 0u);
                qahrs_quat_t q = {a, b, g_a[j], g_b[j]};
                QAHRS_AVRSIM_START();
                qahrs_quat_renormalize(&q);
                QAHRS_AVRSIM_STOP();
                r = (int32_t)((uint32_t)q.w + 3u * (uint32_t)q.x + 5u * (uint32_t)q.y +
                              7u * (uint32_t)q.z);
            } else if (op == 17) {
                const uint8_t j = (uint8_t)(i + 1u < n ? i + 1u : 0u);
                qahrs_quat_t q = {a, b, g_a[j], g_b[j]};
                QAHRS_AVRSIM_START();
                qahrs_quat_renormalize_near(&q);
                QAHRS_AVRSIM_STOP();
                r = (int32_t)((uint32_t)q.w + 3u * (uint32_t)q.x + 5u * (uint32_t)q.y +
                              7u * (uint32_t)q.z);
            } else if (op == 10) {
                const uint8_t j = (uint8_t)((i + 1u) % n), k = (uint8_t)((i + 2u) % n);
                const int32_t aj = g_a[j], bj = g_b[j], ak = g_a[k];
                const int16_t q[4] = {(int16_t)a, (int16_t)(a >> 16), (int16_t)b,
                                      (int16_t)(b >> 16)};
                const int16_t uv[6] = {(int16_t)aj, (int16_t)(aj >> 16),
                                       (int16_t)bj, (int16_t)(bj >> 16),
                                       (int16_t)ak, (int16_t)(ak >> 16)};
                int32_t g[4];
                QAHRS_AVRSIM_START();
                qahrs_quat_rows13_grad(q, uv, g, (uint8_t)(i & 1u));
                QAHRS_AVRSIM_STOP();
                r = (int32_t)((uint32_t)g[0] + 3u * (uint32_t)g[1] + 5u * (uint32_t)g[2] +
                              7u * (uint32_t)g[3]);
            } else if (op == 16) {
#define KFW_AT(k) ((uint8_t)((i + (k)) % n))
#define KFW_T30(v) ((int32_t)((uint32_t)(v) << 1) >> 1)
                qahrs_quat_t q = {a, b, g_a[KFW_AT(1u)], g_b[KFW_AT(1u)]};
                const int32_t qh = g_b[KFW_AT(3u)], qh2 = g_a[KFW_AT(4u)];
                const int16_t qs[4] = {(int16_t)qh, (int16_t)(qh >> 16), (int16_t)qh2,
                                       (int16_t)(qh2 >> 16)};
                const qahrs_vec3_t w = {KFW_T30(g_a[KFW_AT(2u)]), KFW_T30(g_b[KFW_AT(2u)]),
                                        KFW_T30(g_a[KFW_AT(3u)])};
                const int32_t st[4] = {g_b[KFW_AT(4u)], g_a[KFW_AT(5u)], g_b[KFW_AT(5u)],
                                       g_a[KFW_AT(6u)]};
#undef KFW_T30
#undef KFW_AT
                QAHRS_AVRSIM_START();
                qahrs_quat_add_gyro16(&q, qs, &w, (i & 1u) ? st : NULL, 0x10000L, 0x3FFFFFFFL);
                QAHRS_AVRSIM_STOP();
                r = (int32_t)((uint32_t)q.w + 3u * (uint32_t)q.x + 5u * (uint32_t)q.y +
                              7u * (uint32_t)q.z);
            } else if (op == 18) {
#define KFW_AT(k) ((uint8_t)((i + (k)) % n))
                qahrs_quat_t q = {a, b, g_a[KFW_AT(1u)], g_b[KFW_AT(1u)]};
                const int32_t qh = g_b[KFW_AT(3u)], qh2 = g_a[KFW_AT(4u)];
                const int16_t qs[4] = {(int16_t)qh, (int16_t)(qh >> 16), (int16_t)qh2,
                                       (int16_t)(qh2 >> 16)};
                const qahrs_vec3_t w = {g_a[KFW_AT(2u)], g_b[KFW_AT(2u)], g_a[KFW_AT(3u)]};
                const uint32_t hb = (uint32_t)g_b[KFW_AT(5u)];
                const uint32_t hdt = hb >> (2u + (hb & 15u));
                const uint8_t k = (uint8_t)(32u - qahrs_clz32(hdt));
                const uint8_t sh = (uint8_t)(k > 14u ? k - 13u : 1u);
                const int32_t hl[2] = {(int32_t)hdt, (int32_t)((uint32_t)g_a[KFW_AT(5u)] >> sh)};
                const int32_t st[4] = {g_b[KFW_AT(4u)], g_a[KFW_AT(5u)], g_b[KFW_AT(5u)],
                                       g_a[KFW_AT(6u)]};
#undef KFW_AT
                QAHRS_AVRSIM_START();
                qahrs_quat_add_gyro16(&q, qs, &w, (i & 1u) ? st : NULL, hl[0], hl[1]);
                QAHRS_AVRSIM_STOP();
                r = (int32_t)((uint32_t)q.w + 3u * (uint32_t)q.x + 5u * (uint32_t)q.y +
                              7u * (uint32_t)q.z);
            } else if (op == 12) {
                const uint8_t j = (uint8_t)((i + 1u) % n);
                int32_t g[4] = {a, b, g_a[j], g_b[j]}, st[4];
                if (i % 7u == 3u) {
                    g[1] = g[2] = g[3] = a;
                }
                if ((g[0] | g[1] | g[2] | g[3]) == 0) {
                    g[0] = 1;
                }
                if (i % 61u == 7u) { /* g = 0: step = 0 */
                    g[0] = g[1] = g[2] = g[3] = 0;
                }
                const int32_t bdt = g_a[(uint8_t)((i + 2u) % n)];
                QAHRS_AVRSIM_START();
                qahrs_grad_step(g, bdt, st);
                QAHRS_AVRSIM_STOP();
                r = (int32_t)((uint32_t)st[0] + 3u * (uint32_t)st[1] + 5u * (uint32_t)st[2] +
                              7u * (uint32_t)st[3]);
            } else if (op == 13) {
                const uint8_t j = (uint8_t)((i + 1u) % n);
                const qahrs_quat_t q = {a, b, g_a[j], g_b[j]};
                int16_t o[4];
                QAHRS_AVRSIM_START();
                qahrs_quat_to_q15(&q, o);
                QAHRS_AVRSIM_STOP();
                r = (int32_t)((uint32_t)(int32_t)o[0] + 3u * (uint32_t)(int32_t)o[1] +
                              5u * (uint32_t)(int32_t)o[2] + 7u * (uint32_t)(int32_t)o[3]);
            } else if (op == 7) {
                QAHRS_AVRSIM_START();
                r = qahrs_rsqrt_mant((uint32_t)a | 0x40000000u);
                QAHRS_AVRSIM_STOP();
            }
            g_r[i] = r;
        }
    }
    QAHRS_AVRSIM_DONE();
    for (;;) {
    }
}
