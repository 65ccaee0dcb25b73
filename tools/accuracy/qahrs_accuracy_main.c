/* qahrs-accuracy: BROAD accuracy report of every built implementation of the qahrs filters.
 * See print_help() for the interface and accuracy_metric.h for the metric. */
#define _POSIX_C_SOURCE 200809L /* popen, opendir */

#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "accuracy_metric.h"
#include "qahrs_replay.h"

#define EXIT_SKIP  77
#define MAX_TRIALS 64
#define MAX_DEC    4

enum { C_T, C_GX, C_GY, C_GZ, C_AX, C_AY, C_AZ, C_MX, C_MY, C_MZ, C_QW, C_QX, C_QY, C_QZ, C_MOV,
       C_COUNT };

static const qahrs_csv_col_t broad_cols[C_COUNT] = {
    {"t", 1, 0},  {"gx", 1, 0}, {"gy", 1, 0}, {"gz", 1, 0}, {"ax", 1, 0},
    {"ay", 1, 0}, {"az", 1, 0}, {"mx", 1, 0}, {"my", 1, 0}, {"mz", 1, 0},
    {"qw", 1, 1}, {"qx", 1, 1}, {"qy", 1, 1}, {"qz", 1, 1}, {"movement", 1, 0},
};

/* Sanity figures of a correct double Madgwick MARG, beta 0.12, settled start (issue 5). They
 * check the reference implementation, not qahrs. */
static const struct {
    const char *prefix;
    double total;
} ref_expect[] = {{"02_", 1.67}, {"07_", 4.51}, {"09_", 2.53}, {"11_", 3.91}, {"16_", 4.41},
                  {"25_", 3.33}, {"27_", 8.78}, {"29_", 5.95}, {"33_", 10.22}};
#define REF_EXPECT_N (sizeof ref_expect / sizeof ref_expect[0])

typedef struct {
    char name[128];
    long n, scored;
    double rate_hz;
    int ok[QAHRS_FILTER_COUNT][QAHRS_IMPL_COUNT];
    double rmse[QAHRS_FILTER_COUNT][QAHRS_IMPL_COUNT][3]; /* total, heading, inclination */
} trial_t;

typedef struct {
    const char *dir, *out_dir, *trace;
    double beta, ref_tol, fixed_tol;
    int check_ref, check_fixed;
    int use_impl[QAHRS_IMPL_COUNT];
    int use_filter[QAHRS_FILTER_COUNT];
    int decim[MAX_DEC]; /* decimation factors, decim[0] = 1 */
    int ndec;
} options_t;

/* BROAD's accelerometer is in m/s^2; the tilt-heading filter wants its 1 g reading. */
#define BROAD_ONE_G 9.80665

static int run_wanted(const options_t *o, int f, int k)
{
    return o->use_filter[f] && o->use_impl[k] && qahrs_filter_available((qahrs_impl_t)k,
                                                                         (qahrs_filter_t)f);
}

static void print_help(void)
{
    fputs("usage: qahrs-accuracy [options]\n"
          "\n"
          "Runs the filters of every built implementation (fixed, float, double, ref) over the\n"
          "BROAD trials (*.csv.gz, decompressed with `gzip -dc`) and scores them with the BROAD\n"
          "metric (RMSE of total, heading and inclination error over movement == 1 samples,\n"
          "rows without truth skipped). Madgwick starts from the attitude settled on the trial's\n"
          "first sample; the tilt-heading filter starts from its first sample by itself. Writes\n"
          "accuracy.csv, accuracy.md and traces accuracy_trace_<trial>.csv (every 4th sample,\n"
          "for plot_accuracy.py) into the output directory and prints the tables.\n"
          "\n"
          "Options:\n"
          "  --broad-dir DIR    trials (default $QAHRS_BROAD_DIR, else ../shared/data/broad)\n"
          "  --out-dir DIR      where to write the report (default .)\n"
          "  --beta B           Madgwick gain (default 0.12)\n"
          "  --impl LIST        comma-separated subset of fixed,float,double,ref (default all)\n"
          "  --filter LIST      subset of imu,marg,thf,thf-learn (default marg,thf,thf-learn)\n"
          "  --trace LIST       comma-separated trial prefixes whose trace is written\n"
          "                     (default 02_,29_: slow rotation, stationary magnet)\n"
          "  --decimate LIST    also score the trials decimated by these integer factors\n"
          "                     (gyro: block mean; accel, mag, truth: the block's last sample),\n"
          "                     e.g. 2,5 for 142.9 and 57.1 Hz (default: none)\n"
          "  --check-ref TOL    fail unless the ref Madgwick MARG total RMSE is within TOL deg\n"
          "                     of the issue's sanity figures on every trial\n"
          "  --check-fixed TOL  fail unless |fixed - double| total RMSE <= TOL deg on every\n"
          "                     trial, for every filter (double = float twin's double build, or\n"
          "                     the THF reference; for Madgwick also the independent ref),\n"
          "                     at the native rate (decimated rates: reported, flagged 'note')\n"
          "\n"
          "Exit status: 0 ok, 1 error or failed check, 77 data absent (skipped).\n",
          stdout);
}

static int parse_tol(const char *s, double *out)
{
    char *end;
    double v = strtod(s, &end);
    if (end == s || *end || !(v >= 0.0) || !isfinite(v)) {
        fprintf(stderr, "qahrs-accuracy: bad tolerance '%s'\n", s);
        return -1;
    }
    *out = v;
    return 0;
}

static int parse_args(int argc, char **argv, options_t *o)
{
    memset(o, 0, sizeof *o);
    const char *env = getenv("QAHRS_BROAD_DIR");
    o->dir = (env && *env) ? env : "../shared/data/broad";
    o->out_dir = ".";
    o->trace = "02_,29_";
    o->decim[0] = 1;
    o->ndec = 1;
    o->beta = 0.12;
    for (int i = 0; i < QAHRS_IMPL_COUNT; i++)
        o->use_impl[i] = qahrs_impl_available((qahrs_impl_t)i);
    o->use_filter[QAHRS_FILTER_MARG] = o->use_filter[QAHRS_FILTER_THF] =
        o->use_filter[QAHRS_FILTER_THF_LEARN] = 1;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            print_help();
            return 1;
        }
        if (i + 1 >= argc) {
            fprintf(stderr, "qahrs-accuracy: unknown option or missing value: %s\n", a);
            return 2;
        }
        const char *v = argv[++i];
        if (strcmp(a, "--broad-dir") == 0) {
            o->dir = v;
        } else if (strcmp(a, "--out-dir") == 0) {
            o->out_dir = v;
        } else if (strcmp(a, "--trace") == 0) {
            o->trace = v;
        } else if (strcmp(a, "--beta") == 0) {
            if (parse_tol(v, &o->beta))
                return 2;
        } else if (strcmp(a, "--check-ref") == 0) {
            o->check_ref = 1;
            if (parse_tol(v, &o->ref_tol))
                return 2;
        } else if (strcmp(a, "--check-fixed") == 0) {
            o->check_fixed = 1;
            if (parse_tol(v, &o->fixed_tol))
                return 2;
        } else if (strcmp(a, "--decimate") == 0) {
            char buf[128];
            snprintf(buf, sizeof buf, "%s", v);
            for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
                char *end;
                long k = strtol(tok, &end, 10);
                if (*end || k < 2 || k > 64 || o->ndec == MAX_DEC) {
                    fprintf(stderr, "qahrs-accuracy: --decimate: '%s' is not a factor 2..64 "
                                    "(at most %d factors)\n",
                            tok, MAX_DEC - 1);
                    return 2;
                }
                o->decim[o->ndec++] = (int)k;
            }
        } else if (strcmp(a, "--filter") == 0) {
            char buf[128];
            snprintf(buf, sizeof buf, "%s", v);
            memset(o->use_filter, 0, sizeof o->use_filter);
            for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
                int k = qahrs_filter_parse(tok);
                if (k < 0) {
                    fprintf(stderr, "qahrs-accuracy: unknown filter '%s'\n", tok);
                    return 2;
                }
                o->use_filter[k] = 1;
            }
        } else if (strcmp(a, "--impl") == 0) {
            char buf[128];
            snprintf(buf, sizeof buf, "%s", v);
            memset(o->use_impl, 0, sizeof o->use_impl);
            for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
                int k = qahrs_impl_parse(tok);
                if (k < 0) {
                    fprintf(stderr, "qahrs-accuracy: unknown implementation '%s'\n", tok);
                    return 2;
                }
                if (!qahrs_impl_available((qahrs_impl_t)k)) {
                    fprintf(stderr, "qahrs-accuracy: note: implementation '%s' is not built\n",
                            tok);
                    continue;
                }
                o->use_impl[k] = 1;
            }
        } else {
            fprintf(stderr, "qahrs-accuracy: unknown option %s\n", a);
            return 2;
        }
    }
    return 0;
}

/* True if name starts with one of the comma-separated prefixes in list. */
static int traced(const char *list, const char *name)
{
    for (const char *p = list; *p;) {
        size_t len = strcspn(p, ",");
        if (len > 0 && strncmp(name, p, len) == 0)
            return 1;
        p += len;
        if (*p == ',')
            p++;
    }
    return 0;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp((const char *)a, (const char *)b);
}

/* Sorted list of *.csv.gz names in dir. Returns the count, or -1 if dir cannot be read. */
static int list_trials(const char *dir, char (*names)[256], int max)
{
    DIR *d = opendir(dir);
    if (!d)
        return -1;
    int n = 0;
    struct dirent *de;
    while ((de = readdir(d)) != NULL && n < max) {
        size_t len = strlen(de->d_name);
        if (len > 7 && len < 256 && strcmp(de->d_name + len - 7, ".csv.gz") == 0)
            memcpy(names[n++], de->d_name, len + 1);
    }
    closedir(d);
    qsort(names, (size_t)n, sizeof names[0], cmp_str);
    return n;
}

typedef struct {
    double *v; /* n * C_COUNT */
    long n;
} data_t;

static int load_trial(const char *path, data_t *d)
{
    static qahrs_csv_reader_t r;
    if (strchr(path, '\'')) {
        fprintf(stderr, "qahrs-accuracy: path %s contains a quote\n", path);
        return -1;
    }
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "gzip -dc '%s'", path);
    FILE *p = popen(cmd, "r");
    if (!p) {
        fprintf(stderr, "qahrs-accuracy: cannot run %s: %s\n", cmd, strerror(errno));
        return -1;
    }
    long cap = 65536;
    d->n = 0;
    d->v = malloc((size_t)cap * C_COUNT * sizeof(double));
    int rc = d->v ? qahrs_csv_open(&r, p, path, broad_cols, C_COUNT) : -1;
    while (rc == 0) {
        if (d->n == cap) {
            cap *= 2;
            double *nv = realloc(d->v, (size_t)cap * C_COUNT * sizeof(double));
            if (!nv) {
                rc = -1;
                snprintf(r.err, sizeof r.err, "out of memory");
                break;
            }
            d->v = nv;
        }
        double *row = d->v + d->n * C_COUNT;
        int k = qahrs_csv_next(&r, row);
        if (k < 0) {
            rc = -1;
            break;
        }
        if (k == 0)
            break;
        if (d->n > 0 && !(row[C_T] > row[C_T - C_COUNT])) {
            snprintf(r.err, sizeof r.err, "line %ld: t not increasing", r.line);
            rc = -1;
            break;
        }
        d->n++;
    }
    int st = pclose(p);
    if (rc != 0) {
        fprintf(stderr, "qahrs-accuracy: %s: %s%s\n", path, r.err,
                st != 0 ? " (and `gzip -dc` failed: is gzip installed, is the file intact?)" : "");
        return -1;
    }
    if (st != 0) {
        fprintf(stderr, "qahrs-accuracy: gzip -dc %s failed (status %d)\n", path, st);
        return -1;
    }
    if (d->n < 2) {
        fprintf(stderr, "qahrs-accuracy: %s: fewer than two rows\n", path);
        return -1;
    }
    return 0;
}

/* N rows -> one: the gyro is the block mean (the mean rate over the new, longer interval, which
 * is what the integration needs); accelerometer, magnetometer, time, truth and movement are the
 * block's last row (no added delay; averaging them too lags them by (N-1)/2 samples, which costs
 * the tilt-heading filter ~0.5 deg at 57 Hz on BROAD). Same scheme as tests/thf. */
static int decimate(const data_t *d, int n, data_t *out)
{
    out->n = d->n / n;
    out->v = malloc((size_t)(out->n > 0 ? out->n : 1) * C_COUNT * sizeof(double));
    if (!out->v)
        return -1;
    for (long k = 0; k < out->n; k++) {
        double *o = out->v + k * C_COUNT;
        const double *last = d->v + ((k + 1) * n - 1) * C_COUNT;
        memcpy(o, last, C_COUNT * sizeof(double));
        for (int c = C_GX; c <= C_GZ; c++) {
            double sum = 0.0;
            for (int j = 0; j < n; j++)
                sum += d->v[(k * n + j) * C_COUNT + c];
            o[c] = sum / n;
        }
    }
    return 0;
}

static int run_one(const data_t *d, trial_t *tr, qahrs_impl_t impl, qahrs_filter_t filter,
                   double beta, double *est_q /* n*4 or NULL */)
{
    qahrs_engine_t e;
    qahrs_engine_cfg_t cfg;
    qahrs_engine_default_config(&cfg);
    cfg.beta = beta;
    cfg.dt = 1.0 / tr->rate_hz;
    cfg.accel_one_g = BROAD_ONE_G;
    if (qahrs_engine_init(&e, impl, filter, &cfg)) {
        fprintf(stderr, "qahrs-accuracy: %s: %s\n", tr->name, e.err);
        return -1;
    }
    const double *r0 = d->v;
    double q0[4];
    if (!qahrs_filter_self_starting(filter) &&
        (qahrs_replay_settle(r0 + C_AX, filter == QAHRS_FILTER_IMU ? NULL : r0 + C_MX, q0) ||
         qahrs_engine_set_quat(&e, q0))) {
        fprintf(stderr, "qahrs-accuracy: %s: cannot settle on the first sample\n", tr->name);
        return -1;
    }
    qahrs_acc_rmse_t acc = {0};
    for (long i = 0; i < d->n; i++) {
        const double *row = d->v + i * C_COUNT;
        if (qahrs_engine_update(&e, row + C_GX, row + C_AX, row + C_MX)) {
            fprintf(stderr, "qahrs-accuracy: %s row %ld: %s\n", tr->name, i + 2, e.err);
            return -1;
        }
        double q[4];
        qahrs_engine_quat(&e, q);
        if (est_q)
            memcpy(est_q + 4 * i, q, sizeof q);
        if (row[C_MOV] != 1.0 || isnan(row[C_QW]) || isnan(row[C_QX]) || isnan(row[C_QY]) ||
            isnan(row[C_QZ]))
            continue;
        double et, eh, ei;
        qahrs_acc_errors(q, row + C_QW, &et, &eh, &ei);
        qahrs_acc_rmse_add(&acc, et, eh, ei);
    }
    tr->scored = acc.n;
    qahrs_acc_rmse_get(&acc, &tr->rmse[filter][impl][0], &tr->rmse[filter][impl][1],
                       &tr->rmse[filter][impl][2]);
    tr->ok[filter][impl] = 1;
    return 0;
}

/* Runs in the plot trace: Madgwick and THF, fixed and their double reference. */
#define TRACE_MAX 4
typedef struct {
    qahrs_filter_t filter;
    qahrs_impl_t impl;
    double *q;
} trace_run_t;

static void write_trace(const char *path, const data_t *d, const trial_t *tr,
                        const trace_run_t *runs, int nruns)
{
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "qahrs-accuracy: cannot write %s\n", path);
        return;
    }
    fprintf(f, "# trial %s; Euler ZYX degrees in NWU; err_* = total error deg\n", tr->name);
    fprintf(f, "t,movement,truth_roll,truth_pitch,truth_yaw");
    for (int k = 0; k < nruns; k++) {
        const char *fn = qahrs_filter_name(runs[k].filter), *in = qahrs_impl_name(runs[k].impl);
        fprintf(f, ",%s_%s_roll,%s_%s_pitch,%s_%s_yaw,err_%s_%s", fn, in, fn, in, fn, in, fn, in);
    }
    fputc('\n', f);
    for (long i = 0; i < d->n; i += 4) {
        const double *row = d->v + i * C_COUNT;
        double tq[4], rpy[3] = {NAN, NAN, NAN};
        int have_truth = !isnan(row[C_QW]);
        if (have_truth) {
            qahrs_acc_enu_to_nwu(row + C_QW, tq);
            qahrs_replay_euler_deg(tq, rpy);
        }
        fprintf(f, "%.4f,%.0f,%.4f,%.4f,%.4f", row[C_T], row[C_MOV], rpy[0], rpy[1], rpy[2]);
        for (int k = 0; k < nruns; k++) {
            double erpy[3], et = NAN, eh, ei;
            qahrs_replay_euler_deg(runs[k].q + 4 * i, erpy);
            if (have_truth)
                qahrs_acc_errors(runs[k].q + 4 * i, row + C_QW, &et, &eh, &ei);
            fprintf(f, ",%.4f,%.4f,%.4f,%.4f", erpy[0], erpy[1], erpy[2], et);
        }
        fputc('\n', f);
    }
    fclose(f);
}

static FILE *open_out(const options_t *o, const char *file, char *path, size_t len)
{
    snprintf(path, len, "%s/%s", o->out_dir, file);
    FILE *f = fopen(path, "w");
    if (!f)
        fprintf(stderr, "qahrs-accuracy: cannot write %s: %s\n", path, strerror(errno));
    return f;
}

/* The double-precision reference the fixed code is compared with: the float twin's double build
 * (or the THF reference) when built, else the independent reference. -1 if none. */
static int double_impl(const options_t *o, int f)
{
    if (run_wanted(o, f, QAHRS_IMPL_DOUBLE))
        return QAHRS_IMPL_DOUBLE;
    if (run_wanted(o, f, QAHRS_IMPL_REF))
        return QAHRS_IMPL_REF;
    return -1;
}

static const char *filter_title(int f)
{
    switch (f) {
    case QAHRS_FILTER_IMU:
        return "Madgwick IMU, settled start";
    case QAHRS_FILTER_MARG:
        return "Madgwick MARG, settled start";
    case QAHRS_FILTER_THF:
        return "tilt-heading filter (thf), first-sample field reference";
    default:
        return "tilt-heading filter (thf-learn), learned field reference";
    }
}

static void write_tables(FILE *f, const options_t *o, const trial_t *t, int nt, int markdown)
{
    static const char *const what[3] = {"total", "heading", "inclination"};
    for (int fl = 0; fl < QAHRS_FILTER_COUNT; fl++) {
        int any = 0;
        for (int k = 0; k < QAHRS_IMPL_COUNT; k++)
            any |= run_wanted(o, fl, k);
        if (!any)
            continue;
        const int dimpl = double_impl(o, fl);
        const int diff = dimpl >= 0 && run_wanted(o, fl, QAHRS_IMPL_FIXED);
        fprintf(f, "\n%s %s\n", markdown ? "##" : "==", filter_title(fl));
        for (int m = 0; m < 3; m++) {
            fprintf(f, "\n%s RMSE (deg), %s", what[m], qahrs_filter_name((qahrs_filter_t)fl));
            if (fl <= QAHRS_FILTER_MARG)
                fprintf(f, ", beta %g", o->beta);
            fprintf(f, "\n\n");
            fprintf(f, "| trial | scored |");
            for (int k = 0; k < QAHRS_IMPL_COUNT; k++)
                if (run_wanted(o, fl, k))
                    fprintf(f, " %s |", qahrs_impl_name((qahrs_impl_t)k));
            if (diff)
                fprintf(f, " fixed-%s |", qahrs_impl_name((qahrs_impl_t)dimpl));
            fprintf(f, "\n|---|---:|");
            for (int k = 0; k < QAHRS_IMPL_COUNT; k++)
                if (run_wanted(o, fl, k))
                    fprintf(f, "---:|");
            if (diff)
                fprintf(f, "---:|");
            fputc('\n', f);
            double sum[QAHRS_IMPL_COUNT + 1] = {0};
            for (int i = 0; i < nt; i++) {
                fprintf(f, "| %.60s | %ld |", t[i].name, t[i].scored);
                for (int k = 0; k < QAHRS_IMPL_COUNT; k++) {
                    if (!run_wanted(o, fl, k))
                        continue;
                    fprintf(f, " %.3f |", t[i].rmse[fl][k][m]);
                    sum[k] += t[i].rmse[fl][k][m];
                }
                if (diff) {
                    double dd = t[i].rmse[fl][QAHRS_IMPL_FIXED][m] - t[i].rmse[fl][dimpl][m];
                    fprintf(f, " %+.4f |", dd);
                    sum[QAHRS_IMPL_COUNT] += dd;
                }
                fputc('\n', f);
            }
            fprintf(f, "| %s | |", markdown ? "**mean**" : "mean");
            for (int k = 0; k < QAHRS_IMPL_COUNT; k++)
                if (run_wanted(o, fl, k))
                    fprintf(f, " %s%.3f%s |", markdown ? "**" : "", sum[k] / nt,
                            markdown ? "**" : "");
            if (diff)
                fprintf(f, " %+.4f |", sum[QAHRS_IMPL_COUNT] / nt);
            fputc('\n', f);
        }
    }
}

/* One line per rate x filter x implementation: mean RMSE over the trials, and the worst
 * |fixed - double| total RMSE difference over the trials. */
static void write_summary(FILE *f, const options_t *o, trial_t (*t)[MAX_TRIALS], int nt)
{
    fprintf(f, "\n| rate (Hz) | filter | impl | mean total | mean heading | mean inclination | "
               "worst abs(fixed-double) total |\n|---:|---|---|---:|---:|---:|---:|\n");
    for (int j = 0; j < o->ndec; j++) {
        for (int fl = 0; fl < QAHRS_FILTER_COUNT; fl++) {
            const int dimpl = double_impl(o, fl);
            for (int k = 0; k < QAHRS_IMPL_COUNT; k++) {
                if (!run_wanted(o, fl, k))
                    continue;
                double m[3] = {0, 0, 0}, worst = 0.0;
                for (int i = 0; i < nt; i++) {
                    for (int c = 0; c < 3; c++)
                        m[c] += t[j][i].rmse[fl][k][c] / nt;
                    if (dimpl >= 0)
                        worst = fmax(worst, fabs(t[j][i].rmse[fl][k][0] - t[j][i].rmse[fl][dimpl][0]));
                }
                fprintf(f, "| %.1f | %s | %s | %.3f | %.3f | %.3f |", t[j][0].rate_hz,
                        qahrs_filter_name((qahrs_filter_t)fl), qahrs_impl_name((qahrs_impl_t)k),
                        m[0], m[1], m[2]);
                if (k == QAHRS_IMPL_FIXED && dimpl >= 0)
                    fprintf(f, " %.4f (vs %s) |\n", worst, qahrs_impl_name((qahrs_impl_t)dimpl));
                else
                    fprintf(f, " |\n");
            }
        }
    }
}

int main(int argc, char **argv)
{
    options_t o;
    int rc = parse_args(argc, argv, &o);
    if (rc == 1)
        return 0;
    if (rc)
        return 2;
    static char names[MAX_TRIALS][256];
    int nt = list_trials(o.dir, names, MAX_TRIALS);
    if (nt <= 0) {
        const char *req = getenv("QAHRS_REQUIRE_BROAD");
        if (req && strcmp(req, "1") == 0) {
            printf("FAIL: QAHRS_REQUIRE_BROAD=1 but the BROAD data is absent: %s has no *.csv.gz "
                   "trials (set QAHRS_BROAD_DIR or --broad-dir)\n",
                   o.dir);
            return 1;
        }
        printf("SKIP: BROAD data not found: %s has no *.csv.gz trials (set QAHRS_BROAD_DIR or "
               "--broad-dir; QAHRS_REQUIRE_BROAD=1 makes this a failure)\n",
               o.dir);
        return EXIT_SKIP;
    }
    mkdir(o.out_dir, 0777);
    static trial_t trials[MAX_DEC][MAX_TRIALS];
    int failed = 0;
    for (int i = 0; i < nt; i++) {
        char path[1024];
        snprintf(path, sizeof path, "%.700s/%.255s", o.dir, names[i]);
        data_t full = {NULL, 0};
        if (load_trial(path, &full)) {
            free(full.v);
            return 1;
        }
        for (int j = 0; j < o.ndec; j++) {
            trial_t *tr = &trials[j][i];
            memset(tr, 0, sizeof *tr);
            snprintf(tr->name, sizeof tr->name, "%.127s", names[i]);
            char *dot = strstr(tr->name, ".csv.gz");
            if (dot)
                *dot = '\0';
            data_t d = full;
            if (o.decim[j] > 1 && decimate(&full, o.decim[j], &d)) {
                free(full.v);
                return 1;
            }
            const double *last = d.v + (d.n - 1) * C_COUNT;
            tr->n = d.n;
            tr->rate_hz = (double)(d.n - 1) / (last[C_T] - d.v[C_T]);
            int tracing = j == 0 && traced(o.trace, tr->name);
            trace_run_t runs[TRACE_MAX];
            int nruns = 0;
            for (int fl = 0; fl < QAHRS_FILTER_COUNT; fl++) {
                for (int k = 0; k < QAHRS_IMPL_COUNT; k++) {
                    if (!run_wanted(&o, fl, k))
                        continue;
                    double *q = NULL;
                    if (tracing && nruns < TRACE_MAX &&
                        (fl == QAHRS_FILTER_MARG || fl == QAHRS_FILTER_THF) &&
                        (k == QAHRS_IMPL_FIXED || k == double_impl(&o, fl))) {
                        q = malloc((size_t)d.n * 4 * sizeof(double));
                        if (q)
                            runs[nruns++] = (trace_run_t){(qahrs_filter_t)fl, (qahrs_impl_t)k, q};
                    }
                    if (run_one(&d, tr, (qahrs_impl_t)k, (qahrs_filter_t)fl, o.beta, q)) {
                        if (d.v != full.v)
                            free(d.v);
                        free(full.v);
                        return 1;
                    }
                }
            }
            if (tracing) {
                char tp[1100];
                snprintf(tp, sizeof tp, "%s/accuracy_trace_%.40s.csv", o.out_dir, tr->name);
                write_trace(tp, &d, tr, runs, nruns);
            }
            for (int k = 0; k < nruns; k++)
                free(runs[k].q);
            if (d.v != full.v)
                free(d.v);
            fprintf(stderr, "qahrs-accuracy: %s: %ld rows at %.3f Hz, %ld scored\n", tr->name,
                    tr->n, tr->rate_hz, tr->scored);
        }
        free(full.v);
    }

    char path[1100];
    FILE *csv = open_out(&o, "accuracy.csv", path, sizeof path);
    if (!csv)
        return 1;
    fprintf(csv, "trial,rate_hz,decimation,filter,impl,beta,rows,scored,total_rmse_deg,"
                 "heading_rmse_deg,inclination_rmse_deg\n");
    for (int j = 0; j < o.ndec; j++)
        for (int i = 0; i < nt; i++)
            for (int fl = 0; fl < QAHRS_FILTER_COUNT; fl++)
                for (int k = 0; k < QAHRS_IMPL_COUNT; k++) {
                    const trial_t *tr = &trials[j][i];
                    if (!tr->ok[fl][k])
                        continue;
                    fprintf(csv, "%s,%.3f,%d,%s,%s,%g,%ld,%ld,%.6f,%.6f,%.6f\n", tr->name,
                            tr->rate_hz, o.decim[j], qahrs_filter_name((qahrs_filter_t)fl),
                            qahrs_impl_name((qahrs_impl_t)k),
                            fl <= QAHRS_FILTER_MARG ? o.beta : (double)NAN, tr->n, tr->scored,
                            tr->rmse[fl][k][0], tr->rmse[fl][k][1], tr->rmse[fl][k][2]);
                }
    fclose(csv);
    FILE *md = open_out(&o, "accuracy.md", path, sizeof path);
    if (!md)
        return 1;
    fprintf(md, "# qahrs accuracy on BROAD\n\nData: %s (%d trials). Metric: BROAD "
                "(e = q_est conj(q_ref) in ENU; RMSE over movement samples with truth).\n"
                "Implementations: fixed = lib/ (Q16.16 API); float/double = float twin (Madgwick) "
                "or the THF reference (tests/thf/ref); ref = independent double Madgwick "
                "(tools/replay/replay_ref.c). Madgwick starts settled on the first sample; THF "
                "starts from its first sample by itself.\n",
            o.dir, nt);
    fprintf(md, "\n## Summary (means over the %d trials)\n", nt);
    write_summary(md, &o, trials, nt);
    for (int j = 0; j < o.ndec; j++) {
        if (o.ndec > 1)
            fprintf(md, "\n# %s: %.1f Hz\n", j == 0 ? "native rate" : "decimated",
                    trials[j][0].rate_hz);
        if (j > 0)
            fprintf(md, "\nDecimated by %d: gyro = block mean; accelerometer, magnetometer and "
                        "truth = the block's last sample.\n",
                    o.decim[j]);
        write_tables(md, &o, trials[j], nt, 1);
    }
    fprintf(md, "\nPlots: accuracy_trace_<trial>.png (trials %s): Euler angles of fixed and "
                "double against the optical truth, total error over time.\n",
            o.trace);
    fclose(md);
    for (int j = 0; j < o.ndec; j++) {
        printf("\n######## %.1f Hz%s\n", trials[j][0].rate_hz, j ? " (decimated)" : "");
        write_tables(stdout, &o, trials[j], nt, 0);
    }
    printf("\n######## summary (means over the %d trials)\n", nt);
    write_summary(stdout, &o, trials, nt);
    printf("\nreport: %s/accuracy.md, %s/accuracy.csv, %s/accuracy_trace_*.csv\n", o.out_dir,
           o.out_dir, o.out_dir);

    if (o.check_ref) {
        if (!run_wanted(&o, QAHRS_FILTER_MARG, QAHRS_IMPL_REF)) {
            fprintf(stderr, "FAIL: --check-ref needs the ref implementation and the marg filter\n");
            failed = 1;
        }
        size_t matched = 0;
        for (size_t j = 0; j < REF_EXPECT_N && !failed; j++) {
            for (int i = 0; i < nt; i++) {
                const trial_t *tr = &trials[0][i];
                if (strncmp(tr->name, ref_expect[j].prefix, strlen(ref_expect[j].prefix)))
                    continue;
                matched++;
                double got = tr->rmse[QAHRS_FILTER_MARG][QAHRS_IMPL_REF][0];
                int ok = fabs(got - ref_expect[j].total) <= o.ref_tol;
                printf("%s ref sanity %-44s total %.3f expected %.2f (tol %.2f)\n",
                       ok ? "ok  " : "FAIL", tr->name, got, ref_expect[j].total, o.ref_tol);
                failed |= !ok;
            }
        }
        if (matched != REF_EXPECT_N) {
            printf("FAIL ref sanity: found %zu of the %zu expected trials\n", matched,
                   REF_EXPECT_N);
            failed = 1;
        }
    }
    if (o.check_fixed && !run_wanted(&o, QAHRS_FILTER_MARG, QAHRS_IMPL_FIXED)) {
        printf("SKIP: fixed == double check not run: the fixed-point Madgwick is not built "
               "into this binary (lib/ Madgwick or Euler source missing)\n");
        return failed ? 1 : EXIT_SKIP;
    }
    if (o.check_fixed) {
        for (int fl = 0; fl < QAHRS_FILTER_COUNT; fl++) {
            if (!run_wanted(&o, fl, QAHRS_IMPL_FIXED))
                continue;
            int checked = 0;
            for (int k = QAHRS_IMPL_DOUBLE; k <= QAHRS_IMPL_REF; k++) {
                if (!run_wanted(&o, fl, k))
                    continue;
                checked = 1;
                for (int j = 0; j < o.ndec; j++) {
                    for (int i = 0; i < nt; i++) {
                        const trial_t *tr = &trials[j][i];
                        double dd = tr->rmse[fl][QAHRS_IMPL_FIXED][0] - tr->rmse[fl][k][0];
                        /* The requirement is on the trials as recorded; decimated rates are
                         * reported (a difference over the tolerance is flagged, not failed). */
                        int ok = fabs(dd) <= o.fixed_tol;
                        printf("%s %-9s %5.1f Hz fixed-%-6s total RMSE %-44s %+.4f deg "
                               "(tol %.3f)\n",
                               ok ? "ok  " : (j == 0 ? "FAIL" : "note"),
                               qahrs_filter_name((qahrs_filter_t)fl), tr->rate_hz,
                               qahrs_impl_name((qahrs_impl_t)k), tr->name, dd, o.fixed_tol);
                        failed |= !ok && j == 0;
                    }
                }
            }
            if (!checked)
                printf("note: %s: no double reference built, fixed not compared\n",
                       qahrs_filter_name((qahrs_filter_t)fl));
        }
    }
    return failed ? 1 : 0;
}
