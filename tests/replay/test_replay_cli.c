/* Tests of the qahrs-replay command line (path in argv[1]): --help, usage errors, pipes and file
 * arguments, header in any order, every bad-input case (exit 1 and a message naming the line),
 * and end to end on simulated trajectories (qahrs_sim): the estimate follows the truth. */
#define _XOPEN_SOURCE 700 /* mkdtemp, realpath */

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmocka.h>

#include "../common/qahrs_test_broad.h"

#include "qahrs_sim.h"

#define PI 3.14159265358979323846

static const char *replay;
static char dir[256];
static char out_text[1 << 16], err_text[1 << 14];

static void slurp(const char *path, char *buf, size_t len)
{
    buf[0] = '\0';
    FILE *f = fopen(path, "rb");
    if (!f)
        return;
    size_t n = fread(buf, 1, len - 1, f);
    buf[n] = '\0';
    fclose(f);
}

static void write_file(const char *name, const char *text)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

/* Runs `sh -c` on cmd (with $R = replay binary, cwd = the temp dir); returns the exit status
 * and leaves (the first 64 KiB of) stdout and stderr in out_text / err_text. */
static int run(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

static int run(const char *fmt, ...)
{
    char cmd[2048], full[4096];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(cmd, sizeof cmd, fmt, ap);
    va_end(ap);
    snprintf(full, sizeof full, "cd '%s' && R='%s' && { %s ; } >stdout.txt 2>stderr.txt", dir,
             replay, cmd);
    int st = system(full);
    char p[512];
    snprintf(p, sizeof p, "%s/stdout.txt", dir);
    slurp(p, out_text, sizeof out_text);
    snprintf(p, sizeof p, "%s/stderr.txt", dir);
    slurp(p, err_text, sizeof err_text);
    assert_true(WIFEXITED(st));
    return WEXITSTATUS(st);
}

static int count_lines(const char *s)
{
    int n = 0;
    for (; *s; s++)
        n += *s == '\n';
    return n;
}

static int have_impl(const char *impl)
{
    write_file("probe.csv", "t,gx,gy,gz,ax,ay,az,mx,my,mz\n0,0,0,0,0,0,1,1,0,-1\n");
    int rc = run("$R --impl %s --rate 100 probe.csv", impl);
    if (rc == 2 && strstr(err_text, "is not built into this binary"))
        return 0;
    assert_int_equal(rc, 0); /* anything else is a failure, not a missing implementation */
    return 1;
}

#define HDR "t,gx,gy,gz,ax,ay,az,mx,my,mz\n"
#define ROW0 "0,0,0,0,0,0,1,1,0,-1\n"

static const char *good = "t,gx,gy,gz,ax,ay,az,mx,my,mz\n"
                          "0.00,0.01,-0.02,0.03,0.1,0.2,9.7,20,-3,-40\n"
                          "0.01,0.02,-0.02,0.03,0.1,0.2,9.8,20,-3,-40\n"
                          "0.02,0.03,-0.01,0.02,0.1,0.1,9.8,21,-3,-40\n"
                          "0.03,0.02,-0.01,0.01,0.0,0.1,9.9,21,-2,-41\n";

static void test_help_and_usage_errors(void **state)
{
    (void)state;
    assert_int_equal(run("$R --help"), 0);
    assert_non_null(strstr(out_text, "usage: qahrs-replay"));
    assert_non_null(strstr(out_text, "--impl"));
    assert_int_equal(run("$R -h"), 0);
    assert_int_equal(run("$R --bogus 1 </dev/null"), 2);
    assert_non_null(strstr(err_text, "unknown option --bogus"));
    assert_int_equal(run("$R -x </dev/null"), 2);
    assert_int_equal(run("$R --impl quantum </dev/null"), 2);
    assert_int_equal(run("$R --filter kalmanish </dev/null"), 2);
    assert_int_equal(run("$R --beta abc </dev/null"), 2);
    assert_int_equal(run("$R --beta -1 </dev/null"), 2);
    assert_int_equal(run("$R --rate 0 </dev/null"), 2);
    assert_int_equal(run("$R --dt nan </dev/null"), 2);
    assert_int_equal(run("$R --init sideways </dev/null"), 2);
    assert_int_equal(run("$R --rate"), 2);
    assert_non_null(strstr(err_text, "needs a value"));
    assert_int_equal(run("$R a b c"), 2);
    assert_int_equal(run("$R no_such_file.csv"), 1);
    assert_non_null(strstr(err_text, "cannot open no_such_file.csv"));
    assert_int_equal(run("mkdir -p adir && $R adir"), 1);
    assert_non_null(strstr(err_text, "adir:1: read error"));
}

static void test_pipes_files_and_dash_agree(void **state)
{
    (void)state;
    write_file("good.csv", good);
    assert_int_equal(run("cat good.csv | $R --impl ref | cat"), 0);
    char piped[sizeof out_text];
    strcpy(piped, out_text);
    assert_int_equal(count_lines(piped), 5);
    assert_true(strncmp(piped, "t,qw,qx,qy,qz,roll,pitch,yaw\n0,", 31) == 0);
    assert_int_equal(run("$R --impl ref - - < good.csv"), 0);
    assert_string_equal(out_text, piped);
    assert_int_equal(run("$R --impl ref good.csv out.csv && cat out.csv"), 0);
    assert_string_equal(out_text, piped);
    /* period from t equals the explicit rate on a uniform grid (to print precision) */
    assert_int_equal(run("$R --impl ref --rate 100 good.csv"), 0);
    assert_string_equal(out_text, piped);
    assert_int_equal(run("$R --impl ref --dt 0.01 good.csv"), 0);
    assert_string_equal(out_text, piped);
    /* a different period changes the result */
    assert_int_equal(run("$R --impl ref --rate 10 good.csv"), 0);
    assert_true(strcmp(out_text, piped) != 0);
}

static void test_epoch_timestamps_keep_their_fraction(void **state)
{
    (void)state;
    write_file("epoch.csv", HDR "1702473600.0035,0,0,0,0,0,1,1,0,-1\n"
                                "1702473600.0070,0,0,0,0,0,1,1,0,-1\n");
    assert_int_equal(run("$R --impl ref epoch.csv"), 0);
    assert_non_null(strstr(out_text, "\n1702473600.0035,"));
    assert_non_null(strstr(out_text, "\n1702473600.007,"));
}

static void test_header_in_any_order_with_extra_columns(void **state)
{
    (void)state;
    write_file("good.csv", good);
    write_file("shuffled.csv", "Note,MZ,my,mx,az,ay,ax,gz,gy,gx,t,temp\n"
                               "a,-40,-3,20,9.7,0.2,0.1,0.03,-0.02,0.01,0.00,x\n"
                               "b,-40,-3,20,9.8,0.2,0.1,0.03,-0.02,0.02,0.01,y\n"
                               "c,-40,-3,21,9.8,0.1,0.1,0.02,-0.01,0.03,0.02,z\n"
                               "d,-41,-2,21,9.9,0.1,0.0,0.01,-0.01,0.02,0.03,w\n");
    assert_int_equal(run("$R --impl ref good.csv"), 0);
    char ref[sizeof out_text];
    strcpy(ref, out_text);
    assert_int_equal(run("$R --impl ref shuffled.csv"), 0);
    assert_string_equal(out_text, ref);
}

/* Writes text to bad.csv, runs the tool on it (file and pipe) and expects exit 1 with a message
 * that names the file line and contains what. */
static void expect_bad(const char *opts, const char *text, int line, const char *what)
{
    write_file("bad.csv", text);
    char tag[64];
    assert_int_equal(run("$R %s bad.csv", opts), 1);
    print_message("  %s\n", err_text);
    snprintf(tag, sizeof tag, "bad.csv:%d:", line);
    assert_non_null(strstr(err_text, tag));
    assert_non_null(strstr(err_text, what));
    assert_int_equal(run("cat bad.csv | $R %s", opts), 1);
    snprintf(tag, sizeof tag, "<stdin>:%d:", line);
    assert_non_null(strstr(err_text, tag));
}


static void test_bad_input_names_the_line(void **state)
{
    (void)state;
    const char *ref = "--impl ref";
    expect_bad(ref, "", 1, "empty input");
    expect_bad(ref, HDR, 1, "no data rows");
    expect_bad(ref, "t,gx,gy,gz,ax,ay,az,mx,my\n0,0,0,0,0,0,1,1,0\n", 1, "mz");
    expect_bad(ref, HDR ROW0 "0.01,0,0,0,0,0,1,1,zero,-1\n", 3, "'my'");
    expect_bad(ref, HDR ROW0 "0.01,0,0,0,0,0,1,1,0,-1\n0.02,0,0,0,nan,0,1,1,0,-1\n", 4, "'ax'");
    expect_bad(ref, HDR ROW0 "0.01,inf,0,0,0,0,1,1,0,-1\n", 3, "'gx'");
    expect_bad(ref, HDR ROW0 "0.01,0,0,0,0,0,1e999,1,0,-1\n", 3, "'az'");
    expect_bad(ref, HDR ROW0 "0.01,0,0,0,0,0,1,1,0\n", 3, "fields");
    expect_bad(ref, HDR ROW0 "0.01,0,0,0,0,0,1,1,0,-1\n0.01,0,0,0,0,0,1,1,0,-1\n", 4,
               "not greater");
    expect_bad(ref, HDR ROW0 "0.02,0,0,0,0,0,1,1,0,-1\n0.01,0,0,0,0,0,1,1,0,-1\n", 4,
               "not greater");
    expect_bad(ref, HDR ROW0 ",0,0,0,0,0,1,1,0,-1\n", 3, "empty");
    expect_bad(ref, HDR ROW0, 2, "one data row only");
    expect_bad(ref, HDR "0,0,0,0,0,0,0,1,0,-1\n0.01,0,0,0,0,0,1,1,0,-1\n", 2, "accelerometer");
    /* overlong line */
    size_t n = 5000;
    char *text = malloc(n + 200);
    assert_non_null(text);
    strcpy(text, HDR ROW0 "0.01,0,0,0,0,0,1,1,0,-1");
    size_t len = strlen(text);
    memset(text + len, ' ', n);
    strcpy(text + len + n, "\n");
    expect_bad(ref, text, 3, "longer than");
    free(text);
    /* a single row is fine with an explicit rate; identity start needs no usable accel */
    write_file("one.csv", HDR ROW0);
    assert_int_equal(run("$R --impl ref --rate 50 one.csv"), 0);
    assert_int_equal(count_lines(out_text), 2);
    write_file("zero.csv", HDR "0,0,0,0,0,0,0,1,0,-1\n");
    assert_int_equal(run("$R --impl ref --rate 50 --init identity zero.csv"), 0);
    assert_non_null(strstr(out_text, "\n0,1.000000000,0.000000000,0.000000000,0.000000000,"));
}

static void test_thf_needs_constant_rate_and_is_not_in_ref(void **state)
{
    (void)state;
    assert_int_equal(run("$R --impl ref --filter thf </dev/null"), 2);
    assert_non_null(strstr(err_text, "not built"));
    if (!have_impl("double")) {
        skip();
    }
    write_file("g.csv", HDR ROW0 "0.01,0,0,0,0,0,1,1,0,-1\n0.02,0,0,0,0,0,1,1,0,-1\n");
    int rc = run("$R --impl double --filter thf g.csv");
    if (rc == 2 && strstr(err_text, "not built")) {
        print_message("  thf double not built: %s\n", err_text);
        skip();
    }
    assert_int_equal(rc, 0);
    expect_bad("--impl double --filter thf",
               HDR ROW0 "0.01,0,0,0,0,0,1,1,0,-1\n0.03,0,0,0,0,0,1,1,0,-1\n", 4, "constant rate");
    /* an accelerometer unit that does not match --accel-one-g is caught on the first row */
    expect_bad("--impl double --filter thf", HDR "0,0,0,0,0,0,9.81,1,0,-1\n0.01,0,0,0,0,0,9.81,1,0,-1\n",
               2, "--accel-one-g");
    write_file("ms2.csv", HDR "0,0,0,0,0,0,9.81,1,0,-1\n0.01,0,0,0,0,0,9.81,1,0,-1\n");
    assert_int_equal(run("$R --impl double --filter thf --accel-one-g 9.80665 ms2.csv"), 0);
    /* with an imposed rate the jitter is ignored */
    write_file("j.csv", HDR ROW0 "0.01,0,0,0,0,0,1,1,0,-1\n0.03,0,0,0,0,0,1,1,0,-1\n");
    assert_int_equal(run("$R --impl double --filter thf --rate 100 j.csv"), 0);
}

static void test_fixed_rejects_values_outside_q16_16(void **state)
{
    (void)state;
    if (!have_impl("fixed")) {
        print_message("  SKIPPED: --impl fixed not built (%s)\n", err_text);
        skip();
    }
    expect_bad("--impl fixed", HDR ROW0 "0.01,0,0,0,0,0,40000,1,0,-1\n", 3, "Q16.16");
    expect_bad("--impl fixed", HDR ROW0 "0.01,0,0,0,0,0,1,1,0,-32767.5\n", 3, "magnetometer");
    /* the gyroscope cannot be rescaled: the hint must not offer --accel-scale/--mag-scale */
    expect_bad("--impl fixed", HDR ROW0 "0.01,40000,0,0,0,0,1,1,0,-1\n", 3, "cannot be rescaled");
    assert_null(strstr(err_text, "-scale"));
    /* a t step too short for a Q16.16 rate is reported as a t step / sample period error, on the
       first step (engine init, row 2) and later (Madgwick rate change, row 4), with both filters */
    expect_bad("--impl fixed", HDR ROW0 "1e-13,0,0,0,0,0,1,1,0,-1\n", 2, "t step");
    assert_non_null(strstr(err_text, "sample period 1e-13 s"));
    expect_bad("--impl fixed",
               HDR ROW0 "0.01,0,0,0,0,0,1,1,0,-1\n0.0100000000001,0,0,0,0,0,1,1,0,-1\n", 4,
               "t step");
    if (run("$R --impl fixed --filter thf --rate 100 probe.csv") == 0) {
        expect_bad("--impl fixed --filter thf", HDR ROW0 "1e-13,0,0,0,0,0,1,1,0,-1\n", 2, "t step");
    } else {
        print_message("  thf fixed not run: %s\n", err_text);
    }
    /* prescaling makes the same log usable */
    write_file("big.csv", HDR "0,0,0,0,0,0,40000,1000,0,-1000\n0.01,0,0,0,0,0,40000,1000,0,-1000\n");
    assert_int_equal(run("$R --impl fixed big.csv"), 1);
    assert_int_equal(run("$R --impl fixed --accel-scale 0.001 --mag-scale 0.01 big.csv"), 0);
}

static void test_broad_trial_through_a_pipe(void **state)
{
    (void)state;
    const char *broad = getenv("QAHRS_BROAD_DIR");
    char path[600];
    snprintf(path, sizeof path, "%s/02_undisturbed_slow_rotation_B.csv.gz", broad ? broad : "");
    FILE *f = broad ? fopen(path, "rb") : NULL;
    if (!f) {
        QAHRS_TEST_BROAD_ABSENT("trial not found (%s)", path);
    }
    fclose(f);
    /* BROAD has extra columns (truth with 'nan', movement): ignored. 2000 rows, period from t. */
    assert_int_equal(run("gzip -dc '%s' | head -2001 | $R --impl ref --beta 0.12 | tail -1", path), 0);
    assert_true(strncmp(out_text, "6.9965,", 7) == 0); /* row 2000: t = 1999 * 0.0035 s */
    static const char *const impls[] = {"fixed", "double"};
    for (size_t k = 0; k < 2; k++) {
        if (!have_impl(impls[k]))
            continue;
        assert_int_equal(run("gzip -dc '%s' | head -2001 | $R --impl %s --beta 0.12 | wc -l", path,
                             impls[k]),
                         0);
        assert_int_equal(atoi(out_text), 2001);
        int rc = run("gzip -dc '%s' | head -2001 | $R --impl %s --filter thf --accel-one-g 9.80665 "
                     "| tail -1",
                     path, impls[k]);
        if (rc == 2 && strstr(err_text, "not built"))
            continue;
        assert_int_equal(rc, 0);
        print_message("  %s thf, last row: %s", impls[k], out_text);
    }
}

/* ------------------------------------------------------------------ end to end on the simulator */

typedef struct {
    double worst, rms, worst_incl, worst_euler;
} e2e_t;

static double qangle(const double a[4], const double b[4])
{
    double d = fabs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]);
    return 2 * acos(fmin(1.0, d)) * 180 / PI;
}

static double wrap180(double x)
{
    while (x > 180)
        x -= 360;
    while (x <= -180)
        x += 360;
    return x;
}

/* Compares replay output with the simulated truth from t_settle on. */
static qahrs_sim_sample_t *sim_buf;

static e2e_t compare(const qahrs_sim_sample_t *s, size_t n, double t_settle)
{
    char p[512];
    snprintf(p, sizeof p, "%s/est.csv", dir);
    FILE *f = fopen(p, "r");
    assert_non_null(f);
    char line[512];
    assert_non_null(fgets(line, sizeof line, f));
    assert_string_equal(line, "t,qw,qx,qy,qz,roll,pitch,yaw\n");
    e2e_t r = {0, 0, 0, 0};
    size_t i = 0, used = 0;
    double sum = 0;
    while (fgets(line, sizeof line, f)) {
        double t, q[4], rpy[3];
        assert_int_equal(sscanf(line, "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &t, &q[0], &q[1], &q[2],
                                &q[3], &rpy[0], &rpy[1], &rpy[2]),
                         8);
        assert_true(i < n);
        assert_true(fabs(t - s[i].t) < 1e-6);
        /* the Euler columns describe the quaternion column (Euler computed here in double) */
        double w = q[0], x = q[1], y = q[2], z = q[3];
        double roll = atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)) * 180 / PI;
        double pitch = asin(fmax(-1.0, fmin(1.0, 2 * (w * y - x * z)))) * 180 / PI;
        double yaw = atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)) * 180 / PI;
        if (fabs(pitch) < 85) {
            double de = fmax(fabs(wrap180(roll - rpy[0])),
                             fmax(fabs(pitch - rpy[1]), fabs(wrap180(yaw - rpy[2]))));
            r.worst_euler = fmax(r.worst_euler, de);
        }
        if (s[i].t >= t_settle) {
            const double qt[4] = {s[i].q.w, s[i].q.x, s[i].q.y, s[i].q.z};
            double e = qangle(q, qt);
            r.worst = fmax(r.worst, e);
            sum += e * e;
            used++;
            /* inclination: angle between estimated and true up direction in the sensor frame */
            double ue[3] = {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)};
            const double tw = qt[0], tx = qt[1], ty = qt[2], tz = qt[3];
            double ut[3] = {2 * (tx * tz - tw * ty), 2 * (ty * tz + tw * tx),
                            1 - 2 * (tx * tx + ty * ty)};
            double c = ue[0] * ut[0] + ue[1] * ut[1] + ue[2] * ut[2];
            r.worst_incl = fmax(r.worst_incl, acos(fmin(1.0, c)) * 180 / PI);
        }
        i++;
    }
    fclose(f);
    assert_int_equal(i, n);
    r.rms = sqrt(sum / (double)used);
    return r;
}

static void test_end_to_end_simulated_trajectories(void **state)
{
    (void)state;
    static const char *const impls[] = {"ref", "double", "float", "fixed"};
    static const struct {
        qahrs_sim_scenario_t sc;
        const char *name;
        double rate, dur;
    } cases[] = {{QAHRS_SIM_MULTI_AXIS, "multi_axis", 119.0, 40.0},
                 {QAHRS_SIM_STEPS_90, "steps_90", 238.0, 30.0}};
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        qahrs_sim_config_t cfg;
        qahrs_sim_default_config(&cfg, cases[c].sc, cases[c].rate, cases[c].dur);
        cfg.noise = 1;
        cfg.seed = 11 + (uint32_t)c;
        size_t n = qahrs_sim_count(&cfg);
        free(sim_buf); /* file-static so that a failed assertion does not leak it */
        sim_buf = calloc(n, sizeof *sim_buf);
        qahrs_sim_sample_t *s = sim_buf;
        assert_non_null(s);
        assert_int_equal(qahrs_sim_generate(&cfg, s, n), (long)n);
        char p[512];
        snprintf(p, sizeof p, "%s/sim.csv", dir);
        FILE *f = fopen(p, "w");
        assert_non_null(f);
        assert_int_equal(qahrs_sim_write_csv(f, s, n), 0);
        fclose(f);
        for (size_t k = 0; k < sizeof impls / sizeof impls[0]; k++) {
            if (!have_impl(impls[k])) {
                print_message("  %-10s %-6s not built, skipped\n", cases[c].name, impls[k]);
                continue;
            }
            /* MARG: full attitude (settled start, truth from the first sample on) */
            assert_int_equal(run("$R --impl %s --filter marg --beta 0.05 sim.csv est.csv", impls[k]),
                             0);
            e2e_t m = compare(s, n, 0.0);
            /* IMU: inclination only (heading is unobservable), from an identity start */
            assert_int_equal(
                run("$R --impl %s --filter imu --beta 0.2 --init identity sim.csv est.csv",
                    impls[k]),
                0);
            e2e_t u = compare(s, n, 5.0);
            print_message("  %-10s %-6s MARG err worst %.3f rms %.3f deg; IMU inclination worst "
                          "%.3f deg; Euler cols vs q %.4f deg\n",
                          cases[c].name, impls[k], m.worst, m.rms, u.worst_incl,
                          fmax(m.worst_euler, u.worst_euler));
            assert_true(m.worst < 3.0);
            assert_true(m.rms < 1.0);
            assert_true(u.worst_incl < 3.0);
            assert_true(fmax(m.worst_euler, u.worst_euler) < 0.02);
            /* tilt-heading filter (accelerometer in g here), starts from the first sample */
            int rc = run("$R --impl %s --filter thf --accel-one-g 1 sim.csv est.csv", impls[k]);
            if (rc == 2 && strstr(err_text, "is not built into this binary")) {
                print_message("  %-10s %-6s thf not built, skipped\n", cases[c].name, impls[k]);
                continue;
            }
            assert_int_equal(rc, 0);
            e2e_t h = compare(s, n, 0.0);
            print_message("  %-10s %-6s THF  err worst %.3f rms %.3f deg; Euler cols vs q %.4f deg\n",
                          cases[c].name, impls[k], h.worst, h.rms, h.worst_euler);
            assert_true(h.worst < 3.0);
            assert_true(h.rms < 1.0);
            assert_true(h.worst_euler < 0.02);
        }
    }
    free(sim_buf);
    sim_buf = NULL;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: %s PATH_TO_QAHRS_REPLAY\n", argv[0]);
        return 2;
    }
    static char replay_abs[4096];
    if (!realpath(argv[1], replay_abs)) {
        perror(argv[1]);
        return 2;
    }
    replay = replay_abs;
    snprintf(dir, sizeof dir, "%s/qahrs_replay_cli_XXXXXX", getenv("TMPDIR") ? getenv("TMPDIR")
                                                                              : "/tmp");
    if (!mkdtemp(dir)) {
        perror("mkdtemp");
        return 2;
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_help_and_usage_errors),
        cmocka_unit_test(test_pipes_files_and_dash_agree),
        cmocka_unit_test(test_header_in_any_order_with_extra_columns),
        cmocka_unit_test(test_epoch_timestamps_keep_their_fraction),
        cmocka_unit_test(test_bad_input_names_the_line),
        cmocka_unit_test(test_thf_needs_constant_rate_and_is_not_in_ref),
        cmocka_unit_test(test_fixed_rejects_values_outside_q16_16),
        cmocka_unit_test(test_broad_trial_through_a_pipe),
        cmocka_unit_test(test_end_to_end_simulated_trajectories),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    free(sim_buf);
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", dir);
    return qahrs_test_broad_exit(rc);
}
