/*
 * qahrs_block_avr.S: AVR kernel for qahrs_block_scale16 (C reference qahrs_block_scale16_c in
 * lib/include/qahrs/qahrs_vec.h): block floating point of n int32 values to int16 mantissas,
 *     m = OR |in_i|,  s = bitlength(m) - bits,
 *     out_i = low 16 bits of round(in_i / 2^s) (half up) for s > 0, of in_i * 2^-s for s <= 0.
 *
 * Pass 1 ORs the magnitudes; the bit length comes from the top non-zero byte (halving steps,
 * no loop; likewise the multiplier 2^(8 - bits) below, since 2026-12-21). Pass 2 shifts each
 * value: s > 0 as t = in >> (s - 1) (byte moves for the multiple of 8, then the remaining bits
 * by one multiply of the 3-byte window by 2^(8 - bits): only bits 0..16 of t reach the result,
 * which fits in 17 bits) and (t + 1) >> 1;
 * s <= 0 as a left shift of the low word. Bit-exact with the C reference (checked in simavr by
 * tests/core/test_core_kernels_avr).
 *
 * avr-gcc ABI: in r25:r24, out r23:r22, n r20, bits r18. r16, r17, r28, r29 are pushed; r1 is
 * used as a loop counter (and by the multiplies) and is zero again on return.
 */

#define X0 r22
#define X1 r23
#define X2 r24
#define X3 r25
#define M0 r18
#define M1 r19
#define M2 r20
#define M3 r21
#define NCOPY r16
#define BITS r17
#define S r18              /* after pass 1 (M0 is dead by then) */
#define NB r19             /* whole bytes of s - 1 */
#define NBIT r20           /* remaining bits of s - 1 */
#define TMP r21

    .section .text.qahrs_block_scale16_avr,"ax",@progbits
    .global qahrs_block_scale16_avr
    .type qahrs_block_scale16_avr, @function
qahrs_block_scale16_avr:
    tst  r20
    brne 1f
    ret
1:
    push r16
    push r17
    push r28
    push r29
    movw r26, r24          /* X = in (walking) */
    movw r30, r24          /* Z = in (kept for pass 2) */
    movw r28, r22          /* Y = out */
    mov  NCOPY, r20
    mov  BITS, r18
    clr  M0
    clr  M1
    movw M2, M0
    mov  r1, NCOPY
    /* pass 1: M = OR |in_i| (INT32_MIN -> 2^31) */
2:
    ld   X0, X+
    ld   X1, X+
    ld   X2, X+
    ld   X3, X+
    sbrs X3, 7
    rjmp 3f
    com  X3
    com  X2
    com  X1
    neg  X0
    sbci X1, 0xFF
    sbci X2, 0xFF
    sbci X3, 0xFF
3:
    or   M0, X0
    or   M1, X1
    or   M2, X2
    or   M3, X3
    dec  r1
    brne 2b
    /* bit length of M into X0: 8 * (index of the top non-zero byte) + its bit length */
    ldi  X0, 24
    mov  X1, M3
    tst  X1
    brne 5f
    ldi  X0, 16
    mov  X1, M2
    tst  X1
    brne 5f
    ldi  X0, 8
    mov  X1, M1
    tst  X1
    brne 5f
    ldi  X0, 0
    mov  X1, M0
5:
    /* + bit length of X1 (0..8) by halving steps: 4, 2, 1 bits, then the last bit */
    cpi  X1, 0x10
    brlo 6f
    swap X1
    andi X1, 0x0F
    subi X0, -4
6:
    cpi  X1, 4
    brlo 7f
    lsr  X1
    lsr  X1
    subi X0, -2
7:
    cpi  X1, 2
    brlo 8f
    lsr  X1
    subi X0, -1
8:
    add  X0, X1
    sub  X0, BITS          /* s = bit length - bits */
    mov  S, X0
    movw r26, r30          /* X = in again */
    mov  r1, NCOPY
    tst  S                 /* s <= 0: left shift (20: is beyond a branch's reach) */
    breq 19f
    brpl 18f
19:
    rjmp 20f
18:
    /* s > 0: t = in >> (s - 1), out = (t + 1) >> 1 */
    mov  NBIT, S
    dec  NBIT
    mov  NB, NBIT
    lsr  NB
    lsr  NB
    lsr  NB                /* (s - 1) >> 3 */
    andi NBIT, 7           /* (s - 1) & 7 */
    /* the bit shift right by b = NBIT as a multiply by M = 2^(8 - b) (b > 0), high bytes kept;
     * M = 0 marks b = 0. The multiplies clobber r1: the value counter moves to r31. */
    mov  r31, r1
    clr  r1
    mov  TMP, NBIT
    ldi  NBIT, 0
    tst  TMP
    breq 10f
    neg  TMP               /* M = 2^(8 - b) from the bits of t = 8 - b (1..7) */
    subi TMP, -8
    ldi  NBIT, 1
    sbrc TMP, 0
    ldi  NBIT, 2
    sbrs TMP, 1
    rjmp 9f
    lsl  NBIT
    lsl  NBIT
9:
    sbrc TMP, 2
    swap NBIT
10:
    ld   X0, X+
    ld   X1, X+
    ld   X2, X+
    ld   X3, X+
    cpi  NB, 1
    brlo 13f
    breq 11f
    cpi  NB, 2
    breq 12f
    mov  X0, X3            /* 3 bytes */
    lsl  X3
    sbc  X1, X1
    mov  X2, X1
    rjmp 13f
11:
    mov  X0, X1            /* 1 byte */
    mov  X1, X2
    mov  X2, X3
    rjmp 13f
12:
    mov  X0, X2            /* 2 bytes */
    mov  X1, X3
    lsl  X3
    sbc  X2, X2
13:
    tst  NBIT
    breq 15f
    /* [X2 X1 X0] * M, M = 2^k (k = 8 - b): bytes 1..3 are the window >> b. The high part of
     * byte j * M (its top k bits) and the low part of byte j+1 * M (low k bits zero) do not
     * overlap, so they combine by OR without carries; only bit 0 of the new top byte (bit 16
     * of t) reaches the result, so the top byte may be multiplied unsigned. */
    mul  X0, NBIT
    mov  r30, r1
    mul  X1, NBIT
    or   r30, r0
    mov  X3, r1
    mul  X2, NBIT
    or   X3, r0
    mov  X2, r1
    mov  X0, r30
    mov  X1, X3
15:
    subi X0, 0xFF          /* t + 1 */
    sbci X1, 0xFF
    sbci X2, 0xFF
    asr  X2
    ror  X1
    ror  X0
    st   Y+, X0
    st   Y+, X1
    dec  r31
    brne 10b
    clr  r1
    rjmp 30f
    /* s <= 0: out = low word of in << -s */
20:
    neg  S                 /* -s in [0, bits] */
21:
    ld   X0, X+
    ld   X1, X+
    adiw r26, 2
    mov  TMP, S
    tst  TMP
    breq 23f
22:
    lsl  X0
    rol  X1
    dec  TMP
    brne 22b
23:
    st   Y+, X0
    st   Y+, X1
    dec  r1
    brne 21b
30:
    pop  r29
    pop  r28
    pop  r17
    pop  r16
    ret
    .size qahrs_block_scale16_avr, .-qahrs_block_scale16_avr
