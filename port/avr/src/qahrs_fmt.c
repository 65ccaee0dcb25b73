#include "qahrs_fmt.h"

uint8_t qahrs_fmt_u32(char *buf, uint32_t v)
{
    char tmp[10];
    uint8_t n = 0, i;
    do {
        tmp[n++] = (char)('0' + (uint8_t)(v % 10u));
        v /= 10u;
    } while (v != 0u);
    for (i = 0; i < n; i++) {
        buf[i] = tmp[n - 1u - i];
    }
    buf[n] = '\0';
    return n;
}

uint8_t qahrs_fmt_i32(char *buf, int32_t v)
{
    if (v < 0) {
        buf[0] = '-';
        return (uint8_t)(1u + qahrs_fmt_u32(buf + 1, (uint32_t)0u - (uint32_t)v));
    }
    return qahrs_fmt_u32(buf, (uint32_t)v);
}

/* no digit table: on the AVR a const table would take RAM */
static char hex_digit(uint8_t d)
{
    return (char)(d < 10u ? '0' + d : 'A' - 10 + d);
}

uint8_t qahrs_fmt_hex8(char *buf, uint8_t v)
{
    buf[0] = hex_digit((uint8_t)(v >> 4));
    buf[1] = hex_digit((uint8_t)(v & 15u));
    buf[2] = '\0';
    return 2;
}

uint8_t qahrs_fmt_q16(char *buf, int32_t v, uint8_t decimals)
{
    uint32_t mag, ip, frac, scale = 1u, f;
    uint8_t n = 0, i;
    if (decimals > 5u) {
        decimals = 5u;
    }
    for (i = 0; i < decimals; i++) { /* 10^decimals (a table would take RAM on the AVR) */
        scale *= 10u;
    }
    mag = v < 0 ? (uint32_t)0u - (uint32_t)v : (uint32_t)v;
    ip = mag >> 16;
    frac = mag & 0xFFFFu;
    /* fraction digits f = round(frac * 10^d / 2^16), half up on the magnitude. For d >= 1,
     * frac * 10^d / 2^16 = frac * (10^d / 2) / 2^15 and frac * 50000 < 2^32. */
    if (decimals == 0u) {
        f = (frac + 32768u) >> 16;
    } else {
        f = (frac * (scale / 2u) + 16384u) >> 15;
    }
    if (f >= scale) { /* rounded up into the integer part */
        ip += 1u;
        f -= scale;
    }
    if (v < 0 && (ip != 0u || f != 0u)) {
        buf[n++] = '-';
    }
    n = (uint8_t)(n + qahrs_fmt_u32(buf + n, ip));
    if (decimals > 0u) {
        /* f < 10^d: 10^d + f is "1" and exactly d digits; the "1" becomes the point */
        i = qahrs_fmt_u32(buf + n, scale + f);
        buf[n] = '.';
        n = (uint8_t)(n + i);
    }
    return n;
}
