/**
 * @file qahrs_magcal.c
 * @brief Streaming ellipsoid magnetometer calibration, integer only (see qahrs_magcal.h).
 *
 * Monomials x^a y^b z^c are kept in graded order: degree d starts at offset d(d+1)(d+2)/6 and
 * inside a degree the position is e(e+1)/2 + c with e = d - a. Degree 2 is thus
 * xx, xy, xz, yy, yz, zz; degree 3 xxx, xxy, xxz, xyy, xyz, xzz, yyy, yyz, yzz, zzz; degree 4
 * xxxx, xxxy, xxxz, xxyy, xxyz, xxzz, xyyy, xyyz, xyzz, xzzz, yyyy, yyyz, yyzz, yzzz, zzzz.
 *
 * Fixed-point formats of the solve (value = integer / 2^q):
 *  - mu: centred moments of v = (u - mean) / 2^k divided by n, Q56 (|mu| <= 1, k chosen so that
 *    the RMS of |v| lies in (1/8, 1/4]);
 *  - d: sqrt(mu) of the diagonal of the 10x10 moment matrix, Q28 (equilibration);
 *  - Cholesky factor of the equilibrated matrix (unit diagonal, |entries| <= 1), Q30;
 *  - theta: quadric in equilibrated coordinates, Q24; in w = 4 v coordinates, Q20;
 *  - shape matrix M and its eigenvalues Q24, eigenvectors and S Q30.
 */
#include "qahrs/qahrs_magcal.h"

#include "qahrs/qahrs_port.h"

#include <math.h>

/* No fused multiply-add in the float solve (bit-exact with avr-libc, which has none). */
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#elif defined(__GNUC__)
#pragma GCC optimize("fp-contract=off")
#endif

/* The solve is long straight integer code used once: keep its helpers out of line (code size on
 * 8-bit targets, where every inlined 64-bit operation costs ~100 bytes). */
#if defined(__GNUC__)
#define MC_NOINLINE __attribute__((noinline))
#else
#define MC_NOINLINE
#endif

/* Code size: on AVR the file is compiled for size (the solve runs once, off the sample loop),
 * except the sampling functions (MC_HOT: the per-sample cycle budget). */
#if defined(__GNUC__) && !defined(__clang__) && defined(__AVR__)
#pragma GCC optimize("Os", "no-inline")
#define MC_HOT __attribute__((optimize("O2", "inline")))
#else
#define MC_HOT
#endif

/* ---------------------------------------------------------------- small integer helpers */

static uint8_t mono_idx(uint8_t a, uint8_t b, uint8_t c)
{
    uint8_t d = (uint8_t)(a + b + c);
    uint8_t e = (uint8_t)(d - a);
    /* d(d+1)(d+2)/6 = 0, 1, 4, 10, 20 */
    return (uint8_t)((d * (d + 1u) * (d + 2u)) / 6u + (uint8_t)((e * (e + 1u)) / 2u) + c);
}

/* Exponents of the 10 quadric monomials: x2 y2 z2 xy xz yz x y z 1 (constant last). */
static const uint8_t phi_exp[10][3] QAHRS_PROGMEM = {
    {2, 0, 0}, {0, 2, 0}, {0, 0, 2}, {1, 1, 0}, {1, 0, 1},
    {0, 1, 1}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, 0},
};

static uint8_t phi_e(uint8_t i, uint8_t axis)
{
    return QAHRS_PGM_READ_U8(&phi_exp[i][axis]);
}

/* floor(sqrt(v)), bit by bit from the top (small code; the solve calls it ~100 times) */
MC_NOINLINE static uint32_t isqrt64(uint64_t v)
{
    uint32_t res = 0;
    uint32_t bit = (uint32_t)1 << 31;
    while (bit != 0u) {
        uint32_t c = res | bit;
        if ((uint64_t)c * c <= v) {
            res = c;
        }
        bit >>= 1;
    }
    return res;
}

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

/* The two axes (p <= q) of quadratic monomial m (0..5) or the axis of linear monomial m (6..8). */
static void mono_axes(uint8_t m, uint8_t *p, uint8_t *q)
{
    uint8_t ax;
    *p = 3u;
    *q = 3u;
    for (ax = 0; ax < 3u; ax++) {
        if (phi_e(m, ax) != 0u) {
            if (*p == 3u) {
                *p = ax;
            }
            *q = ax;
        }
    }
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

/* sum += v, 32-bit operations only */
MC_HOT static inline void sum_add32(qahrs_magcal_sum64_t *sm, int32_t v)
{
    uint32_t old = sm->lo;
    uint32_t lo = old + (uint32_t)v;
    int32_t hi = sm->hi;
    if (v < 0) {
        hi--; /* sign extension of v */
    }
    if (lo < old) {
        hi++; /* carry */
    }
    sm->lo = lo;
    sm->hi = hi;
}

/* sum += v (|v| < 2^62), the 64-bit addition done as two 32-bit ones */
MC_HOT static inline void sum_add64(qahrs_magcal_sum64_t *sm, int64_t v)
{
    uint32_t vl;
    int32_t vh;
    uint32_t lo;
    int32_t hi;
#if defined(__BYTE_ORDER__) && defined(__ORDER_LITTLE_ENDIAN__) &&                                 \
    __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    /* the two words directly (C11 union punning; avoids a 64-bit shift call on 8-bit targets) */
    union {
        int64_t v;
        uint32_t w[2];
    } pun;
    pun.v = v;
    vl = pun.w[0];
    vh = (int32_t)pun.w[1];
#else
    vl = (uint32_t)((uint64_t)v & 0xFFFFFFFFu);
    vh = (int32_t)(v >> 32); /* arithmetic shift (GCC, see qahrs_fixed.h) */
#endif
    lo = sm->lo + vl;
    hi = sm->hi + vh;
    if (lo < vl) {
        hi++; /* carry */
    }
    sm->lo = lo;
    sm->hi = hi;
}

/* Acceptance rule and reduction: 1 accepted (u filled), 0 skipped, or an error. */
MC_HOT MC_NOINLINE static int accept(qahrs_magcal_t *mc, const int16_t raw[3], int16_t u[3])
{
    uint8_t i;
    if (mc->n >= QAHRS_MAGCAL_MAX_SAMPLES || mc->pending) {
        return 0;
    }
    if (mc->n == 0u) {
        for (i = 0; i < 3u; i++) {
            mc->r0[i] = raw[i];
        }
    } else {
        uint8_t moved = 0u;
        for (i = 0; i < 3u; i++) {
            int32_t dd = (int32_t)raw[i] - (int32_t)mc->last[i];
            if (dd >= (int32_t)mc->min_step || -dd >= (int32_t)mc->min_step) {
                moved = 1u;
            }
        }
        if (!moved) {
            return 0;
        }
    }
    for (i = 0; i < 3u; i++) {
        int32_t v = ((int32_t)raw[i] - (int32_t)mc->r0[i] + 8) >> 4;
        if (v > QAHRS_MAGCAL_U_MAX || v < -QAHRS_MAGCAL_U_MAX) {
            if (mc->rejected < 255u) {
                mc->rejected++;
            }
            return QAHRS_ERR_RANGE;
        }
        u[i] = (int16_t)v;
    }
    for (i = 0; i < 3u; i++) {
        mc->last[i] = raw[i];
    }
    return 1;
}

MC_HOT static void products2(const int16_t u[3], int32_t p2[6])
{
    p2[0] = qahrs_mul16(u[0], u[0]);
    p2[1] = qahrs_mul16(u[0], u[1]);
    p2[2] = qahrs_mul16(u[0], u[2]);
    p2[3] = qahrs_mul16(u[1], u[1]);
    p2[4] = qahrs_mul16(u[1], u[2]);
    p2[5] = qahrs_mul16(u[2], u[2]);
}

/* Factors of the sums of degree 3 (high nibble: degree-2 product, low nibble: axis), in the
 * graded order of the sums. */
static const uint8_t cube_t[10] QAHRS_PROGMEM = {0x00, 0x01, 0x02, 0x11, 0x12,
                                                 0x22, 0x31, 0x32, 0x42, 0x52};

/* p u for |p| < 2^20 (a degree-2 product) and |u| <= 1023, exact in int32, from two 16 x 16-bit
 * products: p = ph 2^16 + pl with pl in 0..65535, |ph| <= 16. */
MC_HOT static inline int32_t cube(int32_t p, int16_t u)
{
    uint16_t pl = (uint16_t)((uint32_t)p & 0xFFFFu);
    int16_t ph = (int16_t)(p >> 16); /* arithmetic (GCC) */
    return (int32_t)((uint32_t)qahrs_mul16(ph, u) << 16) + qahrs_mul16su(u, pl);
}

/* Factors of the sums of degree 4 (high and low nibble: two degree-2 products), in the graded
 * order of the sums. */
static const uint8_t quart_t[15] QAHRS_PROGMEM = {0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x13, 0x14,
                                                  0x15, 0x25, 0x33, 0x34, 0x35, 0x45, 0x55};

/* Degrees 1..3, the count and the coverage bins. */
MC_HOT MC_NOINLINE static void accumulate_low(qahrs_magcal_t *mc, const int16_t u[3],
                                              const int32_t p2[6])
{
    uint8_t i;
    for (i = 0; i < 3u; i++) {
        mc->s1[i] += u[i];
    }
    for (i = 0; i < 6u; i++) {
        mc->s2[i] += p2[i];
    }
    /* |u| <= 1023: every cubic fits int32. */
    for (i = 0; i < 10u; i++) {
        uint8_t t = QAHRS_PGM_READ_U8(&cube_t[i]);
        sum_add32(&mc->s3[i], cube(p2[t >> 4], u[t & 15u]));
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
            /* 1 << bin without a 32-bit variable shift (a bit loop on 8-bit targets) */
            {
                uint32_t m = (uint32_t)(uint8_t)(1u << (bin & 7u));
                switch (bin >> 3) {
                case 0:
                    mc->bins |= m;
                    break;
                case 1:
                    mc->bins |= m << 8;
                    break;
                case 2:
                    mc->bins |= m << 16;
                    break;
                default:
                    mc->bins |= m << 24;
                    break;
                }
            }
        }
    }
}

/* Degree 4: every quartic fits 41 bits. */
MC_HOT MC_NOINLINE static void accumulate_quartic(qahrs_magcal_t *mc, const int32_t p2[6])
{
    uint8_t i;
    for (i = 0; i < 15u; i++) {
        uint8_t t = QAHRS_PGM_READ_U8(&quart_t[i]);
        sum_add64(&mc->s4[i], (int64_t)p2[t >> 4] * p2[t & 15u]);
    }
}

MC_HOT int qahrs_magcal_finish(qahrs_magcal_t *mc)
{
    if (mc == 0) {
        return QAHRS_ERR_INVAL;
    }
    if (!mc->pending) {
        return 0;
    }
    {
        int32_t p2[6];
        products2(mc->pend, p2);
        accumulate_quartic(mc, p2);
    }
    mc->pending = 0u;
    return 1;
}

MC_HOT int qahrs_magcal_offer(qahrs_magcal_t *mc, const int16_t raw[3])
{
    int16_t u[3];
    int rc;
    uint8_t i;
    if (mc == 0 || raw == 0) {
        return QAHRS_ERR_INVAL;
    }
    rc = accept(mc, raw, u);
    if (rc == 1) {
        int32_t p2[6];
        products2(u, p2);
        accumulate_low(mc, u, p2);
        for (i = 0; i < 3u; i++) {
            mc->pend[i] = u[i];
        }
        mc->pending = 1u;
    }
    return rc;
}

MC_HOT int qahrs_magcal_add(qahrs_magcal_t *mc, const int16_t raw[3])
{
    int16_t u[3];
    int rc;
    if (mc == 0 || raw == 0) {
        return QAHRS_ERR_INVAL;
    }
    if (mc->pending) {
        (void)qahrs_magcal_finish(mc);
    }
    rc = accept(mc, raw, u);
    if (rc == 1) {
        int32_t p2[6];
        products2(u, p2);
        accumulate_low(mc, u, p2);
        accumulate_quartic(mc, p2);
    }
    return rc;
}

int qahrs_magcal_progress(const qahrs_magcal_t *mc, qahrs_magcal_progress_t *p)
{
    uint8_t cnt = 0u;
    uint8_t i;
    if (mc == 0 || p == 0) {
        return QAHRS_ERR_INVAL;
    }
    for (i = 0; i < QAHRS_MAGCAL_BINS; i++) {
        if (mc->bins & ((uint32_t)1 << i)) {
            cnt++;
        }
    }
    p->accepted = mc->n;
    p->coverage_pct = (uint8_t)((cnt * 100u + QAHRS_MAGCAL_BINS / 2u) / QAHRS_MAGCAL_BINS);
    p->full = (uint8_t)(mc->n >= QAHRS_MAGCAL_MAX_SAMPLES);
    p->bins = mc->bins;
    return QAHRS_OK;
}

/* ---------------------------------------------------------------- moments (exact, integer) */

static int64_t sum_get(const qahrs_magcal_sum64_t *sm)
{
    return (int64_t)sm->hi * ((int64_t)1 << 32) + (int64_t)sm->lo;
}

static int64_t raw_sum(const qahrs_magcal_t *mc, uint8_t a, uint8_t b, uint8_t c)
{
    uint8_t d = (uint8_t)(a + b + c);
    uint8_t pos = (uint8_t)(mono_idx(a, b, c) - mono_idx(d, 0, 0));
    switch (d) {
    case 0:
        return (int64_t)mc->n;
    case 1:
        return (int64_t)mc->s1[pos];
    case 2:
        return (int64_t)mc->s2[pos];
    case 3:
        return sum_get(&mc->s3[pos]);
    default:
        return sum_get(&mc->s4[pos]);
    }
}

static const uint8_t binom_t[5][5] QAHRS_PROGMEM = {
    {1, 0, 0, 0, 0}, {1, 1, 0, 0, 0}, {1, 2, 1, 0, 0}, {1, 3, 3, 1, 0}, {1, 4, 6, 4, 1}};

/* binom(n, k) (-c)^(n-k) */
static MC_NOINLINE int64_t bterm(uint8_t n, uint8_t k, int16_t c)
{
    int64_t r = (int64_t)QAHRS_PGM_READ_U8(&binom_t[n][k]);
    while (n-- > k) {
        r *= -(int64_t)c;
    }
    return r;
}

/* Exact sum of (x-cx)^a (y-cy)^b (z-cz)^c over the accepted samples (binomial re-centring). */
MC_NOINLINE static int64_t centred_sum(const qahrs_magcal_t *mc, const int16_t cen[3], uint8_t a,
                                       uint8_t b, uint8_t c)
{
    int64_t acc = 0;
    uint8_t i, j, l;
    for (i = 0; i <= a; i++) {
        int64_t ci = bterm(a, i, cen[0]);
        for (j = 0; j <= b; j++) {
            int64_t cj = ci * bterm(b, j, cen[1]);
            for (l = 0; l <= c; l++) {
                acc += cj * bterm(c, l, cen[2]) * raw_sum(mc, i, j, l);
            }
        }
    }
    return acc;
}

/* ---------------------------------------------------------------- software floating point */

/*
 * The one-off solve runs in single-precision float (avr-libc on AVR; issue 7 allows float for
 * it, not for the sample path): the 64-bit fixed-point solve it replaces was ~16 KB of inline
 * 64-bit code on 8-bit targets, this one is about a third of that and twice as fast. The float
 * part is isolated here: the streamed sums are exact integers, re-centred exactly in int64, and
 * only then converted; every result leaves through f_to() (saturated, never NaN).
 * Bit-exact with the host: only +, -, *, / (IEEE round-to-nearest in avr-libc and on SSE hosts),
 * exact int -> float conversions, frexpf/ldexpf, and an integer square root (f_sqrt) are used;
 * no libm function that rounds. Hosts must evaluate float in float (FLT_EVAL_METHOD 0, not x87)
 * without fused multiply-add (contraction is switched off below); test_magcal_avr checks it.
 */
typedef float mf;

static MC_NOINLINE mf f_i64(int64_t v)
{
    return (float)v;
}
#define f_i(v) ((float)(int32_t)(v))
#define f_mul(a, b) ((a) * (b))
#define f_add(a, b) ((a) + (b))
#define f_sub(a, b) ((a) - (b))
/* a / b; b = 0 gives +-1e30 (or 0 for 0 / 0): never NaN */
static MC_NOINLINE mf f_div(mf a, mf b)
{
    if (b == 0.0f) {
        return a == 0.0f ? 0.0f : a < 0.0f ? -1e30f : 1e30f;
    }
    return a / b;
}
#define f_neg(a) (-(a))
#define f_lt(a, b) ((a) < (b))
static MC_NOINLINE mf f_abs(mf a) { return a < 0.0f ? -a : a; }
static MC_NOINLINE mf f_ldexp(mf a, int8_t k) { return ldexpf(a, k); }
static MC_NOINLINE mf f_sqrt(mf a)
{
    int e;
    uint32_t m;
    if (a <= 0.0f) {
        return 0.0f;
    }
    m = (uint32_t)ldexpf(frexpf(a, &e), 24); /* [2^23, 2^24) */
    if (e & 1) {
        m <<= 1;
        e--;
    }
    return ldexpf((float)isqrt64((uint64_t)m << 24), e / 2 - 24);
}
static MC_NOINLINE int32_t f_to(mf a, int8_t q)
{
    float x = ldexpf(a, q);
    if (!(x < 2147483520.0f)) {
        return INT32_MAX; /* also NaN */
    }
    if (x <= -2147483520.0f) {
        return -INT32_MAX;
    }
    return (int32_t)(x < 0.0f ? x - 0.5f : x + 0.5f);
}

/* a . b over 3 entries, b with a stride */
static MC_NOINLINE mf f_dot3(const mf *a, const mf *b, uint8_t stride)
{
    mf acc = f_mul(a[0], b[0]);
    acc = f_add(acc, f_mul(a[1], b[stride]));
    return f_add(acc, f_mul(a[2], b[2u * stride]));
}

/* ---------------------------------------------------------------- noise correction */

/* Probabilists' Hermite coefficients: H_a(x) = sum_p hc[a][p] s^p x^(a-2p). */
static const int8_t hermite_t[5][3] QAHRS_PROGMEM = {
    {1, 0, 0}, {1, 0, 0}, {1, -1, 0}, {1, -3, 0}, {1, -6, 3}};

static int8_t hermite(uint8_t a, uint8_t p)
{
    return (int8_t)QAHRS_PGM_READ_U8(&hermite_t[a][p]);
}

/*
 * Noise part of the noise-corrected moment: the average of H_a(x) H_b(y) H_c(z) (an unbiased
 * estimate of the noise-free moment for Gaussian noise of variance s per axis: adjusted least
 * squares) is the raw moment plus this sum of the Hermite terms with at least one factor s.
 * It reads moments of lower degree from mu: raw ones (lower_corrected = 0), or corrected ones
 * (lower_corrected = 1; the raw degree-2 values are then rebuilt).
 */
static MC_NOINLINE mf noise_terms(const mf *mu, const mf s[3], uint8_t a, uint8_t b, uint8_t c,
                                  uint8_t lower_corrected)
{
    mf acc = 0.0f;
    uint8_t px, py, pz;
    for (px = 0; 2u * px <= a; px++) {
        for (py = 0; 2u * py <= b; py++) {
            for (pz = 0; 2u * pz <= c; pz++) {
                int8_t coef =
                    (int8_t)(hermite(a, px) * hermite(b, py) * hermite(c, pz)); /* |coef| <= 9 */
                uint8_t la = (uint8_t)(a - 2u * px), lb = (uint8_t)(b - 2u * py);
                uint8_t lc = (uint8_t)(c - 2u * pz);
                mf m, term;
                if (coef == 0 || px + py + pz == 0) {
                    continue;
                }
                m = mu[mono_idx(la, lb, lc)];
                if (lower_corrected && la + lb + lc == 2u) {
                    m = f_sub(m, noise_terms(mu, s, la, lb, lc, 0u));
                }
                /* one noise factor (axis of the first nonzero p), or two (degree 4, remainder
                 * of degree 0: then m = 1 and the second factor is the axis of the last p) */
                term = f_mul(s[px ? 0 : py ? 1 : 2], m);
                if (px + py + pz == 2) {
                    term = f_mul(s[pz ? 2 : py ? 1 : 0], f_mul(s[px ? 0 : py ? 1 : 2], m));
                }
                acc = f_add(acc, f_mul(f_i(coef), term));
            }
        }
    }
    return acc;
}

static uint8_t lidx(uint8_t i, uint8_t j)
{
    return (uint8_t)((i * (i + 1u)) / 2u + j);
}

/* ---------------------------------------------------------------- 3x3 symmetric eigen */

/* (x, y) <- (c x - s y, s x + c y) */
static MC_NOINLINE void rot2(mf *x, mf *y, mf c, mf s)
{
    mf a = *x, b = *y;
    *x = f_sub(f_mul(c, a), f_mul(s, b));
    *y = f_add(f_mul(s, a), f_mul(c, b));
}

/* Cyclic Jacobi: m (symmetric) becomes diagonal (off-diagonal below 2^-40 of the diagonal), v its
 * eigenvectors (columns). */
static MC_NOINLINE void jacobi3(mf m[3][3], mf v[3][3])
{
    uint8_t sweep, r, i;
    for (i = 0; i < 9u; i++) {
        v[i / 3u][i % 3u] = f_i(i % 4u == 0u);
    }
    for (sweep = 0; sweep < 8u; sweep++) {
        uint8_t changed = 0u;
        for (r = 0; r < 3u; r++) {
            uint8_t p = (uint8_t)(r >> 1), q = (uint8_t)(r == 0u ? 1u : 2u);
            uint8_t o = (uint8_t)(3u - p - q);
            mf apq = m[p][q];
            mf alpha, beta, t, c, s, tapq;
            if (f_lt(f_ldexp(f_abs(apq), 40), f_add(f_abs(m[p][p]), f_abs(m[q][q])))) {
                continue;
            }
            changed = 1u;
            alpha = f_sub(m[q][q], m[p][p]);
            beta = f_ldexp(apq, 1);
            t = f_div(alpha >= 0 ? beta : f_neg(beta),
                      f_add(f_abs(alpha), f_sqrt(f_add(f_mul(alpha, alpha), f_mul(beta, beta)))));
            c = f_div(1.0f, f_sqrt(f_add(1.0f, f_mul(t, t))));
            s = f_mul(t, c);
            tapq = f_mul(t, apq);
            m[p][p] = f_sub(m[p][p], tapq);
            m[q][q] = f_add(m[q][q], tapq);
            m[p][q] = m[q][p] = 0.0f;
            rot2(&m[o][p], &m[o][q], c, s);
            m[p][o] = m[o][p];
            m[q][o] = m[o][q];
            for (i = 0; i < 3u; i++) {
                rot2(&v[i][p], &v[i][q], c, s);
            }
        }
        if (!changed) {
            break;
        }
    }
}

/* ---------------------------------------------------------------- solve */

typedef qahrs_magcal_geo_t mc_geo_t; /* what the stages of the solve pass on */

static uint8_t pack_idx(uint8_t i, uint8_t j)
{
    return mono_idx((uint8_t)(phi_e(i, 0) + phi_e(j, 0)), (uint8_t)(phi_e(i, 1) + phi_e(j, 1)),
                    (uint8_t)(phi_e(i, 2) + phi_e(j, 2)));
}

/* 1. centre, raw moments of v = u - mean, noise correction (adjusted least squares). */
static MC_NOINLINE int st_moments(const qahrs_magcal_t *mc, const qahrs_magcal_config_t *cfg,
                                  qahrs_magcal_work_t *w, mc_geo_t *g)
{
    int64_t r2 = 0;
    uint8_t i, aa, bb, cc;
    int8_t deg;
    mf nn = f_i(mc->n);
    for (i = 0; i < 3u; i++) {
        int32_t s = mc->s1[i];
        int32_t hn = (int32_t)(mc->n / 2u);
        g->cen[i] = (int16_t)(s >= 0 ? (s + hn) / (int32_t)mc->n : -((-s + hn) / (int32_t)mc->n));
    }
    for (i = 0; i < 3u; i++) {
        r2 += centred_sum(mc, g->cen, (uint8_t)(i == 0u ? 2u : 0u), (uint8_t)(i == 1u ? 2u : 0u),
                          (uint8_t)(i == 2u ? 2u : 0u));
    }
    if (r2 <= 0) {
        return QAHRS_ERR_DEGENERATE;
    }
    for (aa = 0; aa <= 4u; aa++) {
        for (bb = 0; (uint8_t)(aa + bb) <= 4u; bb++) {
            for (cc = 0; (uint8_t)(aa + bb + cc) <= 4u; cc++) {
                w->mu[mono_idx(aa, bb, cc)] = f_div(f_i64(centred_sum(mc, g->cen, aa, bb, cc)), nn);
            }
        }
    }
    /* noise variance per axis in u^2: sigma^2 / (16 lsb)^2 + 1/12 (the reduction step) */
    for (i = 0; i < 3u; i++) {
        g->s_v[i] = f_add(f_div(f_i64((int64_t)cfg->noise_ugauss[i] * cfg->noise_ugauss[i]),
                                f_i64((int64_t)cfg->lsb_ugauss * cfg->lsb_ugauss * 256)),
                          f_div(1.0f, 12.0f));
    }
    /* in place, top degree first: a corrected moment reads raw moments of lower degree only */
    for (deg = 4; deg >= 2; deg--) {
        for (aa = 0; aa <= (uint8_t)deg; aa++) {
            for (bb = 0; (uint8_t)(aa + bb) <= (uint8_t)deg; bb++) {
                cc = (uint8_t)(deg - aa - bb);
                i = mono_idx(aa, bb, cc);
                w->mu[i] = f_add(w->mu[i], noise_terms(w->mu, g->s_v, aa, bb, cc, 0u));
            }
        }
    }
    return QAHRS_OK;
}

/* 2. Cholesky factor of the 10x10 moment matrix; the last pivot is the residual. */
static MC_NOINLINE int st_factor(qahrs_magcal_work_t *w, mf *e2corr)
{
    uint8_t i, j, m;
    for (j = 0; j < 10u; j++) {
        for (i = j; i < 10u; i++) {
            mf acc = w->mu[pack_idx(i, j)];
            for (m = 0; m < j; m++) {
                acc = f_sub(acc, f_mul(w->l[lidx(i, m)], w->l[lidx(j, m)]));
            }
            if (i == j) {
                if (j < 9u) {
                    /* pivot^2 below 2^-26 of the diagonal moment (or the diagonal <= 0): the
                     * samples do not span the quadric (planar, collinear or identical data). */
                    if (f_lt(f_ldexp(acc, 26), w->mu[pack_idx(j, j)]) || acc <= 0) {
                        return QAHRS_ERR_DEGENERATE;
                    }
                    w->l[lidx(j, j)] = f_sqrt(acc);
                } else {
                    *e2corr = acc; /* noise-corrected mean squared algebraic residual */
                }
            } else {
                w->l[lidx(i, j)] = f_div(acc, w->l[lidx(j, j)]);
            }
        }
    }
    return QAHRS_OK;
}

/* 3. quadric with the constant fixed to 1: back substitution in L^T theta = (0, .., l99). */
static MC_NOINLINE void st_quadric(qahrs_magcal_work_t *w)
{
    uint8_t i, j;
    w->theta[9] = 1.0f;
    for (i = 9u; i-- > 0u;) {
        mf acc = 0.0f;
        for (j = (uint8_t)(i + 1u); j < 10u; j++) {
            acc = f_add(acc, f_mul(w->l[lidx(j, i)], w->theta[j]));
        }
        w->theta[i] = f_neg(f_div(acc, w->l[lidx(i, i)]));
    }
}

/* 4. measured residual = corrected residual + noise part (raw minus corrected moments). */
static MC_NOINLINE void st_residual(const qahrs_magcal_work_t *w, mc_geo_t *g)
{
    uint8_t i, j;
    for (i = 0; i < 10u; i++) {
        for (j = 0; j < 10u; j++) {
            mf dmu = noise_terms(w->mu, g->s_v, (uint8_t)(phi_e(i, 0) + phi_e(j, 0)),
                                 (uint8_t)(phi_e(i, 1) + phi_e(j, 1)),
                                 (uint8_t)(phi_e(i, 2) + phi_e(j, 2)), 1u); /* corrected - raw */
            g->e2 = f_sub(g->e2, f_mul(f_mul(dmu, w->theta[j]), w->theta[i]));
        }
    }
    if (g->e2 < 0) {
        g->e2 = 0.0f;
    }
}

/* 5. centre, shape, eigen-decomposition. */
static const uint8_t adj_t[6][5] QAHRS_PROGMEM = {
    /* target, a*b - c*d over the row-major A */
    {0, 4, 8, 5, 5}, {1, 2, 5, 1, 8}, {2, 1, 5, 2, 4},
    {4, 0, 8, 2, 2}, {5, 1, 2, 0, 5}, {8, 0, 4, 1, 1}};

static mf adj_rd(const mc_geo_t *g, uint8_t m, uint8_t k)
{
    return g->a[QAHRS_PGM_READ_U8(&adj_t[m][k])];
}

static MC_NOINLINE int st_geometry(const qahrs_magcal_work_t *w, mc_geo_t *g)
{
    uint8_t i, m;
    mf kk;
    for (m = 0; m < 6u; m++) {
        uint8_t p, q;
        mono_axes(m, &p, &q);
        g->a[p * 3u + q] = g->a[q * 3u + p] = (p == q) ? w->theta[m] : f_ldexp(w->theta[m], -1);
    }
    for (m = 0; m < 6u; m++) {
        uint8_t tg = QAHRS_PGM_READ_U8(&adj_t[m][0]);
        g->adj[tg] = g->adj[(tg % 3u) * 3u + tg / 3u] =
            f_sub(f_mul(adj_rd(g, m, 1), adj_rd(g, m, 2)), f_mul(adj_rd(g, m, 3), adj_rd(g, m, 4)));
    }
    g->det = f_dot3(g->a, g->adj, 3u);
    if (g->det == 0) {
        return QAHRS_ERR_MAGCAL_COVERAGE;
    }
    for (i = 0; i < 3u; i++) { /* h = -A^-1 b / 2 */
        g->h[i] = f_neg(f_div(f_dot3(&g->adj[i * 3u], &w->theta[6], 1u), f_ldexp(g->det, 1)));
    }
    kk = -1.0f; /* k = h'Ah - c */
    for (i = 0; i < 3u; i++) {
        kk = f_add(kk, f_mul(f_dot3(&g->a[i * 3u], g->h, 1u), g->h[i]));
    }
    g->kk = kk;
    for (i = 0; i < 9u; i++) {
        g->mm[i / 3u][i % 3u] = f_div(g->a[i], kk);
    }
    jacobi3(g->mm, g->v);
    for (i = 0; i < 3u; i++) {
        if (g->mm[i][i] <= 0) {
            return QAHRS_ERR_MAGCAL_COVERAGE; /* not an ellipsoid */
        }
    }
    return QAHRS_OK;
}

/* 6. shape: axis ratio, det-1 square root S, radius */
static MC_NOINLINE void st_shape(mc_geo_t *g, qahrs_magcal_result_t *res)
{
    mf lam_min, lam_max, prod, gi[3];
    uint8_t i, m;
    lam_min = lam_max = prod = g->mm[0][0];
    for (i = 1; i < 3u; i++) {
        if (f_lt(g->mm[i][i], lam_min)) {
            lam_min = g->mm[i][i];
        }
        if (f_lt(lam_max, g->mm[i][i])) {
            lam_max = g->mm[i][i];
        }
        prod = f_mul(prod, g->mm[i][i]);
    }
    res->axis_ratio = f_to(f_sqrt(f_div(lam_max, lam_min)), 16);
    /* cube root of det M by Newton from above */
    g->cb = lam_max;
    for (i = 0; i < 80u; i++) {
        mf nx = f_div(f_add(f_ldexp(g->cb, 1), f_div(prod, f_mul(g->cb, g->cb))), 3.0f);
        if (!f_lt(nx, g->cb)) {
            break;
        }
        g->cb = nx;
    }
    for (i = 0; i < 3u; i++) {
        gi[i] = f_sqrt(f_div(g->mm[i][i], g->cb));
    }
    for (i = 0; i < 9u; i++) {
        mf acc = 0.0f;
        for (m = 0; m < 3u; m++) {
            acc = f_add(acc, f_mul(f_mul(g->v[i / 3u][m], gi[m]), g->v[i % 3u][m]));
        }
        res->s[i / 3u][i % 3u] = f_to(acc, 30);
    }
    g->rw = f_div(1.0f, f_sqrt(g->cb)); /* radius, u units */
}

/* 7. field, offset in counts, residual and noise in mgauss */
static MC_NOINLINE void st_scale(const qahrs_magcal_t *mc, const qahrs_magcal_config_t *cfg,
                                 mc_geo_t *g, qahrs_magcal_result_t *res)
{
    uint8_t i;
    mf nsum = 0.0f;
    mf lsb = f_div(f_i(cfg->lsb_ugauss), 1000.0f); /* mgauss per count */
    mf fld = f_mul(f_ldexp(g->rw, 4), lsb);             /* mgauss */
    res->field_gauss = f_to(f_div(fld, 1000.0f), 16);
    for (i = 0; i < 3u; i++) {
        res->h[i] = f_to(f_add(f_i((int32_t)mc->r0[i] + 16 * (int32_t)g->cen[i]),
                               f_ldexp(g->h[i], 4)),
                         16);
        nsum = f_add(nsum, f_i64((int64_t)cfg->noise_ugauss[i] * cfg->noise_ugauss[i]));
    }
    g->se = f_sqrt(g->e2); /* RMS algebraic residual */
    /* radial RMS / R = se / (2 |k|) */
    res->rms_mgauss = f_to(f_div(f_mul(fld, g->se), f_ldexp(f_abs(g->kk), 1)), 16);
    /* (16 lsb)^2 / 12 per axis */
    nsum = f_add(f_div(nsum, 3.0f), f_i64((int64_t)cfg->lsb_ugauss * cfg->lsb_ugauss * 64 / 3));
    res->noise_mgauss = f_to(f_div(f_sqrt(nsum), 1000.0f), 16);
}

/*
 * 8. Predicted uncertainty: cov(theta) = e2/n * (L L^T)^-1 over the 9 free parameters, propagated
 * linearly to the centre and to the shape matrix, in a frame (p1, p2, c) where c points from the
 * ellipsoid centre to the mean of the samples. With partial coverage (a cap of directions, as in
 * a by-hand session) the offset along c and the scale along c are the poorly determined ones, and
 * they matter least for heading (c is close to the field direction in the attitudes that were
 * covered). The gate uses the across-c figures; the along-c ones are reported.
 *
 * Both are sigmas of a linear function gv . theta: the soft-iron entry pa' A pb has gradient
 * (pa_p pb_q + pa_q pb_p) / 2 over the quadratic parameters (p, q the axes of the monomial) and
 * 0 over the linear ones; the centre along f, f' h with h = -A^-1 b / 2, has (up to the sign)
 * the same form with pa = A^-1 f, pb = h, plus pa_p / 2 over the linear parameters.
 */
static const uint8_t soft_t[6][2] QAHRS_PROGMEM = {{0, 0}, {1, 1}, {0, 1}, {0, 2}, {1, 2}, {2, 2}};

/* sigma of gv . theta per unit of sqrt(e2 / n): |L^-1 gv| (forward substitution, 9x9 block) */
static MC_NOINLINE mf unc_sigma(qahrs_magcal_work_t *w, const mf *pa, const mf *pb, uint8_t lin)
{
    mf *z = w->unc.z;
    mf n2 = 0.0f;
    uint8_t i, j, p, q;
    for (i = 0; i < 9u; i++) {
        mf acc;
        mono_axes(i, &p, &q);
        if (i < 6u) {
            acc = f_ldexp(f_add(f_mul(pa[p], pb[q]), f_mul(pa[q], pb[p])), -1);
        } else {
            acc = lin ? f_ldexp(pa[p], -1) : 0.0f;
        }
        for (j = 0; j < i; j++) {
            acc = f_sub(acc, f_mul(w->l[lidx(i, j)], z[j]));
        }
        z[i] = f_div(acc, w->l[lidx(i, i)]);
        n2 = f_add(n2, f_mul(z[i], z[i]));
    }
    return f_sqrt(n2);
}

/* normalise a 3-vector in place (a zero vector stays zero) */
static MC_NOINLINE void unit3(mf v[3])
{
    mf len = f_sqrt(f_dot3(v, v, 1u));
    uint8_t i;
    if (len != 0) {
        for (i = 0; i < 3u; i++) {
            v[i] = f_div(v[i], len);
        }
    }
}

/* c = unit(a x b) */
static MC_NOINLINE void cross_unit(const mf a[3], const mf b[3], mf c[3])
{
    uint8_t i;
    for (i = 0; i < 3u; i++) {
        uint8_t j = (uint8_t)((i + 1u) % 3u), k = (uint8_t)((i + 2u) % 3u);
        c[i] = f_sub(f_mul(a[j], b[k]), f_mul(a[k], b[j]));
    }
    unit3(c);
}

static MC_NOINLINE void st_uncertainty(const qahrs_magcal_t *mc, qahrs_magcal_work_t *w,
                                       qahrs_magcal_result_t *res)
{
    mc_geo_t *g = &w->geo;
    mf(*fr)[3] = w->unc.fr; /* rows p1, p2, c */
    mf *q = w->unc.q;
    mf sig[2][2] = {{0, 0}, {0, 0}}; /* [hard|soft][max across, along] */
    mf den[2];
    fix16_t *out[2][2];
    uint8_t i, j, kmin = 0;
    /* c = -h / |h|; a frame of any orientation when |h| < R / 64 (the mean is the centre) */
    for (i = 0; i < 3u; i++) {
        fr[2][i] = f_lt(f_dot3(g->h, g->h, 1u), f_ldexp(f_mul(g->rw, g->rw), -12))
                       ? f_i(i == 2u)
                       : f_neg(g->h[i]);
        fr[0][i] = 0.0f;
    }
    unit3(fr[2]);
    for (i = 1; i < 3u; i++) {
        if (f_lt(f_abs(fr[2][i]), f_abs(fr[2][kmin]))) {
            kmin = i;
        }
    }
    fr[1][0] = fr[1][1] = fr[1][2] = 0.0f;
    fr[1][kmin] = 1.0f;
    cross_unit(fr[1], fr[2], fr[0]);
    cross_unit(fr[2], fr[0], fr[1]);
    for (j = 0; j < 9u; j++) {
        mf s;
        uint8_t soft = (uint8_t)(j >= 3u), last = (uint8_t)(j == 2u || j == 8u);
        if (!soft) { /* centre along fr[j]: pa = A^-1 fr[j] */
            for (i = 0; i < 3u; i++) {
                q[i] = f_div(f_dot3(&g->adj[i * 3u], fr[j], 1u), g->det);
            }
            s = unc_sigma(w, q, g->h, 1u);
        } else {
            s = unc_sigma(w, fr[QAHRS_PGM_READ_U8(&soft_t[j - 3u][0])],
                          fr[QAHRS_PGM_READ_U8(&soft_t[j - 3u][1])], 0u);
        }
        if (last) {
            sig[soft][1] = s;
        } else if (f_lt(sig[soft][0], s)) {
            sig[soft][0] = s;
        }
    }
    /* pct = 100 se sig / (sqrt(n) R) [hard], 100 se sig / (sqrt(n) 2 lam_A) [soft], lam_A = |k| cb
     * the geometric-mean eigenvalue of A */
    den[0] = f_mul(f_sqrt(f_i(mc->n)), g->rw);
    den[1] = f_mul(f_sqrt(f_i(mc->n)), f_ldexp(f_mul(f_abs(g->kk), g->cb), 1));
    out[0][0] = &res->hard_unc_pct;
    out[0][1] = &res->hard_unc_axial_pct;
    out[1][0] = &res->soft_unc_pct;
    out[1][1] = &res->soft_unc_axial_pct;
    for (i = 0; i < 2u; i++) {
        for (j = 0; j < 2u; j++) {
            *out[i][j] = f_to(f_div(f_mul(f_mul(g->se, sig[i][j]), 100.0f), den[i]), 16);
        }
    }
}

int qahrs_magcal_solve(const qahrs_magcal_t *mc, const qahrs_magcal_config_t *cfg,
                       qahrs_magcal_work_t *w, qahrs_magcal_result_t *res)
{
    mc_geo_t *g;
    int rc;

    if (mc == 0 || cfg == 0 || w == 0 || res == 0 || cfg->lsb_ugauss == 0u) {
        return QAHRS_ERR_INVAL;
    }
    {
        uint8_t *p = (uint8_t *)res;
        uint8_t *pg = (uint8_t *)&w->geo;
        uint16_t z;
        for (z = 0; z < sizeof(*res); z++) {
            p[z] = 0u;
        }
        for (z = 0; z < sizeof(w->geo); z++) {
            pg[z] = 0u;
        }
    }
    g = &w->geo;
    res->n = mc->n;
    if (mc->pending) {
        return QAHRS_ERR_STATE; /* qahrs_magcal_finish() first */
    }
    if (mc->n < QAHRS_MAGCAL_MIN_SAMPLES) {
        return QAHRS_ERR_DEGENERATE;
    }
    rc = st_moments(mc, cfg, w, g);
    if (rc == QAHRS_OK) {
        rc = st_factor(w, &g->e2);
    }
    if (rc != QAHRS_OK) {
        return rc;
    }
    st_quadric(w);
    st_residual(w, g);
    rc = st_geometry(w, g);
    if (rc != QAHRS_OK) {
        return rc;
    }
    st_shape(g, res);
    st_scale(mc, cfg, g, res);
    st_uncertainty(mc, w, res);
    /* 9. gate */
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
