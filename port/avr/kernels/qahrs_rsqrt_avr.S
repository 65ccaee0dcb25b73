/*
 * qahrs_rsqrt_avr.S: AVR kernels for qahrs_rsqrt_mant_fast and qahrs_rsqrt_mant
 * (lib/src/qahrs_vec.c; C references qahrs_rsqrt_mant_fast_c / qahrs_rsqrt_mant_c there), the
 * same operations in the same order without the C call and register glue:
 *   fast:    i = (m >> 24) - 64, frac = (m >> 8) & 0xFFFF, t0, t1 = table[i], table[i + 1]
 *            (PROGMEM, qahrs_rsqrt_table), y0 = t0 - ((t0 - t1) frac + 2^15) / 2^16
 *   precise: e = y0 - 2^15, x = m >> 2, t1 = x + mul_q15x32(x, e), t2 = t1 + mul_q15x32(t1, e),
 *            d = 2^30 - t2, corr = (d + mul_q15x32(d, e)) >> 1, y1 = (y0 << 15) + corr
 *            (unsigned), saturated at 2^31 - 1
 * (mul_q15x32 = the qahrs_mul_q15x32_avr kernel). Bit-exact with the C references, checked in
 * simavr by tests/core/test_core_kernels_avr.
 *
 * avr-gcc ABI: m in r25:r22; result in r25:r22 (fast: r25:r24). r12..r17, r28, r29 are pushed
 * by the precise entry.
 */

/* Local routine: r29:r28 = y0 of the mantissa in r25:r22 (r22..r25 kept); clobbers r0, r1
 * (cleared), r18..r21, r26, r27, r30, r31. */
    .section .text.qahrs_rsqrt_mant_avr,"ax",@progbits
rsqrt_fast:
    mov  r30, r25
    subi r30, 64           /* i */
    clr  r31
    lsl  r30
    rol  r31
    subi r30, lo8(-(qahrs_rsqrt_table))
    sbci r31, hi8(-(qahrs_rsqrt_table))
    lpm  r28, Z+           /* t0 */
    lpm  r29, Z+
    lpm  r18, Z+           /* t1 */
    lpm  r19, Z
    movw r20, r28
    sub  r20, r18          /* d = t0 - t1 (r21:r20) */
    sbc  r21, r19
    /* (d * frac + 2^15) >> 16 with frac = r24:r23 (unsigned): bytes 1..3 of the product */
    clr  r27
    mul  r20, r23          /* d0 f0: byte 0 (low byte dropped: no other term reaches it) */
    mov  r18, r1           /* byte 1 */
    clr  r19
    clr  r26
    mul  r20, r24          /* d0 f1 */
    add  r18, r0
    adc  r19, r1
    adc  r26, r27
    mul  r21, r23          /* d1 f0 */
    add  r18, r0
    adc  r19, r1
    adc  r26, r27
    mul  r21, r24          /* d1 f1 */
    add  r19, r0
    adc  r26, r1
    clr  r1
    /* + 2^15: bit 7 of byte 1 */
    subi r18, 0x80
    brcs 1f                /* subi sets C when r18 < 0x80, i.e. no carry from the addition */
    subi r19, 0xFF
    sbci r26, 0xFF
1:
    sub  r28, r19          /* y0 = t0 - bytes 2..3 */
    sbc  r29, r26
    ret

    .global qahrs_rsqrt_mant_fast_avr
    .type qahrs_rsqrt_mant_fast_avr, @function
qahrs_rsqrt_mant_fast_avr:
    push r28
    push r29
    rcall rsqrt_fast
    movw r24, r28
    pop  r29
    pop  r28
    ret
    .size qahrs_rsqrt_mant_fast_avr, .-qahrs_rsqrt_mant_fast_avr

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

    .global qahrs_rsqrt_mant_avr
    .type qahrs_rsqrt_mant_avr, @function
qahrs_rsqrt_mant_avr:
    push r12
    push r13
    push r14
    push r15
    push r16
    push r17
    push r28
    push r29
    movw r12, r22          /* x = m >> 2 */
    movw r14, r24
    lsr  r15
    ror  r14
    ror  r13
    ror  r12
    lsr  r15
    ror  r14
    ror  r13
    ror  r12
    rcall rsqrt_fast       /* y0 in r29:r28 */
    movw r16, r28          /* e = y0 - 2^15 */
    subi r17, 0x80
    ADD_TIMES_E            /* t1 = x + x e */
    ADD_TIMES_E            /* t2 = t1 + t1 e */
    movw r22, r12          /* d = 2^30 - t2 (immediates need r16..r31) */
    movw r24, r14
    com  r25
    com  r24
    com  r23
    neg  r22
    sbci r23, 0xFF
    sbci r24, 0xFF
    sbci r25, 0xFF
    subi r25, 0xC0
    movw r12, r22
    movw r14, r24
    ADD_TIMES_E            /* d + d e */
    asr  r15               /* corr = (d + d e) >> 1 */
    ror  r14
    ror  r13
    ror  r12
    movw r24, r28          /* y0 << 15 */
    clr  r23
    lsr  r25
    ror  r24
    ror  r23
    clr  r22
    add  r22, r12          /* + corr */
    adc  r23, r13
    adc  r24, r14
    adc  r25, r15
    sbrs r25, 7            /* > 2^31 - 1 (unsigned): saturate */
    rjmp 2f
    ldi  r22, 0xFF
    ldi  r23, 0xFF
    ldi  r24, 0xFF
    ldi  r25, 0x7F
2:
    pop  r29
    pop  r28
    pop  r17
    pop  r16
    pop  r15
    pop  r14
    pop  r13
    pop  r12
    ret
    .size qahrs_rsqrt_mant_avr, .-qahrs_rsqrt_mant_avr
