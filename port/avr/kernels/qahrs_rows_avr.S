/*
 * qahrs_rows_avr.S: AVR (enhanced core) kernel for qahrs_quat_rows13 (lib/include/qahrs/qahrs_vec.h):
 * rows 1 and 3 of the rotation matrix of q (Q2.30) from nine 24-bit-operand products
 * (qahrs_mul_q30_24), modulo 2^32:
 *     r[0] = 2^30 - 2 (yy + zz)   r[1] = 2 (xy - wz)   r[2] = 2 (xz + wy)      (row 1)
 *     r[3] = 2 (xz - wy)          r[4] = 2 (yz + wx)   r[5] = 2^30 - 2 (xx + yy)  (row 3)
 * One call instead of nine: the products are the qahrs_mul24_avr.S column sums (local routine
 * mul24, shared by the nine products to keep flash small), operands loaded straight from the
 * quaternion, intermediate products kept in registers. Bit-exact with qahrs_quat_rows13_c (checked in simavr by
 * tests/core/test_core_kernels_avr).
 *
 * avr-gcc ABI: q in r25:r24, r in r23:r22. Call-saved registers used here are pushed.
 */

#define A1 r18
#define A2 r19
#define A3 r20
#define B1 r21
#define B2 r22
#define B3 r23
#define P1 r24
#define P2 r25
#define P3 r26
#define P4 r27
#define P5 r16
#define ZERO r17

/* P2..P5 = qahrs_mul_q30_24(q[oa], q[ob]) (byte offsets into the quaternion, Z = q): operands
 * loaded here, the column sums in the shared local routine mul24 below (one copy: flash). */
.macro MUL24 oa, ob
    ldd  A1, Z+\oa+1
    ldd  A2, Z+\oa+2
    ldd  A3, Z+\oa+3
    ldd  B1, Z+\ob+1
    ldd  B2, Z+\ob+2
    ldd  B3, Z+\ob+3
    rcall mul24
.endm

/* d = P (4 registers d0..d3) */
.macro SAVE d0, d1, d2, d3
    mov  \d0, P2
    mov  \d1, P3
    mov  \d2, P4
    mov  \d3, P5
.endm

/* P = 2 (P + d) or 2 (P - d) */
.macro ADD2 d0, d1, d2, d3
    add  P2, \d0
    adc  P3, \d1
    adc  P4, \d2
    adc  P5, \d3
    lsl  P2
    rol  P3
    rol  P4
    rol  P5
.endm
.macro SUB2 d0, d1, d2, d3  /* P = 2 (d - P) */
    sub  \d0, P2
    sbc  \d1, P3
    sbc  \d2, P4
    sbc  \d3, P5
    mov  P2, \d0
    mov  P3, \d1
    mov  P4, \d2
    mov  P5, \d3
    lsl  P2
    rol  P3
    rol  P4
    rol  P5
.endm

/* r[k] = P */
.macro STORE k
    std  Y+4*\k+0, P2
    std  Y+4*\k+1, P3
    std  Y+4*\k+2, P4
    std  Y+4*\k+3, P5
.endm

/* r[k] = 2^30 - P */
.macro STORE_ONE_MINUS k
    com  P2
    com  P3
    com  P4
    com  P5
    subi P2, 0xFF          /* -P = ~P + 1 */
    sbci P3, 0xFF
    sbci P4, 0xFF
    sbci P5, 0xFF
    subi P5, 0xC0          /* + 0x40 in the top byte */
    STORE \k
.endm

#define OW 0
#define OX 4
#define OY 8
#define OZ 12

    .section .text.qahrs_quat_rows13_avr,"ax",@progbits
/* Local routine: P2..P5 = bits 14..45 of [A3 A2 A1] * [B3 B2 B1] + 2^13 (qahrs_mul24_avr.S). */
mul24:
    mul  A1, B1            /* column 0: high byte + rounding 2^13 (bit 5 of byte 1) */
    mov  P1, r1
    ldi  P2, 0x20
    add  P1, P2
    clr  P2
    rol  P2
    clr  P3
    clr  P4
    clr  P5
    mul  A1, B2            /* column 1 */
    add  P1, r0
    adc  P2, r1
    adc  P3, ZERO
    mul  A2, B1
    add  P1, r0
    adc  P2, r1
    adc  P3, ZERO
    mul  A2, B2            /* column 2 */
    add  P2, r0
    adc  P3, r1
    adc  P4, ZERO
    mulsu B3, A1
    sbc  P4, ZERO
    sbc  P5, ZERO
    add  P2, r0
    adc  P3, r1
    adc  P4, ZERO
    adc  P5, ZERO
    mulsu A3, B1
    sbc  P4, ZERO
    sbc  P5, ZERO
    add  P2, r0
    adc  P3, r1
    adc  P4, ZERO
    adc  P5, ZERO
    mulsu B3, A2           /* column 3 */
    sbc  P5, ZERO
    add  P3, r0
    adc  P4, r1
    adc  P5, ZERO
    mulsu A3, B2
    sbc  P5, ZERO
    add  P3, r0
    adc  P4, r1
    adc  P5, ZERO
    muls A3, B3            /* column 4 */
    add  P4, r0
    adc  P5, r1
    lsl  P1                /* result = ([P1..P5] << 2) bytes P2..P5 */
    rol  P2
    rol  P3
    rol  P4
    rol  P5
    lsl  P1
    rol  P2
    rol  P3
    rol  P4
    rol  P5
    ret

    .global qahrs_quat_rows13_avr
    .type qahrs_quat_rows13_avr, @function
qahrs_quat_rows13_avr:
    push r4
    push r5
    push r6
    push r7
    push r8
    push r9
    push r10
    push r11
    push r16
    push r17
    push r28
    push r29
    movw r30, r24          /* Z = q */
    movw r28, r22          /* Y = r */
    clr  ZERO
    /* xz (r4..r7), wy: r[2] = 2 (xz + wy), r[3] = 2 (xz - wy) */
    MUL24 OX, OZ
    SAVE r4, r5, r6, r7
    MUL24 OW, OY
    SAVE r8, r9, r10, r11
    ADD2 r4, r5, r6, r7
    STORE 2
    mov  P2, r8            /* P = wy again */
    mov  P3, r9
    mov  P4, r10
    mov  P5, r11
    SUB2 r4, r5, r6, r7    /* 2 (xz - wy) */
    STORE 3
    /* yz, wx: r[4] = 2 (yz + wx) */
    MUL24 OY, OZ
    SAVE r4, r5, r6, r7
    MUL24 OW, OX
    ADD2 r4, r5, r6, r7
    STORE 4
    /* xy, wz: r[1] = 2 (xy - wz) */
    MUL24 OX, OY
    SAVE r4, r5, r6, r7
    MUL24 OW, OZ
    SUB2 r4, r5, r6, r7
    STORE 1
    /* yy (r8..r11), xx, zz: r[5] = 2^30 - 2 (xx + yy), r[0] = 2^30 - 2 (yy + zz) */
    MUL24 OY, OY
    SAVE r8, r9, r10, r11
    MUL24 OX, OX
    ADD2 r8, r9, r10, r11
    STORE_ONE_MINUS 5
    MUL24 OZ, OZ
    ADD2 r8, r9, r10, r11
    STORE_ONE_MINUS 0
    clr  r1
    pop  r29
    pop  r28
    pop  r17
    pop  r16
    pop  r11
    pop  r10
    pop  r9
    pop  r8
    pop  r7
    pop  r6
    pop  r5
    pop  r4
    ret
    .size qahrs_quat_rows13_avr, .-qahrs_quat_rows13_avr

/* qahrs_imu_objective_avr (C reference qahrs_imu_objective_c in lib/include/qahrs/qahrs_vec.h):
 * f_g = r3(q) - a in Q3.29 from six products through the same local routine mul24, modulo 2^32:
 *     fg[0] = xz - wy - (a0 >> 1),  fg[1] = yz + wx - (a1 >> 1),  fg[2] = 2^29 - xx - yy - (a2 >> 1)
 * avr-gcc ABI: q in r25:r24, a in r23:r22, fg in r21:r20. Call-saved registers used are pushed.
 * Bit-exact with the C reference (tests/core/test_core_kernels_avr, op 16). */

/* r4..r7 -= (a_i >> 1), a_i at X (advanced by 4); X (r26, r27 = P3, P4) is free between products */
.macro SUBA
    movw r26, r14
    ld   r18, X+
    ld   r19, X+
    ld   r20, X+
    ld   r21, X+
    movw r14, r26
    asr  r21
    ror  r20
    ror  r19
    ror  r18
    sub  r4, r18
    sbc  r5, r19
    sbc  r6, r20
    sbc  r7, r21
.endm

/* fg[k] = r4..r7 */
.macro STFG k
    std  Y+4*\k+0, r4
    std  Y+4*\k+1, r5
    std  Y+4*\k+2, r6
    std  Y+4*\k+3, r7
.endm

    .global qahrs_imu_objective_avr
    .type qahrs_imu_objective_avr, @function
qahrs_imu_objective_avr:
    push r4
    push r5
    push r6
    push r7
    push r14
    push r15
    push r16
    push r17
    push r28
    push r29
    movw r30, r24          /* Z = q */
    movw r14, r22          /* a (walking) */
    movw r28, r20          /* Y = fg */
    clr  ZERO
    /* fg[0] = xz - wy - (a0 >> 1) */
    MUL24 OX, OZ
    SAVE r4, r5, r6, r7
    MUL24 OW, OY
    sub  r4, P2
    sbc  r5, P3
    sbc  r6, P4
    sbc  r7, P5
    SUBA
    STFG 0
    /* fg[1] = yz + wx - (a1 >> 1) */
    MUL24 OY, OZ
    SAVE r4, r5, r6, r7
    MUL24 OW, OX
    add  r4, P2
    adc  r5, P3
    adc  r6, P4
    adc  r7, P5
    SUBA
    STFG 1
    /* fg[2] = 2^29 - (xx + yy + (a2 >> 1)) */
    MUL24 OX, OX
    SAVE r4, r5, r6, r7
    MUL24 OY, OY
    add  r4, P2
    adc  r5, P3
    adc  r6, P4
    adc  r7, P5
    movw r26, r14
    ld   r18, X+
    ld   r19, X+
    ld   r20, X+
    ld   r21, X+
    asr  r21
    ror  r20
    ror  r19
    ror  r18
    add  r4, r18
    adc  r5, r19
    adc  r6, r20
    adc  r7, r21
    ldi  r18, 0x00         /* 2^29 - t */
    ldi  r19, 0x00
    ldi  r20, 0x00
    ldi  r21, 0x20
    sub  r18, r4
    sbc  r19, r5
    sbc  r20, r6
    sbc  r21, r7
    std  Y+8, r18
    std  Y+9, r19
    std  Y+10, r20
    std  Y+11, r21
    clr  r1
    pop  r29
    pop  r28
    pop  r17
    pop  r16
    pop  r15
    pop  r14
    pop  r7
    pop  r6
    pop  r5
    pop  r4
    ret
    .size qahrs_imu_objective_avr, .-qahrs_imu_objective_avr
