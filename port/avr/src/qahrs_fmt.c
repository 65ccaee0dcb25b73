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

uint8_t qahrs_fmt_hex8(char *buf, uint8_t v)
{
    static const char d[] = "0123456789ABCDEF";
    buf[0] = d[v >> 4];
    buf[1] = d[v & 15u];
    buf[2] = '\0';
    return 2;
}

uint8_t qahrs_fmt_q16(char *buf, int32_t v, uint8_t decimals)
{
    static const uint32_t pow10[6] = {1u, 10u, 100u, 1000u, 10000u, 100000u};
    uint32_t mag, ip, frac, scale, f;
    uint8_t n = 0, i;
    if (decimals > 5u) {
        decimals = 5u;
    }
    scale = pow10[decimals];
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
        buf[n++] = '.';
        for (i = decimals; i > 0u; i--) {
            buf[n + i - 1u] = (char)('0' + (uint8_t)(f % 10u));
            f /= 10u;
        }
        n = (uint8_t)(n + decimals);
        buf[n] = '\0';
    }
    return n;
}
