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
    int ok[QAHRS_IMPL_COUNT][QAHRS_FILTER_COUNT];
    double rmse[QAHRS_IMPL_COUNT][QAHRS_FILTER_COUNT][3]; /* total, heading, inclination */
} trial_t;

typedef struct {
    const char *dir, *out_dir, *trace;
    double beta, ref_tol, fixed_tol;
    int check_ref, check_fixed;
    int use_impl[QAHRS_IMPL_COUNT];
} options_t;

static void print_help(void)
{
    fputs("usage: qahrs-accuracy [options]\n"
          "\n"
          "Runs the Madgwick MARG filter of every built implementation (fixed, float, double,\n"
          "ref) over the BROAD trials (*.csv.gz, decompressed with `gzip -dc`), each started\n"
          "from the attitude settled on the trial's first sample, and scores it with the BROAD\n"
          "metric (RMSE of total, heading and inclination error over movement == 1 samples,\n"
          "rows without truth skipped). Writes accuracy.csv, accuracy.md and a decimated trace\n"
          "accuracy_trace.csv of one trial (for plot_accuracy.py) into the output directory and\n"
          "prints the table.\n"
          "\n"
          "Options:\n"
          "  --broad-dir DIR    trials (default $QAHRS_BROAD_DIR, else ../shared/data/broad)\n"
          "  --out-dir DIR      where to write the report (default .)\n"
          "  --beta B           filter gain (default 0.12)\n"
          "  --impl LIST        comma-separated subset of fixed,float,double,ref (default all)\n"
          "  --trace PREFIX     trial whose trace is written (default 02_)\n"
          "  --check-ref TOL    fail unless the ref total RMSE is within TOL deg of the\n"
          "                     published-style sanity figures on every trial\n"
          "  --check-fixed TOL  fail unless |fixed - double| total RMSE <= TOL deg on every\n"
          "                     trial (double = float twin double build, and ref if present)\n"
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
    o->trace = "02_";
    o->beta = 0.12;
    for (int i = 0; i < QAHRS_IMPL_COUNT; i++)
        o->use_impl[i] = qahrs_impl_available((qahrs_impl_t)i);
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
        fprintf(stderr, "qahrs-accuracy: %s: %s\n", path, r.err);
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

/* Trace of one run for the plot: every 4th row. */
typedef struct {
    FILE *f;
    int active;
} trace_t;

static int run_one(const data_t *d, trial_t *tr, qahrs_impl_t impl, qahrs_filter_t filter,
                   double beta, double *est_q /* n*4 or NULL */)
{
    qahrs_engine_t e;
    double dt = 1.0 / tr->rate_hz;
    if (qahrs_engine_init(&e, impl, filter, beta, dt)) {
        fprintf(stderr, "qahrs-accuracy: %s: %s\n", tr->name, e.err);
        return -1;
    }
    const double *r0 = d->v;
    double q0[4];
    if (qahrs_replay_settle(r0 + C_AX, filter == QAHRS_FILTER_MARG ? r0 + C_MX : NULL, q0) ||
        qahrs_engine_set_quat(&e, q0)) {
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
    qahrs_acc_rmse_get(&acc, &tr->rmse[impl][filter][0], &tr->rmse[impl][filter][1],
                       &tr->rmse[impl][filter][2]);
    tr->ok[impl][filter] = 1;
    return 0;
}

static void write_trace(const char *path, const data_t *d, const trial_t *tr,
                        double *const est[QAHRS_IMPL_COUNT])
{
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "qahrs-accuracy: cannot write %s\n", path);
        return;
    }
    fprintf(f, "# trial %s, Madgwick MARG; Euler ZYX degrees in NWU; err_* = total error deg\n",
            tr->name);
    fprintf(f, "t,movement,truth_roll,truth_pitch,truth_yaw");
    for (int k = 0; k < QAHRS_IMPL_COUNT; k++)
        if (est[k])
            fprintf(f, ",%s_roll,%s_pitch,%s_yaw,err_%s", qahrs_impl_name((qahrs_impl_t)k),
                    qahrs_impl_name((qahrs_impl_t)k), qahrs_impl_name((qahrs_impl_t)k),
                    qahrs_impl_name((qahrs_impl_t)k));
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
        for (int k = 0; k < QAHRS_IMPL_COUNT; k++) {
            if (!est[k])
                continue;
            double erpy[3], et = NAN, eh, ei;
            qahrs_replay_euler_deg(est[k] + 4 * i, erpy);
            if (have_truth)
                qahrs_acc_errors(est[k] + 4 * i, row + C_QW, &et, &eh, &ei);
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
 * when built, else the independent reference. */
static qahrs_impl_t double_impl(const options_t *o)
{
    return o->use_impl[QAHRS_IMPL_DOUBLE] ? QAHRS_IMPL_DOUBLE : QAHRS_IMPL_REF;
}

static void write_tables(FILE *f, const options_t *o, const trial_t *t, int nt, int markdown)
{
    const qahrs_filter_t flt = QAHRS_FILTER_MARG;
    static const char *const what[3] = {"total", "heading", "inclination"};
    const qahrs_impl_t dimpl = double_impl(o);
    for (int m = 0; m < 3; m++) {
        fprintf(f, "\n%s RMSE (deg), Madgwick MARG, beta %.3g, settled start\n\n", what[m],
                o->beta);
        fprintf(f, "| trial | scored |");
        for (int k = 0; k < QAHRS_IMPL_COUNT; k++)
            if (o->use_impl[k])
                fprintf(f, " %s |", qahrs_impl_name((qahrs_impl_t)k));
        if (o->use_impl[QAHRS_IMPL_FIXED])
            fprintf(f, " fixed-%s |", qahrs_impl_name(dimpl));
        fprintf(f, "\n|---|---:|");
        for (int k = 0; k < QAHRS_IMPL_COUNT; k++)
            if (o->use_impl[k])
                fprintf(f, "---:|");
        if (o->use_impl[QAHRS_IMPL_FIXED])
            fprintf(f, "---:|");
        fputc('\n', f);
        double sum[QAHRS_IMPL_COUNT + 1] = {0};
        for (int i = 0; i < nt; i++) {
            fprintf(f, "| %.60s | %ld |", t[i].name, t[i].scored);
            for (int k = 0; k < QAHRS_IMPL_COUNT; k++) {
                if (!o->use_impl[k])
                    continue;
                fprintf(f, " %.3f |", t[i].rmse[k][flt][m]);
                sum[k] += t[i].rmse[k][flt][m];
            }
            if (o->use_impl[QAHRS_IMPL_FIXED]) {
                double dd = t[i].rmse[QAHRS_IMPL_FIXED][flt][m] - t[i].rmse[dimpl][flt][m];
                fprintf(f, " %+.4f |", dd);
                sum[QAHRS_IMPL_COUNT] += dd;
            }
            fputc('\n', f);
        }
        fprintf(f, "| **mean** | |");
        for (int k = 0; k < QAHRS_IMPL_COUNT; k++)
            if (o->use_impl[k])
                fprintf(f, " %s%.3f%s |", markdown ? "**" : "", sum[k] / nt, markdown ? "**" : "");
        if (o->use_impl[QAHRS_IMPL_FIXED])
            fprintf(f, " %+.4f |", sum[QAHRS_IMPL_COUNT] / nt);
        fputc('\n', f);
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
        printf("SKIP: BROAD data not found: %s has no *.csv.gz trials (set QAHRS_BROAD_DIR or "
               "--broad-dir)\n",
               o.dir);
        return EXIT_SKIP;
    }
    mkdir(o.out_dir, 0777);
    static trial_t trials[MAX_TRIALS];
    int failed = 0;
    for (int i = 0; i < nt; i++) {
        trial_t *tr = &trials[i];
        memset(tr, 0, sizeof *tr);
        snprintf(tr->name, sizeof tr->name, "%s", names[i]);
        char *dot = strstr(tr->name, ".csv.gz");
        if (dot)
            *dot = '\0';
        char path[1024];
        snprintf(path, sizeof path, "%s/%s", o.dir, names[i]);
        data_t d;
        if (load_trial(path, &d)) {
            free(d.v);
            return 1;
        }
        const double *last = d.v + (d.n - 1) * C_COUNT;
        tr->n = d.n;
        tr->rate_hz = (double)(d.n - 1) / (last[C_T] - d.v[C_T]);
        int tracing = strncmp(tr->name, o.trace, strlen(o.trace)) == 0;
        double *est[QAHRS_IMPL_COUNT] = {0};
        for (int k = 0; k < QAHRS_IMPL_COUNT; k++) {
            if (!o.use_impl[k])
                continue;
            if (tracing)
                est[k] = malloc((size_t)d.n * 4 * sizeof(double));
            if (run_one(&d, tr, (qahrs_impl_t)k, QAHRS_FILTER_MARG, o.beta, est[k])) {
                free(d.v);
                return 1;
            }
        }
        if (tracing) {
            char tp[1100];
            snprintf(tp, sizeof tp, "%s/accuracy_trace.csv", o.out_dir);
            write_trace(tp, &d, tr, est);
            for (int k = 0; k < QAHRS_IMPL_COUNT; k++)
                free(est[k]);
        }
        free(d.v);
        fprintf(stderr, "qahrs-accuracy: %s: %ld rows at %.3f Hz, %ld scored\n", tr->name, tr->n,
                tr->rate_hz, tr->scored);
    }

    char path[1100];
    FILE *csv = open_out(&o, "accuracy.csv", path, sizeof path);
    if (!csv)
        return 1;
    fprintf(csv, "trial,filter,impl,beta,rows,scored,total_rmse_deg,heading_rmse_deg,"
                 "inclination_rmse_deg\n");
    for (int i = 0; i < nt; i++)
        for (int k = 0; k < QAHRS_IMPL_COUNT; k++)
            for (int fl = 0; fl < QAHRS_FILTER_COUNT; fl++)
                if (trials[i].ok[k][fl])
                    fprintf(csv, "%s,%s,%s,%g,%ld,%ld,%.6f,%.6f,%.6f\n", trials[i].name,
                            qahrs_filter_name((qahrs_filter_t)fl), qahrs_impl_name((qahrs_impl_t)k),
                            o.beta, trials[i].n, trials[i].scored, trials[i].rmse[k][fl][0],
                            trials[i].rmse[k][fl][1], trials[i].rmse[k][fl][2]);
    fclose(csv);
    FILE *md = open_out(&o, "accuracy.md", path, sizeof path);
    if (!md)
        return 1;
    fprintf(md, "# qahrs accuracy on BROAD\n\nData: %s (%d trials). Metric: BROAD "
                "(e = q_est conj(q_ref) in ENU; RMSE over movement samples with truth).\n"
                "Implementations: fixed = lib/ (Q16.16 API), float/double = float twin, "
                "ref = independent double reference (tools/replay/replay_ref.c).\n",
            o.dir, nt);
    write_tables(md, &o, trials, nt, 1);
    fprintf(md, "\nPlot: accuracy_trace.png (trial %s*).\n", o.trace);
    fclose(md);
    write_tables(stdout, &o, trials, nt, 0);
    printf("\nreport: %s/accuracy.md, %s/accuracy.csv, %s/accuracy_trace.csv\n", o.out_dir,
           o.out_dir, o.out_dir);

    if (o.check_ref) {
        if (!o.use_impl[QAHRS_IMPL_REF]) {
            fprintf(stderr, "FAIL: --check-ref needs the ref implementation\n");
            failed = 1;
        }
        size_t matched = 0;
        for (size_t j = 0; j < REF_EXPECT_N && o.use_impl[QAHRS_IMPL_REF]; j++) {
            for (int i = 0; i < nt; i++) {
                if (strncmp(trials[i].name, ref_expect[j].prefix, strlen(ref_expect[j].prefix)))
                    continue;
                matched++;
                double got = trials[i].rmse[QAHRS_IMPL_REF][QAHRS_FILTER_MARG][0];
                int ok = fabs(got - ref_expect[j].total) <= o.ref_tol;
                printf("%s ref sanity %-40s total %.3f expected %.2f (tol %.2f)\n",
                       ok ? "ok  " : "FAIL", trials[i].name, got, ref_expect[j].total, o.ref_tol);
                failed |= !ok;
            }
        }
        if (matched != REF_EXPECT_N) {
            printf("FAIL ref sanity: found %zu of the %zu expected trials\n", matched,
                   REF_EXPECT_N);
            failed = 1;
        }
    }
    if (o.check_fixed && !o.use_impl[QAHRS_IMPL_FIXED]) {
        printf("SKIP: fixed == double check not run: the fixed-point implementation is not built "
               "into this binary (lib/ Madgwick or Euler source missing)\n");
        return failed ? 1 : EXIT_SKIP;
    }
    if (o.check_fixed) {
        for (int k = QAHRS_IMPL_DOUBLE; k <= QAHRS_IMPL_REF; k++) {
            if (!o.use_impl[k])
                continue;
            for (int i = 0; i < nt; i++) {
                double dd = trials[i].rmse[QAHRS_IMPL_FIXED][QAHRS_FILTER_MARG][0] -
                            trials[i].rmse[k][QAHRS_FILTER_MARG][0];
                int ok = fabs(dd) <= o.fixed_tol;
                printf("%s fixed-%s total RMSE %-40s %+.4f deg (tol %.3f)\n", ok ? "ok  " : "FAIL",
                       qahrs_impl_name((qahrs_impl_t)k), trials[i].name, dd, o.fixed_tol);
                failed |= !ok;
            }
        }
    }
    return failed ? 1 : 0;
}
