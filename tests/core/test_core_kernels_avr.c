/*
 * On-target bit-exactness of the speed kernels of the Madgwick filter (port/avr/kernels/
 * qahrs_mul24_avr.S, qahrs_sumsq_avr.S, qahrs_rows_avr.S,
 * qahrs_block_avr.S, qahrs_rsqrt_avr.S,
 * qahrs_unit_avr.S, qahrs_renorm_avr.S, qahrs_jt_avr.S, qahrs_dtheta_avr.S, qahrs_gstep_avr.S,
 * qahrs_q15_avr.S, qahrs_objl_avr.S, qahrs_prep_avr.S, qahrs_unitnr_avr.S),
 * firmware built at the shipping
 * optimisation level, run in simavr and compared with the portable C reference on the host: >=
 * 100,000 vectors per kernel: all pairs of edge values (INT32_MIN/MAX, 0, +-1, byte-boundary and
 * sign-boundary patterns of the 24-bit operand, Q2.30 unit values), edge x random, exact rounding
 * ties, random operands of random magnitude. Prints the cycles per call (call overhead included).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <math.h>
#include <stdlib.h>
#include <cmocka.h>

#include "qahrs_avrsim.h"
#include "qahrs/qahrs_vec.h"

#define BATCH 64
#define NVEC  120000L

static const char *elf_path;
static int expect_kernels = -1; /* --expect-kernels=0/1: what g_kernels must be (-1: unchecked) */
static qahrs_avrsim_t *sim;

static uint64_t rng_state;
static uint32_t rnd(void)
{
    rng_state ^= rng_state >> 12; /* xorshift64* */
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return (uint32_t)((rng_state * 2685821657736338717ull) >> 32);
}

static int32_t rnd_operand(void)
{
    uint32_t kind = rnd() % 8, v = rnd();
    if (kind < 3) {
        unsigned bits = rnd() % 33;
        v = bits >= 32 ? v : (v & ((1u << bits) - 1u));
        if (rnd() & 1) {
            v = 0u - v;
        }
    } else if (kind == 3) {
        static const uint8_t pat[] = {0x00, 0xFF, 0x80, 0x7F, 0x01, 0xFE};
        v = 0;
        for (int i = 0; i < 4; i++) {
            v |= (uint32_t)((rnd() & 1) ? pat[rnd() % sizeof pat] : (uint8_t)rnd()) << (8 * i);
        }
    }
    return (int32_t)v;
}

static const int32_t edges[] = {0,
                                1,
                                -1,
                                0xFF,
                                0x100,
                                -0x100,
                                -0x101,
                                0x1FF,
                                INT32_MAX,
                                INT32_MIN,
                                INT32_MAX - 0xFF,
                                INT32_MIN + 0x100,
                                1 << 29,
                                (1 << 29) - 1,
                                -(1 << 29),
                                1 << 30,
                                (1 << 30) - 1,
                                -(1 << 30),
                                -(1 << 30) - 1,
                                1 << 21,
                                (1 << 21) - 0x100,
                                -(1 << 21),
                                1 << 22,
                                -(1 << 22),
                                0x7FFF00,
                                -0x800000,
                                0x800000,
                                0xFFFF00,
                                0x1000000,
                                -0x1000000,
                                0x7F7F7F7F,
                                (int32_t)0x80808080,
                                0x01010101,
                                (int32_t)0xFF00FF00,
                                0x00FF00FF,
                                (int32_t)0x80FF0000,
                                0x7F00FF00,
                                0x5A827999,
                                -0x5A827999,
                                0x2D413CCD,
                                46341 << 15,
                                -(46341 << 15)};
#define NEDGES ((long)(sizeof edges / sizeof edges[0]))

/* Operands for the renormalisation: every pair (a, b) has a^2 + b^2 = (1 + eps) / 2 in Q2.30,
 * so that each quaternion {a_k, b_k, a_k+1, b_k+1} has |q|^2 = 1 + eps (the series branch
 * for |eps| < 2^-7), at the branch boundary, or far away (the precise branch, |q|^2 from 0.03,
 * below the clamp at 1/4, to 2.9); one pair in five instead puts q near an axis (one component
 * +-sqrt(1 + eps), the others tiny), eps in the series range and at its edges. */
static void renorm_operands(long i, int32_t *a, int32_t *b, double edge_eps)
{
    const double th = (double)rnd() / 4294967296.0 * 6.283185307179586;
    double eps;
    if ((i >> 1) % 5 == 4) {
        /* near an axis: q_2j = {+-sqrt(1 + eps), t, t', t''} with tiny t (0, +-1, byte edges),
         * eps across the series range and its edges (d28 = +-(2^21 - 1) and beyond): the
         * extreme component and sign patterns of the series branch's 32 x 24 products */
        static const int32_t tiny[] = {0, 1, -1, 0xFF, -0x100, 0x7FFF, -0x8000, 0x1FF};
        const double edge = ((rnd() & 1) ? 1.0 : -1.0) * (edge_eps - 4e-9 * (rnd() % 5));
        const double ee = (rnd() & 1) ? ((double)rnd() / 4294967296.0 - 0.5) * 0.0156 : edge;
        const double w = sqrt(1.0 + ee) * 1073741824.0;
        *a = (i & 1) ? tiny[rnd() % 8u] : (int32_t)lround((rnd() & 1) ? w : -w);
        *b = tiny[rnd() % 8u];
        return;
    }
    switch ((i >> 1) % 5) { /* vectors 2j, 2j + 1 share the case: q_2j has |q|^2 = 1 + eps */
    case 0:
        eps = ((double)rnd() / 4294967296.0 - 0.5) * 0.0156;
        break; /* series */
    case 1:
        eps = ((double)rnd() / 4294967296.0 - 0.5) * 1e-5;
        break; /* near 1 */
    case 2:
        eps = (double)rnd() / 4294967296.0 * 2.9 - 0.97;
        break; /* far: 0.03 .. 2.9 */
    default:
        eps = (i & 8) ? edge_eps : -edge_eps;
        break; /* branch edge */
    }
    const double r = sqrt(0.5 * (1.0 + eps)) * 1073741824.0;
    *a = (int32_t)lround(r * cos(th));
    *b = (int32_t)lround(r * sin(th));
    if (i % 97 == 3) {
        *a += (int32_t)(rnd() % 9) - 4; /* lattice neighbours of the boundary */
    }
}

static void operands(long i, int32_t *a, int32_t *b)
{
    if (i < NEDGES * NEDGES) {
        *a = edges[i / NEDGES];
        *b = edges[i % NEDGES];
    } else if (i < NEDGES * NEDGES + 30000) {
        const int32_t e = edges[rnd() % NEDGES], r = rnd_operand();
        *a = (i & 1) ? e : r;
        *b = (i & 1) ? r : e;
    } else if (i < NEDGES * NEDGES + 45000) {
        /* (a >> 8) = +-2^(12 - k) times an odd (b >> 8) puts the product on a rounding tie */
        *a = (int32_t)((uint32_t)1 << (20 - rnd() % 3)) + (int32_t)(rnd() & 0xFF);
        if (rnd() & 1) {
            *a = -*a;
        }
        *b = rnd_operand() | 0x100;
    } else {
        *a = rnd_operand();
        *b = rnd_operand();
    }
}

/* Op 44 (qahrs_vec3_unit_nr) stream. The kernel's 1/|c| ends in kk, whose low byte the three
 * 24-bit final products drop: an error of one LSB in y (the correction's rounding, the inline
 * squared norm's rounding) reaches u only when it moves kk >> 8, i.e. for about one vector in
 * 300, and a wrong rounding constant of the correction corr = (P + 2^13) >> 14 changes corr only
 * for P within 2^8 of a rounding step: ~2 random vectors in 120,000 see such a mutation.
 * unit_nr_probe() runs the reference's steps up to kk (qahrs_vec.h, for choosing vectors only; the
 * expected values still come from qahrs_vec3_unit_nr itself) and returns
 * 1: an error of +-1 in y moves kk >> 8 (reaches u), 2: an error of +-1 in corr does, with
 *    P + 2^13 within 2^8 of a multiple of 2^14 (the corr rounding at stake),
 * 4: y saturated at 2^31 - 1 (m' = 2^30 + small: the table's first entry 65535), 8: P + 2^13 is
 *    an exact multiple of 2^14 (a rounding tie of the correction). */
static int32_t unit_nr_kk(int32_t y, uint8_t k)
{
    return k >= 4u ? y : qahrs_rshift_round32(y, (uint8_t)(2u - (k >> 1)));
}

static int32_t unit_nr_y(uint16_t y0, int32_t corr)
{
    const uint32_t y1 = ((uint32_t)y0 << 15) + (uint32_t)corr;
    return y1 > 0x7FFFFFFFu ? INT32_MAX : (int32_t)y1;
}

static unsigned unit_nr_probe(const qahrs_vec3_t *v)
{
    const int32_t in[3] = {v->x, v->y, v->z};
    const uint32_t m = qahrs_abs32(in[0]) | qahrs_abs32(in[1]) | qahrs_abs32(in[2]);
    if (m == 0u) {
        return 0u;
    }
    const uint8_t z = qahrs_clz32(m);
    int32_t c[3];
    for (unsigned i = 0; i < 3u; i++) {
        c[i] = z == 0u ? in[i] >> 1 : (int32_t)((uint32_t)in[i] << (z - 1u));
    }
    const uint32_t n28 = qahrs_sumsq_q28_c(c, 3);
    const uint8_t k = (uint8_t)(qahrs_clz32(n28) & 0xFEu);
    const uint32_t mm = n28 << k;
    const uint16_t y0 = qahrs_rsqrt_mant_fast(mm);
    const int16_t e = (int16_t)(y0 - 32768u);
    const int32_t x = (int32_t)(mm >> 2);
    const int32_t t1 = (int32_t)((uint32_t)x + (uint32_t)qahrs_mul_q15x32(x, e));
    const int32_t t2 = (int32_t)((uint32_t)t1 + (uint32_t)qahrs_mul_q15x32(t1, e));
    const uint32_t d = (uint32_t)QAHRS_Q30_ONE - (uint32_t)t2;
    const int32_t p = qahrs_mul16su((int16_t)(uint16_t)((d + 2u) >> 2), y0) + 8192;
    const int32_t corr = p >> 14, y = unit_nr_y(y0, corr);
    assert_int_equal(y, qahrs_rsqrt_mant_nr16_c(mm)); /* the probe follows the reference */
    const int32_t kh = unit_nr_kk(y, k) >> 8;
    unsigned f = 0;
    if (unit_nr_kk(y == INT32_MAX ? y : y + 1, k) >> 8 != kh || unit_nr_kk(y - 1, k) >> 8 != kh) {
        f |= 1u;
    }
    const uint32_t pr = (uint32_t)p & 0x3FFFu;
    if ((pr >= 0x3F00u && unit_nr_kk(unit_nr_y(y0, corr + 1), k) >> 8 != kh) ||
        (pr < 0x100u && unit_nr_kk(unit_nr_y(y0, corr - 1), k) >> 8 != kh)) {
        f |= 2u;
    }
    if (((uint32_t)y0 << 15) + (uint32_t)corr > 0x7FFFFFFFu) {
        f |= 4u;
    }
    if (pr == 0u) {
        f |= 8u;
    }
    return f;
}

/* The op-44 vector of element k of a batch (fw_core_kernels.c: as op 8). */
static qahrs_vec3_t unit_nr_vec(const int32_t *a, const int32_t *b, unsigned k, unsigned n)
{
    const unsigned j = k + 1u < n ? k + 1u : 0u;
    const qahrs_vec3_t v = {a[k] >> ((uint32_t)b[k] & 31u), b[k], a[j] >> ((uint32_t)b[j] & 31u)};
    return v;
}

#define UNR_FIRST (NEDGES * NEDGES + 30000)
#define UNR_END   (NEDGES * NEDGES + 90000)
static int unr_sat(long i) /* one special vector in eight: the saturation of y */
{
    return i % 8 == 5;
}

/* Starting operands of special element k (global index i): vector k is (a_k >> s_k, b_k,
 * a_k+1 >> s_k+1), s = b & 31. A saturation vector is (0 or -1, +-(2^30 + 32 j) | 31, 0 or -1):
 * s = 31 for it and for the element after it (whose x is its z); the others have s = 0 and
 * components of random size. */
static void unit_nr_operands(long i, long iprev, int32_t *a, int32_t *b)
{
    if (unr_sat(i)) {
        const uint32_t j = rnd() % 64u;
        const int32_t m = (int32_t)(0x40000000u + 32u * j);
        *a = (int32_t)rnd();
        *b = (int32_t)((((rnd() & 1) ? (uint32_t)m : 0u - (uint32_t)m) & ~31u) | 31u);
        return;
    }
    *a = (int32_t)rnd() >> (rnd() % 3u);
    *b = (int32_t)(((uint32_t)((int32_t)rnd() >> (rnd() % 4u)) & ~31u) |
                   (unr_sat(iprev) ? 31u : 0u));
}

static long unr_stats[5]; /* vectors with flag 1, 2, 4, 8 of unit_nr_probe; of which searched */

/* Moves each non-saturation special vector of the batch onto flag 1 (one in eight onto flags 1
 * and 2) by stepping its z (a_k+1, when s_k+1 = 0) or its y (b_k by multiples of 32, keeping s):
 * the nearest such step within the search range; unchanged when none is found. Element k's
 * steps change no earlier vector. */
static void unit_nr_stream(int32_t *a, int32_t *b, unsigned n, long done)
{
    for (unsigned k = 0; k < n; k++) {
        const long i = done + (long)k;
        if (i < UNR_FIRST || i >= UNR_END || unr_sat(i)) {
            continue;
        }
        const unsigned want = (i % 8 == 1) ? 3u : 1u;
        const long tries = want == 3u ? 20000 : 3000;
        const int use_a = k + 1u < n && ((uint32_t)b[k + 1u] & 31u) == 0u;
        int32_t *var = use_a ? &a[k + 1u] : &b[k];
        const int32_t v0 = *var, unit = use_a ? 1 : 32;
        int32_t best = v0;
        int found = 0;
        for (long t = 0; t < tries; t++) {
            const long st = (t & 1) ? (t + 1) / 2 : -(t / 2);
            *var = (int32_t)((uint32_t)v0 + (uint32_t)(st * unit));
            const qahrs_vec3_t v = unit_nr_vec(a, b, k, n);
            const unsigned f = unit_nr_probe(&v);
            if ((f & want) == want) {
                best = *var;
                found = 2;
                break;
            }
            if (!found && (f & 1u)) {
                best = *var;
                found = 1;
            }
        }
        *var = best;
        unr_stats[4] += found != 0;
    }
    for (unsigned k = 0; k < n; k++) {
        const qahrs_vec3_t v = unit_nr_vec(a, b, k, n);
        const unsigned f = unit_nr_probe(&v);
        for (unsigned q = 0; q < 4u; q++) {
            unr_stats[q] += (f >> q) & 1u;
        }
    }
}

/* Host references of the gradient-path ops 40..42 (fw_core_kernels.c, fw_grad_ops()). */
static int32_t reference_grad(uint8_t op, const int32_t *a, const int32_t *b, uint8_t k, uint8_t n)
{
#define AT(m) ((k + (m)) % n)
    const qahrs_quat_t q = {a[k], b[k], a[AT(1u)], b[AT(1u)]};
    const int32_t va[3] = {a[AT(2u)], b[AT(2u)], a[AT(3u)]};
    uint32_t sum = 0;
    if (op == 40) {
        int32_t fg[3];
        qahrs_imu_objective_c(&q, va, fg);
        for (unsigned t = 0; t < 3u; t++) {
            sum += (uint32_t)(2u * t + 1u) * (uint32_t)fg[t];
        }
    } else if (op == 41) { /* host build: the C function */
        const unsigned j = k + 1u < n ? k + 1u : 0u;
        const qahrs_vec3_t v = {a[k] >> ((uint32_t)b[k] & 31u), b[k],
                                a[j] >> ((uint32_t)b[j] & 31u)};
        qahrs_vec3_prep_t p;
        const int rc = qahrs_vec3_prep(&v, &p);
        sum = (uint32_t)p.c[0] + 3u * (uint32_t)p.c[1] + 5u * (uint32_t)p.c[2] + 7u * p.n28 +
              9u * (uint32_t)rc;
    } else if (op == 43) {
        sum = (uint32_t)qahrs_sqrt_q30_nr_c(a[k]);
    } else if (op == 45) {
        const int32_t x = (int32_t)((uint32_t)a[k] << 8) >> 8;
        const int32_t y = (int32_t)((uint32_t)b[k] << 8) >> 8;
        qahrs_sum64_t sm = {(uint32_t)a[AT(1u)], b[AT(1u)]};
        qahrs_acc_mul24_c(&sm, &x, &y);
        sum = sm.lo + 3u * (uint32_t)sm.hi;
    } else if (op == 44) { /* host build: the C function */
        const unsigned j = k + 1u < n ? k + 1u : 0u;
        const qahrs_vec3_t v = {a[k] >> ((uint32_t)b[k] & 31u), b[k],
                                a[j] >> ((uint32_t)b[j] & 31u)};
        int32_t u[3];
        const int rc = qahrs_vec3_unit_nr(&v, u);
        sum = (uint32_t)u[0] + 3u * (uint32_t)u[1] + 5u * (uint32_t)u[2] + 7u * (uint32_t)rc;
    } else if (op == 42) {
        qahrs_vec3_prep_t p = {{b[AT(3u)], a[AT(4u)], b[AT(4u)]},
                               (uint32_t)a[AT(5u)] | 0x04000000u};
        if (k & 1u) {
            const qahrs_vec3_t v = {p.c[0], p.c[1], p.c[2]};
            qahrs_vec3_prep_t pp;
            if (qahrs_vec3_prep(&v, &pp) == 0) {
                p = pp;
            }
        }
        int32_t fv[6];
        qahrs_marg_objective_l_c(&q, va, &p, fv);
        for (unsigned t = 0; t < 6u; t++) {
            sum += (uint32_t)(2u * t + 1u) * (uint32_t)fv[t];
        }
    }
#undef AT
    return (int32_t)sum;
}

/* The host reference of op `op` for element k of a batch of n. */
static int32_t reference(uint8_t op, const int32_t *a, const int32_t *b, uint8_t k, uint8_t n)
{
    if (op >= 40u) {
        return reference_grad(op, a, b, k, n);
    }
    if (op == 1) {
        return qahrs_mul_q30_24_c(a[k], b[k]);
    }
    const uint8_t j = (uint8_t)(k + 1u < n ? k + 1u : 0u);
    if (op == 8) { /* host build: the C function */
        const qahrs_vec3_t v = {a[k] >> ((uint32_t)b[k] & 31u), b[k],
                                a[j] >> ((uint32_t)b[j] & 31u)};
        int32_t u[3];
        const int rc = qahrs_vec3_unit_q30(&v, u);
        return (int32_t)((uint32_t)u[0] + 3u * (uint32_t)u[1] + 5u * (uint32_t)u[2] +
                         7u * (uint32_t)rc);
    }
    if (op == 10) {
        const unsigned j1 = (k + 1u) % n, k2 = (k + 2u) % n;
        const int16_t q[4] = {(int16_t)a[k], (int16_t)(a[k] >> 16), (int16_t)b[k],
                              (int16_t)(b[k] >> 16)};
        const int16_t uv[6] = {(int16_t)a[j1], (int16_t)(a[j1] >> 16),
                               (int16_t)b[j1], (int16_t)(b[j1] >> 16),
                               (int16_t)a[k2], (int16_t)(a[k2] >> 16)};
        int32_t g[4];
        qahrs_quat_rows13_grad_c(q, uv, g, (uint8_t)(k & 1u));
        return (int32_t)((uint32_t)g[0] + 3u * (uint32_t)g[1] + 5u * (uint32_t)g[2] +
                         7u * (uint32_t)g[3]);
    }
    if (op == 16) { /* the gyro increment with theta = w exactly (hdt = 2^16) */
#define AT(m) ((k + (m)) % n)
#define T30(v) ((int32_t)((uint32_t)(v) << 1) >> 1)
        qahrs_quat_t q = {a[k], b[k], a[AT(1u)], b[AT(1u)]};
        const int32_t qh = b[AT(3u)], qh2 = a[AT(4u)];
        const int16_t qs[4] = {(int16_t)qh, (int16_t)(qh >> 16), (int16_t)qh2,
                               (int16_t)(qh2 >> 16)};
        const qahrs_vec3_t w = {T30(a[AT(2u)]), T30(b[AT(2u)]), T30(a[AT(3u)])};
        const int32_t st[4] = {b[AT(4u)], a[AT(5u)], b[AT(5u)], a[AT(6u)]};
#undef T30
#undef AT
        qahrs_quat_add_gyro16_c(&q, qs, &w, (k & 1u) ? st : NULL, 0x10000L, 0x3FFFFFFFL);
        return (int32_t)((uint32_t)q.w + 3u * (uint32_t)q.x + 5u * (uint32_t)q.y +
                         7u * (uint32_t)q.z);
    }
    if (op == 18) {
#define AT(m) ((k + (m)) % n)
        qahrs_quat_t q = {a[k], b[k], a[AT(1u)], b[AT(1u)]};
        const int32_t qh = b[AT(3u)], qh2 = a[AT(4u)];
        const int16_t qs[4] = {(int16_t)qh, (int16_t)(qh >> 16), (int16_t)qh2,
                               (int16_t)(qh2 >> 16)};
        const qahrs_vec3_t w = {a[AT(2u)], b[AT(2u)], a[AT(3u)]};
        const uint32_t hb = (uint32_t)b[AT(5u)];
        const uint32_t hdt = hb >> (2u + (hb & 15u));
        const unsigned kb = 32u - qahrs_clz32(hdt);
        const int32_t hl[2] = {(int32_t)hdt,
                               (int32_t)((uint32_t)a[AT(5u)] >> (kb > 14u ? kb - 13u : 1u))};
        const int32_t st[4] = {b[AT(4u)], a[AT(5u)], b[AT(5u)], a[AT(6u)]};
#undef AT
        qahrs_quat_add_gyro16_c(&q, qs, &w, (k & 1u) ? st : NULL, hl[0], hl[1]);
        return (int32_t)((uint32_t)q.w + 3u * (uint32_t)q.x + 5u * (uint32_t)q.y +
                         7u * (uint32_t)q.z);
    }
    if (op == 12) {
        const unsigned j1 = (k + 1u) % n;
        int32_t g[4] = {a[k], b[k], a[j1], b[j1]}, st[4];
        if (k % 7u == 3u) {
            g[1] = g[2] = g[3] = a[k];
        }
        if ((g[0] | g[1] | g[2] | g[3]) == 0) {
            g[0] = 1;
        }
        if (k % 61u == 7u) { /* g = 0: step = 0 */
            g[0] = g[1] = g[2] = g[3] = 0;
        }
        qahrs_grad_step_c(g, a[(k + 2u) % n], st);
        return (int32_t)((uint32_t)st[0] + 3u * (uint32_t)st[1] + 5u * (uint32_t)st[2] +
                         7u * (uint32_t)st[3]);
    }
    if (op == 13) { /* host build: the C function */
        const unsigned j1 = (k + 1u) % n;
        const qahrs_quat_t q = {a[k], b[k], a[j1], b[j1]};
        int16_t o[4];
        qahrs_quat_to_q15(&q, o);
        return (int32_t)((uint32_t)(int32_t)o[0] + 3u * (uint32_t)(int32_t)o[1] +
                         5u * (uint32_t)(int32_t)o[2] + 7u * (uint32_t)(int32_t)o[3]);
    }
    if (op == 17) {
        qahrs_quat_t q = {a[k], b[k], a[j], b[j]};
        qahrs_quat_renormalize_near(&q);
        return (int32_t)((uint32_t)q.w + 3u * (uint32_t)q.x + 5u * (uint32_t)q.y +
                         7u * (uint32_t)q.z);
    }
    if (op == 9) {
        qahrs_quat_t q = {a[k], b[k], a[j], b[j]};
        qahrs_quat_renormalize(&q);
        return (int32_t)((uint32_t)q.w + 3u * (uint32_t)q.x + 5u * (uint32_t)q.y +
                         7u * (uint32_t)q.z);
    }
    if (op == 6) { /* host build: the portable C reference */
        return qahrs_rsqrt_mant_fast((uint32_t)a[k] | 0x40000000u);
    }
    if (op == 7) {
        return qahrs_rsqrt_mant((uint32_t)a[k] | 0x40000000u);
    }
    if (op == 5) {
        int32_t in[6];
        int16_t out[6];
        const uint8_t kk = (uint8_t)(1u + k % 6u), bits = (uint8_t)(1u + (k / 6u) % 15u);
        for (unsigned t = 0; t < kk; t++) {
            in[t] = a[(k + t) % n];
        }
        qahrs_block_scale16_c(in, out, kk, bits);
        uint32_t sum = 0;
        for (unsigned t = 0; t < kk; t++) {
            sum += (uint32_t)(2u * t + 1u) * (uint32_t)(int32_t)out[t];
        }
        return (int32_t)sum;
    }
    if (op == 3) {
        const qahrs_quat_t q = {a[k], b[k], a[j], b[j]};
        int32_t r[6];
        qahrs_quat_rows13_c(&q, r);
        uint32_t sum = 0;
        for (unsigned t = 0; t < 6u; t++) {
            sum += (uint32_t)(2u * t + 1u) * (uint32_t)r[t];
        }
        return (int32_t)sum;
    }
    const int32_t v[4] = {a[k], b[k], a[j], b[j]};
    return (int32_t)qahrs_sumsq_q28_c(v, (uint8_t)(1u + (k & 3u)));
}

static void check_op(uint8_t op, const char *name)
{
    int32_t a[BATCH], b[BATCH], r[BATCH];
    long mism = 0, done = 0;
    rng_state = 0x9E3779B97F4A7C15ull ^ op;
    qahrs_avrsim_stats_reset(sim);
    while (done < NVEC) {
        uint8_t n = (uint8_t)(NVEC - done < BATCH ? NVEC - done : BATCH);
        for (uint8_t k = 0; k < n; k++) {
            const long i = done + k;
            if (op == 9) {
                renorm_operands(i, &a[k], &b[k], 0.0078125);
            } else if (op == 17) {
                /* near-unit quaternions (series branch |e| < 2^23: |eps| < 2^-7) with its edge
                 * at 2^-7, far ones, and one vector in four from the general operand stream
                 * (components >= 1, INT32_MIN, byte patterns: the split's range test) */
                if (i % 4 == 3) {
                    operands(i, &a[k], &b[k]);
                } else {
                    renorm_operands(i, &a[k], &b[k], 0.0078125);
                }
            } else if (op == 43 && i >= NEDGES * NEDGES + 30000 && i < NEDGES * NEDGES + 60000) {
                a[k] = (int32_t)(rnd() % (3u << 28)) + (1 << 24);
                b[k] = 0;
            } else if ((op == 40 || op == 42) && i >= NEDGES * NEDGES + 30000 &&
                       i < NEDGES * NEDGES + 60000) {
                /* filter-sized operands: every component in [-1/2, 1/2) (Q2.30) */
                a[k] = (int32_t)(rnd() >> 2) - (1 << 29);
                b[k] = (int32_t)(rnd() >> 2) - (1 << 29);
            } else if (op == 44 && i >= UNR_FIRST && i < UNR_END) {
                unit_nr_operands(i, done + (long)((k + n - 1u) % n), &a[k], &b[k]);
            } else if (op == 13 && i >= NEDGES * NEDGES + 30000 && i < NEDGES * NEDGES + 45000) {
                /* the saturation thresholds and the wrap of x + 2^14, +-3, and rounding ties */
                static const int32_t thr[] = {0x3FFFC000, -0x40004000, 0x7FFFC000, 0x40000000,
                                              -0x40000000, INT32_MIN + 3};
                a[k] = thr[rnd() % 6u] + (int32_t)(rnd() % 7u) - 3;
                b[k] = (int32_t)((rnd() & 0xFFFF8000u) | 0x4000u);
            } else if (op == 16 && i >= NEDGES * NEDGES + 30000 && i < NEDGES * NEDGES + 60000) {
                /* the block scaling's rounding ties (t = m 2^s + 2^(s-1)), its saturation
                 * (t just below 2^(15+s): round(t / 2^s) = 2^15 -> 32767), every s from 0 to
                 * 15 in turn, one or three such t per vector, random qs, q, step */
                const unsigned sh = (unsigned)(i % 16);
                const uint32_t rr = rnd();
                int32_t t;
                if (sh == 0u) {
                    t = (int32_t)(rr & 0xFFFFu) - 0x8000;
                } else if (rr & 1u) {
                    t = (int32_t)((((rr >> 1) & 0x7FFFu) << sh) | (1u << (sh - 1u)));
                } else {
                    t = (int32_t)((1u << (15u + sh)) - (1u << (sh - 1u))) + (int32_t)(rr % 5u) - 2;
                }
                if ((rr >> 20) & 1u) {
                    t = -t;
                }
                a[k] = t;
                b[k] = (i % 3 == 0) ? t : (int32_t)rnd();
            } else {
                operands(i, &a[k], &b[k]);
            }
        }
        if (op == 44) {
            unit_nr_stream(a, b, n, done);
        }
        assert_int_equal(qahrs_avrsim_write_sym(sim, "g_a", 0, a, 4u * n), 0);
        assert_int_equal(qahrs_avrsim_write_sym(sim, "g_b", 0, b, 4u * n), 0);
        assert_int_equal(qahrs_avrsim_write_sym(sim, "g_op", 0, &op, 1), 0);
        assert_int_equal(qahrs_avrsim_write_sym(sim, "g_n", 0, &n, 1), 0);
        assert_int_equal(qahrs_avrsim_expect(sim, 10000000, 1), 0);
        assert_int_equal(qahrs_avrsim_read_sym(sim, "g_r", 0, r, 4u * n), 0);
        for (uint8_t k = 0; k < n; k++) {
            const int32_t want = reference(op, a, b, k, n);
            if (r[k] != want) {
                if (mism < 5) {
                    printf("  MISMATCH %s(0x%08x, 0x%08x, ...): avr 0x%08x host 0x%08x\n", name,
                           (unsigned)a[k], (unsigned)b[k], (unsigned)r[k], (unsigned)want);
                }
                mism++;
            }
        }
        done += n;
    }
    qahrs_avrsim_stats_t st;
    qahrs_avrsim_stats(sim, &st);
    printf("  %s: %ld vectors, %ld mismatches; cycles/call min %llu mean %.1f max %llu\n", name,
           done, mism, (unsigned long long)st.min, (double)st.sum / (double)st.count,
           (unsigned long long)st.max);
    if (op == 44) {
        printf("  %s stream: %ld vectors where a +-1 error of y reaches u, %ld where a +-1 "
               "error of the correction's rounding does, %ld with y saturated, %ld exact "
               "correction ties (%ld of %ld searched vectors placed)\n",
               name, unr_stats[0], unr_stats[1], unr_stats[2], unr_stats[3], unr_stats[4],
               (UNR_END - UNR_FIRST) * 7 / 8);
    }
    assert_int_equal(st.count, done);
    assert_int_equal(mism, 0);
}

static void test_mul_q30_24_bit_exact(void **state)
{
    (void)state;
    check_op(1, "qahrs_mul_q30_24");
}

/* 1..4 values per call (the filter uses 3 and 4); the mix of edges (INT32_MIN, byte patterns)
 * and random magnitudes exercises the abs, the carries and the mod 2^32 wrap. */
static void test_sumsq_q28_bit_exact(void **state)
{
    (void)state;
    check_op(2, "qahrs_sumsq_q28");
}

static int setup(void **state)
{
    (void)state;
    sim = qahrs_avrsim_open(elf_path, NULL, 0);
    if (!sim || qahrs_avrsim_expect(sim, 1000000, 1) != 0) {
        return -1;
    }
    /* Comparing the C reference with itself proves nothing: the build says which to expect. */
    if (qahrs_avrsim_check_kernels(sim, expect_kernels, elf_path) != 0) {
        return -1;
    }
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    const uint8_t op = 0;
    qahrs_avrsim_write_sym(sim, "g_op", 0, &op, 1);
    qahrs_avrsim_close(sim);
    return 0;
}

/* Rows of R(q): all 6 entries of every quaternion, as a weighted sum mod 2^32 (a wrong entry
 * changes it unless errors cancel exactly): edge components (+-1, +-2^30, INT32 extremes, byte patterns) and random ones, all
 * wrap-around cases of the modulo-2^32 definition included. */
static void test_quat_rows13_bit_exact(void **state)
{
    (void)state;
    check_op(3, "qahrs_quat_rows13");
}

/* Block floating point: 1..6 values and every bits setting 1..15 (the filter uses 13 and 14),
 * edges (INT32_MIN, zero vectors, byte boundaries), rounding ties, random magnitudes; every
 * mantissa enters a checksum with odd weights. */
static void test_block_scale16_bit_exact(void **state)
{
    (void)state;
    check_op(5, "qahrs_block_scale16");
}

/* Reciprocal square root of mantissas m in [2^30, 2^32) (the operand stream with bit 30 set:
 * every table segment, segment boundaries from the edge patterns, random fractions). */
static void test_rsqrt_mant_fast_bit_exact(void **state)
{
    (void)state;
    check_op(6, "qahrs_rsqrt_mant_fast");
}

static void test_rsqrt_mant_bit_exact(void **state)
{
    (void)state;
    check_op(7, "qahrs_rsqrt_mant");
}

/* Precise unit vector: components of every magnitude (the shifts spread the operand stream over
 * all 32 bit lengths), zero vectors (status -3), INT32_MIN; checksum of the three components
 * and the status. */
static void test_vec3_unit_q30_bit_exact(void **state)
{
    (void)state;
    check_op(8, "qahrs_vec3_unit_q30");
}

/* Quaternion renormalisation: |q|^2 within 2^-7 of 1 (series branch, as in the filter), at
 * the branch boundary and far from 1 (precise rsqrt branch). */
static void test_quat_renormalize_bit_exact(void **state)
{
    (void)state;
    check_op(9, "qahrs_quat_renormalize");
}

/* Madgwick renormalisation: |q|^2 within 2^-7 of 1 (series branch), at that edge (e = +-2^23
 * and its lattice neighbours), near an axis, far from 1 and arbitrary components (the split's
 * range test, the fallback to qahrs_quat_renormalize). */
static void test_quat_renormalize_near_bit_exact(void **state)
{
    (void)state;
    check_op(17, "qahrs_quat_renormalize_near");
}

/* Jacobian products: full-range 16-bit q and u, v (INT16_MIN, byte patterns, random), with and
 * without the J_x^T v part; checksum of the four sums. */
static void test_quat_rows13_grad_bit_exact(void **state)
{
    (void)state;
    check_op(10, "qahrs_quat_rows13_grad");
}

/* The body of the gyro increment (qahrs_quat_add_dtheta16_c's 16 x 16 products) on any t of its
 * domain [-2^30, 2^30): qahrs_quat_add_gyro16 with hdt = 2^16 (theta = w exactly) and
 * lim = 2^30 - 1, full-range q, 16-bit qs, t from the operand stream (every block exponent
 * s = 0..15, both final-shift modes, the R = 0 copy), plus 30,000 vectors of block-scaling
 * rounding ties and of the +2^15 saturation for every s, with and without the step; checksum of
 * the four updated components. (The same vectors as the former entry qahrs_quat_add_dtheta16_avr
 * had: it went on 2026-12-21, the filter enters the body through qahrs_quat_add_gyro16.) */
static void test_quat_add_dtheta16_body_bit_exact(void **state)
{
    (void)state;
    check_op(16, "qahrs_quat_add_gyro16 (theta = w: dtheta16 body)");
}

/* The whole gyro increment (clamp, theta = w dt/2, the dtheta16 body): w from the operand
 * stream (edges, INT32_MIN/MAX, random magnitudes: clamped at +lim, at -lim and not), hdt and
 * lim of random magnitudes inside the domain, with and without the step; checksum of q. */
static void test_quat_add_gyro16_bit_exact(void **state)
{
    (void)state;
    check_op(18, "qahrs_quat_add_gyro16");
}

/* Gradient step: g of every magnitude (block exponents from left shifts to 18-bit right
 * shifts, INT32_MIN, byte patterns, four equal components: s2 = 2^28 or 2^30, k = 2 or 0),
 * random bdt; checksum of the four steps. */
static void test_grad_step_bit_exact(void **state)
{
    (void)state;
    check_op(12, "qahrs_grad_step");
}

/* Q1.15 copy of q: both saturation thresholds and the wrap of x + 2^14 (+-3 around each),
 * rounding ties, edges, random components; checksum of the four. */
static void test_quat_to_q15_bit_exact(void **state)
{
    (void)state;
    check_op(13, "qahrs_quat_to_q15");
}

/* IMU objective f_g = r3 - a: arbitrary int32 q, a (every wrap of the modulo-2^32 definition)
 * and 30,000 filter-sized vectors; checksum of the three values. */
static void test_imu_objective_bit_exact(void **state)
{
    (void)state;
    check_op(40, "qahrs_imu_objective");
}

/* Field preparation (power-of-two scaling and |c|^2): components of every magnitude (as op 8:
 * every clz, incl. z = 0 and 1, INT32_MIN), zero vectors (status -3); checksum of c, n28 and
 * the status. */
static void test_vec3_prep_bit_exact(void **state)
{
    (void)state;
    check_op(41, "qahrs_vec3_prep");
}

/* Field-length-free MARG objective: arbitrary int32 q, a, c and n28 >= 2^26 (the domain; every
 * wrap of the modulo-2^32 definition, n28 - bzh^2 <= 0 for the square root, both saturations
 * of bxh15, bzh15 and of the weights, kh = 0, 1, 2), every other vector with p from
 * qahrs_vec3_prep (realistic c, n28), and 30,000 filter-sized q, a; checksum of u and v. */
static void test_marg_objective_l_bit_exact(void **state)
{
    (void)state;
    check_op(42, "qahrs_marg_objective_l");
}

/* Square root by one Newton step on the table rsqrt: every even shift (the operand stream's
 * magnitudes), x <= 0, INT32_MAX, and 30,000 values in the filter's range [2^24, 3 2^28). */
static void test_sqrt_q30_nr_bit_exact(void **state)
{
    (void)state;
    check_op(43, "qahrs_sqrt_q30_nr");
}

/* The Madgwick filter's unit vector (inline 1/sqrt with the 16 x 16 correction), the same
 * operands as op 8: every magnitude, zero vectors, INT32_MIN; checksum of u and the status. */
static void test_vec3_unit_nr_bit_exact(void **state)
{
    (void)state;
    check_op(44, "qahrs_vec3_unit_nr");
}

/* Exact 24 x 24-bit product into a 64-bit sum (the magnetometer calibration's degree-3/4 sums):
 * operands of every magnitude incl. -2^23 and 2^23 - 1 (the edge patterns, sign-extended from bit
 * 23), sums with every carry and borrow pattern; checksum of both words. */
static void test_acc_mul24_bit_exact(void **state)
{
    (void)state;
    check_op(45, "qahrs_acc_mul24");
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: %s fw_core_kernels.elf [--expect-kernels=0|1]\n", argv[0]);
        return 2;
    }
    elf_path = argv[1];
    if (argc > 2 && qahrs_avrsim_parse_expect_kernels(argv[2], &expect_kernels) != 0) {
        fprintf(stderr, "unknown argument '%s'\n", argv[2]);
        return 2;
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mul_q30_24_bit_exact),
        cmocka_unit_test(test_sumsq_q28_bit_exact),
        cmocka_unit_test(test_quat_rows13_bit_exact),
        cmocka_unit_test(test_block_scale16_bit_exact),
        cmocka_unit_test(test_rsqrt_mant_fast_bit_exact),
        cmocka_unit_test(test_rsqrt_mant_bit_exact),
        cmocka_unit_test(test_vec3_unit_q30_bit_exact),
        cmocka_unit_test(test_quat_renormalize_bit_exact),
        cmocka_unit_test(test_quat_renormalize_near_bit_exact),
        cmocka_unit_test(test_quat_rows13_grad_bit_exact),
        cmocka_unit_test(test_quat_add_dtheta16_body_bit_exact),
        cmocka_unit_test(test_quat_add_gyro16_bit_exact),
        cmocka_unit_test(test_grad_step_bit_exact),
        cmocka_unit_test(test_quat_to_q15_bit_exact),
        cmocka_unit_test(test_imu_objective_bit_exact),
        cmocka_unit_test(test_vec3_prep_bit_exact),
        cmocka_unit_test(test_marg_objective_l_bit_exact),
        cmocka_unit_test(test_sqrt_q30_nr_bit_exact),
        cmocka_unit_test(test_vec3_unit_nr_bit_exact),
        cmocka_unit_test(test_acc_mul24_bit_exact),
    };
    if (getenv("QAHRS_TEST_FILTER")) { /* e.g. QAHRS_TEST_FILTER='*unit_nr*': those cases only */
        cmocka_set_test_filter(getenv("QAHRS_TEST_FILTER"));
    }
    return cmocka_run_group_tests(tests, setup, teardown);
}
