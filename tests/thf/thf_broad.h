/**
 * @file thf_broad.h
 * @brief BROAD trial loader and error metric for the tilt-heading filter tests (host only).
 */
#ifndef THF_BROAD_H
#define THF_BROAD_H

#include <stddef.h>

/** @brief One trial in memory (all double, dataset units: rad/s, m/s^2, uT, ENU truth). */
typedef struct {
    size_t n;
    double rate_hz;
    double *gyr, *acc, *mag; /* 3n each */
    double *qref;            /* 4n, NaN where tracking was lost */
    unsigned char *move;     /* n */
} thf_trial_t;

/** @brief The nine trial file names (NULL-terminated). */
extern const char *const thf_broad_trials[];

/** @brief BROAD directory from env QAHRS_BROAD_DIR, or NULL when absent / unreadable. */
const char *thf_broad_dir(void);

/** @brief Load dir/name (gzip CSV, read through `gzip -dc`). @return 0 ok. */
int thf_trial_load(thf_trial_t *t, const char *dir, const char *name);

/** @brief Resample to rate_in/factor (factor >= 1, need not be an integer): the gyro is averaged
 * over each output interval (so integration is preserved), the other columns are taken at the
 * interval's end. */
int thf_trial_decimate(const thf_trial_t *in, double factor, thf_trial_t *out);

void thf_trial_free(thf_trial_t *t);

/** @brief Accumulates the BROAD error metric: q_est (NWU, w first) vs the ENU reference. */
typedef struct {
    double sum_tot, sum_head, sum_inc;
    size_t n;
} thf_err_t;

void thf_err_add(thf_err_t *e, const double q_nwu[4], const double q_ref_enu[4]);
/** @brief RMSE in degrees: which 0 total, 1 heading, 2 inclination. */
double thf_err_rmse(const thf_err_t *e, int which);

#endif
