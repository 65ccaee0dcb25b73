/*
 * qahrs_mul_avr.S: AVR (enhanced core, MUL/MULS/MULSU) kernels for the qahrs_fixed.h products.
 * Each returns exactly the bit pattern of its *_c reference for every input: the full signed
 * product is formed exactly (product scanning, one column of byte products at a time with a
 * rolling 3-byte signed accumulator), the rounding constant is added inside the exact sum, and the
 * result bits are taken from it (round half up, arithmetic shift, low 32 bits kept).
 *
 * Signed partial products: MULS/MULSU leave bit 15 of the product in C; `sbc z, zero` subtracts
 * it from the accumulator byte two columns up, which is the sign extension of the 16-bit product.
 * Before a column that can go negative starts, its new top byte is the sign extension of the
 * previous top byte. MULSU/MULS only take r16..r23 / r16..r31, hence the register shuffles.
 *
 * avr-gcc ABI: int32 a in r25:r22, second int32 in r21:r18 (int16 in r21:r20), result in r25:r22;
 * r18..r27, r30, r31, r0 are call-clobbered; r1 must be zero on return.
 * Proved bit-exact in simavr against the host C reference: tests/avr/test_kernels_avr.
 */

#define ZERO r27

    .text

/* int32_t qahrs_mul_q30_avr(int32_t a, int32_t b): bits 30..61 of a*b + 2^29. */
    .section .text.qahrs_mul_q30_avr,"ax",@progbits
    .global qahrs_mul_q30_avr
    .type qahrs_mul_q30_avr, @function
qahrs_mul_q30_avr:
    /* a0..a3 = r22..r25, b0..b3 = r18..r21. Move a3 into r20 (for MULSU), b2 into r25. */
    mov  ZERO, r20
    mov  r20, r25          /* a3 */
    mov  r25, ZERO         /* b2 */
    clr  ZERO
    /* column 0: a0*b0 -> r31 = byte 1 partial (byte 0 is not needed) */
    mul  r22, r18
    movw r30, r0
    /* column 1: x=r31 (c1) y=r26 (c2) z=r30 (c3, preloaded with the rounding 2^29 = 0x20 << 24) */
    clr  r26
    ldi  r30, 0x20
    mul  r22, r19          /* a0*b1 */
    add  r31, r0
    adc  r26, r1
    adc  r30, ZERO
    mul  r23, r18          /* a1*b0 */
    add  r31, r0
    adc  r26, r1
    adc  r30, ZERO
    /* column 2: x=r26 (c2) y=r30 (c3) z=r31 (c4) */
    clr  r31
    mul  r22, r25          /* a0*b2 */
    add  r26, r0
    adc  r30, r1
    adc  r31, ZERO
    mul  r23, r19          /* a1*b1 */
    add  r26, r0
    adc  r30, r1
    adc  r31, ZERO
    mul  r24, r18          /* a2*b0 */
    add  r26, r0
    adc  r30, r1
    adc  r31, ZERO
    /* column 3: x=r30 (c3) y=r31 (c4) z=r26 (c5) */
    mulsu r21, r22         /* b3*a0, signed */
    sbc  r26, r26          /* z = -sign (fresh byte) */
    add  r30, r0
    adc  r31, r1
    adc  r26, ZERO
    mulsu r20, r18         /* a3*b0 */
    sbc  r26, ZERO
    add  r30, r0
    adc  r31, r1
    adc  r26, ZERO
    mul  r23, r25          /* a1*b2 */
    add  r30, r0
    adc  r31, r1
    adc  r26, ZERO
    mul  r24, r19          /* a2*b1 */
    add  r30, r0
    adc  r31, r1
    adc  r26, ZERO
    /* byte 3 final in r30; a0 (r22), b0 (r18) are free */
    /* column 4: x=r31 (c4) y=r26 (c5) z=r22 (c6) = sign extension of r26 */
    mov  r22, r26
    lsl  r22
    sbc  r22, r22
    mulsu r21, r23         /* b3*a1 */
    sbc  r22, ZERO
    add  r31, r0
    adc  r26, r1
    adc  r22, ZERO
    mulsu r20, r19         /* a3*b1 */
    sbc  r22, ZERO
    add  r31, r0
    adc  r26, r1
    adc  r22, ZERO
    mul  r24, r25          /* a2*b2 */
    add  r31, r0
    adc  r26, r1
    adc  r22, ZERO
    /* byte 4 final in r31; a1 (r23), b1 (r19) are free */
    /* column 5: x=r26 (c5) y=r22 (c6) z=r23 (c7) = sign extension of r22 */
    mov  r23, r22
    lsl  r23
    sbc  r23, r23
    mov  r19, r24          /* a2 -> r19 (MULSU) */
    mov  r18, r25          /* b2 -> r18 (MULSU) */
    mulsu r21, r19         /* b3*a2 */
    sbc  r23, ZERO
    add  r26, r0
    adc  r22, r1
    adc  r23, ZERO
    mulsu r20, r18         /* a3*b2 */
    sbc  r23, ZERO
    add  r26, r0
    adc  r22, r1
    adc  r23, ZERO
    /* column 6: x=r22 (c6) y=r23 (c7) */
    muls r20, r21          /* a3*b3 */
    add  r22, r0
    adc  r23, r1
    /* bytes 3..7 = r30 r31 r26 r22 r23; result = bits 30..61 = (bytes 3..7 << 2) bytes 4..7 */
    lsl  r30
    rol  r31
    rol  r26
    rol  r22
    rol  r23
    lsl  r30
    rol  r31
    rol  r26
    rol  r22
    rol  r23
    movw r24, r22
    mov  r22, r31
    mov  r23, r26
    clr  r1
    ret
    .size qahrs_mul_q30_avr, .-qahrs_mul_q30_avr

/* int32_t qahrs_mul_q16_avr(int32_t a, int32_t b): bits 16..47 of a*b + 2^15. */
    .section .text.qahrs_mul_q16_avr,"ax",@progbits
    .global qahrs_mul_q16_avr
    .type qahrs_mul_q16_avr, @function
qahrs_mul_q16_avr:
    mov  ZERO, r20
    mov  r20, r25          /* a3 */
    mov  r25, ZERO         /* b2 */
    clr  ZERO
    /* column 0 */
    mul  r22, r18          /* a0*b0 */
    movw r30, r0           /* r31 = c1 */
    /* column 1: x=r31 (c1) y=r26 (c2) z=r30 (c3); rounding 2^15 = 0x80 into byte 1 */
    ldi  r26, 0x80
    add  r31, r26
    clr  r26               /* clr keeps C */
    rol  r26               /* y = carry */
    clr  r30
    mul  r22, r19          /* a0*b1 */
    add  r31, r0
    adc  r26, r1
    adc  r30, ZERO
    mul  r23, r18          /* a1*b0 */
    add  r31, r0
    adc  r26, r1
    adc  r30, ZERO
    /* column 2: x=r26 (c2) y=r30 (c3) z=r31 (c4) */
    clr  r31
    mul  r22, r25          /* a0*b2 */
    add  r26, r0
    adc  r30, r1
    adc  r31, ZERO
    mul  r23, r19          /* a1*b1 */
    add  r26, r0
    adc  r30, r1
    adc  r31, ZERO
    mul  r24, r18          /* a2*b0 */
    add  r26, r0
    adc  r30, r1
    adc  r31, ZERO
    /* byte 2 final in r26 */
    /* column 3: x=r30 (c3) y=r31 (c4) z=r22 (c5; a0 dies with the first product) */
    mulsu r21, r22         /* b3*a0 */
    sbc  r22, r22          /* z = -sign */
    add  r30, r0
    adc  r31, r1
    adc  r22, ZERO
    mulsu r20, r18         /* a3*b0 */
    sbc  r22, ZERO
    add  r30, r0
    adc  r31, r1
    adc  r22, ZERO
    mul  r23, r25          /* a1*b2 */
    add  r30, r0
    adc  r31, r1
    adc  r22, ZERO
    mul  r24, r19          /* a2*b1 */
    add  r30, r0
    adc  r31, r1
    adc  r22, ZERO
    /* byte 3 final in r30 */
    /* column 4: x=r31 (c4) y=r22 (c5); nothing above byte 5 is needed */
    mulsu r21, r23         /* b3*a1 */
    add  r31, r0
    adc  r22, r1
    mulsu r20, r19         /* a3*b1 */
    add  r31, r0
    adc  r22, r1
    mul  r24, r25          /* a2*b2 */
    add  r31, r0
    adc  r22, r1
    /* column 5: only low bytes matter (same for signed and unsigned products) */
    mul  r24, r21          /* a2*b3 */
    add  r22, r0
    mul  r20, r25          /* a3*b2 */
    add  r22, r0
    /* bytes 2..5 = r26 r30 r31 r22 */
    mov  r25, r22
    mov  r22, r26
    mov  r23, r30
    mov  r24, r31
    clr  r1
    ret
    .size qahrs_mul_q16_avr, .-qahrs_mul_q16_avr

/* int32_t qahrs_mul_q15x32_avr(int32_t a, int16_t b): bits 15..46 of a*b + 2^14. */
    .section .text.qahrs_mul_q15x32_avr,"ax",@progbits
    .global qahrs_mul_q15x32_avr
    .type qahrs_mul_q15x32_avr, @function
qahrs_mul_q15x32_avr:
    /* a0..a3 = r22..r25, b0 = r20, b1 = r21 (signed). a2, a3 -> r18, r19 (MULSU). */
    movw r18, r24
    clr  ZERO
    /* column 0 */
    mul  r22, r20          /* a0*b0 */
    movw r30, r0           /* r31 = c1 */
    /* column 1: x=r31 (c1) y=r26 (c2) z=r30 (c3); rounding 2^14 = 0x40 into byte 1 */
    ldi  r26, 0x40
    add  r31, r26
    clr  r26
    rol  r26
    mulsu r21, r22         /* b1*a0 */
    sbc  r30, r30          /* z = -sign */
    add  r31, r0
    adc  r26, r1
    adc  r30, ZERO
    mul  r23, r20          /* a1*b0 */
    add  r31, r0
    adc  r26, r1
    adc  r30, ZERO
    /* byte 1 final in r31 (its bit 7 is result bit 0) */
    /* column 2: x=r26 (c2) y=r30 (c3) z=r22 (c4) = sign extension of r30 */
    mov  r22, r30
    lsl  r22
    sbc  r22, r22
    mulsu r21, r23         /* b1*a1 */
    sbc  r22, ZERO
    add  r26, r0
    adc  r30, r1
    adc  r22, ZERO
    mul  r18, r20          /* a2*b0 */
    add  r26, r0
    adc  r30, r1
    adc  r22, ZERO
    /* column 3: x=r30 (c3) y=r22 (c4) z=r23 (c5) = sign extension of r22 */
    mov  r23, r22
    lsl  r23
    sbc  r23, r23
    mulsu r21, r18         /* b1*a2 */
    sbc  r23, ZERO
    add  r30, r0
    adc  r22, r1
    adc  r23, ZERO
    mulsu r19, r20         /* a3*b0 */
    sbc  r23, ZERO
    add  r30, r0
    adc  r22, r1
    adc  r23, ZERO
    /* column 4: x=r22 (c4) y=r23 (c5) */
    muls r19, r21          /* a3*b1 */
    add  r22, r0
    adc  r23, r1
    /* bytes 1..5 = r31 r26 r30 r22 r23; result = (bytes 1..5 << 1) bytes 2..5 */
    lsl  r31
    rol  r26
    rol  r30
    rol  r22
    rol  r23
    movw r24, r22
    mov  r22, r26
    mov  r23, r30
    clr  r1
    ret
    .size qahrs_mul_q15x32_avr, .-qahrs_mul_q15x32_avr
