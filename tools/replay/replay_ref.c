/* Independent double-precision reference Madgwick filter and attitude helpers (qahrs_replay.h).
 * Written from the 2010 report's equations (objective functions and their Jacobians), not from
 * any fixed-point or float code of this project. */
#include "qahrs_replay.h"

#include <math.h>
#include <string.h>

#define RAD2DEG (180.0 / 3.14159265358979323846)

void qahrs_replay_qmul(const double a[4], const double b[4], double o[4])
{
    o[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    o[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    o[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    o[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

static double norm3(const double v[3])
{
    return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

static void qnormalise(double q[4])
{
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int i = 0; i < 4; i++)
        q[i] /= n;
}

void qahrs_ref_init(qahrs_ref_madgwick_t *f, double beta, double dt)
{
    f->q[0] = 1.0;
    f->q[1] = f->q[2] = f->q[3] = 0.0;
    f->beta = beta;
    f->dt = dt;
}

/* Gravity objective f_g(q) = R(q)^T [0 0 1] - a and J_g^T f_g, accumulated into grad. */
static void grad_gravity(const double q[4], const double a[3], double grad[4])
{
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    const double f1 = 2.0 * (x * z - w * y) - a[0];
    const double f2 = 2.0 * (w * x + y * z) - a[1];
    const double f3 = 2.0 * (0.5 - x * x - y * y) - a[2];
    /* J_g rows: d f1/dq = [-2y, 2z, -2w, 2x], d f2/dq = [2x, 2w, 2z, 2y], d f3/dq = [0,-4x,-4y,0] */
    grad[0] += -2.0 * y * f1 + 2.0 * x * f2;
    grad[1] += 2.0 * z * f1 + 2.0 * w * f2 - 4.0 * x * f3;
    grad[2] += -2.0 * w * f1 + 2.0 * z * f2 - 4.0 * y * f3;
    grad[3] += 2.0 * x * f1 + 2.0 * y * f2;
}

/* Earth-field objective f_b(q) = R(q)^T [bx 0 bz] - m with b fixed, and J_b^T f_b. */
static void grad_field(const double q[4], double bx, double bz, const double m[3], double grad[4])
{
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    const double f1 = 2.0 * bx * (0.5 - y * y - z * z) + 2.0 * bz * (x * z - w * y) - m[0];
    const double f2 = 2.0 * bx * (x * y - w * z) + 2.0 * bz * (w * x + y * z) - m[1];
    const double f3 = 2.0 * bx * (w * y + x * z) + 2.0 * bz * (0.5 - x * x - y * y) - m[2];
    const double j1[4] = {-2.0 * bz * y, 2.0 * bz * z, -4.0 * bx * y - 2.0 * bz * w,
                          -4.0 * bx * z + 2.0 * bz * x};
    const double j2[4] = {-2.0 * bx * z + 2.0 * bz * x, 2.0 * bx * y + 2.0 * bz * w,
                          2.0 * bx * x + 2.0 * bz * z, -2.0 * bx * w + 2.0 * bz * y};
    const double j3[4] = {2.0 * bx * y, 2.0 * bx * z - 4.0 * bz * x, 2.0 * bx * w - 4.0 * bz * y,
                          2.0 * bx * x};
    for (int i = 0; i < 4; i++)
        grad[i] += j1[i] * f1 + j2[i] * f2 + j3[i] * f3;
}

/* Earth-frame field reference b = [|h_xy|, 0, h_z] with h = q m q*. */
static void field_ref(const double q[4], const double m[3], double *bx, double *bz)
{
    const double qm[4] = {0.0, m[0], m[1], m[2]};
    const double qc[4] = {q[0], -q[1], -q[2], -q[3]};
    double t[4], h[4];
    qahrs_replay_qmul(q, qm, t);
    qahrs_replay_qmul(t, qc, h);
    *bx = sqrt(h[1] * h[1] + h[2] * h[2]);
    *bz = h[3];
}

void qahrs_ref_marg_gradient(const double q[4], const double a[3], const double m[3],
                             double grad[4])
{
    double bx, bz;
    memset(grad, 0, 4 * sizeof grad[0]);
    grad_gravity(q, a, grad);
    field_ref(q, m, &bx, &bz);
    grad_field(q, bx, bz, m, grad);
}

/* qdot = 0.5 q (x) [0 g] - beta * grad/|grad|; q += qdot dt; normalise. */
static void step(qahrs_ref_madgwick_t *f, const double g[3], const double grad[4], int use_grad)
{
    const double wq[4] = {0.0, g[0], g[1], g[2]};
    double qd[4];
    qahrs_replay_qmul(f->q, wq, qd);
    for (int i = 0; i < 4; i++)
        qd[i] *= 0.5;
    if (use_grad) {
        double n = sqrt(grad[0] * grad[0] + grad[1] * grad[1] + grad[2] * grad[2] +
                        grad[3] * grad[3]);
        if (n > 0.0)
            for (int i = 0; i < 4; i++)
                qd[i] -= f->beta * grad[i] / n;
    }
    for (int i = 0; i < 4; i++)
        f->q[i] += qd[i] * f->dt;
    qnormalise(f->q);
}

void qahrs_ref_update_imu(qahrs_ref_madgwick_t *f, const double g[3], const double a[3])
{
    double grad[4] = {0.0, 0.0, 0.0, 0.0};
    double na = norm3(a);
    if (na > 0.0) {
        const double au[3] = {a[0] / na, a[1] / na, a[2] / na};
        grad_gravity(f->q, au, grad);
    }
    step(f, g, grad, na > 0.0);
}

void qahrs_ref_update_marg(qahrs_ref_madgwick_t *f, const double g[3], const double a[3],
                           const double m[3])
{
    double na = norm3(a), nm = norm3(m);
    if (nm == 0.0 || na == 0.0) {
        qahrs_ref_update_imu(f, g, a);
        return;
    }
    const double au[3] = {a[0] / na, a[1] / na, a[2] / na};
    const double mu[3] = {m[0] / nm, m[1] / nm, m[2] / nm};
    double grad[4];
    qahrs_ref_marg_gradient(f->q, au, mu, grad);
    step(f, g, grad, 1);
}

/* Unit quaternion of a rotation matrix (rows = earth axes in sensor coordinates). */
static void quat_from_matrix(const double r[3][3], double q[4])
{
    double tr = r[0][0] + r[1][1] + r[2][2];
    if (tr > 0.0) {
        double s = 2.0 * sqrt(1.0 + tr);
        q[0] = 0.25 * s;
        q[1] = (r[2][1] - r[1][2]) / s;
        q[2] = (r[0][2] - r[2][0]) / s;
        q[3] = (r[1][0] - r[0][1]) / s;
    } else if (r[0][0] > r[1][1] && r[0][0] > r[2][2]) {
        double s = 2.0 * sqrt(1.0 + r[0][0] - r[1][1] - r[2][2]);
        q[0] = (r[2][1] - r[1][2]) / s;
        q[1] = 0.25 * s;
        q[2] = (r[0][1] + r[1][0]) / s;
        q[3] = (r[0][2] + r[2][0]) / s;
    } else if (r[1][1] > r[2][2]) {
        double s = 2.0 * sqrt(1.0 + r[1][1] - r[0][0] - r[2][2]);
        q[0] = (r[0][2] - r[2][0]) / s;
        q[1] = (r[0][1] + r[1][0]) / s;
        q[2] = 0.25 * s;
        q[3] = (r[1][2] + r[2][1]) / s;
    } else {
        double s = 2.0 * sqrt(1.0 + r[2][2] - r[0][0] - r[1][1]);
        q[0] = (r[1][0] - r[0][1]) / s;
        q[1] = (r[0][2] + r[2][0]) / s;
        q[2] = (r[1][2] + r[2][1]) / s;
        q[3] = 0.25 * s;
    }
    if (q[0] < 0.0)
        for (int i = 0; i < 4; i++)
            q[i] = -q[i];
    qnormalise(q);
}

static void cross(const double a[3], const double b[3], double o[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

int qahrs_replay_settle(const double a[3], const double *m, double q[4])
{
    double na = norm3(a);
    if (!(na > 0.0))
        return -1;
    double up[3] = {a[0] / na, a[1] / na, a[2] / na};
    double west[3], north[3];
    double nw = 0.0;
    if (m) {
        cross(up, m, west);
        nw = norm3(west);
        if (nw <= 1e-9 * norm3(m))
            nw = 0.0;
    }
    if (nw == 0.0) {
        /* No heading information: the sensor x axis (or y if x is vertical) points north. */
        const double ex[3] = {1.0, 0.0, 0.0}, ey[3] = {0.0, 1.0, 0.0};
        cross(up, ex, west);
        nw = norm3(west);
        if (nw < 1e-6) {
            /* x vertical: west = -(ey x up)... pick the y axis for west */
            cross(ey, up, north);
            cross(up, north, west);
            nw = norm3(west);
        }
    }
    for (int i = 0; i < 3; i++)
        west[i] /= nw;
    cross(west, up, north);
    const double r[3][3] = {{north[0], north[1], north[2]},
                            {west[0], west[1], west[2]},
                            {up[0], up[1], up[2]}};
    quat_from_matrix(r, q);
    return 0;
}

void qahrs_replay_euler_deg(const double q[4], double rpy[3])
{
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    double sp = 2.0 * (w * y - x * z);
    if (sp > 1.0)
        sp = 1.0;
    if (sp < -1.0)
        sp = -1.0;
    rpy[0] = atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)) * RAD2DEG;
    rpy[1] = asin(sp) * RAD2DEG;
    rpy[2] = atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)) * RAD2DEG;
}
