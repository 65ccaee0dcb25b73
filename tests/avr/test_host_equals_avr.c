/* Host == AVR, bit for bit: the fixed Madgwick filter (IMU and MARG) built for the AVR at the
 * shipping -O2 (with the assembly kernels) runs in simavr on the same Q16.16 inputs and settings as
 * the host build of the same sources; every output quaternion (and its Euler angles from
 * qahrs_quat_to_euler_deg) must be identical.
 * Inputs: the first 30 s of a BROAD trial and 20 s of a disturbed one (real IMU data, 285.714 Hz,
 * gyro rad/s, accel m/s^2, mag uT; skipped with a message when QAHRS_BROAD_DIR is absent) and
 * simulated trajectories (qahrs_sim: vigorous, multi-axis, constant rate, 952 Hz slow rotation). */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "../common/qahrs_test_broad.h"

#include "qahrs/qahrs_euler.h"
#include "qahrs/qahrs_madgwick.h"
#include "qahrs_avrsim.h"
#include "qahrs_sim.h"

#define RB 16

static const char *elf_path;

typedef struct {
    qahrs_vec3_t *g, *a, *m;
    size_t n;
    double rate_hz;
} series_t;

static fix16_t q16(double v)
{
    double r = floor(v * 65536.0 + 0.5);
    return (fix16_t)(r > 2147483647.0 ? 2147483647.0 : r < -2147483648.0 ? -2147483648.0 : r);
}

static void series_free(series_t *s)
{
    free(s->g);
    free(s->a);
    free(s->m);
    memset(s, 0, sizeof *s);
}

static int series_alloc(series_t *s, size_t n)
{
    s->g = calloc(n, sizeof *s->g);
    s->a = calloc(n, sizeof *s->a);
    s->m = calloc(n, sizeof *s->m);
    s->n = 0;
    return s->g && s->a && s->m ? 0 : -1;
}

/* Up to `seconds` of a BROAD trial (gzip CSV), columns by header name. */
static int load_broad(const char *path, double seconds, series_t *s)
{
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "gzip -dc '%s'", path);
    FILE *f = popen(cmd, "r");
    if (!f) {
        return -1;
    }
    char line[4096];
    int col[9];
    static const char *names[9] = {"gx", "gy", "gz", "ax", "ay", "az", "mx", "my", "mz"};
    if (!fgets(line, sizeof line, f)) {
        pclose(f);
        return -1;
    }
    for (int k = 0; k < 9; k++) {
        col[k] = -1;
        int c = 0;
        char tmp[4096];
        snprintf(tmp, sizeof tmp, "%s", line);
        for (char *tok = strtok(tmp, ",\r\n"); tok; tok = strtok(NULL, ",\r\n"), c++) {
            if (strcmp(tok, names[k]) == 0) {
                col[k] = c;
            }
        }
        if (col[k] < 0) {
            pclose(f);
            return -1;
        }
    }
    s->rate_hz = 285.714;
    size_t want = (size_t)(seconds * s->rate_hz);
    if (series_alloc(s, want) != 0) {
        pclose(f);
        return -1;
    }
    while (s->n < want && fgets(line, sizeof line, f)) {
        double v[64];
        int c = 0;
        for (char *tok = strtok(line, ",\r\n"); tok && c < 64; tok = strtok(NULL, ",\r\n")) {
            v[c++] = strtod(tok, NULL);
        }
        fix16_t *dst[9] = {&s->g[s->n].x, &s->g[s->n].y, &s->g[s->n].z,
                           &s->a[s->n].x, &s->a[s->n].y, &s->a[s->n].z,
                           &s->m[s->n].x, &s->m[s->n].y, &s->m[s->n].z};
        for (int k = 0; k < 9; k++) {
            *dst[k] = col[k] < c ? q16(v[col[k]]) : 0;
        }
        s->n++;
    }
    pclose(f);
    return s->n == want ? 0 : -1;
}

static int load_sim(qahrs_sim_scenario_t sc, double rate, double seconds, series_t *s)
{
    qahrs_sim_config_t c;
    qahrs_sim_default_config(&c, sc, rate, seconds);
    c.noise = 1;
    c.seed = 7 + (uint32_t)sc;
    c.gyro_bias_dps[0] = 0.5;
    c.hard_iron_gauss[1] = 0.05;
    if (sc == QAHRS_SIM_CONST_RATE) {
        c.axis[0] = 0.3;
        c.axis[1] = -0.5;
        c.axis[2] = 0.8;
        c.rate_dps = 200;
    }
    size_t n = qahrs_sim_count(&c);
    qahrs_sim_sample_t *x = calloc(n, sizeof *x);
    if (!x || qahrs_sim_generate(&c, x, n) != (long)n || series_alloc(s, n) != 0) {
        free(x);
        return -1;
    }
    for (size_t i = 0; i < n; i++) {
        s->g[i] = (qahrs_vec3_t){q16(x[i].gyro[0]), q16(x[i].gyro[1]), q16(x[i].gyro[2])};
        s->a[i] = (qahrs_vec3_t){q16(x[i].accel[0]), q16(x[i].accel[1]), q16(x[i].accel[2])};
        s->m[i] = (qahrs_vec3_t){q16(x[i].mag[0]), q16(x[i].mag[1]), q16(x[i].mag[2])};
    }
    s->n = n;
    s->rate_hz = rate;
    free(x);
    return 0;
}

/* Runs `s` through host and AVR filters (marg: 1 MARG, 0 IMU); returns the mismatch count. */
static long compare(const char *label, const series_t *s, int marg, fix16_t beta)
{
    qahrs_avrsim_t *sim = qahrs_avrsim_open(elf_path, NULL, 0);
    assert_non_null(sim);
    assert_int_equal(qahrs_avrsim_expect(sim, 1000000, 1), 0);
    qahrs_madgwick_settings_t st = {beta, q16(s->rate_hz)};
    qahrs_madgwick_t host;
    int hrc = qahrs_madgwick_init(&host, &st);
    uint8_t cmd = 1, n = 0;
    qahrs_avrsim_write_sym(sim, "g_beta", 0, &st.beta, 4);
    qahrs_avrsim_write_sym(sim, "g_rate", 0, &st.sample_rate_hz, 4);
    qahrs_avrsim_write_sym(sim, "g_cmd", 0, &cmd, 1);
    assert_int_equal(qahrs_avrsim_expect(sim, 1000000, 1), 0);
    int8_t arc = 0;
    qahrs_avrsim_read_sym(sim, "g_rc", 0, &arc, 1);
    assert_int_equal(hrc, 0);
    assert_int_equal(arc, hrc);
    qahrs_avrsim_stats_reset(sim);
    long mism = 0;
    cmd = marg ? 3 : 2;
    for (size_t i0 = 0; i0 < s->n; i0 += RB) {
        n = (uint8_t)(s->n - i0 < RB ? s->n - i0 : RB);
        qahrs_avrsim_write_sym(sim, "g_g", 0, &s->g[i0], n * sizeof(qahrs_vec3_t));
        qahrs_avrsim_write_sym(sim, "g_a", 0, &s->a[i0], n * sizeof(qahrs_vec3_t));
        qahrs_avrsim_write_sym(sim, "g_m", 0, &s->m[i0], n * sizeof(qahrs_vec3_t));
        qahrs_avrsim_write_sym(sim, "g_n", 0, &n, 1);
        qahrs_avrsim_write_sym(sim, "g_cmd", 0, &cmd, 1);
        assert_int_equal(qahrs_avrsim_expect(sim, 100000000, 1), 0);
        qahrs_quat_t q[RB];
        qahrs_euler_t eu[RB];
        assert_int_equal(qahrs_avrsim_read_sym(sim, "g_q", 0, q, n * sizeof(qahrs_quat_t)), 0);
        assert_int_equal(qahrs_avrsim_read_sym(sim, "g_e", 0, eu, n * sizeof(qahrs_euler_t)), 0);
        for (uint8_t k = 0; k < n; k++) {
            size_t i = i0 + k;
            if (marg) {
                qahrs_madgwick_update_marg(&host, &s->g[i], &s->a[i], &s->m[i]);
            } else {
                qahrs_madgwick_update_imu(&host, &s->g[i], &s->a[i]);
            }
            const qahrs_quat_t *h = qahrs_madgwick_quat(&host);
            qahrs_euler_t he;
            qahrs_quat_to_euler_deg(h, &he);
            if (memcmp(&he, &eu[k], sizeof he) != 0) {
                if (mism < 3) {
                    printf("  MISMATCH %s sample %zu: Euler host [%d %d %d] avr [%d %d %d]\n", label,
                           i, (int)he.roll, (int)he.pitch, (int)he.yaw, (int)eu[k].roll,
                           (int)eu[k].pitch, (int)eu[k].yaw);
                }
                mism++;
            }
            if (memcmp(h, &q[k], sizeof *h) != 0) {
                if (mism < 3) {
                    printf("  MISMATCH %s sample %zu: host [%d %d %d %d] avr [%d %d %d %d]\n",
                           label, i, (int)h->w, (int)h->x, (int)h->y, (int)h->z, (int)q[k].w,
                           (int)q[k].x, (int)q[k].y, (int)q[k].z);
                }
                mism++;
            }
        }
    }
    qahrs_avrsim_stats_t stt;
    qahrs_avrsim_stats(sim, &stt);
    const qahrs_quat_t *h = qahrs_madgwick_quat(&host);
    printf("%-44s %-4s %6zu samples: %ld differ (q and Euler); final q [%.6f %.6f %.6f %.6f]; AVR cycles "
           "min %llu mean %.0f max %llu\n",
           label, marg ? "MARG" : "IMU", s->n, mism, h->w / 1073741824.0, h->x / 1073741824.0,
           h->y / 1073741824.0, h->z / 1073741824.0, (unsigned long long)stt.min,
           stt.count ? (double)stt.sum / stt.count : 0.0, (unsigned long long)stt.max);
    assert_int_equal(stt.count, s->n);
    qahrs_avrsim_close(sim);
    return mism;
}

static int name_cmp(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static void test_broad_trials_bit_identical(void **state)
{
    (void)state;
    const char *dir = getenv("QAHRS_BROAD_DIR");
    DIR *d = dir && *dir ? opendir(dir) : NULL;
    if (!d) {
        QAHRS_TEST_BROAD_ABSENT("QAHRS_BROAD_DIR='%s' is not a directory; the simulated "
                                "trajectories still run",
                                dir ? dir : "");
    }
    char *names[64];
    int nn = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL && nn < 64) {
        size_t L = strlen(e->d_name);
        if (L > 7 && strcmp(e->d_name + L - 7, ".csv.gz") == 0) {
            names[nn++] = strdup(e->d_name);
        }
    }
    closedir(d);
    if (nn == 0) {
        QAHRS_TEST_BROAD_ABSENT("no *.csv.gz in %s; the simulated trajectories still run", dir);
    }
    qsort(names, (size_t)nn, sizeof names[0], name_cmp);
    /* the first trial (30 s) and the first disturbed one (20 s) */
    int pick[2] = {0, -1};
    for (int i = 0; i < nn; i++) {
        if (strstr(names[i], "_disturbed_") && pick[1] < 0) {
            pick[1] = i;
        }
    }
    long mism = 0;
    for (int p = 0; p < 2; p++) {
        if (pick[p] < 0) {
            continue;
        }
        char path[1024];
        snprintf(path, sizeof path, "%s/%s", dir, names[pick[p]]);
        series_t s = {0};
        assert_int_equal(load_broad(path, p == 0 ? 30.0 : 20.0, &s), 0);
        char label[80];
        snprintf(label, sizeof label, "BROAD %.36s", names[pick[p]]);
        mism += compare(label, &s, 1, q16(0.12));
        mism += compare(label, &s, 0, q16(0.12));
        series_free(&s);
    }
    for (int i = 0; i < nn; i++) {
        free(names[i]);
    }
    assert_int_equal(mism, 0);
}

static void test_simulated_trajectories_bit_identical(void **state)
{
    (void)state;
    static const struct {
        qahrs_sim_scenario_t sc;
        double rate, seconds;
        const char *name;
    } cases[] = {
        {QAHRS_SIM_VIGOROUS, 119.0, 10.0, "sim vigorous 119 Hz"},
        {QAHRS_SIM_MULTI_AXIS, 119.0, 10.0, "sim multi-axis 119 Hz"},
        {QAHRS_SIM_CONST_RATE, 238.0, 5.0, "sim constant 200 dps 238 Hz"},
        {QAHRS_SIM_SLOW_ROTATION, 952.0, 3.0, "sim slow rotation 952 Hz"},
        {QAHRS_SIM_STEPS_90, 59.5, 10.0, "sim 90-degree steps 59.5 Hz"},
    };
    long mism = 0;
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        series_t s = {0};
        assert_int_equal(load_sim(cases[c].sc, cases[c].rate, cases[c].seconds, &s), 0);
        mism += compare(cases[c].name, &s, 1, q16(0.1));
        mism += compare(cases[c].name, &s, 0, q16(0.1));
        series_free(&s);
    }
    assert_int_equal(mism, 0);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: %s replay_fw.elf\n", argv[0]);
        return 2;
    }
    elf_path = argv[1];
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_broad_trials_bit_identical),
        cmocka_unit_test(test_simulated_trajectories_bit_identical),
    };
    return qahrs_test_broad_exit(cmocka_run_group_tests(tests, NULL, NULL));
}
