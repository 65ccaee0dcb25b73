/*
 * qahrs_renorm_avr.S: AVR kernel for qahrs_quat_renormalize (lib/src/qahrs_vec.c; the C function
 * is the reference), the same steps without the C glue:
 *   n28 = qahrs_sumsq_q28(q, 4), d28 = n28 - 2^28 (int32, wrapping)
 *   -2^21 < d28 < 2^21:  d = d28 * 4, d2 = mul_q30(d, d), d3 = mul_q30(d2, d),
 *                        kk = 2^30 - (d >> 1) + ((3 d2) >> 3) - ((5 d3) >> 4)
 *   otherwise:           kk = qahrs_inv_norm_q30(max(n28, 2^26))   (the C function)
 *   q_i = mul_q30(q_i, kk)
 * Far branch: the qahrs_mul_q30_avr kernel. Series branch (the filter's, every step): shorter
 * products with the same results, because the operands are small:
 *   |d| <= 2^23 - 4 (24-bit signed), d2 in [0, 2^16], |d3| <= 2^9, so d2 and d3 are exact 32 x 24
 *   products (m32x24 below: floor((X E + 2^29) / 2^30), 12 byte products instead of 16);
 *   e = kk - 2^30 = (3 d2 >> 3) - (5 d3 >> 4) - (d >> 1) has |e| < 2^22 + 2^15 (24-bit signed, so
 *   it is computed modulo 2^24; 5 d3 fits 16 bits, 3 d2 < 2^18);
 *   mul_q30(q_i, kk) = floor((q_i 2^30 + q_i e + 2^29) / 2^30) = q_i + floor((q_i e + 2^29) / 2^30)
 *   (q_i 2^30 is a multiple of 2^30), taken modulo 2^32 like the C product: q_i + m32x24(q_i, e).
 * |q_i e| <= 2^31 (2^22 + 2^15) < 2^54, so bits 54.. of the product are its sign.
 * Bit-exact with the C version (checked in simavr by tests/core/test_core_kernels_avr).
 * Series branch 1,246 -> ~1,030 cycles per call (2026-12-21, that test's figures).
 *
 * avr-gcc ABI: q in r25:r24. r8..r17, r28, r29 are pushed.
 */

#define ZERO r19

/* q[k] += m32x24(q[k], e = r18:r16), Y = q */
.macro SCALE_E k
    ldd  r20, Y+4*\k+0
    ldd  r21, Y+4*\k+1
    ldd  r22, Y+4*\k+2
    ldd  r23, Y+4*\k+3
    rcall m32x24
    add  r24, r20
    adc  r25, r21
    adc  r26, r22
    adc  r27, r23
    std  Y+4*\k+0, r24
    std  Y+4*\k+1, r25
    std  Y+4*\k+2, r26
    std  Y+4*\k+3, r27
.endm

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
    push r16
    push r17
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
    /* d = (n28 - 2^28) * 4 into r15:r12: |d| <= 2^23 - 4, so r15 is the sign extension */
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
    movw r16, r12          /* E = d (24 bits) */
    mov  r18, r14
    movw r20, r12          /* X = d */
    movw r22, r14
    clr  ZERO
    rcall m32x24           /* d2 = mul_q30(d, d) in [0, 2^16] */
    movw r8, r24           /* d2 (low 3 bytes; the top byte is 0) */
    mov  r10, r26
    movw r20, r24          /* X = d2 */
    movw r22, r26
    rcall m32x24           /* d3 = mul_q30(d2, d), |d3| <= 2^9 */
    /* r21:r20 = (5 d3) >> 4 in 16 bits (|5 d3| <= 2,560) */
    movw r20, r24
    lsl  r20
    rol  r21
    lsl  r20
    rol  r21
    add  r20, r24
    adc  r21, r25
    asr  r21
    ror  r20
    asr  r21
    ror  r20
    asr  r21
    ror  r20
    asr  r21
    ror  r20
    /* r24:r22 = (3 d2) >> 3 in 24 bits (3 d2 < 2^18, not negative) */
    movw r22, r8
    mov  r24, r10
    lsl  r22
    rol  r23
    rol  r24
    add  r22, r8
    adc  r23, r9
    adc  r24, r10
    lsr  r24
    ror  r23
    ror  r22
    lsr  r24
    ror  r23
    ror  r22
    lsr  r24
    ror  r23
    ror  r22
    mov  r25, r21          /* - ((5 d3) >> 4), sign-extended */
    lsl  r25
    sbc  r25, r25
    sub  r22, r20
    sbc  r23, r21
    sbc  r24, r25
    asr  r14               /* - (d >> 1) */
    ror  r13
    ror  r12
    sub  r22, r12
    sbc  r23, r13
    sbc  r24, r14
    movw r16, r22          /* E = e = kk - 2^30, |e| < 2^22 + 2^15 */
    mov  r18, r24
    SCALE_E 0
    SCALE_E 1
    SCALE_E 2
    SCALE_E 3
    clr  r1
    rjmp 9f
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
9:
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
    ret

/*
 * m32x24 (local): r27:r24 = floor((X E + 2^29) / 2^30) for X = r23:r20 (signed 32 bits) and
 * E = r18:r16 (signed 24 bits), exact while |X E| < 2^54. Product scanning as in
 * qahrs_mul_avr.S (rolling 3-byte signed accumulator, MULSU/MULS leave the sign in C, `sbc` two
 * columns up is its sign extension); byte 0 never carries and is dropped, the rounding 2^29 is
 * preloaded into byte 3. Keeps X, E and ZERO (r19 = 0); clobbers r0, r1, r24..r27, r30, r31.
 */
m32x24:
    /* column 0: x0 e0, only its high byte (c1) */
    mul  r20, r16
    mov  r30, r1           /* c1 */
    clr  r27               /* c2 */
    ldi  r31, 0x20         /* c3 = rounding */
    /* column 1: x0 e1, x1 e0 into c1, c2, c3 */
    mul  r20, r17
    add  r30, r0
    adc  r27, r1
    adc  r31, ZERO
    mul  r21, r16
    add  r30, r0
    adc  r27, r1
    adc  r31, ZERO
    /* column 2: x2 e0, x1 e1, e2 x0 (signed) into c2, c3, c4 = r24 */
    clr  r24
    mul  r22, r16
    add  r27, r0
    adc  r31, r1
    adc  r24, ZERO
    mul  r21, r17
    add  r27, r0
    adc  r31, r1
    adc  r24, ZERO
    mulsu r18, r20
    sbc  r24, ZERO
    add  r27, r0
    adc  r31, r1
    adc  r24, ZERO
    /* column 3: x3 e0, e2 x1 (signed), x2 e1 into c3, c4, c5 = r25 (sign extension of c4) */
    mov  r25, r24
    lsl  r25
    sbc  r25, r25
    mulsu r23, r16
    sbc  r25, ZERO
    add  r31, r0
    adc  r24, r1
    adc  r25, ZERO
    mul  r22, r17
    add  r31, r0
    adc  r24, r1
    adc  r25, ZERO
    mulsu r18, r21
    sbc  r25, ZERO
    add  r31, r0
    adc  r24, r1
    adc  r25, ZERO
    /* column 4: x3 e1, e2 x2 (signed) into c4, c5, c6 = r26 (sign extension of c5) */
    mov  r26, r25
    lsl  r26
    sbc  r26, r26
    mulsu r23, r17
    sbc  r26, ZERO
    add  r24, r0
    adc  r25, r1
    adc  r26, ZERO
    mulsu r18, r22
    sbc  r26, ZERO
    add  r24, r0
    adc  r25, r1
    adc  r26, ZERO
    /* column 5: x3 e2 into c5, c6 */
    muls r23, r18
    add  r25, r0
    adc  r26, r1
    /* bytes 3..6 = r31 r24 r25 r26; result bits 30..61: (bytes 3..6 << 2) bytes 4..6, sign */
    mov  r27, r26
    lsl  r27
    sbc  r27, r27
    lsl  r31
    rol  r24
    rol  r25
    rol  r26
    lsl  r31
    rol  r24
    rol  r25
    rol  r26
    ret
    .size qahrs_quat_renormalize_avr, .-qahrs_quat_renormalize_avr

/*
 * qahrs_quat_renormalize_near_avr: kernel of qahrs_quat_renormalize_near (lib/src/qahrs_vec.c;
 * the C function is the reference), the Madgwick filter's renormalisation:
 *   q_i >= 2^31 - 2^15: qahrs_quat_renormalize (tail jump);
 *   h_i = round(q_i / 2^16) (bytes 2, 3 of q_i + 2^15), l_i = low 16 bits of q_i (signed),
 *   lh_i its high byte; S = sum h_i^2 >= 2^30 (|q|^2 >= 4): qahrs_quat_renormalize;
 *   e = 4 S - 2^30 + ((sum h_i l_i + 2^12) >> 13) + ((sum lh_i^2 + 2^13) >> 14);
 *   e outside (-2^23, 2^23): qahrs_quat_renormalize (tail jump);
 *   a = |e| >> 7, e2 = (a a) >> 16, t2 = (3 e2 + 4) >> 3, t3 = (5 ((e2 a) >> 16) + 2^10) >> 11,
 *   k = t2 -+ t3 - (e >> 1) (24 bits), q_i += m32x24(q_i, k) (= qahrs_mul_q30(q_i, k)).
 * Against qahrs_quat_renormalize's series branch: the 16 x 16 split replaces qahrs_sumsq_q28
 * (e to < 0.6 LSB of Q2.30 instead of 4-LSB steps of Q4.28) and two 16 x 16 products replace the
 * two 32 x 24 products of d^2, d^3. Bit-exact with the C version (checked in simavr by
 * tests/core/test_core_kernels_avr).
 *
 * avr-gcc ABI: q in r25:r24. r8..r11, r16, r17, r28, r29 are pushed.
 */

/* S (r11:r8) += h^2, X (r27:r24) += h l, L (r18:r16) += lh^2 for h = r23:r22, l = r21:r20
 * (ZERO = r19) */
.macro NEAR_SPLIT k
    ldd  r20, Y+4*\k+0
    ldd  r21, Y+4*\k+1
    ldd  r22, Y+4*\k+2
    ldd  r23, Y+4*\k+3
    mov  r30, r21          /* bytes 2, 3 of q + 0x8000 */
    subi r30, 0x80
    sbci r22, 0xFF
    sbci r23, 0xFF
    brvc 81f               /* wrapped: q >= 2^31 - 2^15 */
    rjmp near_far
81:
    muls r23, r23          /* S += h^2 */
    add  r10, r0
    adc  r11, r1
    mul  r22, r22
    add  r8, r0
    adc  r9, r1
    adc  r10, r19
    adc  r11, r19
    mulsu r23, r22
    sbc  r11, r19
    add  r9, r0
    adc  r10, r1
    adc  r11, r19
    mulsu r23, r22
    sbc  r11, r19
    add  r9, r0
    adc  r10, r1
    adc  r11, r19
    muls r23, r21          /* X += h l */
    add  r26, r0
    adc  r27, r1
    mul  r22, r20
    add  r24, r0
    adc  r25, r1
    adc  r26, r19
    adc  r27, r19
    mulsu r23, r20
    sbc  r27, r19
    add  r25, r0
    adc  r26, r1
    adc  r27, r19
    mulsu r21, r22
    sbc  r27, r19
    add  r25, r0
    adc  r26, r1
    adc  r27, r19
    muls r21, r21          /* L += lh^2 */
    add  r16, r0
    adc  r17, r1
    adc  r18, r19
.endm

/* q[k] += m32x24(q[k], k = r18:r16), Y = q (m32x24 is in the section above: call) */
.macro NEAR_SCALE k
    ldd  r20, Y+4*\k+0
    ldd  r21, Y+4*\k+1
    ldd  r22, Y+4*\k+2
    ldd  r23, Y+4*\k+3
    call m32x24
    add  r24, r20
    adc  r25, r21
    adc  r26, r22
    adc  r27, r23
    std  Y+4*\k+0, r24
    std  Y+4*\k+1, r25
    std  Y+4*\k+2, r26
    std  Y+4*\k+3, r27
.endm

    .section .text.qahrs_quat_renormalize_near_avr,"ax",@progbits
    .global qahrs_quat_renormalize_near_avr
    .type qahrs_quat_renormalize_near_avr, @function
qahrs_quat_renormalize_near_avr:
    push r8
    push r9
    push r10
    push r11
    push r16
    push r17
    push r28
    push r29
    movw r28, r24          /* Y = q */
    clr  r19               /* ZERO */
    clr  r8
    clr  r9
    movw r10, r8
    movw r24, r8
    movw r26, r8
    movw r16, r8
    clr  r18
    NEAR_SPLIT 0
    NEAR_SPLIT 1
    NEAR_SPLIT 2
    NEAR_SPLIT 3
    mov  r30, r11
    andi r30, 0xC0
    breq 6f
    rjmp near_far
6:
    /* e = 4 S - 2^30 + ((X + 2^12) >> 13) + ((L + 2^13) >> 14) into r11:r8 */
    lsl  r8
    rol  r9
    rol  r10
    rol  r11
    lsl  r8
    rol  r9
    rol  r10
    rol  r11
    subi r25, 0xF0         /* X + 0x1000 */
    sbci r26, 0xFF
    sbci r27, 0xFF
    mov  r31, r27          /* r31:r27:r26 = bits 13..36 of X */
    lsl  r31
    sbc  r31, r31
    lsl  r25
    rol  r26
    rol  r27
    rol  r31
    lsl  r25
    rol  r26
    rol  r27
    rol  r31
    lsl  r25
    rol  r26
    rol  r27
    rol  r31
    mov  r30, r31
    lsl  r30
    sbc  r30, r30
    add  r8, r26
    adc  r9, r27
    adc  r10, r31
    adc  r11, r30
    subi r17, 0xE0         /* (L + 0x2000) >> 14, 0..4 */
    sbci r18, 0xFF
    lsl  r17
    rol  r18
    lsl  r17
    rol  r18
    add  r8, r18
    adc  r9, r19
    adc  r10, r19
    adc  r11, r19
    ldi  r20, 0x40
    sub  r11, r20
    /* series iff e + 2^23 is in (0, 2^24) */
    movw r20, r8
    movw r22, r10
    subi r22, 0x80
    sbci r23, 0xFF
    tst  r23
    breq 4f
    rjmp near_far
4:
    or   r20, r21
    or   r20, r22
    brne 5f
    rjmp near_far
5:
    /* a = |e| (24 bits) >> 7 into r22:r21 */
    movw r20, r8
    mov  r22, r10
    sbrs r11, 7
    rjmp 1f
    com  r22
    com  r21
    neg  r20
    sbci r21, 0xFF
    sbci r22, 0xFF
1:
    lsl  r20
    rol  r21
    rol  r22
    /* e2 = (a a) >> 16 into r27:r26 */
    mul  r22, r22
    movw r26, r0
    mul  r21, r21
    movw r24, r0
    mul  r22, r21
    add  r25, r0
    adc  r26, r1
    adc  r27, r19
    add  r25, r0
    adc  r26, r1
    adc  r27, r19
    /* t3 = (5 ((e2 a) >> 16) + 2^10) >> 11 into r20 */
    mul  r27, r22
    movw r30, r0
    mul  r26, r21
    mov  r16, r1
    mul  r27, r21
    add  r16, r0
    adc  r30, r1
    adc  r31, r19
    mul  r26, r22
    add  r16, r0
    adc  r30, r1
    adc  r31, r19
    movw r16, r30          /* 5 m: r18:r17:r16 */
    clr  r18
    lsl  r16
    rol  r17
    rol  r18
    lsl  r16
    rol  r17
    rol  r18
    add  r16, r30
    adc  r17, r31
    adc  r18, r19
    subi r17, 0xFC         /* + 0x400 */
    sbci r18, 0xFF
    lsr  r18               /* >> 11: bytes 2..1 >> 3 */
    ror  r17
    lsr  r18
    ror  r17
    lsr  r18
    ror  r17
    mov  r20, r17
    /* t2 = (3 e2 + 4) >> 3 into r25:r24 */
    movw r24, r26
    clr  r23
    lsl  r24
    rol  r25
    rol  r23
    add  r24, r26
    adc  r25, r27
    adc  r23, r19
    subi r24, 0xFC         /* + 4 */
    sbci r25, 0xFF
    sbci r23, 0xFF
    lsr  r23
    ror  r25
    ror  r24
    lsr  r23
    ror  r25
    ror  r24
    lsr  r23
    ror  r25
    ror  r24
    /* k = t2 -+ t3 - (e >> 1) into r18:r16 */
    movw r16, r24
    clr  r18
    sbrs r11, 7
    rjmp 2f
    add  r16, r20
    adc  r17, r19
    adc  r18, r19
    rjmp 3f
2:
    sub  r16, r20
    sbc  r17, r19
    sbc  r18, r19
3:
    movw r20, r8
    mov  r22, r10
    asr  r22
    ror  r21
    ror  r20
    sub  r16, r20
    sbc  r17, r21
    sbc  r18, r22
    NEAR_SCALE 0
    NEAR_SCALE 1
    NEAR_SCALE 2
    NEAR_SCALE 3
    clr  r1
    pop  r29
    pop  r28
    pop  r17
    pop  r16
    pop  r11
    pop  r10
    pop  r9
    pop  r8
    ret
near_far:
    movw r24, r28
    clr  r1
    pop  r29
    pop  r28
    pop  r17
    pop  r16
    pop  r11
    pop  r10
    pop  r9
    pop  r8
    jmp  qahrs_quat_renormalize_avr
    .size qahrs_quat_renormalize_near_avr, .-qahrs_quat_renormalize_near_avr
