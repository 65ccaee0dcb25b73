/**
 * @file accuracy_metric.h
 * @brief BROAD error metric (host, double precision).
 *
 * Per sample: e = q_est * conj(q_ref), both sensor -> ENU earth; total = 2 acos|e_w|,
 * heading = 2 atan|e_z / e_w|, inclination = 2 acos sqrt(e_w^2 + e_z^2) (degrees). qahrs
 * estimates are NWU: they are rotated by +90 deg about the vertical first,
 * q_enu = [cos 45, 0, 0, sin 45] * q_nwu.
 */
#ifndef QAHRS_ACCURACY_METRIC_H
#define QAHRS_ACCURACY_METRIC_H

#ifdef __cplusplus
extern "C" {
#endif

/** @brief q_enu = [cos45, 0, 0, sin45] * q_nwu. */
void qahrs_acc_nwu_to_enu(const double q_nwu[4], double q_enu[4]);

/** @brief q_nwu = conj([cos45, 0, 0, sin45]) * q_enu (for plotting truth as NWU Euler angles). */
void qahrs_acc_enu_to_nwu(const double q_enu[4], double q_nwu[4]);

/**
 * @brief Errors in degrees of an estimate (sensor -> NWU) against a reference (sensor -> ENU).
 * The quaternions need not be exactly unit (they are normalised).
 */
void qahrs_acc_errors(const double q_est_nwu[4], const double q_ref_enu[4], double *total,
                      double *heading, double *inclination);

/** @brief Root-mean-square accumulator. */
typedef struct {
    double sum_total, sum_heading, sum_incl;
    long n;
} qahrs_acc_rmse_t;

/** @brief Add one sample's errors (degrees). */
void qahrs_acc_rmse_add(qahrs_acc_rmse_t *a, double total, double heading, double inclination);

/** @brief RMSE values (degrees; NaN if no samples). */
void qahrs_acc_rmse_get(const qahrs_acc_rmse_t *a, double *total, double *heading,
                        double *inclination);

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_ACCURACY_METRIC_H */
