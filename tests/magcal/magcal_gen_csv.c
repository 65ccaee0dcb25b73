/* Writes a simulated by-hand calibration session as CSV (for the qahrs-magcal CLI test):
 *   magcal_gen_csv <seed> <gauss|counts> [hand|flat]
 * columns t,my,mz,mx (deliberately not in x,y,z order), plus a comment line with the truth. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "magcal_session.h"

static int16_t raw[4800][3];

int main(int argc, char **argv)
{
    ms_rng_t rng;
    ms_sensor_t s;
    ms_session_t ses = {MS_HAND, 30, 80, 4800, 0};
    int gauss;
    size_t k;
    if (argc < 3) {
        fprintf(stderr, "usage: magcal_gen_csv seed gauss|counts [hand|flat]\n");
        return 1;
    }
    gauss = strcmp(argv[2], "gauss") == 0;
    if (argc > 3 && strcmp(argv[3], "flat") == 0) {
        ses.kind = MS_FLAT;
    }
    ms_seed(&rng, (uint64_t)atoll(argv[1]));
    ms_random_sensor(&rng, &s);
    ms_generate(&rng, &s, &ses, raw);
    printf("# true hard iron %.1f %.1f %.1f counts\n", s.h[0] / s.lsb, s.h[1] / s.lsb,
           s.h[2] / s.lsb);
    printf("t,my,mz,mx\n");
    for (k = 0; k < ses.offered; k++) {
        if (gauss) {
            printf("%.4f,%.6f,%.6f,%.6f\n", (double)k / 80.0, raw[k][1] * s.lsb, raw[k][2] * s.lsb,
                   raw[k][0] * s.lsb);
        } else {
            printf("%.4f,%d,%d,%d\n", (double)k / 80.0, raw[k][1], raw[k][2], raw[k][0]);
        }
    }
    return 0;
}
