/**
 * @file qahrs_sim_cli.c
 * @brief qahrs-sim: write a simulated IMU trajectory (qahrs_sim) as CSV to stdout.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "qahrs_sim.h"

static void usage(FILE *f)
{
    fputs("usage: qahrs-sim [options] > out.csv\n"
          "Simulated attitude history and LSM9DS1-like readings, one CSV row per sample:\n"
          "  t,gx,gy,gz,ax,ay,az,mx,my,mz,qw,qx,qy,qz   (s, rad/s, g, gauss, true q sensor->NWU)\n"
          "  with --truth also: gtx,gty,gtz,atx,aty,atz,mtx,mty,mtz (error-free values)\n"
          "options (defaults in brackets):\n"
          "  --scenario NAME     static | const_rate | slow_rotation | steps_90 | vigorous |\n"
          "                      multi_axis | hand_rotation                        [static]\n"
          "  --rate HZ           sample rate                                        [119]\n"
          "  --duration S        length in seconds                                  [10]\n"
          "  --seed N            seed of all randomness (motion and noise)          [1]\n"
          "  --noise 0|1         white sensor noise (LSM9DS1-like defaults)         [0]\n"
          "  --gyro-noise DPS    gyro noise std per sample [0.03 dps/sqrt(Hz) * sqrt(rate/2)]\n"
          "  --accel-noise G     accel noise std per sample                         [0.0015]\n"
          "  --mag-noise GAUSS   mag noise std per sample                           [0.002]\n"
          "  --gyro-bias X,Y,Z   gyro bias, dps                                     [0,0,0]\n"
          "  --accel-bias X,Y,Z  accelerometer bias, g                              [0,0,0]\n"
          "  --hard-iron X,Y,Z   magnetometer offset h, gauss                       [0,0,0]\n"
          "  --soft-iron 9xV     magnetometer distortion S_dist, row-major          [identity]\n"
          "  --axis X,Y,Z        const_rate axis (sensor frame)                     [0,0,1]\n"
          "  --rate-dps V        const_rate rate / vigorous peak rate  [10 / 500 for vigorous]\n"
          "  --tilt DEG          hand_rotation / multi_axis tilt bound         [45 / 60]\n"
          "  --q0 W,X,Y,Z        initial attitude         [tilted for static, else identity]\n"
          "  --field GAUSS       field strength                                     [0.5]\n"
          "  --dip DEG           inclination, positive down                         [65]\n"
          "  --lin-accel G       peak linear acceleration                           [0]\n"
          "  --truth             append the error-free sensor columns\n"
          "  --help              this text\n",
          f);
}

static int parse_list(const char *s, double *v, int n)
{
    char *end;
    for (int i = 0; i < n; i++) {
        errno = 0;
        v[i] = strtod(s, &end);
        if (end == s || errno != 0) {
            return -1;
        }
        s = end;
        if (i < n - 1) {
            if (*s != ',') {
                return -1;
            }
            s++;
        }
    }
    return *s == '\0' ? 0 : -1;
}

int main(int argc, char **argv)
{
    const char *scen = "static";
    double rate = 119.0, duration = 10.0;
    /* first pass: the options that select the defaults */
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            usage(stdout);
            return 0;
        }
        if (i + 1 < argc) {
            if (strcmp(argv[i], "--scenario") == 0) {
                scen = argv[i + 1];
            } else if (strcmp(argv[i], "--rate") == 0) {
                rate = strtod(argv[i + 1], NULL);
            } else if (strcmp(argv[i], "--duration") == 0) {
                duration = strtod(argv[i + 1], NULL);
            }
        }
    }
    int s = qahrs_sim_scenario_from_name(scen);
    if (s < 0) {
        fprintf(stderr, "qahrs-sim: unknown scenario '%s'\n", scen);
        return 2;
    }
    qahrs_sim_config_t c;
    qahrs_sim_default_config(&c, (qahrs_sim_scenario_t)s, rate, duration);
    int truth = 0;

    for (int i = 1; i < argc; i++) {
        const char *o = argv[i];
        if (strcmp(o, "--truth") == 0) {
            truth = 1;
            continue;
        }
        if (i + 1 >= argc) {
            fprintf(stderr, "qahrs-sim: '%s' needs a value (or is unknown); see --help\n", o);
            return 2;
        }
        const char *v = argv[++i];
        int bad = 0;
        double tmp[9];
        if (strcmp(o, "--scenario") == 0) {
            bad = 0; /* handled in the first pass */
        } else if (strcmp(o, "--rate") == 0 || strcmp(o, "--duration") == 0) {
            bad = parse_list(v, tmp, 1) || !(tmp[0] >= 0.0);
        } else if (strcmp(o, "--seed") == 0) {
            bad = parse_list(v, tmp, 1) || tmp[0] < 0 || tmp[0] > 4294967295.0;
            c.seed = bad ? 0 : (uint32_t)tmp[0];
        } else if (strcmp(o, "--noise") == 0) {
            bad = parse_list(v, tmp, 1);
            c.noise = tmp[0] != 0.0;
        } else if (strcmp(o, "--gyro-noise") == 0) {
            bad = parse_list(v, &c.gyro_noise_dps, 1);
        } else if (strcmp(o, "--accel-noise") == 0) {
            bad = parse_list(v, &c.accel_noise_g, 1);
        } else if (strcmp(o, "--mag-noise") == 0) {
            bad = parse_list(v, &c.mag_noise_gauss, 1);
        } else if (strcmp(o, "--gyro-bias") == 0) {
            bad = parse_list(v, c.gyro_bias_dps, 3);
        } else if (strcmp(o, "--accel-bias") == 0) {
            bad = parse_list(v, c.accel_bias_g, 3);
        } else if (strcmp(o, "--hard-iron") == 0) {
            bad = parse_list(v, c.hard_iron_gauss, 3);
        } else if (strcmp(o, "--soft-iron") == 0) {
            bad = parse_list(v, tmp, 9);
            for (int k = 0; k < 9 && !bad; k++) {
                c.soft_iron[k / 3][k % 3] = tmp[k];
            }
        } else if (strcmp(o, "--axis") == 0) {
            bad = parse_list(v, c.axis, 3);
        } else if (strcmp(o, "--rate-dps") == 0) {
            bad = parse_list(v, &c.rate_dps, 1);
        } else if (strcmp(o, "--tilt") == 0) {
            bad = parse_list(v, &c.tilt_deg, 1);
        } else if (strcmp(o, "--q0") == 0) {
            bad = parse_list(v, tmp, 4);
            c.q0.w = tmp[0];
            c.q0.x = tmp[1];
            c.q0.y = tmp[2];
            c.q0.z = tmp[3];
        } else if (strcmp(o, "--field") == 0) {
            bad = parse_list(v, &c.field_gauss, 1);
        } else if (strcmp(o, "--dip") == 0) {
            bad = parse_list(v, &c.dip_deg, 1);
        } else if (strcmp(o, "--lin-accel") == 0) {
            bad = parse_list(v, &c.lin_accel_g, 1);
        } else {
            fprintf(stderr, "qahrs-sim: unknown option '%s'; see --help\n", o);
            return 2;
        }
        if (bad) {
            fprintf(stderr, "qahrs-sim: bad value '%s' for %s\n", v, o);
            return 2;
        }
    }

    qahrs_sim_stream_t *st = qahrs_sim_stream_open(&c);
    if (st == NULL) {
        fprintf(stderr, "qahrs-sim: invalid configuration (rate, duration, axis, q0 or noise)\n");
        return 2;
    }
    /* stream row by row: long runs need no memory */
    int rc = 0;
    qahrs_sim_sample_t p;
    if (truth) {
        printf("t,gx,gy,gz,ax,ay,az,mx,my,mz,qw,qx,qy,qz,gtx,gty,gtz,atx,aty,atz,mtx,mty,mtz\n");
    } else {
        rc = qahrs_sim_write_csv(stdout, NULL, 0); /* header */
    }
    while (rc == 0 && qahrs_sim_stream_next(st, &p) == 1) {
        if (!truth) {
            /* one row, same format as qahrs_sim_write_csv */
            rc = printf("%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,"
                        "%.17g,%.17g\n",
                        p.t, p.gyro[0], p.gyro[1], p.gyro[2], p.accel[0], p.accel[1], p.accel[2],
                        p.mag[0], p.mag[1], p.mag[2], p.q.w, p.q.x, p.q.y, p.q.z) < 0;
        } else {
            rc = printf("%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,"
                        "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n",
                        p.t, p.gyro[0], p.gyro[1], p.gyro[2], p.accel[0], p.accel[1], p.accel[2],
                        p.mag[0], p.mag[1], p.mag[2], p.q.w, p.q.x, p.q.y, p.q.z, p.gyro_true[0],
                        p.gyro_true[1], p.gyro_true[2], p.accel_true[0], p.accel_true[1],
                        p.accel_true[2], p.mag_true[0], p.mag_true[1], p.mag_true[2]) < 0;
        }
    }
    qahrs_sim_stream_close(st);
    if (rc != 0 || fflush(stdout) != 0) {
        fprintf(stderr, "qahrs-sim: write error\n");
        return 1;
    }
    return 0;
}
