/* Double-precision Madgwick reference, from the 2010 report's equations (see the header).
 * Quaternion q = [q1 q2 q3 q4] = [w x y z] is the report's ^S_E q (its conjugate convention matches
 * ours: f = q* d q - s with v_S = q* v_E q). */
#include "ref_madgwick_double.h"

#include <math.h>
#include <stddef.h>

void ref_madgwick_init(ref_madgwick_t *r, double beta, double rate_hz)
{
    r->q[0] = 1.0;
    r->q[1] = r->q[2] = r->q[3] = 0.0;
    r->beta = beta;
    r->dt = 1.0 / rate_hz;
}

static void qmul(const double a[4], const double b[4], double o[4])
{
    double t[4];
    t[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    t[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    t[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    t[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
    for (int i = 0; i < 4; i++) {
        o[i] = t[i];
    }
}

static int unit3(const double v[3], double u[3])
{
    double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (n == 0.0) {
        return 0;
    }
    for (int i = 0; i < 3; i++) {
        u[i] = v[i] / n;
    }
    return 1;
}

/* qdot = 1/2 q (x) [0 g] - beta * grad / |grad| (grad may be NULL); q += qdot dt; normalise. */
static void step(ref_madgwick_t *r, const double g[3], const double *grad)
{
    double *q = r->q;
    double w[4] = {0.0, g[0], g[1], g[2]}, qd[4];
    qmul(q, w, qd);
    double gn = 0.0;
    if (grad != NULL) {
        gn = sqrt(grad[0] * grad[0] + grad[1] * grad[1] + grad[2] * grad[2] + grad[3] * grad[3]);
    }
    for (int i = 0; i < 4; i++) {
        qd[i] *= 0.5;
        if (gn > 0.0) {
            qd[i] -= r->beta * grad[i] / gn;
        }
        q[i] += qd[i] * r->dt;
    }
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int i = 0; i < 4; i++) {
        q[i] /= n;
    }
}

/* report eq. (25), (26): f_g and J_g for d = [0 0 1] */
static void fg_jg(const double *q, const double a[3], double f[3], double J[3][4])
{
    double q1 = q[0], q2 = q[1], q3 = q[2], q4 = q[3];
    f[0] = 2.0 * (q2 * q4 - q1 * q3) - a[0];
    f[1] = 2.0 * (q1 * q2 + q3 * q4) - a[1];
    f[2] = 2.0 * (0.5 - q2 * q2 - q3 * q3) - a[2];
    double j[3][4] = {{-2.0 * q3, 2.0 * q4, -2.0 * q1, 2.0 * q2},
                      {2.0 * q2, 2.0 * q1, 2.0 * q4, 2.0 * q3},
                      {0.0, -4.0 * q2, -4.0 * q3, 0.0}};
    for (int i = 0; i < 3; i++) {
        for (int k = 0; k < 4; k++) {
            J[i][k] = j[i][k];
        }
    }
}

/* report eq. (29), (30): f_b and J_b for b = [bx 0 bz]; `c` scales the reference field as the
 * code uses it (c = 2 for the report: the formulas carry 2bx and 2bz; the copied code has c = 1). */
static void fb_jb(const double *q, double bx, double bz, double c, const double m[3], double f[3],
                  double J[3][4])
{
    double q1 = q[0], q2 = q[1], q3 = q[2], q4 = q[3];
    double tbx = c * bx, tbz = c * bz; /* "2 bx", "2 bz" */
    f[0] = tbx * (0.5 - q3 * q3 - q4 * q4) + tbz * (q2 * q4 - q1 * q3) - m[0];
    f[1] = tbx * (q2 * q3 - q1 * q4) + tbz * (q1 * q2 + q3 * q4) - m[1];
    f[2] = tbx * (q1 * q3 + q2 * q4) + tbz * (0.5 - q2 * q2 - q3 * q3) - m[2];
    double j[3][4] = {
        {-tbz * q3, tbz * q4, -2.0 * tbx * q3 - tbz * q1, -2.0 * tbx * q4 + tbz * q2},
        {-tbx * q4 + tbz * q2, tbx * q3 + tbz * q1, tbx * q2 + tbz * q4, -tbx * q1 + tbz * q3},
        {tbx * q3, tbx * q4 - 2.0 * tbz * q2, tbx * q1 - 2.0 * tbz * q3, tbx * q2}};
    for (int i = 0; i < 3; i++) {
        for (int k = 0; k < 4; k++) {
            J[i][k] = j[i][k];
        }
    }
}

void ref_madgwick_imu(ref_madgwick_t *r, const double g[3], const double a[3])
{
    double an[3], f[3], J[3][4], grad[4] = {0, 0, 0, 0};
    if (r->beta == 0.0 || !unit3(a, an)) {
        step(r, g, NULL);
        return;
    }
    fg_jg(r->q, an, f, J);
    for (int k = 0; k < 4; k++) {
        for (int i = 0; i < 3; i++) {
            grad[k] += J[i][k] * f[i];
        }
    }
    step(r, g, grad);
}

static void marg(ref_madgwick_t *r, const double g[3], const double a[3], const double m[3],
                 double c)
{
    double an[3], mn[3], fg[3], fb[3], Jg[3][4], Jb[3][4], grad[4] = {0, 0, 0, 0};
    if (r->beta == 0.0 || !unit3(a, an)) {
        step(r, g, NULL);
        return;
    }
    if (!unit3(m, mn)) {
        ref_madgwick_imu(r, g, a);
        return;
    }
    /* h = q (x) [0 m] (x) q*  (report eq. 45), b = [sqrt(hx^2 + hy^2) 0 hz] (eq. 46) */
    double qm[4] = {0.0, mn[0], mn[1], mn[2]}, qc[4] = {r->q[0], -r->q[1], -r->q[2], -r->q[3]};
    double h[4];
    qmul(r->q, qm, h);
    qmul(h, qc, h);
    double bx = sqrt(h[1] * h[1] + h[2] * h[2]), bz = h[3];
    fg_jg(r->q, an, fg, Jg);
    fb_jb(r->q, bx, bz, c, mn, fb, Jb);
    for (int k = 0; k < 4; k++) {
        for (int i = 0; i < 3; i++) {
            grad[k] += Jg[i][k] * fg[i] + Jb[i][k] * fb[i];
        }
    }
    step(r, g, grad);
}

void ref_madgwick_marg(ref_madgwick_t *r, const double g[3], const double a[3], const double m[3])
{
    marg(r, g, a, m, 2.0);
}

void copied_madgwick_marg(ref_madgwick_t *r, const double g[3], const double a[3],
                          const double m[3])
{
    /* The copied code computes bx = sqrt(hx^2 + hy^2) and bz = hz, stores them as "_2bx", "_2bz",
     * and uses them where the report's formulas have 2bx and 2bz: scale factor 1 instead of 2. */
    marg(r, g, a, m, 1.0);
}
