/*
 * qahrs_renorm_avr.S: AVR kernel for qahrs_quat_renormalize (lib/src/qahrs_vec.c; the C function
 * is the reference), the same steps without the C glue:
 *   n28 = qahrs_sumsq_q28(q, 4), d28 = n28 - 2^28 (int32, wrapping)
 *   -2^21 < d28 < 2^21:  d = d28 * 4, d2 = mul_q30(d, d), d3 = mul_q30(d2, d),
 *                        kk = 2^30 - (d >> 1) + ((3 d2) >> 3) - ((5 d3) >> 4)
 *   otherwise:           kk = qahrs_inv_norm_q30(max(n28, 2^26))   (the C function)
 *   q_i = mul_q30(q_i, kk)
 * with the qahrs_sumsq_q28_avr and qahrs_mul_q30_avr kernels. Bit-exact with the C version
 * (checked in simavr by tests/core/test_core_kernels_avr).
 *
 * avr-gcc ABI: q in r25:r24. r8..r15, r28, r29 are pushed.
 */

/* r25:r22 = qahrs_mul_q30(r25:r22, r21:r18) */
#define MULQ30 call qahrs_mul_q30_avr

/* q[k] = mul_q30(q[k], kk = r15:r12), Y = q */
.macro SCALE k
    ldd  r22, Y+4*\k+0
    ldd  r23, Y+4*\k+1
    ldd  r24, Y+4*\k+2
    ldd  r25, Y+4*\k+3
    movw r18, r12
    movw r20, r14
    MULQ30
    std  Y+4*\k+0, r22
    std  Y+4*\k+1, r23
    std  Y+4*\k+2, r24
    std  Y+4*\k+3, r25
.endm

    .section .text.qahrs_quat_renormalize_avr,"ax",@progbits
    .global qahrs_quat_renormalize_avr
    .type qahrs_quat_renormalize_avr, @function
qahrs_quat_renormalize_avr:
    push r8
    push r9
    push r10
    push r11
    push r12
    push r13
    push r14
    push r15
    push r28
    push r29
    movw r28, r24          /* Y = q */
    ldi  r22, 4
    call qahrs_sumsq_q28_avr
    movw r8, r22           /* n28 */
    movw r10, r24
    /* series iff t = n28 - 2^28 + 2^21 is in (0, 2^22) */
    subi r24, 0xE0
    sbci r25, 0x0F
    tst  r25
    breq 2f
    rjmp 5f                /* (the series block is beyond a branch's reach) */
2:
    cpi  r24, 0x40
    brlo 3f
    rjmp 5f
3:
    or   r24, r23
    or   r24, r22
    brne 4f
    rjmp 5f
4:
    /* d = (n28 - 2^28) * 4 into r15:r12 */
    movw r12, r8
    movw r14, r10
    ldi  r18, 0x10
    sub  r15, r18
    lsl  r12
    rol  r13
    rol  r14
    rol  r15
    lsl  r12
    rol  r13
    rol  r14
    rol  r15
    movw r22, r12          /* d2 = mul_q30(d, d) into r11:r8 */
    movw r24, r14
    movw r18, r12
    movw r20, r14
    MULQ30
    movw r8, r22
    movw r10, r24
    movw r18, r12          /* d3 = mul_q30(d2, d) */
    movw r20, r14
    MULQ30
    movw r18, r22          /* r21:r18 = (5 d3) >> 4 */
    movw r20, r24
    lsl  r18
    rol  r19
    rol  r20
    rol  r21
    lsl  r18
    rol  r19
    rol  r20
    rol  r21
    add  r18, r22
    adc  r19, r23
    adc  r20, r24
    adc  r21, r25
    ldi  r26, 4
1:
    asr  r21
    ror  r20
    ror  r19
    ror  r18
    dec  r26
    brne 1b
    movw r22, r8           /* r25:r22 = (3 d2) >> 3 */
    movw r24, r10
    lsl  r22
    rol  r23
    rol  r24
    rol  r25
    add  r22, r8
    adc  r23, r9
    adc  r24, r10
    adc  r25, r11
    ldi  r26, 3
2:
    asr  r25
    ror  r24
    ror  r23
    ror  r22
    dec  r26
    brne 2b
    sub  r22, r18          /* - (5 d3) >> 4 */
    sbc  r23, r19
    sbc  r24, r20
    sbc  r25, r21
    asr  r15               /* - (d >> 1) */
    ror  r14
    ror  r13
    ror  r12
    sub  r22, r12
    sbc  r23, r13
    sbc  r24, r14
    sbc  r25, r15
    subi r25, 0xC0         /* + 2^30 */
    rjmp 8f
5:
    /* far from 1: kk = qahrs_inv_norm_q30(max(n28, 2^26)) */
    movw r22, r8
    movw r24, r10
    cpi  r25, 0x04
    brsh 6f
    clr  r22
    clr  r23
    clr  r24
    ldi  r25, 0x04
6:
    call qahrs_inv_norm_q30
8:
    movw r12, r22          /* kk */
    movw r14, r24
    SCALE 0
    SCALE 1
    SCALE 2
    SCALE 3
    pop  r29
    pop  r28
    pop  r15
    pop  r14
    pop  r13
    pop  r12
    pop  r11
    pop  r10
    pop  r9
    pop  r8
    ret
    .size qahrs_quat_renormalize_avr, .-qahrs_quat_renormalize_avr
