/*
 * qahrs_sumsq_avr.S: AVR (enhanced core) kernel for qahrs_sumsq_q28 (lib/src/qahrs_vec.c), the
 * squared norm of n int32 values from 16 x 16 products:
 *     acc = sum over i of  h_i^2 + floor((h_i l_i + 2^14) / 2^15)   (mod 2^32)
 * with |c_i| = h_i 2^16 + l_i (unsigned halves, |INT32_MIN| = 2^31). Bit-exact with the C
 * definition in qahrs_vec.c (qahrs_sumsq_q28_c); checked in simavr by
 * tests/core/test_core_kernels_avr.
 *
 * Per value: |c| (two's complement negate), h^2 added straight into the accumulator (h0^2, 2 h0 h1,
 * h1^2), t = h l + 2^14 in three bytes (the lowest byte of h0 l0 has no other contribution and
 * never carries, so it is dropped), then t >> 15 = (t3:t2:t1) << 1, top two bytes, added.
 *
 * avr-gcc ABI: c in r25:r24, n in r22; result in r25:r22. r15..r17 are call-saved (pushed).
 */

#define ACC0 r18
#define ACC1 r19
#define ACC2 r20
#define ACC3 r21
#define C0 r22
#define C1 r23
#define C2 r24 /* h0 after the abs */
#define C3 r25 /* h1 */
#define T1 r30
#define T2 r31
#define T3 r16
#define ZERO r17
#define CNT r15

    .section .text.qahrs_sumsq_q28_avr,"ax",@progbits
    .global qahrs_sumsq_q28_avr
    .type qahrs_sumsq_q28_avr, @function
qahrs_sumsq_q28_avr:
    push r15
    push r16
    push r17
    movw r26, r24          /* X = c */
    mov  CNT, r22
    clr  ZERO
    clr  ACC0
    clr  ACC1
    movw ACC2, ACC0
    tst  CNT
    breq 3f
1:
    ld   C0, X+
    ld   C1, X+
    ld   C2, X+
    ld   C3, X+
    sbrs C3, 7
    rjmp 2f
    com  C3                /* |c| = -c (INT32_MIN -> 2^31 as unsigned) */
    com  C2
    com  C1
    neg  C0
    sbci C1, 0xFF
    sbci C2, 0xFF
    sbci C3, 0xFF
2:
    /* acc += h^2, h = C3:C2 */
    mul  C2, C2
    add  ACC0, r0
    adc  ACC1, r1
    adc  ACC2, ZERO
    adc  ACC3, ZERO
    mul  C3, C3
    add  ACC2, r0
    adc  ACC3, r1
    mul  C2, C3
    add  ACC1, r0
    adc  ACC2, r1
    adc  ACC3, ZERO
    add  ACC1, r0
    adc  ACC2, r1
    adc  ACC3, ZERO
    /* t = h l + 2^14, bytes T1..T3 */
    mul  C2, C0            /* h0 l0 */
    mov  T1, r1
    ldi  T2, 0x40
    add  T1, T2
    clr  T2                /* clr keeps C */
    adc  T2, ZERO
    clr  T3
    mul  C2, C1            /* h0 l1 */
    add  T1, r0
    adc  T2, r1
    adc  T3, ZERO
    mul  C3, C0            /* h1 l0 */
    add  T1, r0
    adc  T2, r1
    adc  T3, ZERO
    mul  C3, C1            /* h1 l1 */
    add  T2, r0
    adc  T3, r1
    /* acc += t >> 15 = ((T3:T2:T1) << 1) >> 8 (t < 2^31: nothing above T3) */
    lsl  T1
    rol  T2
    rol  T3
    add  ACC0, T2
    adc  ACC1, T3
    adc  ACC2, ZERO
    adc  ACC3, ZERO
    dec  CNT
    brne 1b
3:
    movw r22, ACC0
    movw r24, ACC2
    clr  r1
    pop  r17
    pop  r16
    pop  r15
    ret
    .size qahrs_sumsq_q28_avr, .-qahrs_sumsq_q28_avr
