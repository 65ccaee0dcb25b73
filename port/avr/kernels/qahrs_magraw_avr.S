/*
 * qahrs_magraw_avr.S: AVR kernel of qahrs_magmodel_apply_raw() (lib/src/qahrs_magmodel.c),
 * bit-exact with its portable reference qahrs_magmodel_apply_raw_c():
 *   out_i = floor((r_i0 x + r_i1 y + r_i2 z + 2^(s-1)) / 2^s) - c_i
 * The three 16 x 16 signed products of a row are summed exactly in 32 bits (|sum| < 1.5 2^29,
 * guaranteed by the model builder), then shifted right by s with round half up: the bit shifted
 * out last is bit s-1 of the sum and is added back (floor(x / 2^s) + bit_{s-1}(x) = the C form).
 *
 * Signed partial products: MULS/MULSU leave bit 15 of the product in C; `sbc acc3, zero` right
 * after them sign-extends the 16-bit partial product into the top byte. MULSU takes r16..r23
 * only: raw x, y, z live in r16..r21 and the coefficient in r22:r23.
 *
 * void qahrs_magmodel_apply_raw_avr(const qahrs_magmodel_raw_t *mr, const int16_t raw[3],
 *                                   fix16_t out[3]);
 * Layout on AVR (no padding, checked by a static assertion in the C file): r[9] at 0, s at 18,
 * c[3] at 19. avr-gcc ABI: mr in r25:r24, raw in r23:r22, out in r21:r20; r18..r27, r30, r31, r0
 * call-clobbered, r1 zero on return.
 * Proved bit-exact in simavr: tests/conv/test_conv_avr (on-target comparison with the C reference
 * over 120k vectors, and against the host build).
 */

#define ZERO r14
#define CNT  r15  /* bit shifts after the optional byte move */
#define TMP  r13
#define BYT  r12  /* nonzero: move one byte first (s >= 9) */
#define A0 r24
#define A1 r25
#define A2 r26
#define A3 r27
#define BL r22
#define BH r23

/* acc = (aH:aL) * (BH:BL), exact, starting a fresh row sum. */
.macro PROD_FIRST aL, aH
    ld   BL, Z+
    ld   BH, Z+
    muls \aH, BH
    movw A2, r0
    mul  \aL, BL
    movw A0, r0
    mulsu \aH, BL
    sbc  A3, ZERO
    add  A1, r0
    adc  A2, r1
    adc  A3, ZERO
    mulsu BH, \aL
    sbc  A3, ZERO
    add  A1, r0
    adc  A2, r1
    adc  A3, ZERO
.endm

/* acc += (aH:aL) * (BH:BL), exact. */
.macro PROD_ADD aL, aH
    ld   BL, Z+
    ld   BH, Z+
    muls \aH, BH
    add  A2, r0
    adc  A3, r1
    mul  \aL, BL
    add  A0, r0
    adc  A1, r1
    adc  A2, ZERO
    adc  A3, ZERO
    mulsu \aH, BL
    sbc  A3, ZERO
    add  A1, r0
    adc  A2, r1
    adc  A3, ZERO
    mulsu BH, \aL
    sbc  A3, ZERO
    add  A1, r0
    adc  A2, r1
    adc  A3, ZERO
.endm

/* out = round(acc / 2^s) - c (c at Z + coff), stored through Y+. */
.macro FINISH coff
    tst  BYT
    breq 1f
    mov  A0, A1
    mov  A1, A2
    mov  A2, A3
    lsl  A3
    sbc  A3, A3
1:
    mov  TMP, CNT
2:
    asr  A3
    ror  A2
    ror  A1
    ror  A0
    dec  TMP
    brne 2b
    adc  A0, ZERO
    adc  A1, ZERO
    adc  A2, ZERO
    adc  A3, ZERO
    ldd  r0, Z + \coff
    sub  A0, r0
    ldd  r0, Z + \coff + 1
    sbc  A1, r0
    ldd  r0, Z + \coff + 2
    sbc  A2, r0
    ldd  r0, Z + \coff + 3
    sbc  A3, r0
    st   Y+, A0
    st   Y+, A1
    st   Y+, A2
    st   Y+, A3
.endm

    .section .text.qahrs_magmodel_apply_raw_avr,"ax",@progbits
    .global qahrs_magmodel_apply_raw_avr
    .type qahrs_magmodel_apply_raw_avr, @function
qahrs_magmodel_apply_raw_avr:
    push r12
    push r13
    push r14
    push r15
    push r16
    push r17
    push r28
    push r29
    movw r30, r24          /* Z = mr */
    movw r26, r22          /* X = raw */
    movw r28, r20          /* Y = out */
    ld   r16, X+           /* x */
    ld   r17, X+
    ld   r18, X+           /* y */
    ld   r19, X+
    ld   r20, X+           /* z */
    ld   r21, X
    clr  ZERO
    /* s in 1..30: s >= 9 -> one byte move then s - 8 bit shifts; else s bit shifts */
    ldd  CNT, Z + 18
    clr  BYT
    mov  TMP, CNT
    ldi  r22, 9
    cp   TMP, r22
    brlo 3f
    inc  BYT
    ldi  r22, 8
    sub  CNT, r22
3:
    /* row 0: Z walks r[0..2]; afterwards Z = mr + 6, c_0 at mr + 19 = Z + 13 */
    PROD_FIRST r16, r17
    PROD_ADD   r18, r19
    PROD_ADD   r20, r21
    FINISH     13
    /* row 1: Z = mr + 12, c_1 at mr + 23 = Z + 11 */
    PROD_FIRST r16, r17
    PROD_ADD   r18, r19
    PROD_ADD   r20, r21
    FINISH     11
    /* row 2: Z = mr + 18, c_2 at mr + 27 = Z + 9 */
    PROD_FIRST r16, r17
    PROD_ADD   r18, r19
    PROD_ADD   r20, r21
    FINISH     9
    clr  r1
    pop  r29
    pop  r28
    pop  r17
    pop  r16
    pop  r15
    pop  r14
    pop  r13
    pop  r12
    ret
    .size qahrs_magmodel_apply_raw_avr, .-qahrs_magmodel_apply_raw_avr
