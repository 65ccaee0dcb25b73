/**
 * @file qahrs_magcal.c
 * @brief Streaming ellipsoid magnetometer calibration (see qahrs_magcal.h): integer sampling,
 * one-off float solve.
 *
 * Monomials x^a y^b z^c are kept in graded order: degree d starts at offset d(d+1)(d+2)/6 and
 * inside a degree the position is e(e+1)/2 + c with e = d - a. Degree 2 is thus
 * xx, xy, xz, yy, yz, zz; degree 3 xxx, xxy, xxz, xyy, xyz, xzz, yyy, yyz, yzz, zzz; degree 4
 * xxxx, xxxy, xxxz, xxyy, xxyz, xxzz, xyyy, xyyz, xyzz, xzzz, yyyy, yyyz, yyzz, yzzz, zzzz.
 *
 * The solve (stages 1-8 below) works in v = u - mean (u units, 16 counts) in single-precision
 * float after the exact int64 re-centring; the float part and the reasons it is bit-exact are
 * described at "float helpers". Measured 2026-12-21 (bench_fixed_magcal.elf, test_magcal_avr;
 * with the step sampling and its kernel): 7,849 B linked plus the 176 B kernel qahrs_acc_mul24,
 * 8,025 B (issue 7: <= 8,192 B; start, add, offer, step, finish, progress, solve), plus 1,316 B of
 * avr-libc float and 468 B of libgcc (before the third size round of the solve: 8,456 B linked
 * without progress; 8,938 B after the first, 9,893 + 1,518 + 616 B before it; the 64-bit
 * fixed-point solve before that: 18,085 B), solve 1.05 M cycles (before 1.36 M; fixed point
 * 3.7 M), 134 B of stack (154 B before the third size round, 176 B before the second) plus the
 * 670 B work area; add 6,585 cycles worst in the bench (offer 728, step 2,073, finish 7,683),
 * 8,302 for offer + 4 steps in test_magcal_avr; results bit-identical to before (every size
 * round).
 */
#include "qahrs/qahrs_magcal.h"

#include "qahrs/qahrs_port.h"

#include <stddef.h>
#include <string.h>

/* No fused multiply-add in the float solve (bit-exact with avr-libc, which has none). */
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#elif defined(__GNUC__)
#pragma GCC optimize("fp-contract=off")
#endif

/* The solve is long straight code used once: keep its helpers out of line (code size on 8-bit
 * targets, where every inlined 64-bit or float operation costs tens of bytes). */
#if defined(__GNUC__)
#define MC_NOINLINE __attribute__((noinline))
#define MC_ONCE     inline __attribute__((always_inline)) /* called once: merged (smaller) */
#else
#define MC_NOINLINE
#define MC_ONCE inline
#endif

/* Code size: on AVR the file is compiled for size (the solve runs once, off the sample loop),
 * except the sampling work (MC_HOT: the per-sample cycle budget; -O2 without the two options
 * that only grew it: 116 B smaller, +0.03 k cycles). The public add/offer/finish are thin
 * wrappers compiled for size (cycles unchanged). */
#if defined(__GNUC__) && !defined(__clang__) && defined(__AVR__)
#pragma GCC optimize("Os", "no-inline")
#define MC_HOT __attribute__((optimize("O2", "inline", "no-reorder-blocks", "no-tree-pre")))
#else
#define MC_HOT
#endif

/* ---------------------------------------------------------------- small integer helpers */

MC_NOINLINE static int32_t sat32(int64_t v)
{
    if (v > INT32_MAX) {
        return INT32_MAX;
    }
    if (v < -INT32_MAX) {
        return -INT32_MAX;
    }
    return (int32_t)v;
}

/* round(v / 2^s), s > 0 */
MC_NOINLINE static int64_t rshr(int64_t v, uint8_t s)
{
    return (v + ((int64_t)1 << (s - 1u))) >> s;
}

static int32_t abs32(int32_t v)
{
    return v < 0 ? -v : v;
}

/* ---------------------------------------------------------------- sampling */

int qahrs_magcal_start(qahrs_magcal_t *mc, uint16_t min_step)
{
    uint16_t i;
    uint8_t *p;
    if (mc == 0) {
        return QAHRS_ERR_INVAL;
    }
    p = (uint8_t *)mc;
    for (i = 0; i < sizeof(*mc); i++) {
        p[i] = 0u;
    }
    mc->min_step = min_step ? min_step : 143u;
    return QAHRS_OK;
}

MC_HOT static uint8_t axis_class(int32_t d, int32_t half)
{
    if (d > half) {
        return 2u;
    }
    if (d < -half) {
        return 0u;
    }
    return 1u;
}

/* Acceptance rule and reduction: 1 accepted (u filled), 0 skipped, or an error (u is scratch
 * unless 1 is returned). */
MC_HOT MC_NOINLINE static int accept(qahrs_magcal_t *mc, const int16_t raw[3], int16_t u[3])
{
    uint8_t i, moved = 0u, out = 0u;
    if (mc->n >= QAHRS_MAGCAL_MAX_SAMPLES || mc->pending) {
        return 0;
    }
    if (mc->n == 0u) {
        memcpy(mc->r0, raw, sizeof mc->r0);
        moved = 1u;
    }
    for (i = 0; i < 3u; i++) {
        int32_t v = ((int32_t)raw[i] - (int32_t)mc->r0[i] + 8) >> 4;
        if (abs32((int32_t)raw[i] - (int32_t)mc->last[i]) >= (int32_t)mc->min_step) {
            moved = 1u;
        }
        if (v > QAHRS_MAGCAL_U_MAX || v < -QAHRS_MAGCAL_U_MAX) {
            out = 1u;
        }
        u[i] = (int16_t)v;
    }
    if (!moved) {
        return 0;
    }
    if (out) {
        if (mc->rejected < 255u) {
            mc->rejected++;
        }
        return QAHRS_ERR_RANGE;
    }
    memcpy(mc->last, raw, sizeof mc->last);
    return 1;
}

/* The factors of the sums of degree 2 to 4 for u: f = {xx, xy, xz, yy, yz, zz (graded order: the
 * pairs a <= b), x, y, z} */
MC_HOT static MC_ONCE void factors(const int16_t u[3], int32_t f[9])
{
    int32_t *p = f;
    uint8_t a, b;
    for (a = 0; a < 3u; a++) {
        f[6u + a] = u[a];
        for (b = a; b < 3u; b++) {
            *p++ = qahrs_mul16(u[a], u[b]);
        }
    }
}

/* The sums of degree 3 and 4 (s34: s3 then s4, graded order) as products f[a] f[b] of two
 * factors, a | b << 4 (degree 3: a degree-2 product times an axis; every factor below 2^20 in
 * magnitude, inside the domain of qahrs_acc_mul24). */
static const uint8_t high_t[25] QAHRS_PROGMEM = {
    0x60, 0x70, 0x80, 0x71, 0x81, 0x82, 0x73, 0x83, 0x84, 0x85, 0x00, 0x10, 0x20,
    0x30, 0x40, 0x50, 0x31, 0x41, 0x51, 0x52, 0x33, 0x43, 0x53, 0x54, 0x55};

/* Degrees 1 and 2, the count and the coverage bins. */
MC_HOT static MC_ONCE void accumulate_low(qahrs_magcal_t *mc, const int16_t u[3],
                                          const int32_t f[9])
{
    uint8_t i;
    for (i = 0; i < 3u; i++) {
        mc->s1[i] += u[i];
    }
    for (i = 0; i < 6u; i++) {
        mc->s2[i] += f[i];
    }
    mc->n++;
    {
        /* Direction bin of the sample seen from the running mean: n*u - sum = n*(u - mean). */
        int32_t dv[3];
        int32_t mx = 0;
        uint8_t bin = 0u;
        for (i = 0; i < 3u; i++) {
            dv[i] = qahrs_mul16((int16_t)mc->n, u[i]) - mc->s1[i];
            if (abs32(dv[i]) > mx) {
                mx = abs32(dv[i]);
            }
        }
        if (mx != 0) {
            mx >>= 1;
            for (i = 0; i < 3u; i++) {
                bin = (uint8_t)(bin * 3u + axis_class(dv[i], mx));
            }
            if (bin > 13u) {
                bin--; /* bin 13 (the centre) cannot occur */
            }
            /* 1 << bin without a 32-bit variable shift (a bit loop on 8-bit targets): byte
             * steps of 8 (register moves) */
            {
                uint32_t m = (uint32_t)(uint8_t)(1u << (bin & 7u));
                for (bin >>= 3; bin != 0u; bin--) {
                    m <<= 8;
                }
                mc->bins |= m;
            }
        }
    }
}

/* Degrees 3 and 4: the sums i = first .. end - 1 of s34 (exact: 41 bits at most). */
MC_HOT static MC_ONCE void accumulate_high(qahrs_magcal_t *mc, const int32_t f[9], uint8_t first,
                                           uint8_t end)
{
    uint8_t i;
    for (i = first; i < end; i++) {
        uint8_t t = QAHRS_PGM_READ_U8(&high_t[i]);
        qahrs_acc_mul24(&mc->s34[i], &f[t & 15u], &f[t >> 4]);
    }
}

/*
 * The parts of an accepted sample's sums, in the order qahrs_magcal_step() does them; mc->pending
 * is the next part (0: none waits). Part 1: degrees 1 and 2, the count and coverage, and 4 of the
 * 25 sums of degrees 3 and 4; parts 2..4: 7 sums each (part_t). Each part recomputes the factors
 * from pend[] (0.3 k cycles; keeping them would take 36 B of state).
 */
#define MC_PART_LOW 1u
#define MC_PART_END 5u

/* The sums of sample u: degrees 1-2 with the count and coverage when low is set, then the sums
 * h0 .. h1 - 1 of degrees 3-4 (one frame for the factors, shared by add() and step()) */
MC_HOT MC_NOINLINE static void sum_sample(qahrs_magcal_t *mc, const int16_t u[3], uint8_t low,
                                          uint8_t h0, uint8_t h1)
{
    int32_t f[9];
    factors(u, f);
    if (low) {
        accumulate_low(mc, u, f);
    }
    accumulate_high(mc, f, h0, h1);
}

/* the parts' first sums of degrees 3-4 (part p: sums part_t[p - 1] .. part_t[p] - 1) */
static const uint8_t part_t[5] QAHRS_PROGMEM = {0, 4, 11, 18, 25};

int qahrs_magcal_step(qahrs_magcal_t *mc)
{
    uint8_t part;
    if (mc == 0) {
        return QAHRS_ERR_INVAL;
    }
    part = mc->pending;
    if (part == 0u) {
        return 0;
    }
    sum_sample(mc, mc->pend, part == MC_PART_LOW, QAHRS_PGM_READ_U8(&part_t[part - 1u]),
               QAHRS_PGM_READ_U8(&part_t[part]));
    part++;
    mc->pending = (uint8_t)(part == MC_PART_END ? 0u : part);
    return 1;
}

int qahrs_magcal_finish(qahrs_magcal_t *mc)
{
    int rc = qahrs_magcal_step(mc);
    while (qahrs_magcal_step(mc) == 1) {
    }
    return rc;
}

int qahrs_magcal_offer(qahrs_magcal_t *mc, const int16_t raw[3])
{
    int rc;
    if (mc == 0 || raw == 0) {
        return QAHRS_ERR_INVAL;
    }
    rc = accept(mc, raw, mc->pend);
    if (rc == 1) {
        mc->pending = MC_PART_LOW;
    }
    return rc;
}

int qahrs_magcal_add(qahrs_magcal_t *mc, const int16_t raw[3])
{
    int16_t u[3];
    int rc;
    if (mc == 0 || raw == 0) {
        return QAHRS_ERR_INVAL;
    }
    (void)qahrs_magcal_finish(mc);
    rc = accept(mc, raw, u);
    if (rc == 1) {
        sum_sample(mc, u, 1u, 0u, 25u); /* all parts at once: the factors once */
    }
    return rc;
}

int qahrs_magcal_progress(const qahrs_magcal_t *mc, qahrs_magcal_progress_t *p)
{
    uint8_t cnt = 0u;
    uint32_t b;
    if (mc == 0 || p == 0) {
        return QAHRS_ERR_INVAL;
    }
    for (b = mc->bins; b != 0u; b >>= 1) {
        cnt = (uint8_t)(cnt + (uint8_t)(b & 1u));
    }
    p->accepted = mc->n;
    p->coverage_pct = (uint8_t)((cnt * 100u + QAHRS_MAGCAL_BINS / 2u) / QAHRS_MAGCAL_BINS);
    p->full = (uint8_t)(mc->n >= QAHRS_MAGCAL_MAX_SAMPLES);
    p->bins = mc->bins;
    return QAHRS_OK;
}

/* ---------------------------------------------------------------- moments (exact, integer) */

/* The solve (once, off the sample loop): smaller code without these (avr-gcc 5.4, measured in the
 * bench map, 2026-12-21: -118 B for the first line (then with no-reorder-blocks, which the code
 * of the third size round no longer wants: -14 B without it), -108 B for the next five, -28 B for
 * no-ipa-sra; the sampling functions above keep the plain options). */
#if defined(__GNUC__) && !defined(__clang__) && defined(__AVR__)
#pragma GCC optimize("no-move-loop-invariants", "no-tree-loop-im")
#pragma GCC optimize("no-tree-pta", "no-ipa-pure-const", "no-tree-slsr", "no-tree-ter")
#pragma GCC optimize("no-ira-hoist-pressure", "no-ipa-sra")
/* and for two stages, on top (bench map 2026-12-21: rename-registers -4 B, no-tree-dominator-opts
 * -8 B; the others were tuned before) */
#define MC_OPT_FIT    __attribute__((optimize("caller-saves", "rename-registers")))
#define MC_OPT_RESULT                                                                              \
    __attribute__((optimize("no-split-wide-types", "ira-region=one", "no-tree-dominator-opts",     \
                            "caller-saves")))
#else
#define MC_OPT_FIT
#define MC_OPT_RESULT
#endif

/* Exponents of the monomials in base 5 (a 25 + b 5 + c for x^a y^b z^c), graded order. */
static const uint8_t expo_t[35] QAHRS_PROGMEM = {
    0,  25, 5,  1,  50, 30, 26, 10, 6,  2,  75, 55, 51, 35, 31, 27, 15, 11,
    7,  3,  100, 80, 76, 60, 56, 52, 40, 36, 32, 28, 20, 16, 12, 8,  4};
static const uint8_t unit5_t[3] QAHRS_PROGMEM = {25, 5, 1};

/* graded index of the monomial with exponent code `code` (one of expo_t) */
static MC_NOINLINE uint8_t mono_find(uint8_t code)
{
    uint8_t j = 0;
    while (QAHRS_PGM_READ_U8(&expo_t[j]) != code) {
        j++;
    }
    return j;
}

/*
 * Exact re-centring of the 35 sums on cen, one axis at a time, in place: along an axis, the sums
 * M_e of x^e (the other exponents fixed) become the sums of (x - c)^e by the transposed Taylor
 * shift, rounds r = 1..4 of M_e -= c M_(e-1) for every e >= r, highest e first (every monomial is
 * visited before the one it reads: descending graded index). Integer arithmetic: the result is
 * the binomial expansion's, exactly; every intermediate is below 2^58.
 */
static MC_ONCE void recentre(int64_t *m, const int16_t cen[3])
{
    uint8_t ax, r, i;
    for (ax = 0; ax < 3u; ax++) {
        uint8_t un = QAHRS_PGM_READ_U8(&unit5_t[ax]);
        for (r = 1; r <= 4u; r++) {
            for (i = 35u; --i > 0u;) {
                uint8_t code = QAHRS_PGM_READ_U8(&expo_t[i]);
                if ((uint8_t)((uint8_t)(code / un) % 5u) >= r) {
                    /* the same monomial with one power less */
                    m[i] -= (int64_t)cen[ax] * m[mono_find((uint8_t)(code - un))];
                }
            }
        }
    }
}

/* ---------------------------------------------------------------- float helpers */

/*
 * The one-off solve runs in single-precision float (avr-libc on AVR; issue 7 allows float for
 * it, not for the sample path): the 64-bit fixed-point solve it replaces was ~16 KB of inline
 * 64-bit code on 8-bit targets. The float part is isolated here: the streamed sums are exact
 * integers, re-centred exactly in int64 and only then converted; every result leaves through
 * the rounding loop at the end of st_result() (saturated, never NaN).
 * Bit-exact with the host: only +, -, *, /, int -> float conversions (IEEE round-to-nearest in
 * avr-libc/libgcc and on SSE hosts), comparisons and integer operations on the bits of a float
 * are used: no libm function (the square root is Newton's iteration in those operations). Hosts
 * must evaluate float in float (FLT_EVAL_METHOD 0, not x87) without fused multiply-add (contraction
 * is switched off above); test_magcal_avr checks the results byte for byte on 40 sessions
 * (10 simulated ones, 30 of arbitrary input reaching every error path).
 * A zero divisor (degenerate geometry) gives inf/NaN; every such path fails a comparison
 * written to be false for NaN and ends in an error code before any result is stored.
 */

/* |a| (one instruction on AVR with the builtin) */
#if defined(__GNUC__)
#define fabs_(a) __builtin_fabsf(a)
#else
static float fabs_(float a)
{
    return a < 0.0f ? -a : a;
}
#endif

/* sqrt(a) (0 for a <= 0 or NaN): a start within 4 % from the bits of a (exponent halved, the
 * mantissa's linear fit; IEEE single on both targets), then 6 Newton steps (relative error
 * 0.04 -> 8e-4 -> 3e-7 -> below 1 ulp; more than enough) */
static MC_NOINLINE float fsqrt(float a)
{
    union {
        float f;
        uint32_t u;
    } x;
    uint8_t i;
    if (!(a > 0.0f)) {
        return 0.0f;
    }
    x.f = a;
    x.u = (x.u >> 1) + 0x1FBD1DF5u;
    for (i = 0; i < 6u; i++) {
        x.f = 0.5f * (x.f + a / x.f);
    }
    return x.f;
}

/* sum a[i] b[i stride], i < n */
static MC_NOINLINE float dots(const float *a, const float *b, uint8_t stride, uint8_t n)
{
    float acc = 0.0f;
    while (n-- > 0u) {
        acc += *a++ * *b;
        b += stride;
    }
    return acc;
}
#define dot3(a, b, stride) dots((a), (b), (stride), 3u)
#define dotn(a, b, n)      dots((a), (b), 1u, (n))

/* Jacobi rotation in the plane (p, q): m <- J' m J (columns, then rows), v <- v J; for each,
 * (x[i s], y[i s]) <- (c x - s y, s x + c y), i < 3 */
static MC_ONCE void rot3(float *m, float *v, uint8_t p, uint8_t q, float c, float s)
{
    uint8_t k, i;
    for (k = 0; k < 3u; k++) {
        float *x, *y;
        uint8_t stride = 3u;
        if (k == 1u) {
            x = &m[p * 3u];
            y = &m[q * 3u];
            stride = 1u;
        } else {
            float *b = (k == 0u) ? m : v;
            x = &b[p];
            y = &b[q];
        }
        for (i = 0; i < 3u; i++) {
            float a = *x, bb = *y;
            *x = c * a - s * bb;
            *y = s * a + c * bb;
            x += stride;
            y += stride;
        }
    }
}

static uint8_t lidx(uint8_t i, uint8_t j)
{
    return (uint8_t)((i * (i + 1u)) / 2u + j);
}

/* ---------------------------------------------------------------- solve */

typedef qahrs_magcal_geo_t mc_geo_t; /* what the stages of the solve pass on */

/*
 * Quadric monomials phi: x2 y2 z2 xy xz yz x y z 1 (constant last), as exponent codes (see
 * expo_t). Moment matrix entry (i, j) is the moment of phi_i phi_j: the monomial whose code is
 * the sum of theirs.
 */
static const uint8_t phi_t[10] QAHRS_PROGMEM = {50, 10, 2, 30, 26, 6, 25, 5, 1, 0};

static uint8_t pack_idx(uint8_t i, uint8_t j)
{
    return mono_find((uint8_t)(QAHRS_PGM_READ_U8(&phi_t[i]) + QAHRS_PGM_READ_U8(&phi_t[j])));
}

/* Axes (p | q << 2) of the quadric's monomials x2 y2 z2 xy xz yz x y z, axis 3 the homogeneous
 * coordinate (the linear monomials are x_p * 1). */
static const uint8_t axes_t[9] QAHRS_PROGMEM = {0x0, 0x5, 0xA, 0x4, 0x8, 0x9, 0xC, 0xD, 0xE};

/*
 * Noise correction (adjusted least squares): the mean of H_a(x) H_b(y) H_c(z) (probabilists'
 * Hermite polynomials with the noise variance s per axis: H2 = x^2 - s, H3 = x^3 - 3 s x,
 * H4 = x^4 - 6 s x^2 + 3 s^2) is an unbiased estimate of the noise-free moment x^a y^b z^c for
 * Gaussian noise. Expanded, corrected = raw + sum of coef * s_ax1 * s_ax2 * raw[lower] over these
 * 36 terms {moment, lower moment, coef, ax1 | ax2 << 2} (axis 3: the factor 1), generated from
 * the Hermite coefficients (graded monomial order, see the top of this file).
 */
static const int8_t noise_t[36][4] QAHRS_PROGMEM = {
    {9, 0, -1, 0x0e},  {19, 3, -3, 0x0e}, {34, 9, -6, 0x0e}, {34, 0, 3, 0x0a}, {18, 2, -1, 0x0e},
    {33, 8, -3, 0x0e}, {7, 0, -1, 0x0d},  {17, 3, -1, 0x0d}, {32, 7, -1, 0x0e}, {32, 9, -1, 0x0d},
    {32, 0, 1, 0x09},  {16, 2, -3, 0x0d}, {31, 8, -3, 0x0d}, {30, 7, -6, 0x0d}, {30, 0, 3, 0x05},
    {15, 1, -1, 0x0e}, {29, 6, -3, 0x0e}, {28, 5, -1, 0x0e}, {13, 1, -1, 0x0d}, {27, 6, -1, 0x0d},
    {26, 5, -3, 0x0d}, {4, 0, -1, 0x0c},  {12, 3, -1, 0x0c}, {25, 4, -1, 0x0e}, {25, 9, -1, 0x0c},
    {25, 0, 1, 0x08},  {11, 2, -1, 0x0c}, {24, 8, -1, 0x0c}, {23, 4, -1, 0x0d}, {23, 7, -1, 0x0c},
    {23, 0, 1, 0x04},  {10, 1, -3, 0x0c}, {22, 6, -3, 0x0c}, {21, 5, -3, 0x0c}, {20, 4, -6, 0x0c},
    {20, 0, 3, 0x00}};

_Static_assert(offsetof(qahrs_magcal_work_t, nz) == offsetof(qahrs_magcal_work_t, mu) + 140u,
               "work layout: nz follows mu (mz)");
_Static_assert(offsetof(qahrs_magcal_t, s2) == 12u, "state layout: s1 s2 adjacent");

/* 1. centre, moments of v = u - mean, noise correction. */
static MC_ONCE int st_moments(const qahrs_magcal_t *mc, const qahrs_magcal_config_t *cfg,
                              qahrs_magcal_work_t *w, mc_geo_t *g)
{
    uint8_t i;
    float nf;
    float *s_v = g->s_v;
    for (i = 0; i < 3u; i++) { /* round(mean), |u| <= 1023: the dividend stays positive */
        g->cen[i] = (int16_t)((int16_t)(((uint32_t)(mc->s1[i] + 1024 * (int32_t)mc->n) +
                                         mc->n / 2u) /
                                        mc->n) -
                              1024);
    }
    /* raw sums, graded order: n, degree 1 and 2 (int32), degree 3 and 4 (two words each) */
    w->cm[0] = (int64_t)mc->n;
    for (i = 0; i < 9u; i++) { /* s1 and s2 are the first 9 words of the state */
        int32_t v;
        memcpy(&v, (const uint8_t *)mc + 4u * i, 4u);
        w->cm[1u + i] = (int64_t)v;
    }
#if defined(__BYTE_ORDER__) && defined(__ORDER_LITTLE_ENDIAN__) &&                                 \
    __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    /* s3 and s4 (s34): the two words of each are the int64's */
    memcpy(&w->cm[10], mc->s34, sizeof mc->s34);
#else
    for (i = 0; i < 25u; i++) {
        const qahrs_magcal_sum64_t *sm = &mc->s34[i];
        w->cm[10u + i] = (int64_t)((uint64_t)sm->hi << 32 | sm->lo); /* two's complement (GCC) */
    }
#endif
    recentre(w->cm, g->cen);
    /* in place: mu[i] (bytes 4i..4i+3) overlays cm[i / 2], read before */
    nf = (float)mc->n;
    for (i = 0; i < 70u; i++) { /* mu, then nz = 0 */
        w->mz[i] = (i < 35u) ? (float)w->cm[i] / nf : 0.0f;
    }
    /* noise variance per axis in u^2: sigma^2 / (16 lsb)^2 + 1/12 (the reduction step) */
    for (i = 0; i < 3u; i++) {
        s_v[i] = (float)((uint32_t)cfg->noise_ugauss[i] * cfg->noise_ugauss[i]) /
                     ((float)((uint32_t)cfg->lsb_ugauss * cfg->lsb_ugauss) * 256.0f) +
                 1.0f / 12.0f;
    }
    s_v[3] = 1.0f;
    for (i = 0; i < 36u; i++) {
        uint8_t ax = (uint8_t)QAHRS_PGM_READ_U8(&noise_t[i][3]);
        w->nz[(uint8_t)QAHRS_PGM_READ_U8(&noise_t[i][0])] +=
            (float)(int8_t)QAHRS_PGM_READ_U8(&noise_t[i][2]) * s_v[ax & 3u] * s_v[ax >> 2] *
            w->mu[(uint8_t)QAHRS_PGM_READ_U8(&noise_t[i][1])];
    }
    for (i = 0; i < 35u; i++) {
        w->mu[i] += w->nz[i];
    }
    return QAHRS_OK;
}

/* Forward substitution against the rows of L before row n (b may be r): r[j] = (b[j] - r[0..j) .
 * L[j][0..j)) / L[j][j], j < n. Row n of the Cholesky factor (b its moments), or L^-1 b. */
static MC_NOINLINE void fwd_row(const float *l, float *r, const float *b, uint8_t n)
{
    uint8_t j;
    for (j = 0; j < n; j++) { /* l: row j */
        r[j] = (b[j] - dotn(r, l, j)) / l[j];
        l += j + 1u;
    }
}

/* 2. Cholesky factor of the 10x10 moment matrix; the last pivot is the residual. */
static MC_ONCE int st_factor(qahrs_magcal_work_t *w, float *e2corr)
{
    uint8_t i, j;
    for (i = 0; i < 10u; i++) { /* row by row; theta is free here and holds the moment row */
        float *r = &w->l[lidx(i, 0)];
        float acc;
        for (j = 0; j <= i; j++) {
            w->theta[j] = w->mu[pack_idx(i, j)];
        }
        fwd_row(w->l, r, w->theta, i);
        acc = w->theta[i] - dotn(r, r, i);
        /* pivot^2 below 2^-26 of the diagonal moment (or <= 0): the samples do not span the
         * quadric (planar, collinear or identical data) */
        if (i < 9u && !(acc * 67108864.0f > w->theta[i] && acc > 0.0f)) {
            return QAHRS_ERR_DEGENERATE;
        }
        r[i] = fsqrt(acc);
        *e2corr = acc; /* the last: noise-corrected mean squared algebraic residual */
    }
    return QAHRS_OK;
}

/* 3. quadric with the constant fixed to 1: back substitution in L^T theta = (0, .., l99);
 * 4. measured residual = corrected residual + noise part (raw minus corrected moments).
 * (acc is minus the sum: the same value, x - y = -(-x + y), without a negation) */
static MC_ONCE void st_quadric(qahrs_magcal_work_t *w, mc_geo_t *g)
{
    uint8_t i, j;
    float *th = w->theta;
    th[9] = 1.0f;
    for (i = 9u; i-- > 0u;) {
        float acc = 0.0f;
        for (j = (uint8_t)(i + 1u); j < 10u; j++) {
            acc -= w->l[lidx(j, i)] * th[j];
        }
        th[i] = acc / w->l[lidx(i, i)];
    }
    for (i = 0; i < 10u; i++) {
        for (j = 0; j < 10u; j++) {
            g->e2 -= w->nz[pack_idx(i, j)] * th[i] * th[j];
        }
    }
    if (!(g->e2 > 0.0f)) {
        g->e2 = 0.0f;
    }
}

/* Indices of the results in unc.out: the int32 fields of qahrs_magcal_result_t in order. */
enum {
    MC_S = 0,
    MC_H = 9,
    MC_FIELD = 12,
    MC_RMS,
    MC_NOISE,
    MC_HARD,
    MC_SOFT,
    MC_HARD_AX,
    MC_SOFT_AX,
    MC_RATIO,
    MC_NOUT
};
_Static_assert(offsetof(qahrs_magcal_result_t, h) == 4u * MC_H &&
                   offsetof(qahrs_magcal_result_t, field_gauss) == 4u * MC_FIELD &&
                   offsetof(qahrs_magcal_result_t, rms_mgauss) == 4u * MC_RMS &&
                   offsetof(qahrs_magcal_result_t, noise_mgauss) == 4u * MC_NOISE &&
                   offsetof(qahrs_magcal_result_t, hard_unc_pct) == 4u * MC_HARD &&
                   offsetof(qahrs_magcal_result_t, soft_unc_pct) == 4u * MC_SOFT &&
                   offsetof(qahrs_magcal_result_t, hard_unc_axial_pct) == 4u * MC_HARD_AX &&
                   offsetof(qahrs_magcal_result_t, soft_unc_axial_pct) == 4u * MC_SOFT_AX &&
                   offsetof(qahrs_magcal_result_t, axis_ratio) == 4u * MC_RATIO,
               "result layout: 20 int32 in the order of unc.out");

/* 5. cyclic Jacobi: m (symmetric, row-major) becomes diagonal, v (row-major) its eigenvectors
 * (columns). Six sweeps (a 3x3 converges to float precision in three or four; later rotations
 * are identities or ulp-sized). */
static MC_ONCE void jacobi3(float *m, float *v)
{
    uint8_t r, i;
    for (i = 0; i < 9u; i++) {
        v[i] = (i % 4u == 0u) ? 1.0f : 0.0f;
    }
    for (r = 0; r < 18u; r++) {
        uint8_t p = (uint8_t)(r % 3u == 2u), q = (uint8_t)(r % 3u == 0u ? 1u : 2u);
        float apq = m[p * 3u + q];
        float alpha = m[q * 4u] - m[p * 4u], beta = 2.0f * apq, t, c;
        t = fabs_(alpha) + fsqrt(alpha * alpha + beta * beta);
        if (apq == 0.0f || !(t > 0.0f)) {
            continue; /* nothing to rotate (or beta^2 below the float range on a sphere) */
        }
        t = (alpha >= 0.0f ? beta : -beta) / t;
        c = 1.0f / fsqrt(1.0f + t * t);
        rot3(m, v, p, q, c, t * c);
        m[p * 3u + q] = m[q * 3u + p] = 0.0f;
    }
}

static const uint8_t amat_t[9] QAHRS_PROGMEM = {0, 3, 4, 3, 1, 5, 4, 5, 2};

/* 6. eigen-decomposition A = V diag(lam_A) V', centre, k and the eigenvalues of M = A / k. */
static MC_ONCE int st_geometry(const qahrs_magcal_t *mc, qahrs_magcal_work_t *w, mc_geo_t *g)
{
    uint8_t i;
    float kk = -1.0f; /* k = h'Ah - c */
    float t[3];
    float *a = g->a;
    for (i = 0; i < 9u; i++) { /* A from theta (x2 y2 z2 xy xz yz): halved off the diagonal */
        float ti = w->theta[QAHRS_PGM_READ_U8(&amat_t[i])];
        a[i] = ((i % 4u == 0u) ? 1.0f : 0.5f) * ti; /* (1 ti is ti) */
    }
    jacobi3(a, g->v);
    for (i = 0; i < 3u; i++) { /* h = -A^-1 b / 2, in the eigenbasis: t = V'h */
        t[i] = dot3(&w->theta[6], &g->v[i], 3u) / (-2.0f * a[i * 4u]); /* (-x / y = x / -y) */
        kk += a[i * 4u] * t[i] * t[i];
    }
    g->kk = kk;
    for (i = 0; i < 3u; i++) {
        g->h[i] = dot3(&g->v[i * 3u], t, 1u);
        /* the offset in counts (unc is free from here: the moments are done); |cen| <= 1023 */
        w->unc.out[MC_H + i] =
            (float)((int32_t)mc->r0[i] + (int16_t)(g->cen[i] * 16)) + 16.0f * g->h[i];
        g->lam[i] = a[i * 4u] / kk;
        if (!(g->lam[i] > 0.0f) || !(g->lam[i] < 1e30f)) {
            return QAHRS_ERR_MAGCAL_COVERAGE; /* not an ellipsoid */
        }
    }
    return QAHRS_OK;
}

/*
 * 9. Predicted uncertainty: cov(theta) = e2/n * (L L^T)^-1 over the 9 free parameters, propagated
 * linearly to the centre and to the shape matrix, in a frame (p1, p2, c) where c points from the
 * ellipsoid centre to the mean of the samples. With partial coverage (a cap of directions, as in
 * a by-hand session) the offset along c and the scale along c are the poorly determined ones, and
 * they matter least for heading (c is close to the field direction in the attitudes that were
 * covered). The gate uses the across-c figures; the along-c ones are reported.
 *
 * Both are sigmas of a linear function gv . theta. In homogeneous coordinates (a 4th component:
 * the quadric is V'QV with Q = [A b/2; b'/2 1]), the soft-iron entry pa' A pb is pa' Q pb with
 * pa, pb padded with 0, and the centre along f, f' h with h = -A^-1 b / 2, is (up to the sign)
 * the same form with pa = (A^-1 f, 0) and pb = (h, 1): the gradient over the parameter of
 * monomial x_p x_q is (pa_p pb_q + pa_q pb_p) / 2 (for a linear one q = 3).
 */
/* Rows of unc.fr (p1, p2, c, A^-1 f, h) for each of the 9 functions, pa | pb << 3 | k << 6: the
 * centre along p1, p2, c, then the soft-iron entries p1p1, p2p2, p1p2, p1c, p2c, cc; k the sigma
 * they go to (hard across, soft across, hard along, soft along). */
static const uint8_t pair_t[9] QAHRS_PROGMEM = {0x23, 0x23, 0xA3, 0x40, 0x49,
                                                0x48, 0x50, 0x51, 0xD2};

/* twice the sigma of gv . theta per unit of sqrt(e2 / n): |L^-1 2 gv| (forward substitution,
 * 9x9 block; the factor 2 is exact in every step, the caller takes it out with the scale) */
static MC_NOINLINE float unc_sigma(qahrs_magcal_work_t *w, const float *pa, const float *pb)
{
    float *z = w->unc.z;
    uint8_t i;
    for (i = 0; i < 9u; i++) {
        uint8_t t = QAHRS_PGM_READ_U8(&axes_t[i]), p = (uint8_t)(t & 3u), q = (uint8_t)(t >> 2);
        z[i] = pa[p] * pb[q] + pa[q] * pb[p];
    }
    fwd_row(w->l, z, z, 9u);
    return fsqrt(dotn(z, z, 9u));
}

/* normalise a 3-vector in place (a zero vector stays zero) */
static MC_NOINLINE void unit3(float *v)
{
    float len = fsqrt(dot3(v, v, 1u));
    uint8_t i;
    if (len > 0.0f) {
        for (i = 0; i < 3u; i++) {
            v[i] /= len;
        }
    }
}

/* c = unit(a x b) */
static MC_NOINLINE void cross_unit(const float *a, const float *b, float *c)
{
    uint8_t i, j = 1u, k = 2u;
    for (i = 0; i < 3u; i++) { /* (i, j, k): (0, 1, 2), (1, 2, 0), (2, 0, 1) */
        c[i] = a[j] * b[k] - a[k] * b[j];
        j = k;
        k = i;
    }
    unit3(c);
}

/* 7. shape (axis ratio, det-1 square root S, radius), field, offset in counts, residual and
 * noise in mgauss, 8. uncertainty; into unc.out, then every result through one rounding */
static MC_NOINLINE MC_OPT_RESULT void st_result(const qahrs_magcal_t *mc,
                                                const qahrs_magcal_config_t *cfg,
                                                qahrs_magcal_work_t *w, qahrs_magcal_result_t *res)
{
    mc_geo_t *g = &w->geo;
    float *out = w->unc.out;
    float *fr = w->unc.fr;
    float *vg = w->unc.z; /* V diag(g), then the forward substitution */
    float *sig = &out[MC_HARD]; /* hard across, soft across, hard along, soft along */
    float lam_min, lam_max, prod, cb, lsb, fld, se, ph, k2, nsum = 0.0f;
    uint8_t i, j, kmin = 0;
    {
        /* the frame and the maxima sig start at 0 (+0.0f: all bits 0); out[MC_H..] are set */
        uint8_t *p = (uint8_t *)&w->unc + 4u * MC_HARD; /* sig to the end of fr */
        _Static_assert(offsetof(qahrs_magcal_unc_t, out) == 0u &&
                           offsetof(qahrs_magcal_unc_t, fr) == 4u * MC_NOUT &&
                           offsetof(qahrs_magcal_unc_t, z) == 8u * MC_NOUT,
                       "unc: out, fr, z");
        for (i = 0; i < 4u * (2u * MC_NOUT - MC_HARD); i++) {
            p[i] = 0u;
        }
    }
    lam_min = lam_max = g->lam[0];
    prod = 1.0f;
    for (i = 0; i < 3u; i++) {
        float l = g->lam[i];
        if (l < lam_min) {
            lam_min = l;
        }
        if (l > lam_max) {
            lam_max = l;
        }
        prod *= l;
    }
    out[MC_RATIO] = fsqrt(lam_max / lam_min);
    /* cube root of det M by Newton from above */
    cb = lam_max;
    for (i = 0; i < 80u; i++) {
        float nx = (2.0f * cb + prod / (cb * cb)) / 3.0f;
        if (!(nx < cb)) {
            break;
        }
        cb = nx;
    }
    for (i = 0; i < 3u; i++) { /* S = V diag(sqrt(lam / cb)) V' */
        float gi = fsqrt(g->lam[i] / cb);
        for (j = i; j < 9u; j += 3u) { /* column i */
            vg[j] = g->v[j] * gi;
        }
    }
    {
        float *o = &out[MC_S];
        for (i = 0; i < 9u; i += 3u) {
            for (j = 0; j < 9u; j += 3u) {
                *o++ = dot3(&vg[i], &g->v[j], 1u);
            }
        }
    }
    g->rw = 1.0f / fsqrt(cb); /* radius, u units */
    lsb = (float)cfg->lsb_ugauss;
    fld = g->rw * lsb * 0.016f; /* mgauss: 16 counts per u */
    out[MC_FIELD] = fld * 0.001f;
    for (i = 0; i < 3u; i++) { /* (out[MC_H..] is set by stage 6) */
        nsum += (float)((uint32_t)cfg->noise_ugauss[i] * cfg->noise_ugauss[i]);
    }
    se = fsqrt(g->e2); /* RMS algebraic residual */
    /* radial RMS / R = se / (2 |k|) */
    k2 = 2.0f * fabs_(g->kk);
    out[MC_RMS] = fld * se / k2;
    /* plus (16 lsb)^2 / 12 per axis, ugauss^2 */
    out[MC_NOISE] = fsqrt(nsum / 3.0f + lsb * lsb * (64.0f / 3.0f)) * 0.001f;

    /* rows of 4 (homogeneous): p1, p2, c, A^-1 f, h. c = -h / |h|; a frame of any orientation
     * when |h| < R / 64 (the mean is the centre) */
    if (dot3(g->h, g->h, 1u) < g->rw * g->rw * (1.0f / 4096.0f)) {
        fr[10] = 1.0f;
    } else {
        for (i = 0; i < 3u; i++) {
            fr[8u + i] = -g->h[i];
        }
        unit3(&fr[8]);
    }
    {
        float cmin = 2.0f;
        for (i = 0; i < 3u; i++) {
            float ci = fabs_(fr[8u + i]);
            if (ci < cmin) {
                cmin = ci;
                kmin = i;
            }
            fr[16u + i] = g->h[i];
        }
    }
    fr[19] = 1.0f;
    fr[4u + kmin] = 1.0f;
    cross_unit(&fr[4], &fr[8], &fr[0]);
    cross_unit(&fr[8], &fr[0], &fr[4]);
    for (j = 0; j < 9u; j++) {
        uint8_t pq = QAHRS_PGM_READ_U8(&pair_t[j]), k = (uint8_t)(pq >> 6);
        float sj;
        if (j < 3u) { /* row 3 = A^-1 fr[j] = V diag(1 / lam_A) V' fr[j] */
            float t[3];
            for (i = 0; i < 3u; i++) {
                t[i] = dot3(&fr[j * 4u], &g->v[i], 3u) / g->a[i * 4u];
            }
            for (i = 0; i < 3u; i++) {
                fr[12u + i] = dots(t, &g->v[i * 3u], 1u, 3u); /* (the same products) */
            }
        }
        sj = unc_sigma(w, &fr[(pq & 7u) * 4u], &fr[((pq >> 3) & 7u) * 4u]);
        if (sj > sig[k]) { /* (the along ones written once: sig >= 0) */
            sig[k] = sj;
        }
    }
    /* pct = 100 se sig / (sqrt(n) R) [hard], 100 se sig / (sqrt(n) 2 lam_A) [soft], lam_A = |k| cb
     * the geometric-mean eigenvalue of A */
    ph = 50.0f * se / (fsqrt((float)mc->n) * g->rw); /* 100 / 2: unc_sigma gives 2 sigma */
    k2 = ph * (g->rw / (k2 * cb));
    for (i = 0; i < 4u; i++) {
        sig[i] *= (i & 1u) ? k2 : ph;
    }

    /* round(out 2^q) (Q30 for S, Q16 the others), saturated to +-INT32_MAX (NaN: INT32_MAX) */
    {
        uint8_t *dst = (uint8_t *)res; /* the int32 fields in order (static-asserted) */
        for (i = 0; i < MC_NOUT; i++) {
            union {
                float f;
                uint32_t u;
            } x;
            uint32_t mag;
            int32_t r = INT32_MAX;
            x.f = out[i] * (i < MC_H ? 1073741824.0f : 65536.0f); /* exact scaling */
            mag = x.u & 0x7FFFFFFFu; /* |x| as an IEEE single, ordered as the integers */
            if (mag < 0x4EFFFFFFu) { /* |x| < 2147483520, the largest float below 2^31 */
                /* half away from zero; the sign bit instead of x < 0 (-0 rounds to 0 either
                 * way; x + -0.5 is x - 0.5 exactly) */
                r = (int32_t)(x.f + ((x.u >> 31) != 0u ? -0.5f : 0.5f));
            } else if ((x.u >> 31) != 0u && mag <= 0x7F800000u) {
                r = -INT32_MAX; /* x <= -2147483520 (not NaN) */
            }
            memcpy(dst, &r, 4u);
            dst += 4u;
        }
    }
}

/* stages 1-6 (their frame is gone before the result stage's starts: stack) */
static MC_NOINLINE MC_OPT_FIT int st_fit(const qahrs_magcal_t *mc,
                                         const qahrs_magcal_config_t *cfg, qahrs_magcal_work_t *w)
{
    mc_geo_t *g = &w->geo;
    int rc = st_moments(mc, cfg, w, g);
    if (rc == QAHRS_OK) {
        rc = st_factor(w, &g->e2);
    }
    if (rc != QAHRS_OK) {
        return rc;
    }
    st_quadric(w, g);
    return st_geometry(mc, w, g);
}

int qahrs_magcal_solve(const qahrs_magcal_t *mc, const qahrs_magcal_config_t *cfg,
                       qahrs_magcal_work_t *w, qahrs_magcal_result_t *res)
{
    int rc;

    if (mc == 0 || cfg == 0 || w == 0 || res == 0 || cfg->lsb_ugauss == 0u) {
        return QAHRS_ERR_INVAL;
    }
    {
        uint8_t *p = (uint8_t *)res;
        uint8_t z;
        for (z = 0; z < sizeof(*res); z++) {
            p[z] = 0u; /* (each stage writes the work fields it reads later) */
        }
    }
    res->n = mc->n;
    if (mc->pending) {
        return QAHRS_ERR_STATE; /* qahrs_magcal_finish() first */
    }
    /* no direction bin set: every sample equalled the running mean, i.e. all are identical */
    if (mc->n < QAHRS_MAGCAL_MIN_SAMPLES || mc->bins == 0u) {
        return QAHRS_ERR_DEGENERATE;
    }
    rc = st_fit(mc, cfg, w);
    if (rc != QAHRS_OK) {
        return rc;
    }
    st_result(mc, cfg, w, res);
    /* 10. gate */
    if (res->rms_mgauss > 2 * res->noise_mgauss || res->field_gauss < (fix16_t)9830 /* 0.15 */ ||
        res->field_gauss > (fix16_t)52429 /* 0.80 */) {
        rc = QAHRS_ERR_MAGCAL_QUALITY;
    } else if (res->axis_ratio > ((fix16_t)2 << 16) || res->hard_unc_pct > ((fix16_t)1 << 16) ||
               res->soft_unc_pct > ((fix16_t)1 << 16)) {
        rc = QAHRS_ERR_MAGCAL_COVERAGE;
    }
    res->valid = (uint8_t)(rc == QAHRS_OK);
    return rc;
}

/* ---------------------------------------------------------------- use of a result */

int qahrs_magcal_apply(const qahrs_magcal_result_t *res, const qahrs_magcal_config_t *cfg,
                       const int16_t raw[3], fix16_t m_gauss[3])
{
    int64_t dr[3];
    uint8_t i, j;
    if (res == 0 || cfg == 0 || raw == 0 || m_gauss == 0) {
        return QAHRS_ERR_INVAL;
    }
    for (i = 0; i < 3u; i++) {
        dr[i] = (int64_t)raw[i] * 65536 - res->h[i]; /* counts, Q16 */
    }
    for (i = 0; i < 3u; i++) {
        int64_t acc = 0;
        for (j = 0; j < 3u; j++) {
            acc += rshr((int64_t)res->s[i][j] * dr[j], 30); /* Q16 counts */
        }
        m_gauss[i] = sat32(acc * cfg->lsb_ugauss / 1000000);
    }
    return QAHRS_OK;
}

int qahrs_magcal_to_matlab(const qahrs_magcal_result_t *res, const qahrs_magcal_config_t *cfg,
                           fix16_t a[3][3], fix16_t b[3])
{
    uint8_t i, j;
    if (res == 0 || cfg == 0 || a == 0 || b == 0) {
        return QAHRS_ERR_INVAL;
    }
    for (i = 0; i < 3u; i++) {
        for (j = 0; j < 3u; j++) {
            a[i][j] = (fix16_t)rshr(res->s[j][i], 14); /* (u - b) * A with A = S^T = S */
        }
        b[i] = sat32((int64_t)res->h[i] * cfg->lsb_ugauss / 1000000);
    }
    return QAHRS_OK;
}

int qahrs_magcal_to_model(const qahrs_magcal_result_t *res, const qahrs_magcal_config_t *cfg,
                          qahrs_magmodel_t *mm)
{
    fix16_t a[3][3], sm[9], b[3];
    qahrs_vec3_t h;
    uint8_t i;
    if (mm == 0 || qahrs_magcal_to_matlab(res, cfg, a, b) != QAHRS_OK) {
        return QAHRS_ERR_INVAL;
    }
    h.x = b[0];
    h.y = b[1];
    h.z = b[2];
    for (i = 0; i < 9u; i++) {
        sm[i] = (fix16_t)rshr(res->s[i / 3u][i % 3u], 14);
    }
    return qahrs_magmodel_init(mm, sm, &h);
}
