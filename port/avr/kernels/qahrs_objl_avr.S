/*
 * qahrs_objl_avr.S: AVR kernel for qahrs_marg_objective_l (C reference qahrs_marg_objective_l_c in
 * lib/include/qahrs/qahrs_vec.h), the Madgwick MARG objective values and Jacobian weights from
 * the unnormalised field c of qahrs_vec3_prep (struct: c[3] at +0, n28 at +12), scaled by
 * L^2 / 4 (L = |c|), the same operations in the same order without the C glue:
 *   r = rows 1 and 3 of R(q) (qahrs_quat_rows13_avr, written into fv as scratch)
 *   bz = sum mul_q30_24(r3_j, c_j), bzh = bz >> 1, bxh = qahrs_sqrt_q30(n28 - mul_q30(bzh, bzh)),
 *   bx = 2 bxh, bxh15, bzh15 = qahrs_q30_to_q15(bxh, bzh), l4 = bits 15..30 of n28
 *   fb_i = ((mul_q30_24(bx, r1_i) + mul_q30_24(bz, r3_i)) >> 3) - (c_i >> 3)
 *   fv_i = mul_q15x32(fg_i, l4) + mul_q15x32(fb_i, bzh15), fg_i = (r3_i >> 2) - (a_i >> 2),
 *   fv_3+i = mul_q15x32(fb_i, bxh15)
 * (modulo 2^32; the product kernels of this directory and the C qahrs_sqrt_q30). fv[i] holds
 * r1_i, then mul_q30_24(bx, r1_i), then fb_i, then the result; fv[3 + i] holds r3_i, then
 * mul_q15x32(fg_i, l4), then v_i. Bit-exact with the C reference (checked in simavr by
 * tests/core/test_core_kernels_avr, op 18).
 *
 * avr-gcc ABI: q r25:r24, a r23:r22, p r21:r20, fv r19:r18. r2..r17, r28, r29 are pushed.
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

.macro LD4SAR3 ptr, off
    LD4SAR2 \ptr, \off
    asr  r21
    ror  r20
    ror  r19
    ror  r18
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
    asr  r25               /* >> 3 */
    ror  r24
    ror  r23
    ror  r22
    asr  r25
    ror  r24
    ror  r23
    ror  r22
    asr  r25
    ror  r24
    ror  r23
    ror  r22
    movw r30, r4           /* - (c_i >> 3): fb_i -> fv[i] */
    LD4SAR3 Z, 4*\i
    SUB4
    ST4  4*\i
    LD4SAR2 Y, 12+4*\i     /* fg_i = (r3_i >> 2) - (a_i >> 2) */
    movw r22, r18
    movw r24, r20
    movw r30, r2
    LD4SAR2 Z, 4*\i
    SUB4
    movw r30, r4           /* l4 = bits 15..30 of n28 */
    ldd  r19, Z+13
    ldd  r20, Z+14
    ldd  r21, Z+15
    lsl  r19
    rol  r20
    rol  r21
    call qahrs_mul_q15x32_avr  /* mul_q15x32(fg_i, l4) -> fv[3 + i] */
    ST4  12+4*\i
    LDB  4*\i              /* + mul_q15x32(fb_i, bzh15) */
    movw r22, r18
    movw r24, r20
    movw r20, r16
    call qahrs_mul_q15x32_avr
    LDB  12+4*\i
    ADD4
    LDB  4*\i              /* fb_i back, u_i out */
    ST4  4*\i
    movw r22, r18
    movw r24, r20
    movw r20, r14          /* v_i = mul_q15x32(fb_i, bxh15) */
    call qahrs_mul_q15x32_avr
    ST4  12+4*\i
.endm

    .section .text.qahrs_marg_objective_l_avr,"ax",@progbits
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

    .global qahrs_marg_objective_l_avr
    .type qahrs_marg_objective_l_avr, @function
qahrs_marg_objective_l_avr:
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
    movw r4, r20           /* p (c at +0, n28 at +12) */
    movw r28, r18          /* Y = fv */
    movw r22, r18          /* rows 1 and 3 of R(q) into fv */
    call qahrs_quat_rows13_avr
    BZTERM 0, 1
    BZTERM 1, 0
    BZTERM 2, 0
    movw r22, BZ0          /* bzh = bz >> 1; bxh = sqrt_q30(n28 - mul_q30(bzh, bzh)) */
    movw r24, BZ2
    asr  r25
    ror  r24
    ror  r23
    ror  r22
    movw r18, r22
    movw r20, r24
    call qahrs_mul_q30_avr
    movw r30, r4
    ldd  r18, Z+12
    ldd  r19, Z+13
    ldd  r20, Z+14
    ldd  r21, Z+15
    sub  r18, r22
    sbc  r19, r23
    sbc  r20, r24
    sbc  r21, r25
    movw r22, r18
    movw r24, r20
    call qahrs_sqrt_q30
    movw BX0, r22          /* bxh */
    movw BX2, r24
    rcall q15              /* bxh15 */
    movw r14, r24
    lsl  r6                /* bx = 2 bxh */
    rol  r7
    rol  r8
    rol  r9
    movw r22, BZ0
    movw r24, BZ2
    asr  r25
    ror  r24
    ror  r23
    ror  r22
    rcall q15              /* bzh15 */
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
    .size qahrs_marg_objective_l_avr, .-qahrs_marg_objective_l_avr
