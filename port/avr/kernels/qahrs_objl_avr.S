/*
 * qahrs_objl_avr.S: AVR kernel for qahrs_marg_objective_l (C reference qahrs_marg_objective_l_c in
 * lib/include/qahrs/qahrs_vec.h), the Madgwick MARG objective values and Jacobian weights from
 * the unnormalised field c of qahrs_vec3_prep (struct: c[3] at +0, n28 at +12), the same
 * operations in the same order without the C glue:
 *   r = rows 1 and 3 of R(q) (qahrs_quat_rows13_avr, written into fv as scratch)
 *   bz = sum mul_q30_24(r3_j, c_j), bzh = bz >> 1, bxh = sqrt_nr(n28 - mul_q30(bzh, bzh)),
 *   bx = 2 bxh, bxh15, bzh15 = qahrs_q30_to_q15(bxh, bzh)
 *   kh = (clz(n28) & ~1) / 2, y = rsqrt_mant_fast(n28 << 2 kh), y2h = (y^2) >> 16,
 *   wx, wz = wgt(bxh15), wgt(bzh15) (qahrs_objl_weight_c: h / L^2 in Q2.14)
 *   fb_i = ((mul_q30_24(bx, r1_i) + mul_q30_24(bz, r3_i)) >> 1) - (c_i >> 1)
 *   fv_i = mul_q15x32(fb_i, wz) + (r3_i >> 2) - (a_i >> 2),  fv_3+i = mul_q15x32(fb_i, wx)
 * (modulo 2^32; the product kernels of this directory; sqrt_nr = qahrs_sqrt_q30_nr_c, the local
 * routine below, also global as qahrs_sqrt_q30_nr_avr). fv[i] holds r1_i, then
 * mul_q30_24(bx, r1_i), then fb_i, then the result; fv[3 + i] holds r3_i until v_i. Domain
 * n28 >= 2^26 (qahrs_vec3_prep of a non-zero vector). Bit-exact with the C reference (checked
 * in simavr by tests/core/test_core_kernels_avr, op 42).
 *
 * avr-gcc ABI: q r25:r24, a r23:r22, p r21:r20, fv r19:r18. r2..r17, r28, r29 are pushed.
 */

#define BX0 r6             /* bx: r9:r6 */
#define BX2 r8
#define BZ0 r10            /* bz: r13:r10 */
#define BZ2 r12

/* r21:r18 = [ptr + off] >> 2 (arithmetic) */
#include "qahrs_nr16.inc"

.macro LD4SAR2 ptr, off
    ldd  r18, \ptr+\off
    ldd  r19, \ptr+\off+1
    ldd  r20, \ptr+\off+2
    ldd  r21, \ptr+\off+3
    asr  r21
    ror  r20
    ror  r19
    ror  r18
    asr  r21
    ror  r20
    ror  r19
    ror  r18
.endm

.macro LDB off
    ldd  r18, Y+\off
    ldd  r19, Y+\off+1
    ldd  r20, Y+\off+2
    ldd  r21, Y+\off+3
.endm

.macro ST4 off
    std  Y+\off, r22
    std  Y+\off+1, r23
    std  Y+\off+2, r24
    std  Y+\off+3, r25
.endm

.macro ADD4
    add  r22, r18
    adc  r23, r19
    adc  r24, r20
    adc  r25, r21
.endm

.macro SUB4
    sub  r22, r18
    sbc  r23, r19
    sbc  r24, r20
    sbc  r25, r21
.endm

/* bz (+)= mul_q30_24(r3_j, m_j) */
.macro BZTERM j, first
    ldd  r22, Y+12+4*\j
    ldd  r23, Y+13+4*\j
    ldd  r24, Y+14+4*\j
    ldd  r25, Y+15+4*\j
    movw r30, r4
    ldd  r18, Z+4*\j
    ldd  r19, Z+4*\j+1
    ldd  r20, Z+4*\j+2
    ldd  r21, Z+4*\j+3
    call qahrs_mul_q30_24_avr
.if \first
    movw r10, r22
    movw r12, r24
.else
    add  r10, r22
    adc  r11, r23
    adc  r12, r24
    adc  r13, r25
.endif
.endm

/* r21:r18 = [ptr + off] >> 1 (arithmetic) */
.macro LD4SAR1 ptr, off
    ldd  r18, \ptr+\off
    ldd  r19, \ptr+\off+1
    ldd  r20, \ptr+\off+2
    ldd  r21, \ptr+\off+3
    asr  r21
    ror  r20
    ror  r19
    ror  r18
.endm

/* component i of u (fv[i]) and v (fv[3 + i]) */
.macro OBJ i
    movw r22, BX0          /* mul_q30_24(bx, r1_i) -> fv[i] */
    movw r24, BX2
    LDB  4*\i
    call qahrs_mul_q30_24_avr
    ST4  4*\i
    movw r22, BZ0          /* + mul_q30_24(bz, r3_i) */
    movw r24, BZ2
    LDB  12+4*\i
    call qahrs_mul_q30_24_avr
    LDB  4*\i
    ADD4
    asr  r25               /* >> 1 */
    ror  r24
    ror  r23
    ror  r22
    movw r30, r4           /* - (c_i >> 1): fb_i -> fv[i] */
    LD4SAR1 Z, 4*\i
    SUB4
    ST4  4*\i
    movw r20, r16          /* u_i = mul_q15x32(fb_i, wz) + (r3_i >> 2) - (a_i >> 2) */
    call qahrs_mul_q15x32_avr
    LD4SAR2 Y, 12+4*\i
    ADD4
    movw r30, r2
    LD4SAR2 Z, 4*\i
    SUB4
    LDB  4*\i              /* fb_i back, u_i out */
    ST4  4*\i
    movw r22, r18
    movw r24, r20
    movw r20, r14          /* v_i = mul_q15x32(fb_i, wx) */
    call qahrs_mul_q15x32_avr
    ST4  12+4*\i
.endm

    .section .text.qahrs_marg_objective_l_avr,"ax",@progbits
/* Local routine: r25:r24 = qahrs_q30_to_q15(r25:r22) = sat16(floor(x / 2^15) + bit 14 of x);
 * clobbers r18, r19, r22, r23, T. */
q15:
    bst  r23, 6            /* bit 14 */
    lsl  r23               /* [r18 r25 r24] = x >> 15 (24-bit signed) */
    rol  r24
    rol  r25
    sbc  r18, r18
    brtc 1f
    subi r24, 0xFF         /* + 1 */
    sbci r25, 0xFF
    sbci r18, 0xFF
1:
    mov  r19, r25          /* fits in int16 iff r18 is the sign extension of r25 */
    lsl  r19
    sbc  r19, r19
    cp   r19, r18
    breq 2f
    ldi  r24, 0xFF         /* saturate by the sign */
    ldi  r25, 0x7F
    sbrs r18, 7
    rjmp 2f
    ldi  r24, 0x00
    ldi  r25, 0x80
2:
    ret

/* Local routine: r25:r24 = qahrs_objl_weight_c(h15 = r23:r22, y2h = r21:r20, kh = r26)
 * = sat16(round(mulsu(h15, y2h) / 2^(18 - 2 kh))); r27 = 0 on entry (kept); clobbers r18,
 * r19, r22, r23. */
wgt:
    mul  r22, r20          /* P = h15 * y2h in [r25 r24 r19 r18] */
    movw r18, r0
    mulsu r23, r21
    movw r24, r0
    mulsu r23, r20
    sbc  r25, r27
    add  r19, r0
    adc  r24, r1
    adc  r25, r27
    mul  r22, r21
    add  r19, r0
    adc  r24, r1
    adc  r25, r27
    clr  r1
    mov  r23, r25          /* r23 = sign extension of P */
    lsl  r23
    sbc  r23, r23
    cpi  r26, 1
    brlo 3f
    breq 2f
    /* kh = 2: (P + 2^13) >> 14 = ([r23 r25 r24] << 2) | (r19 >> 6) */
    subi r19, 0xE0         /* + 0x20 into byte 1 */
    brcs 1f
    subi r24, 0xFF
    sbci r25, 0xFF
    sbci r23, 0xFF
1:
    lsl  r19
    rol  r24
    rol  r25
    rol  r23
    lsl  r19
    rol  r24
    rol  r25
    rol  r23
    rjmp 4f
2:  /* kh = 1: (P + 2^15) >> 16 = [r23 r25 r24] + carry */
    subi r19, 0x80
    brcs 4f
    subi r24, 0xFF
    sbci r25, 0xFF
    sbci r23, 0xFF
    rjmp 4f
3:  /* kh = 0: (P + 2^17) >> 18 (fits in 15 bits) */
    subi r24, 0xFE         /* + 2 into byte 2 */
    sbci r25, 0xFF
    asr  r25
    ror  r24
    asr  r25
    ror  r24
    ret
4:  /* saturate [r23 r25 r24] to int16 */
    mov  r22, r25
    lsl  r22
    sbc  r22, r22
    cp   r22, r23
    breq 5f
    ldi  r24, 0xFF
    ldi  r25, 0x7F
    sbrs r23, 7
    rjmp 5f
    ldi  r24, 0x00
    ldi  r25, 0x80
5:
    ret

/* Local routine: r25:r22 = qahrs_sqrt_q30_nr_c(r25:r22) (qahrs_vec.h): Newton (Heron) step on
 * the fast table rsqrt. Uses r6..r9 (t, then r), r14 (k/2), r15 (zero), r16, r17 (e, then y0)
 * and four bytes of stack (s0) without saving them; clobbers r18..r27, r30, r31. */
sqrt_nr:
    mov  r18, r22          /* x <= 0: 0 */
    or   r18, r23
    or   r18, r24
    or   r18, r25
    breq 8f
    tst  r25
    brpl 1f
8:
    clr  r22
    clr  r23
    movw r24, r22
    ret
1:
    clr  r14               /* k / 2: shift x left by 2 until bit 30 or 31 is set */
    rjmp 3f
2:
    lsl  r22
    rol  r23
    rol  r24
    rol  r25
    lsl  r22
    rol  r23
    rol  r24
    rol  r25
    inc  r14
3:
    cpi  r25, 0x40
    brlo 2b
    movw r6, r22           /* t = mm >> 2 */
    movw r8, r24
    lsr  r9
    ror  r8
    ror  r7
    ror  r6
    lsr  r9
    ror  r8
    ror  r7
    ror  r6
    call qahrs_rsqrt_mant_fast_avr
    movw r16, r24          /* e = y0 - 2^15 */
    subi r17, 0x80
    movw r22, r6           /* s0 = t + mul_q15x32(t, e) */
    movw r24, r8
    movw r20, r16
    call qahrs_mul_q15x32_avr
    add  r22, r6
    adc  r23, r7
    adc  r24, r8
    adc  r25, r9
    push r22               /* s0 */
    push r23
    push r24
    push r25
    movw r18, r22          /* r = t - mul_q30(s0, s0) */
    movw r20, r24
    call qahrs_mul_q30_avr
    sub  r6, r22
    sbc  r7, r23
    sbc  r8, r24
    sbc  r9, r25
    movw r22, r6           /* r' = low 16 bits of (r + 2) >> 2 */
    mov  r24, r8
    subi r22, 0xFE
    sbci r23, 0xFF
    sbci r24, 0xFF
    lsr  r24
    ror  r23
    ror  r22
    lsr  r24
    ror  r23
    ror  r22
    QAHRS_NR16_CORR_P      /* qahrs_nr16.inc: y0 = e + 2^15; r21:r18 = r' y0 + 2^13; r15 = 0 */
    mov  r22, r21          /* corr = P >> 14 in [r23 r22 r21 r20] */
    lsl  r22
    sbc  r22, r22
    lsl  r19
    rol  r20
    rol  r21
    rol  r22
    lsl  r19
    rol  r20
    rol  r21
    rol  r22
    mov  r23, r22
    lsl  r23
    sbc  r23, r23
    movw r18, r20          /* corr in r21:r18 */
    movw r20, r22
    pop  r25               /* s1 = s0 + corr */
    pop  r24
    pop  r23
    pop  r22
    add  r22, r18
    adc  r23, r19
    adc  r24, r20
    adc  r25, r21
    /* sqrt(x) = s1 2^(1 - k/2): k/2 = 0: s1 << 1; 1: s1; else rounded >> (k/2 - 1) */
    tst  r14
    brne 4f
    lsl  r22
    rol  r23
    rol  r24
    rol  r25
    ret
4:
    dec  r14
    breq 7f
    dec  r14               /* t = s1 >> (k/2 - 2), then (t >> 1) + (t & 1) */
    breq 6f
5:
    asr  r25
    ror  r24
    ror  r23
    ror  r22
    dec  r14
    brne 5b
6:
    mov  r18, r22
    andi r18, 1
    asr  r25
    ror  r24
    ror  r23
    ror  r22
    add  r22, r18
    adc  r23, r15
    adc  r24, r15
    adc  r25, r15
7:
    ret

/* The global entry of sqrt_nr, called by no library code: it lets tests/core/test_core_kernels_avr
 * (op 43) prove the local routine on its own (a rounding mutation of its correction fails 757 of
 * op 43's 120,000 vectors, 2 of op 42's), and sits in a section of its own so that the firmware
 * does not keep it (36 B). */
    .pushsection .text.qahrs_sqrt_q30_nr_avr,"ax",@progbits
    .global qahrs_sqrt_q30_nr_avr
    .type qahrs_sqrt_q30_nr_avr, @function
qahrs_sqrt_q30_nr_avr:
    push r6
    push r7
    push r8
    push r9
    push r14
    push r15
    push r16
    push r17
    rcall sqrt_nr
    pop  r17
    pop  r16
    pop  r15
    pop  r14
    pop  r9
    pop  r8
    pop  r7
    pop  r6
    ret
    .size qahrs_sqrt_q30_nr_avr, .-qahrs_sqrt_q30_nr_avr
    .popsection

    .global qahrs_marg_objective_l_avr
    .type qahrs_marg_objective_l_avr, @function
qahrs_marg_objective_l_avr:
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
    movw r2, r22           /* a */
    movw r4, r20           /* p (c at +0, n28 at +12) */
    movw r28, r18          /* Y = fv */
    movw r22, r18          /* rows 1 and 3 of R(q) into fv */
    call qahrs_quat_rows13_avr
    BZTERM 0, 1
    BZTERM 1, 0
    BZTERM 2, 0
    movw r22, BZ0          /* bzh = bz >> 1; bxh = sqrt_q30(n28 - mul_q30(bzh, bzh)) */
    movw r24, BZ2
    asr  r25
    ror  r24
    ror  r23
    ror  r22
    movw r18, r22
    movw r20, r24
    call qahrs_mul_q30_avr
    movw r30, r4
    ldd  r18, Z+12
    ldd  r19, Z+13
    ldd  r20, Z+14
    ldd  r21, Z+15
    sub  r18, r22
    sbc  r19, r23
    sbc  r20, r24
    sbc  r21, r25
    movw r22, r18
    movw r24, r20
    rcall sqrt_nr
    movw BX0, r22          /* bxh */
    movw BX2, r24
    rcall q15              /* bxh15 */
    movw r14, r24
    lsl  r6                /* bx = 2 bxh */
    rol  r7
    rol  r8
    rol  r9
    movw r22, BZ0
    movw r24, BZ2
    asr  r25
    ror  r24
    ror  r23
    ror  r22
    rcall q15              /* bzh15 */
    movw r16, r24
    /* 1/L^2: kh = (clz(n28) & ~1) / 2, y = rsqrt_fast(n28 << 2 kh), y2h = (y^2) >> 16 */
    movw r30, r4
    ldd  r22, Z+12
    ldd  r23, Z+13
    ldd  r24, Z+14
    ldd  r25, Z+15
    clr  r26
6:
    cpi  r25, 0x40
    brsh 7f
    cpi  r26, 16           /* (n28 = 0, outside the domain: no endless loop) */
    breq 7f
    lsl  r22
    rol  r23
    rol  r24
    rol  r25
    lsl  r22
    rol  r23
    rol  r24
    rol  r25
    inc  r26
    rjmp 6b
7:
    push r26
    call qahrs_rsqrt_mant_fast_avr
    pop  r26
    clr  r27
    mul  r24, r24
    movw r18, r0
    mul  r25, r25
    movw r20, r0
    mul  r24, r25
    add  r19, r0
    adc  r20, r1
    adc  r21, r27
    add  r19, r0
    adc  r20, r1
    adc  r21, r27
    movw r22, r14          /* wx = weight(bxh15) */
    rcall wgt
    movw r14, r24
    movw r22, r16          /* wz = weight(bzh15) */
    rcall wgt
    movw r16, r24
    OBJ 0
    OBJ 1
    OBJ 2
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
    .size qahrs_marg_objective_l_avr, .-qahrs_marg_objective_l_avr
