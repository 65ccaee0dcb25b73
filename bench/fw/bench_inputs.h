/* Untimed input conversions shared by the op groups: raw LSM9DS1 counts of the trajectory to the
 * physical inputs of the filters (gyro rad/s, accel g, mag gauss), fixed (Q16.16) and float. */
#ifndef BENCH_INPUTS_H
#define BENCH_INPUTS_H

#include <stdint.h>

#include "bench_traj.h"

#define BENCH_PI 3.14159265358979
/* Q8.24 LSB sizes, so raw * k fits int32 and (raw * k) >> 8 is Q16.16 */
#define BENCH_K24_GYRO ((int32_t)(BENCH_GYRO_LSB_DPS * BENCH_PI / 180.0 * 16777216.0 + 0.5))
#define BENCH_K24_ACCEL ((int32_t)(BENCH_ACCEL_LSB_G * 16777216.0 + 0.5))
#define BENCH_K24_MAG ((int32_t)(BENCH_MAG_LSB_GAUSS * 16777216.0 + 0.5))

static inline void bench_q16_from_raw(const int16_t raw[3], int32_t k24, int32_t out[3])
{
    for (uint8_t i = 0; i < 3; i++) {
        out[i] = ((int32_t)raw[i] * k24 + 128) >> 8;
    }
}

static inline void bench_flt_from_raw(const int16_t raw[3], float lsb, float out[3])
{
    for (uint8_t i = 0; i < 3; i++) {
        out[i] = (float)raw[i] * lsb;
    }
}

#endif
