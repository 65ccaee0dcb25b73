/*
 * qahrs_unitnr_avr.S: AVR kernel for qahrs_vec3_unit_nr (lib/src/qahrs_vec.c; the C function is
 * the reference), the Madgwick filter's unit vector: the steps of qahrs_unit_avr.S with 24-bit
 * final products, the precise 1/sqrt inline and its last product as one 16 x 16 product
 * (qahrs_rsqrt_mant_nr16_c, qahrs_vec.h):
 *   m = OR |v_i|; m == 0 -> u = 0, return QAHRS_ERR_DEGENERATE (-3);
 *   z = clz(m); c_i = v_i >> 1 if z == 0, else v_i << (z - 1)   (largest |c| in [2^30, 2^31])
 *   n28 = qahrs_sumsq_q28(c, 3); k = clz(n28) & ~1 (0 or 2); m' = n28 << k
 *   y0 = rsqrt_mant_fast(m'), e = y0 - 2^15, x = m' >> 2, t1 = x + mul_q15x32(x, e),
 *   t2 = t1 + mul_q15x32(t1, e), d = 2^30 - t2, corr = (mulsu((d + 2) >> 2, y0) + 2^13) >> 14,
 *   y = sat((y0 << 15) + corr), kk = round(y / 2^(2 - k/2)), u_i = qahrs_mul_q30_24(c_i, kk)
 * c is kept in u[] between the steps; the squared norm is the qahrs_sumsq_avr.S loop inline, the
 * products are the kernels of this directory (the 24-bit one through its register entry). Its own section: the THF firmware, which uses
 * qahrs_vec3_unit_q30 only, does not keep it. Bit-exact with the C version (checked in simavr
 * by tests/core/test_core_kernels_avr, op 44: 120,000 vectors, 52,500 of them placed where a
 * one-LSB error of y or of the correction's rounding reaches u through the 24-bit products,
 * 7,500 at the saturation of y; a +2^8 mutation of the 2^13 rounding constant fails 1,230 of
 * them, 2 before the placed vectors, 2026-12-21: port/avr/kernels/README.md).
 *
 * avr-gcc ABI: v in r25:r24, u in r23:r22; int result in r25:r24. r12..r17, r28, r29 pushed.
 */

/* u_i = qahrs_mul_q30_24(c_i, kk) in place at Y + off (register entry, kk >> 8 in r21:r19) */
#include "qahrs_unit_scale.inc"
#include "qahrs_nr16.inc"

.macro UPROD24 off
    ldd  r23, Y+\off+1
    ldd  r18, Y+\off+2
    ldd  r22, Y+\off+3
    call qahrs_mul_q30_24_avr_regs
    std  Y+\off+0, r22
    std  Y+\off+1, r23
    std  Y+\off+2, r24
    std  Y+\off+3, r25
.endm

/* r15:r12 += qahrs_mul_q15x32(r15:r12, e = r17:r16) */
.macro ADD_TIMES_E
    movw r22, r12
    movw r24, r14
    movw r20, r16
    call qahrs_mul_q15x32_avr
    add  r12, r22
    adc  r13, r23
    adc  r14, r24
    adc  r15, r25
.endm

    .section .text.qahrs_vec3_unit_nr_avr,"ax",@progbits
    .global qahrs_vec3_unit_nr_avr
    .type qahrs_vec3_unit_nr_avr, @function
qahrs_vec3_unit_nr_avr:
    push r12
    push r13
    push r14
    push r15
    push r16
    push r17
    QAHRS_UNIT_SCALE_C     /* qahrs_unit_scale.inc: Z = v, Y = u, c_i into u[], Y = u again */
    movw r26, r28          /* n28 = qahrs_sumsq_q28(u, 3), inline (the qahrs_sumsq_avr.S loop) */
    ldi  r16, 3
    mov  r15, r16
    clr  r17
    clr  r18
    clr  r19
    movw r20, r18
31:
    ld   r22, X+
    ld   r23, X+
    ld   r24, X+
    ld   r25, X+
    sbrs r25, 7
    rjmp 32f
    com  r25                /* |c| = -c (INT32_MIN -> 2^31 as unsigned) */
    com  r24
    com  r23
    neg  r22
    sbci r23, 0xFF
    sbci r24, 0xFF
    sbci r25, 0xFF
32:
    /* acc += h^2, h = r25:r24 */
    mul  r24, r24
    add  r18, r0
    adc  r19, r1
    adc  r20, r17
    adc  r21, r17
    mul  r25, r25
    add  r20, r0
    adc  r21, r1
    mul  r24, r25
    add  r19, r0
    adc  r20, r1
    adc  r21, r17
    add  r19, r0
    adc  r20, r1
    adc  r21, r17
    /* t = h l + 2^14, bytes r30..r16 */
    mul  r24, r22            /* h0 l0 */
    mov  r30, r1
    ldi  r31, 0x40
    add  r30, r31
    clr  r31                /* clr keeps C */
    adc  r31, r17
    clr  r16
    mul  r24, r23            /* h0 l1 */
    add  r30, r0
    adc  r31, r1
    adc  r16, r17
    mul  r25, r22            /* h1 l0 */
    add  r30, r0
    adc  r31, r1
    adc  r16, r17
    mul  r25, r23            /* h1 l1 */
    add  r31, r0
    adc  r16, r1
    /* acc += t >> 15 = ((r16:r31:r30) << 1) >> 8 (t < 2^31: nothing above r16) */
    lsl  r30
    rol  r31
    rol  r16
    add  r18, r31
    adc  r19, r16
    adc  r20, r17
    adc  r21, r17
    dec  r15
    brne 31b
    movw r22, r18
    movw r24, r20
    clr  r1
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
    /* y = rsqrt_mant_nr16(m' = r25:r22) (T is kept: the kernels called do not touch it) */
    movw r12, r22          /* x = m' >> 2 */
    movw r14, r24
    lsr  r15
    ror  r14
    ror  r13
    ror  r12
    lsr  r15
    ror  r14
    ror  r13
    ror  r12
    call qahrs_rsqrt_mant_fast_avr
    movw r16, r24          /* e = y0 - 2^15 */
    subi r17, 0x80
    ADD_TIMES_E            /* t1 = x + x e */
    ADD_TIMES_E            /* t2 = t1 + t1 e */
    movw r22, r12          /* d = 2^30 - t2 (24 bits reach the result) */
    mov  r24, r14
    com  r24
    com  r23
    neg  r22
    sbci r23, 0xFF
    sbci r24, 0xFF
    subi r22, 0xFE         /* r' = low 16 bits of (d + 2) >> 2 */
    sbci r23, 0xFF
    sbci r24, 0xFF
    lsr  r24
    ror  r23
    ror  r22
    lsr  r24
    ror  r23
    ror  r22
    QAHRS_NR16_CORR_P      /* qahrs_nr16.inc: y0 = e + 2^15; r21:r18 = r' y0 + 2^13; r15 = 0 */
    mov  r12, r21          /* corr = P >> 14 in [r13 r12 r21 r20] */
    lsl  r12
    sbc  r12, r12
    lsl  r19
    rol  r20
    rol  r21
    rol  r12
    lsl  r19
    rol  r20
    rol  r21
    rol  r12
    mov  r13, r12
    lsl  r13
    sbc  r13, r13
    movw r24, r16          /* y0 << 15 */
    clr  r23
    lsr  r25
    ror  r24
    ror  r23
    clr  r22
    add  r22, r20          /* + corr */
    adc  r23, r21
    adc  r24, r12
    adc  r25, r13
    sbrs r25, 7            /* > 2^31 - 1 (unsigned): saturate */
    rjmp 23f
    ldi  r22, 0xFF
    ldi  r23, 0xFF
    ldi  r24, 0xFF
    ldi  r25, 0x7F
23:
    QAHRS_UNIT_KK_ROUND    /* qahrs_unit_scale.inc: kk = round(y / 2^(2 - k/2)) in r25:r22 */
    mov  r19, r23          /* kk >> 8 for the 24-bit products */
    mov  r20, r24
    mov  r21, r25
    UPROD24 0
    UPROD24 4
    UPROD24 8
    clr  r24               /* QAHRS_OK */
    clr  r25
90:
    pop  r29
    pop  r28
    pop  r17
    pop  r16
    pop  r15
    pop  r14
    pop  r13
    pop  r12
    ret
    .size qahrs_vec3_unit_nr_avr, .-qahrs_vec3_unit_nr_avr
