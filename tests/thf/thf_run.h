/**
 * @file thf_run.h
 * @brief Runs one filter variant over a BROAD trial and accumulates the error metric.
 */
#ifndef THF_RUN_H
#define THF_RUN_H

#include "thf_broad.h"

/** Variants: 0 double/first-sample ref, 1 double/learned, 2 float/first, 3 float/learned,
 * 4 fixed/first, 5 fixed/learned. */
#define THF_RUN_VARIANTS 6

const char *thf_run_variant_name(int v);

/** @brief Run variant v over t (errors only where t->move). Optionally store the estimated
 * quaternions (NWU, 4 per sample) in q_out. @return 0, or -1 when the variant is unavailable. */
int thf_run_q(const thf_trial_t *t, int v, thf_err_t *e, double *q_out);

static inline int thf_run(const thf_trial_t *t, int v, thf_err_t *e)
{
    return thf_run_q(t, v, e, 0);
}

#endif
