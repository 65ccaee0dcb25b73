/* bench_runner: runs the AVR bench firmware in simavr and prints the cycle/stack/flash report.
 *
 *   bench_runner --elf a.elf [--map a.map] [--elf b.elf [--map b.map]] [--budgets budgets.txt]
 *                [--json out.json] [--csv out.csv] [--gate] [--profile <op key>]
 *
 * Every op runs over the firmware's trajectory (BENCH_NVEC vectors); cycles are exact (simavr cycle
 * counter at GPIOR markers, marker overhead subtracted), stack depth by painting, flash per op = sum
 * of the op's components in the link map (input sections kept after --gc-sections).
 * --gate: exit 1 when an op exceeds a budget whose mode is `gate` (see bench/budgets.txt).
 * --profile key: also print self cycles and calls per function inside that op (all impls); the
 * local routines of the asm kernels (size-less `rcall` targets such as prod, mul24, m32x24) count
 * as functions of their own, so the entries add up to the op. */
#define _POSIX_C_SOURCE 200809L
#include <ctype.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "qahrs_avrsim.h"

#define F_CPU_HZ 16000000.0
#define MAX_OPS 96
#define MAX_OBJS 512
#define MAX_BUDGETS 64

static const double budget_hz[] = {14.9, 59.5, 119, 238, 476, 952};
static const unsigned long budget_cycles[] = {1073826, 268907, 134454, 67227, 33613, 16807};
#define NBUDGETS 6

typedef struct {
    char key[32], impl[16], comps[256], elf[256];
    int missing;
    uint32_t n;
    uint64_t min, max;
    double mean;
    uint32_t stack;
    unsigned long flash;
} op_t;

typedef struct {
    char archive[64], member[96];
    unsigned long size;
} obj_t;

typedef struct {
    char op[32], impl[16], mode[16];
    unsigned long limit;
    char note[96];
} budget_t;

static const char *profile_key;
static FILE *flash_log; /* flash-by-object lines, printed after the table */
static char *flash_buf;
static size_t flash_len;
static op_t ops[MAX_OPS];
static int nops;
static budget_t budgets[MAX_BUDGETS];
static int nbudgets;

/* ---- link map: flash bytes per input object ---- */

static int flash_section(const char *name)
{
    return strncmp(name, ".text", 5) == 0 || strncmp(name, ".progmem", 8) == 0 ||
           strncmp(name, ".data", 5) == 0 || strncmp(name, ".rodata", 7) == 0;
}

static void obj_name(const char *path, char *archive, size_t na, char *member, size_t nm)
{
    /* ".../libqahrs.a(qahrs_madgwick.c.obj)" or ".../crtatmega328p.o" */
    const char *lp = strchr(path, '(');
    const char *base = path;
    const char *end = lp ? lp : path + strlen(path);
    for (const char *p = path; p < end; p++) {
        if (*p == '/') {
            base = p + 1;
        }
    }
    if (lp) {
        snprintf(archive, na, "%.*s", (int)(end - base), base);
        const char *rp = strchr(lp, ')');
        snprintf(member, nm, "%.*s", (int)(rp ? rp - lp - 1 : (long)strlen(lp + 1)), lp + 1);
    } else {
        archive[0] = '\0';
        snprintf(member, nm, "%s", base);
    }
}

static int read_map(const char *path, obj_t *objs, int *nobj)
{
    FILE *f = fopen(path, "r");
    if (!f) {
        return -1;
    }
    char line[1024], pending[512] = "";
    int in_map = 0;
    while (fgets(line, sizeof line, f)) {
        if (!in_map) {
            in_map = strstr(line, "Linker script and memory map") != NULL;
            continue;
        }
        char sec[512], obj[512];
        unsigned long addr, size;
        const char *p = line;
        if (line[0] == ' ' && line[1] == '.') {
            /* " .text.foo  0xaddr 0xsize obj" or " .text.foo" alone (values on the next line) */
            if (sscanf(line, " %511s 0x%lx 0x%lx %511s", sec, &addr, &size, obj) == 4) {
                p = NULL;
            } else if (sscanf(line, " %511s", pending) == 1) {
                continue;
            }
        } else if (pending[0] && sscanf(line, " 0x%lx 0x%lx %511s", &addr, &size, obj) == 3) {
            snprintf(sec, sizeof sec, "%s", pending);
            p = NULL;
        }
        if (p) {
            pending[0] = '\0';
            continue;
        }
        pending[0] = '\0';
        if (!flash_section(sec) || size == 0) {
            continue;
        }
        char ar[64], mem[96];
        obj_name(obj, ar, sizeof ar, mem, sizeof mem);
        int k;
        for (k = 0; k < *nobj; k++) {
            if (strcmp(objs[k].archive, ar) == 0 && strcmp(objs[k].member, mem) == 0) {
                break;
            }
        }
        if (k == *nobj) {
            if (*nobj >= MAX_OBJS) {
                continue;
            }
            snprintf(objs[k].archive, sizeof objs[k].archive, "%s", ar);
            snprintf(objs[k].member, sizeof objs[k].member, "%s", mem);
            objs[k].size = 0;
            (*nobj)++;
        }
        objs[k].size += size;
    }
    fclose(f);
    return 0;
}

/* Component "qahrs_madgwick" matches member qahrs_madgwick.c.obj; "@libm" matches archive libm.a. */
static int comp_match(const char *comp, const obj_t *o)
{
    if (comp[0] == '@') {
        char want[64];
        snprintf(want, sizeof want, "%s.a", comp + 1);
        return strcmp(o->archive, want) == 0;
    }
    size_t n = strlen(comp);
    return strncmp(o->member, comp, n) == 0 && o->member[n] == '.';
}

static unsigned long comps_flash(const char *comps, const obj_t *objs, int nobj)
{
    unsigned long sum = 0;
    char buf[256];
    snprintf(buf, sizeof buf, "%s", comps);
    for (int k = 0; k < nobj; k++) {
        char tmp[256];
        snprintf(tmp, sizeof tmp, "%s", buf);
        for (char *c = strtok(tmp, ","); c; c = strtok(NULL, ",")) {
            if (comp_match(c, &objs[k])) {
                sum += objs[k].size;
                break;
            }
        }
    }
    return sum;
}

/* ---- budgets file ---- */

static int read_budgets(const char *path)
{
    FILE *f = fopen(path, "r");
    if (!f) {
        fprintf(stderr, "bench_runner: cannot open budgets file %s\n", path);
        return -1;
    }
    char line[512];
    int ln = 0;
    while (fgets(line, sizeof line, f)) {
        ln++;
        char *h = strchr(line, '#');
        char note[96] = "";
        if (h) {
            snprintf(note, sizeof note, "%s", h + 1);
            note[strcspn(note, "\r\n")] = '\0';
            *h = '\0';
        }
        budget_t b;
        int n = sscanf(line, "%31s %15s %lu %15s", b.op, b.impl, &b.limit, b.mode);
        if (n <= 0) {
            continue;
        }
        if (n != 4 || (strcmp(b.mode, "gate") != 0 && strcmp(b.mode, "target") != 0)) {
            fprintf(stderr, "%s:%d: expected `<op|*> <impl|*> <max_cycles> gate|target`\n", path,
                    ln);
            fclose(f);
            return -1;
        }
        char *s = note;
        while (isspace((unsigned char)*s)) {
            s++;
        }
        snprintf(b.note, sizeof b.note, "%s", s);
        if (nbudgets < MAX_BUDGETS) {
            budgets[nbudgets++] = b;
        }
    }
    fclose(f);
    return 0;
}

static int budget_applies(const budget_t *b, const op_t *o)
{
    return (strcmp(b->op, "*") == 0 || strcmp(b->op, o->key) == 0) &&
           (strcmp(b->impl, "*") == 0 || strcmp(b->impl, o->impl) == 0);
}

/* ---- running the firmware ---- */

static int prof_cmp(const void *a, const void *b)
{
    const qahrs_avrsim_fnprof_t *x = a, *y = b;
    return x->self_cycles < y->self_cycles ? 1 : x->self_cycles > y->self_cycles ? -1 : 0;
}

static void print_profile(qahrs_avrsim_t *s, const op_t *o)
{
    static qahrs_avrsim_fnprof_t p[1024];
    size_t n = qahrs_avrsim_profile_get(s, p, 1024);
    qsort(p, n, sizeof p[0], prof_cmp);
    uint64_t tot = 0;
    for (size_t i = 0; i < n; i++) {
        tot += p[i].self_cycles;
    }
    printf("Profile of %s (%s), per call averaged over %u vectors:\n", o->key, o->impl, o->n);
    printf("  %-40s %10s %6s %8s\n", "function", "self cyc", "%", "calls");
    for (size_t i = 0; i < n && i < 25; i++) {
        printf("  %-40s %10.1f %5.1f%% %8.2f\n", p[i].name, (double)p[i].self_cycles / o->n,
               100.0 * (double)p[i].self_cycles / (double)(tot ? tot : 1),
               (double)p[i].calls / o->n);
    }
    printf("  %-40s %10.1f  (all %zu entries; local asm routines are listed on their own)\n",
           "total", (double)tot / o->n, n);
}

static int run_elf(const char *elf, const char *map)
{
    qahrs_avrsim_t *s = qahrs_avrsim_open(elf, NULL, 0);
    if (!s) {
        return -1;
    }
    qahrs_avrsim_paint_stack(s, 1);
    static obj_t objs[MAX_OBJS];
    int nobj = 0;
    if (map && read_map(map, objs, &nobj) != 0) {
        fprintf(stderr, "bench_runner: cannot read link map %s (flash figures omitted)\n", map);
    }
    int rc = 0;
    op_t *cur = NULL;
    for (;;) {
        uint8_t code = 0;
        qahrs_avrsim_status_t st = qahrs_avrsim_run(s, 2000000000ull, &code);
        if (st == QAHRS_AVRSIM_DONE) {
            break;
        }
        if (st != QAHRS_AVRSIM_COMMAND) {
            fprintf(stderr, "bench_runner: %s: firmware %s at cycle %llu\n", elf,
                    st == QAHRS_AVRSIM_TIMEOUT ? "timed out" : "crashed",
                    (unsigned long long)qahrs_avrsim_cycles(s));
            rc = -1;
            break;
        }
        if (code == 1 || code == 3) {
            if (nops >= MAX_OPS) {
                fprintf(stderr, "bench_runner: too many ops\n");
                rc = -1;
                break;
            }
            char desc[128] = "";
            qahrs_avrsim_read_sym(s, "g_desc", 0, desc, sizeof desc - 1);
            cur = &ops[nops++];
            memset(cur, 0, sizeof *cur);
            snprintf(cur->elf, sizeof cur->elf, "%s", elf);
            char *k = strtok(desc, "|"), *im = strtok(NULL, "|"), *cp = strtok(NULL, "|");
            snprintf(cur->key, sizeof cur->key, "%s", k ? k : "?");
            snprintf(cur->impl, sizeof cur->impl, "%s", im ? im : "?");
            snprintf(cur->comps, sizeof cur->comps, "%s", cp ? cp : "");
            cur->flash = comps_flash(cur->comps, objs, nobj);
            cur->missing = code == 3;
            qahrs_avrsim_stats_reset(s);
            qahrs_avrsim_profile(s, profile_key && strcmp(profile_key, cur->key) == 0);
        } else if (code == 2 && cur) {
            qahrs_avrsim_stats_t stt;
            qahrs_avrsim_stats(s, &stt);
            cur->n = stt.count;
            cur->min = stt.min;
            cur->max = stt.max;
            cur->mean = stt.count ? (double)stt.sum / stt.count : 0.0;
            cur->stack = stt.stack_max;
            if (profile_key && strcmp(profile_key, cur->key) == 0) {
                print_profile(s, cur);
            }
            cur = NULL;
        } else {
            fprintf(stderr, "bench_runner: %s: unexpected command %u\n", elf, code);
            rc = -1;
            break;
        }
    }
    if (qahrs_avrsim_overhead(s) != 1) {
        fprintf(stderr, "bench_runner: %s: marker overhead %u (expected 1)\n", elf,
                qahrs_avrsim_overhead(s));
    }
    /* flash per object (printed after the table) */
    if (nobj && flash_log) {
        const char *base = strrchr(elf, '/') ? strrchr(elf, '/') + 1 : elf;
        unsigned long total = 0, lib_fm = 0, lib_m = 0, lib_gcc = 0, lib_c = 0;
        for (int i = 0; i < nobj; i++) {
            total += objs[i].size;
            lib_fm += strcmp(objs[i].archive, "libfixmath.a") == 0 ? objs[i].size : 0;
            lib_m += strcmp(objs[i].archive, "libm.a") == 0 ? objs[i].size : 0;
            lib_gcc += strcmp(objs[i].archive, "libgcc.a") == 0 ? objs[i].size : 0;
            lib_c += strncmp(objs[i].archive, "libc.a", 6) == 0 ? objs[i].size : 0;
        }
        fprintf(flash_log, "  %s: %lu bytes total; libfixmath %lu, libm %lu, libgcc %lu, libc %lu\n",
                base, total, lib_fm, lib_m, lib_gcc, lib_c);
        for (int i = 0; i < nobj; i++) {
            if (strstr(objs[i].member, "qahrs") || strstr(objs[i].member, "bench_main")) {
                fprintf(flash_log, "    %-32s %6lu%s\n", objs[i].member, objs[i].size,
                        strstr(objs[i].member, "bench_main") ? "  (bench: trajectory tables)" : "");
            }
        }
    }
    qahrs_avrsim_close(s);
    return rc;
}

/* Highest gyro ODR of the budget table whose budget the op's worst case fits (0: none). */
static double fits_hz(const op_t *o)
{
    double hz = 0;
    for (int b = 0; b < NBUDGETS; b++) {
        if (o->max <= budget_cycles[b]) {
            hz = budget_hz[b];
        }
    }
    return hz;
}

static const op_t *find_op(const char *key, const char *impl)
{
    for (int i = 0; i < nops; i++) {
        if (strcmp(ops[i].key, key) == 0 && strcmp(ops[i].impl, impl) == 0) {
            return &ops[i];
        }
    }
    return NULL;
}

int main(int argc, char **argv)
{
    const char *elfs[8], *maps[8] = {0}, *budgets_path = NULL, *json = NULL, *csv = NULL;
    int nelf = 0, gate = 0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--elf") == 0 && i + 1 < argc && nelf < 8) {
            elfs[nelf++] = argv[++i];
        } else if (strcmp(argv[i], "--map") == 0 && i + 1 < argc && nelf > 0) {
            maps[nelf - 1] = argv[++i];
        } else if (strcmp(argv[i], "--budgets") == 0 && i + 1 < argc) {
            budgets_path = argv[++i];
        } else if (strcmp(argv[i], "--json") == 0 && i + 1 < argc) {
            json = argv[++i];
        } else if (strcmp(argv[i], "--csv") == 0 && i + 1 < argc) {
            csv = argv[++i];
        } else if (strcmp(argv[i], "--profile") == 0 && i + 1 < argc) {
            profile_key = argv[++i];
        } else if (strcmp(argv[i], "--gate") == 0) {
            gate = 1;
        } else {
            fprintf(stderr,
                    "usage: %s --elf fw.elf [--map fw.map] ... [--budgets f] [--json f] [--csv f] "
                    "[--gate] [--profile <op key>]\n",
                    argv[0]);
            return 2;
        }
    }
    if (nelf == 0 || (budgets_path && read_budgets(budgets_path) != 0)) {
        return 2;
    }
    int rc = 0;
    flash_log = open_memstream(&flash_buf, &flash_len);
    for (int e = 0; e < nelf; e++) {
        if (run_elf(elfs[e], maps[e]) != 0) {
            rc = 1;
        }
    }

    /* table: fixed and float side by side, per key in order of appearance */
    printf("\nqahrs AVR bench: atmega328p @ 16 MHz (simavr), cycles per call, worst case over the "
           "trajectory;\nmarker overhead subtracted; stack = deepest use inside the call (painted); "
           "flash = the op's components.\n");
    printf("worst case as %% of the gyro ODR budget; speed-up = float max / fixed max.\n");
    printf("%-20s %-6s %7s %9s %7s %6s %6s |", "op", "impl", "min", "mean", "max", "stack",
           "flash");
    for (int b = 0; b < NBUDGETS; b++) {
        char hz[16];
        snprintf(hz, sizeof hz, "%gHz", budget_hz[b]);
        printf(" %7s", hz);
    }
    printf(" | fits up to | speed-up\n");
    for (int i = 0; i < nops; i++) {
        const op_t *o = &ops[i];
        if (strcmp(o->impl, "fixed") != 0 && find_op(o->key, "fixed")) {
            continue; /* printed after its fixed twin */
        }
        const op_t *pair[2] = {o, strcmp(o->impl, "fixed") == 0 ? find_op(o->key, "float") : NULL};
        for (int p = 0; p < 2; p++) {
            const op_t *x = pair[p];
            if (!x) {
                continue;
            }
            if (x->missing) {
                printf("%-20s %-6s %7s   (module not built yet: %s)\n", x->key, x->impl, "missing",
                       x->comps);
                continue;
            }
            printf("%-20s %-6s %7llu %9.1f %7llu %6u %6lu |", x->key, x->impl,
                   (unsigned long long)x->min, x->mean, (unsigned long long)x->max, x->stack,
                   x->flash);
            for (int b = 0; b < NBUDGETS; b++) {
                printf(" %6.1f%%", 100.0 * (double)x->max / budget_cycles[b]);
            }
            char fz[16] = "-";
            if (fits_hz(x) > 0) {
                snprintf(fz, sizeof fz, "%g Hz", fits_hz(x));
            }
            printf(" | %10s", fz);
            const op_t *fl = p == 0 ? pair[1] : NULL;
            if (fl && !fl->missing && x->max) {
                printf(" | %.2fx", (double)fl->max / (double)x->max);
            } else {
                printf(" |");
            }
            printf("\n");
        }
    }

    if (flash_log) {
        fclose(flash_log);
        flash_log = NULL;
        if (flash_buf && flash_len) {
            printf("\nFlash kept in each firmware (link map, after --gc-sections):\n%s", flash_buf);
        }
        free(flash_buf);
    }

    /* budgets */
    int violations = 0;
    if (nbudgets) {
        printf("\nBudgets (%s):\n", budgets_path);
        for (int b = 0; b < nbudgets; b++) {
            const budget_t *bu = &budgets[b];
            int any = 0;
            for (int i = 0; i < nops; i++) {
                const op_t *o = &ops[i];
                if (!budget_applies(bu, o)) {
                    continue;
                }
                any = 1;
                int wild = strcmp(bu->op, "*") == 0 || strcmp(bu->impl, "*") == 0;
                if (o->missing) {
                    if (!wild) {
                        int is_gate = strcmp(bu->mode, "gate") == 0;
                        /* a gated op that was not measured is a failure, not a pass: the
                           firmware lost it (renamed, not built, crashed), so nothing was checked */
                        if (is_gate) {
                            violations++;
                        }
                        printf("  %-5s %-14s %-6s <= %7lu : missing (not measured)%s\n", bu->mode,
                               o->key, o->impl, bu->limit,
                               is_gate ? "  FAIL (gated op not measured)" : ", not yet gated");
                    }
                    continue;
                }
                int ok = o->max <= bu->limit;
                if (wild && ok) {
                    continue; /* wildcard budgets list only offenders */
                }
                if (!ok && strcmp(bu->mode, "gate") == 0) {
                    violations++;
                }
                printf("  %-5s %-14s %-6s <= %7lu : max %7llu  %s\n", bu->mode, o->key, o->impl,
                       bu->limit, (unsigned long long)o->max,
                       ok ? (strcmp(bu->mode, "gate") == 0 ? "ok"
                                                          : "MET (can become a gate)")
                          : (strcmp(bu->mode, "gate") == 0 ? "FAIL" : "not yet gated, gap below"));
                if (!ok && strcmp(bu->mode, "target") == 0) {
                    printf("        gap: %llu cycles (%.0f%% over)\n",
                           (unsigned long long)(o->max - bu->limit),
                           100.0 * (double)(o->max - bu->limit) / (double)bu->limit);
                }
            }
            if (strcmp(bu->op, "*") == 0 || strcmp(bu->impl, "*") == 0) {
                printf("  %-5s %-14s %-6s <= %7lu : %s%s\n", bu->mode, bu->op, bu->impl, bu->limit,
                       any ? "every measured op checked" : "no op matched",
                       bu->note[0] ? "" : "");
            } else if (!any) {
                /* a named budget that matches no op in any firmware: a typo or a renamed op
                   would otherwise silently ungate it */
                int is_gate = strcmp(bu->mode, "gate") == 0;
                if (is_gate) {
                    violations++;
                }
                printf("  %-5s %-14s %-6s <= %7lu : no such op in the bench%s\n", bu->mode, bu->op,
                       bu->impl, bu->limit,
                       is_gate ? "  FAIL (gate line names an op that was not run: misspelt or "
                                 "renamed?)"
                               : ", not measured");
            }
        }
        printf("  gate violations: %d\n", violations);
    }

    if (json) {
        FILE *f = fopen(json, "w");
        if (f) {
            fprintf(f, "{\n  \"mcu\": \"atmega328p\",\n  \"f_cpu\": 16000000,\n  \"budgets\": [");
            for (int b = 0; b < NBUDGETS; b++) {
                fprintf(f, "%s{\"hz\": %g, \"cycles\": %lu}", b ? ", " : "", budget_hz[b],
                        budget_cycles[b]);
            }
            fprintf(f, "],\n  \"ops\": [\n");
            for (int i = 0; i < nops; i++) {
                const op_t *o = &ops[i];
                fprintf(f, "    {\"op\": \"%s\", \"impl\": \"%s\", \"status\": \"%s\", \"components\": \"%s\"",
                        o->key, o->impl, o->missing ? "missing" : "ok", o->comps);
                if (!o->missing) {
                    fprintf(f, ", \"vectors\": %u, \"cycles\": {\"min\": %llu, \"mean\": %.1f, \"max\": %llu}, "
                               "\"stack_bytes\": %u, \"flash_bytes\": %lu, \"budget_pct\": {",
                            o->n, (unsigned long long)o->min, o->mean, (unsigned long long)o->max,
                            o->stack, o->flash);
                    for (int b = 0; b < NBUDGETS; b++) {
                        fprintf(f, "%s\"%g\": %.2f", b ? ", " : "", budget_hz[b],
                                100.0 * (double)o->max / budget_cycles[b]);
                    }
                    fprintf(f, "}, \"fits_up_to_hz\": %g", fits_hz(o));
                    const op_t *fl = strcmp(o->impl, "fixed") == 0 ? find_op(o->key, "float") : NULL;
                    if (fl && !fl->missing && o->max) {
                        fprintf(f, ", \"speedup_vs_float\": %.3f", (double)fl->max / (double)o->max);
                    }
                }
                fprintf(f, "}%s\n", i + 1 < nops ? "," : "");
            }
            fprintf(f, "  ],\n  \"budgets_checked\": [\n");
            int first = 1;
            for (int b = 0; b < nbudgets; b++) {
                int any = 0;
                for (int i = 0; i < nops; i++) {
                    const op_t *o = &ops[i];
                    if (!budget_applies(&budgets[b], o)) {
                        continue;
                    }
                    any = 1;
                    const char *res = o->missing ? "missing"
                                      : o->max <= budgets[b].limit ? "ok"
                                      : strcmp(budgets[b].mode, "gate") == 0 ? "fail"
                                                                             : "not_met";
                    fprintf(f, "%s    {\"op\": \"%s\", \"impl\": \"%s\", \"max_cycles\": %lu, "
                               "\"mode\": \"%s\", \"measured_max\": %llu, \"result\": \"%s\"}",
                            first ? "" : ",\n", o->key, o->impl, budgets[b].limit, budgets[b].mode,
                            (unsigned long long)o->max, res);
                    first = 0;
                }
                if (!any && strcmp(budgets[b].op, "*") != 0 && strcmp(budgets[b].impl, "*") != 0) {
                    /* a named budget no op matched (a gate violation when mode is gate) */
                    fprintf(f, "%s    {\"op\": \"%s\", \"impl\": \"%s\", \"max_cycles\": %lu, "
                               "\"mode\": \"%s\", \"result\": \"no_such_op\"}",
                            first ? "" : ",\n", budgets[b].op, budgets[b].impl, budgets[b].limit,
                            budgets[b].mode);
                    first = 0;
                }
            }
            fprintf(f, "\n  ],\n  \"gate_violations\": %d\n}\n", violations);
            fclose(f);
            printf("\nJSON: %s\n", json);
        }
    }
    if (csv) {
        FILE *f = fopen(csv, "w");
        if (f) {
            fprintf(f, "op,impl,status,vectors,min,mean,max,stack_bytes,flash_bytes");
            for (int b = 0; b < NBUDGETS; b++) {
                fprintf(f, ",pct_%gHz", budget_hz[b]);
            }
            fprintf(f, ",fits_up_to_hz,speedup_vs_float\n");
            for (int i = 0; i < nops; i++) {
                const op_t *o = &ops[i];
                if (o->missing) {
                    fprintf(f, "%s,%s,missing,,,,,,,,,,,,,,\n", o->key, o->impl);
                    continue;
                }
                fprintf(f, "%s,%s,ok,%u,%llu,%.1f,%llu,%u,%lu", o->key, o->impl, o->n,
                        (unsigned long long)o->min, o->mean, (unsigned long long)o->max, o->stack,
                        o->flash);
                for (int b = 0; b < NBUDGETS; b++) {
                    fprintf(f, ",%.2f", 100.0 * (double)o->max / budget_cycles[b]);
                }
                fprintf(f, ",%g", fits_hz(o));
                const op_t *fl = strcmp(o->impl, "fixed") == 0 ? find_op(o->key, "float") : NULL;
                if (fl && !fl->missing && o->max) {
                    fprintf(f, ",%.3f\n", (double)fl->max / (double)o->max);
                } else {
                    fprintf(f, ",\n");
                }
            }
            fclose(f);
            printf("CSV:  %s\n", csv);
        }
    }
    if (rc) {
        return 1;
    }
    return gate && violations ? 1 : 0;
}
