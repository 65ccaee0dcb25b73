/*
 * qahrs_prep_avr.S: AVR kernel for qahrs_vec3_prep (lib/src/qahrs_vec.c; the C function is the
 * reference), the field input of the Madgwick MARG objective qahrs_marg_objective_l:
 *   m = OR |v_i|; m == 0 -> c = 0, n28 = 0, return QAHRS_ERR_DEGENERATE (-3);
 *   z = clz(m); c_i = v_i * 2^(z - 2) for z >= 2, else v_i >> (2 - z)  (largest |c| in
 *   [2^29, 2^30]); n28 = qahrs_sumsq_q28(c, 3) (the qahrs_sumsq_q28_avr kernel); return 0.
 * The shift is the one of qahrs_unit_avr.S (whole bytes by moves, the remaining bits by one
 * multiply per byte), by z - 2 instead of z - 1; its own section, so that firmware without the
 * Madgwick MARG filter does not keep it. Bit-exact with the C version (checked in simavr by
 * tests/core/test_core_kernels_avr, op 41).
 *
 * avr-gcc ABI: v in r25:r24, p in r23:r22; int result in r25:r24. r28, r29 pushed.
 */

    .section .text.qahrs_vec3_prep_avr,"ax",@progbits
    .global qahrs_vec3_prep_avr
    .type qahrs_vec3_prep_avr, @function
qahrs_vec3_prep_avr:
    push r28
    push r29
    movw r30, r24          /* Z = v */
    movw r28, r22          /* Y = p */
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
    /* m == 0: c = 0, n28 = 0, return -3 */
    ldi  r26, 16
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
    ldi  r27, 3
    cpi  r26, 2
    brsh 7f
6:                         /* z = 0, 1: c = v >> (2 - z) */
    ld   r22, Z+
    ld   r23, Z+
    ld   r24, Z+
    ld   r25, Z+
    asr  r25
    ror  r24
    ror  r23
    ror  r22
    sbrc r26, 0
    rjmp 61f
    asr  r25
    ror  r24
    ror  r23
    ror  r22
61:
    st   Y+, r22
    st   Y+, r23
    st   Y+, r24
    st   Y+, r25
    dec  r27
    brne 6b
    rjmp 20f
7:
    subi r26, 2            /* k = z - 2: whole bytes r19, bits r20 */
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
    sbiw r28, 12           /* Y = p */
    movw r24, r28          /* n28 = qahrs_sumsq_q28(c, 3) */
    ldi  r22, 3
    call qahrs_sumsq_q28_avr
    std  Y+12, r22
    std  Y+13, r23
    std  Y+14, r24
    std  Y+15, r25
    clr  r24               /* QAHRS_OK */
    clr  r25
90:
    pop  r29
    pop  r28
    ret
    .size qahrs_vec3_prep_avr, .-qahrs_vec3_prep_avr
