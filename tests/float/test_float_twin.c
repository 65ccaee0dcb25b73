/* The float twin (qahrs_double / qahrs_float) against analytic answers and the simulator's truth.
 * Nothing here uses the fixed-point library: the double build is the reference for it. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <cmocka.h>

#include "qahrs_float.h"
#include "qahrs_sim.h"

#define PI  3.14159265358979323846
#define DEG (PI / 180.0)

static qahrs_sim_quat_t to_sim(const double q[4])
{
    qahrs_sim_quat_t r = {q[0], q[1], q[2], q[3]};
    return r;
}

static qahrs_sim_quat_t axis_angle(double x, double y, double z, double ang)
{
    double n = sqrt(x * x + y * y + z * z);
    qahrs_sim_quat_t r = {cos(ang / 2), sin(ang / 2) * x / n, sin(ang / 2) * y / n,
                          sin(ang / 2) * z / n};
    return r;
}

/* q of R = Rz(yaw) Ry(pitch) Rx(roll), built from elementary rotations */
static qahrs_sim_quat_t q_euler(double roll, double pitch, double yaw)
{
    return qahrs_sim_qmul(qahrs_sim_qmul(axis_angle(0, 0, 1, yaw), axis_angle(0, 1, 0, pitch)),
                          axis_angle(1, 0, 0, roll));
}

/* R = Rz(yaw) Ry(pitch) Rx(roll) by explicit matrix products (row-major) */
static void matrix_euler(double roll, double pitch, double yaw, double r[9])
{
    double cr = cos(roll), sr = sin(roll), cp = cos(pitch), sp = sin(pitch), cy = cos(yaw),
           sy = sin(yaw);
    double rz[9] = {cy, -sy, 0, sy, cy, 0, 0, 0, 1};
    double ry[9] = {cp, 0, sp, 0, 1, 0, -sp, 0, cp};
    double rx[9] = {1, 0, 0, 0, cr, -sr, 0, sr, cr};
    double t[9];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            t[3 * i + j] = 0;
            for (int k = 0; k < 3; k++) {
                t[3 * i + j] += rz[3 * i + k] * ry[3 * k + j];
            }
        }
    }
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            r[3 * i + j] = 0;
            for (int k = 0; k < 3; k++) {
                r[3 * i + j] += t[3 * i + k] * rx[3 * k + j];
            }
        }
    }
}

static double wrap_deg(double a)
{
    while (a > 180.0) {
        a -= 360.0;
    }
    while (a <= -180.0) {
        a += 360.0;
    }
    return a;
}

/* ---- pure gyro integration ---------------------------------------------------------------- */

/* beta = 0, constant rate about a fixed axis: each normalised first-order step is a rotation about
 * that axis by exactly 2 atan(|w| dt / 2), so after N steps the attitude is known in closed form. */
static void test_pure_gyro_constant_rate_matches_closed_form(void **state)
{
    (void)state;
    const double rates_hz[3] = {14.9, 119.0, 952.0};
    const double axis[3] = {0.3, -0.5, 0.81};
    double an = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
    for (int r = 0; r < 3; r++) {
        const double w = 200.0 * DEG; /* rad/s */
        qahrs_dbl_madgwick_t f;
        assert_int_equal(qahrs_dbl_madgwick_init(&f, 0.0, rates_hz[r]), 0);
        double g[3] = {w * axis[0] / an, w * axis[1] / an, w * axis[2] / an};
        double a0[3] = {0, 0, 0};
        const int n = (int)(10.0 * rates_hz[r]);
        for (int k = 0; k < n; k++) {
            qahrs_dbl_madgwick_update_imu(&f, g, a0);
        }
        double step = 2.0 * atan(w * f.dt / 2.0);
        qahrs_sim_quat_t want = axis_angle(axis[0], axis[1], axis[2], n * step);
        double err = qahrs_sim_angle_deg(to_sim(f.q), want);
        /* and the first-order scheme's known angle deficit vs the exact rotation w t */
        qahrs_sim_quat_t exact = axis_angle(axis[0], axis[1], axis[2], n * w * f.dt);
        double lag = qahrs_sim_angle_deg(to_sim(f.q), exact);
        double lag_model = n * (w * f.dt - step) / DEG;
        printf("pure gyro %6.1f Hz, 200 dps, 10 s: vs discrete closed form %.3g deg, "
               "vs exact rotation %.4g deg (model %.4g)\n",
               rates_hz[r], err, lag, lag_model);
        assert_true(err < 1e-9);
        assert_true(fabs(lag - fmod(lag_model, 360.0)) < 1e-6);
    }
}

/* The slow-rotation figure for the reference: 0.05 deg/s for 600 s = 30 deg within 1 %. */
static void test_pure_gyro_slow_rotation_reaches_30_deg(void **state)
{
    (void)state;
    const double rates_hz[3] = {14.9, 119.0, 952.0};
    for (int r = 0; r < 3; r++) {
        qahrs_dbl_madgwick_t f;
        qahrs_flt_madgwick_t ff;
        qahrs_dbl_madgwick_init(&f, 0.0, rates_hz[r]);
        qahrs_flt_madgwick_init(&ff, 0.0f, (float)rates_hz[r]);
        double g[3] = {0, 0, 0.05 * DEG}, a[3] = {0, 0, 0};
        float gf[3] = {0, 0, (float)(0.05 * DEG)}, af[3] = {0, 0, 0};
        const long n = (long)(600.0 * rates_hz[r] + 0.5);
        for (long k = 0; k < n; k++) {
            qahrs_dbl_madgwick_update_imu(&f, g, a);
            qahrs_flt_madgwick_update_imu(&ff, gf, af);
        }
        double ang = 2.0 * atan2(f.q[3], f.q[0]) / DEG;
        double angf = 2.0 * atan2((double)ff.q[3], (double)ff.q[0]) / DEG;
        double want = 0.05 * (double)n / rates_hz[r];
        printf("0.05 deg/s for 600 s at %6.1f Hz: double %.6f deg, float %.4f deg (want %.4f)\n",
               rates_hz[r], ang, angf, want);
        assert_true(fabs(ang - want) < 1e-6 * want);
    }
}

/* ---- convergence and fixed points --------------------------------------------------------- */

/* The report's step has the fixed length beta dt along the normalised gradient, so near the optimum
 * the estimate chatters: one step turns q by at most 2 beta dt (rad). Settled errors are bounded
 * by a small multiple of that, not by round-off. */
#define BETA_FINE 0.02
static double chatter_deg(double beta, double dt)
{
    return 1.5 * 2.0 * beta * dt / DEG;
}

static qahrs_sim_sample_t *make_static(qahrs_sim_config_t *c, double rate, double dur, int noise,
                                       size_t *n)
{
    qahrs_sim_default_config(c, QAHRS_SIM_STATIC, rate, dur);
    c->noise = noise;
    *n = qahrs_sim_count(c);
    qahrs_sim_sample_t *s = malloc(*n * sizeof(*s));
    assert_non_null(s);
    assert_int_equal(qahrs_sim_generate(c, s, *n), (long)*n);
    return s;
}

/* up direction of attitude q in the earth frame of the sensor: angle between the true and
 * estimated R^T [0 0 1] (the part of the attitude the IMU form can observe) */
static double tilt_err_deg(const double q[4], qahrs_sim_quat_t t)
{
    double u[3], v[3];
    double tq[4] = {t.w, t.x, t.y, t.z};
    qahrs_dbl_quat_gravity(q, u);
    qahrs_dbl_quat_gravity(tq, v);
    double d = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    double c[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    return atan2(sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]), d) / DEG;
}

static void test_static_imu_converges_to_true_tilt_from_identity(void **state)
{
    (void)state;
    qahrs_sim_config_t c;
    size_t n;
    for (int noise = 0; noise <= 1; noise++) {
        qahrs_sim_sample_t *s = make_static(&c, 119.0, 30.0, noise, &n);
        qahrs_dbl_madgwick_t f;
        qahrs_dbl_madgwick_init(&f, 0.5, 119.0);
        double e0 = tilt_err_deg(f.q, s[0].q);
        for (size_t k = 0; k < n; k++) {
            if (s[k].t >= 20.0) {
                f.beta = BETA_FINE; /* runtime gain change: settle with a small gain */
            }
            qahrs_dbl_madgwick_update_imu(&f, s[k].gyro, s[k].accel);
        }
        double e = tilt_err_deg(f.q, s[n - 1].q);
        printf("IMU static, noise %d: tilt error %.2f deg at start -> %.3g deg after 30 s "
               "(chatter bound %.3g)\n",
               noise, e0, e, chatter_deg(BETA_FINE, f.dt));
        assert_true(e0 > 30.0);
        assert_true(e < (noise ? 0.5 : chatter_deg(BETA_FINE, f.dt)));
        free(s);
    }
}

static void test_static_marg_converges_to_true_attitude_from_identity(void **state)
{
    (void)state;
    qahrs_sim_config_t c;
    size_t n;
    for (int noise = 0; noise <= 1; noise++) {
        qahrs_sim_sample_t *s = make_static(&c, 119.0, 40.0, noise, &n);
        qahrs_dbl_madgwick_t f;
        qahrs_dbl_madgwick_init(&f, 0.5, 119.0);
        double e0 = qahrs_sim_angle_deg(to_sim(f.q), s[0].q);
        double rms = 0;
        int cnt = 0;
        for (size_t k = 0; k < n; k++) {
            if (s[k].t >= 25.0) {
                f.beta = BETA_FINE;
            }
            qahrs_dbl_madgwick_update_marg(&f, s[k].gyro, s[k].accel, s[k].mag);
            if (s[k].t >= 30.0) {
                double e = qahrs_sim_angle_deg(to_sim(f.q), s[k].q);
                rms += e * e;
                cnt++;
            }
        }
        double e = qahrs_sim_angle_deg(to_sim(f.q), s[n - 1].q);
        printf("MARG static, noise %d: attitude error %.2f deg at start -> %.3g deg after 40 s "
               "(rms over 30..40 s %.3g)\n",
               noise, e0, e, sqrt(rms / cnt));
        assert_true(e0 > 50.0);
        assert_true(e < (noise ? 1.0 : chatter_deg(BETA_FINE, f.dt)));
        free(s);
    }
}

/* With perfect data the objective is zero at the true attitude, so a filter started there stays
 * within the chatter bound for any dip (north, southern and equatorial fields). */
static void test_marg_stays_at_true_attitude_for_any_dip(void **state)
{
    (void)state;
    const double dips[4] = {0.0, 30.0, 65.0, -50.0};
    for (int d = 0; d < 4; d++) {
        qahrs_sim_config_t c;
        qahrs_sim_default_config(&c, QAHRS_SIM_STATIC, 119.0, 20.0);
        c.dip_deg = dips[d];
        size_t n = qahrs_sim_count(&c);
        qahrs_sim_sample_t *s = malloc(n * sizeof(*s));
        assert_non_null(s);
        qahrs_sim_generate(&c, s, n);
        qahrs_dbl_madgwick_t f;
        qahrs_dbl_madgwick_init(&f, BETA_FINE, 119.0);
        double q0[4] = {s[0].q.w, s[0].q.x, s[0].q.y, s[0].q.z};
        assert_int_equal(qahrs_dbl_madgwick_set_quat(&f, q0), 0);
        double worst = 0;
        for (size_t k = 0; k < n; k++) {
            qahrs_dbl_madgwick_update_marg(&f, s[k].gyro, s[k].accel, s[k].mag);
            worst = fmax(worst, qahrs_sim_angle_deg(to_sim(f.q), s[k].q));
        }
        printf("MARG from the truth, dip %5.1f deg, beta %.2f, 20 s: worst %.4f deg (bound %.4f)\n",
               dips[d], BETA_FINE, worst, chatter_deg(BETA_FINE, f.dt));
        assert_true(worst < chatter_deg(BETA_FINE, f.dt));
        free(s);
    }
}

/* The report's objective, written from its equations as a function of the four components of q:
 * f_g (eq. 25) and f_b (eq. 29) with b = [bx 0 bz] held fixed; returns 1/2 |f|^2. */
static double report_cost(const double q[4], const double a[3], const double m[3], double bx,
                          double bz, int marg)
{
    double q1 = q[0], q2 = q[1], q3 = q[2], q4 = q[3];
    double f[6] = {2 * (q2 * q4 - q1 * q3) - a[0], 2 * (q1 * q2 + q3 * q4) - a[1],
                   2 * (0.5 - q2 * q2 - q3 * q3) - a[2], 0, 0, 0};
    if (marg) {
        f[3] = 2 * bx * (0.5 - q3 * q3 - q4 * q4) + 2 * bz * (q2 * q4 - q1 * q3) - m[0];
        f[4] = 2 * bx * (q2 * q3 - q1 * q4) + 2 * bz * (q1 * q2 + q3 * q4) - m[1];
        f[5] = 2 * bx * (q1 * q3 + q2 * q4) + 2 * bz * (0.5 - q2 * q2 - q3 * q3) - m[2];
    }
    double c = 0;
    for (int i = 0; i < 6; i++) {
        c += 0.5 * f[i] * f[i];
    }
    return c;
}

/* One report step with the gradient J^T f = grad(1/2 |f|^2) taken by central differences. */
static void numeric_step(double q[4], double beta, double dt, const double g[3],
                         const double acc[3], const double mag[3], int marg)
{
    double a[3], m[3], an = sqrt(acc[0] * acc[0] + acc[1] * acc[1] + acc[2] * acc[2]);
    double mn = sqrt(mag[0] * mag[0] + mag[1] * mag[1] + mag[2] * mag[2]);
    for (int i = 0; i < 3; i++) {
        a[i] = acc[i] / an;
        m[i] = mag[i] / mn;
    }
    double r[9];
    qahrs_dbl_quat_to_matrix(q, r);
    double hx = r[0] * m[0] + r[1] * m[1] + r[2] * m[2], hy = r[3] * m[0] + r[4] * m[1] + r[5] * m[2];
    double bx = sqrt(hx * hx + hy * hy), bz = r[6] * m[0] + r[7] * m[1] + r[8] * m[2];
    double sg[4], sn = 0;
    const double h = 1e-5;
    for (int i = 0; i < 4; i++) {
        double qp[4] = {q[0], q[1], q[2], q[3]}, qm[4] = {q[0], q[1], q[2], q[3]};
        qp[i] += h;
        qm[i] -= h;
        sg[i] = (report_cost(qp, a, m, bx, bz, marg) - report_cost(qm, a, m, bx, bz, marg)) / (2 * h);
        sn += sg[i] * sg[i];
    }
    sn = sqrt(sn);
    double q1 = q[0], q2 = q[1], q3 = q[2], q4 = q[3];
    double qd[4] = {0.5 * (-q2 * g[0] - q3 * g[1] - q4 * g[2]) - beta * sg[0] / sn,
                    0.5 * (q1 * g[0] + q3 * g[2] - q4 * g[1]) - beta * sg[1] / sn,
                    0.5 * (q1 * g[1] - q2 * g[2] + q4 * g[0]) - beta * sg[2] / sn,
                    0.5 * (q1 * g[2] + q2 * g[1] - q3 * g[0]) - beta * sg[3] / sn};
    double nn = 0;
    for (int i = 0; i < 4; i++) {
        q[i] += qd[i] * dt;
        nn += q[i] * q[i];
    }
    nn = sqrt(nn);
    for (int i = 0; i < 4; i++) {
        q[i] /= nn;
    }
}

/* The magnetometer step of the copied MadgwickAHRS.c, for contrast only: its b components are
 * used where the report has 2 bx, 2 bz (its "_2bx" is really bx), i.e. cost with b halved. */
static void copied_variant_step(double q[4], double beta, double dt, const double g[3],
                                const double acc[3], const double mag[3])
{
    /* same as numeric_step with bx, bz halved inside the objective */
    double a[3], m[3], an = sqrt(acc[0] * acc[0] + acc[1] * acc[1] + acc[2] * acc[2]);
    double mn = sqrt(mag[0] * mag[0] + mag[1] * mag[1] + mag[2] * mag[2]);
    for (int i = 0; i < 3; i++) {
        a[i] = acc[i] / an;
        m[i] = mag[i] / mn;
    }
    double r[9];
    qahrs_dbl_quat_to_matrix(q, r);
    double hx = r[0] * m[0] + r[1] * m[1] + r[2] * m[2], hy = r[3] * m[0] + r[4] * m[1] + r[5] * m[2];
    double bx = 0.5 * sqrt(hx * hx + hy * hy), bz = 0.5 * (r[6] * m[0] + r[7] * m[1] + r[8] * m[2]);
    double sg[4], sn = 0;
    const double h = 1e-5;
    for (int i = 0; i < 4; i++) {
        double qp[4] = {q[0], q[1], q[2], q[3]}, qm[4] = {q[0], q[1], q[2], q[3]};
        qp[i] += h;
        qm[i] -= h;
        sg[i] = (report_cost(qp, a, m, bx, bz, 1) - report_cost(qm, a, m, bx, bz, 1)) / (2 * h);
        sn += sg[i] * sg[i];
    }
    sn = sqrt(sn);
    double nn = 0;
    double q1 = q[0], q2 = q[1], q3 = q[2], q4 = q[3];
    double qd[4] = {0.5 * (-q2 * g[0] - q3 * g[1] - q4 * g[2]) - beta * sg[0] / sn,
                    0.5 * (q1 * g[0] + q3 * g[2] - q4 * g[1]) - beta * sg[1] / sn,
                    0.5 * (q1 * g[1] - q2 * g[2] + q4 * g[0]) - beta * sg[2] / sn,
                    0.5 * (q1 * g[2] + q2 * g[1] - q3 * g[0]) - beta * sg[3] / sn};
    for (int i = 0; i < 4; i++) {
        q[i] += qd[i] * dt;
        nn += q[i] * q[i];
    }
    nn = sqrt(nn);
    for (int i = 0; i < 4; i++) {
        q[i] /= nn;
    }
}

/* Every filter step equals the step built from the report's objective with a numerical gradient
 * (so the hand-written Jacobians and the 2 bx / 2 bz factors are right), for random attitudes and
 * deliberately inconsistent accel/mag readings; the copied variant's step is visibly different. */
static void test_step_equals_numerical_gradient_of_report_objective(void **state)
{
    (void)state;
    uint32_t seed = 99;
    double worst_imu = 0, worst_marg = 0, min_bug = 1e9, max_bug = 0;
    for (int t = 0; t < 2000; t++) {
        double v[13];
        for (int i = 0; i < 13; i++) {
            seed = seed * 1664525u + 1013904223u;
            v[i] = (double)(seed >> 8) / 16777216.0 * 2.0 - 1.0;
        }
        double q[4] = {v[0], v[1], v[2], v[3]};
        double qn = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        for (int i = 0; i < 4; i++) {
            q[i] /= qn;
        }
        double g[3] = {v[4], v[5], v[6]}, a[3] = {v[7], v[8], v[9] + 0.1},
               m[3] = {0.3 * v[10], 0.3 * v[11], 0.3 * v[12] - 0.05};
        for (int marg = 0; marg <= 1; marg++) {
            qahrs_dbl_madgwick_t f;
            qahrs_dbl_madgwick_init(&f, 0.5, 100.0);
            qahrs_dbl_madgwick_set_quat(&f, q);
            double qr[4] = {f.q[0], f.q[1], f.q[2], f.q[3]};
            if (marg) {
                qahrs_dbl_madgwick_update_marg(&f, g, a, m);
            } else {
                qahrs_dbl_madgwick_update_imu(&f, g, a);
            }
            double qc[4] = {qr[0], qr[1], qr[2], qr[3]};
            numeric_step(qr, 0.5, 0.01, g, a, m, marg);
            double e = qahrs_sim_angle_deg(to_sim(f.q), to_sim(qr));
            if (marg) {
                worst_marg = fmax(worst_marg, e);
                copied_variant_step(qc, 0.5, 0.01, g, a, m);
                double eb = qahrs_sim_angle_deg(to_sim(qc), to_sim(qr));
                min_bug = fmin(min_bug, eb);
                max_bug = fmax(max_bug, eb);
            } else {
                worst_imu = fmax(worst_imu, e);
            }
        }
    }
    printf("filter step vs numerical gradient of the report objective (2000 random cases, one "
           "step of beta dt = 0.005 rad): IMU %.3g deg, MARG %.3g deg; copied bx/bz variant "
           "differs by %.3g .. %.3g deg\n",
           worst_imu, worst_marg, min_bug, max_bug);
    assert_true(worst_imu < 1e-7);
    assert_true(worst_marg < 1e-7);
    assert_true(max_bug > 0.05);
}

static void test_zero_accel_is_gyro_only_and_zero_mag_is_imu(void **state)
{
    (void)state;
    qahrs_dbl_madgwick_t a, b;
    double g[3] = {0.3, -0.2, 0.5}, acc[3] = {0.1, 0.2, 0.97}, mag[3] = {0.2, -0.1, -0.4};
    double z[3] = {0, 0, 0};
    /* zero accel: same as beta 0 */
    qahrs_dbl_madgwick_init(&a, 0.3, 100.0);
    qahrs_dbl_madgwick_init(&b, 0.0, 100.0);
    for (int k = 0; k < 50; k++) {
        qahrs_dbl_madgwick_update_marg(&a, g, z, mag);
        qahrs_dbl_madgwick_update_imu(&b, g, acc);
    }
    for (int i = 0; i < 4; i++) {
        assert_true(a.q[i] == b.q[i]);
    }
    /* zero mag: same as the IMU form */
    qahrs_dbl_madgwick_init(&a, 0.3, 100.0);
    qahrs_dbl_madgwick_init(&b, 0.3, 100.0);
    for (int k = 0; k < 50; k++) {
        qahrs_dbl_madgwick_update_marg(&a, g, acc, z);
        qahrs_dbl_madgwick_update_imu(&b, g, acc);
    }
    for (int i = 0; i < 4; i++) {
        assert_true(a.q[i] == b.q[i]);
    }
    /* bad settings */
    assert_int_equal(qahrs_dbl_madgwick_init(&a, -0.1, 100.0), -1);
    assert_int_equal(qahrs_dbl_madgwick_init(&a, 0.1, 0.0), -1);
    double q0[4] = {0, 0, 0, 0};
    assert_int_equal(qahrs_dbl_madgwick_set_quat(&a, q0), -3);
}

/* ---- Euler, matrix, gravity --------------------------------------------------------------- */

static void test_euler_matches_direct_matrix_over_grid(void **state)
{
    (void)state;
    double worst_ang = 0, worst_mat = 0, worst_g = 0;
    long cnt = 0;
    for (double roll = -179.0; roll <= 180.0; roll += 7.0) {
        for (double pitch = -89.5; pitch <= 89.5; pitch += 2.5) {
            for (double yaw = -178.0; yaw <= 180.0; yaw += 11.0) {
                qahrs_sim_quat_t q = q_euler(roll * DEG, pitch * DEG, yaw * DEG);
                double qa[4] = {q.w, q.x, q.y, q.z}, rpy[3], r[9], rd[9], up[3];
                qahrs_dbl_quat_to_euler_deg(qa, rpy);
                double e = fmax(fabs(wrap_deg(rpy[0] - roll)),
                                fmax(fabs(rpy[1] - pitch), fabs(wrap_deg(rpy[2] - yaw))));
                worst_ang = fmax(worst_ang, e);
                qahrs_dbl_quat_to_matrix(qa, r);
                matrix_euler(roll * DEG, pitch * DEG, yaw * DEG, rd);
                for (int i = 0; i < 9; i++) {
                    worst_mat = fmax(worst_mat, fabs(r[i] - rd[i]));
                }
                qahrs_dbl_quat_gravity(qa, up);
                for (int i = 0; i < 3; i++) {
                    worst_g = fmax(worst_g, fabs(up[i] - rd[6 + i]));
                }
                cnt++;
            }
        }
    }
    printf("Euler over %ld orientations (|pitch| <= 89.5): worst angle error %.3g deg, matrix "
           "%.3g, gravity %.3g\n",
           cnt, worst_ang, worst_mat, worst_g);
    assert_true(worst_ang < 1e-9);
    assert_true(worst_mat < 1e-14);
    assert_true(worst_g < 1e-14);
}

static void test_euler_gimbal_lock_clamps_pitch_and_keeps_rotation(void **state)
{
    (void)state;
    double worst = 0;
    for (int sgn = -1; sgn <= 1; sgn += 2) {
        for (double roll = -170.0; roll <= 170.0; roll += 20.0) {
            for (double yaw = -170.0; yaw <= 170.0; yaw += 25.0) {
                qahrs_sim_quat_t q = q_euler(roll * DEG, sgn * 90.0 * DEG, yaw * DEG);
                double qa[4] = {q.w, q.x, q.y, q.z}, rpy[3];
                qahrs_dbl_quat_to_euler(qa, rpy);
                assert_true(isfinite(rpy[0]) && isfinite(rpy[2]));
                assert_true(rpy[1] == sgn * (PI / 2)); /* exactly +-90 */
                qahrs_sim_quat_t back = q_euler(rpy[0], rpy[1], rpy[2]);
                worst = fmax(worst, qahrs_sim_angle_deg(back, q));
                float qf[4] = {(float)q.w, (float)q.x, (float)q.y, (float)q.z}, rf[3];
                qahrs_flt_quat_to_euler(qf, rf);
                assert_true(isfinite(rf[0]) && isfinite(rf[1]) && isfinite(rf[2]));
                assert_true(fabs((double)rf[1] - sgn * 90.0 * DEG) < 1e-3);
            }
        }
    }
    printf("gimbal lock: pitch exactly +-90, attitude rebuilt from (roll, pitch, yaw) within "
           "%.3g deg\n",
           worst);
    assert_true(worst < 1e-6);

    /* approaching the lock: pitch 90 - 10^-k deg; roll and yaw individually ill-conditioned,
     * but the attitude rebuilt from them must still be the input (double and float) */
    double worst_near = 0, worst_near_f = 0;
    for (int k = 1; k <= 9; k++) {
        for (int sgn = -1; sgn <= 1; sgn += 2) {
            double pitch = sgn * (90.0 - pow(10.0, -k)) * DEG;
            qahrs_sim_quat_t q = q_euler(35.0 * DEG, pitch, -120.0 * DEG);
            double qa[4] = {q.w, q.x, q.y, q.z}, rpy[3];
            qahrs_dbl_quat_to_euler(qa, rpy);
            worst_near = fmax(worst_near, qahrs_sim_angle_deg(q_euler(rpy[0], rpy[1], rpy[2]), q));
            float qf[4] = {(float)q.w, (float)q.x, (float)q.y, (float)q.z}, rf[3];
            qahrs_flt_quat_to_euler(qf, rf);
            worst_near_f = fmax(worst_near_f,
                                qahrs_sim_angle_deg(q_euler(rf[0], rf[1], rf[2]), q));
        }
    }
    printf("near gimbal lock (|pitch| = 90 - 1e-1 .. 1e-9 deg): rebuilt attitude within %.3g deg "
           "(double), %.3g deg (float)\n",
           worst_near, worst_near_f);
    /* the lock band is 1 - |sin pitch| < 4 eps, i.e. |pitch| within sqrt(8 eps) rad of 90:
     * 2.4e-6 deg (double), 0.056 deg (float); inside it pitch is set to exactly +-90 */
    assert_true(worst_near < 2.5e-6);
    assert_true(worst_near_f < 0.057);
}

/* The float build over the same grid (its precision figure, against double-built matrices). */
static void test_float_euler_over_grid(void **state)
{
    (void)state;
    double worst = 0;
    for (double roll = -179.0; roll <= 180.0; roll += 13.0) {
        for (double pitch = -89.0; pitch <= 89.0; pitch += 4.5) {
            for (double yaw = -178.0; yaw <= 180.0; yaw += 17.0) {
                qahrs_sim_quat_t q = q_euler(roll * DEG, pitch * DEG, yaw * DEG);
                float qf[4] = {(float)q.w, (float)q.x, (float)q.y, (float)q.z}, r[3];
                qahrs_flt_quat_to_euler_deg(qf, r);
                double e = fmax(fabs(wrap_deg((double)r[0] - roll)),
                                fmax(fabs((double)r[1] - pitch), fabs(wrap_deg((double)r[2] - yaw))));
                worst = fmax(worst, e);
            }
        }
    }
    printf("float Euler over the grid (|pitch| <= 89): worst %.3g deg\n", worst);
    assert_true(worst < 0.01);
}

/* ---- float vs double ---------------------------------------------------------------------- */

static void test_float_tracks_double_on_simulated_motion(void **state)
{
    (void)state;
    const qahrs_sim_scenario_t sc[3] = {QAHRS_SIM_SLOW_ROTATION, QAHRS_SIM_STEPS_90,
                                        QAHRS_SIM_VIGOROUS};
    const char *names[3] = {"slow_rotation", "steps_90", "vigorous"};
    const double rates[2] = {59.5, 952.0};
    double worst_all = 0;
    for (int r = 0; r < 2; r++) {
        for (int i = 0; i < 3; i++) {
            qahrs_sim_config_t c;
            qahrs_sim_default_config(&c, sc[i], rates[r], 30.0);
            c.noise = 1;
            c.gyro_bias_dps[0] = 0.5;
            c.accel_bias_g[1] = 0.005;
            size_t n = qahrs_sim_count(&c);
            qahrs_sim_sample_t *s = malloc(n * sizeof(*s));
            assert_non_null(s);
            qahrs_sim_generate(&c, s, n);
            for (int marg = 0; marg <= 1; marg++) {
                qahrs_dbl_madgwick_t d;
                qahrs_flt_madgwick_t f;
                qahrs_dbl_madgwick_init(&d, 0.1, rates[r]);
                qahrs_flt_madgwick_init(&f, 0.1f, (float)rates[r]);
                double worst = 0, sum2 = 0;
                for (size_t k = 0; k < n; k++) {
                    float g[3], a[3], m[3];
                    for (int j = 0; j < 3; j++) {
                        g[j] = (float)s[k].gyro[j];
                        a[j] = (float)s[k].accel[j];
                        m[j] = (float)s[k].mag[j];
                    }
                    if (marg) {
                        qahrs_dbl_madgwick_update_marg(&d, s[k].gyro, s[k].accel, s[k].mag);
                        qahrs_flt_madgwick_update_marg(&f, g, a, m);
                    } else {
                        qahrs_dbl_madgwick_update_imu(&d, s[k].gyro, s[k].accel);
                        qahrs_flt_madgwick_update_imu(&f, g, a);
                    }
                    double fq[4] = {f.q[0], f.q[1], f.q[2], f.q[3]};
                    double e = qahrs_sim_angle_deg(to_sim(fq), to_sim(d.q));
                    worst = fmax(worst, e);
                    sum2 += e * e;
                }
                printf("float vs double %s, %-13s %5.1f Hz 30 s: max %.4f deg, rms %.4f deg\n",
                       marg ? "MARG" : "IMU ", names[i], rates[r], worst,
                       sqrt(sum2 / (double)n));
                worst_all = fmax(worst_all, worst);
            }
            free(s);
        }
    }
    /* float keeps up with double on noisy data (the noise dominates its round-off) */
    assert_true(worst_all < 0.01);
}

/* ---- units, magnetometer model, bias ------------------------------------------------------ */

static void test_units_use_datasheet_sensitivities(void **state)
{
    (void)state;
    const double gyro_mdps[3] = {8.75, 17.5, 70.0};
    const double acc_mg[4] = {0.061, 0.122, 0.244, 0.732};
    const double mag_mgauss[4] = {0.14, 0.29, 0.43, 0.58};
    const int16_t raw[3] = {-32768, 12345, 32767};
    double out[3];
    float outf[3];
    for (int fs = 0; fs < 3; fs++) {
        assert_int_equal(qahrs_dbl_units_gyro(fs, raw, out), 0);
        assert_int_equal(qahrs_flt_units_gyro(fs, raw, outf), 0);
        for (int i = 0; i < 3; i++) {
            double want = raw[i] * gyro_mdps[fs] * 1e-3 * DEG;
            assert_true(fabs(out[i] - want) <= 1e-12 * fabs(want));
            assert_true(fabs((double)outf[i] - want) <= 2e-7 * fabs(want));
        }
    }
    for (int fs = 0; fs < 4; fs++) {
        assert_int_equal(qahrs_dbl_units_accel(fs, raw, out), 0);
        for (int i = 0; i < 3; i++) {
            assert_true(fabs(out[i] - raw[i] * acc_mg[fs] * 1e-3) <= 1e-12);
        }
        assert_int_equal(qahrs_dbl_units_mag(fs, raw, out), 0);
        for (int i = 0; i < 3; i++) {
            assert_true(fabs(out[i] - raw[i] * mag_mgauss[fs] * 1e-3) <= 1e-12);
        }
    }
    assert_int_equal(qahrs_dbl_units_gyro(3, raw, out), -1);
    assert_int_equal(qahrs_dbl_units_gyro(-1, raw, out), -1);
    assert_int_equal(qahrs_dbl_units_accel(4, raw, out), -1);
    assert_int_equal(qahrs_flt_units_mag(4, raw, outf), -1);
}

static void test_magcal_matlab_form_agrees_with_row_vector_product(void **state)
{
    (void)state;
    /* MATLAB: corrected = (u - b) * A (row vector times matrix) */
    const double A[9] = {1.05, 0.02, -0.01, 0.02, 0.97, 0.03, -0.01, 0.03, 1.01};
    const double b[3] = {0.12, -0.3, 0.05};
    qahrs_dbl_magcal_t cal;
    qahrs_dbl_magcal_from_matlab(&cal, A, b);
    double worst = 0;
    for (int k = 0; k < 100; k++) {
        double u[3] = {0.4 * sin(k * 0.7), 0.5 * cos(k * 1.3), 0.3 * sin(k * 2.1 + 1)};
        double m[3], want[3];
        qahrs_dbl_magcal_apply(&cal, u, m);
        for (int j = 0; j < 3; j++) {
            want[j] = 0;
            for (int i = 0; i < 3; i++) {
                want[j] += (u[i] - b[i]) * A[3 * i + j];
            }
            worst = fmax(worst, fabs(m[j] - want[j]));
        }
    }
    assert_true(worst < 1e-15);

    /* the model undoes the simulator's distortion: S = S_dist^-1, h = simulated hard iron */
    qahrs_sim_config_t c;
    qahrs_sim_default_config(&c, QAHRS_SIM_HAND_ROTATION, 50.0, 20.0);
    const double sd[9] = {1.1, 0.05, 0.0, 0.05, 0.9, 0.02, 0.0, 0.02, 1.0};
    for (int i = 0; i < 9; i++) {
        c.soft_iron[i / 3][i % 3] = sd[i];
    }
    c.hard_iron_gauss[0] = 0.2;
    c.hard_iron_gauss[1] = -0.1;
    c.hard_iron_gauss[2] = 0.3;
    /* inverse by cofactors */
    double det = sd[0] * (sd[4] * sd[8] - sd[5] * sd[7]) - sd[1] * (sd[3] * sd[8] - sd[5] * sd[6]) +
                 sd[2] * (sd[3] * sd[7] - sd[4] * sd[6]);
    qahrs_dbl_magcal_t inv;
    inv.s[0] = (sd[4] * sd[8] - sd[5] * sd[7]) / det;
    inv.s[1] = (sd[2] * sd[7] - sd[1] * sd[8]) / det;
    inv.s[2] = (sd[1] * sd[5] - sd[2] * sd[4]) / det;
    inv.s[3] = (sd[5] * sd[6] - sd[3] * sd[8]) / det;
    inv.s[4] = (sd[0] * sd[8] - sd[2] * sd[6]) / det;
    inv.s[5] = (sd[2] * sd[3] - sd[0] * sd[5]) / det;
    inv.s[6] = (sd[3] * sd[7] - sd[4] * sd[6]) / det;
    inv.s[7] = (sd[1] * sd[6] - sd[0] * sd[7]) / det;
    inv.s[8] = (sd[0] * sd[4] - sd[1] * sd[3]) / det;
    for (int i = 0; i < 3; i++) {
        inv.h[i] = c.hard_iron_gauss[i];
    }
    size_t n = qahrs_sim_count(&c);
    qahrs_sim_sample_t *s = malloc(n * sizeof(*s));
    assert_non_null(s);
    qahrs_sim_generate(&c, s, n);
    double w2 = 0;
    for (size_t k = 0; k < n; k++) {
        double m[3];
        qahrs_dbl_magcal_apply(&inv, s[k].mag, m);
        for (int i = 0; i < 3; i++) {
            w2 = fmax(w2, fabs(m[i] - s[k].mag_true[i]));
        }
    }
    printf("magcal: MATLAB form vs (u-b)*A %.3g; inverse model vs simulated truth %.3g gauss\n",
           worst, w2);
    assert_true(w2 < 1e-14);
    free(s);
}

static void test_bias_mean_spread_and_up_axis(void **state)
{
    (void)state;
    qahrs_dbl_bias_t b;
    qahrs_dbl_bias_result_t r;
    qahrs_dbl_bias_reset(&b);
    assert_int_equal(qahrs_dbl_bias_finish(&b, &r), -3);
    /* x: 100 +- 3 alternating; y: constant -7; z: -16384 - k % 5 (face down, 1 g ~ 16393) */
    double sz = 0, sz2 = 0;
    for (int k = 0; k < 4096; k++) {
        int16_t raw[3] = {(int16_t)(k % 2 ? 103 : 97), -7, (int16_t)(-16384 - k % 5)};
        assert_int_equal(qahrs_dbl_bias_add(&b, raw), 0);
        sz += raw[2];
        sz2 += (double)raw[2] * raw[2];
    }
    assert_int_equal(qahrs_dbl_bias_finish(&b, &r), 0);
    double mz = sz / 4096, sdz = sqrt(sz2 / 4096 - mz * mz);
    assert_true(fabs(r.mean[0] - 100.0) < 1e-12);
    assert_true(fabs(r.stddev[0] - 3.0) < 1e-12);
    assert_int_equal(r.ptp[0], 6);
    assert_true(fabs(r.mean[1] + 7.0) < 1e-12 && r.stddev[1] == 0.0 && r.ptp[1] == 0);
    assert_true(fabs(r.mean[2] - mz) < 1e-9 && fabs(r.stddev[2] - sdz) < 1e-6);
    assert_int_equal(r.ptp[2], 4);
    assert_int_equal(qahrs_dbl_bias_finish_accel(&b, 16393.44, &r), 0);
    assert_int_equal(r.up_axis, -3);
    assert_true(fabs(r.mean[2] - (mz + 16393.44)) < 1e-9);
    assert_true(fabs(r.mean[0] - 100.0) < 1e-12);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pure_gyro_constant_rate_matches_closed_form),
        cmocka_unit_test(test_pure_gyro_slow_rotation_reaches_30_deg),
        cmocka_unit_test(test_static_imu_converges_to_true_tilt_from_identity),
        cmocka_unit_test(test_static_marg_converges_to_true_attitude_from_identity),
        cmocka_unit_test(test_marg_stays_at_true_attitude_for_any_dip),
        cmocka_unit_test(test_step_equals_numerical_gradient_of_report_objective),
        cmocka_unit_test(test_zero_accel_is_gyro_only_and_zero_mag_is_imu),
        cmocka_unit_test(test_euler_matches_direct_matrix_over_grid),
        cmocka_unit_test(test_euler_gimbal_lock_clamps_pitch_and_keeps_rotation),
        cmocka_unit_test(test_float_euler_over_grid),
        cmocka_unit_test(test_float_tracks_double_on_simulated_motion),
        cmocka_unit_test(test_units_use_datasheet_sensitivities),
        cmocka_unit_test(test_magcal_matlab_form_agrees_with_row_vector_product),
        cmocka_unit_test(test_bias_mean_spread_and_up_axis),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
