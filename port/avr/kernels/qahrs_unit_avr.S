/*
 * qahrs_unit_avr.S: AVR kernel for qahrs_vec3_unit_q30 (lib/src/qahrs_vec.c; the C function is
 * the reference), the same steps without the C glue:
 *   m = OR |v_i|; m == 0 -> u = 0, return QAHRS_ERR_DEGENERATE (-3);
 *   z = clz(m); c_i = v_i >> 1 if z == 0, else v_i << (z - 1)   (largest |c| in [2^30, 2^31])
 *   n28 = qahrs_sumsq_q28(c, 3)          (in [2^28, 3.01 2^30): clz(n28) is 0..3)
 *   kk = qahrs_inv_norm_q30(n28): k = clz(n28) & ~1 (0 or 2), y = qahrs_rsqrt_mant(n28 << k),
 *        kk = round(y / 2^(2 - k/2)) (half up)
 *   u_i = qahrs_mul_q30(c_i, kk); return 0
 * (Until 2026-12-21 a second entry, qahrs_vec3_unit_q30_24_avr, took 24-bit final products; the
 * Madgwick filter uses qahrs_unitnr_avr.S since, and the entry went with its C function.)
 * c is kept in u[] (the caller's output) between the steps; the products and rsqrt are the
 * qahrs_sumsq_q28_avr, qahrs_rsqrt_mant_avr and qahrs_mul_q30_avr kernels. Bit-exact with the C
 * version (checked in simavr by tests/core/test_core_kernels_avr).
 *
 * avr-gcc ABI: v in r25:r24, u in r23:r22; int result in r25:r24. r12..r15, r28, r29 pushed.
 */

/* u_i = qahrs_mul_q30(c_i, kk = r15:r12) in place at Y + off */
#include "qahrs_unit_scale.inc"

.macro UPROD off
    ldd  r22, Y+\off+0
    ldd  r23, Y+\off+1
    ldd  r24, Y+\off+2
    ldd  r25, Y+\off+3
    movw r18, r12
    movw r20, r14
    call qahrs_mul_q30_avr
    std  Y+\off+0, r22
    std  Y+\off+1, r23
    std  Y+\off+2, r24
    std  Y+\off+3, r25
.endm

    .section .text.qahrs_vec3_unit_q30_avr,"ax",@progbits
    .global qahrs_vec3_unit_q30_avr
    .type qahrs_vec3_unit_q30_avr, @function
qahrs_vec3_unit_q30_avr:
    push r12
    push r13
    push r14
    push r15
    QAHRS_UNIT_SCALE_C     /* qahrs_unit_scale.inc: Z = v, Y = u, c_i into u[], Y = u again */
    movw r24, r28          /* n28 = qahrs_sumsq_q28(u, 3) */
    ldi  r22, 3
    call qahrs_sumsq_q28_avr
    /* k = 2 when n28 < 2^30 (clz 2 or 3): n28 << 2 */
    clt
    cpi  r25, 0x40
    brsh 21f
    set
    lsl  r22
    rol  r23
    rol  r24
    rol  r25
    lsl  r22
    rol  r23
    rol  r24
    rol  r25
21:
    call qahrs_rsqrt_mant_avr   /* y (T flag is kept: the kernels do not touch SREG.T) */
    QAHRS_UNIT_KK_ROUND    /* qahrs_unit_scale.inc: kk = round(y / 2^(2 - k/2)) in r25:r22 */
    movw r12, r22          /* kk */
    movw r14, r24
    /* u_i = qahrs_mul_q30(c_i, kk) in place */
    UPROD 0
    UPROD 4
    UPROD 8
    clr  r24               /* QAHRS_OK */
    clr  r25
90:
    pop  r29
    pop  r28
    pop  r15
    pop  r14
    pop  r13
    pop  r12
    ret
    .size qahrs_vec3_unit_q30_avr, .-qahrs_vec3_unit_q30_avr
