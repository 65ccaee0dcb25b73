/*
 * qahrs-magcal: magnetometer calibration (hard + soft iron) from a logged CSV, with the same
 * integer code that runs on the device (lib/src/qahrs_magcal.c), so the numbers are identical.
 *
 *   qahrs-magcal [options] log.csv        (- reads stdin)
 *     --cols mx,my,mz      column names to use (default: mx,my,mz, else mag_x.., m_x..)
 *     --units auto|counts|gauss   input units (auto: all integers -> counts, else gauss)
 *     --lsb-ugauss N       sensitivity in micro-gauss per count (default 140: LSM9DS1 +-4 gauss)
 *     --noise-ugauss a,b,c RMS sensor noise per axis in micro-gauss (default 3200,3200,4100)
 *     --min-step N         acceptance step in counts (default 143 = 20 mgauss at 140 ugauss/LSB)
 *     --header out.h       write the result as a C header
 *     --name PREFIX        macro prefix in the header (default QAHRS_MAGCAL)
 *     --eeprom out.eep     write the 60-byte calibration record (version + CRC, the format that
 *                          port/avr/magcal_store.c loads at boot) as Intel HEX at EEPROM address
 *                          0, for `avrdude -U eeprom:w:out.eep:i`
 * A CSV without a header line is read as three columns mx,my,mz.
 * Exit status: 0 calibration accepted, 2 rejected by the quality gate, 1 usage/input error.
 */
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "qahrs/qahrs_magcal.h"

#define MAXCOLS 64
#define LINE    4096

static void usage(void)
{
    fprintf(stderr,
            "usage: qahrs-magcal [--cols mx,my,mz] [--units auto|counts|gauss] [--lsb-ugauss N]\n"
            "                    [--noise-ugauss a,b,c] [--min-step N] [--header out.h]\n"
            "                    [--name PREFIX] [--eeprom out.eep] log.csv|-\n");
}

static void lower(char *s)
{
    for (; *s; s++) {
        *s = (char)tolower((unsigned char)*s);
    }
}

static char *trim(char *s)
{
    char *e;
    while (isspace((unsigned char)*s) || *s == '"') {
        s++;
    }
    e = s + strlen(s);
    while (e > s && (isspace((unsigned char)e[-1]) || e[-1] == '"')) {
        *--e = '\0';
    }
    return s;
}

static int split(char *line, char **f)
{
    int n = 0;
    char *p = line;
    for (;;) {
        char *c = strpbrk(p, ",;\t");
        if (n < MAXCOLS) {
            f[n++] = p;
        }
        if (!c) {
            break;
        }
        *c = '\0';
        p = c + 1;
    }
    for (int i = 0; i < n; i++) {
        f[i] = trim(f[i]);
    }
    return n;
}

static int is_number(const char *s)
{
    char *end;
    if (!*s) {
        return 0;
    }
    strtod(s, &end);
    return *trim(end) == '\0';
}

typedef struct {
    double *v;
    size_t n, cap;
} series_t;

static void push(series_t *s, const double m[3])
{
    if (s->n == s->cap) {
        s->cap = s->cap ? 2 * s->cap : 4096;
        s->v = realloc(s->v, s->cap * 3 * sizeof(double));
        if (!s->v) {
            fprintf(stderr, "qahrs-magcal: out of memory\n");
            exit(1);
        }
    }
    memcpy(&s->v[3 * s->n], m, 3 * sizeof(double));
    s->n++;
}

int main(int argc, char **argv)
{
    const char *path = NULL, *hdr = NULL, *name = "QAHRS_MAGCAL", *units = "auto", *eep = NULL;
    char want[3][64] = {"mx", "my", "mz"};
    int cols_given = 0;
    qahrs_magcal_config_t cfg = QAHRS_MAGCAL_CONFIG_LSM9DS1_4GS;
    unsigned min_step = 0;
    FILE *f;
    char line[LINE];
    char *fld[MAXCOLS];
    int idx[3] = {-1, -1, -1};
    int all_int = 1;
    series_t data = {0};
    size_t lineno = 0;
    int first = 1;

    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = (i + 1 < argc) ? argv[i + 1] : NULL;
        if (!strcmp(a, "--cols") && v) {
            char tmp[256];
            snprintf(tmp, sizeof tmp, "%s", v);
            char *p = strtok(tmp, ",");
            for (int k = 0; k < 3; k++) {
                if (!p) {
                    usage();
                    return 1;
                }
                snprintf(want[k], sizeof want[k], "%s", p);
                lower(want[k]);
                p = strtok(NULL, ",");
            }
            cols_given = 1;
            i++;
        } else if (!strcmp(a, "--units") && v) {
            units = v;
            i++;
        } else if (!strcmp(a, "--lsb-ugauss") && v) {
            cfg.lsb_ugauss = (uint16_t)atoi(v);
            i++;
        } else if (!strcmp(a, "--noise-ugauss") && v) {
            unsigned a0, a1, a2;
            if (sscanf(v, "%u,%u,%u", &a0, &a1, &a2) != 3) {
                usage();
                return 1;
            }
            cfg.noise_ugauss[0] = (uint16_t)a0;
            cfg.noise_ugauss[1] = (uint16_t)a1;
            cfg.noise_ugauss[2] = (uint16_t)a2;
            i++;
        } else if (!strcmp(a, "--min-step") && v) {
            min_step = (unsigned)atoi(v);
            i++;
        } else if (!strcmp(a, "--header") && v) {
            hdr = v;
            i++;
        } else if (!strcmp(a, "--eeprom") && v) {
            eep = v;
            i++;
        } else if (!strcmp(a, "--name") && v) {
            name = v;
            i++;
        } else if (a[0] == '-' && a[1] != '\0') {
            usage();
            return 1;
        } else {
            path = a;
        }
    }
    if (!path || cfg.lsb_ugauss == 0 ||
        (strcmp(units, "auto") && strcmp(units, "counts") && strcmp(units, "gauss"))) {
        usage();
        return 1;
    }
    f = strcmp(path, "-") ? fopen(path, "r") : stdin;
    if (!f) {
        fprintf(stderr, "qahrs-magcal: cannot open %s\n", path);
        return 1;
    }
    while (fgets(line, sizeof line, f)) {
        int n;
        lineno++;
        if (line[0] == '#' || strspn(line, " \t\r\n") == strlen(line)) {
            continue;
        }
        n = split(line, fld);
        if (first) {
            first = 0;
            if (!is_number(fld[0]) || (n > 1 && !is_number(fld[1]))) {
                /* header line: find the columns */
                static const char *alt[][3] = {{"mx", "my", "mz"},
                                               {"mag_x", "mag_y", "mag_z"},
                                               {"m_x", "m_y", "m_z"},
                                               {"magx", "magy", "magz"}};
                for (int k = 0; k < n; k++) {
                    lower(fld[k]);
                }
                for (size_t t = 0; t < (cols_given ? 1 : sizeof alt / sizeof alt[0]); t++) {
                    for (int c = 0; c < 3; c++) {
                        const char *w = cols_given ? want[c] : alt[t][c];
                        idx[c] = -1;
                        for (int k = 0; k < n; k++) {
                            if (!strcmp(fld[k], w)) {
                                idx[c] = k;
                            }
                        }
                    }
                    if (idx[0] >= 0 && idx[1] >= 0 && idx[2] >= 0) {
                        break;
                    }
                }
                if (idx[0] < 0 || idx[1] < 0 || idx[2] < 0) {
                    fprintf(stderr,
                            "qahrs-magcal: %s: no magnetometer columns (%s,%s,%s) in the "
                            "header; use --cols\n",
                            path, want[0], want[1], want[2]);
                    return 1;
                }
                continue;
            }
            if (n < 3) {
                fprintf(stderr, "qahrs-magcal: %s: need 3 columns or a header line\n", path);
                return 1;
            }
            idx[0] = 0, idx[1] = 1, idx[2] = 2;
        }
        {
            double m[3];
            for (int c = 0; c < 3; c++) {
                char *end;
                if (idx[c] >= n || !is_number(fld[idx[c]])) {
                    fprintf(stderr, "qahrs-magcal: %s:%zu: not a number in column %d\n", path,
                            lineno, idx[c] + 1);
                    return 1;
                }
                m[c] = strtod(fld[idx[c]], &end);
                if (strpbrk(fld[idx[c]], ".eE") || m[c] != floor(m[c])) {
                    all_int = 0;
                }
            }
            push(&data, m);
        }
    }
    if (f != stdin) {
        fclose(f);
    }
    if (!strcmp(units, "auto")) {
        units = all_int ? "counts" : "gauss";
    }
    {
        qahrs_magcal_t mc;
        qahrs_magcal_work_t work;
        qahrs_magcal_result_t res;
        qahrs_magcal_progress_t pr;
        fix16_t A[3][3], b[3];
        double lsb = cfg.lsb_ugauss * 1e-6;
        size_t out_of_range = 0;
        int rc;
        qahrs_magcal_start(&mc, (uint16_t)min_step);
        for (size_t k = 0; k < data.n; k++) {
            int16_t raw[3];
            for (int c = 0; c < 3; c++) {
                double cnt = !strcmp(units, "gauss") ? data.v[3 * k + c] / lsb : data.v[3 * k + c];
                cnt = floor(cnt + 0.5);
                raw[c] = (int16_t)(cnt > 32767 ? 32767 : cnt < -32768 ? -32768 : cnt);
            }
            if (qahrs_magcal_add(&mc, raw) == QAHRS_ERR_RANGE) {
                out_of_range++;
            }
        }
        free(data.v);
        data.v = NULL;
        qahrs_magcal_progress(&mc, &pr);
        rc = qahrs_magcal_solve(&mc, &cfg, &work, &res);
        printf("input      %zu readings (%s), %u accepted (min step %u counts), %zu out of range,"
               " coverage %u%% of %u directions\n",
               data.n, units, pr.accepted, mc.min_step, out_of_range, pr.coverage_pct,
               QAHRS_MAGCAL_BINS);
        printf("result     %d: %s\n", rc,
               rc == QAHRS_OK ? "calibration accepted" : qahrs_strerror(rc));
        if (rc == QAHRS_ERR_DEGENERATE || rc == QAHRS_ERR_INVAL) {
            return 2;
        }
        printf("S (m = lsb * S (raw - h), det 1):\n");
        for (int i = 0; i < 3; i++) {
            printf("  [% .6f % .6f % .6f]\n", res.s[i][0] / 1073741824.0,
                   res.s[i][1] / 1073741824.0, res.s[i][2] / 1073741824.0);
        }
        printf("h          [% .2f % .2f % .2f] counts = [% .5f % .5f % .5f] gauss\n",
               res.h[0] / 65536.0, res.h[1] / 65536.0, res.h[2] / 65536.0, res.h[0] / 65536.0 * lsb,
               res.h[1] / 65536.0 * lsb, res.h[2] / 65536.0 * lsb);
        printf("field      %.4f gauss (gate 0.15 .. 0.80)\n", res.field_gauss / 65536.0);
        printf("residual   %.2f mgauss RMS radial, expected noise %.2f (gate <= 2x)\n",
               res.rms_mgauss / 65536.0, res.noise_mgauss / 65536.0);
        printf("hard iron  uncertainty %.3f %% across the mean field direction (gate <= 1), "
               "%.3f %% along it\n",
               res.hard_unc_pct / 65536.0, res.hard_unc_axial_pct / 65536.0);
        printf("soft iron  uncertainty %.3f %% (gate <= 1), %.3f %% along-along\n",
               res.soft_unc_pct / 65536.0, res.soft_unc_axial_pct / 65536.0);
        printf("axis ratio %.4f (gate <= 2)\n", res.axis_ratio / 65536.0);
        qahrs_magcal_to_matlab(&res, &cfg, A, b);
        printf("MATLAB magcal form (corrected = (u - b) * A, u in gauss):\n  A = [");
        for (int i = 0; i < 3; i++) {
            printf("%s%.6f %.6f %.6f", i ? "; " : "", A[i][0] / 65536.0, A[i][1] / 65536.0,
                   A[i][2] / 65536.0);
        }
        printf("]\n  b = [%.5f %.5f %.5f]\n", b[0] / 65536.0, b[1] / 65536.0, b[2] / 65536.0);
        if (hdr) {
            FILE *o = fopen(hdr, "w");
            if (!o) {
                fprintf(stderr, "qahrs-magcal: cannot write %s\n", hdr);
                return 1;
            }
            fprintf(o,
                    "/* Generated by qahrs-magcal from %s: %u samples, result %d (%s).\n"
                    " * field %.4f G, residual %.2f mG (noise %.2f), hard-iron unc %.3f %%, "
                    "soft-iron unc %.3f %%, axis ratio %.4f.\n"
                    " * Use: m = lsb * S (raw - h); S in Q2.30, h in counts Q16.16. */\n",
                    path, pr.accepted, rc, rc == QAHRS_OK ? "accepted" : qahrs_strerror(rc),
                    res.field_gauss / 65536.0, res.rms_mgauss / 65536.0, res.noise_mgauss / 65536.0,
                    res.hard_unc_pct / 65536.0, res.soft_unc_pct / 65536.0,
                    res.axis_ratio / 65536.0);
            fprintf(o, "#ifndef %s_H\n#define %s_H\n\n", name, name);
            fprintf(o, "#define %s_VALID %d\n", name, rc == QAHRS_OK);
            fprintf(o, "#define %s_LSB_UGAUSS %u\n", name, cfg.lsb_ugauss);
            fprintf(o, "#define %s_S_Q30 { \\\n", name);
            for (int i = 0; i < 3; i++) {
                fprintf(o, "    {%ld, %ld, %ld}%s \\\n", (long)res.s[i][0], (long)res.s[i][1],
                        (long)res.s[i][2], i < 2 ? "," : "");
            }
            fprintf(o, "}\n#define %s_H_Q16 {%ld, %ld, %ld}\n", name, (long)res.h[0],
                    (long)res.h[1], (long)res.h[2]);
            fprintf(o, "#define %s_FIELD_Q16 %ld\n", name, (long)res.field_gauss);
            fprintf(o, "/* MATLAB form, Q16.16: corrected = (u - b) * A, u in gauss */\n");
            fprintf(o,
                    "#define %s_MATLAB_A_Q16 {{%ld, %ld, %ld}, {%ld, %ld, %ld}, {%ld, %ld, %ld}}\n",
                    name, (long)A[0][0], (long)A[0][1], (long)A[0][2], (long)A[1][0], (long)A[1][1],
                    (long)A[1][2], (long)A[2][0], (long)A[2][1], (long)A[2][2]);
            fprintf(o, "#define %s_MATLAB_B_Q16 {%ld, %ld, %ld}\n", name, (long)b[0], (long)b[1],
                    (long)b[2]);
            fprintf(o, "\n#endif\n");
            fclose(o);
            printf("header     %s written\n", hdr);
        }
        if (eep) {
            uint8_t rec[QAHRS_MAGCAL_RECORD_BYTES];
            FILE *o = fopen(eep, "w");
            if (!o || qahrs_magcal_record_pack(&res, cfg.lsb_ugauss, rec) != QAHRS_OK) {
                fprintf(stderr, "qahrs-magcal: cannot write %s\n", eep);
                return 1;
            }
            for (unsigned off = 0; off < QAHRS_MAGCAL_RECORD_BYTES; off += 16) {
                unsigned n =
                    QAHRS_MAGCAL_RECORD_BYTES - off < 16 ? QAHRS_MAGCAL_RECORD_BYTES - off : 16;
                unsigned sum = n + (off >> 8) + (off & 0xFF);
                fprintf(o, ":%02X%04X00", n, off);
                for (unsigned k = 0; k < n; k++) {
                    fprintf(o, "%02X", rec[off + k]);
                    sum += rec[off + k];
                }
                fprintf(o, "%02X\n", (unsigned)((0x100 - (sum & 0xFF)) & 0xFF));
            }
            fprintf(o, ":00000001FF\n");
            fclose(o);
            printf("eeprom     %s written (%u-byte record, version %u, valid %u)\n", eep,
                   QAHRS_MAGCAL_RECORD_BYTES, QAHRS_MAGCAL_RECORD_VERSION, res.valid);
        }
        return rc == QAHRS_OK ? 0 : 2;
    }
}
