/* Shared helpers for the core tests (host only). */
#ifndef CORE_TEST_UTIL_H
#define CORE_TEST_UTIL_H

#include <math.h>
#include <stdint.h>

#include "qahrs/qahrs_types.h"

/* double -> Q16.16, rounded to nearest, saturated */
static inline fix16_t dbl_to_fix16(double x)
{
    double r = floor(x * 65536.0 + 0.5);
    if (r > 2147483647.0) {
        r = 2147483647.0;
    }
    if (r < -2147483648.0) {
        r = -2147483648.0;
    }
    return (fix16_t)r;
}

static inline double f16_to_dbl(fix16_t x)
{
    return (double)x / 65536.0;
}

static inline double q30_to_dbl(int32_t x)
{
    return (double)x / 1073741824.0;
}

static inline int32_t dbl_to_q30(double x)
{
    return (int32_t)floor(x * 1073741824.0 + 0.5);
}

static inline void vec_from_dbl(const double v[3], qahrs_vec3_t *o)
{
    o->x = dbl_to_fix16(v[0]);
    o->y = dbl_to_fix16(v[1]);
    o->z = dbl_to_fix16(v[2]);
}

static inline void vec_to_dbl(const qahrs_vec3_t *v, double o[3])
{
    o[0] = f16_to_dbl(v->x);
    o[1] = f16_to_dbl(v->y);
    o[2] = f16_to_dbl(v->z);
}

/* angle in degrees between two attitudes given as w,x,y,z arrays (sign of q ignored) */
static inline double quat_angle_deg(const double a[4], const double b[4])
{
    double na = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2] + a[3] * a[3]);
    double nb = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2] + b[3] * b[3]);
    double d = fabs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]) / (na * nb);
    if (d > 1.0) {
        d = 1.0;
    }
    /* 2 acos(d) is ill-conditioned near 0: use 2 atan2(|a x b|-ish, d) via the sine part */
    double c[4] = {a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3],
                   -a[0] * b[1] + a[1] * b[0] - a[2] * b[3] + a[3] * b[2],
                   -a[0] * b[2] + a[1] * b[3] + a[2] * b[0] - a[3] * b[1],
                   -a[0] * b[3] - a[1] * b[2] + a[2] * b[1] + a[3] * b[0]};
    double s = sqrt(c[1] * c[1] + c[2] * c[2] + c[3] * c[3]);
    return 2.0 * atan2(s, fabs(c[0])) * 180.0 / 3.14159265358979323846;
}

static inline void quat_fix_to_dbl(const qahrs_quat_t *q, double o[4])
{
    o[0] = q30_to_dbl(q->w);
    o[1] = q30_to_dbl(q->x);
    o[2] = q30_to_dbl(q->y);
    o[3] = q30_to_dbl(q->z);
}

#endif
