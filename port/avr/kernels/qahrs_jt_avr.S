/*
 * qahrs_jt_avr.S: AVR kernel for qahrs_quat_rows13_grad (C reference qahrs_quat_rows13_grad_c
 * in lib/include/qahrs/qahrs_vec.h): g = J_z^T u (+ J_x^T v), the halved gradient over q of
 * u . r3(q) (+ v . r1(q)), exact int32 sums (modulo 2^32) of signed 16 x 16 products:
 *   g0 = x u1 - y u0                 (+ y v2 - z v1)
 *   g1 = z u0 + w u1 - x (2 u2)      (+ y v1 + z v2)
 *   g2 = z u1 - w u0 - y (2 u2)      (+ x v1 + w v2 - y (2 v0))
 *   g3 = x u0 + y u1                 (+ x v2 - w v1 - z (2 v0))
 * q = [w x y z] (Q1.15) is kept in registers, u, v are read per product; each product is
 * accumulated byte-exact (MULSU/MULS leave the product's sign in C: `sbc`/`adc` on the top byte
 * is its sign extension). Bit-exact with the C reference (checked in simavr by
 * tests/core/test_core_kernels_avr).
 *
 * avr-gcc ABI: qs r25:r24, uv r23:r22, g r21:r20, with_v r18. r2..r9, r16, r17, r28, r29 pushed.
 */

#define QW r2              /* r3:r2 */
#define QX r4
#define QY r6
#define QZ r8
#define A0 r16
#define A1 r17
#define B0 r18
#define B1 r19
#define ZERO r20
#define ACC0 r22
#define ACC1 r23
#define ACC2 r24
#define ACC3 r25
#define FLAG r21

/* B = uv[k] (Z = uv), optionally doubled */
.macro LOADB k
    ldd  B0, Z+2*\k
    ldd  B1, Z+2*\k+1
.endm
.macro LOADB2 k
    ldd  B0, Z+2*\k
    ldd  B1, Z+2*\k+1
    lsl  B0
    rol  B1
.endm

/* ACC += qreg * B */
.macro MAC qreg
    movw A0, \qreg
    muls A1, B1
    add  ACC2, r0
    adc  ACC3, r1
    mul  A0, B0
    add  ACC0, r0
    adc  ACC1, r1
    adc  ACC2, ZERO
    adc  ACC3, ZERO
    mulsu A1, B0
    sbc  ACC3, ZERO
    add  ACC1, r0
    adc  ACC2, r1
    adc  ACC3, ZERO
    mulsu B1, A0
    sbc  ACC3, ZERO
    add  ACC1, r0
    adc  ACC2, r1
    adc  ACC3, ZERO
.endm

/* ACC -= qreg * B */
.macro MSUB qreg
    movw A0, \qreg
    muls A1, B1
    sub  ACC2, r0
    sbc  ACC3, r1
    mul  A0, B0
    sub  ACC0, r0
    sbc  ACC1, r1
    sbc  ACC2, ZERO
    sbc  ACC3, ZERO
    mulsu A1, B0
    adc  ACC3, ZERO
    sub  ACC1, r0
    sbc  ACC2, r1
    sbc  ACC3, ZERO
    mulsu B1, A0
    adc  ACC3, ZERO
    sub  ACC1, r0
    sbc  ACC2, r1
    sbc  ACC3, ZERO
.endm

.macro CLRACC
    clr  ACC0
    clr  ACC1
    movw ACC2, ACC0
.endm

/* g[k] = ACC (Y = g) */
.macro STOREG k
    std  Y+4*\k+0, ACC0
    std  Y+4*\k+1, ACC1
    std  Y+4*\k+2, ACC2
    std  Y+4*\k+3, ACC3
.endm

    .section .text.qahrs_quat_rows13_grad_avr,"ax",@progbits
    .global qahrs_quat_rows13_grad_avr
    .type qahrs_quat_rows13_grad_avr, @function
qahrs_quat_rows13_grad_avr:
    push r2
    push r3
    push r4
    push r5
    push r6
    push r7
    push r8
    push r9
    push r16
    push r17
    push r28
    push r29
    movw r26, r24          /* X = qs: q into r2..r9 */
    ld   r2, X+
    ld   r3, X+
    ld   r4, X+
    ld   r5, X+
    ld   r6, X+
    ld   r7, X+
    ld   r8, X+
    ld   r9, X
    movw r30, r22          /* Z = uv */
    movw r28, r20          /* Y = g */
    mov  FLAG, r18
    clr  ZERO
    /* g0 = x u1 - y u0 (+ y v2 - z v1) */
    CLRACC
    LOADB 1
    MAC  QX
    LOADB 0
    MSUB QY
    tst  FLAG
    brne 111f
    rjmp 1f               /* (beyond a branch's reach) */
111:
    LOADB 5
    MAC  QY
    LOADB 4
    MSUB QZ
1:
    STOREG 0
    /* g1 = z u0 + w u1 - x (2 u2) (+ y v1 + z v2) */
    CLRACC
    LOADB 0
    MAC  QZ
    LOADB 1
    MAC  QW
    LOADB2 2
    MSUB QX
    tst  FLAG
    brne 122f
    rjmp 2f               /* (beyond a branch's reach) */
122:
    LOADB 4
    MAC  QY
    LOADB 5
    MAC  QZ
2:
    STOREG 1
    /* g2 = z u1 - w u0 - y (2 u2) (+ x v1 + w v2 - y (2 v0)) */
    CLRACC
    LOADB 1
    MAC  QZ
    LOADB 0
    MSUB QW
    LOADB2 2
    MSUB QY
    tst  FLAG
    brne 133f
    rjmp 3f               /* (beyond a branch's reach) */
133:
    LOADB 4
    MAC  QX
    LOADB 5
    MAC  QW
    LOADB2 3
    MSUB QY
3:
    STOREG 2
    /* g3 = x u0 + y u1 (+ x v2 - w v1 - z (2 v0)) */
    CLRACC
    LOADB 0
    MAC  QX
    LOADB 1
    MAC  QY
    tst  FLAG
    brne 144f
    rjmp 4f               /* (beyond a branch's reach) */
144:
    LOADB 5
    MAC  QX
    LOADB 4
    MSUB QW
    LOADB2 3
    MSUB QZ
4:
    STOREG 3
    clr  r1
    pop  r29
    pop  r28
    pop  r17
    pop  r16
    pop  r9
    pop  r8
    pop  r7
    pop  r6
    pop  r5
    pop  r4
    pop  r3
    pop  r2
    ret
    .size qahrs_quat_rows13_grad_avr, .-qahrs_quat_rows13_grad_avr
