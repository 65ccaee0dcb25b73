#!/usr/bin/python3
"""Generate the PROGMEM tables of lib/src/qahrs_euler.c (paste the output there).
Run with /usr/bin/python3 (Debian numpy).

Formats (see qahrs_euler.c):
  reciprocal: r[i] = 2^32 / (32768 + 128 i) - 2^16 (257 x uint16, r[0] clamped to 65535),
              linearly interpolated: 2^32 / m - 2^16 within 1.5 units (3.8e-6 relative)
  atan:       t in Q0.16, 32 segments of 2048; a(t) = atan(t) * 2^21 (radians, Q11.21)
              a = c0 + ((d * (c1 + ((c2 * d) >> 16))) >> 16),  d = (t & 2047) << 5
  hypot:      g(t) = (sqrt(1 + t^2) - 1) * 2^17 (Q0.17), same segments
              g = h0 + ((d * (h1 + ((h2 * d) >> 16))) >> 16)
Only shifts by 16 appear: on AVR they are register moves (other 32-bit shifts are loops).
Each quadratic interpolates its function at the three Chebyshev nodes of the segment.
"""
import math

def cheb_quad(f, lo, w):
    # quadratic in d (0..w) through Chebyshev nodes of f(lo + d)
    import numpy as np
    nodes = [w / 2 * (1 - math.cos((2 * k + 1) * math.pi / 6)) for k in range(3)]
    A = np.array([[1, d, d * d] for d in nodes])
    b = np.array([f(lo + d) for d in nodes])
    return np.linalg.solve(A, b)

def main():
    out = []
    rec = []
    for i in range(257):
        r = min(65535, round(2 ** 32 / (32768 + 128 * i) - 65536))
        if i:
            assert 0 <= rec[-1] - r < 512
        rec.append(r)
    out.append("static const uint16_t QAHRS_PROGMEM recip_tab[257] = {")
    for i in range(0, 257, 8):
        out.append("    " + ", ".join("%du" % v for v in rec[i:i + 8]) + ",")
    out.append("};")

    A = lambda t: math.atan(t / 65536.0) * 2 ** 21
    H = lambda t: (math.sqrt(1 + (t / 65536.0) ** 2) - 1) * 2 ** 17
    at, hy = [], []
    for j in range(32):
        lo = 2048 * j
        c = cheb_quad(lambda d: A(lo + d / 32.0), 0, 65536)
        c0 = max(0, round(c[0])); c1 = min(65535, round(c[1] * 2 ** 16)); c2 = round(c[2] * 2 ** 32)
        assert 0 <= c0 <= round(math.pi / 4 * 2 ** 21) and 0 < c1 < 65536 and -32768 <= c2 <= 0, (c0, c1, c2)
        at.append((c0, c1, c2))
        h = cheb_quad(lambda d: H(lo + d / 32.0), 0, 65536)
        h0 = round(h[0]); h1 = round(h[1] * 2 ** 16); h2 = round(h[2] * 2 ** 32)
        assert 0 <= h0 < 65536 and 0 <= h1 < 65536 and 0 <= h2 < 32768, (h0, h1, h2)
        hy.append((h0, h1, h2))
    out.append("static const struct atan_seg QAHRS_PROGMEM atan_tab[32] = {")
    for c in at:
        out.append("    {%dUL, %du, %d}," % c)
    out.append("};")
    out.append("static const struct hyp_seg QAHRS_PROGMEM hyp_tab[32] = {")
    for c in hy:
        out.append("    {%du, %du, %d}," % c)
    out.append("};")
    print("\n".join(out))

main()
