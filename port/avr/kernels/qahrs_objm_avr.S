/*
 * qahrs_objm_avr.S: AVR kernel for qahrs_marg_objective (C reference qahrs_marg_objective_c in
 * lib/include/qahrs/qahrs_vec.h), the objective values of the Madgwick MARG step and their
 * Jacobian weights, the same operations in the same order without the C glue:
 *   r = rows 1 and 3 of R(q) (qahrs_quat_rows13_avr, written into fv as scratch)
 *   bz = sum mul_q30_24(r3_j, m_j), bx = qahrs_sqrt_q30(2^30 - mul_q30(bz, bz))
 *   bx15, bz15 = qahrs_q30_to_q15(bx, bz)
 *   fb_i = ((mul_q30_24(bx, r1_i) + mul_q30_24(bz, r3_i)) >> 2) - (m_i >> 2)
 *   fv_i = mul_q15x32(fb_i, bz15) + (r3_i >> 2) - (a_i >> 2),  fv_3+i = mul_q15x32(fb_i, bx15)
 * (modulo 2^32; the product kernels of this directory and the C qahrs_sqrt_q30). fv[i] holds
 * r1_i, then mul_q30_24(bx, r1_i), then fb_i, then the result; fv[3 + i] holds r3_i until v_i.
 * Bit-exact with the C reference (checked in simavr by tests/core/test_core_kernels_avr).
 *
 * avr-gcc ABI: q r25:r24, a r23:r22, m r21:r20, fv r19:r18. r2..r17, r28, r29 are pushed.
 */

#define BX0 r6             /* bx: r9:r6 */
#define BX2 r8
#define BZ0 r10            /* bz: r13:r10 */
#define BZ2 r12

/* r21:r18 = [ptr + off] >> 2 (arithmetic) */
.macro LD4SAR2 ptr, off
    ldd  r18, \ptr+\off
    ldd  r19, \ptr+\off+1
    ldd  r20, \ptr+\off+2
    ldd  r21, \ptr+\off+3
    asr  r21
    ror  r20
    ror  r19
    ror  r18
    asr  r21
    ror  r20
    ror  r19
    ror  r18
.endm

.macro LDB off
    ldd  r18, Y+\off
    ldd  r19, Y+\off+1
    ldd  r20, Y+\off+2
    ldd  r21, Y+\off+3
.endm

.macro ST4 off
    std  Y+\off, r22
    std  Y+\off+1, r23
    std  Y+\off+2, r24
    std  Y+\off+3, r25
.endm

.macro ADD4
    add  r22, r18
    adc  r23, r19
    adc  r24, r20
    adc  r25, r21
.endm

.macro SUB4
    sub  r22, r18
    sbc  r23, r19
    sbc  r24, r20
    sbc  r25, r21
.endm

/* bz (+)= mul_q30_24(r3_j, m_j) */
.macro BZTERM j, first
    ldd  r22, Y+12+4*\j
    ldd  r23, Y+13+4*\j
    ldd  r24, Y+14+4*\j
    ldd  r25, Y+15+4*\j
    movw r30, r4
    ldd  r18, Z+4*\j
    ldd  r19, Z+4*\j+1
    ldd  r20, Z+4*\j+2
    ldd  r21, Z+4*\j+3
    call qahrs_mul_q30_24_avr
.if \first
    movw r10, r22
    movw r12, r24
.else
    add  r10, r22
    adc  r11, r23
    adc  r12, r24
    adc  r13, r25
.endif
.endm

/* component i of u (fv[i]) and v (fv[3 + i]) */
.macro OBJ i
    movw r22, BX0          /* mul_q30_24(bx, r1_i) -> fv[i] */
    movw r24, BX2
    LDB  4*\i
    call qahrs_mul_q30_24_avr
    ST4  4*\i
    movw r22, BZ0          /* + mul_q30_24(bz, r3_i) */
    movw r24, BZ2
    LDB  12+4*\i
    call qahrs_mul_q30_24_avr
    LDB  4*\i
    ADD4
    asr  r25               /* >> 2 */
    ror  r24
    ror  r23
    ror  r22
    asr  r25
    ror  r24
    ror  r23
    ror  r22
    movw r30, r4           /* - (m_i >> 2): fb_i */
    LD4SAR2 Z, 4*\i
    SUB4
    ST4  4*\i
    movw r20, r16          /* u_i = mul_q15x32(fb_i, bz15) + (r3_i >> 2) - (a_i >> 2) */
    call qahrs_mul_q15x32_avr
    LD4SAR2 Y, 12+4*\i
    ADD4
    movw r30, r2
    LD4SAR2 Z, 4*\i
    SUB4
    LDB  4*\i              /* fb_i back, u_i out */
    ST4  4*\i
    movw r22, r18
    movw r24, r20
    movw r20, r14          /* v_i = mul_q15x32(fb_i, bx15) */
    call qahrs_mul_q15x32_avr
    ST4  12+4*\i
.endm

    .section .text.qahrs_marg_objective_avr,"ax",@progbits
/* Local routine: r25:r24 = qahrs_q30_to_q15(r25:r22) = sat16(floor(x / 2^15) + bit 14 of x);
 * clobbers r18, r19, r22, r23, T. */
q15:
    bst  r23, 6            /* bit 14 */
    lsl  r23               /* [r18 r25 r24] = x >> 15 (24-bit signed) */
    rol  r24
    rol  r25
    sbc  r18, r18
    brtc 1f
    subi r24, 0xFF         /* + 1 */
    sbci r25, 0xFF
    sbci r18, 0xFF
1:
    mov  r19, r25          /* fits in int16 iff r18 is the sign extension of r25 */
    lsl  r19
    sbc  r19, r19
    cp   r19, r18
    breq 2f
    ldi  r24, 0xFF         /* saturate by the sign */
    ldi  r25, 0x7F
    sbrs r18, 7
    rjmp 2f
    ldi  r24, 0x00
    ldi  r25, 0x80
2:
    ret

    .global qahrs_marg_objective_avr
    .type qahrs_marg_objective_avr, @function
qahrs_marg_objective_avr:
    push r2
    push r3
    push r4
    push r5
    push r6
    push r7
    push r8
    push r9
    push r10
    push r11
    push r12
    push r13
    push r14
    push r15
    push r16
    push r17
    push r28
    push r29
    movw r2, r22           /* a */
    movw r4, r20           /* m */
    movw r28, r18          /* Y = fv */
    movw r22, r18          /* rows 1 and 3 of R(q) into fv */
    call qahrs_quat_rows13_avr
    BZTERM 0, 1
    BZTERM 1, 0
    BZTERM 2, 0
    movw r22, BZ0          /* bx = sqrt_q30(2^30 - mul_q30(bz, bz)) */
    movw r24, BZ2
    movw r18, BZ0
    movw r20, BZ2
    call qahrs_mul_q30_avr
    com  r25
    com  r24
    com  r23
    neg  r22
    sbci r23, 0xFF
    sbci r24, 0xFF
    sbci r25, 0xFF
    subi r25, 0xC0
    call qahrs_sqrt_q30
    movw BX0, r22
    movw BX2, r24
    rcall q15              /* bx15 */
    movw r14, r24
    movw r22, BZ0
    movw r24, BZ2
    rcall q15              /* bz15 */
    movw r16, r24
    OBJ 0
    OBJ 1
    OBJ 2
    pop  r29
    pop  r28
    pop  r17
    pop  r16
    pop  r15
    pop  r14
    pop  r13
    pop  r12
    pop  r11
    pop  r10
    pop  r9
    pop  r8
    pop  r7
    pop  r6
    pop  r5
    pop  r4
    pop  r3
    pop  r2
    ret
    .size qahrs_marg_objective_avr, .-qahrs_marg_objective_avr
