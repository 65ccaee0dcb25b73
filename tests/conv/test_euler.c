/*
 * qahrs_euler: quaternion -> roll/pitch/yaw, rotation matrix, gravity, against double precision.
 *
 * Reference: the Q2.30 input quaternion converted back to double, normalised, and converted with
 * the textbook ZYX formulas (roll = atan2(r32, r33), pitch = atan2(-r31, hypot(r32, r33)),
 * yaw = atan2(r21, r11)). So the figures measure the conversion alone, not input quantisation.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <math.h>
#include <stdlib.h>
#include <cmocka.h>

#include "qahrs/qahrs_euler.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define DEG      (180.0 / M_PI)
#define GOAL_DEG 0.01

static uint64_t rng_s = 0x9E3779B97F4A7C15ull;
static double urand(void) /* [0, 1) */
{
    rng_s ^= rng_s << 13;
    rng_s ^= rng_s >> 7;
    rng_s ^= rng_s << 17;
    return (double)(rng_s >> 11) / 9007199254740992.0;
}
static double nrand(void)
{
    double a = urand(), b = urand();
    return sqrt(-2.0 * log(a + 1e-300)) * cos(2.0 * M_PI * b);
}

static int32_t to_q30(double v)
{
    return (int32_t)llround(v * 1073741824.0);
}

/* q = qz(yaw) qy(pitch) qx(roll), radians; returned quantised to Q2.30. */
static qahrs_quat_t quat_from_euler(double r, double p, double y)
{
    double cr = cos(r / 2), sr = sin(r / 2), cp = cos(p / 2), sp = sin(p / 2);
    double cy = cos(y / 2), sy = sin(y / 2);
    qahrs_quat_t q;
    q.w = to_q30(cy * cp * cr + sy * sp * sr);
    q.x = to_q30(cy * cp * sr - sy * sp * cr);
    q.y = to_q30(cy * sp * cr + sy * cp * sr);
    q.z = to_q30(sy * cp * cr - cy * sp * sr);
    return q;
}

static void ref_matrix(const qahrs_quat_t *qi, double m[9])
{
    double w = qi->w / 1073741824.0, x = qi->x / 1073741824.0;
    double y = qi->y / 1073741824.0, z = qi->z / 1073741824.0;
    double n = sqrt(w * w + x * x + y * y + z * z);
    w /= n, x /= n, y /= n, z /= n;
    m[0] = 1 - 2 * (y * y + z * z), m[1] = 2 * (x * y - w * z), m[2] = 2 * (x * z + w * y);
    m[3] = 2 * (x * y + w * z), m[4] = 1 - 2 * (x * x + z * z), m[5] = 2 * (y * z - w * x);
    m[6] = 2 * (x * z - w * y), m[7] = 2 * (y * z + w * x), m[8] = 1 - 2 * (x * x + y * y);
}

static void ref_euler(const qahrs_quat_t *q, double e[3])
{
    double m[9];
    ref_matrix(q, m);
    e[0] = atan2(m[7], m[8]);
    e[1] = atan2(-m[6], hypot(m[7], m[8]));
    e[2] = atan2(m[3], m[0]);
}

static double wrap_deg(double a)
{
    a = fmod(a, 360.0);
    if (a > 180.0)
        a -= 360.0;
    if (a <= -180.0)
        a += 360.0;
    return a;
}

struct err {
    double max_deg[3], max_rad_deg[3];
    long n;
    double worst_at[3][3];
};

static void check_one(const qahrs_quat_t *q, struct err *e)
{
    double ref[3];
    qahrs_euler_t d, r;
    ref_euler(q, ref);
    qahrs_quat_to_euler_deg(q, &d);
    qahrs_quat_to_euler(q, &r);
    fix16_t dv[3] = {d.roll, d.pitch, d.yaw}, rv[3] = {r.roll, r.pitch, r.yaw};
    for (int i = 0; i < 3; i++) {
        double ed = fabs(wrap_deg(dv[i] / 65536.0 - ref[i] * DEG));
        double er = fabs(wrap_deg((rv[i] / 65536.0 - ref[i]) * DEG));
        if (ed > e->max_deg[i]) {
            e->max_deg[i] = ed;
            for (int j = 0; j < 3; j++)
                e->worst_at[i][j] = ref[j] * DEG;
        }
        if (er > e->max_rad_deg[i])
            e->max_rad_deg[i] = er;
    }
    e->n++;
}

static void report(const char *what, const struct err *e)
{
    static const char *nm[3] = {"roll", "pitch", "yaw"};
    printf("%s: %ld orientations\n", what, e->n);
    for (int i = 0; i < 3; i++) {
        printf("  %-5s max error %.6f deg (degree output), %.6f deg (radian output); worst at "
               "r/p/y = %.3f %.3f %.3f\n",
               nm[i], e->max_deg[i], e->max_rad_deg[i], e->worst_at[i][0], e->worst_at[i][1],
               e->worst_at[i][2]);
    }
}

static void assert_goal(const struct err *e)
{
    for (int i = 0; i < 3; i++) {
        assert_true(e->max_deg[i] <= GOAL_DEG);
        assert_true(e->max_rad_deg[i] <= GOAL_DEG);
    }
}

/* Every roll and yaw in 2 deg steps, pitch in 1 deg steps plus the approach to +-89.9 deg. */
static void test_euler_dense_grid_within_0p01_deg(void **state)
{
    (void)state;
    static const double extra_p[] = {-89.9, -89.8, -89.5, -89.25, 89.25, 89.5, 89.8, 89.9};
    struct err e = {0};
    for (int ip = -89 - 8; ip <= 89; ip++) {
        double p = ip < -89 ? extra_p[ip + 97] : (double)ip;
        for (int ir = -180; ir < 180; ir += 2) {
            for (int iy = -180; iy < 180; iy += 2) {
                /* offsets keep the grid off the exact octant boundaries as well as on them */
                double off = (ir & 2) ? 0.0 : 0.37;
                qahrs_quat_t q = quat_from_euler((ir + off) / DEG, p / DEG, (iy + off) / DEG);
                check_one(&q, &e);
            }
        }
    }
    report("dense grid (roll, yaw 2 deg; pitch 1 deg and +-89.25..89.9)", &e);
    assert_goal(&e);
}

/* Uniformly random unit quaternions (either sign), away from |pitch| > 89.9 deg. */
static void test_euler_random_orientations_within_0p01_deg(void **state)
{
    (void)state;
    struct err e = {0};
    for (int i = 0; i < 1000000; i++) {
        double v[4], n = 0;
        for (int j = 0; j < 4; j++) {
            v[j] = nrand();
            n += v[j] * v[j];
        }
        n = sqrt(n);
        qahrs_quat_t q = {to_q30(v[0] / n), to_q30(v[1] / n), to_q30(v[2] / n), to_q30(v[3] / n)};
        double ref[3];
        ref_euler(&q, ref);
        if (fabs(ref[1] * DEG) > 89.9)
            continue;
        check_one(&q, &e);
    }
    report("random unit quaternions", &e);
    assert_goal(&e);
}

/* The result does not depend on the quaternion's sign or (moderately) on its norm. */
static void test_euler_sign_and_norm_invariant(void **state)
{
    (void)state;
    struct err e = {0};
    for (int i = 0; i < 200000; i++) {
        double r = (urand() * 2 - 1) * M_PI, p = (urand() * 2 - 1) * 89.9 / DEG;
        double y = (urand() * 2 - 1) * M_PI, s = (i & 1 ? -1.0 : 1.0) * (0.7 + 0.65 * urand());
        qahrs_quat_t u = quat_from_euler(r, p, y);
        qahrs_quat_t q = {to_q30(u.w / 1073741824.0 * s), to_q30(u.x / 1073741824.0 * s),
                          to_q30(u.y / 1073741824.0 * s), to_q30(u.z / 1073741824.0 * s)};
        check_one(&q, &e);
    }
    report("negated and scaled (norm 0.7..1.35) quaternions", &e);
    assert_goal(&e);
}

/* Pitch never leaves [-90, 90] and reaches exactly +-90 in gimbal lock with finite roll/yaw,
 * and Rz(yaw) Ry(pitch) Rx(roll) still reproduces the rotation. */
static void test_euler_gimbal_lock_pitch_exactly_90_and_rotation_kept(void **state)
{
    (void)state;
    const fix16_t p90_deg = 90 * 65536, p90_rad = 102944; /* round(pi/2 * 2^16) */
    double worst = 0;
    for (int sgn = -1; sgn <= 1; sgn += 2) {
        for (int ir = -180; ir < 180; ir += 5) {
            for (int iy = -180; iy < 180; iy += 5) {
                qahrs_quat_t q = quat_from_euler(ir / DEG, sgn * M_PI / 2, iy / DEG);
                qahrs_euler_t d, r;
                qahrs_quat_to_euler_deg(&q, &d);
                qahrs_quat_to_euler(&q, &r);
                assert_int_equal(d.pitch, sgn * p90_deg);
                assert_int_equal(r.pitch, sgn * p90_rad);
                assert_int_equal(d.roll, 0); /* the documented lock convention */
                assert_int_equal(r.roll, 0);
                assert_true(d.roll >= -180 * 65536 && d.roll <= 180 * 65536);
                assert_true(d.yaw >= -180 * 65536 && d.yaw <= 180 * 65536);
                /* In lock only yaw - sgn*roll is observable: compare it with the truth. */
                double got = d.yaw / 65536.0 - sgn * d.roll / 65536.0;
                double want = iy - sgn * ir;
                double err = fabs(wrap_deg(got - want));
                if (err > worst)
                    worst = err;
                /* radian output agrees with the degree output */
                assert_true(fabs(wrap_deg(r.yaw / 65536.0 * DEG - d.yaw / 65536.0)) < 0.002);
                assert_true(fabs(wrap_deg(r.roll / 65536.0 * DEG - d.roll / 65536.0)) < 0.002);
            }
        }
    }
    printf("gimbal lock: pitch exactly +-90; max error of yaw -+ roll %.6f deg\n", worst);
    assert_true(worst <= GOAL_DEG);

    /* Approaching the lock, pitch is monotone, within [-90, 90] and never jumps past it. */
    for (int sgn = -1; sgn <= 1; sgn += 2) {
        fix16_t prev = 0;
        for (int i = 0; i <= 2000; i++) {
            double p = sgn * (89.0 + i * 0.0005);
            qahrs_quat_t q = quat_from_euler(0.3, p / DEG, -1.1);
            qahrs_euler_t d;
            qahrs_quat_to_euler_deg(&q, &d);
            assert_true(d.pitch <= p90_deg && d.pitch >= -p90_deg);
            if (i > 0)
                assert_true(sgn > 0 ? d.pitch >= prev : d.pitch <= prev);
            prev = d.pitch;
        }
        assert_int_equal(prev, sgn * p90_deg);
    }
}

/* Hand-checked orientations: identity, the axes, exact octant boundaries, both signs of 180. */
static void test_euler_special_orientations(void **state)
{
    (void)state;
    static const double cases[][3] = {
        {0, 0, 0},      {90, 0, 0},     {-90, 0, 0},    {0, 45, 0},   {0, -45, 0},  {0, 0, 90},
        {0, 0, -90},    {0, 0, 45},     {0, 0, 135},    {0, 0, -135}, {45, 45, 45}, {-45, -45, -45},
        {179.99, 0, 0}, {0, 0, 179.99}, {30, 60, -150}, {180, 0, 0},  {0, 0, 180},
    };
    struct err e = {0};
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        qahrs_quat_t q = quat_from_euler(cases[i][0] / DEG, cases[i][1] / DEG, cases[i][2] / DEG);
        check_one(&q, &e);
    }
    report("special orientations", &e);
    assert_goal(&e);
    /* identity gives exact zeros */
    qahrs_quat_t id = {1 << 30, 0, 0, 0};
    qahrs_euler_t d;
    qahrs_quat_to_euler_deg(&id, &d);
    assert_int_equal(d.roll, 0);
    assert_int_equal(d.pitch, 0);
    assert_int_equal(d.yaw, 0);
    /* zero quaternion: defined, all zero */
    qahrs_quat_t zq = {0, 0, 0, 0};
    qahrs_quat_to_euler_deg(&zq, &d);
    assert_int_equal(d.roll, 0);
    assert_int_equal(d.pitch, 0);
    assert_int_equal(d.yaw, 0);
}

/* Any bit pattern (also far from unit, or INT32_MIN components) is defined behaviour under UBSan
 * and gives angles in range: roll, yaw in [-180, 180] (+180 only by rounding), pitch in [-90, 90].
 */
static void test_euler_arbitrary_input_stays_in_range(void **state)
{
    (void)state;
    for (int i = 0; i < 300000; i++) {
        qahrs_quat_t q;
        int32_t *c = &q.w;
        for (int j = 0; j < 4; j++) {
            uint32_t v = (uint32_t)(rng_s >> 32);
            urand();
            c[j] = (int32_t)(i % 7 == 0 ? (v & 1 ? 0x80000000u : 0x7FFFFFFFu) : v >> (i % 31));
            if (i % 5 == 0 && (v & 2))
                c[j] = -(c[j] / 2);
        }
        qahrs_euler_t d, r;
        qahrs_quat_to_euler_deg(&q, &d);
        qahrs_quat_to_euler(&q, &r);
        assert_true(d.roll >= -180 * 65536 && d.roll <= 180 * 65536);
        assert_true(d.yaw >= -180 * 65536 && d.yaw <= 180 * 65536);
        assert_true(d.pitch >= -90 * 65536 && d.pitch <= 90 * 65536);
        assert_true(r.pitch >= -102944 && r.pitch <= 102944);
        assert_true(r.roll >= -205888 && r.roll <= 205887);
        assert_true(r.yaw >= -205888 && r.yaw <= 205887);
        qahrs_q30_t m[9], g[3];
        qahrs_quat_to_matrix(&q, m);
        qahrs_quat_gravity(&q, g);
    }
}

static void test_matrix_and_gravity_match_double(void **state)
{
    (void)state;
    double worst = 0, worst_g = 0;
    for (int i = 0; i < 200000; i++) {
        double v[4], n = 0;
        for (int j = 0; j < 4; j++) {
            v[j] = nrand();
            n += v[j] * v[j];
        }
        n = sqrt(n);
        qahrs_quat_t q = {to_q30(v[0] / n), to_q30(v[1] / n), to_q30(v[2] / n), to_q30(v[3] / n)};
        double m[9];
        qahrs_q30_t r[9], g[3];
        ref_matrix(&q, m);
        qahrs_quat_to_matrix(&q, r);
        qahrs_quat_gravity(&q, g);
        for (int j = 0; j < 9; j++) {
            double e = fabs(r[j] / 1073741824.0 - m[j]);
            if (e > worst)
                worst = e;
        }
        for (int j = 0; j < 3; j++) {
            double e = fabs(g[j] / 1073741824.0 - m[6 + j]);
            if (e > worst_g)
                worst_g = e;
        }
    }
    printf("rotation matrix max element error %.3g (%.2f Q2.30 LSB); gravity %.3g\n", worst,
           worst * 1073741824.0, worst_g);
    assert_true(worst < 16.0 / 1073741824.0);
    assert_true(worst_g < 16.0 / 1073741824.0);
    /* gravity of a 90 deg roll: earth up is the sensor's -y... check against R^T e_z by hand */
    qahrs_quat_t q = quat_from_euler(M_PI / 2, 0, 0);
    qahrs_q30_t g[3];
    qahrs_quat_gravity(&q, g);
    assert_true(labs((long)g[0]) < 8 && labs((long)(g[1] - (1 << 30))) < 8 && labs((long)g[2]) < 8);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_euler_dense_grid_within_0p01_deg),
        cmocka_unit_test(test_euler_random_orientations_within_0p01_deg),
        cmocka_unit_test(test_euler_sign_and_norm_invariant),
        cmocka_unit_test(test_euler_gimbal_lock_pitch_exactly_90_and_rotation_kept),
        cmocka_unit_test(test_euler_special_orientations),
        cmocka_unit_test(test_euler_arbitrary_input_stays_in_range),
        cmocka_unit_test(test_matrix_and_gravity_match_double),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
