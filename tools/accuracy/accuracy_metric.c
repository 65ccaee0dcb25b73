/* BROAD error metric (accuracy_metric.h). */
#include "accuracy_metric.h"

#include <math.h>

#include "qahrs_replay.h"

#define RAD2DEG (180.0 / 3.14159265358979323846)
#define C45     0.70710678118654752440

void qahrs_acc_nwu_to_enu(const double q_nwu[4], double q_enu[4])
{
    static const double r[4] = {C45, 0.0, 0.0, C45};
    qahrs_replay_qmul(r, q_nwu, q_enu);
}

void qahrs_acc_enu_to_nwu(const double q_enu[4], double q_nwu[4])
{
    static const double rc[4] = {C45, 0.0, 0.0, -C45};
    qahrs_replay_qmul(rc, q_enu, q_nwu);
}

static void normalise(const double q[4], double o[4])
{
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int i = 0; i < 4; i++)
        o[i] = q[i] / n;
}

void qahrs_acc_errors(const double q_est_nwu[4], const double q_ref_enu[4], double *total,
                      double *heading, double *inclination)
{
    double qe[4], qr[4], qen[4], e[4];
    normalise(q_est_nwu, qe);
    normalise(q_ref_enu, qr);
    qahrs_acc_nwu_to_enu(qe, qen);
    const double qrc[4] = {qr[0], -qr[1], -qr[2], -qr[3]};
    qahrs_replay_qmul(qen, qrc, e);
    double aw = fabs(e[0]);
    if (aw > 1.0)
        aw = 1.0;
    double wz = sqrt(e[0] * e[0] + e[3] * e[3]);
    if (wz > 1.0)
        wz = 1.0;
    *total = 2.0 * acos(aw) * RAD2DEG;
    *heading = 2.0 * atan2(fabs(e[3]), aw) * RAD2DEG;
    *inclination = 2.0 * acos(wz) * RAD2DEG;
}

void qahrs_acc_rmse_add(qahrs_acc_rmse_t *a, double total, double heading, double inclination)
{
    a->sum_total += total * total;
    a->sum_heading += heading * heading;
    a->sum_incl += inclination * inclination;
    a->n++;
}

void qahrs_acc_rmse_get(const qahrs_acc_rmse_t *a, double *total, double *heading,
                        double *inclination)
{
    if (a->n == 0) {
        *total = *heading = *inclination = NAN;
        return;
    }
    *total = sqrt(a->sum_total / (double)a->n);
    *heading = sqrt(a->sum_heading / (double)a->n);
    *inclination = sqrt(a->sum_incl / (double)a->n);
}
