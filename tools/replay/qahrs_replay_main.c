/* qahrs-replay: run a qahrs filter over a CSV log of gyroscope, accelerometer and magnetometer
 * samples and write the attitude estimate as CSV. See print_help() for the interface. */
#include "qahrs_replay.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

enum { C_T, C_GX, C_GY, C_GZ, C_AX, C_AY, C_AZ, C_MX, C_MY, C_MZ, C_COUNT };

static const qahrs_csv_col_t in_cols[C_COUNT] = {
    {"t", 1, 0},  {"gx", 1, 0}, {"gy", 1, 0}, {"gz", 1, 0}, {"ax", 1, 0},
    {"ay", 1, 0}, {"az", 1, 0}, {"mx", 1, 0}, {"my", 1, 0}, {"mz", 1, 0},
};

static void print_help(FILE *f)
{
    fputs(
        "usage: qahrs-replay [options] [INPUT [OUTPUT]]\n"
        "\n"
        "Runs a qahrs attitude filter over a CSV log and writes the estimate as CSV.\n"
        "INPUT and OUTPUT default to standard input and output; '-' names them explicitly.\n"
        "\n"
        "Input: comma-separated, first non-blank line is a header naming at least the columns\n"
        "  t,gx,gy,gz,ax,ay,az,mx,my,mz (any order, any case; other columns are ignored).\n"
        "  t: seconds, strictly increasing. gx..gz: rad/s, sensor frame.\n"
        "  ax..az and mx..mz: any consistent units (only their directions are used); the\n"
        "  accelerometer reads +1 g on the sensor axis that points up at rest.\n"
        "  Blank lines and lines starting with '#' are skipped. Every field of a used column\n"
        "  must be a finite decimal number; lines are at most 4096 bytes.\n"
        "Output: header t,qw,qx,qy,qz,roll,pitch,yaw; q maps sensor to earth (NWU: x north,\n"
        "  y west, z up), w first; roll, pitch, yaw in degrees (ZYX: R = Rz(yaw) Ry(pitch) Rx(roll)).\n"
        "  Each row is the estimate after the update with that input row.\n"
        "\n"
        "Options:\n"
        "  --impl NAME      fixed (lib/, Q16.16; default), float, double (float twin), or ref\n"
        "                   (the tools' independent double-precision reference)\n"
        "  --filter NAME    marg (default): Madgwick, gyro + accel + mag; imu: Madgwick,\n"
        "                   gyro + accel; thf: tilt-heading filter (rest gyro bias, magnetic\n"
        "                   disturbance rejection), reference field from the first sample;\n"
        "                   thf-learn: the same, reference field learned. A zero magnetometer\n"
        "                   row makes thf a 6-axis update. thf needs a constant rate (within 1 %)\n"
        "                   and is not in --impl ref.\n"
        "  --beta B         Madgwick gain in rad/s (default 0.1)\n"
        "  --accel-one-g G  accelerometer reading at 1 g in the input's unit (default 1 = g;\n"
        "                   9.80665 for m/s^2). Used by thf only (Madgwick uses directions);\n"
        "                   a first row far from 1 g (outside 1/3..3 g) is an error.\n"
        "  --rate HZ        constant sample rate; or\n"
        "  --dt S           constant sample period. Without either, the period of row k is\n"
        "                   t[k] - t[k-1] (row 0 uses t[1] - t[0]).\n"
        "  --init MODE      settle (default): start from the attitude given by the first row\n"
        "                   (z up along the accelerometer, x along the horizontal magnetic field;\n"
        "                   with --filter imu the sensor x axis is taken as north), or identity.\n"
        "                   thf always starts from its first sample by itself.\n"
        "  --accel-scale K  multiply accelerometer values by K > 0 before filtering (default 1)\n"
        "  --mag-scale K    multiply magnetometer values by K > 0 before filtering (default 1)\n"
        "                   The fixed implementation takes Q16.16 inputs, |x| < 32767: larger\n"
        "                   values are an error; scale raw counts down (directions are unchanged).\n"
        "                   Keep magnitudes well above 2^-16 too (e.g. uT or m/s^2, not T).\n"
        "  -h, --help       this text\n"
        "\n"
        "Exit status: 0 on success, 1 on bad input (the message names the line), 2 on bad usage.\n",
        f);
}

static int parse_num(const char *opt, const char *s, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *end != '\0' || errno == ERANGE || !isfinite(v)) {
        fprintf(stderr, "qahrs-replay: %s: '%s' is not a finite number\n", opt, s);
        return -1;
    }
    *out = v;
    return 0;
}

typedef struct {
    qahrs_impl_t impl;
    qahrs_filter_t filter;
    double beta, dt, ascale, mscale, one_g;
    int settle;
    const char *in, *out;
} options_t;

/* Returns 0 to run, 1 after --help, 2 on a usage error. */
static int parse_args(int argc, char **argv, options_t *o)
{
    int npos = 0;
    o->impl = QAHRS_IMPL_FIXED;
    o->filter = QAHRS_FILTER_MARG;
    o->beta = 0.1;
    o->dt = 0.0;
    o->ascale = o->mscale = o->one_g = 1.0;
    o->settle = 1;
    o->in = o->out = "-";
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            print_help(stdout);
            return 1;
        }
        if (a[0] == '-' && a[1] == '-' && a[2] != '\0') {
            if (i + 1 >= argc) {
                fprintf(stderr, "qahrs-replay: option %s needs a value (see --help)\n", a);
                return 2;
            }
            const char *v = argv[++i];
            double x = 0.0;
            if (strcmp(a, "--impl") == 0) {
                int k = qahrs_impl_parse(v);
                if (k < 0) {
                    fprintf(stderr, "qahrs-replay: --impl: unknown '%s' (fixed|float|double|ref)\n",
                            v);
                    return 2;
                }
                o->impl = (qahrs_impl_t)k;
            } else if (strcmp(a, "--filter") == 0) {
                int k = qahrs_filter_parse(v);
                if (k < 0) {
                    fprintf(stderr, "qahrs-replay: --filter: unknown '%s' (imu|marg|thf|thf-learn)\n",
                            v);
                    return 2;
                }
                o->filter = (qahrs_filter_t)k;
            } else if (strcmp(a, "--init") == 0) {
                if (strcmp(v, "settle") == 0) {
                    o->settle = 1;
                } else if (strcmp(v, "identity") == 0) {
                    o->settle = 0;
                } else {
                    fprintf(stderr, "qahrs-replay: --init: unknown '%s' (settle|identity)\n", v);
                    return 2;
                }
            } else if (strcmp(a, "--beta") == 0) {
                if (parse_num(a, v, &x))
                    return 2;
                if (x < 0.0) {
                    fprintf(stderr, "qahrs-replay: --beta must be >= 0\n");
                    return 2;
                }
                o->beta = x;
            } else if (strcmp(a, "--rate") == 0 || strcmp(a, "--dt") == 0) {
                if (parse_num(a, v, &x))
                    return 2;
                if (!(x > 0.0)) {
                    fprintf(stderr, "qahrs-replay: %s must be > 0\n", a);
                    return 2;
                }
                o->dt = strcmp(a, "--rate") == 0 ? 1.0 / x : x;
            } else if (strcmp(a, "--accel-one-g") == 0) {
                if (parse_num(a, v, &x))
                    return 2;
                if (!(x > 0.0)) {
                    fprintf(stderr, "qahrs-replay: %s must be > 0\n", a);
                    return 2;
                }
                o->one_g = x;
            } else if (strcmp(a, "--accel-scale") == 0 || strcmp(a, "--mag-scale") == 0) {
                if (parse_num(a, v, &x))
                    return 2;
                if (!(x > 0.0)) {
                    fprintf(stderr, "qahrs-replay: %s must be > 0\n", a);
                    return 2;
                }
                if (a[2] == 'a')
                    o->ascale = x;
                else
                    o->mscale = x;
            } else {
                fprintf(stderr, "qahrs-replay: unknown option %s (see --help)\n", a);
                return 2;
            }
            continue;
        }
        if (a[0] == '-' && a[1] != '\0') {
            fprintf(stderr, "qahrs-replay: unknown option %s (see --help)\n", a);
            return 2;
        }
        if (npos == 0)
            o->in = a;
        else if (npos == 1)
            o->out = a;
        else {
            fprintf(stderr, "qahrs-replay: too many file arguments (see --help)\n");
            return 2;
        }
        npos++;
    }
    if (!qahrs_filter_available(o->impl, o->filter)) {
        fprintf(stderr, "qahrs-replay: --filter %s of --impl %s is not built into this binary\n",
                qahrs_filter_name(o->filter), qahrs_impl_name(o->impl));
        return 2;
    }
    return 0;
}

static void sample_vectors(const options_t *o, const double *v, double g[3], double a[3],
                           double m[3])
{
    for (int i = 0; i < 3; i++) {
        g[i] = v[C_GX + i];
        a[i] = v[C_AX + i] * o->ascale;
        m[i] = v[C_MX + i] * o->mscale;
    }
}

static int write_row(FILE *out, double t, const qahrs_engine_t *e)
{
    double q[4], rpy[3];
    qahrs_engine_quat(e, q);
    qahrs_engine_euler_deg(e, rpy);
    return fprintf(out, "%.15g,%.9f,%.9f,%.9f,%.9f,%.6f,%.6f,%.6f\n", t, q[0], q[1], q[2], q[3],
                   rpy[0], rpy[1], rpy[2]) < 0;
}

static int run(const options_t *o, FILE *in, const char *in_name, FILE *out)
{
    static qahrs_csv_reader_t r; /* large line buffer: not on the stack */
    double cur[C_COUNT], nxt[C_COUNT];
    if (qahrs_csv_open(&r, in, in_name, in_cols, C_COUNT)) {
        fprintf(stderr, "qahrs-replay: %s\n", r.err);
        return 1;
    }
    int rc = qahrs_csv_next(&r, cur);
    if (rc < 0) {
        fprintf(stderr, "qahrs-replay: %s\n", r.err);
        return 1;
    }
    if (rc == 0) {
        fprintf(stderr, "qahrs-replay: %s:%ld: no data rows after the header\n", r.name, r.line);
        return 1;
    }
    long cur_line = r.line;
    int have_next = qahrs_csv_next(&r, nxt);
    if (have_next < 0) {
        fprintf(stderr, "qahrs-replay: %s\n", r.err);
        return 1;
    }
    double dt = o->dt;
    if (dt == 0.0) {
        if (!have_next) {
            fprintf(stderr,
                    "qahrs-replay: %s:%ld: one data row only: give --rate or --dt to set the "
                    "sample period\n",
                    r.name, cur_line);
            return 1;
        }
        dt = nxt[C_T] - cur[C_T];
    }
    qahrs_engine_t e;
    if (have_next && !(nxt[C_T] > cur[C_T])) {
        fprintf(stderr, "qahrs-replay: %s:%ld: t = %.15g is not greater than the previous %.15g\n",
                r.name, r.line, nxt[C_T], cur[C_T]);
        return 1;
    }
    qahrs_engine_cfg_t cfg;
    qahrs_engine_default_config(&cfg);
    cfg.beta = o->beta;
    cfg.dt = dt;
    cfg.accel_one_g = o->one_g * o->ascale;
    if (qahrs_engine_init(&e, o->impl, o->filter, &cfg)) {
        fprintf(stderr, "qahrs-replay: %s:%ld: %s\n", r.name, cur_line, e.err);
        return 1;
    }
    double g[3], a[3], m[3];
    sample_vectors(o, cur, g, a, m);
    if (qahrs_filter_self_starting(o->filter)) {
        /* The tilt-heading filter works in g: catch a wrong --accel-one-g (a log in m/s^2 read
         * as g, say) on the first row instead of filtering garbage. */
        double ng = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]) / cfg.accel_one_g;
        if (!(ng > 1.0 / 3.0 && ng < 3.0)) {
            fprintf(stderr,
                    "qahrs-replay: %s:%ld: the first accelerometer row reads %.3g g with "
                    "--accel-one-g %g: give the reading at 1 g in the file's unit (1 for g, "
                    "9.80665 for m/s^2)\n",
                    r.name, cur_line, ng, o->one_g);
            return 1;
        }
    }
    if (o->settle && !qahrs_filter_self_starting(o->filter)) {
        double q0[4];
        if (qahrs_replay_settle(a, o->filter == QAHRS_FILTER_MARG ? m : NULL, q0)) {
            fprintf(stderr,
                    "qahrs-replay: %s:%ld: --init settle needs a non-zero accelerometer vector "
                    "in the first row (or use --init identity)\n",
                    r.name, cur_line);
            return 1;
        }
        if (qahrs_engine_set_quat(&e, q0)) {
            fprintf(stderr, "qahrs-replay: %s:%ld: %s\n", r.name, cur_line, e.err);
            return 1;
        }
    }
    fputs("t,qw,qx,qy,qz,roll,pitch,yaw\n", out);
    for (;;) {
        if (qahrs_engine_update(&e, g, a, m)) {
            fprintf(stderr, "qahrs-replay: %s:%ld: %s\n", r.name, cur_line, e.err);
            return 1;
        }
        if (write_row(out, cur[C_T], &e)) {
            fprintf(stderr, "qahrs-replay: write error: %s\n", strerror(errno));
            return 1;
        }
        if (!have_next)
            break;
        double t_prev = cur[C_T];
        memcpy(cur, nxt, sizeof cur);
        cur_line = r.line;
        have_next = qahrs_csv_next(&r, nxt);
        if (have_next < 0) {
            fprintf(stderr, "qahrs-replay: %s\n", r.err);
            return 1;
        }
        if (have_next && !(nxt[C_T] > cur[C_T])) {
            fprintf(stderr,
                    "qahrs-replay: %s:%ld: t = %.15g is not greater than the previous %.15g\n",
                    r.name, r.line, nxt[C_T], cur[C_T]);
            return 1;
        }
        if (o->dt == 0.0 && qahrs_engine_set_dt(&e, cur[C_T] - t_prev)) {
            fprintf(stderr, "qahrs-replay: %s:%ld: %s\n", r.name, cur_line, e.err);
            return 1;
        }
        sample_vectors(o, cur, g, a, m);
    }
    return 0;
}

int main(int argc, char **argv)
{
    options_t o;
    int rc = parse_args(argc, argv, &o);
    if (rc == 1)
        return 0;
    if (rc)
        return 2;
    FILE *in = stdin, *out = stdout;
    const char *in_name = "<stdin>";
    if (strcmp(o.in, "-") != 0) {
        in = fopen(o.in, "rb");
        if (!in) {
            fprintf(stderr, "qahrs-replay: cannot open %s: %s\n", o.in, strerror(errno));
            return 1;
        }
        in_name = o.in;
    }
    if (strcmp(o.out, "-") != 0) {
        out = fopen(o.out, "w");
        if (!out) {
            fprintf(stderr, "qahrs-replay: cannot create %s: %s\n", o.out, strerror(errno));
            if (in != stdin)
                fclose(in);
            return 1;
        }
    }
    rc = run(&o, in, in_name, out);
    if (in != stdin)
        fclose(in);
    if (fflush(out) != 0 || ferror(out)) {
        fprintf(stderr, "qahrs-replay: write error: %s\n", strerror(errno));
        rc = 1;
    }
    if (out != stdout && fclose(out) != 0)
        rc = 1;
    return rc;
}
