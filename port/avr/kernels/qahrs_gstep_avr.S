/*
 * qahrs_gstep_avr.S: AVR kernel for qahrs_grad_step (C reference qahrs_grad_step_c in
 * lib/include/qahrs/qahrs_vec.h), the normalised Madgwick gradient step step = bdt g / |g|,
 * the same operations in the same order without the C glue:
 *   c = qahrs_block_scale16(g, 4 values, 14 bits)   (written into step[0..1] as scratch)
 *   s2 = sum c_i^2 (exact, modulo 2^32), k = clz(s2) & ~1, y = qahrs_rsqrt_mant_fast(s2 << k)
 *   kq = mul_q15x32(bdt, y >> 1), step_i = mul_q15x32(kq, c_i) << min(k/2, 2)  (i = 3..0)
 * (the block, rsqrt and product kernels of this directory; for 0 <= kq < 2^24, the filter's case
 * for beta dt < 2^-6, the four products are formed inline from the three low bytes of kq, see
 * STEP24: the same bits). The steps are written from i = 3
 * down, so that step[i] only overwrites mantissas already used. g = 0 (s2 = 0) gives step = 0;
 * else s2 is in [2^26, 2^30]. Bit-exact with the C reference (checked in simavr by
 * tests/core/test_core_kernels_avr).
 *
 * avr-gcc ABI: g r25:r24, bdt r23:r20, step r19:r18. r12..r17, r28, r29 are pushed.
 */

/* s2 (r25:r22) += c_i^2, c_i = step as int16[] (Y), via |c_i| (unsigned 16 x 16) */
.macro SQ i
    ldd  r18, Y+2*\i
    ldd  r19, Y+2*\i+1
    sbrs r19, 7
    rjmp 1f
    com  r19
    neg  r18
    sbci r19, 0xFF
1:
    mul  r18, r18
    add  r22, r0
    adc  r23, r1
    adc  r24, r17
    adc  r25, r17
    mul  r19, r19
    add  r24, r0
    adc  r25, r1
    mul  r18, r19          /* the cross term twice */
    add  r23, r0
    adc  r24, r1
    adc  r25, r17
    add  r23, r0
    adc  r24, r1
    adc  r25, r17
.endm

/* step[i] = mul_q15x32(kq = r15:r12, c_i) << r16 */
.macro STEP i
    movw r22, r12
    movw r24, r14
    ldd  r20, Y+2*\i
    ldd  r21, Y+2*\i+1
    call qahrs_mul_q15x32_avr
    mov  r18, r16
    tst  r18
    breq 2f
1:
    lsl  r22
    rol  r23
    rol  r24
    rol  r25
    dec  r18
    brne 1b
2:
    std  Y+4*\i+0, r22
    std  Y+4*\i+1, r23
    std  Y+4*\i+2, r24
    std  Y+4*\i+3, r25
.endm

/* [r31 r30 r27 r26] = mul_q15x32(a, c) for 0 <= a < 2^24 (a = [0 r20 r19 r18], c = r23:r22):
 * the exact 40-bit product c * a from six byte products (MULSU for the signed high byte of c;
 * the sign extension by `sbc` as in qahrs_mul_avr.S), + 2^14, bits 15..46: the same bits as a
 * qahrs_mul_q15x32_avr call, without the call and the zero top byte of a. r17 = 0. */
.macro PROD24
    mul  r22, r18          /* cl a0: bytes 0, 1 */
    movw r24, r0
    mul  r22, r20          /* cl a2: bytes 2, 3 */
    movw r26, r0
    clr  r30
    mulsu r23, r19         /* ch a1: bytes 2, 3, sign into byte 4 */
    sbc  r30, r17
    add  r26, r0
    adc  r27, r1
    adc  r30, r17
    mul  r22, r19          /* cl a1: bytes 1, 2 */
    add  r25, r0
    adc  r26, r1
    adc  r27, r17
    adc  r30, r17
    mulsu r23, r18         /* ch a0: bytes 1, 2, sign into bytes 3, 4 */
    sbc  r27, r17
    sbc  r30, r17
    add  r25, r0
    adc  r26, r1
    adc  r27, r17
    adc  r30, r17
    mulsu r23, r20         /* ch a2: bytes 3, 4 (its sign beyond the 40 bits) */
    add  r27, r0
    adc  r30, r1
    subi r25, 0xC0         /* + 2^14 (0x40 into byte 1; C set when no carry) */
    brcs 1f
    subi r26, 0xFF
    sbci r27, 0xFF
    sbci r30, 0xFF
1:
    mov  r31, r30          /* bits 15..46: [sign r30 r27 r26 | bit 7 of r25] << 1 */
    lsl  r31
    sbc  r31, r31
    lsl  r25
    rol  r26
    rol  r27
    rol  r30
    rol  r31
.endm

/* step[i] = mul_q15x32(kq, c_i) << r16 for 0 <= kq < 2^24 (kq = [0 r20 r19 r18]) */
.macro STEP24 i
    ldd  r22, Y+2*\i       /* c_i: r23 (signed) r22 */
    ldd  r23, Y+2*\i+1
    PROD24
    mov  r21, r16          /* << k/2 */
    tst  r21
    breq 3f
2:
    lsl  r26
    rol  r27
    rol  r30
    rol  r31
    dec  r21
    brne 2b
3:
    std  Y+4*\i+0, r26
    std  Y+4*\i+1, r27
    std  Y+4*\i+2, r30
    std  Y+4*\i+3, r31
.endm

    .section .text.qahrs_grad_step_avr,"ax",@progbits
    .global qahrs_grad_step_avr
    .type qahrs_grad_step_avr, @function
qahrs_grad_step_avr:
    push r12
    push r13
    push r14
    push r15
    push r16
    push r17
    push r28
    push r29
    movw r28, r18          /* Y = step */
    movw r12, r20          /* bdt */
    movw r14, r22
    movw r22, r18          /* c = block_scale16(g, (int16_t *)step, 4, 14) */
    ldi  r20, 4
    ldi  r18, 14
    call qahrs_block_scale16_avr
    clr  r17               /* zero */
    clr  r22               /* s2 */
    clr  r23
    movw r24, r22
    SQ 0
    SQ 1
    SQ 2
    SQ 3
    clr  r1
    mov  r16, r22          /* g = 0 (s2 = 0): step = 0 */
    or   r16, r23
    or   r16, r24
    or   r16, r25
    brne 11f
    ldi  r16, 16
12:
    st   Y+, r1
    dec  r16
    brne 12b
    rjmp 7f
11:
    /* k / 2 into r16: shift s2 left by 2 until bit 30 or 31 is set (at most 15 times) */
    clr  r16
3:
    cpi  r25, 0x40
    brsh 4f
    cpi  r16, 16
    breq 4f
    lsl  r22
    rol  r23
    rol  r24
    rol  r25
    lsl  r22
    rol  r23
    rol  r24
    rol  r25
    inc  r16
    rjmp 3b
4:
    call qahrs_rsqrt_mant_fast_avr /* y in r25:r24 */
    movw r22, r24          /* kq = mul_q15x32(bdt, y >> 1) */
    lsr  r23
    ror  r22
    tst  r15               /* 0 <= bdt < 2^24 (the filter's case): inline, r17 is 0 */
    brne 9f
    movw r18, r12
    mov  r20, r14
    PROD24
    movw r12, r26
    movw r14, r30
    clr  r1
    rjmp 10f
9:
    movw r20, r22
    movw r22, r12
    movw r24, r14
    call qahrs_mul_q15x32_avr
    movw r12, r22
    movw r14, r24
10:
    cpi  r16, 3            /* the final shift: k = 0, 2 -> 0, 1; else 2 */
    brlo 5f
    ldi  r16, 2
5:
    tst  r15               /* 0 <= kq < 2^24: the 24-bit products (r17 is still 0) */
    breq 8f
    rjmp 6f                /* (beyond a branch's reach) */
8:
    movw r18, r12
    mov  r20, r14
    STEP24 3
    STEP24 2
    STEP24 1
    STEP24 0
    clr  r1
    rjmp 7f
6:
    STEP 3
    STEP 2
    STEP 1
    STEP 0
7:
    pop  r29
    pop  r28
    pop  r17
    pop  r16
    pop  r15
    pop  r14
    pop  r13
    pop  r12
    ret
    .size qahrs_grad_step_avr, .-qahrs_grad_step_avr
