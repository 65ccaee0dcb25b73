/* libsimavr harness: see qahrs_avrsim.h. */
#define _POSIX_C_SOURCE 200809L
#include "qahrs_avrsim.h"

#include <fcntl.h>
#include <gelf.h>
#include <libelf.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <avr_uart.h>
#include <sim_avr.h>
#include <sim_elf.h>
#include <sim_io.h>
#include <sim_irq.h>

/* Data-space addresses (I/O address + 0x20) on the ATmega48/88/168/328 family. */
#define GPIOR0_ADDR 0x3E
#define GPIOR1_ADDR 0x4A
#define GPIOR2_ADDR 0x4B
#define SPL_ADDR 0x5D
#define SPH_ADDR 0x5E
#define PAINT 0xA5u

typedef struct {
    char *name;
    uint32_t addr, size;
    int is_ram;
    int is_label; /* local code label without a size (an asm routine entered by rcall) */
} sym_t;

struct qahrs_avrsim {
    avr_t *avr;
    sym_t *syms;
    size_t nsyms;
    /* command channel */
    int stop;
    uint8_t code;
    /* intervals */
    uint64_t start_cycle;
    uint16_t start_sp;
    int in_interval;
    uint32_t overhead;
    uint64_t last_raw;
    qahrs_avrsim_stats_t st;
    int paint;
    uint32_t heap_start;
    /* profiler: functions sorted by address, self cycles and calls inside intervals */
    int profile;
    size_t nfn;
    struct fn {
        uint32_t addr, size;
        const char *name;
        uint64_t cycles, calls;
    } *fn;
    /* uart */
    char *uart;
    size_t uart_len, uart_cap;
};

/* simavr logs through a global logger (to stdout by default): keep only errors, on stderr. */
static void quiet_logger(avr_t *avr, const int level, const char *fmt, va_list ap)
{
    (void)avr;
    if (level <= LOG_ERROR) {
        vfprintf(stderr, fmt, ap);
    }
}

static uint16_t get_sp(const avr_t *avr)
{
    return (uint16_t)(avr->data[SPL_ADDR] | (avr->data[SPH_ADDR] << 8));
}

static void on_gpior0(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
    qahrs_avrsim_t *s = param;
    avr->data[addr] = v; /* a registered write callback replaces the default store */
    if (v == QAHRS_AVRSIM_CMD_CALIBRATE) {
        s->overhead = (uint32_t)s->last_raw; /* the empty interval just measured */
        memset(&s->st, 0, sizeof s->st);
        return;
    }
    s->code = v;
    s->stop = 1;
}

static void on_gpior1(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
    qahrs_avrsim_t *s = param;
    avr->data[addr] = v;
    s->start_cycle = avr->cycle; /* cycle at the start of the OUT */
    s->start_sp = get_sp(avr);
    s->in_interval = 1;
    if (s->paint && s->heap_start && s->start_sp >= s->heap_start) {
        memset(avr->data + s->heap_start, PAINT, (size_t)s->start_sp - s->heap_start + 1);
    }
}

static void on_gpior2(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
    qahrs_avrsim_t *s = param;
    avr->data[addr] = v;
    if (!s->in_interval) {
        return;
    }
    s->in_interval = 0;
    uint64_t raw = avr->cycle - s->start_cycle;
    s->last_raw = raw;
    uint64_t c = raw >= s->overhead ? raw - s->overhead : 0;
    s->st.last = c;
    if (s->st.count == 0 || c < s->st.min) {
        s->st.min = c;
    }
    if (c > s->st.max) {
        s->st.max = c;
    }
    s->st.sum += c;
    s->st.count++;
    if (s->paint && s->heap_start && s->start_sp >= s->heap_start) {
        uint32_t a = s->heap_start;
        while (a <= s->start_sp && avr->data[a] == PAINT) {
            a++;
        }
        uint32_t depth = a <= s->start_sp ? (uint32_t)s->start_sp - a + 1 : 0;
        if (depth > s->st.stack_max) {
            s->st.stack_max = depth;
        }
    }
}

static void on_uart(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    qahrs_avrsim_t *s = param;
    if (s->uart_len + 2 > s->uart_cap) {
        size_t cap = s->uart_cap ? s->uart_cap * 2 : 256;
        char *p = realloc(s->uart, cap);
        if (!p) {
            return;
        }
        s->uart = p;
        s->uart_cap = cap;
    }
    s->uart[s->uart_len++] = (char)value;
    s->uart[s->uart_len] = '\0';
}

static void no_sleep(avr_t *avr, avr_cycle_count_t how_long)
{
    (void)avr;
    (void)how_long; /* simulated time only: never sleep in real time */
}

static int load_symbols(qahrs_avrsim_t *s, const char *path)
{
    if (elf_version(EV_CURRENT) == EV_NONE) {
        return -1;
    }
    int fd = open(path, O_RDONLY);
    if (fd < 0) {
        return -1;
    }
    Elf *e = elf_begin(fd, ELF_C_READ, NULL);
    int rc = -1;
    Elf_Scn *scn = NULL;
    while (e && (scn = elf_nextscn(e, scn)) != NULL) {
        GElf_Shdr sh;
        if (!gelf_getshdr(scn, &sh) || sh.sh_type != SHT_SYMTAB) {
            continue;
        }
        Elf_Data *d = elf_getdata(scn, NULL);
        size_t n = sh.sh_entsize ? sh.sh_size / sh.sh_entsize : 0;
        s->syms = calloc(n ? n : 1, sizeof *s->syms);
        if (!s->syms || !d) {
            break;
        }
        for (size_t i = 0; i < n; i++) {
            GElf_Sym sym;
            if (!gelf_getsym(d, (int)i, &sym)) {
                continue;
            }
            const char *nm = elf_strptr(e, sh.sh_link, sym.st_name);
            int t = GELF_ST_TYPE(sym.st_info);
            if (!nm || !*nm || (t != STT_OBJECT && t != STT_FUNC && t != STT_NOTYPE)) {
                continue;
            }
            sym_t *o = &s->syms[s->nsyms++];
            o->name = strdup(nm);
            o->size = (uint32_t)sym.st_size;
            if (sym.st_value >= 0x800000 && sym.st_value < 0x810000) {
                o->addr = (uint32_t)(sym.st_value - 0x800000);
                o->is_ram = 1;
            } else {
                o->addr = (uint32_t)sym.st_value;
                o->is_ram = 0;
            }
            o->is_label = !o->is_ram && o->size == 0 && nm[0] != '.' &&
                          GELF_ST_BIND(sym.st_info) == STB_LOCAL && t != STT_OBJECT &&
                          sym.st_shndx != SHN_UNDEF && sym.st_shndx < SHN_LORESERVE;
        }
        rc = 0;
        break;
    }
    if (e) {
        elf_end(e);
    }
    close(fd);
    return rc;
}

qahrs_avrsim_t *qahrs_avrsim_open(const char *elf_path, const char *mmcu, uint32_t freq_hz)
{
    static elf_firmware_t fw; /* large; simavr copies what it needs */
    memset(&fw, 0, sizeof fw);
    avr_global_logger_set(quiet_logger);

    /* simavr's ELF loader prints "Loaded ..." lines on stdout: send them to /dev/null. */
    fflush(stdout);
    int saved = dup(STDOUT_FILENO);
    int devnull = open("/dev/null", O_WRONLY);
    if (saved >= 0 && devnull >= 0) {
        dup2(devnull, STDOUT_FILENO);
    }
    int rc = elf_read_firmware(elf_path, &fw);
    fflush(stdout);
    if (saved >= 0) {
        dup2(saved, STDOUT_FILENO);
        close(saved);
    }
    if (devnull >= 0) {
        close(devnull);
    }
    if (rc != 0) {
        fprintf(stderr, "qahrs_avrsim: cannot read ELF '%s'\n", elf_path);
        return NULL;
    }
    const char *part = mmcu ? mmcu : (fw.mmcu[0] ? fw.mmcu : "atmega328p");
    avr_t *avr = avr_make_mcu_by_name(part);
    if (!avr) {
        fprintf(stderr, "qahrs_avrsim: unknown part '%s'\n", part);
        free(fw.flash);
        free(fw.eeprom);
        return NULL;
    }
    qahrs_avrsim_t *s = calloc(1, sizeof *s);
    if (!s) {
        return NULL;
    }
    s->avr = avr;
    avr_init(avr);
    avr->frequency = freq_hz ? freq_hz : (fw.frequency ? fw.frequency : 16000000u);
    avr->sleep = no_sleep;
    avr->log = LOG_ERROR;
    avr_load_firmware(avr, &fw);
    free(fw.flash);
    fw.flash = NULL;
    free(fw.eeprom);
    fw.eeprom = NULL;
    /* fw.symbol is left alone: a tracing build of simavr keeps pointers into it. */

    if (load_symbols(s, elf_path) != 0) {
        fprintf(stderr, "qahrs_avrsim: no symbol table in '%s'\n", elf_path);
    }
    /* Lowest paintable byte: end of .bss/.noinit (__heap_start exists only when malloc is linked). */
    static const char *const ends[] = {"__heap_start", "__noinit_end", "_end", "__bss_end"};
    for (size_t i = 0; i < sizeof ends / sizeof ends[0]; i++) {
        uint32_t a;
        int ram = 0;
        if (qahrs_avrsim_symbol(s, ends[i], &a, NULL, &ram) == 0 && ram && a > s->heap_start) {
            s->heap_start = a;
        }
    }
    avr_register_io_write(avr, GPIOR0_ADDR, on_gpior0, s);
    avr_register_io_write(avr, GPIOR1_ADDR, on_gpior1, s);
    avr_register_io_write(avr, GPIOR2_ADDR, on_gpior2, s);

    uint32_t flags = 0;
    avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
    flags &= ~(uint32_t)AVR_UART_FLAG_STDIO;
    avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
    avr_irq_t *irq = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT);
    if (irq) {
        avr_irq_register_notify(irq, on_uart, s);
    }
    return s;
}

void qahrs_avrsim_close(qahrs_avrsim_t *s)
{
    if (!s) {
        return;
    }
    avr_terminate(s->avr);
    free(s->avr);
    for (size_t i = 0; i < s->nsyms; i++) {
        free(s->syms[i].name);
    }
    free(s->syms);
    free(s->fn);
    free(s->uart);
    free(s);
}

static struct fn *fn_at(qahrs_avrsim_t *s, uint32_t pc)
{
    size_t lo = 0, hi = s->nfn;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (s->fn[mid].addr <= pc) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    if (lo == 0) {
        return NULL;
    }
    struct fn *f = &s->fn[lo - 1];
    if (pc < f->addr + (f->size ? f->size : 2)) {
        return f;
    }
    /* past the end of a local routine: the function around it (the nearest enclosing one) */
    for (size_t j = lo - 1, k = 0; j-- > 0 && k < 64; k++) {
        if (pc < s->fn[j].addr + s->fn[j].size) {
            return &s->fn[j];
        }
    }
    return NULL;
}

static int fn_cmp(const void *a, const void *b)
{
    const struct fn *x = a, *y = b;
    return x->addr < y->addr ? -1 : x->addr > y->addr;
}

void qahrs_avrsim_profile(qahrs_avrsim_t *s, int enable)
{
    s->profile = enable;
    if (enable && !s->fn) {
        s->fn = calloc(s->nsyms ? s->nsyms : 1, sizeof *s->fn);
        if (!s->fn) {
            s->profile = 0;
            return;
        }
        for (size_t i = 0; i < s->nsyms; i++) {
            if (!s->syms[i].is_ram && (s->syms[i].size > 0 || s->syms[i].is_label)) {
                s->fn[s->nfn].addr = s->syms[i].addr;
                s->fn[s->nfn].size = s->syms[i].size;
                s->fn[s->nfn].name = s->syms[i].name;
                s->nfn++;
            }
        }
        qsort(s->fn, s->nfn, sizeof *s->fn, fn_cmp);
        /* Local routines (size 0: `rcall` targets in the asm kernels) reach up to the next symbol
         * or the end of the function they sit in; one at a function's own address is dropped. */
        size_t w = 0;
        for (size_t i = 0; i < s->nfn; i++) {
            struct fn f = s->fn[i];
            if (f.size == 0) {
                uint32_t end = f.addr + 2;
                int dup = 0;
                for (size_t j = i + 1; j < s->nfn; j++) {
                    if (s->fn[j].addr > f.addr) {
                        end = s->fn[j].addr;
                        break;
                    }
                    dup |= s->fn[j].size > 0;
                }
                for (size_t j = 0; j < w; j++) {
                    const struct fn *g = &s->fn[j];
                    if (g->size > 0 && g->addr == f.addr) {
                        dup = 1;
                    } else if (g->size > 0 && g->addr < f.addr && f.addr < g->addr + g->size &&
                               g->addr + g->size < end) {
                        end = g->addr + g->size;
                    }
                }
                if (dup) {
                    continue;
                }
                f.size = end > f.addr ? end - f.addr : 2;
            }
            s->fn[w++] = f;
        }
        s->nfn = w;
    }
    for (size_t i = 0; i < s->nfn; i++) {
        s->fn[i].cycles = s->fn[i].calls = 0;
    }
}

size_t qahrs_avrsim_profile_get(const qahrs_avrsim_t *s, qahrs_avrsim_fnprof_t *out, size_t max)
{
    size_t n = 0;
    for (size_t i = 0; i < s->nfn && n < max; i++) {
        if (s->fn[i].cycles || s->fn[i].calls) {
            out[n].name = s->fn[i].name;
            out[n].self_cycles = s->fn[i].cycles;
            out[n].calls = s->fn[i].calls;
            n++;
        }
    }
    return n;
}

qahrs_avrsim_status_t qahrs_avrsim_run(qahrs_avrsim_t *s, uint64_t max_cycles, uint8_t *code)
{
    if (!s) {
        return QAHRS_AVRSIM_ERROR;
    }
    avr_t *avr = s->avr;
    uint64_t end = avr->cycle + max_cycles;
    s->stop = 0;
    for (;;) {
        uint32_t pc = avr->pc;
        uint64_t c0 = avr->cycle;
        int in = s->in_interval;
        int st = avr_run(avr);
        if (s->profile && in) {
            struct fn *f = fn_at(s, pc);
            if (f) {
                f->cycles += avr->cycle - c0;
                f->calls += pc == f->addr;
            }
        }
        if (s->stop) {
            if (code) {
                *code = s->code;
            }
            return s->code == QAHRS_AVRSIM_CMD_DONE ? QAHRS_AVRSIM_DONE : QAHRS_AVRSIM_COMMAND;
        }
        if (st == cpu_Done) {
            return QAHRS_AVRSIM_DONE;
        }
        if (st == cpu_Crashed) {
            return QAHRS_AVRSIM_CRASHED;
        }
        if (avr->cycle >= end) {
            return QAHRS_AVRSIM_TIMEOUT;
        }
    }
}

int qahrs_avrsim_expect(qahrs_avrsim_t *s, uint64_t max_cycles, uint8_t code)
{
    uint8_t got = 0;
    qahrs_avrsim_status_t st = qahrs_avrsim_run(s, max_cycles, &got);
    if (st == QAHRS_AVRSIM_COMMAND && got == code) {
        return 0;
    }
    if (st == QAHRS_AVRSIM_DONE && code == QAHRS_AVRSIM_CMD_DONE) {
        return 0;
    }
    static const char *names[] = {"?", "command", "done", "timeout (firmware hung?)", "crashed"};
    fprintf(stderr, "qahrs_avrsim: expected command 0x%02x, got %s (code 0x%02x) at cycle %llu\n",
            code, (st >= 1 && st <= 4) ? names[st] : "error", got,
            (unsigned long long)qahrs_avrsim_cycles(s));
    return -1;
}

uint64_t qahrs_avrsim_cycles(const qahrs_avrsim_t *s)
{
    return s->avr->cycle;
}

uint32_t qahrs_avrsim_overhead(const qahrs_avrsim_t *s)
{
    return s->overhead;
}

void qahrs_avrsim_stats(const qahrs_avrsim_t *s, qahrs_avrsim_stats_t *out)
{
    *out = s->st;
}

void qahrs_avrsim_stats_reset(qahrs_avrsim_t *s)
{
    memset(&s->st, 0, sizeof s->st);
}

void qahrs_avrsim_paint_stack(qahrs_avrsim_t *s, int enable)
{
    s->paint = enable;
}

int qahrs_avrsim_symbol(const qahrs_avrsim_t *s, const char *name, uint32_t *addr, uint32_t *size,
                        int *is_ram)
{
    for (size_t i = 0; i < s->nsyms; i++) {
        if (strcmp(s->syms[i].name, name) == 0) {
            if (addr) {
                *addr = s->syms[i].addr;
            }
            if (size) {
                *size = s->syms[i].size;
            }
            if (is_ram) {
                *is_ram = s->syms[i].is_ram;
            }
            return 0;
        }
    }
    return -1;
}

static int ram_sym(const qahrs_avrsim_t *s, const char *name, size_t offset, size_t n,
                   uint32_t *addr)
{
    uint32_t a, sz;
    int ram;
    if (qahrs_avrsim_symbol(s, name, &a, &sz, &ram) != 0 || !ram) {
        fprintf(stderr, "qahrs_avrsim: no SRAM symbol '%s'\n", name);
        return -1;
    }
    if (offset + n > sz) {
        fprintf(stderr, "qahrs_avrsim: access %zu+%zu beyond '%s' (%u bytes)\n", offset, n, name,
                (unsigned)sz);
        return -1;
    }
    *addr = a + (uint32_t)offset;
    return 0;
}

int qahrs_avrsim_read_ram(const qahrs_avrsim_t *s, uint32_t addr, void *buf, size_t n)
{
    if ((size_t)addr + n > (size_t)s->avr->ramend + 1) {
        return -1;
    }
    memcpy(buf, s->avr->data + addr, n);
    return 0;
}

int qahrs_avrsim_write_ram(qahrs_avrsim_t *s, uint32_t addr, const void *buf, size_t n)
{
    if ((size_t)addr + n > (size_t)s->avr->ramend + 1) {
        return -1;
    }
    memcpy(s->avr->data + addr, buf, n);
    return 0;
}

int qahrs_avrsim_read_sym(const qahrs_avrsim_t *s, const char *name, size_t offset, void *buf,
                          size_t n)
{
    uint32_t a;
    if (ram_sym(s, name, offset, n, &a) != 0) {
        return -1;
    }
    return qahrs_avrsim_read_ram(s, a, buf, n);
}

int qahrs_avrsim_write_sym(qahrs_avrsim_t *s, const char *name, size_t offset, const void *buf,
                           size_t n)
{
    uint32_t a;
    if (ram_sym(s, name, offset, n, &a) != 0) {
        return -1;
    }
    return qahrs_avrsim_write_ram(s, a, buf, n);
}

const char *qahrs_avrsim_uart(const qahrs_avrsim_t *s, size_t *len)
{
    if (len) {
        *len = s->uart_len;
    }
    return s->uart ? s->uart : "";
}

void qahrs_avrsim_uart_clear(qahrs_avrsim_t *s)
{
    s->uart_len = 0;
    if (s->uart) {
        s->uart[0] = '\0';
    }
}

uint16_t qahrs_avrsim_sp(const qahrs_avrsim_t *s)
{
    return get_sp(s->avr);
}

int qahrs_avrsim_parse_expect_kernels(const char *arg, int *expect)
{
    if (strcmp(arg, "--expect-kernels=1") == 0) {
        *expect = 1;
    } else if (strcmp(arg, "--expect-kernels=0") == 0) {
        *expect = 0;
    } else {
        return -1;
    }
    return 0;
}

int qahrs_avrsim_check_kernels(const qahrs_avrsim_t *s, int expect, const char *elf_path)
{
    uint8_t k = 0xff;
    if (qahrs_avrsim_read_sym(s, "g_kernels", 0, &k, 1) != 0) {
        fprintf(stderr, "firmware %s: no g_kernels symbol\n", elf_path);
        return -1;
    }
    printf("firmware %s: %s\n", elf_path,
           k ? "AVR assembly kernels (QAHRS_AVR_KERNELS)" : "portable C (no kernels built)");
    if (expect >= 0 && k != expect) {
        fprintf(stderr, "FAIL: firmware built %s the AVR kernels, the build expects %s them\n",
                k ? "with" : "without", expect ? "with" : "without");
        return -1;
    }
    return 0;
}
