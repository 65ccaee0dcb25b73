/*
 * qahrs_units_avr.S: AVR kernel of qahrs_units_apply() (lib/src/qahrs_units.c), bit-exact with
 * its portable reference qahrs_units_apply_c():
 *   out_i = floor((raw_i m + 2^(s-1)) / 2^s)        (raw signed 16 bit, m unsigned 16 bit)
 * The product is exact in 32 bits; the shift rounds half up by adding the bit shifted out last
 * (floor(x / 2^s) + bit_{s-1}(x) is the C form). s in 9..16: the low byte is dropped and the
 * remaining s - 8 bits are shifted by a multiplication with 2^(16 - s) (no bit loop).
 *
 * Signed x unsigned partial products: MULSU leaves bit 15 of the product in C; `sbc acc3, zero`
 * right after it sign-extends the 16-bit partial product. MULSU takes r16..r23 only.
 *
 * void qahrs_units_apply_avr(const qahrs_units_scale_t *sc, const int16_t raw[3], fix16_t out[3]);
 * Layout on AVR (no padding, checked by a static assertion in the C file): m at 0, half at 2,
 * s at 4, f = 2^(16-s) at 5. avr-gcc ABI: sc in r25:r24, raw in r23:r22, out in r21:r20; r18..r27, r30, r31, r0
 * call-clobbered, r1 zero on return.
 * Proved bit-exact in simavr: tests/conv/test_conv_avr (on-target comparison with the C reference
 * over 120k vectors per sensor family, and against the host build).
 */

#define ZERO r14
#define F    r15  /* 2^(16 - s): the last n = s - 8 bits of the shift as a multiplication */
#define AL r18
#define AH r19
#define ML r20
#define MH r21
#define A0 r22
#define A1 r23
#define A2 r24
#define A3 r25
#define Q0 r18    /* (reuses AL:AH once the product is formed) */
#define Q1 r19
#define Q2 r16
#define Q3 r17
#define SG r22    /* (reuses A0) */

/* One axis: x = raw * m (exact, A3..A0); y = x >> 8 (A3..A1, the dropped byte A0 is below the
 * rounding bit since s >= 9); P = y * F = y * 2^(8-n): floor(y / 2^n) is P >> 8 and bit n-1 of y
 * is bit 7 of P (the rounding bit). y's top byte is signed: its unsigned product is corrected by
 * subtracting F from P's top byte. |P| < 2^31, so P's four bytes are exact. */
.macro AXIS
    ld   AL, Z+
    ld   AH, Z+
    mul  AL, ML
    movw A0, r0
    mulsu AH, MH
    movw A2, r0
    mul  AL, MH
    add  A1, r0
    adc  A2, r1
    adc  A3, ZERO
    mulsu AH, ML
    sbc  A3, ZERO
    add  A1, r0
    adc  A2, r1
    adc  A3, ZERO
    mul  A1, F
    movw Q0, r0
    mul  A3, F
    movw Q2, r0
    mul  A2, F
    add  Q1, r0
    adc  Q2, r1
    adc  Q3, ZERO
    sbrc A3, 7
    sub  Q3, F
    mov  SG, Q3
    lsl  SG
    sbc  SG, SG            /* sign extension of the 24-bit result */
    lsl  Q0                /* C = rounding bit */
    adc  Q1, ZERO
    adc  Q2, ZERO
    adc  Q3, ZERO
    adc  SG, ZERO
    st   X+, Q1
    st   X+, Q2
    st   X+, Q3
    st   X+, SG
.endm

    .section .text.qahrs_units_apply_avr,"ax",@progbits
    .global qahrs_units_apply_avr
    .type qahrs_units_apply_avr, @function
qahrs_units_apply_avr:
    push r14
    push r15
    push r16
    push r17
    movw r26, r20          /* X = out (before r20:r21 become the mantissa) */
    movw r30, r24          /* Z = sc */
    ld   ML, Z
    ldd  MH, Z + 1
    ldd  F, Z + 5          /* f = 2^(16 - s), s in 9..16 (the builder sets both) */
    movw r30, r22          /* Z = raw */
    clr  ZERO
    AXIS
    AXIS
    AXIS
    clr  r1
    pop  r17
    pop  r16
    pop  r15
    pop  r14
    ret
    .size qahrs_units_apply_avr, .-qahrs_units_apply_avr
