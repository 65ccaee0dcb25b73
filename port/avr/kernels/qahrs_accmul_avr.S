/*
 * qahrs_accmul_avr.S: AVR (enhanced core) kernel of qahrs_acc_mul24_c() (qahrs_fixed.h):
 * s += p q for p, q in [-2^23, 2^23), exact, s a 64-bit sum in two 32-bit words. The magnetometer
 * calibration sums its degree-4 moments with it (15 per accepted sample): ~0.13 k cycles a term
 * instead of ~0.34 k through libgcc's 64-bit multiply.
 *
 * The 48-bit product is formed by product scanning over the low three bytes of each operand
 * (9 byte products, the top bytes signed), as in qahrs_mul_avr.S: MULSU/MULS leave bit 15 of the
 * product in C and `sbc z, zero` subtracts it two bytes up (the sign extension of the 16-bit
 * product); a column that can go negative starts its top byte as the sign extension of the byte
 * below. The last column's sign extension above byte 5 is not formed: |p q| < 2^46, so the 48
 * bits are the product's two's complement and bytes 6-7 are their sign. Then the 8-byte add.
 *
 * avr-gcc ABI: s in r25:r24, p in r23:r22, q in r21:r20 (pointers); r18..r27, r30, r31, r0 are
 * call-clobbered, r16, r17, r28 are saved here; r1 is zero on return.
 * Proved bit-exact in simavr against the C reference: tests/core/test_core_kernels_avr (op 45).
 */

#define ZERO r28

    .section .text.qahrs_acc_mul24_avr,"ax",@progbits
    .global qahrs_acc_mul24_avr
    .type qahrs_acc_mul24_avr, @function
qahrs_acc_mul24_avr:
    push r16
    push r17
    push ZERO
    movw r26, r24          /* X = s */
    movw r30, r22          /* Z = p */
    ld   r18, Z            /* p0 */
    ldd  r19, Z+1          /* p1 */
    ldd  r22, Z+2          /* p2 (signed) */
    movw r30, r20          /* Z = q */
    ld   r20, Z            /* q0 */
    ldd  r21, Z+1          /* q1 */
    ldd  r23, Z+2          /* q2 (signed) */
    clr  ZERO
    /* column 0: bytes a0 a1 = r24 r25 */
    mul  r18, r20          /* p0 q0 */
    movw r24, r0
    /* column 1: a1 a2 a3 = r25 r30 r31 */
    clr  r30
    clr  r31
    mul  r18, r21          /* p0 q1 */
    add  r25, r0
    adc  r30, r1
    adc  r31, ZERO
    mul  r19, r20          /* p1 q0 */
    add  r25, r0
    adc  r30, r1
    adc  r31, ZERO
    /* column 2: a2 a3 a4 = r30 r31 r16 (a4 signed from here on) */
    clr  r16
    mul  r19, r21          /* p1 q1 */
    add  r30, r0
    adc  r31, r1
    adc  r16, ZERO
    mulsu r22, r20         /* p2 q0 */
    sbc  r16, ZERO
    add  r30, r0
    adc  r31, r1
    adc  r16, ZERO
    mulsu r23, r18         /* q2 p0 */
    sbc  r16, ZERO
    add  r30, r0
    adc  r31, r1
    adc  r16, ZERO
    /* column 3: a3 a4 a5 = r31 r16 r17, a5 = sign extension of a4 */
    mov  r17, r16
    lsl  r17
    sbc  r17, r17
    mulsu r23, r19         /* q2 p1 */
    sbc  r17, ZERO
    add  r31, r0
    adc  r16, r1
    adc  r17, ZERO
    mulsu r22, r21         /* p2 q1 */
    sbc  r17, ZERO
    add  r31, r0
    adc  r16, r1
    adc  r17, ZERO
    /* column 4: a4 a5 (modulo 2^48) */
    muls r22, r23          /* p2 q2 */
    add  r16, r0
    adc  r17, r1
    /* bytes 6-7: the sign of the 48-bit product */
    mov  r18, r17
    lsl  r18
    sbc  r18, r18
    clr  r1
    /* s += product, byte by byte (ld/st keep the carry) */
    ld   r0, X
    add  r0, r24
    st   X+, r0
    ld   r0, X
    adc  r0, r25
    st   X+, r0
    ld   r0, X
    adc  r0, r30
    st   X+, r0
    ld   r0, X
    adc  r0, r31
    st   X+, r0
    ld   r0, X
    adc  r0, r16
    st   X+, r0
    ld   r0, X
    adc  r0, r17
    st   X+, r0
    ld   r0, X
    adc  r0, r18
    st   X+, r0
    ld   r0, X
    adc  r0, r18
    st   X, r0
    pop  ZERO
    pop  r17
    pop  r16
    ret
    .size qahrs_acc_mul24_avr, .-qahrs_acc_mul24_avr
