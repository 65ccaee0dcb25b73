/*
 * qahrs_nr16.inc: the 16 x 16 product of the Newton-step corrections in qahrs_unitnr_avr.S
 * (precise 1/sqrt of the unit vector) and qahrs_objl_avr.S (bx = sqrt(t)), one macro so that both
 * expand the same instructions. In: r17:r16 = e = y0 - 2^15 (the fast rsqrt's mantissa minus one),
 * r23:r22 = r' (signed). Out: y0 = e + 2^15 in r17:r16, P + 2^13 in r21:r18 with P = r' y0 (signed x
 * unsigned), r15 = 0, r1 = 0. The callers take corr = (P + 2^13) >> 14 from it (C reference:
 * qahrs_nr16_corr_c() in qahrs_vec.h).
 */
.macro QAHRS_NR16_CORR_P
    subi r17, 0x80         /* y0 = e + 2^15 */
    clr  r15               /* zero */
    mul  r22, r16          /* P = r' y0 (signed x unsigned) in r21:r18 */
    movw r18, r0
    mulsu r23, r17
    movw r20, r0
    mulsu r23, r16
    sbc  r21, r15
    add  r19, r0
    adc  r20, r1
    adc  r21, r15
    mul  r22, r17
    add  r19, r0
    adc  r20, r1
    adc  r21, r15
    clr  r1
    ldi  r22, 0x20         /* + 2^13 */
    add  r19, r22
    adc  r20, r15
    adc  r21, r15
.endm
