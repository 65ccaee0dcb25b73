/**
 * @file qahrs_euler.c
 * @brief Quaternion to Euler angles (ZYX), rotation matrix and gravity direction.
 *
 * Euler angles without the rotation matrix
 * ----------------------------------------
 * With q = qz(yaw) qy(pitch) qx(roll) and half angles p' = pitch/2, the quaternion pairs
 *   (w + y, z - x) = (cos p' + sin p') (cos d, sin d),   d = (yaw - roll) / 2
 *   (w - y, z + x) = (cos p' - sin p') (cos s, sin s),   s = (yaw + roll) / 2
 * so yaw = s + d and roll = s - d (mod 2 pi), and with u, v the lengths of the two pairs
 * (u = cos p' + sin p' >= 0, v = cos p' - sin p' >= 0 for |pitch| <= 90 deg)
 *   pitch = 2 atan((u - v) / (u + v)).
 * Everything is a ratio, so the quaternion need not be exactly unit, and no product of
 * quaternion components is formed: the pair sums are exact, and each atan2 normalises its two
 * inputs to 16 significant bits, so relative precision is kept however small a pair gets. That is
 * what keeps roll and yaw accurate close to gimbal lock (where one pair shrinks like cos(pitch)).
 * Pitch can never leave [-90, 90] deg. In gimbal lock (one pair shorter than 2^-17 of the other)
 * pitch is exactly +-90 deg, roll is 0 and yaw carries the whole rotation about the vertical.
 *
 * atan2 on 8-bit parts
 * --------------------
 * Octant reduction to t = min/max in [0, 1] (Q0.16), with 1/max linearly interpolated in a
 * 257-entry reciprocal table (one 16 x 16 product and one 16-bit product, no division), then
 * atan(t) from 32 quadratic segments (two 16 x 16 products). Angles are kept in Q11.21
 * radians, so radians out are a shift and degrees one 32 x 16 product.
 * The tables come from tests/conv/gen_euler_tables.py.
 */
#include "qahrs/qahrs_euler.h"

#include "qahrs/qahrs_fixed.h"
#include "qahrs/qahrs_port.h"

#if defined(__GNUC__) && defined(__OPTIMIZE_SIZE__)
/* built for size (-Os: the thesis firmware's lib/): the helpers stay functions (same bits) */
#define QAHRS_NOINLINE  __attribute__((noinline))
#define QAHRS_INLINE    __attribute__((noinline))
#define QAHRS_OS_NOINLINE __attribute__((noinline))
#elif defined(__GNUC__)
#define QAHRS_NOINLINE  __attribute__((noinline))
#define QAHRS_INLINE    inline __attribute__((always_inline))
#define QAHRS_OS_NOINLINE
#else
#define QAHRS_NOINLINE
#define QAHRS_INLINE inline
#define QAHRS_OS_NOINLINE
#endif

/* Angle unit: 2^-21 rad (Q11.21): radians out are one shift, the constants are rounded
 * (pi/4 = 1647099.4: 2e-7 rad). pi/2 is 2 * (pi/4), so that pitch = 2 atan(<= 1) never
 * exceeds it, and it converts to exactly 90 deg and round(pi/2 2^16) rad. */
#define ANG_EIGHTH  ((int32_t)1647099L)  /* pi/4 */
#define ANG_QUARTER ((int32_t)3294198L)  /* pi/2 */
#define ANG_HALF    ((int32_t)6588397L)  /* pi */
#define ANG_TURN    ((int32_t)13176795L) /* 2 pi */

struct atan_seg {
    uint32_t c0; /* atan at the segment start, angle units (2^-21 rad) */
    uint16_t c1; /* slope, angle units per d-LSB, x 2^16 (d = offset in the segment x 32) */
    int16_t c2;  /* curvature, angle units per d-LSB^2, x 2^32 */
};

struct hyp_seg {
    uint16_t h0; /* sqrt(1 + t^2) - 1 at the segment start, Q0.17 */
    uint16_t h1; /* slope per d-LSB, x 2^16 (of the Q0.17 value) */
    int16_t h2;  /* curvature per d-LSB^2, x 2^32 */
};

static const uint16_t QAHRS_PROGMEM recip_tab[257] = {
    65535u, 65026u, 64520u, 64018u, 63520u, 63025u, 62534u, 62047u, 61564u, 61084u, 60608u, 60136u,
    59667u, 59202u, 58740u, 58281u, 57826u, 57374u, 56925u, 56480u, 56038u, 55599u, 55163u, 54731u,
    54301u, 53875u, 53451u, 53031u, 52613u, 52199u, 51787u, 51378u, 50972u, 50569u, 50169u, 49771u,
    49376u, 48984u, 48595u, 48208u, 47824u, 47442u, 47063u, 46686u, 46312u, 45941u, 45571u, 45205u,
    44840u, 44479u, 44119u, 43762u, 43407u, 43054u, 42704u, 42356u, 42010u, 41667u, 41325u, 40986u,
    40649u, 40314u, 39981u, 39650u, 39322u, 38995u, 38670u, 38348u, 38027u, 37708u, 37392u, 37077u,
    36764u, 36453u, 36144u, 35837u, 35532u, 35228u, 34926u, 34626u, 34328u, 34032u, 33737u, 33445u,
    33154u, 32864u, 32576u, 32290u, 32006u, 31723u, 31442u, 31163u, 30885u, 30609u, 30334u, 30061u,
    29789u, 29519u, 29251u, 28984u, 28718u, 28454u, 28191u, 27930u, 27671u, 27413u, 27156u, 26900u,
    26647u, 26394u, 26143u, 25893u, 25645u, 25397u, 25152u, 24907u, 24664u, 24422u, 24182u, 23942u,
    23705u, 23468u, 23232u, 22998u, 22765u, 22533u, 22303u, 22073u, 21845u, 21618u, 21393u, 21168u,
    20944u, 20722u, 20501u, 20281u, 20062u, 19844u, 19628u, 19412u, 19197u, 18984u, 18772u, 18560u,
    18350u, 18141u, 17933u, 17726u, 17520u, 17314u, 17110u, 16907u, 16705u, 16504u, 16304u, 16105u,
    15907u, 15710u, 15513u, 15318u, 15124u, 14930u, 14738u, 14546u, 14356u, 14166u, 13977u, 13789u,
    13602u, 13416u, 13230u, 13046u, 12862u, 12679u, 12498u, 12317u, 12136u, 11957u, 11778u, 11601u,
    11424u, 11248u, 11072u, 10898u, 10724u, 10551u, 10379u, 10208u, 10037u, 9867u,  9698u,  9530u,
    9362u,  9195u,  9029u,  8864u,  8699u,  8536u,  8372u,  8210u,  8048u,  7887u,  7727u,  7567u,
    7408u,  7250u,  7093u,  6936u,  6780u,  6624u,  6469u,  6315u,  6162u,  6009u,  5856u,  5705u,
    5554u,  5404u,  5254u,  5105u,  4957u,  4809u,  4662u,  4515u,  4369u,  4224u,  4079u,  3935u,
    3791u,  3648u,  3506u,  3364u,  3223u,  3082u,  2942u,  2803u,  2664u,  2526u,  2388u,  2251u,
    2114u,  1978u,  1842u,  1707u,  1573u,  1439u,  1305u,  1173u,  1040u,  908u,   777u,   646u,
    516u,   386u,   257u,   128u,   0u,
};
static const struct atan_seg QAHRS_PROGMEM atan_tab[32] = {
    {0UL, 65535u, -32},        {65514UL, 65484u, -96},    {130901UL, 65293u, -158},
    {196034UL, 64976u, -219},  {260791UL, 64538u, -277},  {325051UL, 63984u, -332},
    {388702UL, 63320u, -384},  {451637UL, 62552u, -431},  {513757UL, 61689u, -475},
    {574970UL, 60739u, -513},  {635195UL, 59711u, -548},  {694359UL, 58616u, -577},
    {752396UL, 57461u, -602},  {809254UL, 56256u, -623},  {864887UL, 55010u, -639},
    {919258UL, 53732u, -651},  {972339UL, 52430u, -659},  {1024110UL, 51112u, -664},
    {1074559UL, 49784u, -665}, {1123678UL, 48454u, -664}, {1171468UL, 47126u, -660},
    {1217934UL, 45807u, -653}, {1263088UL, 44500u, -645}, {1306944UL, 43210u, -635},
    {1349520UL, 41941u, -623}, {1390838UL, 40694u, -610}, {1430922UL, 39473u, -597},
    {1469798UL, 38280u, -582}, {1507496UL, 37115u, -567}, {1544044UL, 35980u, -552},
    {1579473UL, 34877u, -536}, {1613814UL, 33805u, -520},
};
static const struct hyp_seg QAHRS_PROGMEM hyp_tab[32] = {
    {0u, 0u, 64},        {64u, 128u, 64},     {256u, 256u, 63},    {575u, 382u, 63},
    {1020u, 508u, 62},   {1590u, 633u, 61},   {2284u, 755u, 60},   {3099u, 876u, 59},
    {4034u, 994u, 58},   {5085u, 1109u, 56},  {6251u, 1222u, 55},  {7528u, 1332u, 53},
    {8913u, 1439u, 52},  {10403u, 1542u, 50}, {11995u, 1642u, 48}, {13686u, 1739u, 47},
    {15471u, 1832u, 45}, {17348u, 1922u, 43}, {19313u, 2008u, 42}, {21363u, 2091u, 40},
    {23494u, 2171u, 38}, {25704u, 2248u, 37}, {27988u, 2321u, 35}, {30344u, 2391u, 34},
    {32768u, 2458u, 32}, {35258u, 2522u, 31}, {37810u, 2583u, 29}, {40423u, 2642u, 28},
    {43092u, 2697u, 27}, {45816u, 2751u, 25}, {48593u, 2802u, 24}, {51418u, 2850u, 23},
};

/*
 * AVR note: 32-bit shifts by anything but 8, 16, 24 (register moves) or 1, 2 are bit loops on
 * avr-gcc, so every scale below is chosen to need only those.
 */
static inline uint16_t hi16(uint32_t v)
{
    return (uint16_t)(v >> 16);
}

/* t = mn / mx in Q0.16 (saturated at 0xFFFF), for 0 <= mn <= mx and mx >= 0x8000:
 * t 2^16 = mn (2^16 + r) / 2^16 with r = 2^32 / mx - 2^16 interpolated from the table. */
static QAHRS_INLINE uint16_t ratio_q16(uint16_t mn, uint16_t mx)
{
    const uint16_t *e = &recip_tab[(uint8_t)(mx >> 7)];
    uint16_t r0 = QAHRS_PGM_READ_U16(e);
    uint16_t step = (uint16_t)(r0 - QAHRS_PGM_READ_U16(e + 1)); /* < 512 */
    uint16_t f = mx & 0x7Fu;
    uint16_t r = (uint16_t)(r0 - (uint16_t)((uint16_t)(step * f + 64u) >> 7)); /* < 2^16 */
    uint32_t t = (uint32_t)mn + hi16(qahrs_mul16u(mn, r) + 0x8000u);
    return t > 0xFFFFu ? (uint16_t)0xFFFFu : (uint16_t)t;
}

/* Segment of t in the atan / hypot tables, and the offset d in it scaled to 16 bits. */
#define SEG(t)   ((uint8_t)((t) >> 11))
#define SEG_D(t) ((uint16_t)((t) << 5))

/* atan(t / 2^16) in angle units, [0, ANG_EIGHTH]. */
static QAHRS_INLINE int32_t atan_q16(uint16_t t)
{
    const struct atan_seg *s = &atan_tab[SEG(t)];
    uint16_t d = SEG_D(t);
    int16_t c2 = (int16_t)QAHRS_PGM_READ_U16(&s->c2);
    uint16_t c1 = QAHRS_PGM_READ_U16(&s->c1);
    uint16_t slope = (uint16_t)(c1 + (int16_t)hi16((uint32_t)qahrs_mul16su(c2, d)));
    return (int32_t)QAHRS_PGM_READ_U32(&s->c0) + (int32_t)hi16(qahrs_mul16u(d, slope));
}

/* sqrt(1 + (t / 2^16)^2) - 1 in Q0.17. */
static QAHRS_INLINE uint16_t hypm1_q17(uint16_t t)
{
    const struct hyp_seg *s = &hyp_tab[SEG(t)];
    uint16_t d = SEG_D(t);
    int16_t h2 = (int16_t)QAHRS_PGM_READ_U16(&s->h2);
    uint16_t h1 = QAHRS_PGM_READ_U16(&s->h1);
    uint16_t slope = (uint16_t)(h1 + (int16_t)hi16((uint32_t)qahrs_mul16su(h2, d)));
    return (uint16_t)(QAHRS_PGM_READ_U16(&s->h0) + hi16(qahrs_mul16u(d, slope)));
}

/* v >> n for any n (byte steps first: cheap on 8-bit parts). */
static QAHRS_OS_NOINLINE uint32_t shr32(uint32_t v, uint8_t n)
{
    if (n > 31) {
        return 0;
    }
    while (n >= 8) {
        v >>= 8;
        n = (uint8_t)(n - 8);
    }
    while (n) {
        v >>= 1;
        n--;
    }
    return v;
}

/* Upper 16 bits of a normalised (bit 31 set) value, rounded, saturated. */
static QAHRS_OS_NOINLINE uint16_t round_hi16(uint32_t v)
{
    uint16_t h = (uint16_t)(v >> 16);
    if ((v & 0x8000u) && h != 0xFFFFu) {
        h++;
    }
    return h;
}

/* One quaternion pair (x, y): angle atan2(y, x), length (16 bits + exponent). */
struct pair {
    int32_t ang;  /* angle units, [-pi, pi] */
    uint32_t len; /* length * 2^(k - 1), in [2^30, 2^31.5]; 0 for a zero pair */
    uint8_t k;    /* normalisation shift */
};

/* 16-bit half of pair_eval: m16 >= 0x8000 (or 0), n16 <= m16, octant bits 1 swap, 2 x<0, 4 y<0. */
static QAHRS_INLINE void pair_finish(uint16_t m16, uint16_t n16, uint8_t oct, struct pair *p)
{
    uint16_t t;
    int32_t a;
    if (n16 == m16) {
        t = 0xFFFFu;
        a = ANG_EIGHTH;
    } else {
        t = ratio_q16(n16, m16);
        a = atan_q16(t);
    }
    if (oct & 1u) {
        a = ANG_QUARTER - a;
    }
    if (oct & 2u) {
        a = ANG_HALF - a;
    }
    if (oct & 4u) {
        a = -a;
    }
    p->ang = a;
    /* m16 (1 + g / 2^17) 2^15 = m16 2^15 + m16 g / 4 (written to avoid a 15-step shift) */
    p->len = (((uint32_t)m16 << 16) >> 1) + (qahrs_mul16u(m16, hypm1_q17(t)) >> 2);
}

static QAHRS_NOINLINE void pair_eval(int32_t y, int32_t x, struct pair *p)
{
    uint32_t mx, mn;
    uint8_t oct = 0, k = 0;
    if (x < 0) {
        mx = 0u - (uint32_t)x;
        oct = 2u;
    } else {
        mx = (uint32_t)x;
    }
    if (y < 0) {
        mn = 0u - (uint32_t)y;
        oct |= 4u;
    } else {
        mn = (uint32_t)y;
    }
    if (mn > mx) {
        uint32_t tmp = mx;
        mx = mn;
        mn = tmp;
        oct |= 1u;
    }
    if (mx == 0) {
        p->ang = 0;
        p->len = 0;
        p->k = 0xFF;
        return;
    }
    while (mx < 0x01000000UL) {
        mx <<= 8;
        mn <<= 8;
        k = (uint8_t)(k + 8);
    }
    while (!(mx & 0x80000000UL)) {
        mx <<= 1;
        mn <<= 1;
        k++;
    }
    p->k = k;
    pair_finish(round_hi16(mx), round_hi16(mn), oct, p);
}

/* Wrap an angle in [-2 pi, 2 pi] to [-pi, pi). */
static QAHRS_OS_NOINLINE int32_t wrap(int32_t a)
{
    if (a >= ANG_HALF) {
        a -= ANG_TURN;
    } else if (a < -ANG_HALF) {
        a += ANG_TURN;
    }
    return a;
}

/* Roll, pitch, yaw in angle units (2^-21 rad); roll, yaw in [-pi, pi), pitch in
 * [-pi/2, pi/2] (ANG_QUARTER). */
static void euler_units(const qahrs_quat_t *q, int32_t ang[3])
{
    struct pair d, s;
    /* Pair sums in modular arithmetic: exact for any |q| <= sqrt(2) (no overflow for unit q). */
    int32_t w = q->w, x = q->x, y = q->y, z = q->z;
    pair_eval((int32_t)((uint32_t)z - (uint32_t)x), (int32_t)((uint32_t)w + (uint32_t)y), &d);
    pair_eval((int32_t)((uint32_t)z + (uint32_t)x), (int32_t)((uint32_t)w - (uint32_t)y), &s);

    uint32_t u = d.len, v = s.len;
    if (d.k < s.k) {
        v = shr32(v, (uint8_t)(s.k - d.k));
    } else if (s.k < d.k) {
        u = shr32(u, (uint8_t)(d.k - s.k));
    }
    if (v == 0 && u == 0) { /* zero quaternion: no orientation */
        ang[0] = ang[1] = ang[2] = 0;
        return;
    }
    {
        /* pitch = 2 atan((u - v) / (u + v)); the larger of u, v is >= 2^30, so (u + v) / 2 is in
         * [2^29, 2^31.5) and needs at most two left shifts to be normalised. */
        uint32_t sum = (u >> 1) + (v >> 1);
        uint32_t dif = u > v ? (u - v) >> 1 : (v - u) >> 1;
        uint16_t s16, d16;
        while (!(sum & 0x80000000UL)) {
            sum <<= 1;
            dif <<= 1;
        }
        s16 = round_hi16(sum);
        d16 = round_hi16(dif);
        if (d16 >= s16) {
            /* Gimbal lock: the short pair is below 2^-17 of the long one (|pitch| within about
             * 0.001 deg of 90). Pitch is exactly +-90 deg; only yaw - roll = 2 d (pitch +90) or
             * yaw + roll = 2 s (pitch -90) is defined: roll = 0 and yaw takes all of it. */
            ang[0] = 0;
            if (u > v) {
                ang[1] = ANG_QUARTER;
                ang[2] = wrap(2 * d.ang);
            } else {
                ang[1] = -ANG_QUARTER;
                ang[2] = wrap(2 * s.ang);
            }
            return;
        }
        {
            int32_t p = 2 * atan_q16(ratio_q16(d16, s16));
            ang[1] = u > v ? p : -p;
        }
    }
    ang[0] = wrap(s.ang - d.ang);
    ang[2] = wrap(s.ang + d.ang);
}

/* angle units -> Q16.16 radians: round(a / 2^5); pitch at +-ANG_QUARTER gives exactly
 * +-102944 = round(pi/2 2^16). */
static QAHRS_INLINE fix16_t units_to_rad(int32_t a)
{
    return (fix16_t)((a + 16) >> 5);
}

/*
 * angle units -> Q16.16 degrees: a 180/pi 2^16 / 2^21 = a (1 + (51806 - c) / 2^16), c = 0.2436,
 * with a = ah 2^16 + al (|ah| <= 101):
 *   a + ah 51806 + round(al 51806 / 2^16) - round(ah c),  ah c ~ (ah 62) / 2^8,
 * within 1.4 LSB of the exact value over [-pi, pi] (two 16 x 16 products, one 8-bit).
 */
static QAHRS_INLINE fix16_t units_to_deg(int32_t a)
{
    int16_t ah = (int16_t)(a >> 16);
    uint16_t al = (uint16_t)a;
    int32_t d = a + qahrs_mul16su(ah, 51806u) + (int32_t)hi16(qahrs_mul16u(al, 51806u) + 0x8000u) -
                (int32_t)((int16_t)(ah * 62 + 128) >> 8);
    /* the 1.4 LSB may step over +-180 deg: keep the documented range */
    if (d > 180L * 65536L) {
        d = 180L * 65536L;
    } else if (d < -180L * 65536L) {
        d = -180L * 65536L;
    }
    return (fix16_t)d;
}

void qahrs_quat_to_euler(const qahrs_quat_t *q, qahrs_euler_t *out)
{
    int32_t a[3];
    euler_units(q, a);
    out->roll = units_to_rad(a[0]);
    out->pitch = units_to_rad(a[1]);
    out->yaw = units_to_rad(a[2]);
}

void qahrs_quat_to_euler_deg(const qahrs_quat_t *q, qahrs_euler_t *out)
{
    int32_t a[3];
    euler_units(q, a);
    out->roll = units_to_deg(a[0]);
    /* +-pi/2 in Q11.21 is 0.6 LSB short of 90 deg: the lock value is set exactly */
    out->pitch = a[1] == ANG_QUARTER    ? (fix16_t)(90L * 65536L)
                 : a[1] == -ANG_QUARTER ? (fix16_t)(-90L * 65536L)
                                        : units_to_deg(a[1]);
    out->yaw = units_to_deg(a[2]);
}

/* 2 (ab + cd) and 2 (ab - cd) in Q2.30, modular (no signed overflow for any input). */
static qahrs_q30_t twice_sum(int32_t ab, int32_t cd)
{
    return (qahrs_q30_t)(((uint32_t)ab + (uint32_t)cd) << 1);
}

static qahrs_q30_t twice_dif(int32_t ab, int32_t cd)
{
    return (qahrs_q30_t)(((uint32_t)ab - (uint32_t)cd) << 1);
}

void qahrs_quat_to_matrix(const qahrs_quat_t *q, qahrs_q30_t r[9])
{
    int32_t w = q->w, x = q->x, y = q->y, z = q->z;
    int32_t xx = qahrs_mul_q30(x, x), yy = qahrs_mul_q30(y, y), zz = qahrs_mul_q30(z, z);
    int32_t xy = qahrs_mul_q30(x, y), xz = qahrs_mul_q30(x, z), yz = qahrs_mul_q30(y, z);
    int32_t wx = qahrs_mul_q30(w, x), wy = qahrs_mul_q30(w, y), wz = qahrs_mul_q30(w, z);
    r[0] = (qahrs_q30_t)((uint32_t)QAHRS_Q30_ONE - (uint32_t)twice_sum(yy, zz));
    r[1] = twice_dif(xy, wz);
    r[2] = twice_sum(xz, wy);
    r[3] = twice_sum(xy, wz);
    r[4] = (qahrs_q30_t)((uint32_t)QAHRS_Q30_ONE - (uint32_t)twice_sum(xx, zz));
    r[5] = twice_dif(yz, wx);
    r[6] = twice_dif(xz, wy);
    r[7] = twice_sum(yz, wx);
    r[8] = (qahrs_q30_t)((uint32_t)QAHRS_Q30_ONE - (uint32_t)twice_sum(xx, yy));
}

void qahrs_quat_gravity(const qahrs_quat_t *q, qahrs_q30_t up_sensor[3])
{
    /* Third row of R: R^T [0 0 1]. */
    int32_t w = q->w, x = q->x, y = q->y, z = q->z;
    int32_t xx = qahrs_mul_q30(x, x), yy = qahrs_mul_q30(y, y);
    up_sensor[0] = twice_dif(qahrs_mul_q30(x, z), qahrs_mul_q30(w, y));
    up_sensor[1] = twice_sum(qahrs_mul_q30(y, z), qahrs_mul_q30(w, x));
    up_sensor[2] = (qahrs_q30_t)((uint32_t)QAHRS_Q30_ONE - (uint32_t)twice_sum(xx, yy));
}
