/* Untimed input of the rest-path ops: a still sensor built from the bench trajectory, so that every
 * vector differs and the compiler cannot fold anything. Vector 0's accelerometer and field, a
 * constant gyro bias (the trajectory generator's 0.8 / -0.5 / 0.3 dps, in counts at 0.0175 dps),
 * and per-axis noise of -8..+7 counts taken from the low 4 bits of vector i's raw counts: gyro
 * +-0.14 dps, accel +-0.001 g, field +-0.0011 gauss, about the LSM9DS1's own noise and far inside
 * the tilt-heading filter's rest thresholds (2 deg/s, 0.05 g). A filter fed these samples detects
 * rest and completes bias blocks as on a real still sensor. */
#ifndef BENCH_REST_H
#define BENCH_REST_H

#include <stdint.h>
#include <string.h>

#include "bench.h"

static inline void bench_rest_raw(uint16_t i, int16_t g[3], int16_t a[3], int16_t m[3])
{
    static const int16_t bias_counts[3] = {46, -29, 17}; /* 0.8, -0.5, 0.3 dps */
    int16_t a0[3], m0[3];
    const bench_sample_t *s = bench_sample(0);
    memcpy(a0, s->a, sizeof a0);
    memcpy(m0, s->m, sizeof m0);
    s = bench_sample(i);
    for (uint8_t k = 0; k < 3; k++) {
        g[k] = (int16_t)(bias_counts[k] + (s->g[k] & 15) - 8);
        a[k] = (int16_t)(a0[k] + (s->a[k] & 15) - 8);
        m[k] = (int16_t)(m0[k] + (s->m[k] & 15) - 8);
    }
}

#endif
