/*
 * qahrs_dtheta_avr.S: AVR (enhanced core) kernel of qahrs_quat_add_gyro16_c
 * (lib/include/qahrs/qahrs_vec.h), the Madgwick filter's whole gyro increment: the gyro clamp,
 * t_j = qahrs_mul_q16(clamp(w_j, -lim, lim), hdt), then the body of qahrs_quat_add_dtheta16_c
 * (q += qs (x) [0, t] - step with 16 x 16 products):
 *   s = max(0, bitlength(OR (t_j ^ sign)) - 15), tm_j = round(t_j / 2^s) (+2^15 -> 32767),
 *   A_w = -(tx x + ty y + tz z), A_x = tx w + tz y - ty z, A_y = ty w - tz x + tx z,
 *   A_z = tz w + ty x - tx y (exact tm x qs products, modulo 2^32),
 *   q_k += round(A_k / 2^(15 - s)) - step_k (no step when step == NULL).
 * Domain t_j in [-2^30, 2^30) (s <= 15). Bit-exact with the C reference (checked in simavr by
 * tests/core/test_core_kernels_avr, ops 16 and 18).
 *
 * Both variable shifts are a byte move and one multiplication by a power of two:
 *  - tm_j: v = t_j (s <= 8) or floor(t_j / 2^8) (s >= 9) plus 2^b, b = s - 1 or s - 9, then
 *    tm_j = bits 8..23 of v * 2^(7 - b) (= floor(v / 2^(b + 1))): three MUL;
 *  - dq_k: R = 15 - s; for R >= 9 A_k is first moved down a byte (floor), then
 *    dq = bytes 1..4 of (v * 2^(8 - k) + 2^7), k = R or R - 8 in [1, 8]
 *    (= floor((v + 2^(k-1)) / 2^k), the rounding of the whole shift); R = 0 copies A_k.
 * The three mantissas stay in r16..r21 and the qs copy in r2..r9, so that each product is the
 * four MUL/MULS/MULSU of qahrs_mul16_avr on registers (MULSU needs r16..r23: the qs operand is
 * copied to r23:r22 with one MOVW).
 *
 * Until 2026-12-21 this file also held qahrs_quat_add_dtheta_avr (twelve 32 x 16 products
 * rounded one by one, 1,022-1,123 cycles) and an entry of the body with t from memory
 * (qahrs_quat_add_dtheta16_avr); the filter called neither any more and both went.
 */
#define D16_ZR r10
#define D16_MF r11

/* P = a * (r23:r22), signed 16 x 16 -> 32 (aH:aL in r16..r21), into r27:r24 */
.macro D16MUL aL, aH
    muls \aH, r23
    movw r26, r0
    mul  \aL, r22
    movw r24, r0
    mulsu \aH, r22
    sbc  r27, D16_ZR
    add  r25, r0
    adc  r26, r1
    adc  r27, D16_ZR
    mulsu r23, \aL
    sbc  r27, D16_ZR
    add  r25, r0
    adc  r26, r1
    adc  r27, D16_ZR
.endm

/* A (r15:r12) += / -= P */
.macro D16ADD
    add  r12, r24
    adc  r13, r25
    adc  r14, r26
    adc  r15, r27
.endm
.macro D16ADD_FIRST
    movw r12, r24
    movw r14, r26
.endm
.macro D16SUB
    sub  r12, r24
    sbc  r13, r25
    sbc  r14, r26
    sbc  r15, r27
.endm

/* one product into A: qs register pair qL (r2..r9), mantissa aL:aH, op D16ADD / D16SUB */
.macro D16TERM qL, aL, aH, op
    movw r22, \qL
    D16MUL \aL, \aH
    \op
.endm

/* tm = round(t / 2^s) for t in v3:v0 (moved down a byte already when s >= 9), RC = r26 = 2^b,
 * M = r27 = 2^(7 - b); result into oL:oH (r16..r21). */
.macro D16SCALE v0, v1, v2, v3, oL, oH
    add  \v0, r26
    adc  \v1, D16_ZR
    adc  \v2, D16_ZR
    adc  \v3, D16_ZR
    mul  \v0, r27
    mov  r25, r1
    mul  \v1, r27
    movw \oL, r0
    add  \oL, r25
    adc  \oH, D16_ZR
    mul  \v2, r27
    add  \oH, r0
    sbrc \v3, 7            /* v < 0: the mantissa is in range */
    rjmp 91f
    sbrs \oH, 7            /* v >= 0 and bit 15 set: +2^15, saturate */
    rjmp 91f
    ldi  \oL, 0xFF
    ldi  \oH, 0x7F
91:
.endm

/* OR of the bytes 1..3 of t ^ sign (v3:v1) into r24:r22 (first: a plain copy) */
.macro D16MAG v1, v2, v3, first
    mov  r25, \v3
    lsl  r25
    sbc  r25, r25
.if \first
    mov  r22, \v1
    eor  r22, r25
    mov  r23, \v2
    eor  r23, r25
    mov  r24, \v3
    eor  r24, r25
.else
    mov  r26, \v1
    eor  r26, r25
    or   r22, r26
    mov  r26, \v2
    eor  r26, r25
    or   r23, r26
    mov  r26, \v3
    eor  r26, r25
    or   r24, r26
.endif
.endm

/* move t (v3:v0) down one byte (floor(t / 2^8)) */
.macro D16DOWN v0, v1, v2, v3
    mov  \v0, \v1
    mov  \v1, \v2
    mov  \v2, \v3
    lsl  \v3
    sbc  \v3, \v3
.endm

    .section .text.qahrs_quat_add_gyro16_avr,"ax",@progbits
/* Local routine: q_k (Y) += round(A / 2^R) - step_k (Z, skipped when Z = 0); Y += 4, Z += 4.
 * Mode: D16_MF = 2^(8 - k) (0: R = 0, copy), T set: A first moved down a byte. Clobbers r0, r1,
 * r12..r15, r22..r27. */
d16fin:
    tst  D16_MF
    breq 3f
    brtc 1f
    mov  r12, r13          /* floor(A / 2^8) */
    mov  r13, r14
    mov  r14, r15
    lsl  r15
    sbc  r15, r15
1:
    ldi  r24, 0x80         /* byte 0 of v * M + 2^7 */
    mul  r12, D16_MF
    add  r24, r0
    mov  r25, r1
    adc  r25, D16_ZR
    mul  r13, D16_MF
    add  r25, r0
    mov  r26, r1
    adc  r26, D16_ZR
    mul  r14, D16_MF
    add  r26, r0
    mov  r27, r1
    adc  r27, D16_ZR
    mul  r15, D16_MF
    add  r27, r0
    mov  r12, r1
    adc  r12, D16_ZR
    sbrc r15, 7            /* v3 < 0: its unsigned product is 2^8 M too large */
    sub  r12, D16_MF
    rjmp 4f
3:
    mov  r25, r12          /* R = 0: dq = A */
    mov  r26, r13
    mov  r27, r14
    mov  r12, r15
4:
    /* dq = r12:r27:r26:r25; q_k += dq */
    ldd  r13, Y+0
    ldd  r14, Y+1
    ldd  r15, Y+2
    ldd  r24, Y+3
    add  r13, r25
    adc  r14, r26
    adc  r15, r27
    adc  r24, r12
    cp   r30, D16_ZR
    cpc  r31, D16_ZR
    breq 5f
    ld   r25, Z+
    ld   r26, Z+
    ld   r27, Z+
    ld   r12, Z+
    sub  r13, r25
    sbc  r14, r26
    sbc  r15, r27
    sbc  r24, r12
5:
    st   Y+, r13
    st   Y+, r14
    st   Y+, r15
    st   Y+, r24
    ret

d16body:                   /* X = q, Y = qs - 12, Z = step, ZR = 0, t in r5:r2, r9:r6, r15:r12 */
    push r26               /* q */
    push r27
    D16MAG r3, r4, r5, 1
    D16MAG r7, r8, r9, 0
    D16MAG r13, r14, r15, 0
    /* r24:r22 = bytes 3..1 of the OR; s and the multipliers */
    ldi  r27, 128          /* M = 2^(7 - b) */
    ldi  r26, 1            /* RC = 2^b */
    ldi  r25, 4            /* M_final = 2^(2 + b) */
    tst  r24
    brne 10f
    sbrc r23, 7
    rjmp 10f
    tst  r23
    brne 20f
    sbrc r22, 7
    rjmp 20f
    /* s = 0: the mantissas are t itself; R = 15: down a byte, k = 7 */
    movw r16, r2
    movw r18, r6
    movw r20, r12
    ldi  r25, 2
    mov  D16_MF, r25
    set
    rjmp 40f
10: /* s = 9 + b, b = bitlength(byte 3): t moved down a byte; R = 6 - b, no move, k = R */
    tst  r24
    breq 12f
11:
    lsr  r27
    lsl  r26
    lsl  r25
    lsr  r24
    brne 11b
12:
    mov  D16_MF, r25       /* 2^(2 + b), 0 for b = 6 (R = 0) */
    clt
    D16DOWN r2, r3, r4, r5
    D16DOWN r6, r7, r8, r9
    D16DOWN r12, r13, r14, r15
    rjmp 30f
20: /* s = 1 + b, b = bitlength(byte 2): R = 14 - b */
    tst  r23
    breq 22f
21:
    lsr  r27
    lsl  r26
    lsl  r25
    lsr  r23
    brne 21b
22:
    set                    /* b <= 5: R >= 9, down a byte, k = 6 - b, M_final = 2^(2 + b) */
    cpi  r26, 64
    brlo 23f
    clt                    /* b = 6: R = 8, M_final = 1; b = 7: R = 7, M_final = 2 */
    ldi  r25, 1
    sbrc r26, 7
    ldi  r25, 2
23:
    mov  D16_MF, r25
30:
    D16SCALE r2, r3, r4, r5, r16, r17
    D16SCALE r6, r7, r8, r9, r18, r19
    D16SCALE r12, r13, r14, r15, r20, r21
40:
    ldd  r2, Y+12          /* qs: w x y z */
    ldd  r3, Y+13
    ldd  r4, Y+14
    ldd  r5, Y+15
    ldd  r6, Y+16
    ldd  r7, Y+17
    ldd  r8, Y+18
    ldd  r9, Y+19
    pop  r29               /* Y = q */
    pop  r28
    /* dw = -(tx x + ty y + tz z) */
    clr  r12
    clr  r13
    movw r14, r12
    D16TERM r4, r16, r17, D16SUB
    D16TERM r6, r18, r19, D16SUB
    D16TERM r8, r20, r21, D16SUB
    rcall d16fin
    /* dx = tx w + tz y - ty z */
    D16TERM r2, r16, r17, D16ADD_FIRST
    D16TERM r6, r20, r21, D16ADD
    D16TERM r8, r18, r19, D16SUB
    rcall d16fin
    /* dy = ty w - tz x + tx z */
    D16TERM r2, r18, r19, D16ADD_FIRST
    D16TERM r4, r20, r21, D16SUB
    D16TERM r8, r16, r17, D16ADD
    rcall d16fin
    /* dz = tz w + ty x - tx y */
    D16TERM r2, r20, r21, D16ADD_FIRST
    D16TERM r4, r18, r19, D16ADD
    D16TERM r6, r16, r17, D16SUB
    rcall d16fin
    clr  r1
    pop  r29
    pop  r28
    pop  r17
    pop  r16
    pop  r15
    pop  r14
    pop  r13
    pop  r12
    pop  r11
    pop  r10
    pop  r9
    pop  r8
    pop  r7
    pop  r6
    pop  r5
    pop  r4
    pop  r3
    pop  r2
    ret

/*
 * qahrs_quat_add_gyro16_avr: kernel of qahrs_quat_add_gyro16_c (qahrs_vec.h): t_j =
 * qahrs_mul_q16_avr(clamp(w_j, -lim, lim), hdt) straight into the registers of the body above,
 * then the body. avr-gcc ABI: q r25:r24, qs r23:r22, w r21:r20, step r19:r18, hdt r17:r14,
 * lim r13:r10. r2..r17, r28, r29 are pushed here (the body's epilogue pops them); r1 is zero
 * again on return.
 */
/* r25:r22 = clamp(w_j, -lim, lim) * hdt (Q16.16 product), Y = w */
.macro G16THETA j
    ldd  r22, Y+4*\j+0
    ldd  r23, Y+4*\j+1
    ldd  r24, Y+4*\j+2
    ldd  r25, Y+4*\j+3
    cp   r10, r22          /* lim < w: w = lim */
    cpc  r11, r23
    cpc  r12, r24
    cpc  r13, r25
    brge 71f
    movw r22, r10
    movw r24, r12
    rjmp 72f
71:
    movw r18, r10          /* -lim */
    movw r20, r12
    com  r21
    com  r20
    com  r19
    neg  r18
    sbci r19, 0xFF
    sbci r20, 0xFF
    sbci r21, 0xFF
    cp   r22, r18          /* w < -lim: w = -lim */
    cpc  r23, r19
    cpc  r24, r20
    cpc  r25, r21
    brge 72f
    movw r22, r18
    movw r24, r20
72:
    movw r18, r14          /* hdt */
    movw r20, r16
    call qahrs_mul_q16_avr
.endm

    .global qahrs_quat_add_gyro16_avr
    .type qahrs_quat_add_gyro16_avr, @function
qahrs_quat_add_gyro16_avr:
    push r2
    push r3
    push r4
    push r5
    push r6
    push r7
    push r8
    push r9
    push r10
    push r11
    push r12
    push r13
    push r14
    push r15
    push r16
    push r17
    push r28
    push r29
    push r24               /* q */
    push r25
    push r22               /* qs */
    push r23
    push r18               /* step */
    push r19
    movw r28, r20          /* Y = w */
    G16THETA 0
    movw r2, r22
    movw r4, r24
    G16THETA 1
    movw r6, r22
    movw r8, r24
    G16THETA 2
    movw r12, r22
    movw r14, r24
    pop  r31               /* Z = step */
    pop  r30
    pop  r29               /* Y = qs - 12 (the body reads qs at Y+12) */
    pop  r28
    sbiw r28, 12
    pop  r27               /* X = q */
    pop  r26
    clr  r10
    rjmp d16body
    .size qahrs_quat_add_gyro16_avr, .-qahrs_quat_add_gyro16_avr
