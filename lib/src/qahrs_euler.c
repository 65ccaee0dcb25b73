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
 * Pitch can never leave [-90, 90] deg. In gimbal lock (one pair shorter than 2^-16 of the other)
 * pitch is exactly +-90 deg, roll is 0 and yaw carries the whole rotation about the vertical.
 *
 * atan2 on 8-bit parts
 * --------------------
 * Octant reduction to t = min/max in [0, 1] (Q0.16), with min/max from a 128-entry reciprocal
 * table and one Newton step (three 16 x 16 products, no division), then atan(t) from 32
 * quadratic segments (two 16 x 16 products). Angles are kept in binary units (2^23 per turn:
 * 2^20 = 45 deg), so wrapping is an integer add and degrees are an exact multiply by 45/16.
 * The tables come from tests/conv/gen_euler_tables.py.
 */
#include "qahrs/qahrs_euler.h"

#include "qahrs/qahrs_port.h"

/* Angle unit: 2^23 per turn. */
#define ANG_EIGHTH  ((int32_t)1 << 20)
#define ANG_QUARTER ((int32_t)1 << 21)
#define ANG_HALF    ((int32_t)1 << 22)
#define ANG_TURN    ((int32_t)1 << 23)

struct atan_seg {
    uint32_t c0; /* atan at the segment start, angle units */
    uint16_t c1; /* slope, angle units per t-LSB, x 2^11 */
    int16_t c2;  /* curvature, angle units per t-LSB^2, x 2^27 */
};

struct hyp_seg {
    uint16_t h0; /* sqrt(1 + t^2) - 1 at the segment start, Q0.17 */
    uint16_t h1; /* slope per t-LSB, x 2^15 (of the Q0.17 value) */
    int16_t h2;  /* curvature per t-LSB^2, x 2^30 */
};

static const uint16_t QAHRS_PROGMEM recip_tab[128] = {
    65282u, 64778u, 64281u, 63793u, 63311u, 62837u, 62370u, 61909u,
    61456u, 61009u, 60568u, 60134u, 59706u, 59284u, 58868u, 58458u,
    58053u, 57654u, 57261u, 56873u, 56490u, 56112u, 55739u, 55371u,
    55008u, 54650u, 54296u, 53947u, 53602u, 53262u, 52926u, 52594u,
    52266u, 51942u, 51623u, 51307u, 50995u, 50687u, 50383u, 50082u,
    49785u, 49491u, 49201u, 48914u, 48630u, 48350u, 48073u, 47799u,
    47528u, 47260u, 46996u, 46734u, 46475u, 46219u, 45965u, 45715u,
    45467u, 45222u, 44980u, 44740u, 44502u, 44268u, 44035u, 43805u,
    43578u, 43352u, 43130u, 42909u, 42691u, 42474u, 42260u, 42049u,
    41839u, 41631u, 41426u, 41222u, 41020u, 40821u, 40623u, 40427u,
    40234u, 40041u, 39851u, 39663u, 39476u, 39291u, 39108u, 38927u,
    38747u, 38569u, 38392u, 38217u, 38044u, 37872u, 37702u, 37533u,
    37366u, 37200u, 37036u, 36873u, 36712u, 36552u, 36393u, 36236u,
    36080u, 35926u, 35773u, 35621u, 35470u, 35321u, 35173u, 35026u,
    34880u, 34736u, 34592u, 34450u, 34310u, 34170u, 34031u, 33894u,
    33757u, 33622u, 33488u, 33355u, 33222u, 33091u, 32961u, 32832u,
};
static const struct atan_seg QAHRS_PROGMEM atan_tab[32] = {
    {0UL, 41729u, -651},
    {41708UL, 41688u, -1947},
    {83334UL, 41567u, -3219},
    {124799UL, 41365u, -4455},
    {166025UL, 41086u, -5641},
    {206934UL, 40734u, -6764},
    {247456UL, 40311u, -7815},
    {287521UL, 39822u, -8785},
    {327068UL, 39272u, -9668},
    {366038UL, 38668u, -10459},
    {404378UL, 38014u, -11156},
    {442042UL, 37316u, -11758},
    {478990UL, 36581u, -12267},
    {515187UL, 35814u, -12683},
    {550604UL, 35020u, -13012},
    {585218UL, 34207u, -13257},
    {619011UL, 33378u, -13424},
    {651969UL, 32539u, -13519},
    {684085UL, 31694u, -13549},
    {715355UL, 30847u, -13519},
    {745780UL, 30001u, -13436},
    {775361UL, 29161u, -13306},
    {804107UL, 28330u, -13136},
    {832026UL, 27509u, -12930},
    {859131UL, 26700u, -12696},
    {885435UL, 25907u, -12437},
    {910953UL, 25129u, -12157},
    {935703UL, 24370u, -11862},
    {959702UL, 23628u, -11555},
    {982969UL, 22906u, -11240},
    {1005524UL, 22203u, -10918},
    {1027386UL, 21521u, -10593},
};
static const struct hyp_seg QAHRS_PROGMEM hyp_tab[32] = {
    {0u, 0u, 16377},
    {64u, 2048u, 16329},
    {256u, 4089u, 16234},
    {575u, 6119u, 16094},
    {1020u, 8131u, 15909},
    {1590u, 10120u, 15683},
    {2284u, 12081u, 15419},
    {3099u, 14008u, 15121},
    {4034u, 15899u, 14791},
    {5085u, 17748u, 14434},
    {6251u, 19552u, 14054},
    {7528u, 21309u, 13655},
    {8913u, 23016u, 13240},
    {10403u, 24671u, 12815},
    {11995u, 26273u, 12381},
    {13686u, 27821u, 11943},
    {15471u, 29314u, 11504},
    {17348u, 30752u, 11066},
    {19313u, 32135u, 10631},
    {21363u, 33464u, 10203},
    {23494u, 34739u, 9782},
    {25704u, 35962u, 9370},
    {27988u, 37133u, 8969},
    {30344u, 38254u, 8579},
    {32768u, 39326u, 8202},
    {35258u, 40351u, 7837},
    {37810u, 41331u, 7486},
    {40423u, 42266u, 7148},
    {43092u, 43160u, 6823},
    {45816u, 44012u, 6512},
    {48593u, 44826u, 6215},
    {51418u, 45603u, 5930},
};

/* t = mn / mx in Q0.16 (saturated at 0xFFFF), for 0 <= mn <= mx and mx >= 0x8000. */
static uint16_t ratio_q16(uint16_t mn, uint16_t mx)
{
    uint16_t r0 = QAHRS_PGM_READ_U16(&recip_tab[(uint8_t)((mx >> 8) & 0x7Fu)]); /* ~2^31/mx */
    uint32_t t0 = (uint32_t)mn * (uint32_t)r0;                  /* t (1 + e) 2^31 */
    int32_t e = (int32_t)((uint32_t)mx * (uint32_t)r0 - 0x80000000UL); /* e 2^31, |e| < 2^-8 */
    /* Newton: t = t0 (1 - e), correction t0 e = (t0 / 2^16) (e 2^22) / 2^6 */
    int32_t corr = (int32_t)(uint16_t)(t0 >> 16) * (int32_t)(int16_t)(e >> 9);
    uint32_t t31 = t0 - (uint32_t)(corr >> 6);
    t31 = (t31 + 0x4000u) >> 15;
    return t31 > 0xFFFFu ? (uint16_t)0xFFFFu : (uint16_t)t31;
}

/* atan(t / 2^16) in angle units, [0, 2^20]. */
static int32_t atan_q16(uint16_t t)
{
    const struct atan_seg *s = &atan_tab[t >> 11];
    uint16_t d = t & 0x07FFu;
    int16_t c2 = (int16_t)QAHRS_PGM_READ_U16(&s->c2);
    uint16_t c1 = QAHRS_PGM_READ_U16(&s->c1);
    uint16_t slope = (uint16_t)(c1 + (int16_t)(((int32_t)c2 * (int32_t)d) >> 16));
    return (int32_t)QAHRS_PGM_READ_U32(&s->c0) + (int32_t)(((uint32_t)d * slope) >> 11);
}

/* sqrt(1 + (t / 2^16)^2) - 1 in Q0.17. */
static uint16_t hypm1_q17(uint16_t t)
{
    const struct hyp_seg *s = &hyp_tab[t >> 11];
    uint16_t d = t & 0x07FFu;
    int16_t h2 = (int16_t)QAHRS_PGM_READ_U16(&s->h2);
    uint16_t h1 = QAHRS_PGM_READ_U16(&s->h1);
    uint16_t slope = (uint16_t)(h1 + (int16_t)(((int32_t)h2 * (int32_t)d) >> 15));
    return (uint16_t)(QAHRS_PGM_READ_U16(&s->h0) + (uint16_t)(((uint32_t)d * slope) >> 15));
}

/* Upper 16 bits of a normalised (bit 31 set) value, rounded, saturated. */
static uint16_t round_hi16(uint32_t v)
{
    uint16_t h = (uint16_t)(v >> 16);
    if ((v & 0x8000u) && h != 0xFFFFu) {
        h++;
    }
    return h;
}

/* One quaternion pair (x, y): angle atan2(y, x), length (16 bits + exponent). */
struct pair {
    int32_t ang;  /* angle units, (-2^22, 2^22] */
    uint32_t len; /* length * 2^(k - 1), in [2^30, 2^31.5]; 0 for a zero pair */
    uint8_t k;    /* normalisation shift */
};

static void pair_eval(int32_t y, int32_t x, struct pair *p)
{
    uint32_t ax = x < 0 ? 0u - (uint32_t)x : (uint32_t)x;
    uint32_t ay = y < 0 ? 0u - (uint32_t)y : (uint32_t)y;
    uint32_t mx, mn;
    uint8_t swap = ay > ax;
    uint8_t k = 0;
    if (swap) {
        mx = ay;
        mn = ax;
    } else {
        mx = ax;
        mn = ay;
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
        k += 8;
    }
    while (!(mx & 0x80000000UL)) {
        mx <<= 1;
        mn <<= 1;
        k++;
    }
    {
        uint16_t m16 = round_hi16(mx);
        uint16_t n16 = round_hi16(mn);
        uint16_t t = (n16 == m16) ? (uint16_t)0xFFFFu : ratio_q16(n16, m16);
        int32_t a = (n16 == m16) ? ANG_EIGHTH : atan_q16(t);
        if (swap) {
            a = ANG_QUARTER - a;
        }
        if (x < 0) {
            a = ANG_HALF - a;
        }
        if (y < 0) {
            a = -a;
        }
        p->ang = a;
        p->len = ((uint32_t)m16 << 15) + (((uint32_t)m16 * hypm1_q17(t)) >> 2);
        p->k = k;
    }
}

/* Wrap an angle in (-2 turns, 2 turns) to [-half, half). */
static int32_t wrap(int32_t a)
{
    while (a >= ANG_HALF) {
        a -= ANG_TURN;
    }
    while (a < -ANG_HALF) {
        a += ANG_TURN;
    }
    return a;
}

/* Roll, pitch, yaw in angle units (2^23 per turn); roll, yaw in [-2^22, 2^22), pitch in
 * [-2^21, 2^21]. */
static void euler_units(const qahrs_quat_t *q, int32_t ang[3])
{
    struct pair d, s;
    /* Pair sums in modular arithmetic: exact for any |q| <= sqrt(2) (no overflow for unit q). */
    int32_t w = q->w, x = q->x, y = q->y, z = q->z;
    pair_eval((int32_t)((uint32_t)z - (uint32_t)x), (int32_t)((uint32_t)w + (uint32_t)y), &d);
    pair_eval((int32_t)((uint32_t)z + (uint32_t)x), (int32_t)((uint32_t)w - (uint32_t)y), &s);

    uint32_t u = d.len, v = s.len;
    if (d.k < s.k) {
        uint8_t sh = (uint8_t)(s.k - d.k);
        v = sh > 31 ? 0 : v >> sh;
    } else if (s.k < d.k) {
        uint8_t sh = (uint8_t)(d.k - s.k);
        u = sh > 31 ? 0 : u >> sh;
    }
    if (v == 0 && u == 0) { /* zero quaternion: no orientation */
        ang[0] = ang[1] = ang[2] = 0;
        return;
    }
    if (v == 0) { /* pitch +90: only yaw - roll = 2 d is defined */
        ang[0] = 0;
        ang[1] = ANG_QUARTER;
        ang[2] = wrap(2 * d.ang);
        return;
    }
    if (u == 0) { /* pitch -90: only yaw + roll = 2 s is defined */
        ang[0] = 0;
        ang[1] = -ANG_QUARTER;
        ang[2] = wrap(2 * s.ang);
        return;
    }
    ang[0] = wrap(s.ang - d.ang);
    ang[2] = wrap(s.ang + d.ang);
    {
        /* pitch = 2 atan((u - v) / (u + v)); the larger of u, v is >= 2^30, so (u + v) / 2 is in
         * [2^29, 2^31.5) and needs at most two left shifts to be normalised. */
        uint32_t sum = (u >> 1) + (v >> 1);
        uint32_t dif = u > v ? (u - v) >> 1 : (v - u) >> 1;
        int32_t p;
        while (!(sum & 0x80000000UL)) {
            sum <<= 1;
            dif <<= 1;
        }
        {
            uint16_t s16 = round_hi16(sum), d16 = round_hi16(dif);
            p = (d16 >= s16) ? ANG_EIGHTH : atan_q16(ratio_q16(d16, s16));
        }
        p *= 2;
        ang[1] = u > v ? p : -p;
    }
}

/* angle units -> Q16.16 radians: a * 2 pi / 2^7 = a * K / 2^24, K = 2 pi 2^17 = 12 * 2^16 + 37118 */
static fix16_t units_to_rad(int32_t a)
{
    int16_t ah = (int16_t)(a >> 16);
    uint16_t al = (uint16_t)a;
    int32_t acc = (int32_t)ah * (int32_t)(12L * 65536L) + (int32_t)ah * (int32_t)37118L +
                  (int32_t)((uint32_t)al * 12u) +
                  (int32_t)(((uint32_t)al * (uint32_t)37118u) >> 16);
    return (fix16_t)((acc + 128) >> 8);
}

/* angle units -> Q16.16 degrees: a * 360 / 2^7 = a * 45 / 16 (exact but for the final rounding) */
static fix16_t units_to_deg(int32_t a)
{
    return (fix16_t)((a * 45 + 8) >> 4);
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
    out->pitch = units_to_deg(a[1]);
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
