/**
 * @file thf_digest.c
 * @brief Bit-identity evidence for refactorings of qahrs_thf.c (host tool, not a ctest).
 *
 * Runs the fixed-point filter over many input sequences and settings and prints, per run, the
 * number of updates and a 64-bit FNV-1a digest of the WHOLE filter state (every byte of
 * qahrs_thf_t, member by member) after init and after every update. Two builds of qahrs_thf.c leave identical
 * states on every sample iff their outputs agree line for line (up to a 2^-64 collision).
 * Runs: the nine BROAD trials at 285.7 Hz (both reference modes), at ~119 and ~59.5 Hz; 6-axis;
 * rejection / rest bias / heading off; the field in counts (x 1000) and scaled down (x 1/64); the
 * accelerometer in counts (4096 per g, a power of two) and m/s^2; random and saturating inputs;
 * and an init sweep over rates and time constants (the gains). Build it at -O2 and -Os (the
 * size build takes the __OPTIMIZE_SIZE__ forms) and diff the outputs with a baseline's; ctest
 * test_thf_digest_os diffs this tool's output with that of the same tool linked with qahrs_thf.c
 * compiled at -Os (thf_digest_os).
 * Usage: thf_digest [BROAD dir]   (default: $QAHRS_BROAD_DIR; without it, the BROAD runs are left
 * out)
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "qahrs/qahrs_thf.h"
#include "thf_broad.h"
#include "../common/qahrs_test_rng.h"

static uint64_t fnv(uint64_t h, const void *p, size_t n)
{
    const uint8_t *b = (const uint8_t *)p;
    for (size_t i = 0; i < n; i++) {
        h = (h ^ b[i]) * 0x100000001b3ULL;
    }
    return h;
}

#define FNV0 0xcbf29ce484222325ULL

/* the whole state, member by member in a fixed order (independent of the struct's layout) */
#define FNV_M(m) h = fnv(h, &f->m, sizeof f->m)
static uint64_t fnv_state(uint64_t h, const qahrs_thf_t *f)
{
    FNV_M(q);
    FNV_M(glp);
    FNV_M(alp);
    FNV_M(bsum);
    FNV_M(s1);
    FNV_M(s2);
    FNV_M(ref_h);
    FNV_M(ref_v);
    FNV_M(k_acc);
    FNV_M(k_mag);
    FNV_M(k_ref);
    FNV_M(half_dt);
    FNV_M(acc_r);
    FNV_M(bias);
    FNV_M(cand_h);
    FNV_M(cand_v);
    FNV_M(cur_h);
    FNV_M(cur_v);
    FNV_M(k_rest);
    FNV_M(k_cur);
    FNV_M(rest_count);
    FNV_M(reject_count);
    FNV_M(cand_count);
    FNV_M(und_n);
    FNV_M(und_count);
    FNV_M(block_shift);
    FNV_M(acc_shift);
    FNV_M(mag_shift);
    FNV_M(flags);
    return h;
}

static fix16_t fx(double v)
{
    double r = floor(v * 65536.0 + 0.5);
    return (fix16_t)(r > 2147483647.0 ? 2147483647.0 : (r < -2147483648.0 ? -2147483648.0 : r));
}

static long total_updates;

/* one BROAD run; acc_scale: multiplier of m/s^2 (accel_one_g = 9.80665 * acc_scale) */
static void run_trial(const char *label, const thf_trial_t *t, qahrs_thf_settings_t s,
                      double acc_scale, double mag_scale, int six_axis_every)
{
    qahrs_thf_t f;
    uint64_t h = FNV0;
    memset(&f, 0, sizeof f);
    s.sample_rate_hz = fx(t->rate_hz);
    s.accel_one_g = fx(9.80665 * acc_scale);
    if (qahrs_thf_init(&f, &s) != 0) {
        printf("%s: init failed\n", label);
        return;
    }
    h = fnv_state(h, &f);
    for (size_t i = 0; i < t->n; i++) {
        qahrs_vec3_t g = {fx(t->gyr[3 * i]), fx(t->gyr[3 * i + 1]), fx(t->gyr[3 * i + 2])};
        qahrs_vec3_t a = {fx(t->acc[3 * i] * acc_scale), fx(t->acc[3 * i + 1] * acc_scale),
                          fx(t->acc[3 * i + 2] * acc_scale)};
        qahrs_vec3_t m = {fx(t->mag[3 * i] * mag_scale), fx(t->mag[3 * i + 1] * mag_scale),
                          fx(t->mag[3 * i + 2] * mag_scale)};
        int six = six_axis_every < 0 || (six_axis_every > 0 && (i % (size_t)six_axis_every) == 1);
        qahrs_thf_update(&f, &g, &a, six ? NULL : &m);
        h = fnv_state(h, &f);
    }
    total_updates += (long)t->n;
    printf("%-48s n=%7zu state digest %016llx  q %d %d %d %d\n", label, t->n,
           (unsigned long long)h, (int)f.q.w, (int)f.q.x, (int)f.q.y, (int)f.q.z);
}

static uint32_t rng_state = 12345u;
static uint32_t rnd(void)
{
    return qahrs_test_xorshift32(&rng_state);
}

/* random, saturating and special inputs (zero accelerometer, zero field, huge values) */
static void run_random(int mode, uint8_t rej, uint8_t bias, double rate)
{
    qahrs_thf_settings_t s = qahrs_thf_default_settings;
    qahrs_thf_t f;
    uint64_t h = FNV0;
    const long n = 200000;
    memset(&f, 0, sizeof f);
    s.sample_rate_hz = fx(rate);
    s.mag_ref = (uint8_t)mode;
    s.mag_rejection = rej;
    s.rest_bias = bias;
    if (qahrs_thf_init(&f, &s) != 0) {
        printf("random: init failed\n");
        return;
    }
    for (long i = 0; i < n; i++) {
        qahrs_vec3_t g, a, m;
        uint32_t kind = (uint32_t)(i / 5000) % 6;
        int32_t *gv = &g.x, *av = &a.x, *mv = &m.x;
        double tt = (double)i / rate;
        for (int c = 0; c < 3; c++) {
            uint32_t r = rnd();
            switch (kind) {
            case 0: /* still with noise: rest, bias */
                gv[c] = (int32_t)(r % 401) - 200 + (c == 0 ? 1000 : 0);
                av[c] = (c == 2 ? 65536 : 0) + (int32_t)((r >> 10) % 201) - 100;
                mv[c] = fx(c == 0 ? 0.2 : (c == 2 ? -0.43 : 0.01)) + (int32_t)((r >> 20) % 65);
                break;
            case 1: /* smooth motion */
                gv[c] = fx(sin(tt * (1.0 + c)) * 2.0);
                av[c] = fx(c == 2 ? cos(tt) : 0.3 * sin(tt * (c + 2)));
                mv[c] = fx(c == 0 ? 0.2 * cos(tt) : (c == 1 ? 0.2 * sin(tt) : -0.43));
                break;
            case 2: /* random within the documented ranges: +-35 rad/s, +-16 g, field up to
                     * 1.5 times the first one's norm per component */
                gv[c] = (int32_t)(r % (70u << 16)) - (int32_t)(35u << 16);
                av[c] = (int32_t)(rnd() % (32u << 16)) - (int32_t)(16u << 16);
                mv[c] = (int32_t)(rnd() % 96000u) - 48000;
                break;
            case 3: /* beyond them: gyro +-60 rad/s, accelerometer +-24 g (saturated) */
                gv[c] = (int32_t)(r % (120u << 16)) - (int32_t)(60u << 16);
                av[c] = (int32_t)(rnd() % (48u << 16)) - (int32_t)(24u << 16);
                mv[c] = (int32_t)(rnd() % 40000u) - 20000;
                break;
            case 4: /* zero accelerometer / zero field now and then */
                gv[c] = (int32_t)(r % 60000) - 30000;
                av[c] = (i % 3 == 0) ? 0 : fx(c == 2 ? 1.0 : 0.01);
                mv[c] = (i % 5 == 0) ? 0 : fx(c == 0 ? 0.25 : -0.4);
                break;
            default: /* field disturbed (norm +30 %), then back */
                gv[c] = (int32_t)(r % 20000) - 10000;
                av[c] = fx(c == 2 ? 0.99 : 0.05);
                mv[c] = fx((c == 0 ? 0.2 : (c == 2 ? -0.43 : 0.0)) * ((i / 700) % 2 ? 1.3 : 1.0));
                break;
            }
        }
        qahrs_thf_update(&f, &g, &a, (i % 11 == 4) ? NULL : &m);
        h = fnv_state(h, &f);
    }
    total_updates += n;
    printf("random mode %d rej %u bias %u rate %-6g n=%7ld state digest %016llx\n", mode, rej,
           bias, rate, n, (unsigned long long)h);
}

/* init over rates (10 .. 1000 Hz, raw steps) and time constants: the gains and counts */
static void run_init_sweep(void)
{
    uint64_t h = FNV0;
    long n = 0, ok = 0;
    for (int32_t rate = 10 << 16; rate <= 1000 << 16; rate += 4099) {
        for (int k = 0; k < 8; k++) {
            qahrs_thf_settings_t s = qahrs_thf_default_settings;
            qahrs_thf_t f;
            int rc;
            uint32_t r = rnd();
            memset(&f, 0, sizeof f);
            s.sample_rate_hz = rate;
            s.tau_acc_s = (fix16_t)(k == 0 ? 0 : (int32_t)(r % (200u << 16)));
            s.tau_mag_s = (fix16_t)(k == 1 ? 0 : (int32_t)((r >> 3) % (60u << 16)));
            s.accel_one_g = (fix16_t)((rnd() % (32767u << 16)) + 1);
            s.mag_ref = (uint8_t)(k & 1);
            s.rest_bias = (uint8_t)((k >> 1) & 1);
            s.mag_rejection = (uint8_t)((k >> 2) & 1);
            if (k == 7) {
                s.tau_acc_s = (fix16_t)(rnd() % 8000u); /* near the 2-sample limit */
            }
            rc = qahrs_thf_init(&f, &s);
            h = fnv(h, &rc, sizeof rc);
            if (rc == 0) {
                h = fnv_state(h, &f);
                ok++;
            }
            n++;
        }
    }
    /* invalid settings */
    {
        static const int32_t rates[] = {0, (10 << 16) - 1, (1000 << 16) + 1, -1};
        for (size_t i = 0; i < sizeof rates / sizeof rates[0]; i++) {
            qahrs_thf_settings_t s = qahrs_thf_default_settings;
            qahrs_thf_t f;
            int rc;
            s.sample_rate_hz = rates[i];
            rc = qahrs_thf_init(&f, &s);
            h = fnv(h, &rc, sizeof rc);
            n++;
        }
    }
    printf("init sweep: %ld inits (%ld valid) digest %016llx\n", n, ok, (unsigned long long)h);
}

int main(int argc, char **argv)
{
    const char *dir = argc > 1 ? argv[1] : thf_broad_dir();
    setvbuf(stdout, NULL, _IOLBF, 0);
    run_init_sweep();
    run_random(0, 1, 1, 119.0);
    run_random(1, 1, 1, 59.5);
    run_random(0, 0, 0, 952.0);
    run_random(1, 1, 1, 238.0);
    if (!dir) {
        printf("BROAD trials absent: not run\n");
    }
    for (int ti = 0; dir && thf_broad_trials[ti]; ti++) {
        thf_trial_t t0, t;
        char label[160];
        qahrs_thf_settings_t s = qahrs_thf_default_settings;
        if (thf_trial_load(&t0, dir, thf_broad_trials[ti]) != 0) {
            fprintf(stderr, "cannot load %s\n", thf_broad_trials[ti]);
            return 1;
        }
        snprintf(label, sizeof label, "%.28s first", thf_broad_trials[ti]);
        run_trial(label, &t0, s, 1.0, 1.0, 0);
        s.mag_ref = QAHRS_THF_REF_LEARN;
        snprintf(label, sizeof label, "%.28s learn", thf_broad_trials[ti]);
        run_trial(label, &t0, s, 1.0, 1.0, 0);
        s = qahrs_thf_default_settings;
        if (ti % 3 == 0) {
            s.mag_rejection = 0;
            snprintf(label, sizeof label, "%.28s norej 6ax/4", thf_broad_trials[ti]);
            run_trial(label, &t0, s, 1.0, 1.0, 4);
        } else if (ti % 3 == 1) {
            s.rest_bias = 0;
            s.mag_ref = QAHRS_THF_REF_LEARN;
            snprintf(label, sizeof label, "%.28s nobias counts", thf_broad_trials[ti]);
            run_trial(label, &t0, s, 4096.0 / 9.80665, 1000.0, 0);
        } else {
            s.tau_mag_s = 0;
            snprintf(label, sizeof label, "%.28s nomag small", thf_broad_trials[ti]);
            run_trial(label, &t0, s, 1.0, 1.0 / 64.0, 0);
            s = qahrs_thf_default_settings;
            s.tau_acc_s = 0;
            snprintf(label, sizeof label, "%.28s noacc 6ax", thf_broad_trials[ti]);
            run_trial(label, &t0, s, 1.0, 1.0, -1);
        }
        s = qahrs_thf_default_settings;
        if (thf_trial_decimate(&t0, 2.4, &t) == 0) {
            snprintf(label, sizeof label, "%.28s /2.4 first", thf_broad_trials[ti]);
            run_trial(label, &t, s, 1.0, 1.0, 0);
            thf_trial_free(&t);
        }
        if (thf_trial_decimate(&t0, 4.8, &t) == 0) {
            s.mag_ref = QAHRS_THF_REF_LEARN;
            snprintf(label, sizeof label, "%.28s /4.8 learn", thf_broad_trials[ti]);
            run_trial(label, &t, s, 1.0, 1.0, 0);
            thf_trial_free(&t);
        }
        thf_trial_free(&t0);
    }
    printf("total updates: %ld\n", total_updates);
    return 0;
}
