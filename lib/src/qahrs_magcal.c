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

static uint8_t phi_deg(uint8_t i)
{
    return (uint8_t)(phi_e(i, 0) + phi_e(i, 1) + phi_e(i, 2));
}

static uint64_t abs64(int64_t v)
{
    return v < 0 ? (uint64_t)0 - (uint64_t)v : (uint64_t)v;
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

#define SAT64 ((int64_t)1 << 62)

/*
 * round(num * 2^q / den). The quotient is formed with the numerator normalised up to 62 bits and
 * the denominator shifted down only as far as needed, so the relative error stays below 2^-22
 * (2^-31 in all calls whose result is small). den == 0 saturates.
 */
MC_NOINLINE static int64_t div_q(int64_t num, int64_t den, int8_t q)
{
    uint64_t n = abs64(num);
    uint64_t d = abs64(den);
    uint8_t neg = (uint8_t)((num < 0) != (den < 0));
    uint64_t r;
    /* byte steps first (same result as the bit loops, fewer 64-bit shifts) */
    while (q >= 8 && n < ((uint64_t)1 << 54)) {
        n <<= 8;
        q = (int8_t)(q - 8);
    }
    while (q > 0 && n < ((uint64_t)1 << 62)) {
        n <<= 1;
        q--;
    }
    while (q >= 8) {
        d >>= 8;
        q = (int8_t)(q - 8);
    }
    while (q > 0) {
        d >>= 1;
        q--;
    }
    while (q <= -8 && d < ((uint64_t)1 << 54)) {
        d <<= 8;
        q = (int8_t)(q + 8);
    }
    while (q < 0) {
        if (d < ((uint64_t)1 << 62)) {
            d <<= 1;
        } else {
            n >>= 1;
        }
        q++;
    }
    if (d == 0u) {
        return neg ? -SAT64 : SAT64;
    }
    r = (n + (d >> 1)) / d;
    if (r > (uint64_t)SAT64) {
        r = (uint64_t)SAT64;
    }
    return neg ? -(int64_t)r : (int64_t)r;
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

/* (int64) a * b, out of line (a 64-bit product inline costs ~60 bytes per use on 8-bit targets) */
static MC_NOINLINE int64_t m64(int32_t a, int32_t b)
{
    return (int64_t)a * b;
}

/* sat32(round((a b + c d) / 2^s)) */
static MC_NOINLINE int32_t dot2sh(int32_t a, int32_t b, int32_t c, int32_t d, uint8_t s)
{
    return sat32(rshr(m64(a, b) + m64(c, d), s));
}

/* sum_i a[i] b[i * stride], i < 3, exact */
static MC_NOINLINE int64_t dot3(const int32_t *a, const int32_t *b, uint8_t stride)
{
    return m64(a[0], b[0]) + m64(a[1], b[stride]) + m64(a[2], b[2u * stride]);
}

/* sat32(round(sum_i a[i] b[i * stride] / 2^s)), i < 3 */
static MC_NOINLINE int32_t dot3sh(const int32_t *a, const int32_t *b, uint8_t stride, uint8_t s)
{
    return sat32(rshr(dot3(a, b, stride), s));
}

/* sat32(round(a * b / 2^s)) */
static MC_NOINLINE int32_t mulsh(int32_t a, int32_t b, uint8_t s)
{
    return sat32(rshr(m64(a, b), s));
}

/* sat32(div_q(num, den, q)) */
static MC_NOINLINE int32_t dq32(int64_t num, int64_t den, int8_t q)
{
    return sat32(div_q(num, den, q));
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

/* ---------------------------------------------------------------- moments */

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

static int64_t binom(uint8_t n, uint8_t k)
{
    return (int64_t)QAHRS_PGM_READ_U8(&binom_t[n][k]);
}

static int64_t ipow(int64_t b, uint8_t e)
{
    int64_t r = 1;
    while (e--) {
        r *= b;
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
        int64_t ci = binom(a, i) * ipow(-(int64_t)cen[0], (uint8_t)(a - i));
        for (j = 0; j <= b; j++) {
            int64_t cj = ci * binom(b, j) * ipow(-(int64_t)cen[1], (uint8_t)(b - j));
            for (l = 0; l <= c; l++) {
                int64_t cl = cj * binom(c, l) * ipow(-(int64_t)cen[2], (uint8_t)(c - l));
                acc += cl * raw_sum(mc, i, j, l);
            }
        }
    }
    return acc;
}

/* mu = S / (n * 2^(k*deg)) in Q56; requires 56 - k*deg in [4, 50] for deg >= 1. */
MC_NOINLINE static int64_t to_q56(int64_t s, uint16_t n, uint8_t shift_bits)
{
    uint8_t sh = (uint8_t)(56u - shift_bits);
    int64_t q = s / (int64_t)n;
    int64_t r = s % (int64_t)n;
    int64_t lim = ((int64_t)1 << 61) >> sh;
    if (q >= lim || q <= -lim) {
        return q > 0 ? SAT64 : -SAT64; /* pathological spread: rejected later */
    }
    return q * ((int64_t)1 << sh) + (r * ((int64_t)1 << sh)) / (int64_t)n;
}

MC_NOINLINE static int64_t mu_raw(const qahrs_magcal_t *mc, const int16_t cen[3], uint8_t k,
                                  uint8_t a, uint8_t b, uint8_t c)
{
    uint8_t d = (uint8_t)(a + b + c);
    if (d == 0u) {
        return (int64_t)1 << 56;
    }
    return to_q56(centred_sum(mc, cen, a, b, c), mc->n, (uint8_t)(k * d));
}

/* Probabilists' Hermite coefficients: H_a(x) = sum_p hc[a][p] s^p x^(a-2p). */
static const int8_t hermite_t[5][3] QAHRS_PROGMEM = {
    {1, 0, 0}, {1, 0, 0}, {1, -1, 0}, {1, -3, 0}, {1, -6, 3}};

static int64_t hermite(uint8_t a, uint8_t p)
{
    return (int64_t)(int8_t)QAHRS_PGM_READ_U8(&hermite_t[a][p]);
}

/*
 * Noise part of the noise-corrected moment: the average of H_a(x) H_b(y) H_c(z) (an unbiased
 * estimate of the noise-free moment for Gaussian noise of variance s per axis: adjusted least
 * squares) is the raw moment plus this sum of the Hermite terms with at least one factor s.
 * It reads moments of lower degree from mu: raw ones (lower_corrected = 0), or corrected ones
 * (lower_corrected = 1; the raw degree-2 values are then rebuilt exactly).
 */
static MC_NOINLINE int64_t noise_terms(const int64_t *mu, const int64_t s[3], uint8_t a, uint8_t b,
                                       uint8_t c, uint8_t lower_corrected)
{
    int64_t acc = 0;
    uint8_t px, py, pz;
    for (px = 0; 2u * px <= a; px++) {
        for (py = 0; 2u * py <= b; py++) {
            for (pz = 0; 2u * pz <= c; pz++) {
                int64_t coef = hermite(a, px) * hermite(b, py) * hermite(c, pz);
                uint8_t p = (uint8_t)(px + py + pz);
                uint8_t la = (uint8_t)(a - 2u * px), lb = (uint8_t)(b - 2u * py);
                uint8_t lc = (uint8_t)(c - 2u * pz);
                int64_t m, term;
                if (coef == 0 || p == 0u) {
                    continue;
                }
                m = mu[mono_idx(la, lb, lc)];
                if (lower_corrected && la + lb + lc == 2u) {
                    m -= noise_terms(mu, s, la, lb, lc, 0u);
                }
                {
                    /* the axes of the p noise factors (p = 1, or 2 only at degree 4 with a
                     * degree-0 remainder, m = 1) */
                    uint8_t ax[2] = {0u, 0u}, na = 0u, e;
                    const uint8_t pa[3] = {px, py, pz};
                    uint8_t k;
                    for (k = 0; k < 3u; k++) {
                        for (e = 0; e < pa[k]; e++) {
                            ax[na++ & 1u] = k;
                        }
                    }
                    term = (p == 1u) ? ((s[ax[0]] >> 16) * (m >> 24)) >> 16
                                     : ((s[ax[0]] >> 16) * (s[ax[1]] >> 16)) >> 24;
                }
                acc += coef * term;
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

/* (x, y) <- (c x - s y, s x + c y), c and s in Q30 */
static MC_NOINLINE void rot2(int32_t *x, int32_t *y, int32_t c, int32_t s)
{
    int32_t a = *x, b = *y;
    *x = dot2sh(c, a, -s, b, 30);
    *y = dot2sh(s, a, c, b, 30);
}

/* Cyclic Jacobi: m (Q24, symmetric, |m| < 2^29) becomes diagonal, v (Q30) its eigenvectors. */
static MC_NOINLINE void jacobi3(int32_t m[3][3], int32_t v[3][3])
{
    uint8_t sweep, r, i;
    for (i = 0; i < 9u; i++) {
        v[i / 3u][i % 3u] = (i % 4u == 0u) ? QAHRS_Q30_ONE : 0;
    }
    for (sweep = 0; sweep < 8u; sweep++) {
        uint8_t changed = 0u;
        for (r = 0; r < 3u; r++) {
            uint8_t p = (uint8_t)(r >> 1), q = (uint8_t)(r == 0u ? 1u : 2u);
            uint8_t o = (uint8_t)(3u - p - q);
            int32_t apq = m[p][q];
            int64_t alpha, beta;
            int32_t t, c, s, tapq;
            if (apq == 0) {
                continue;
            }
            changed = 1u;
            alpha = (int64_t)m[q][q] - m[p][p];
            beta = 2 * (int64_t)apq;
            t = dq32(alpha >= 0 ? beta : -beta,
                     (int64_t)abs64(alpha) +
                         (int64_t)isqrt64((uint64_t)(alpha * alpha) + (uint64_t)(beta * beta)),
                     30);
            c = dq32((int64_t)1 << 30, (int64_t)isqrt64(((uint64_t)1 << 60) + (uint64_t)m64(t, t)),
                     30);
            s = mulsh(t, c, 30);
            tapq = mulsh(t, apq, 30);
            m[p][p] -= tapq;
            m[q][q] += tapq;
            m[p][q] = m[q][p] = 0;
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

static int64_t pack_mu(const qahrs_magcal_work_t *w, uint8_t i, uint8_t j)
{
    return w
        ->mu[mono_idx((uint8_t)(phi_e(i, 0) + phi_e(j, 0)), (uint8_t)(phi_e(i, 1) + phi_e(j, 1)),
                      (uint8_t)(phi_e(i, 2) + phi_e(j, 2)))];
}

/* 1. centre, scale, raw moments (Q56), noise correction (adjusted least squares). */
static MC_NOINLINE int st_moments(const qahrs_magcal_t *mc, const qahrs_magcal_config_t *cfg,
                                  qahrs_magcal_work_t *w, mc_geo_t *g)
{
    int64_t r2 = 0;
    int64_t *s_v = g->s_v;
    uint8_t i, aa, bb, cc;
    int8_t deg;
    for (i = 0; i < 3u; i++) {
        int32_t s = mc->s1[i];
        int32_t hn = (int32_t)(mc->n / 2u);
        g->cen[i] = (int16_t)(s >= 0 ? (s + hn) / (int32_t)mc->n : -((-s + hn) / (int32_t)mc->n));
    }
    for (i = 0; i < 3u; i++) {
        r2 += centred_sum(mc, g->cen, (uint8_t)(i == 0u ? 2u : 0u), (uint8_t)(i == 1u ? 2u : 0u),
                          (uint8_t)(i == 2u ? 2u : 0u));
    }
    r2 /= (int64_t)mc->n;
    if (r2 <= 0) {
        return QAHRS_ERR_DEGENERATE;
    }
    g->k = 6u;
    while (((int64_t)1 << (2u * g->k)) < 16 * r2) {
        g->k++;
    }
    for (aa = 0; aa <= 4u; aa++) {
        for (bb = 0; (uint8_t)(aa + bb) <= 4u; bb++) {
            for (cc = 0; (uint8_t)(aa + bb + cc) <= 4u; cc++) {
                w->mu[mono_idx(aa, bb, cc)] = mu_raw(mc, g->cen, g->k, aa, bb, cc);
            }
        }
    }
    {
        /* noise variance per axis in u^2, Q32: sigma^2 / 16^2 + 1/12 (reduction step) */
        uint64_t lsb2 = (uint64_t)cfg->lsb_ugauss * cfg->lsb_ugauss;
        for (i = 0; i < 3u; i++) {
            uint64_t n2 = (uint64_t)cfg->noise_ugauss[i] * cfg->noise_ugauss[i];
            int64_t su = (int64_t)((n2 << 24) / lsb2) + (int64_t)(((uint64_t)1 << 32) / 12u);
            s_v[i] = (2u * g->k <= 24u) ? su << (24u - 2u * g->k) : su >> (2u * g->k - 24u);
        }
    }
    /* in place, top degree first: a corrected moment reads raw moments of lower degree only */
    for (deg = 4; deg >= 2; deg--) {
        for (aa = 0; aa <= (uint8_t)deg; aa++) {
            for (bb = 0; (uint8_t)(aa + bb) <= (uint8_t)deg; bb++) {
                cc = (uint8_t)(deg - aa - bb);
                w->mu[mono_idx(aa, bb, cc)] += noise_terms(w->mu, g->s_v, aa, bb, cc, 0u);
            }
        }
    }
    return QAHRS_OK;
}

/* 2. equilibrate (unit diagonal) and Cholesky-factor the 10x10 moment matrix (Q30). */
static MC_NOINLINE int st_factor(qahrs_magcal_work_t *w, int64_t *e2corr)
{
    uint8_t i, j, m;
    for (i = 0; i < 10u; i++) {
        int64_t dd = pack_mu(w, i, i);
        if (dd <= 0) {
            return QAHRS_ERR_DEGENERATE;
        }
        w->d[i] = (int32_t)isqrt64((uint64_t)dd);
        if (w->d[i] == 0) {
            return QAHRS_ERR_DEGENERATE;
        }
    }
    for (j = 0; j < 10u; j++) {
        for (i = j; i < 10u; i++) {
            int64_t psi = div_q(pack_mu(w, i, j), m64(w->d[i], w->d[j]), 30);
            int64_t acc;
            if (psi > 2 * (int64_t)QAHRS_Q30_ONE || psi < -2 * (int64_t)QAHRS_Q30_ONE) {
                return QAHRS_ERR_DEGENERATE;
            }
            acc = psi * ((int64_t)1 << 30);
            for (m = 0; m < j; m++) {
                acc -= m64(w->l[lidx(i, m)], w->l[lidx(j, m)]);
            }
            if (i == j) {
                if (j < 9u) {
                    /* pivot^2 below 2^-26: the samples do not span the quadric (planar,
                     * collinear or identical data). */
                    if (acc < ((int64_t)1 << 34)) {
                        return QAHRS_ERR_DEGENERATE;
                    }
                    w->l[lidx(j, j)] = (int32_t)isqrt64((uint64_t)acc);
                } else {
                    w->l[lidx(j, j)] = 0; /* not needed: the constant is fixed */
                    *e2corr = acc;        /* noise-corrected algebraic residual, Q60 */
                }
            } else {
                w->l[lidx(i, j)] = dq32(acc, w->l[lidx(j, j)], 0);
            }
        }
    }
    return QAHRS_OK;
}

/* 3. quadric with the constant fixed to 1: back substitution in L^T theta = (0, .., l99). */
static MC_NOINLINE int st_quadric(qahrs_magcal_work_t *w)
{
    uint8_t i, j;
    w->theta[9] = (int32_t)1 << 24;
    for (i = 9u; i-- > 0u;) {
        int64_t acc = 0;
        int64_t t;
        for (j = (uint8_t)(i + 1u); j < 10u; j++) {
            acc += ((int64_t)w->l[lidx(j, i)] * w->theta[j]) >> 6; /* Q48 */
        }
        t = -div_q(acc, w->l[lidx(i, i)], 6);
        if (t >= ((int64_t)1 << 30) || t <= -((int64_t)1 << 30)) {
            return QAHRS_ERR_MAGCAL_COVERAGE;
        }
        w->theta[i] = (int32_t)t;
    }
    return QAHRS_OK;
}

/* 4. measured residual = corrected residual + noise part (raw minus corrected moments). */
static MC_NOINLINE void st_residual(const qahrs_magcal_work_t *w, mc_geo_t *g)
{
    uint8_t i, j;
    for (i = 0; i < 10u; i++) {
        int64_t ti = 0;
        for (j = 0; j < 10u; j++) {
            uint8_t ea = (uint8_t)(phi_e(i, 0) + phi_e(j, 0));
            uint8_t eb = (uint8_t)(phi_e(i, 1) + phi_e(j, 1));
            uint8_t ec = (uint8_t)(phi_e(i, 2) + phi_e(j, 2));
            int64_t dmu = -noise_terms(w->mu, g->s_v, ea, eb, ec, 1u);         /* raw - corrected */
            ti += (int64_t)dq32(dmu, m64(w->d[i], w->d[j]), 30) * w->theta[j]; /* Q54 */
        }
        g->e2 += rshr(ti, 24) * w->theta[i];
    }
    if (g->e2 < 0) {
        g->e2 = 0;
    }
}

/* 5. centre, shape, eigen-decomposition. */
static const uint8_t adj_t[6][5] QAHRS_PROGMEM = {
    /* target, a*b - c*d over the row-major A */
    {0, 4, 8, 5, 5}, {1, 2, 5, 1, 8}, {2, 1, 5, 2, 4},
    {4, 0, 8, 2, 2}, {5, 1, 2, 0, 5}, {8, 0, 4, 1, 1}};

static MC_NOINLINE int st_geometry(const qahrs_magcal_work_t *w, mc_geo_t *g)
{
    uint8_t i, m;
    int64_t kk = 0;
    for (i = 0; i < 10u; i++) {
        int64_t t = div_q(w->theta[i], (int64_t)w->d[i] << (2u * phi_deg(i)), 24);
        if (t >= ((int64_t)1 << 30) || t <= -((int64_t)1 << 30)) {
            return QAHRS_ERR_MAGCAL_COVERAGE;
        }
        g->tw[i] = (int32_t)t;
    }
    for (m = 0; m < 9u; m++) {
        /* |A| < 32, |b| < 256 (Q20), else far from a sphere: rotate more */
        if (abs32(g->tw[m]) >= ((int32_t)1 << (m < 6u ? 25 : 28))) {
            return QAHRS_ERR_MAGCAL_COVERAGE;
        }
    }
    for (m = 0; m < 6u; m++) {
        uint8_t p, q;
        mono_axes(m, &p, &q);
        g->a[p * 3u + q] = g->a[q * 3u + p] = (p == q) ? g->tw[m] : g->tw[m] / 2;
    }
    for (m = 0; m < 6u; m++) {
        uint8_t tg = QAHRS_PGM_READ_U8(&adj_t[m][0]);
        int64_t x =
            m64(g->a[QAHRS_PGM_READ_U8(&adj_t[m][1])], g->a[QAHRS_PGM_READ_U8(&adj_t[m][2])]) -
            m64(g->a[QAHRS_PGM_READ_U8(&adj_t[m][3])], g->a[QAHRS_PGM_READ_U8(&adj_t[m][4])]);
        g->adj[tg] = g->adj[(tg % 3u) * 3u + tg / 3u] = sat32(rshr(x, 20));
    }
    g->det = dot3(g->a, g->adj, 3u); /* Q40 */
    if (g->det == 0) {
        return QAHRS_ERR_MAGCAL_COVERAGE;
    }
    for (i = 0; i < 3u; i++) {
        int64_t num = dot3(&g->adj[i * 3u], &g->tw[6], 1u); /* Q40 */
        g->h[i] = dq32(-num, 2 * g->det, 20);               /* h = -A^-1 b / 2 */
        if (abs32(g->h[i]) >= ((int32_t)1 << 28)) {
            return QAHRS_ERR_MAGCAL_COVERAGE;
        }
    }
    for (i = 0; i < 3u; i++) {
        kk += rshr(dot3(&g->a[i * 3u], g->h, 1u), 20) * g->h[i];
    }
    kk = rshr(kk, 20) - ((int64_t)1 << 20); /* k = h'Ah - c */
    if (kk == 0 || kk >= ((int64_t)1 << 31) || kk <= -((int64_t)1 << 31)) {
        return QAHRS_ERR_MAGCAL_COVERAGE;
    }
    g->kk = (int32_t)kk;
    for (i = 0; i < 9u; i++) {
        int32_t t = dq32(g->a[i], kk, 24);
        if (abs32(t) >= ((int32_t)1 << 29)) {
            return QAHRS_ERR_MAGCAL_COVERAGE;
        }
        g->mm[i / 3u][i % 3u] = t;
    }
    jacobi3(g->mm, g->v);
    for (i = 0; i < 3u; i++) {
        if (g->mm[i][i] <= 0) {
            return QAHRS_ERR_MAGCAL_COVERAGE; /* not an ellipsoid */
        }
    }
    return QAHRS_OK;
}

/* Forward substitution L z = g over the leading 9x9 block; returns sum z^2 (Q40), g, z Q20. */
static MC_NOINLINE int64_t fwd_norm2(const int32_t *l, const int64_t gv[9], int64_t z[9])
{
    int64_t n2 = 0;
    uint8_t i, j;
    const int64_t zmax = (int64_t)1 << 29;
    for (i = 0; i < 9u; i++) {
        int64_t acc = gv[i];
        for (j = 0; j < i; j++) {
            acc -= rshr((int64_t)l[lidx(i, j)] * z[j], 30);
        }
        z[i] = div_q(acc, l[lidx(i, i)], 30);
        if (z[i] > zmax) {
            z[i] = zmax;
        } else if (z[i] < -zmax) {
            z[i] = -zmax;
        }
        n2 += z[i] * z[i];
    }
    return n2;
}

/* sigma (Q20) of gv . theta_w per unit of sqrt(e2 / n); gv over the 9 free parameters, Q20. */
static MC_NOINLINE int32_t unc_sigma(qahrs_magcal_work_t *w)
{
    uint8_t m;
    int64_t *gv = w->unc.gv;
    for (m = 0; m < 9u; m++) {
        gv[m] = div_q(gv[m], (int64_t)w->d[m] << (2u * phi_deg(m)), 28);
    }
    return (int32_t)isqrt64((uint64_t)fwd_norm2(w->l, gv, w->unc.z));
}

/* normalise a Q30 3-vector in place (a zero vector stays zero) */
static MC_NOINLINE void unit30(int32_t v[3])
{
    int32_t mx = 0, len;
    uint8_t i;
    for (i = 0; i < 3u; i++) {
        if (abs32(v[i]) > mx) {
            mx = abs32(v[i]);
        }
    }
    if (mx == 0) {
        return;
    }
    for (i = 0; i < 3u; i++) {
        v[i] = dq32(v[i], mx, 30); /* |v| <= 2^30 */
    }
    len = (int32_t)isqrt64((uint64_t)dot3(v, v, 1u));
    for (i = 0; i < 3u; i++) {
        v[i] = dq32(v[i], len, 30);
    }
}

/* c = unit(a x b), Q30 */
static MC_NOINLINE void cross_unit(const int32_t a[3], const int32_t b[3], int32_t c[3])
{
    uint8_t i;
    for (i = 0; i < 3u; i++) {
        uint8_t j = (uint8_t)((i + 1u) % 3u), k = (uint8_t)((i + 2u) % 3u);
        c[i] = dot2sh(a[j], b[k], -a[k], b[j], 30);
    }
    unit30(c);
}

/*
 * 6. Predicted uncertainty: cov(theta_eq) = e2/n * (L L^T)^-1, propagated linearly to the centre
 * and to the shape matrix, in a frame (p1, p2, c) where c points from the ellipsoid centre to the
 * mean of the samples. With partial coverage (a cap of directions, as in a by-hand session) the
 * offset along c and the scale along c are the poorly determined ones, and they matter least for
 * heading (c is close to the field direction in the attitudes that were covered). The gate uses
 * the across-c figures; the along-c ones are reported.
 */
static const uint8_t soft_t[6][2] QAHRS_PROGMEM = {{0, 0}, {1, 1}, {0, 1}, {0, 2}, {1, 2}, {2, 2}};

/* 6a. A^-1, dh/dtheta and the frame (p1, p2, c). */
static MC_NOINLINE void unc_frame(qahrs_magcal_work_t *w)
{
    const mc_geo_t *g = &w->geo;
    int32_t(*gh)[9] = w->unc.gh;
    int32_t(*fr)[3] = w->unc.fr; /* rows p1, p2, c, Q30 */
    int32_t *ainv = w->unc.ainv;
    int64_t hlen2;
    uint8_t i, j, m, p, q;
    for (i = 0; i < 9u; i++) {
        ainv[i] = dq32(g->adj[i], g->det, 40);
    }
    for (j = 0; j < 3u; j++) {
        /* dh_j/dtheta_w = -A^-1 (dA h + db / 2) */
        for (m = 0; m < 9u; m++) {
            mono_axes(m, &p, &q);
            if (m < 6u) {
                gh[j][m] = -dot2sh(ainv[j * 3u + p], g->h[q], ainv[j * 3u + q], g->h[p], 21);
            } else {
                gh[j][m] = -ainv[j * 3u + p] / 2;
            }
        }
    }
    hlen2 = dot3(g->h, g->h, 1u);
    /* c = -h / |h|; a frame of any orientation when |h| < R / 64 (the mean is the centre) */
    for (i = 0; i < 3u; i++) {
        fr[2][i] = (hlen2 < (m64(g->rw, g->rw) >> 20)) ? (i == 2u ? QAHRS_Q30_ONE : 0) : -g->h[i];
    }
    unit30(fr[2]);
    {
        int32_t e[3] = {0, 0, 0};
        uint8_t kmin = 0;
        for (i = 1; i < 3u; i++) {
            if (abs32(fr[2][i]) < abs32(fr[2][kmin])) {
                kmin = i;
            }
        }
        e[kmin] = QAHRS_Q30_ONE;
        cross_unit(e, fr[2], fr[0]);
        cross_unit(fr[2], fr[0], fr[1]);
    }
}

/* 6b. sigma of the hard iron (soft = 0: offset along p1, p2, c) or of the soft iron (soft = 1:
 * the entries p1p1, p2p2, p1p2, p1c, p2c, cc of the shape); sig[0] the largest across c, sig[1]
 * the one along c (the last). */
static MC_NOINLINE void unc_sigmas(qahrs_magcal_work_t *w, uint8_t soft, int32_t sig[2])
{
    int32_t(*fr)[3] = w->unc.fr;
    int64_t *gv = w->unc.gv;
    uint8_t j, m, p, q;
    uint8_t last = soft ? 5u : 2u;
    sig[0] = 0;
    for (j = 0; j <= last; j++) {
        int32_t s;
        for (m = 0; m < 9u; m++) {
            if (!soft) {
                gv[m] = dot3sh(fr[j], &w->unc.gh[0][m], 9u, 30);
            } else {
                const int32_t *pa = fr[QAHRS_PGM_READ_U8(&soft_t[j][0])];
                const int32_t *pb = fr[QAHRS_PGM_READ_U8(&soft_t[j][1])];
                mono_axes(m, &p, &q);
                gv[m] = (m < 6u) ? dot2sh(pa[p], pb[q], pa[q], pb[p], 41) : 0;
            }
        }
        s = unc_sigma(w);
        if (j == last) {
            sig[1] = s;
        } else if (s > sig[0]) {
            sig[0] = s;
        }
    }
}

static MC_NOINLINE void st_uncertainty(const qahrs_magcal_t *mc, qahrs_magcal_work_t *w,
                                       qahrs_magcal_result_t *res)
{
    const mc_geo_t *g = &w->geo;
    int32_t sig[2][2]; /* [hard|soft][max across, along] */
    fix16_t *out[2][2];
    uint8_t i, j;
    int64_t se = (int64_t)isqrt64((uint64_t)g->e2);        /* RMS algebraic residual, Q27 */
    int64_t sqn = (int64_t)isqrt64((uint64_t)mc->n << 32); /* sqrt(n), Q16 */
    int64_t den[2];
    unc_frame(w);
    unc_sigmas(w, 0u, sig[0]);
    unc_sigmas(w, 1u, sig[1]);
    /* pct (Q16) = 100 se sig / (sqrt(n) R) [hard], 100 se sig / (sqrt(n) 2 lam_A) [soft] */
    den[0] = rshr(sqn * g->rw, 24);                                  /* Q16 */
    den[1] = rshr(sqn * 2 * rshr(m64(abs32(g->kk), g->cb), 24), 20); /* Q16 */
    out[0][0] = &res->hard_unc_pct;
    out[0][1] = &res->hard_unc_axial_pct;
    out[1][0] = &res->soft_unc_pct;
    out[1][1] = &res->soft_unc_axial_pct;
    for (i = 0; i < 2u; i++) {
        for (j = 0; j < 2u; j++) {
            *out[i][j] = sat32(100 * div_q(se * sig[i][j], den[i], -15)); /* Q27 Q20 / Q16 */
        }
    }
}

/* 7. shape: axis ratio, det-1 square root S, radius */
static MC_NOINLINE int st_shape(qahrs_magcal_work_t *w, qahrs_magcal_result_t *res)
{
    mc_geo_t *g = &w->geo;
    int32_t lam_min, lam_max, gi[3];
    int64_t prod;
    uint8_t i, m;
    lam_min = lam_max = g->mm[0][0];
    for (i = 1; i < 3u; i++) {
        if (g->mm[i][i] < lam_min) {
            lam_min = g->mm[i][i];
        }
        if (g->mm[i][i] > lam_max) {
            lam_max = g->mm[i][i];
        }
    }
    res->axis_ratio = (fix16_t)isqrt64((uint64_t)div_q(lam_max, lam_min, 32));
    prod = rshr(rshr(m64(g->mm[0][0], g->mm[1][1]), 24) * g->mm[2][2], 24);
    if (prod <= 0) {
        return QAHRS_ERR_MAGCAL_COVERAGE;
    }
    /* cube root by Newton from above */
    g->cb = lam_max;
    for (i = 0; i < 60u; i++) {
        int32_t nx =
            (int32_t)((2 * (int64_t)g->cb + div_q(prod, rshr(m64(g->cb, g->cb), 24), 24)) / 3);
        if (nx >= g->cb) {
            break;
        }
        g->cb = nx;
    }
    for (i = 0; i < 3u; i++) {
        int64_t ratio = div_q(g->mm[i][i], g->cb, 30);
        if (ratio >= ((int64_t)1 << 32)) {
            ratio = ((int64_t)1 << 32) - 1;
        }
        gi[i] = sat32((int64_t)isqrt64((uint64_t)ratio << 30));
    }
    for (i = 0; i < 9u; i++) {
        int64_t acc = 0;
        for (m = 0; m < 3u; m++) {
            acc += (int64_t)mulsh(g->v[i / 3u][m], gi[m], 30) * g->v[i % 3u][m];
        }
        res->s[i / 3u][i % 3u] = sat32(rshr(acc, 30));
    }
    g->rw = dq32((int64_t)1 << 24, (int64_t)isqrt64((uint64_t)g->cb << 24), 24); /* Q24 */
    return QAHRS_OK;
}

/* 8. field, offset in counts, residual and noise in mgauss */
static MC_NOINLINE void st_scale(const qahrs_magcal_t *mc, const qahrs_magcal_config_t *cfg,
                                 const qahrs_magcal_work_t *w, qahrs_magcal_result_t *res)
{
    const mc_geo_t *g = &w->geo;
    int64_t fq16;
    uint8_t i, j;
    fq16 = ((((int64_t)g->rw * cfg->lsb_ugauss) << (g->k + 2u)) >> 8) / 1000000;
    res->field_gauss = sat32(fq16);
    for (i = 0; i < 3u; i++) {
        res->h[i] = sat32(((int64_t)mc->r0[i] + 16 * (int64_t)g->cen[i]) * 65536 +
                          (int64_t)g->h[i] * ((int64_t)1 << (g->k - 2u)));
    }
    {
        int64_t se = (int64_t)isqrt64((uint64_t)g->e2);         /* Q27 */
        int64_t rel = div_q(se, 2 * (int64_t)abs32(g->kk), 17); /* radial / R, Q24 */
        uint64_t nsum = 0;
        uint64_t qstep = 16u * (uint64_t)cfg->lsb_ugauss;
        res->rms_mgauss = sat32(rshr(fq16 * rel, 24) * 1000);
        for (j = 0; j < 3u; j++) {
            nsum += (uint64_t)cfg->noise_ugauss[j] * cfg->noise_ugauss[j];
        }
        res->noise_mgauss =
            sat32(((int64_t)isqrt64(nsum / 3u + qstep * qstep / 12u) * 65536) / 1000);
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
    if (rc == QAHRS_OK) {
        rc = st_quadric(w);
    }
    if (rc != QAHRS_OK) {
        return rc;
    }
    g->e2 >>= 6; /* Q60 -> Q54 */
    st_residual(w, g);
    rc = st_geometry(w, g);
    if (rc != QAHRS_OK) {
        return rc;
    }
    rc = st_shape(w, res);
    if (rc != QAHRS_OK) {
        return rc;
    }
    st_scale(mc, cfg, w, res);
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
