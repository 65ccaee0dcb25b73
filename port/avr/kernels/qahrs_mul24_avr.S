/*
 * qahrs_mul24_avr.S: AVR (enhanced core) kernel for qahrs_mul_q30_24 (lib/include/qahrs/qahrs_vec.h):
 * the Q2.30 product of the top 24 bits of both operands,
 *     r = low 32 bits of floor(((a >> 8) * (b >> 8) + 2^13) / 2^14)
 * (arithmetic shifts, round half up). 9 byte products instead of the 16 of qahrs_mul_q30; used
 * where 2^-22 operand precision is enough (Madgwick objective values, see qahrs_madgwick.c).
 *
 * Method: with A = a >> 8 = [a3 a2 a1] and B = [b3 b2 b1] (top bytes signed) the exact 48-bit
 * product P is summed column by column into P1..P5 (byte P0 gets a1*b1's low byte only and
 * never carries, so it is dropped; the rounding constant 2^13 is bit 5 of P1). MULSU/MULS leave
 * bit 15 of the signed 16-bit product in C: `sbc` of the byte two columns up (with borrow to the
 * top) is its sign extension. Result = bits 14..45 = ([P1..P5] << 2) bytes 2..5.
 *
 * avr-gcc ABI: a in r25:r22, b in r21:r18, result in r25:r22; r18..r27, r30, r31, r0 are
 * call-clobbered; r1 must be zero on return. MULSU takes r16..r23 only: a2, a3 move to r18, r22
 * (a0, b0 are not needed). Bit-exact with qahrs_mul_q30_24_c: tests/core/test_core_kernels_avr.
 */

#define A1 r23
#define A2 r18
#define A3 r22
#define B1 r19
#define B2 r20
#define B3 r21
#define P1 r24
#define P2 r25
#define P3 r26
#define P4 r27
#define P5 r30
#define ZERO r31

    .section .text.qahrs_mul_q30_24_avr,"ax",@progbits
    .global qahrs_mul_q30_24_avr
    .type qahrs_mul_q30_24_avr, @function
qahrs_mul_q30_24_avr:
    mov  A2, r24
    mov  A3, r25
    /* Register entry for the asm kernels (qahrs_unit_avr.S): a1, a2, a3 already in r23, r18,
     * r22, b in r21:r19; r19..r21 are not written, so a caller can keep b there. */
    .global qahrs_mul_q30_24_avr_regs
qahrs_mul_q30_24_avr_regs:
    clr  ZERO
    /* column 0: a1*b1; P1 = high byte + rounding 0x20 */
    mul  A1, B1
    mov  P1, r1
    ldi  P2, 0x20
    add  P1, P2
    clr  P2                /* clr keeps C */
    rol  P2                /* P2 = carry */
    clr  P3
    clr  P4
    clr  P5
    /* column 1: a1*b2, a2*b1 (unsigned) into P1, P2 (carry to P3) */
    mul  A1, B2
    add  P1, r0
    adc  P2, r1
    adc  P3, ZERO
    mul  A2, B1
    add  P1, r0
    adc  P2, r1
    adc  P3, ZERO
    /* column 2: a2*b2 (unsigned), b3*a1, a3*b1 (signed) into P2, P3, carry/sign to P4, P5 */
    mul  A2, B2
    add  P2, r0
    adc  P3, r1
    adc  P4, ZERO
    mulsu B3, A1
    sbc  P4, ZERO          /* sign extension: -1 at byte 4 (borrow into byte 5) */
    sbc  P5, ZERO
    add  P2, r0
    adc  P3, r1
    adc  P4, ZERO
    adc  P5, ZERO
    mulsu A3, B1
    sbc  P4, ZERO
    sbc  P5, ZERO
    add  P2, r0
    adc  P3, r1
    adc  P4, ZERO
    adc  P5, ZERO
    /* column 3: b3*a2, a3*b2 (signed) into P3, P4; sign at byte 5 (the top) */
    mulsu B3, A2
    sbc  P5, ZERO
    add  P3, r0
    adc  P4, r1
    adc  P5, ZERO
    mulsu A3, B2
    sbc  P5, ZERO
    add  P3, r0
    adc  P4, r1
    adc  P5, ZERO
    /* column 4: a3*b3 (signed) into P4, P5 */
    muls A3, B3
    add  P4, r0
    adc  P5, r1
    /* [P1..P5] << 2, result = bytes P2..P5 */
    lsl  P1
    rol  P2
    rol  P3
    rol  P4
    rol  P5
    lsl  P1
    rol  P2
    rol  P3
    rol  P4
    rol  P5
    mov  r22, P2
    mov  r23, P3
    mov  r24, P4
    mov  r25, P5
    clr  r1
    ret
    .size qahrs_mul_q30_24_avr, .-qahrs_mul_q30_24_avr
