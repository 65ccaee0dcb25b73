/**
 * @file thf_broad_eval.c
 * @brief Prints the BROAD accuracy of the tilt-heading filter: double and float reference and the
 * fixed-point library, first-sample and learned magnetic reference, at 285.7, ~119 and ~59.5 Hz.
 * Usage: thf_broad_eval [broad_dir]   (default: env QAHRS_BROAD_DIR)
 */
#include <stdio.h>
#include <stdlib.h>

#include "thf_broad.h"
#include "thf_run.h"

int main(int argc, char **argv)
{
    const char *dir = argc > 1 ? argv[1] : thf_broad_dir();
    static const double factors[] = {1.0, 2.4, 4.8};
    int fi, ti, v;
    if (!dir) {
        fprintf(stderr, "no BROAD directory (argument or QAHRS_BROAD_DIR)\n");
        return 2;
    }
    for (fi = 0; fi < 3; fi++) {
        double mean[THF_RUN_VARIANTS] = {0};
        int nt = 0;
        printf("rate %.1f Hz: total RMSE deg (heading / inclination for dbl-first)\n",
               285.714 / factors[fi]);
        printf("%-50s", "trial");
        for (v = 0; v < THF_RUN_VARIANTS; v++) {
            printf(" %10s", thf_run_variant_name(v));
        }
        printf("\n");
        for (ti = 0; thf_broad_trials[ti]; ti++) {
            thf_trial_t t0, t;
            if (thf_trial_load(&t0, dir, thf_broad_trials[ti]) != 0) {
                fprintf(stderr, "cannot load %s\n", thf_broad_trials[ti]);
                return 1;
            }
            if (factors[fi] > 1) {
                if (thf_trial_decimate(&t0, factors[fi], &t) != 0) {
                    return 1;
                }
                thf_trial_free(&t0);
            } else {
                t = t0;
            }
            printf("%-50s", thf_broad_trials[ti]);
            for (v = 0; v < THF_RUN_VARIANTS; v++) {
                thf_err_t e;
                if (thf_run(&t, v, &e) != 0) {
                    printf(" %10s", "n/a");
                    continue;
                }
                printf(" %10.3f", thf_err_rmse(&e, 0));
                if (v == 0) {
                    printf(" (%.2f/%.2f)", thf_err_rmse(&e, 1), thf_err_rmse(&e, 2));
                }
                mean[v] += thf_err_rmse(&e, 0);
            }
            printf("\n");
            nt++;
            thf_trial_free(&t);
        }
        printf("%-50s", "MEAN");
        for (v = 0; v < THF_RUN_VARIANTS; v++) {
            printf(" %10.3f", mean[v] / nt);
        }
        printf("\n\n");
    }
    return 0;
}
