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

/* floor(sqrt(v)) */
static uint32_t isqrt64(uint64_t v)
{
    uint64_t res = 0;
    uint64_t bit = (uint64_t)1 << 62;
    while (bit > v) {
        bit >>= 2;
    }
    while (bit != 0u) {
        if (v >= res + bit) {
            v -= res + bit;
            res = (res >> 1) + bit;
        } else {
            res >>= 1;
        }
        bit >>= 2;
    }
    return (uint32_t)res;
}

#define SAT64 ((int64_t)1 << 62)

/*
 * round(num * 2^q / den). The quotient is formed with the numerator normalised up to 62 bits and
 * the denominator shifted down only as far as needed, so the relative error stays below 2^-22
 * (2^-31 in all calls whose result is small). den == 0 saturates.
 */
static int64_t div_q(int64_t num, int64_t den, int8_t q)
{
    uint64_t n = abs64(num);
    uint64_t d = abs64(den);
    uint8_t neg = (uint8_t)((num < 0) != (den < 0));
    uint64_t r;
    while (q > 0 && n < ((uint64_t)1 << 62)) {
        n <<= 1;
        q--;
    }
    while (q > 0) {
        d >>= 1;
        q--;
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

static int32_t sat32(int64_t v)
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
static int64_t rshr(int64_t v, uint8_t s)
{
    return (v + ((int64_t)1 << (s - 1u))) >> s;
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

static uint8_t axis_class(int32_t d, int32_t half)
{
    if (d > half) {
        return 2u;
    }
    if (d < -half) {
        return 0u;
    }
    return 1u;
}

int qahrs_magcal_add(qahrs_magcal_t *mc, const int16_t raw[3])
{
    int16_t x, y, z;
    int32_t u[3];
    int32_t xx, xy, xz, yy, yz, zz;
    uint8_t i;
    if (mc == 0 || raw == 0) {
        return QAHRS_ERR_INVAL;
    }
    if (mc->n >= QAHRS_MAGCAL_MAX_SAMPLES) {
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
        u[i] = ((int32_t)raw[i] - (int32_t)mc->r0[i] + 8) >> 4;
        if (u[i] > QAHRS_MAGCAL_U_MAX || u[i] < -QAHRS_MAGCAL_U_MAX) {
            if (mc->rejected < 255u) {
                mc->rejected++;
            }
            return QAHRS_ERR_RANGE;
        }
    }
    x = (int16_t)u[0];
    y = (int16_t)u[1];
    z = (int16_t)u[2];
    xx = qahrs_mul16(x, x);
    xy = qahrs_mul16(x, y);
    xz = qahrs_mul16(x, z);
    yy = qahrs_mul16(y, y);
    yz = qahrs_mul16(y, z);
    zz = qahrs_mul16(z, z);
    mc->s1[0] += x;
    mc->s1[1] += y;
    mc->s1[2] += z;
    mc->s2[0] += xx;
    mc->s2[1] += xy;
    mc->s2[2] += xz;
    mc->s2[3] += yy;
    mc->s2[4] += yz;
    mc->s2[5] += zz;
    /* |u| <= 1023: every cubic fits int32, every quartic fits 41 bits. */
    mc->s3[0] += (int32_t)(xx * (int32_t)x);
    mc->s3[1] += (int32_t)(xx * (int32_t)y);
    mc->s3[2] += (int32_t)(xx * (int32_t)z);
    mc->s3[3] += (int32_t)(xy * (int32_t)y);
    mc->s3[4] += (int32_t)(xy * (int32_t)z);
    mc->s3[5] += (int32_t)(xz * (int32_t)z);
    mc->s3[6] += (int32_t)(yy * (int32_t)y);
    mc->s3[7] += (int32_t)(yy * (int32_t)z);
    mc->s3[8] += (int32_t)(yz * (int32_t)z);
    mc->s3[9] += (int32_t)(zz * (int32_t)z);
    mc->s4[0] += (int64_t)xx * xx;
    mc->s4[1] += (int64_t)xx * xy;
    mc->s4[2] += (int64_t)xx * xz;
    mc->s4[3] += (int64_t)xx * yy;
    mc->s4[4] += (int64_t)xx * yz;
    mc->s4[5] += (int64_t)xx * zz;
    mc->s4[6] += (int64_t)xy * yy;
    mc->s4[7] += (int64_t)xy * yz;
    mc->s4[8] += (int64_t)xy * zz;
    mc->s4[9] += (int64_t)xz * zz;
    mc->s4[10] += (int64_t)yy * yy;
    mc->s4[11] += (int64_t)yy * yz;
    mc->s4[12] += (int64_t)yy * zz;
    mc->s4[13] += (int64_t)yz * zz;
    mc->s4[14] += (int64_t)zz * zz;
    for (i = 0; i < 3u; i++) {
        mc->last[i] = raw[i];
    }
    mc->n++;
    {
        /* Direction bin of the sample seen from the running mean: n*u - sum = n*(u - mean). */
        int32_t dv[3];
        int32_t mx = 0;
        uint8_t bin;
        for (i = 0; i < 3u; i++) {
            dv[i] = qahrs_mul16((int16_t)mc->n, (int16_t)u[i]) - mc->s1[i];
            if (dv[i] > mx) {
                mx = dv[i];
            }
            if (-dv[i] > mx) {
                mx = -dv[i];
            }
        }
        if (mx != 0) {
            mx >>= 1;
            bin = (uint8_t)(axis_class(dv[0], mx) * 9u + axis_class(dv[1], mx) * 3u +
                            axis_class(dv[2], mx));
            if (bin > 13u) {
                bin--; /* bin 13 (the centre) cannot occur */
            }
            mc->bins |= (uint32_t)1 << bin;
        }
    }
    return 1;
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
        return mc->s3[pos];
    default:
        return mc->s4[pos];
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
static int64_t centred_sum(const qahrs_magcal_t *mc, const int16_t cen[3], uint8_t a, uint8_t b,
                           uint8_t c)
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
static int64_t to_q56(int64_t s, uint16_t n, uint8_t shift_bits)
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

static int64_t mu_raw(const qahrs_magcal_t *mc, const int16_t cen[3], uint8_t k, uint8_t a,
                      uint8_t b, uint8_t c)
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
 * Noise-corrected moment: the average of H_a(x) H_b(y) H_c(z), an unbiased estimate of the
 * noise-free moment for Gaussian noise of variance s per axis (adjusted least squares).
 * mu holds the raw moments of degree < a+b+c on entry (they are read, not written).
 */
static int64_t mu_corrected(const int64_t *mu, const int64_t s[3], uint8_t a, uint8_t b,
                            uint8_t c)
{
    int64_t acc = 0;
    uint8_t px, py, pz;
    for (px = 0; 2u * px <= a; px++) {
        for (py = 0; 2u * py <= b; py++) {
            for (pz = 0; 2u * pz <= c; pz++) {
                int64_t coef = hermite(a, px) * hermite(b, py) * hermite(c, pz);
                uint8_t p = (uint8_t)(px + py + pz);
                int64_t m = mu[mono_idx((uint8_t)(a - 2u * px), (uint8_t)(b - 2u * py),
                                        (uint8_t)(c - 2u * pz))];
                int64_t term;
                if (coef == 0) {
                    continue;
                }
                if (p == 0u) {
                    term = m;
                } else if (p == 1u) {
                    int64_t sv = px ? s[0] : (py ? s[1] : s[2]);
                    term = ((sv >> 16) * (m >> 24)) >> 16;
                } else {
                    /* p == 2 only at degree 4 with a degree-0 remainder (m = 1). */
                    int64_t s1v, s2v;
                    if (px == 2u) {
                        s1v = s2v = s[0];
                    } else if (py == 2u) {
                        s1v = s2v = s[1];
                    } else if (pz == 2u) {
                        s1v = s2v = s[2];
                    } else {
                        s1v = px ? s[0] : s[1];
                        s2v = pz ? s[2] : s[1];
                    }
                    term = ((s1v >> 16) * (s2v >> 16)) >> 24;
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

/* Cyclic Jacobi: m (Q24, symmetric, |m| < 2^29) becomes diagonal, v (Q30) its eigenvectors. */
static void jacobi3(int32_t m[3][3], int32_t v[3][3])
{
    uint8_t sweep, r, i;
    for (i = 0; i < 3u; i++) {
        for (r = 0; r < 3u; r++) {
            v[i][r] = (i == r) ? QAHRS_Q30_ONE : 0;
        }
    }
    for (sweep = 0; sweep < 8u; sweep++) {
        uint8_t changed = 0u;
        for (r = 0; r < 3u; r++) {
            uint8_t p = (uint8_t)(r >> 1), q = (uint8_t)(r == 0u ? 1u : 2u);
            uint8_t o = (uint8_t)(3u - p - q);
            int64_t apq = m[p][q];
            int64_t alpha, beta, rr, t, c, s, sq;
            int64_t mop, moq;
            if (apq == 0) {
                continue;
            }
            changed = 1u;
            alpha = (int64_t)m[q][q] - m[p][p];
            beta = 2 * apq;
            rr = (int64_t)isqrt64((uint64_t)(alpha * alpha) + (uint64_t)(beta * beta));
            t = div_q(alpha >= 0 ? beta : -beta, (alpha >= 0 ? alpha : -alpha) + rr, 30);
            sq = (int64_t)isqrt64(((uint64_t)1 << 60) + (uint64_t)(t * t));
            c = div_q((int64_t)1 << 30, sq, 30);
            s = rshr(t * c, 30);
            m[p][p] = sat32((int64_t)m[p][p] - rshr(t * apq, 30));
            m[q][q] = sat32((int64_t)m[q][q] + rshr(t * apq, 30));
            m[p][q] = m[q][p] = 0;
            mop = m[o][p];
            moq = m[o][q];
            m[o][p] = m[p][o] = sat32(rshr(c * mop - s * moq, 30));
            m[o][q] = m[q][o] = sat32(rshr(s * mop + c * moq, 30));
            for (i = 0; i < 3u; i++) {
                int64_t vip = v[i][p], viq = v[i][q];
                v[i][p] = sat32(rshr(c * vip - s * viq, 30));
                v[i][q] = sat32(rshr(s * vip + c * viq, 30));
            }
        }
        if (!changed) {
            break;
        }
    }
}

/* ---------------------------------------------------------------- solve */

/* Forward substitution L z = g over the leading 9x9 block; returns sum z^2 (Q40), g, z in Q20. */
static int64_t fwd_norm2(const int32_t *l, const int64_t g[9])
{
    int64_t z[9];
    int64_t n2 = 0;
    uint8_t i, j;
    const int64_t zmax = (int64_t)1 << 29;
    for (i = 0; i < 9u; i++) {
        int64_t acc = g[i];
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

/* sigma (Q20) of g . theta_w per unit of sqrt(e2 / n); g over the 9 free parameters, Q20. */
static int64_t unc_sigma(const qahrs_magcal_work_t *w, int64_t g[9])
{
    uint8_t m;
    for (m = 0; m < 9u; m++) {
        g[m] = div_q(g[m], (int64_t)w->d[m] << (2u * phi_deg(m)), 28);
    }
    return (int64_t)isqrt64((uint64_t)fwd_norm2(w->l, g));
}

/* normalise a Q30 3-vector in place; 0 if it is (near) zero */
static uint8_t unit30(int64_t v[3])
{
    uint64_t n2 = 0;
    int64_t len;
    uint8_t i;
    int64_t mx = 0;
    for (i = 0; i < 3u; i++) {
        int64_t a = v[i] < 0 ? -v[i] : v[i];
        if (a > mx) {
            mx = a;
        }
    }
    if (mx == 0) {
        return 0u;
    }
    for (i = 0; i < 3u; i++) {
        int64_t a = div_q(v[i], mx, 30); /* |a| <= 2^30 */
        v[i] = a;
        n2 += (uint64_t)(a * a);
    }
    len = (int64_t)isqrt64(n2);
    for (i = 0; i < 3u; i++) {
        v[i] = div_q(v[i], len, 30);
    }
    return 1u;
}

/* Frame rows p1, p2, c (Q30): c = -h / |h| (centre -> mean of the samples), z when h ~ 0. */
static void make_frame(const int32_t h[3], int64_t hlen2, int64_t rw, int32_t fr[3][3])
{
    int64_t c[3], p1[3], p2[3];
    uint8_t i, kmin = 0;
    /* |h| below 1/64 of the radius: the mean is at the centre, any frame does */
    if (hlen2 < ((rw * rw) >> 20)) { /* |h|^2 (Q40) < (R / 64)^2 */
        c[0] = 0, c[1] = 0, c[2] = (int64_t)1 << 30;
    } else {
        for (i = 0; i < 3u; i++) {
            c[i] = -(int64_t)h[i];
        }
        unit30(c);
    }
    for (i = 1; i < 3u; i++) {
        if ((c[i] < 0 ? -c[i] : c[i]) < (c[kmin] < 0 ? -c[kmin] : c[kmin])) {
            kmin = i;
        }
    }
    /* p1 = e_kmin x c, p2 = c x p1 */
    {
        int64_t e[3] = {0, 0, 0};
        e[kmin] = (int64_t)1 << 30;
        p1[0] = rshr(e[1] * c[2] - e[2] * c[1], 30);
        p1[1] = rshr(e[2] * c[0] - e[0] * c[2], 30);
        p1[2] = rshr(e[0] * c[1] - e[1] * c[0], 30);
        unit30(p1);
        p2[0] = rshr(c[1] * p1[2] - c[2] * p1[1], 30);
        p2[1] = rshr(c[2] * p1[0] - c[0] * p1[2], 30);
        p2[2] = rshr(c[0] * p1[1] - c[1] * p1[0], 30);
        unit30(p2);
    }
    for (i = 0; i < 3u; i++) {
        fr[0][i] = sat32(p1[i]);
        fr[1][i] = sat32(p2[i]);
        fr[2][i] = sat32(c[i]);
    }
}

int qahrs_magcal_solve(const qahrs_magcal_t *mc, const qahrs_magcal_config_t *cfg,
                       qahrs_magcal_work_t *w, qahrs_magcal_result_t *res)
{
    int16_t cen[3];
    int64_t s_v[3];
    int64_t r2, e2 = 0;
    uint8_t k, i, j, m;
    int32_t tw[10]; /* quadric in w = u / 2^(k-2) coordinates, Q20 */
    int32_t a[3][3], b[3], h[3], mm[3][3], v[3][3], ainv[3][3];
    int64_t adj[3][3], det, kk, lam_min, lam_max, prod, cb, rw, fq16, sqn;
    int32_t g[3];
    int rc = QAHRS_OK;

    if (mc == 0 || cfg == 0 || w == 0 || res == 0 || cfg->lsb_ugauss == 0u) {
        return QAHRS_ERR_INVAL;
    }
    {
        uint8_t *p = (uint8_t *)res;
        uint16_t z;
        for (z = 0; z < sizeof(*res); z++) {
            p[z] = 0u;
        }
    }
    res->n = mc->n;
    if (mc->n < QAHRS_MAGCAL_MIN_SAMPLES) {
        return QAHRS_ERR_DEGENERATE;
    }
    /* 1. Centre on the rounded mean and pick the scale 2^k. */
    for (i = 0; i < 3u; i++) {
        int32_t s = mc->s1[i];
        int32_t hn = (int32_t)(mc->n / 2u);
        cen[i] = (int16_t)(s >= 0 ? (s + hn) / (int32_t)mc->n : -((-s + hn) / (int32_t)mc->n));
    }
    r2 = (centred_sum(mc, cen, 2, 0, 0) + centred_sum(mc, cen, 0, 2, 0) +
          centred_sum(mc, cen, 0, 0, 2)) /
         (int64_t)mc->n;
    if (r2 <= 0) {
        return QAHRS_ERR_DEGENERATE;
    }
    k = 6u;
    while (((int64_t)1 << (2u * k)) < 16 * r2) {
        k++;
    }
    /* 2. Raw moments (Q56), then noise-corrected in place from the top degree down. */
    for (i = 0; i < 35u; i++) {
        w->mu[i] = 0;
    }
    {
        uint8_t aa, bb, cc;
        for (aa = 0; aa <= 4u; aa++) {
            for (bb = 0; (uint8_t)(aa + bb) <= 4u; bb++) {
                for (cc = 0; (uint8_t)(aa + bb + cc) <= 4u; cc++) {
                    w->mu[mono_idx(aa, bb, cc)] = mu_raw(mc, cen, k, aa, bb, cc);
                }
            }
        }
    }
    {
        /* noise variance per axis in u^2, Q32: sigma^2 / 16^2 + 1/12 (reduction step) */
        uint64_t lsb2 = (uint64_t)cfg->lsb_ugauss * cfg->lsb_ugauss;
        for (i = 0; i < 3u; i++) {
            uint64_t n2 = (uint64_t)cfg->noise_ugauss[i] * cfg->noise_ugauss[i];
            int64_t su = (int64_t)((n2 << 24) / lsb2) + (int64_t)(((uint64_t)1 << 32) / 12u);
            s_v[i] = (2u * k <= 24u) ? su << (24u - 2u * k) : su >> (2u * k - 24u);
        }
    }
    {
        int8_t deg;
        for (deg = 4; deg >= 2; deg--) {
            uint8_t aa, bb, cc;
            for (aa = 0; aa <= (uint8_t)deg; aa++) {
                for (bb = 0; (uint8_t)(aa + bb) <= (uint8_t)deg; bb++) {
                    cc = (uint8_t)(deg - aa - bb);
                    w->mu[mono_idx(aa, bb, cc)] = mu_corrected(w->mu, s_v, aa, bb, cc);
                }
            }
        }
    }
    /* 3. Equilibrate and factor: L L^T = D^-1 Psi D^-1 (unit diagonal). */
    for (i = 0; i < 10u; i++) {
        int64_t dd = w->mu[mono_idx((uint8_t)(2u * phi_e(i, 0)), (uint8_t)(2u * phi_e(i, 1)),
                                    (uint8_t)(2u * phi_e(i, 2)))];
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
            int64_t mu_ij = w->mu[mono_idx((uint8_t)(phi_e(i, 0) + phi_e(j, 0)),
                                           (uint8_t)(phi_e(i, 1) + phi_e(j, 1)),
                                           (uint8_t)(phi_e(i, 2) + phi_e(j, 2)))];
            int64_t psi = div_q(mu_ij, (int64_t)w->d[i] * w->d[j], 30);
            int64_t acc;
            if (psi > 2 * (int64_t)QAHRS_Q30_ONE || psi < -2 * (int64_t)QAHRS_Q30_ONE) {
                return QAHRS_ERR_DEGENERATE;
            }
            acc = psi * ((int64_t)1 << 30);
            for (m = 0; m < j; m++) {
                acc -= (int64_t)w->l[lidx(i, m)] * w->l[lidx(j, m)];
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
                    e2 = acc;             /* corrected algebraic residual, Q60 */
                }
            } else {
                w->l[lidx(i, j)] = sat32(div_q(acc, w->l[lidx(j, j)], 0));
            }
        }
    }
    /* 4. Quadric with the constant fixed to 1: back substitution of L^T theta = (0.., l99). */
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
    /* 5. Measured residual = corrected residual + noise part (raw - corrected moments). */
    e2 >>= 6; /* Q54 */
    for (i = 0; i < 10u; i++) {
        int64_t ti = 0;
        for (j = 0; j < 10u; j++) {
            uint8_t ea = (uint8_t)(phi_e(i, 0) + phi_e(j, 0));
            uint8_t eb = (uint8_t)(phi_e(i, 1) + phi_e(j, 1));
            uint8_t ec = (uint8_t)(phi_e(i, 2) + phi_e(j, 2));
            int64_t dmu = mu_raw(mc, cen, k, ea, eb, ec) - w->mu[mono_idx(ea, eb, ec)];
            int64_t dpsi = div_q(dmu, (int64_t)w->d[i] * w->d[j], 30);
            ti += dpsi * w->theta[j]; /* Q54, |dpsi| << 1 */
        }
        e2 += rshr(ti, 24) * w->theta[i];
    }
    if (e2 < 0) {
        e2 = 0;
    }
    /* 6. Quadric in w coordinates (|w| ~ 1): theta_w = theta / (d * 4^deg). */
    for (i = 0; i < 10u; i++) {
        int64_t t = div_q(w->theta[i], (int64_t)w->d[i] << (2u * phi_deg(i)), 24);
        if (t >= ((int64_t)1 << 30) || t <= -((int64_t)1 << 30)) {
            return QAHRS_ERR_MAGCAL_COVERAGE;
        }
        tw[i] = (int32_t)t;
    }
    for (i = 0; i < 3u; i++) {
        if (tw[i] >= ((int32_t)1 << 25) || tw[i] <= -((int32_t)1 << 25) ||
            tw[3 + i] >= ((int32_t)1 << 26) || tw[3 + i] <= -((int32_t)1 << 26) ||
            tw[6 + i] >= ((int32_t)1 << 28) || tw[6 + i] <= -((int32_t)1 << 28)) {
            return QAHRS_ERR_MAGCAL_COVERAGE; /* |A| >= 32 or |b| >= 256: far from a sphere */
        }
    }
    a[0][0] = tw[0];
    a[1][1] = tw[1];
    a[2][2] = tw[2];
    a[0][1] = a[1][0] = tw[3] / 2;
    a[0][2] = a[2][0] = tw[4] / 2;
    a[1][2] = a[2][1] = tw[5] / 2;
    b[0] = tw[6];
    b[1] = tw[7];
    b[2] = tw[8];
    /* centre h = -A^-1 b / 2 (adjugate, Q20) */
    adj[0][0] = rshr((int64_t)a[1][1] * a[2][2] - (int64_t)a[1][2] * a[1][2], 20);
    adj[0][1] = rshr((int64_t)a[0][2] * a[1][2] - (int64_t)a[0][1] * a[2][2], 20);
    adj[0][2] = rshr((int64_t)a[0][1] * a[1][2] - (int64_t)a[0][2] * a[1][1], 20);
    adj[1][1] = rshr((int64_t)a[0][0] * a[2][2] - (int64_t)a[0][2] * a[0][2], 20);
    adj[1][2] = rshr((int64_t)a[0][1] * a[0][2] - (int64_t)a[0][0] * a[1][2], 20);
    adj[2][2] = rshr((int64_t)a[0][0] * a[1][1] - (int64_t)a[0][1] * a[0][1], 20);
    adj[1][0] = adj[0][1];
    adj[2][0] = adj[0][2];
    adj[2][1] = adj[1][2];
    det = a[0][0] * adj[0][0] + a[0][1] * adj[1][0] + a[0][2] * adj[2][0]; /* Q40 */
    if (det == 0) {
        return QAHRS_ERR_MAGCAL_COVERAGE;
    }
    for (i = 0; i < 3u; i++) {
        int64_t num = adj[i][0] * b[0] + adj[i][1] * b[1] + adj[i][2] * b[2]; /* Q40 */
        int64_t hv = div_q(-num, 2 * det, 20);
        if (hv >= ((int64_t)1 << 28) || hv <= -((int64_t)1 << 28)) {
            return QAHRS_ERR_MAGCAL_COVERAGE;
        }
        h[i] = (int32_t)hv;
        for (j = 0; j < 3u; j++) {
            ainv[i][j] = sat32(div_q(adj[i][j], det, 40));
        }
    }
    /* k = h'Ah - c; M = A / k */
    kk = 0;
    for (i = 0; i < 3u; i++) {
        int64_t ah = 0;
        for (j = 0; j < 3u; j++) {
            ah += (int64_t)a[i][j] * h[j];
        }
        kk += rshr(ah, 20) * h[i];
    }
    kk = rshr(kk, 20) - ((int64_t)1 << 20);
    if (kk == 0) {
        return QAHRS_ERR_MAGCAL_COVERAGE;
    }
    for (i = 0; i < 3u; i++) {
        for (j = 0; j < 3u; j++) {
            int64_t t = div_q(a[i][j], kk, 24);
            if (t >= ((int64_t)1 << 29) || t <= -((int64_t)1 << 29)) {
                return QAHRS_ERR_MAGCAL_COVERAGE;
            }
            mm[i][j] = (int32_t)t;
        }
    }
    /* 7. Eigen-decomposition, gate on the shape. */
    jacobi3(mm, v);
    lam_min = mm[0][0];
    lam_max = mm[0][0];
    for (i = 1; i < 3u; i++) {
        if (mm[i][i] < lam_min) {
            lam_min = mm[i][i];
        }
        if (mm[i][i] > lam_max) {
            lam_max = mm[i][i];
        }
    }
    if (lam_min <= 0) {
        return QAHRS_ERR_MAGCAL_COVERAGE; /* not an ellipsoid */
    }
    res->axis_ratio = (fix16_t)isqrt64((uint64_t)div_q(lam_max, lam_min, 32));
    /* geometric mean: cb = cbrt(l0 l1 l2) (Q24), Newton from above */
    prod = rshr(rshr((int64_t)mm[0][0] * mm[1][1], 24) * mm[2][2], 24);
    if (prod <= 0) {
        return QAHRS_ERR_MAGCAL_COVERAGE;
    }
    cb = lam_max;
    for (i = 0; i < 60u; i++) {
        int64_t y2 = rshr(cb * cb, 24);
        int64_t nx = (2 * cb + div_q(prod, y2, 24)) / 3;
        if (nx >= cb) {
            break;
        }
        cb = nx;
    }
    for (i = 0; i < 3u; i++) {
        int64_t ratio = div_q(mm[i][i], cb, 30);
        if (ratio >= ((int64_t)1 << 32)) {
            ratio = ((int64_t)1 << 32) - 1;
        }
        g[i] = sat32((int64_t)isqrt64((uint64_t)ratio << 30));
    }
    for (i = 0; i < 3u; i++) {
        for (j = 0; j < 3u; j++) {
            int64_t acc = 0;
            for (m = 0; m < 3u; m++) {
                acc += rshr((int64_t)v[i][m] * g[m], 30) * v[j][m];
            }
            res->s[i][j] = sat32(rshr(acc, 30));
        }
    }
    /* 8. Field, offset in counts, residual and noise in mgauss. */
    rw = div_q((int64_t)1 << 24, (int64_t)isqrt64((uint64_t)cb << 24), 24); /* R in w, Q24 */
    fq16 = (((rw * cfg->lsb_ugauss) << (k + 2u)) >> 8) / 1000000;
    res->field_gauss = sat32(fq16);
    for (i = 0; i < 3u; i++) {
        int64_t hc = ((int64_t)mc->r0[i] + 16 * (int64_t)cen[i]) * 65536 +
                     (int64_t)h[i] * ((int64_t)1 << (k - 2u));
        res->h[i] = sat32(hc);
    }
    {
        int64_t se = (int64_t)isqrt64((uint64_t)e2); /* RMS algebraic residual, Q27 */
        int64_t kabs = kk < 0 ? -kk : kk;
        int64_t rel = div_q(se, 2 * kabs, 17);                 /* radial / radius, Q24 */
        uint64_t nsum = 0;
        int64_t qstep = 16 * (int64_t)cfg->lsb_ugauss;
        int64_t noise_ug;
        int64_t hmax = 0, smax = 0, hax = 0, sax = 0, sig;
        int64_t gvec[9];
        int64_t lam_a;
        res->rms_mgauss = sat32(rshr(fq16 * rel, 24) * 1000);
        for (i = 0; i < 3u; i++) {
            nsum += (uint64_t)cfg->noise_ugauss[i] * cfg->noise_ugauss[i];
        }
        noise_ug = (int64_t)isqrt64(nsum / 3u + (uint64_t)(qstep * qstep) / 12u);
        res->noise_mgauss = sat32((noise_ug << 16) / 1000);
        /*
         * Predicted uncertainty: cov(theta_eq) = e2/n * (L L^T)^-1, propagated linearly to the
         * centre and to the shape matrix. Reported in a frame (p1, p2, c) where c points from the
         * ellipsoid centre to the mean of the samples: with partial coverage (a cap of directions,
         * as in a by-hand session) the offset along c and the scale along c are the poorly
         * determined ones, and they matter least for heading (c is close to the field direction
         * in the attitudes that were covered). The gate uses the across-c figures; the along-c
         * ones are reported.
         */
        int64_t gh[3][9];
        int32_t fr[3][3]; /* rows p1, p2, c, Q30 */
        int64_t hlen2 = 0;
        sqn = (int64_t)isqrt64((uint64_t)mc->n << 32); /* sqrt(n), Q16 */
        for (j = 0; j < 3u; j++) {
            /* dh_j/dtheta_w: -A^-1 (dA h + db / 2) */
            gh[j][0] = -rshr((int64_t)ainv[j][0] * h[0], 20);
            gh[j][1] = -rshr((int64_t)ainv[j][1] * h[1], 20);
            gh[j][2] = -rshr((int64_t)ainv[j][2] * h[2], 20);
            gh[j][3] = -rshr((int64_t)ainv[j][0] * h[1] + (int64_t)ainv[j][1] * h[0], 21);
            gh[j][4] = -rshr((int64_t)ainv[j][0] * h[2] + (int64_t)ainv[j][2] * h[0], 21);
            gh[j][5] = -rshr((int64_t)ainv[j][1] * h[2] + (int64_t)ainv[j][2] * h[1], 21);
            for (m = 0; m < 3u; m++) {
                gh[j][6 + m] = -(int64_t)ainv[j][m] / 2;
            }
            hlen2 += (int64_t)h[j] * h[j];
        }
        make_frame(h, hlen2, rw, fr);
        for (j = 0; j < 3u; j++) {
            for (m = 0; m < 9u; m++) {
                gvec[m] = rshr(fr[j][0] * gh[0][m] + fr[j][1] * gh[1][m] + fr[j][2] * gh[2][m],
                               30);
            }
            sig = unc_sigma(w, gvec);
            if (j == 2u) {
                hax = sig;
            } else if (sig > hmax) {
                hmax = sig;
            }
        }
        /* soft iron: entries of dA in the frame / (2 * geometric mean eigenvalue of A) */
        lam_a = rshr((kk < 0 ? -kk : kk) * cb, 24); /* Q20 */
        for (j = 0; j < 6u; j++) {
            static const uint8_t ea[6] = {0, 1, 0, 0, 1, 2};
            static const uint8_t eb[6] = {0, 1, 1, 2, 2, 2};
            const int32_t *pa = fr[ea[j]], *pb = fr[eb[j]];
            gvec[0] = rshr((int64_t)pa[0] * pb[0], 40);
            gvec[1] = rshr((int64_t)pa[1] * pb[1], 40);
            gvec[2] = rshr((int64_t)pa[2] * pb[2], 40);
            gvec[3] = rshr((int64_t)pa[0] * pb[1] + (int64_t)pa[1] * pb[0], 41);
            gvec[4] = rshr((int64_t)pa[0] * pb[2] + (int64_t)pa[2] * pb[0], 41);
            gvec[5] = rshr((int64_t)pa[1] * pb[2] + (int64_t)pa[2] * pb[1], 41);
            gvec[6] = gvec[7] = gvec[8] = 0;
            sig = unc_sigma(w, gvec);
            if (j == 5u) {
                sax = sig;
            } else if (sig > smax) {
                smax = sig;
            }
        }
        /* pct (Q16) = 100 se sig / (sqrt(n) R)  [hard] ; 100 se sig / (sqrt(n) 2 lam) [soft] */
        {
            int64_t dh = rshr(sqn * rw, 24);        /* Q16 */
            int64_t ds = rshr(sqn * 2 * lam_a, 20); /* Q16 */
            res->hard_unc_pct = sat32(100 * div_q(se * hmax, dh, -15)); /* Q27*Q20/Q16 -> Q16 */
            res->hard_unc_axial_pct = sat32(100 * div_q(se * hax, dh, -15));
            res->soft_unc_pct = sat32(100 * div_q(se * smax, ds, -15));
            res->soft_unc_axial_pct = sat32(100 * div_q(se * sax, ds, -15));
        }
    }
    /* 9. Gate. */
    if (res->rms_mgauss > 2 * res->noise_mgauss ||
        res->field_gauss < (fix16_t)9830 /* 0.15 */ ||
        res->field_gauss > (fix16_t)52429 /* 0.80 */) {
        rc = QAHRS_ERR_MAGCAL_QUALITY;
    } else if (res->axis_ratio > ((fix16_t)2 << 16) ||
               res->hard_unc_pct > ((fix16_t)1 << 16) || res->soft_unc_pct > ((fix16_t)1 << 16)) {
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
