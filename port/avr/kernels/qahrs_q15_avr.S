/*
 * qahrs_q15_avr.S: AVR kernel for qahrs_quat_to_q15 (lib/src/qahrs_vec.c; the C function is the
 * reference): each Q2.30 component x to Q1.15, rounded half up and saturated,
 *   x >= 0x3FFFC000 -> 32767, x < -0x40004000 -> -32768, else bits 15..30 of t = x + 2^14.
 * In range exactly when bits 31 and 30 of t agree (t is formed modulo 2^32; for x >= 0x7FFFC000
 * it wraps, the V flag of the addition marks that case as positive). Bit-exact with the C
 * version (checked in simavr by tests/core/test_core_kernels_avr).
 *
 * avr-gcc ABI: q in r25:r24, out in r23:r22. Only call-clobbered registers are used.
 */

    .section .text.qahrs_quat_to_q15_avr,"ax",@progbits
    .global qahrs_quat_to_q15_avr
    .type qahrs_quat_to_q15_avr, @function
qahrs_quat_to_q15_avr:
    movw r30, r24          /* Z = q */
    movw r26, r22          /* X = out */
    ldi  r18, 4
1:
    ld   r19, Z+           /* byte 0 is below the result */
    ld   r20, Z+
    ld   r21, Z+
    ld   r22, Z+
    subi r20, 0xC0         /* t = x + 0x4000 */
    sbci r21, 0xFF
    sbci r22, 0xFF
    brvs 3f                /* wrapped: x >= 0x7FFFC000 */
    mov  r23, r22          /* bit 30 xor bit 31 of t */
    lsl  r23
    eor  r23, r22
    brmi 2f                /* out of range: saturate by the sign of t */
    lsl  r20               /* bits 15..30 */
    rol  r21
    rol  r22
    st   X+, r21
    st   X+, r22
    dec  r18
    brne 1b
    ret
2:
    sbrc r22, 7
    rjmp 4f
3:
    ldi  r21, 0xFF         /* 32767 */
    ldi  r22, 0x7F
    rjmp 5f
4:
    ldi  r21, 0x00         /* -32768 */
    ldi  r22, 0x80
5:
    st   X+, r21
    st   X+, r22
    dec  r18
    brne 1b
    ret
    .size qahrs_quat_to_q15_avr, .-qahrs_quat_to_q15_avr
