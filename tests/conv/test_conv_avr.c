/*
 * The conversion modules on the target (simavr, shipping optimisation level): every result must
 * be bit-identical to the host build of the same code (host tests cannot see AVR miscompiles),
 * and the exact cycle counts (min/mean/max over realistic and worst-case inputs) are printed.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>
#include <cmocka.h>

#include "qahrs_avrsim.h"
#include "qahrs/qahrs_error.h"
#include "qahrs/qahrs_euler.h"
#include "qahrs/qahrs_units.h"
#include "qahrs/qahrs_magmodel.h"
#include "qahrs/qahrs_bias.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static const char *elf_path;
static qahrs_avrsim_t *sim;

static uint64_t rng_s = 0x2545F4914F6CDD1Dull;
static double urand(void)
{
    rng_s ^= rng_s << 13;
    rng_s ^= rng_s >> 7;
    rng_s ^= rng_s << 17;
    return (double)(rng_s >> 11) / 9007199254740992.0;
}

static int setup(void **state)
{
    (void)state;
    sim = qahrs_avrsim_open(elf_path, NULL, 0);
    if (!sim) {
        return -1;
    }
    qahrs_avrsim_paint_stack(sim, 1);
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    qahrs_avrsim_close(sim);
    return 0;
}

/* The firmware is parked at COMMAND(1) between calls; call() writes and resumes once. */
static int ready;
static void request(uint8_t op, uint8_t fs, const int32_t *in, size_t nin, int32_t *out,
                    size_t nout)
{
    int32_t buf[12] = {0};
    memcpy(buf, in, nin * sizeof *in);
    if (!ready) {
        assert_int_equal(qahrs_avrsim_expect(sim, 10000000, 1), 0);
        ready = 1;
    }
    assert_int_equal(qahrs_avrsim_write_sym(sim, "g_op", 0, &op, 1), 0);
    assert_int_equal(qahrs_avrsim_write_sym(sim, "g_fs", 0, &fs, 1), 0);
    assert_int_equal(qahrs_avrsim_write_sym(sim, "g_in", 0, buf, sizeof buf), 0);
    assert_int_equal(qahrs_avrsim_expect(sim, 10000000, 1), 0);
    assert_int_equal(qahrs_avrsim_read_sym(sim, "g_out", 0, buf, sizeof buf), 0);
    memcpy(out, buf, nout * sizeof *out);
}

static void print_stats(const char *what)
{
    qahrs_avrsim_stats_t st;
    qahrs_avrsim_stats(sim, &st);
    printf("%-28s n=%-6llu cycles min %6llu  mean %8.1f  max %6llu  stack %u B\n", what,
           (unsigned long long)st.count, (unsigned long long)st.min,
           st.count ? (double)st.sum / (double)st.count : 0.0, (unsigned long long)st.max,
           st.stack_max);
}

static int32_t q30(double v)
{
    return (int32_t)llround(v * 1073741824.0);
}

static qahrs_quat_t quat_from_euler(double r, double p, double y)
{
    double cr = cos(r / 2), sr = sin(r / 2), cp = cos(p / 2), sp = sin(p / 2);
    double cy = cos(y / 2), sy = sin(y / 2);
    qahrs_quat_t q = {q30(cy * cp * cr + sy * sp * sr), q30(cy * cp * sr - sy * sp * cr),
                      q30(cy * sp * cr + sy * cp * sr), q30(sy * cp * cr - cy * sp * sr)};
    return q;
}

/* Inputs: random orientations, the approach to gimbal lock, exact lock, axes. */
static qahrs_quat_t euler_input(int i)
{
    if (i < 2000) {
        return quat_from_euler((urand() * 2 - 1) * M_PI, (urand() * 2 - 1) * M_PI / 2,
                               (urand() * 2 - 1) * M_PI);
    }
    if (i < 3200) { /* within 1e-7 .. 1 deg of the lock */
        double off = pow(10.0, -7.0 + 7.0 * urand()) * M_PI / 180.0;
        double p = (i & 1 ? 1 : -1) * (M_PI / 2 - off);
        return quat_from_euler(urand() * 6 - 3, p, urand() * 6 - 3);
    }
    if (i < 3300) {
        return quat_from_euler(urand() * 6 - 3, (i & 1 ? 1 : -1) * M_PI / 2, urand() * 6 - 3);
    }
    if (i < 3600) { /* not quite unit (norm 0.7 .. 1.35), as between filter normalisations */
        qahrs_quat_t q = quat_from_euler((urand() * 2 - 1) * M_PI, (urand() * 2 - 1) * M_PI / 2,
                                         (urand() * 2 - 1) * M_PI);
        double s = 0.7 + 0.65 * urand();
        q.w = (int32_t)(q.w * s), q.x = (int32_t)(q.x * s), q.y = (int32_t)(q.y * s),
        q.z = (int32_t)(q.z * s);
        return q;
    }
    if (i < 3920) {
        return quat_from_euler((i % 8) * M_PI / 4 - M_PI, ((i / 8) % 5 - 2) * M_PI / 4,
                               ((i / 40) % 8) * M_PI / 4 - M_PI);
    }
    { /* worst-case search: the short pair's leading bit at every position 1..30 (every count of
       * byte and bit normalisation steps), both lock signs, several roll/yaw */
        int j = i - 3920, bits = 1 + j % 30, sgn = (j / 30) & 1 ? 1 : -1;
        double len = 1.3 * ldexp(1.0, bits - 30); /* |short pair| ~ sqrt(2) sin(off / 2) */
        double off = 2.0 * asin(len / sqrt(2.0));
        return quat_from_euler(0.3 + 0.7 * (j / 60), sgn * (M_PI / 2 - off),
                               -1.1 + 0.45 * (j / 60));
    }
}
#define EULER_N (3920 + 480)

static void test_euler_on_target_bit_exact_and_cycles(void **state)
{
    (void)state;
    static const char *names[3] = {"quat_to_euler (rad)", "quat_to_euler_deg", "quat_to_matrix"};
    static const int cut[6] = {0, 2000, 3300, 3600, 3920, EULER_N};
    static const char *part[5] = {"random", "near/at lock", "non-unit", "axes/octants",
                                  "short pair at every bit length"};
    for (uint8_t op = 1; op <= 3; op++) {
        rng_s = 0x2545F4914F6CDD1Dull;
        qahrs_avrsim_stats_reset(sim);
        uint64_t pmax[5] = {0, 0, 0, 0, 0};
        for (int i = 0; i < EULER_N; i++) {
            qahrs_quat_t q = euler_input(i);
            int32_t in[4] = {q.w, q.x, q.y, q.z}, out[9], want[9];
            request(op, 0, in, 4, out, op == 3 ? 9 : 3);
            if (op == 3) {
                qahrs_quat_to_matrix(&q, want);
                for (int j = 0; j < 9; j++)
                    assert_int_equal(out[j], want[j]);
            } else {
                qahrs_euler_t e;
                if (op == 1)
                    qahrs_quat_to_euler(&q, &e);
                else
                    qahrs_quat_to_euler_deg(&q, &e);
                assert_int_equal(out[0], e.roll);
                assert_int_equal(out[1], e.pitch);
                assert_int_equal(out[2], e.yaw);
            }
            qahrs_avrsim_stats_t st;
            qahrs_avrsim_stats(sim, &st);
            for (int k = 0; k < 5; k++) {
                if (i >= cut[k] && i < cut[k + 1] && st.last > pmax[k])
                    pmax[k] = st.last;
            }
        }
        print_stats(names[op - 1]);
        printf("    max by input class:");
        for (int k = 0; k < 5; k++)
            printf(" %s %llu%s", part[k], (unsigned long long)pmax[k], k < 4 ? "," : "\n");
        if (op <= 2) {
            /* the project's Euler target (bench/budgets.txt: quat_to_euler 2500), here over the
             * adversarial inputs too, for both output units */
            qahrs_avrsim_stats_t st;
            qahrs_avrsim_stats(sim, &st);
            assert_true(st.max <= 2500);
        }
    }
}

static void test_units_on_target_bit_exact_and_cycles(void **state)
{
    (void)state;
    static const char *names[3] = {"units_gyro", "units_accel", "units_mag"};
    static const uint8_t nfs[3] = {3, 4, 4};
    for (uint8_t op = 4; op <= 6; op++) {
        qahrs_avrsim_stats_reset(sim);
        for (uint8_t fs = 0; fs < nfs[op - 4]; fs++) {
            for (int i = 0; i < 100; i++) {
                int16_t r[3];
                for (int j = 0; j < 3; j++) {
                    r[j] = (int16_t)(i < 4 ? (j + i) % 3 == 0 ? -32768 : 32767
                                           : urand() * 65536 - 32768);
                }
                int32_t in[3] = {r[0], r[1], r[2]}, out[4];
                qahrs_vec3_t v;
                int rc;
                request(op, fs, in, 3, out, 4);
                if (op == 4)
                    rc = qahrs_units_gyro((qahrs_gyro_fs_t)fs, r, &v);
                else if (op == 5)
                    rc = qahrs_units_accel((qahrs_accel_fs_t)fs, r, &v);
                else
                    rc = qahrs_units_mag((qahrs_mag_fs_t)fs, r, &v);
                assert_int_equal(out[3], rc);
                assert_int_equal(out[0], v.x);
                assert_int_equal(out[1], v.y);
                assert_int_equal(out[2], v.z);
            }
        }
        print_stats(names[op - 4]);
    }
}

static int32_t f16(double v)
{
    return (int32_t)llround(v * 65536.0);
}

static void test_magmodel_on_target_bit_exact_and_cycles(void **state)
{
    (void)state;
    qahrs_avrsim_stats_reset(sim);
    for (int m = 0; m < 6; m++) {
        double scale = m == 0 ? 0.02 : m == 1 ? 3.0 : 0.6 + urand();
        int32_t in[12], out[4];
        for (int i = 0; i < 9; i++)
            in[i] = f16(scale * ((i % 4 == 0) + 0.3 * (urand() - 0.5)));
        for (int j = 0; j < 3; j++)
            in[9 + j] = f16(urand() - 0.5);
        qahrs_magmodel_t mm;
        qahrs_vec3_t b = {in[9], in[10], in[11]};
        int rc = qahrs_magmodel_from_magcal(&mm, in, &b);
        request(7, 0, in, 12, out, 1);
        assert_int_equal(out[0], rc);
        for (int k = 0; k < 100; k++) {
            int32_t u[3];
            for (int j = 0; j < 3; j++) {
                u[j] = k < 3 ? (j == k ? 2047 * 65536 : -2047 * 65536) : f16((urand() - 0.5) * 8.0);
            }
            qahrs_vec3_t uv = {u[0], u[1], u[2]}, mv;
            int r2 = qahrs_magmodel_apply(&mm, &uv, &mv);
            request(8, 0, u, 3, out, 4);
            assert_int_equal(out[3], r2);
            assert_int_equal(out[0], mv.x);
            assert_int_equal(out[1], mv.y);
            assert_int_equal(out[2], mv.z);
        }
    }
    print_stats("magmodel_apply");
}

/* The per-sample fast paths: qahrs_units_apply for every full scale of the three sensors and
 * qahrs_magmodel_apply_raw for several models at every magnetometer full scale, bit-exact with
 * the host (including the constants the builders compute on the target). */
static int16_t raw_input(int i, int j, int range)
{
    if (i < 8) { /* every sign pattern of full scale */
        return (int16_t)((i >> j) & 1 ? 32767 : -32768);
    }
    double v = (urand() * 2.0 - 1.0) * range;
    return (int16_t)(v > 32767 ? 32767 : v < -32768 ? -32768 : v);
}

static void test_fast_units_on_target_bit_exact_and_cycles(void **state)
{
    (void)state;
    static const char *names[3] = {"units_apply gyro", "units_apply accel", "units_apply mag"};
    long kernel_vectors = 0;
    static const uint8_t nfs[3] = {3, 4, 4};
    for (int sensor = 0; sensor < 3; sensor++) {
        qahrs_avrsim_stats_reset(sim);
        for (uint8_t fs = 0; fs < nfs[sensor]; fs++) {
            qahrs_units_scale_t sc;
            int rc = sensor == 0   ? qahrs_units_scale_gyro((qahrs_gyro_fs_t)fs, &sc)
                     : sensor == 1 ? qahrs_units_scale_accel((qahrs_accel_fs_t)fs, &sc)
                                   : qahrs_units_scale_mag((qahrs_mag_fs_t)fs, &sc);
            assert_int_equal(rc, QAHRS_OK);
            /* the AVR kernel against the C reference on the target: 11 full scales x 11000 */
            for (int part = 0; part < 4; part++) { /* 4 x 2750: within the cycle limit */
                int32_t pin[3] = {
                    2750, (int32_t)(0x85EBCA6Bu * (uint32_t)(16 * sensor + 4 * fs + part + 1)),
                    sensor};
                int32_t pout[4];
                request(16, fs, pin, 3, pout, 4);
                if (pout[0] != 0)
                    printf("kernel mismatch: sensor %d fs %u raw %d %d %d (%d of 2750)\n", sensor,
                           fs, pout[1], pout[2], pout[3], pout[0]);
                assert_int_equal(pout[0], 0);
                kernel_vectors += 2750;
            }
            for (int i = 0; i < 300; i++) {
                int16_t r[3];
                for (int j = 0; j < 3; j++)
                    r[j] = raw_input(i, j, i % 3 == 0 ? 64 : 32768);
                int32_t in[4] = {r[0], r[1], r[2], sensor}, out[8];
                qahrs_vec3_t v;
                request(12, fs, in, 4, out, 8);
                qahrs_units_apply(&sc, r, &v);
                assert_int_equal(out[3], QAHRS_OK);
                assert_int_equal(out[4], sc.m);
                assert_int_equal(out[5], sc.half);
                assert_int_equal(out[6], sc.s);
                assert_int_equal(out[7], sc.f);
                assert_int_equal(out[0], v.x);
                assert_int_equal(out[1], v.y);
                assert_int_equal(out[2], v.z);
            }
        }
        print_stats(names[sensor]);
    }
    printf("units_apply AVR kernel == C reference on target: %ld vectors\n", kernel_vectors);
    /* an invalid full scale is an error on the target too */
    int32_t in[4] = {1, 2, 3, 0}, out[4];
    request(12, 3, in, 4, out, 4);
    assert_int_equal(out[3], QAHRS_ERR_INVAL);
}

static void test_raw_magmodel_on_target_bit_exact_and_cycles(void **state)
{
    (void)state;
    long kernel_vectors = 0;
    qahrs_avrsim_stats_reset(sim);
    for (int m = 0; m < 8; m++) {
        double scale = m == 0 ? 0.3 : m == 1 ? 3.5 : 0.6 + urand();
        int32_t in[12], out[12];
        for (int i = 0; i < 9; i++)
            in[i] = f16(scale * ((i % 4 == 0) + 0.4 * (urand() - 0.5)));
        for (int j = 0; j < 3; j++)
            in[9 + j] = f16(urand() * 2.0 - 1.0);
        qahrs_magmodel_t mm;
        qahrs_vec3_t b = {in[9], in[10], in[11]};
        int rc = qahrs_magmodel_from_magcal(&mm, in, &b);
        request(7, 0, in, 12, out, 1);
        assert_int_equal(out[0], rc);
        for (uint8_t fs = 0; fs < 4; fs++) {
            qahrs_magmodel_raw_t mr;
            int rc2 = qahrs_magmodel_raw_from_model(&mm, (qahrs_mag_fs_t)fs, &mr);
            request(13, fs, in, 0, out, 12);
            assert_int_equal(out[0], rc2);
            if (rc2 != QAHRS_OK)
                continue;
            assert_int_equal(out[1], mr.s);
            assert_memory_equal(&out[2], mr.c, sizeof mr.c);
            assert_memory_equal(&out[5], mr.r, sizeof mr.r); /* both little endian */
            /* the AVR kernel against the C reference on the target itself: 4000 vectors per
             * model and full scale (8 x 4 x 4000 = 128k), extremes and small values included */
            int32_t pin[2] = {4000, (int32_t)(0x9E3779B9u * (uint32_t)(m * 4 + fs + 1))};
            request(15, 0, pin, 2, out, 4);
            if (out[0] != 0)
                printf("kernel mismatch: model %d fs %u raw %d %d %d (%d of 4000)\n", m, fs, out[1],
                       out[2], out[3], out[0]);
            assert_int_equal(out[0], 0);
            kernel_vectors += 4000;
            for (int k = 0; k < 150; k++) {
                int16_t r[3];
                for (int j = 0; j < 3; j++)
                    r[j] = raw_input(k, j, k % 2 ? 5000 : 32768);
                int32_t u[3] = {r[0], r[1], r[2]};
                qahrs_vec3_t mv;
                qahrs_magmodel_apply_raw(&mr, r, &mv);
                request(14, 0, u, 3, out, 3);
                assert_int_equal(out[0], mv.x);
                assert_int_equal(out[1], mv.y);
                assert_int_equal(out[2], mv.z);
            }
        }
    }
    print_stats("magmodel_apply_raw");
    printf("magmodel_apply_raw AVR kernel == C reference on target: %ld vectors\n", kernel_vectors);
}

static void test_bias_on_target_bit_exact_and_cycles(void **state)
{
    (void)state;
    for (int variant = 0; variant < 2; variant++) {
        qahrs_bias_acc_t acc;
        int32_t out[12], none[1] = {0};
        qahrs_bias_reset(&acc);
        request(9, 0, none, 1, out, 1);
        qahrs_avrsim_stats_reset(sim);
        for (int i = 0; i < 600; i++) {
            int16_t r[3];
            for (int j = 0; j < 3; j++) {
                r[j] = (int16_t)(i < 4 ? ((i + j) & 1 ? 32767 : -32768)
                                       : (j == 2 && variant ? 16393 : 0) + urand() * 40 - 20);
            }
            int32_t in[3] = {r[0], r[1], r[2]};
            assert_int_equal(qahrs_bias_add(&acc, r), QAHRS_OK);
            request(10, 0, in, 3, out, 1);
            assert_int_equal(out[0], QAHRS_OK);
        }
        print_stats(variant ? "bias_add (accel data)" : "bias_add (gyro data)");
        qahrs_avrsim_stats_reset(sim);
        qahrs_bias_t b;
        int32_t lim[2] = {5 * 65536, qahrs_units_accel_one_g_counts(QAHRS_ACCEL_FS_2G)};
        int rc = variant ? qahrs_bias_accel_finish(&acc, lim[0], lim[1], &b)
                         : qahrs_bias_finish(&acc, lim[0], &b);
        request(11, (uint8_t)variant, lim, 2, out, 12);
        assert_int_equal(out[0], rc);
        assert_int_equal(out[1], b.mean.x);
        assert_int_equal(out[2], b.mean.y);
        assert_int_equal(out[3], b.mean.z);
        assert_int_equal(out[4], b.std.x);
        assert_int_equal(out[5], b.std.y);
        assert_int_equal(out[6], b.std.z);
        assert_int_equal(out[7], b.range[0]);
        assert_int_equal(out[9], b.range[2]);
        assert_int_equal(out[10], b.n);
        assert_int_equal(out[11], b.up_axis);
        print_stats(variant ? "bias_accel_finish (once)" : "bias_finish (once)");
    }
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: %s fw_conv.elf\n", argv[0]);
        return 2;
    }
    elf_path = argv[1];
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_euler_on_target_bit_exact_and_cycles),
        cmocka_unit_test(test_units_on_target_bit_exact_and_cycles),
        cmocka_unit_test(test_magmodel_on_target_bit_exact_and_cycles),
        cmocka_unit_test(test_fast_units_on_target_bit_exact_and_cycles),
        cmocka_unit_test(test_raw_magmodel_on_target_bit_exact_and_cycles),
        cmocka_unit_test(test_bias_on_target_bit_exact_and_cycles),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
