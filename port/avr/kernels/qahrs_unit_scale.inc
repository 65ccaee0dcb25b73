/*
 * qahrs_unit_scale.inc: the first steps shared by the unit-vector kernels qahrs_unit_avr.S
 * (qahrs_vec3_unit_q30) and qahrs_unitnr_avr.S (qahrs_vec3_unit_nr), one assembler macro so that
 * both expand exactly the same instructions. On entry (after the caller's own saves of r12..r15 or
 * r12..r17): r24:r25 = v, r22:r23 = u. It saves r28/r29, sets Z = v, Y = u; m = OR |v_i|
 * (m == 0: to the caller's label 90, the degenerate exit); z = clz(m); c_i = v_i >> 1 or
 * v_i << (z - 1) into u[]; leaves Y = u. Numeric labels 1..20 and 71 are the macro's.
 * QAHRS_UNIT_KK_ROUND (second macro, after the rsqrt): in r25:r22 = y, T set when k = 2; out
 * r25:r22 = kk = round(y / 2^(2 - k/2)) (half up), r18 clobbered, r1 = 0 expected. Label 22.
 */
.macro QAHRS_UNIT_SCALE_C
    push r28
    push r29
    movw r30, r24          /* Z = v */
    movw r28, r22          /* Y = u */
    /* m = OR |v_i| in r18..r21 */
    clr  r18
    clr  r19
    movw r20, r18
    ldi  r26, 3
1:
    ld   r22, Z+
    ld   r23, Z+
    ld   r24, Z+
    ld   r25, Z+
    sbrs r25, 7
    rjmp 2f
    com  r25
    com  r24
    com  r23
    neg  r22
    sbci r23, 0xFF
    sbci r24, 0xFF
    sbci r25, 0xFF
2:
    or   r18, r22
    or   r19, r23
    or   r20, r24
    or   r21, r25
    dec  r26
    brne 1b
    sbiw r30, 12           /* Z = v again */
    /* z = clz(m) into r26: whole zero bytes, then the bits of the top non-zero byte */
    clr  r26
    tst  r21
    brne 4f
    ldi  r26, 8
    mov  r21, r20
    tst  r21
    brne 4f
    ldi  r26, 16
    mov  r21, r19
    tst  r21
    brne 4f
    ldi  r26, 24
    mov  r21, r18
    tst  r21
    brne 4f
    /* m == 0: u = 0, return -3 */
    ldi  r26, 12
3:
    st   Y+, r1
    dec  r26
    brne 3b
    ldi  r24, 0xFD
    ldi  r25, 0xFF
    rjmp 90f
4:
    sbrc r21, 7            /* bits: shift the top byte left until its bit 7 is set */
    rjmp 5f
    inc  r26
    lsl  r21
    rjmp 4b
5:
    /* c_i into u[i] */
    ldi  r27, 3
    tst  r26
    brne 7f
6:                         /* z == 0: c = v >> 1 */
    ld   r22, Z+
    ld   r23, Z+
    ld   r24, Z+
    ld   r25, Z+
    asr  r25
    ror  r24
    ror  r23
    ror  r22
    st   Y+, r22
    st   Y+, r23
    st   Y+, r24
    st   Y+, r25
    dec  r27
    brne 6b
    rjmp 20f
7:
    dec  r26               /* k = z - 1: whole bytes r19, bits r20 */
    mov  r19, r26
    lsr  r19
    lsr  r19
    lsr  r19
    mov  r21, r26
    andi r21, 7
    ldi  r20, 1            /* the bits as a multiply by M = 2^bits (r20; bits 0: M = 1) */
    tst  r21
    breq 8f
71:
    lsl  r20
    dec  r21
    brne 71b
8:
    ld   r22, Z+
    ld   r23, Z+
    ld   r24, Z+
    ld   r25, Z+
    mov  r21, r19
    tst  r21
    breq 10f
9:
    mov  r25, r24          /* << 8 */
    mov  r24, r23
    mov  r23, r22
    clr  r22
    dec  r21
    brne 9b
10:
    cpi  r20, 1
    breq 12f
    /* c * M: the low part of byte j * M (low bits zero) and the high part of byte j-1 * M (its
     * top bits) do not overlap: combined by OR, no carries; the top byte's high part drops out */
    mul  r25, r20
    mov  r25, r0
    mul  r24, r20
    or   r25, r1
    mov  r24, r0
    mul  r23, r20
    or   r24, r1
    mov  r23, r0
    mul  r22, r20
    or   r23, r1
    mov  r22, r0
12:
    st   Y+, r22
    st   Y+, r23
    st   Y+, r24
    st   Y+, r25
    dec  r27
    brne 8b
    clr  r1                /* (the multiplies used it) */
20:
    sbiw r28, 12           /* Y = u */
.endm

.macro QAHRS_UNIT_KK_ROUND
    brts 22f
    asr  r25               /* k == 0: t = y >> 1 */
    ror  r24
    ror  r23
    ror  r22
22:
    /* round(t / 2) = (t >> 1) + (t & 1) */
    mov  r18, r22
    andi r18, 1
    asr  r25
    ror  r24
    ror  r23
    ror  r22
    add  r22, r18
    adc  r23, r1
    adc  r24, r1
    adc  r25, r1
.endm
