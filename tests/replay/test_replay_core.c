/* Tests of the replay core: the strict CSV reader (every bad-input case), the independent double
 * reference Madgwick filter (gradient against a numerical derivative of an objective written
 * here from its definition, pure gyro integration against the closed form), the settled start,
 * the Euler conversion and the engine interface of every built implementation. */
#define _POSIX_C_SOURCE 200809L /* fmemopen */

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "qahrs_replay.h"

#define PI 3.14159265358979323846

enum { C_T, C_GX, C_AX, C_QW, C_COUNT };
static const qahrs_csv_col_t cols[C_COUNT] = {
    {"t", 1, 0}, {"gx", 1, 0}, {"ax", 1, 0}, {"qw", 0, 1}};

static qahrs_csv_reader_t rd;

/* Opens text as a reader; returns the qahrs_csv_open result. */
static int open_text(const char *text, FILE **f)
{
    *f = fmemopen((void *)text, strlen(text), "r");
    assert_non_null(*f);
    return qahrs_csv_open(&rd, *f, "in.csv", cols, C_COUNT);
}

/* Reads all rows of text; returns -1 on the first error (rd.err set), else the row count. */
static long read_all(const char *text, double *last)
{
    FILE *f;
    long n = 0;
    if (open_text(text, &f)) {
        fclose(f);
        return -1;
    }
    double v[C_COUNT];
    int rc;
    while ((rc = qahrs_csv_next(&rd, v)) == 1) {
        n++;
        if (last)
            memcpy(last, v, sizeof v);
    }
    fclose(f);
    return rc < 0 ? -1 : n;
}

/* Expects text to fail with a message that contains every given fragment. */
static void expect_error(const char *text, const char *frag1, const char *frag2)
{
    long n = read_all(text, NULL);
    print_message("  error: %s\n", rd.err);
    assert_int_equal(n, -1);
    assert_non_null(strstr(rd.err, frag1));
    if (frag2)
        assert_non_null(strstr(rd.err, frag2));
}

static void test_csv_header_any_order_extra_columns_ignored(void **state)
{
    (void)state;
    double v[C_COUNT];
    /* order ax, junk, t, gx; a non-numeric extra column is never parsed */
    assert_int_equal(read_all("ax,junk,T,gx\n3.5,hello,0.25,-1e-3\n", v), 1);
    assert_true(v[C_T] == 0.25 && v[C_GX] == -1e-3 && v[C_AX] == 3.5);
    assert_true(isnan(v[C_QW])); /* optional and absent */
    assert_int_equal(qahrs_csv_has(&rd, C_QW), 0);
    assert_int_equal(qahrs_csv_has(&rd, C_T), 1);
}

static void test_csv_bom_crlf_quotes_blank_and_comment_lines(void **state)
{
    (void)state;
    double v[C_COUNT];
    const char *text = "\xEF\xBB\xBF# a comment\r\n\r\n \"t\" , gx ,ax,qw\r\n"
                       "1, 2 ,3,nan\r\n\r\n# note\r\n2,4,6,0.5\r\n";
    assert_int_equal(read_all(text, v), 2);
    assert_true(v[C_T] == 2.0 && v[C_GX] == 4.0 && v[C_AX] == 6.0 && v[C_QW] == 0.5);
    /* last line without a newline */
    assert_int_equal(read_all("t,gx,ax\n1,2,3", v), 1);
    assert_true(v[C_AX] == 3.0);
}

static void test_csv_allowed_nan_reads_as_nan(void **state)
{
    (void)state;
    double v[C_COUNT];
    assert_int_equal(read_all("t,gx,ax,qw\n1,2,3,NaN\n", v), 1);
    assert_true(isnan(v[C_QW]));
}

static void test_csv_empty_input_and_header_only(void **state)
{
    (void)state;
    expect_error("", "in.csv:1:", "empty input");
    expect_error("\n\n# only a comment\n", "empty input", NULL);
    assert_int_equal(read_all("t,gx,ax\n", NULL), 0);
}

static void test_csv_missing_and_duplicate_columns(void **state)
{
    (void)state;
    expect_error("t,gx\n1,2\n", "in.csv:1:", "lacks required column(s) ax");
    expect_error("time,x,y\n1,2,3\n", "t,gx,ax", NULL);
    expect_error("t,gx,ax,GX\n1,2,3,4\n", "in.csv:1:", "'gx' twice");
    expect_error("t,,gx,ax\n1,2,3,4\n", "in.csv:1:", "column 2 has no name");
}

static void test_csv_non_numeric_fields_name_line_and_column(void **state)
{
    (void)state;
    expect_error("t,gx,ax\n1,2,3\n2,abc,3\n", "in.csv:3:", "'gx'");
    expect_error("t,gx,ax\n1,2,3x\n", "in.csv:2:", "'ax'");
    expect_error("t,gx,ax\n1,,3\n", "in.csv:2:", "empty");
    expect_error("t,gx,ax\n1, ,3\n", "in.csv:2:", "empty");
    expect_error("t,gx,ax\n1,0x10,3\n", "in.csv:2:", "not a finite decimal");
    expect_error("t,gx,ax\n1,1.0.0,3\n", "in.csv:2:", "not a number");
    expect_error("t,gx,ax\n1,\"2\",3\n", "in.csv:2:", "'gx'");
}

static void test_csv_nan_inf_overflow_rejected(void **state)
{
    (void)state;
    expect_error("t,gx,ax\n1,nan,3\n", "in.csv:2:", "'gx'");
    expect_error("t,gx,ax,qw\n1,2,NAN,1\n", "in.csv:2:", "'ax'"); /* nan allowed only in qw */
    expect_error("t,gx,ax\n1,inf,3\n", "in.csv:2:", "'gx'");
    expect_error("t,gx,ax\n1,-Infinity,3\n", "in.csv:2:", "'gx'");
    expect_error("t,gx,ax\n1,1e999,3\n", "in.csv:2:", "overflows");
    expect_error("t,gx,ax\n1,-1e400,3\n", "in.csv:2:", "overflows");
    /* an underflow to a tiny value is a finite number, fine */
    double v[C_COUNT];
    assert_int_equal(read_all("t,gx,ax\n1,1e-400,3\n", v), 1);
    assert_true(fabs(v[C_GX]) < 1e-300);
}

static void test_csv_field_count_mismatch(void **state)
{
    (void)state;
    expect_error("t,gx,ax\n1,2,3\n1,2\n", "in.csv:3:", "2 fields, header has 3");
    expect_error("t,gx,ax\n1,2,3,4\n", "in.csv:2:", "4 fields, header has 3");
}

static void test_csv_overlong_line_and_nul_byte(void **state)
{
    (void)state;
    static char text[QAHRS_CSV_MAX_LINE + 200];
    const size_t n = QAHRS_CSV_MAX_LINE + 100;
    const char *head = "t,gx,ax\n1,2,"; /* line 2 starts with "1,2," (4 bytes) */
    const size_t len = strlen(head);
    memcpy(text, head, len);
    memset(text + len, '1', n);
    text[len + n] = '\n';
    text[len + n + 1] = '\0';
    expect_error(text, "in.csv:2:", "longer than");
    /* exactly the limit is fine */
    const size_t pad = QAHRS_CSV_MAX_LINE - 4;
    memset(text + len, '0', pad);
    text[len + pad] = '\n';
    text[len + pad + 1] = '\0';
    double v[C_COUNT];
    assert_int_equal(read_all(text, v), 1);
    assert_true(v[C_AX] == 0.0);
    /* overlong header */
    memset(text, 'a', n);
    text[n] = '\n';
    text[n + 1] = '\0';
    expect_error(text, "in.csv:1:", "longer than");

    static const char nul[] = "t,gx,ax\n1,2\0,3\n";
    FILE *f = fmemopen((void *)nul, sizeof nul - 1, "r");
    assert_int_equal(qahrs_csv_open(&rd, f, "in.csv", cols, C_COUNT), 0);
    double w[C_COUNT];
    assert_int_equal(qahrs_csv_next(&rd, w), -1);
    print_message("  error: %s\n", rd.err);
    assert_non_null(strstr(rd.err, "in.csv:2:"));
    assert_non_null(strstr(rd.err, "NUL"));
    fclose(f);
}

/* ------------------------------------------------------------------ reference filter */

static void qrot(const double q[4], const double v[3], double out[3]) /* q v q* */
{
    const double p[4] = {0, v[0], v[1], v[2]};
    const double qc[4] = {q[0], -q[1], -q[2], -q[3]};
    double t[4], r[4];
    qahrs_replay_qmul(q, p, t);
    qahrs_replay_qmul(t, qc, r);
    out[0] = r[1];
    out[1] = r[2];
    out[2] = r[3];
}

static void qrot_inv(const double q[4], const double v[3], double out[3]) /* q* v q */
{
    const double qc[4] = {q[0], -q[1], -q[2], -q[3]};
    qrot(qc, v, out);
}

/* 0.5 |f|^2 with f = [q* g q - a; q* b q - m] for a fixed b, q not normalised (as in the
 * Jacobian, which differentiates the polynomial expressions). */
static double objective(const double q[4], const double a[3], const double m[3], const double b[3])
{
    const double up[3] = {0, 0, 1};
    double ga[3], bm[3];
    /* R(q)^T in the polynomial form the report differentiates (diagonal 1 - 2(..)). */
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    const double rt[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)},
                             {2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)},
                             {2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)}};
    for (int i = 0; i < 3; i++) {
        ga[i] = rt[i][0] * up[0] + rt[i][1] * up[1] + rt[i][2] * up[2] - a[i];
        bm[i] = rt[i][0] * b[0] + rt[i][1] * b[1] + rt[i][2] * b[2] - m[i];
    }
    double s = 0;
    for (int i = 0; i < 3; i++)
        s += ga[i] * ga[i] + bm[i] * bm[i];
    return 0.5 * s;
}

static void random_unit_quat(double q[4], unsigned *seed)
{
    double n = 0;
    for (int i = 0; i < 4; i++) {
        *seed = *seed * 1103515245u + 12345u;
        q[i] = ((*seed >> 8) & 0xFFFF) / 32768.0 - 1.0;
        n += q[i] * q[i];
    }
    for (int i = 0; i < 4; i++)
        q[i] /= sqrt(n);
}

static void test_ref_gradient_matches_numerical_derivative(void **state)
{
    (void)state;
    unsigned seed = 7;
    double worst = 0;
    for (int trial = 0; trial < 50; trial++) {
        double q[4], qt[4];
        random_unit_quat(q, &seed);
        random_unit_quat(qt, &seed); /* measurement attitude, different from q */
        const double dip = 65 * PI / 180;
        const double up[3] = {0, 0, 1}, fe[3] = {cos(dip), 0, -sin(dip)};
        double a[3], m[3], h[3];
        qrot_inv(qt, up, a);
        qrot_inv(qt, fe, m);
        qrot(q, m, h); /* b from the estimate, as the filter does */
        const double b[3] = {sqrt(h[0] * h[0] + h[1] * h[1]), 0, h[2]};
        double g[4];
        qahrs_ref_marg_gradient(q, a, m, g);
        for (int i = 0; i < 4; i++) {
            double qp[4], qm[4];
            memcpy(qp, q, sizeof qp);
            memcpy(qm, q, sizeof qm);
            qp[i] += 1e-6;
            qm[i] -= 1e-6;
            double num = (objective(qp, a, m, b) - objective(qm, a, m, b)) / 2e-6;
            worst = fmax(worst, fabs(num - g[i]));
        }
    }
    print_message("  worst |analytic - numerical| gradient component: %.3g\n", worst);
    assert_true(worst < 1e-7);
}

static void test_ref_beta0_integrates_constant_rate_exactly(void **state)
{
    (void)state;
    /* 90 deg/s about a fixed body axis for 2 s at 1 kHz: closed form q(t) = [cos(wt/2), u sin]. */
    qahrs_ref_madgwick_t f;
    qahrs_ref_init(&f, 0.0, 1e-3);
    const double w = PI / 2, u[3] = {0.48, -0.6, 0.64};
    const double g[3] = {w * u[0], w * u[1], w * u[2]}, a[3] = {0, 0, 1}, m[3] = {1, 0, 0};
    for (int i = 0; i < 2000; i++)
        qahrs_ref_update_marg(&f, g, a, m);
    const double th = w * 2.0 / 2;
    const double qe[4] = {cos(th), u[0] * sin(th), u[1] * sin(th), u[2] * sin(th)};
    double dot = fabs(f.q[0] * qe[0] + f.q[1] * qe[1] + f.q[2] * qe[2] + f.q[3] * qe[3]);
    double err = 2 * acos(fmin(1.0, dot)) * 180 / PI;
    print_message("  pure gyro integration error after 180 deg: %.4f deg\n", err);
    assert_true(err < 0.01); /* first-order integration + renormalisation at 1 kHz */
}

static void test_ref_converges_from_wrong_start(void **state)
{
    (void)state;
    unsigned seed = 99;
    double qt[4];
    random_unit_quat(qt, &seed);
    const double dip = 60 * PI / 180, up[3] = {0, 0, 1}, fe[3] = {cos(dip), 0, -sin(dip)};
    double a[3], m[3];
    qrot_inv(qt, up, a);
    qrot_inv(qt, fe, m);
    qahrs_ref_madgwick_t f;
    qahrs_ref_init(&f, 0.5, 0.01);
    const double g[3] = {0, 0, 0};
    for (int i = 0; i < 3000; i++)
        qahrs_ref_update_marg(&f, g, a, m);
    double dot = fabs(f.q[0] * qt[0] + f.q[1] * qt[1] + f.q[2] * qt[2] + f.q[3] * qt[3]);
    double err = 2 * acos(fmin(1.0, dot)) * 180 / PI;
    /* The normalised gradient step never shrinks: at rest the estimate dithers around the truth
     * by about beta * dt = 0.005 rad (0.29 deg) per step. */
    print_message("  attitude error after 30 s at beta 0.5 from identity: %.3f deg\n", err);
    assert_true(err < 2 * 0.5 * 0.01 * 180 / PI);
}

static void test_settle_recovers_attitude_from_accel_and_mag(void **state)
{
    (void)state;
    unsigned seed = 3;
    double worst = 0;
    for (int trial = 0; trial < 200; trial++) {
        double qt[4], a[3], m[3], q[4];
        random_unit_quat(qt, &seed);
        const double dip = 65 * PI / 180, up[3] = {0, 0, 9.81},
                     fe[3] = {50 * cos(dip), 0, -50 * sin(dip)};
        qrot_inv(qt, up, a);
        qrot_inv(qt, fe, m);
        assert_int_equal(qahrs_replay_settle(a, m, q), 0);
        double dot = fabs(q[0] * qt[0] + q[1] * qt[1] + q[2] * qt[2] + q[3] * qt[3]);
        worst = fmax(worst, 2 * acos(fmin(1.0, dot)) * 180 / PI);
    }
    print_message("  worst settled-start error: %.2e deg\n", worst);
    assert_true(worst < 1e-5);
    /* accel only: the up direction is right, sensor x points north (zero yaw) */
    const double a[3] = {0.3, -0.2, 0.9};
    double q[4], up_s[3], rpy[3];
    assert_int_equal(qahrs_replay_settle(a, NULL, q), 0);
    const double z[3] = {0, 0, 1};
    qrot_inv(q, z, up_s);
    double na = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    for (int i = 0; i < 3; i++)
        assert_true(fabs(up_s[i] - a[i] / na) < 1e-12);
    qahrs_replay_euler_deg(q, rpy);
    assert_true(fabs(rpy[2]) < 1e-9);
    /* zero accelerometer: refused */
    const double zero[3] = {0, 0, 0};
    assert_int_equal(qahrs_replay_settle(zero, NULL, q), -1);
}

static void test_euler_of_known_angles(void **state)
{
    (void)state;
    const double r = 30 * PI / 180, p = -50 * PI / 180, y = 120 * PI / 180;
    /* q = qz(yaw) qy(pitch) qx(roll): R = Rz Ry Rx */
    const double qz[4] = {cos(y / 2), 0, 0, sin(y / 2)}, qy[4] = {cos(p / 2), 0, sin(p / 2), 0},
                 qx[4] = {cos(r / 2), sin(r / 2), 0, 0};
    double t[4], q[4], rpy[3];
    qahrs_replay_qmul(qz, qy, t);
    qahrs_replay_qmul(t, qx, q);
    qahrs_replay_euler_deg(q, rpy);
    assert_true(fabs(rpy[0] - 30) < 1e-9 && fabs(rpy[1] + 50) < 1e-9 && fabs(rpy[2] - 120) < 1e-9);
}

/* ------------------------------------------------------------------ engines */

static void test_engines_agree_with_reference(void **state)
{
    (void)state;
    /* A smooth tumbling motion with consistent accel/mag; every built implementation must stay
     * close to the reference. */
    int failures = 0;
    for (int impl = 0; impl < QAHRS_IMPL_COUNT; impl++) {
        for (int fl = QAHRS_FILTER_IMU; fl <= QAHRS_FILTER_MARG; fl++) {
            if (!qahrs_filter_available((qahrs_impl_t)impl, (qahrs_filter_t)fl))
                continue;
            qahrs_engine_t e, r;
            qahrs_engine_cfg_t cfg;
            qahrs_engine_default_config(&cfg);
            cfg.dt = 1.0 / 200;
            assert_int_equal(qahrs_engine_init(&e, (qahrs_impl_t)impl, (qahrs_filter_t)fl, &cfg),
                             0);
            assert_int_equal(qahrs_engine_init(&r, QAHRS_IMPL_REF, (qahrs_filter_t)fl, &cfg), 0);
            double qt[4] = {1, 0, 0, 0}, worst = 0;
            const double dip = 65 * PI / 180, up[3] = {0, 0, 9.81},
                         fe[3] = {40 * cos(dip), 0, -40 * sin(dip)};
            for (int i = 0; i < 4000; i++) {
                double tt = i / 200.0;
                const double g[3] = {0.8 * sin(0.7 * tt), 0.5 * cos(0.3 * tt), 0.6};
                const double dq[4] = {1, g[0] / 400, g[1] / 400, g[2] / 400};
                double qn[4];
                qahrs_replay_qmul(qt, dq, qn);
                double n = sqrt(qn[0] * qn[0] + qn[1] * qn[1] + qn[2] * qn[2] + qn[3] * qn[3]);
                for (int k = 0; k < 4; k++)
                    qt[k] = qn[k] / n;
                double a[3], m[3];
                qrot_inv(qt, up, a);
                qrot_inv(qt, fe, m);
                /* sensor noise (0.5 %): keeps the gradient away from zero, where the
                 * normalised step direction is decided by rounding alone */
                for (int k = 0; k < 3; k++) {
                    a[k] += 0.05 * sin(12.9898 * i + 78.233 * k);
                    m[k] += 0.2 * cos(4.1414 * i + 27.12 * k);
                }
                assert_int_equal(qahrs_engine_update(&e, g, a, m), 0);
                assert_int_equal(qahrs_engine_update(&r, g, a, m), 0);
                double qe[4], qr[4];
                qahrs_engine_quat(&e, qe);
                qahrs_engine_quat(&r, qr);
                double dot = fabs(qe[0] * qr[0] + qe[1] * qr[1] + qe[2] * qr[2] + qe[3] * qr[3]);
                worst = fmax(worst, 2 * acos(fmin(1.0, dot)) * 180 / PI);
            }
            double rpy_e[3], rpy_r[3];
            qahrs_engine_euler_deg(&e, rpy_e);
            qahrs_replay_euler_deg(qt, rpy_r);
            print_message("  %-6s %-4s: worst deviation from ref over 20 s %.2e deg\n",
                          qahrs_impl_name((qahrs_impl_t)impl),
                          qahrs_filter_name((qahrs_filter_t)fl), worst);
            /* At equilibrium on error-free data the normalised step dithers by about
             * beta * dt = 0.03 deg around the truth, differently in each implementation. */
            double tol = impl == QAHRS_IMPL_DOUBLE ? 1e-4 : 0.2;
            if (!(worst < tol))
                failures++;
        }
    }
    assert_int_equal(failures, 0);
}

static int init_with(qahrs_engine_t *e, int impl, int filter, double beta, double dt, double one_g)
{
    qahrs_engine_cfg_t cfg;
    qahrs_engine_default_config(&cfg);
    cfg.beta = beta;
    cfg.dt = dt;
    cfg.accel_one_g = one_g;
    return qahrs_engine_init(e, (qahrs_impl_t)impl, (qahrs_filter_t)filter, &cfg);
}

static void test_engine_rejects_bad_settings_and_out_of_range(void **state)
{
    (void)state;
    qahrs_engine_t e;
    for (int impl = 0; impl < QAHRS_IMPL_COUNT; impl++) {
        for (int fl = 0; fl < QAHRS_FILTER_COUNT; fl++) {
            if (!qahrs_filter_available((qahrs_impl_t)impl, (qahrs_filter_t)fl)) {
                assert_int_equal(init_with(&e, impl, fl, 0.1, 0.01, 1.0), -1);
                assert_non_null(strstr(e.err, "not built"));
                continue;
            }
            assert_int_equal(init_with(&e, impl, fl, -0.1, 0.01, 1.0), -1);
            assert_int_equal(init_with(&e, impl, fl, 0.1, 0.0, 1.0), -1);
            assert_int_equal(init_with(&e, impl, fl, 0.1, NAN, 1.0), -1);
            assert_int_equal(init_with(&e, impl, fl, 0.1, 0.01, 0.0), -1);
            assert_int_equal(init_with(&e, impl, fl, 0.1, 0.01, 1.0), 0);
            assert_int_equal(qahrs_engine_set_dt(&e, -1.0), -1);
            const double zq[4] = {0, 0, 0, 0}, q1[4] = {1, 0, 0, 0};
            assert_int_equal(qahrs_engine_set_quat(&e, zq), -1);
            if (qahrs_filter_self_starting((qahrs_filter_t)fl)) {
                assert_int_equal(qahrs_engine_set_quat(&e, q1), -1);
                /* constant rate only: 0.5 % jitter accepted, 5 % refused */
                assert_int_equal(qahrs_engine_set_dt(&e, 0.01005), 0);
                assert_int_equal(qahrs_engine_set_dt(&e, 0.0105), -1);
                print_message("  %s %s, dt change: %s\n", qahrs_impl_name((qahrs_impl_t)impl),
                              qahrs_filter_name((qahrs_filter_t)fl), e.err);
            } else {
                assert_int_equal(qahrs_engine_set_quat(&e, q1), 0);
                assert_int_equal(qahrs_engine_set_dt(&e, 0.02), 0);
            }
            const double g[3] = {0, 0, 0}, a[3] = {0, 0, 40000.0}, m[3] = {1, 0, 0};
            int rc = qahrs_engine_update(&e, g, a, m);
            if (impl == QAHRS_IMPL_FIXED) {
                print_message("  fixed %s, accel 40000: %s\n",
                              qahrs_filter_name((qahrs_filter_t)fl), e.err);
                assert_int_equal(rc, -1);
                assert_non_null(strstr(e.err, "Q16.16"));
            } else {
                assert_int_equal(rc, 0);
            }
        }
    }
    assert_int_equal(qahrs_impl_parse("fixed"), QAHRS_IMPL_FIXED);
    assert_int_equal(qahrs_impl_parse("nope"), -1);
    assert_int_equal(qahrs_filter_parse("imu"), QAHRS_FILTER_IMU);
    assert_int_equal(qahrs_filter_parse("thf-learn"), QAHRS_FILTER_THF_LEARN);
    assert_false(qahrs_filter_available(QAHRS_IMPL_REF, QAHRS_FILTER_THF));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_csv_header_any_order_extra_columns_ignored),
        cmocka_unit_test(test_csv_bom_crlf_quotes_blank_and_comment_lines),
        cmocka_unit_test(test_csv_allowed_nan_reads_as_nan),
        cmocka_unit_test(test_csv_empty_input_and_header_only),
        cmocka_unit_test(test_csv_missing_and_duplicate_columns),
        cmocka_unit_test(test_csv_non_numeric_fields_name_line_and_column),
        cmocka_unit_test(test_csv_nan_inf_overflow_rejected),
        cmocka_unit_test(test_csv_field_count_mismatch),
        cmocka_unit_test(test_csv_overlong_line_and_nul_byte),
        cmocka_unit_test(test_ref_gradient_matches_numerical_derivative),
        cmocka_unit_test(test_ref_beta0_integrates_constant_rate_exactly),
        cmocka_unit_test(test_ref_converges_from_wrong_start),
        cmocka_unit_test(test_settle_recovers_attitude_from_accel_and_mag),
        cmocka_unit_test(test_euler_of_known_angles),
        cmocka_unit_test(test_engines_agree_with_reference),
        cmocka_unit_test(test_engine_rejects_bad_settings_and_out_of_range),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
