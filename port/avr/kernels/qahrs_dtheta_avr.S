/*
 * qahrs_dtheta_avr.S: AVR (enhanced core) kernel for qahrs_quat_add_dtheta (C reference
 * qahrs_quat_add_dtheta_c in lib/include/qahrs/qahrs_vec.h), the gyro increment of the Madgwick
 * integration without the C glue around its twelve products:
 *   dq = qs (x) [0, t] with every product qahrs_mul_q15x32(t_j, qs_k) rounded on its own,
 *   q_i += dq_i - step_i (modulo 2^32; no step when step == NULL)
 *     dw = -(tx x + ty y + tz z)   dx = tx w + tz y - ty z
 *     dy = ty w - tz x + tx z      dz = tz w + ty x - tx y
 * The four sums stay in registers (r2..r17), t_j is loaded once for its four products.
 *
 * Product (local routine prod): X = t * b + 2^14 (t signed 32, b signed 16), result = bits 15..46.
 * Only bits below 2^48 matter, so the signed product is formed modulo 2^48 from unsigned byte
 * products: t b = t_u b_u - 2^16 t_u [b < 0] - 2^32 b_u [t < 0] (mod 2^48), t_u, b_u the
 * operands' bit patterns read as unsigned. The unsigned column sums go into P1..P5 (bytes 1..5;
 * byte 0 is a0*b0's low byte only and never carries; the rounding 2^14 is 0x40 in byte 1); the
 * partial sums after column c stay below 2^(8c + 18), so the third byte of every addition
 * absorbs its carry. Then the two corrections, and bits 15..46 = ([P1..P5] << 1) bytes 2..5.
 * Bit-exact with the C reference (checked in simavr by tests/core/test_core_kernels_avr).
 *
 * avr-gcc ABI: q r25:r24, in r23:r22 (qahrs_dtheta_t: t[3] at 0, qs[4] at 12), step r21:r20.
 * r2..r17, r28, r29 are pushed; r1 is zero again on return.
 */

#define B0 r18
#define B1 r19
#define T0 r20
#define T1 r21
#define T2 r22
#define T3 r23
#define P1 r24
#define P2 r25
#define P3 r26
#define P4 r27
#define P5 r30
#define ZERO r31

#define QW 12
#define QX 14
#define QY 16
#define QZ 18

/* T = in->t[j] (Y = in) */
.macro LDT j
    ldd  T0, Y+4*\j+0
    ldd  T1, Y+4*\j+1
    ldd  T2, Y+4*\j+2
    ldd  T3, Y+4*\j+3
.endm

/* P2..P5 = qahrs_mul_q15x32(T, in->qs[k]) (off = byte offset of qs[k]) */
.macro PROD off
    ldd  B0, Y+\off
    ldd  B1, Y+\off+1
    rcall prod
.endm

.macro ADD4 a0, a1, a2, a3
    add  \a0, P2
    adc  \a1, P3
    adc  \a2, P4
    adc  \a3, P5
.endm

.macro SUB4 a0, a1, a2, a3
    sub  \a0, P2
    sbc  \a1, P3
    sbc  \a2, P4
    sbc  \a3, P5
.endm

/* a -= step[k] (Z walks the step vector) */
.macro SUBSTEP a0, a1, a2, a3
    ld   P1, Z+
    ld   P2, Z+
    ld   P3, Z+
    ld   P4, Z+
    sub  \a0, P1
    sbc  \a1, P2
    sbc  \a2, P3
    sbc  \a3, P4
.endm

    .section .text.qahrs_quat_add_dtheta_avr,"ax",@progbits
/* Local routine: P2..P5 = bits 15..46 of T * B + 2^14 (T, B kept; r0, r1, P1 clobbered). */
prod:
    ldi  P1, 0x40          /* rounding 2^14 */
    clr  P2
    clr  P3
    clr  P4
    clr  P5
    mul  T0, B0            /* column 0: only the high byte reaches byte 1 */
    add  P1, r1
    adc  P2, ZERO
    mul  T1, B0            /* column 1 */
    add  P1, r0
    adc  P2, r1
    adc  P3, ZERO
    mul  T0, B1
    add  P1, r0
    adc  P2, r1
    adc  P3, ZERO
    mul  T2, B0            /* column 2 */
    add  P2, r0
    adc  P3, r1
    adc  P4, ZERO
    mul  T1, B1
    add  P2, r0
    adc  P3, r1
    adc  P4, ZERO
    mul  T3, B0            /* column 3 */
    add  P3, r0
    adc  P4, r1
    adc  P5, ZERO
    mul  T2, B1
    add  P3, r0
    adc  P4, r1
    adc  P5, ZERO
    mul  T3, B1            /* column 4 (carry out of byte 5: modulo 2^48) */
    add  P4, r0
    adc  P5, r1
    sbrs B1, 7             /* b < 0: - 2^16 t_u */
    rjmp 1f
    sub  P2, T0
    sbc  P3, T1
    sbc  P4, T2
    sbc  P5, T3
1:
    sbrs T3, 7             /* t < 0: - 2^32 b_u */
    rjmp 2f
    sub  P4, B0
    sbc  P5, B1
2:
    lsl  P1                /* bits 15..46 */
    rol  P2
    rol  P3
    rol  P4
    rol  P5
    ret

    .global qahrs_quat_add_dtheta_avr
    .type qahrs_quat_add_dtheta_avr, @function
qahrs_quat_add_dtheta_avr:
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
    push r24               /* q, for the stores */
    push r25
    movw r28, r22          /* Y = in */
    movw r30, r24          /* Z = q: the sums start at q */
    ld   r2, Z+
    ld   r3, Z+
    ld   r4, Z+
    ld   r5, Z+
    ld   r6, Z+
    ld   r7, Z+
    ld   r8, Z+
    ld   r9, Z+
    ld   r10, Z+
    ld   r11, Z+
    ld   r12, Z+
    ld   r13, Z+
    ld   r14, Z+
    ld   r15, Z+
    ld   r16, Z+
    ld   r17, Z+
    cp   r20, r1           /* step == NULL? (r1 is zero on entry) */
    cpc  r21, r1
    breq 1f
    movw r30, r20
    SUBSTEP r2, r3, r4, r5
    SUBSTEP r6, r7, r8, r9
    SUBSTEP r10, r11, r12, r13
    SUBSTEP r14, r15, r16, r17
1:
    clr  ZERO
    LDT 0                  /* tx: dw -= tx x, dx += tx w, dy += tx z, dz -= tx y */
    PROD QX
    SUB4 r2, r3, r4, r5
    PROD QW
    ADD4 r6, r7, r8, r9
    PROD QZ
    ADD4 r10, r11, r12, r13
    PROD QY
    SUB4 r14, r15, r16, r17
    LDT 1                  /* ty: dw -= ty y, dx -= ty z, dy += ty w, dz += ty x */
    PROD QY
    SUB4 r2, r3, r4, r5
    PROD QZ
    SUB4 r6, r7, r8, r9
    PROD QW
    ADD4 r10, r11, r12, r13
    PROD QX
    ADD4 r14, r15, r16, r17
    LDT 2                  /* tz: dw -= tz z, dx += tz y, dy -= tz x, dz += tz w */
    PROD QZ
    SUB4 r2, r3, r4, r5
    PROD QY
    ADD4 r6, r7, r8, r9
    PROD QX
    SUB4 r10, r11, r12, r13
    PROD QW
    ADD4 r14, r15, r16, r17
    pop  r31               /* Z = q */
    pop  r30
    st   Z+, r2
    st   Z+, r3
    st   Z+, r4
    st   Z+, r5
    st   Z+, r6
    st   Z+, r7
    st   Z+, r8
    st   Z+, r9
    st   Z+, r10
    st   Z+, r11
    st   Z+, r12
    st   Z+, r13
    st   Z+, r14
    st   Z+, r15
    st   Z+, r16
    st   Z+, r17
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
    .size qahrs_quat_add_dtheta_avr, .-qahrs_quat_add_dtheta_avr
