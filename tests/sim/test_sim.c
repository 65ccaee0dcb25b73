/* The simulator (qahrs_sim) against an independent integrator, the physics it claims, and the
 * properties each scenario promises. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "qahrs_sim.h"

#define PI  3.14159265358979323846
#define DEG (PI / 180.0)

static const char *const names[QAHRS_SIM_SCENARIO_COUNT] = {
    "STATIC", "CONST_RATE", "SLOW_ROTATION", "STEPS_90", "VIGOROUS", "MULTI_AXIS", "HAND_ROTATION"};

static qahrs_sim_sample_t *gen(const qahrs_sim_config_t *c, size_t *n)
{
    *n = qahrs_sim_count(c);
    assert_true(*n > 0);
    qahrs_sim_sample_t *s = malloc(*n * sizeof(*s));
    assert_non_null(s);
    assert_int_equal(qahrs_sim_generate(c, s, *n), (long)*n);
    return s;
}

static qahrs_sim_sample_t *gen_default(qahrs_sim_scenario_t sc, double rate, double dur,
                                       qahrs_sim_config_t *c, size_t *n)
{
    qahrs_sim_default_config(c, sc, rate, dur);
    return gen(c, n);
}

/* v_E = q v_S q* written out as q (x) [0 v] (x) q* with two Hamilton products */
static void rotate_to_earth(qahrs_sim_quat_t q, const double v[3], double e[3])
{
    qahrs_sim_quat_t p = {0, v[0], v[1], v[2]}, qc = {q.w, -q.x, -q.y, -q.z};
    qahrs_sim_quat_t r = qahrs_sim_qmul(qahrs_sim_qmul(q, p), qc);
    e[0] = r.x;
    e[1] = r.y;
    e[2] = r.z;
}

static double norm3(const double v[3])
{
    return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

/* tilt of the sensor z axis from the earth's up, degrees */
static double tilt_deg(qahrs_sim_quat_t q)
{
    double z[3] = {0, 0, 1}, e[3];
    rotate_to_earth(q, z, e);
    return acos(fmax(-1.0, fmin(1.0, e[2]))) / DEG;
}

static double heading_deg(qahrs_sim_quat_t q)
{
    double x[3] = {1, 0, 0}, e[3];
    rotate_to_earth(q, x, e);
    return atan2(e[1], e[0]) / DEG;
}

/* ---- exact integration ------------------------------------------------------------------- */

/* Integrate gyro_true with an independent exact constant-rate step (Rodrigues, via half-angle
 * sin/cos of the step's rotation angle) in double; compare with q. */
static double integrate_and_compare(const qahrs_sim_sample_t *s, size_t n, double rate)
{
    const double dt = 1.0 / rate;
    qahrs_sim_quat_t q = s[0].q;
    double worst = 0;
    for (size_t k = 1; k < n; k++) {
        const double *w = s[k].gyro_true;
        double th = norm3(w) * dt;
        qahrs_sim_quat_t d = {1, 0, 0, 0};
        if (th > 0) {
            double u = sin(th / 2) / norm3(w);
            d.w = cos(th / 2);
            d.x = u * w[0];
            d.y = u * w[1];
            d.z = u * w[2];
        }
        q = qahrs_sim_qmul(q, d);
        double nq = sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
        q.w /= nq;
        q.x /= nq;
        q.y /= nq;
        q.z /= nq;
        double e = qahrs_sim_angle_deg(q, s[k].q);
        worst = e > worst ? e : worst;
    }
    return worst;
}

static void test_gyro_true_integrates_exactly_to_q_in_every_scenario(void **state)
{
    (void)state;
    const double rates[2] = {119.0, 952.0};
    for (int r = 0; r < 2; r++) {
        for (int sc = 0; sc < QAHRS_SIM_SCENARIO_COUNT; sc++) {
            qahrs_sim_config_t c;
            size_t n;
            qahrs_sim_sample_t *s = gen_default((qahrs_sim_scenario_t)sc, rates[r],
                                                r == 0 ? 120.0 : 30.0, &c, &n);
            double worst = integrate_and_compare(s, n, rates[r]);
            printf("%-13s %5.0f Hz %6zu samples: integrated gyro_true vs q, max %.3g deg\n",
                   names[sc], rates[r], n, worst);
            assert_true(worst < 1e-9);
            free(s);
        }
    }
}

/* ---- physics ----------------------------------------------------------------------------- */

static void test_accel_and_mag_truth_are_earth_vectors_seen_through_q(void **state)
{
    (void)state;
    double worst_a = 0, worst_m = 0, worst_la = 0;
    for (int sc = 0; sc < QAHRS_SIM_SCENARIO_COUNT; sc++) {
        qahrs_sim_config_t c;
        qahrs_sim_default_config(&c, (qahrs_sim_scenario_t)sc, 100.0, 30.0);
        c.dip_deg = 10.0 * sc - 20.0; /* vary the field too */
        c.field_gauss = 0.3 + 0.05 * sc;
        size_t n;
        qahrs_sim_sample_t *s = gen(&c, &n);
        double mE[3] = {c.field_gauss * cos(c.dip_deg * DEG), 0, -c.field_gauss * sin(c.dip_deg * DEG)};
        for (size_t k = 0; k < n; k++) {
            double a[3], m[3];
            rotate_to_earth(s[k].q, s[k].accel_true, a);
            rotate_to_earth(s[k].q, s[k].mag_true, m);
            worst_a = fmax(worst_a, fmax(fabs(a[0]), fmax(fabs(a[1]), fabs(a[2] - 1.0))));
            for (int i = 0; i < 3; i++) {
                worst_m = fmax(worst_m, fabs(m[i] - mE[i]));
            }
            /* no errors configured: measured == true */
            for (int i = 0; i < 3; i++) {
                assert_true(s[k].gyro[i] == s[k].gyro_true[i]);
                assert_true(s[k].accel[i] == s[k].accel_true[i]);
                assert_true(s[k].mag[i] == s[k].mag_true[i]);
            }
        }
        free(s);
        /* with linear acceleration: earth-frame specific force minus gravity is bounded */
        c.lin_accel_g = 0.5;
        s = gen(&c, &n);
        double peak = 0;
        for (size_t k = 0; k < n; k++) {
            double a[3];
            rotate_to_earth(s[k].q, s[k].accel_true, a);
            a[2] -= 1.0;
            peak = fmax(peak, norm3(a));
        }
        worst_la = fmax(worst_la, peak);
        assert_true(peak <= 0.5 + 1e-12);
        assert_true(peak > 0.2);
        free(s);
    }
    printf("accel_true -> earth vs [0 0 1]: %.3g g; mag_true -> earth vs F[cos dip 0 -sin dip]: "
           "%.3g gauss; linear accel peak %.3f g (limit 0.5)\n",
           worst_a, worst_m, worst_la);
    assert_true(worst_a < 1e-12);
    assert_true(worst_m < 1e-12);
}

static void test_sensor_errors_follow_the_configured_model(void **state)
{
    (void)state;
    qahrs_sim_config_t c;
    qahrs_sim_default_config(&c, QAHRS_SIM_MULTI_AXIS, 200.0, 100.0);
    c.noise = 1;
    const double gb[3] = {0.5, -1.0, 2.0}, ab[3] = {0.01, -0.02, 0.03}, h[3] = {0.1, -0.2, 0.3};
    const double sd[3][3] = {{1.1, 0.05, 0}, {0.05, 0.9, 0.02}, {0, 0.02, 1.0}};
    memcpy(c.gyro_bias_dps, gb, sizeof(gb));
    memcpy(c.accel_bias_g, ab, sizeof(ab));
    memcpy(c.hard_iron_gauss, h, sizeof(h));
    memcpy(c.soft_iron, sd, sizeof(sd));
    size_t n;
    qahrs_sim_sample_t *s = gen(&c, &n);
    double sg[3] = {0}, sg2[3] = {0}, sa[3] = {0}, sa2[3] = {0}, sm[3] = {0}, sm2[3] = {0};
    for (size_t k = 0; k < n; k++) {
        for (int i = 0; i < 3; i++) {
            double eg = (s[k].gyro[i] - s[k].gyro_true[i]) / DEG - gb[i];
            double ea = s[k].accel[i] - s[k].accel_true[i] - ab[i];
            double em = s[k].mag[i] - h[i];
            for (int j = 0; j < 3; j++) {
                em -= sd[i][j] * s[k].mag_true[j];
            }
            sg[i] += eg, sg2[i] += eg * eg;
            sa[i] += ea, sa2[i] += ea * ea;
            sm[i] += em, sm2[i] += em * em;
        }
    }
    double N = (double)n;
    for (int i = 0; i < 3; i++) {
        double g_sd = sqrt(sg2[i] / N), a_sd = sqrt(sa2[i] / N), m_sd = sqrt(sm2[i] / N);
        printf("axis %d: gyro noise mean %+.4f sd %.4f dps (set %.4f); accel mean %+.5f sd %.5f g "
               "(set %.4f); mag mean %+.5f sd %.5f gauss (set %.4f)\n",
               i, sg[i] / N, g_sd, c.gyro_noise_dps, sa[i] / N, a_sd, c.accel_noise_g, sm[i] / N,
               m_sd, c.mag_noise_gauss);
        /* 20000 samples: the sd estimate is within ~1.5 % (3 sigma), the mean within 0.03 sd */
        assert_true(fabs(g_sd / c.gyro_noise_dps - 1) < 0.03);
        assert_true(fabs(a_sd / c.accel_noise_g - 1) < 0.03);
        assert_true(fabs(m_sd / c.mag_noise_gauss - 1) < 0.03);
        assert_true(fabs(sg[i] / N) < 0.03 * c.gyro_noise_dps);
        assert_true(fabs(sa[i] / N) < 0.03 * c.accel_noise_g);
        assert_true(fabs(sm[i] / N) < 0.03 * c.mag_noise_gauss);
    }
    /* documented default: 0.03 dps/sqrt(Hz) over rate/2 */
    assert_true(fabs(c.gyro_noise_dps - 0.03 * sqrt(100.0)) < 1e-12);
    free(s);
}

/* ---- determinism ------------------------------------------------------------------------- */

static void test_output_is_determined_by_the_seed(void **state)
{
    (void)state;
    for (int sc = 0; sc < QAHRS_SIM_SCENARIO_COUNT; sc++) {
        qahrs_sim_config_t c;
        qahrs_sim_default_config(&c, (qahrs_sim_scenario_t)sc, 50.0, 20.0);
        c.noise = 1;
        c.seed = 1234;
        size_t n;
        qahrs_sim_sample_t *a = gen(&c, &n), *b = gen(&c, &n);
        assert_memory_equal(a, b, n * sizeof(*a));
        free(b);
        c.seed = 1235;
        b = gen(&c, &n);
        assert_true(memcmp(a, b, n * sizeof(*a)) != 0);
        free(b);
        /* noise off: same trajectory (separate random streams), noise-free readings */
        c.seed = 1234;
        c.noise = 0;
        b = gen(&c, &n);
        for (size_t k = 0; k < n; k++) {
            assert_memory_equal(&a[k].q, &b[k].q, sizeof(a[k].q));
            assert_true(b[k].gyro[0] == b[k].gyro_true[0]);
        }
        free(b);
        /* the stream API gives the same samples */
        c.noise = 1;
        qahrs_sim_stream_t *st = qahrs_sim_stream_open(&c);
        assert_non_null(st);
        qahrs_sim_sample_t one;
        for (size_t k = 0; k < n; k++) {
            assert_int_equal(qahrs_sim_stream_next(st, &one), 1);
            assert_memory_equal(&one, &a[k], sizeof(one));
        }
        assert_int_equal(qahrs_sim_stream_next(st, &one), 0);
        qahrs_sim_stream_close(st);
        /* a shorter buffer gets a prefix of the same run */
        qahrs_sim_sample_t *p = malloc(10 * sizeof(*p));
        assert_non_null(p);
        assert_int_equal(qahrs_sim_generate(&c, p, 10), 10);
        assert_memory_equal(p, a, 10 * sizeof(*p));
        free(p);
        free(a);
    }
}

/* ---- scenario properties ----------------------------------------------------------------- */

static void test_static_and_const_rate_are_exact(void **state)
{
    (void)state;
    qahrs_sim_config_t c;
    size_t n;
    qahrs_sim_sample_t *s = gen_default(QAHRS_SIM_STATIC, 100.0, 10.0, &c, &n);
    assert_int_equal(n, 1001);
    assert_true(tilt_deg(s[0].q) > 20.0); /* tilted by default */
    for (size_t k = 0; k < n; k++) {
        assert_memory_equal(&s[k].q, &s[0].q, sizeof(s[0].q));
        assert_true(s[k].gyro_true[0] == 0 && s[k].gyro_true[1] == 0 && s[k].gyro_true[2] == 0);
    }
    free(s);

    qahrs_sim_default_config(&c, QAHRS_SIM_CONST_RATE, 952.0, 600.0);
    c.rate_dps = 0.05;
    c.axis[0] = 1;
    c.axis[1] = 2;
    c.axis[2] = 2; /* |axis| = 3 */
    s = gen(&c, &n);
    double want_w[3] = {0.05 * DEG / 3, 0.1 * DEG / 3, 0.1 * DEG / 3};
    for (size_t k = 0; k < n; k++) {
        for (int i = 0; i < 3; i++) {
            assert_true(fabs(s[k].gyro_true[i] - want_w[i]) < 1e-18);
        }
    }
    double ang = qahrs_sim_angle_deg(s[0].q, s[n - 1].q);
    printf("CONST_RATE 0.05 dps, 600 s at 952 Hz (%zu samples): %.12f deg (want 30)\n", n, ang);
    assert_true(fabs(ang - 30.0) < 1e-9);
    free(s);
}

static double peak_rate_dps(const qahrs_sim_sample_t *s, size_t n)
{
    double p = 0;
    for (size_t k = 0; k < n; k++) {
        p = fmax(p, norm3(s[k].gyro_true) / DEG);
    }
    return p;
}

static void test_slow_rotation_and_vigorous_rates(void **state)
{
    (void)state;
    qahrs_sim_config_t c;
    size_t n;
    qahrs_sim_sample_t *s = gen_default(QAHRS_SIM_SLOW_ROTATION, 119.0, 300.0, &c, &n);
    double p = peak_rate_dps(s, n);
    int axes_moving = 0;
    for (int i = 0; i < 3; i++) {
        double pi = 0;
        for (size_t k = 0; k < n; k++) {
            pi = fmax(pi, fabs(s[k].gyro_true[i]) / DEG);
        }
        axes_moving += pi > 0.5;
    }
    printf("SLOW_ROTATION: peak %.2f dps, %d axes above 0.5 dps\n", p, axes_moving);
    assert_true(p > 1.0 && p < 6.0);
    assert_int_equal(axes_moving, 3);
    free(s);

    for (int rr = 0; rr < 2; rr++) {
        qahrs_sim_default_config(&c, QAHRS_SIM_VIGOROUS, rr ? 952.0 : 59.5, 60.0);
        if (rr) {
            c.rate_dps = 2000.0;
        }
        s = gen(&c, &n);
        p = peak_rate_dps(s, n);
        long above_half = 0;
        for (size_t k = 0; k < n; k++) {
            above_half += norm3(s[k].gyro_true) / DEG > 0.5 * c.rate_dps;
        }
        printf("VIGOROUS %.1f Hz: peak %.6f dps (set %.0f), %.1f %% of samples above half\n",
               c.rate_hz, p, c.rate_dps, 100.0 * (double)above_half / (double)n);
        assert_true(fabs(p - c.rate_dps) < 1e-9 * c.rate_dps);
        assert_true(above_half > (long)n / 10);
        free(s);
    }
}

static void test_steps_90_rests_are_still_and_turns_are_90_deg(void **state)
{
    (void)state;
    qahrs_sim_config_t c;
    size_t n;
    const double rate = 119.0;
    qahrs_sim_sample_t *s = gen_default(QAHRS_SIM_STEPS_90, rate, 62.0, &c, &n);
    /* documented timing: rest 2 s, turn 1 s, repeating; rest before turn j spans [3j, 3j + 2] */
    int turns = 0;
    double worst_turn = 0, peak = peak_rate_dps(s, n);
    long rest_samples = 0;
    int prev_axis = -1, same_axis = 0;
    for (int j = 0; 3.0 * j + 3.0 + 2.0 <= 62.0; j++) {
        double r0 = 3.0 * j + 0.0, r1 = 3.0 * j + 2.0; /* rest before turn j */
        double n0 = r1 + 1.0;                         /* rest after turn j starts */
        size_t a = (size_t)ceil(r0 * rate), b = (size_t)floor(r1 * rate);
        for (size_t k = a + 1; k <= b; k++) { /* intervals (k-1, k] inside the rest */
            assert_true(s[k].gyro_true[0] == 0 && s[k].gyro_true[1] == 0 &&
                        s[k].gyro_true[2] == 0);
            assert_memory_equal(&s[k].q, &s[a].q, sizeof(s[a].q));
            rest_samples++;
        }
        size_t after = (size_t)ceil(n0 * rate) + 1;
        double ang = qahrs_sim_angle_deg(s[b].q, s[after].q);
        worst_turn = fmax(worst_turn, fabs(ang - 90.0));
        /* the turn's axis (body frame): the direction of the rate in mid-turn */
        size_t mid = (size_t)((r1 + 0.5) * rate);
        int ax = 0;
        for (int i = 1; i < 3; i++) {
            if (fabs(s[mid].gyro_true[i]) > fabs(s[mid].gyro_true[ax])) {
                ax = i;
            }
        }
        same_axis += ax == prev_axis;
        prev_axis = ax;
        turns++;
    }
    printf("STEPS_90: %d turns, worst |angle - 90| %.3g deg, peak rate %.1f dps, %ld rest "
           "intervals exactly still, %d consecutive same-axis turns\n",
           turns, worst_turn, peak, rest_samples, same_axis);
    assert_true(turns >= 19);
    assert_true(worst_turn < 1e-9);
    assert_int_equal(same_axis, 0);
    /* minimum-jerk 90 deg in 1 s peaks at 1.875 * 90 dps */
    assert_true(fabs(peak - 168.75) < 0.5);
    free(s);
}

static void test_multi_axis_and_hand_rotation_bounds_and_coverage(void **state)
{
    (void)state;
    const qahrs_sim_scenario_t sc[2] = {QAHRS_SIM_MULTI_AXIS, QAHRS_SIM_HAND_ROTATION};
    for (int i = 0; i < 2; i++) {
        for (uint32_t seed = 1; seed <= 3; seed++) {
            qahrs_sim_config_t c;
            qahrs_sim_default_config(&c, sc[i], 100.0, 120.0);
            c.seed = seed;
            if (sc[i] == QAHRS_SIM_HAND_ROTATION && seed == 3) {
                c.tilt_deg = 80.0;
            }
            size_t n;
            qahrs_sim_sample_t *s = gen(&c, &n);
            double tmax = 0;
            int bins[12] = {0};
            for (size_t k = 0; k < n; k++) {
                tmax = fmax(tmax, tilt_deg(s[k].q));
                double h = heading_deg(s[k].q) + 180.0;
                bins[(int)(h / 30.0) % 12]++;
            }
            int covered = 0;
            for (int b = 0; b < 12; b++) {
                covered += bins[b] > 0;
            }
            double p = peak_rate_dps(s, n);
            printf("%-13s seed %u: tilt max %.4f deg (bound %.0f), heading %d/12 sectors, peak "
                   "rate %.1f dps\n",
                   names[sc[i]], seed, tmax, c.tilt_deg, covered, p);
            assert_true(tmax <= c.tilt_deg + 1e-9);
            assert_true(tmax > 0.95 * c.tilt_deg);
            assert_int_equal(covered, 12);
            assert_true(p > 10.0 && p < 150.0);
            free(s);
        }
    }
}

/* ---- CSV and arguments ------------------------------------------------------------------- */

static void test_csv_round_trip_is_exact(void **state)
{
    (void)state;
    qahrs_sim_config_t c;
    qahrs_sim_default_config(&c, QAHRS_SIM_VIGOROUS, 119.0, 5.0);
    c.noise = 1;
    size_t n;
    qahrs_sim_sample_t *s = gen(&c, &n);
    FILE *f = tmpfile();
    assert_non_null(f);
    assert_int_equal(qahrs_sim_write_csv(f, s, n), 0);
    rewind(f);
    char header[256];
    assert_non_null(fgets(header, sizeof(header), f));
    assert_string_equal(header, "t,gx,gy,gz,ax,ay,az,mx,my,mz,qw,qx,qy,qz\n");
    rewind(f);
    qahrs_sim_sample_t *r = calloc(n + 5, sizeof(*r));
    assert_non_null(r);
    assert_int_equal(qahrs_sim_read_csv(f, r, n + 5), (long)n);
    for (size_t k = 0; k < n; k++) {
        assert_true(r[k].t == s[k].t);
        for (int i = 0; i < 3; i++) {
            assert_true(r[k].gyro[i] == s[k].gyro[i]);
            assert_true(r[k].accel[i] == s[k].accel[i]);
            assert_true(r[k].mag[i] == s[k].mag[i]);
        }
        assert_memory_equal(&r[k].q, &s[k].q, sizeof(s[k].q));
    }
    fclose(f);
    free(r);
    free(s);
}

static void test_invalid_configurations_are_refused(void **state)
{
    (void)state;
    qahrs_sim_config_t c;
    qahrs_sim_sample_t buf[4];
    qahrs_sim_default_config(&c, QAHRS_SIM_STATIC, 0.0, 1.0);
    assert_int_equal(qahrs_sim_count(&c), 0);
    assert_int_equal(qahrs_sim_generate(&c, buf, 4), -1);
    qahrs_sim_default_config(&c, QAHRS_SIM_CONST_RATE, 100.0, 1.0);
    c.axis[2] = 0;
    assert_int_equal(qahrs_sim_generate(&c, buf, 4), -1);
    qahrs_sim_default_config(&c, QAHRS_SIM_STATIC, 100.0, -1.0);
    assert_int_equal(qahrs_sim_generate(&c, buf, 4), -1);
    qahrs_sim_default_config(&c, QAHRS_SIM_STATIC, 100.0, 1.0);
    c.scenario = QAHRS_SIM_SCENARIO_COUNT;
    assert_int_equal(qahrs_sim_generate(&c, buf, 4), -1);
    qahrs_sim_default_config(&c, QAHRS_SIM_STATIC, 100.0, 1.0);
    c.q0.w = c.q0.x = c.q0.y = c.q0.z = 0;
    assert_int_equal(qahrs_sim_generate(&c, buf, 4), -1);
    assert_int_equal(qahrs_sim_generate(NULL, buf, 4), -1);
    /* count = floor(duration * rate) + 1, robust to round-off */
    qahrs_sim_default_config(&c, QAHRS_SIM_STATIC, 952.0, 0.1);
    assert_int_equal(qahrs_sim_count(&c), 96);
    qahrs_sim_default_config(&c, QAHRS_SIM_STATIC, 59.5, 2.0);
    assert_int_equal(qahrs_sim_count(&c), 120);
    /* names */
    assert_int_equal(qahrs_sim_scenario_from_name("steps-90"), QAHRS_SIM_STEPS_90);
    assert_int_equal(qahrs_sim_scenario_from_name("HAND_ROTATION"), QAHRS_SIM_HAND_ROTATION);
    assert_int_equal(qahrs_sim_scenario_from_name("wobble"), -1);
    assert_string_equal(qahrs_sim_scenario_name(QAHRS_SIM_VIGOROUS), "vigorous");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_gyro_true_integrates_exactly_to_q_in_every_scenario),
        cmocka_unit_test(test_accel_and_mag_truth_are_earth_vectors_seen_through_q),
        cmocka_unit_test(test_sensor_errors_follow_the_configured_model),
        cmocka_unit_test(test_output_is_determined_by_the_seed),
        cmocka_unit_test(test_static_and_const_rate_are_exact),
        cmocka_unit_test(test_slow_rotation_and_vigorous_rates),
        cmocka_unit_test(test_steps_90_rests_are_still_and_turns_are_90_deg),
        cmocka_unit_test(test_multi_axis_and_hand_rotation_bounds_and_coverage),
        cmocka_unit_test(test_csv_round_trip_is_exact),
        cmocka_unit_test(test_invalid_configurations_are_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
