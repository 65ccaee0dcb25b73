/*
 * qahrs_units_avr.S: AVR kernel of qahrs_units_apply() (lib/src/qahrs_units.c), bit-exact with
 * its portable reference qahrs_units_apply_c():
 *   out_i = floor((raw_i m + 2^(s-1)) / 2^s)        (raw signed 16 bit, m unsigned 16 bit)
 * The product is exact in 32 bits; the shift rounds half up by adding the bit shifted out last
 * (floor(x / 2^s) + bit_{s-1}(x) is the C form). s >= 9: one byte move, then s - 8 bit shifts.
 *
 * Signed x unsigned partial products: MULSU leaves bit 15 of the product in C; `sbc acc3, zero`
 * right after it sign-extends the 16-bit partial product. MULSU takes r16..r23 only.
 *
 * void qahrs_units_apply_avr(const qahrs_units_scale_t *sc, const int16_t raw[3], fix16_t out[3]);
 * Layout on AVR (no padding, checked by a static assertion in the C file): m at 0, half at 2,
 * s at 4. avr-gcc ABI: sc in r25:r24, raw in r23:r22, out in r21:r20; r18..r27, r30, r31, r0
 * call-clobbered, r1 zero on return.
 * Proved bit-exact in simavr: tests/conv/test_conv_avr (on-target comparison with the C reference
 * over 120k vectors per sensor family, and against the host build).
 */

#define ZERO r14
#define CNT  r15
#define TMP  r16
#define BYT  r17
#define AL r18
#define AH r19
#define ML r20
#define MH r21
#define A0 r22
#define A1 r23
#define A2 r24
#define A3 r25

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
    st   X+, A0
    st   X+, A1
    st   X+, A2
    st   X+, A3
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
    ldd  CNT, Z + 4        /* s, 8..16 */
    movw r30, r22          /* Z = raw */
    clr  ZERO
    clr  BYT
    ldi  TMP, 9
    cp   CNT, TMP
    brlo 3f
    inc  BYT
    ldi  TMP, 8
    sub  CNT, TMP
3:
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
