/* Virtual LSM9DS1 on libsimavr: see vlsm9ds1.h. */
#define _POSIX_C_SOURCE 200809L
#include "vlsm9ds1.h"

#include <fcntl.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <avr_eeprom.h>
#include <avr_ioport.h>
#include <avr_spi.h>
#include <avr_uart.h>
#include <sim_avr.h>
#include <sim_elf.h>
#include <sim_io.h>
#include <sim_irq.h>

#define CS_AG_PIN 2    /* PB2 */
#define CS_M_PIN  1    /* PB1 */
#define SPCR_ADDR 0x4C /* data-space addresses on the ATmega48/88/168/328 */
#define SPSR_ADDR 0x4D
#define PI        3.14159265358979323846

enum { DIE_NONE = -1, DIE_AG = 0, DIE_M = 1 };

struct vlsm9ds1 {
    avr_t *avr;
    vlsm9ds1_options_t opt;
    avr_irq_t *spi_in;
    avr_irq_t *uart_in;
    /* register files */
    uint8_t ag[128];
    uint8_t m[64];
    /* SPI transaction */
    int cs_ag_high, cs_m_high;
    int die;
    unsigned idx;
    uint8_t addr;
    int read, ms;
    uint64_t bytes;
    uint32_t violations;
    uint8_t spcr, spsr; /* SPI control/status at the last byte */
    /* sample timing */
    int powered;                  /* CTRL_REG1_G ODR != 0 seen */
    double t_first_on;            /* sim time the gyro was first switched on */
    double t_on;                  /* sim time of the current ODR epoch */
    double odr;                   /* Hz, 0 = power-down */
    long k_gyro, k_accel, k_temp; /* last sample index latched per output */
    long k_mag;
    /* trajectory */
    const qahrs_sim_sample_t *traj;
    size_t ntraj;
    double traj_rate;
    /* served log */
    long *served;
    size_t nserved, cap_served;
    /* UART */
    char *uart;
    size_t uart_len, uart_cap;
    char *tx;
    size_t tx_len, tx_pos;
    int tx_timer;
};

void vlsm9ds1_default_options(vlsm9ds1_options_t *o)
{
    memset(o, 0, sizeof *o);
    o->whoami_ag = 0x68;
    o->whoami_m = 0x3D;
    o->temp_c = 30.0;
    o->odr_scale = 1.0;
}

/* ---- register file ---- */

static void reset_ag(vlsm9ds1_t *v)
{
    memset(v->ag, 0, sizeof v->ag);
    v->ag[0x0F] = v->opt.whoami_ag;
    v->ag[0x1E] = 0x38;
    v->ag[0x1F] = 0x38;
    v->ag[0x22] = 0x04;
    v->odr = 0;
}

static void reset_m(vlsm9ds1_t *v)
{
    memset(v->m, 0, sizeof v->m);
    v->m[0x0F] = v->opt.whoami_m;
    v->m[0x20] = 0x10;
    v->m[0x22] = 0x03;
    v->m[0x30] = 0x08;
}

static double now_s(const vlsm9ds1_t *v)
{
    return (double)v->avr->cycle / (double)v->avr->frequency;
}

static double odr_hz(unsigned code)
{
    static const double t[8] = {0, 14.9, 59.5, 119, 238, 476, 952, 0};
    return t[code & 7u];
}

static double mag_odr_hz(const vlsm9ds1_t *v)
{
    static const double t[8] = {0.625, 1.25, 2.5, 5, 10, 20, 40, 80};
    if ((v->m[0x22] & 0x03u) != 0) {
        return 0; /* single-shot / power-down: not modelled as producing data */
    }
    return t[(v->m[0x20] >> 2) & 7u];
}

/* AG sample index available now (-1 before the first sample). */
static long ag_index_now(const vlsm9ds1_t *v)
{
    if (v->odr <= 0) {
        return -1;
    }
    return (long)floor((now_s(v) - v->t_on) * v->odr);
}

static long mag_index_now(const vlsm9ds1_t *v)
{
    double r = mag_odr_hz(v);
    if (!v->powered || r <= 0) {
        return -1;
    }
    return (long)floor((now_s(v) - v->t_first_on) * r);
}

static const qahrs_sim_sample_t *sample_at(const vlsm9ds1_t *v, double tau, long *index)
{
    long i;
    if (v->ntraj == 0) {
        *index = -1;
        return NULL;
    }
    i = (long)floor(tau * v->traj_rate + 0.5);
    if (i < 0) {
        i = 0;
    }
    if ((size_t)i >= v->ntraj) {
        i = (long)v->ntraj - 1;
    }
    *index = i;
    return &v->traj[i];
}

static void put16(uint8_t *p, double counts)
{
    long c = lround(counts);
    if (c > 32767) {
        c = 32767;
    }
    if (c < -32768) {
        c = -32768;
    }
    p[0] = (uint8_t)((uint16_t)(int16_t)c & 0xFFu);
    p[1] = (uint8_t)((uint16_t)(int16_t)c >> 8);
}

static double gyro_lsb_rad(const vlsm9ds1_t *v)
{
    static const double mdps[4] = {8.75, 17.5, 0 /* n/a */, 70.0};
    double s = mdps[(v->ag[0x10] >> 3) & 3u];
    return (s > 0 ? s : 8.75) * 1e-3 * PI / 180.0;
}

static double accel_lsb_g(const vlsm9ds1_t *v)
{
    static const double mg[4] = {0.061, 0.732, 0.122, 0.244};
    return mg[(v->ag[0x20] >> 3) & 3u] * 1e-3;
}

static double mag_lsb_gauss(const vlsm9ds1_t *v)
{
    static const double mgs[4] = {0.14, 0.29, 0.43, 0.58};
    return mgs[(v->m[0x21] >> 5) & 3u] * 1e-3;
}

static void log_served(vlsm9ds1_t *v, long index)
{
    if (v->nserved == v->cap_served) {
        size_t cap = v->cap_served ? v->cap_served * 2 : 4096;
        long *p = realloc(v->served, cap * sizeof *p);
        if (!p) {
            return;
        }
        v->served = p;
        v->cap_served = cap;
    }
    v->served[v->nserved++] = index;
}

/* Block data update: the output registers are loaded when a read of them starts. */
static void latch(vlsm9ds1_t *v, int die, uint8_t addr)
{
    long idx;
    if (die == DIE_AG && addr >= 0x18 && addr <= 0x1D) {
        long k = ag_index_now(v);
        const qahrs_sim_sample_t *s;
        if (k < 0) {
            return;
        }
        s = sample_at(v, v->t_on + (double)k / v->odr - v->t_first_on, &idx);
        if (addr == 0x18) {
            log_served(v, s ? idx : -1);
        }
        v->k_gyro = k;
        if (s) {
            for (int i = 0; i < 3; i++) {
                put16(&v->ag[0x18 + 2 * i], s->gyro[i] / gyro_lsb_rad(v));
            }
        }
    } else if (die == DIE_AG && addr >= 0x28 && addr <= 0x2D) {
        long k = ag_index_now(v);
        const qahrs_sim_sample_t *s;
        if (k < 0) {
            return;
        }
        s = sample_at(v, v->t_on + (double)k / v->odr - v->t_first_on, &idx);
        v->k_accel = k;
        if (s) {
            for (int i = 0; i < 3; i++) {
                put16(&v->ag[0x28 + 2 * i], s->accel[i] / accel_lsb_g(v));
            }
        }
    } else if (die == DIE_AG && (addr == 0x15 || addr == 0x16)) {
        v->k_temp = ag_index_now(v);
        put16(&v->ag[0x15], (v->opt.temp_c - 25.0) * 16.0);
    } else if (die == DIE_M && addr >= 0x28 && addr <= 0x2D) {
        long k = mag_index_now(v);
        const qahrs_sim_sample_t *s;
        double lsb = mag_lsb_gauss(v);
        if (k < 0) {
            return;
        }
        if (v->opt.mag_sync && v->k_gyro >= 0 && v->odr > 0) {
            s = sample_at(v, v->t_on + (double)v->k_gyro / v->odr - v->t_first_on, &idx);
        } else {
            s = sample_at(v, (double)k / mag_odr_hz(v), &idx);
        }
        v->k_mag = k;
        if (s) {
            /* accel/gyro frame -> magnetometer die frame: X reversed (datasheet figure 1) */
            const double die_g[3] = {-s->mag[0], s->mag[1], s->mag[2]};
            for (int i = 0; i < 3; i++) {
                int16_t off = (int16_t)(v->m[0x05 + 2 * i] | (v->m[0x06 + 2 * i] << 8));
                put16(&v->m[0x28 + 2 * i], floor(die_g[i] / lsb + 0.5) - off);
            }
        }
    }
}

static uint8_t read_reg(vlsm9ds1_t *v, int die, uint8_t addr)
{
    if (die == DIE_AG) {
        if (addr == 0x17 || addr == 0x27) {
            long k = ag_index_now(v);
            uint8_t st = 0;
            if (k > v->k_accel) {
                st |= 0x01;
            }
            if (k > v->k_gyro) {
                st |= 0x02;
            }
            if (k > v->k_temp) {
                st |= 0x04;
            }
            return st;
        }
        return v->ag[addr & 0x7Fu];
    }
    if (addr == 0x27) {
        return mag_index_now(v) > v->k_mag ? 0x0F : 0x00;
    }
    return v->m[addr & 0x3Fu];
}

static void write_reg(vlsm9ds1_t *v, int die, uint8_t addr, uint8_t val)
{
    if (die == DIE_AG) {
        addr &= 0x7Fu;
        if (addr == 0x0F || addr == 0x17 || addr == 0x27 || (addr >= 0x15 && addr <= 0x1D) ||
            (addr >= 0x28 && addr <= 0x2D)) {
            return; /* read-only registers ignore writes */
        }
        if (addr == 0x22 && (val & 0x01u)) {
            reset_ag(v); /* SW_RESET: registers to defaults, the bit clears itself */
            return;
        }
        v->ag[addr] = val;
        if (addr == 0x10) {
            /* the part's own oscillator: the real rate is the nominal one times odr_scale */
            double r = odr_hz(val >> 5) * (v->opt.odr_scale > 0 ? v->opt.odr_scale : 1.0);
            if (r != v->odr) {
                v->odr = r;
                v->t_on = now_s(v);
                v->k_gyro = v->k_accel = v->k_temp = -1;
                if (r > 0 && !v->powered) {
                    v->powered = 1;
                    v->t_first_on = v->t_on;
                }
            }
        }
    } else {
        addr &= 0x3Fu;
        if (addr == 0x0F || addr == 0x27 || (addr >= 0x28 && addr <= 0x2D)) {
            return;
        }
        if (addr == 0x21 && (val & 0x04u)) {
            reset_m(v);
            v->m[0x21] = (uint8_t)(val & ~0x0Cu);
            return;
        }
        v->m[addr] = addr == 0x21 ? (uint8_t)(val & ~0x0Cu) : val;
    }
}

/* ---- simavr hooks ---- */

static void on_spi_byte(struct avr_irq_t *irq, uint32_t value, void *param)
{
    vlsm9ds1_t *v = param;
    uint8_t mosi = (uint8_t)value, miso = 0xFF;
    (void)irq;
    v->bytes++;
    /* The LSM9DS1 wants SPI mode 3 (clock idles high, data sampled on the rising edge), MSB
     * first, and at most 10 MHz: anything else is a protocol violation. */
    v->spcr = v->avr->data[SPCR_ADDR];
    v->spsr = v->avr->data[SPSR_ADDR];
    if ((v->spcr & 0x5Cu) != 0x5Cu || (v->spcr & 0x20u) != 0) { /* SPE MSTR CPOL CPHA, !DORD */
        v->violations++;
    }
    if (v->opt.absent || v->die == DIE_NONE) {
        avr_raise_irq(v->spi_in, 0xFF);
        return;
    }
    if (v->idx == 0) {
        v->read = (mosi & 0x80u) != 0;
        if (v->die == DIE_AG) {
            v->addr = mosi & 0x7Fu;
            v->ms = 0;
        } else {
            v->addr = mosi & 0x3Fu;
            v->ms = (mosi & 0x40u) != 0;
        }
        if (v->read) {
            latch(v, v->die, v->addr);
        }
    } else {
        if (v->read) {
            miso = read_reg(v, v->die, v->addr);
        } else {
            write_reg(v, v->die, v->addr, mosi);
        }
        if (v->die == DIE_AG) {
            if (v->ag[0x22] & 0x04u) {
                v->addr = (uint8_t)((v->addr + 1u) & 0x7Fu);
            }
        } else if (v->ms) {
            v->addr = (uint8_t)((v->addr + 1u) & 0x3Fu);
        }
    }
    v->idx++;
    avr_raise_irq(v->spi_in, miso);
}

static void select_update(vlsm9ds1_t *v)
{
    int d = DIE_NONE;
    if (!v->cs_ag_high && !v->cs_m_high) {
        v->violations++; /* both selected: a real bus would have two drivers on MISO */
    } else if (!v->cs_ag_high) {
        d = DIE_AG;
    } else if (!v->cs_m_high) {
        d = DIE_M;
    }
    if (d != v->die) {
        v->die = d;
        v->idx = 0;
    }
}

static void on_cs_ag(struct avr_irq_t *irq, uint32_t value, void *param)
{
    vlsm9ds1_t *v = param;
    (void)irq;
    v->cs_ag_high = value != 0;
    select_update(v);
}

static void on_cs_m(struct avr_irq_t *irq, uint32_t value, void *param)
{
    vlsm9ds1_t *v = param;
    (void)irq;
    v->cs_m_high = value != 0;
    select_update(v);
}

static void on_uart(struct avr_irq_t *irq, uint32_t value, void *param)
{
    vlsm9ds1_t *v = param;
    (void)irq;
    if (v->uart_len + 2 > v->uart_cap) {
        size_t cap = v->uart_cap ? v->uart_cap * 2 : 4096;
        char *p = realloc(v->uart, cap);
        if (!p) {
            return;
        }
        v->uart = p;
        v->uart_cap = cap;
    }
    v->uart[v->uart_len++] = (char)value;
    v->uart[v->uart_len] = '\0';
    if (v->opt.echo_uart) {
        putchar((int)(value & 0xFFu));
    }
}

static avr_cycle_count_t uart_feed(struct avr_t *avr, avr_cycle_count_t when, void *param)
{
    vlsm9ds1_t *v = param;
    (void)avr;
    if (v->tx_pos >= v->tx_len) {
        v->tx_timer = 0;
        return 0;
    }
    avr_raise_irq(v->uart_in, (uint8_t)v->tx[v->tx_pos++]);
    return when + v->avr->frequency / 1000u;
}

static void quiet_log(avr_t *avr, const int level, const char *fmt, va_list ap)
{
    (void)avr;
    if (level <= LOG_ERROR) {
        vfprintf(stderr, fmt, ap);
    }
}

static void no_sleep(avr_t *avr, avr_cycle_count_t how_long)
{
    (void)avr;
    (void)how_long; /* simulated time only */
}

vlsm9ds1_t *vlsm9ds1_open(const char *elf, const vlsm9ds1_options_t *o)
{
    static elf_firmware_t fw;
    vlsm9ds1_t *v;
    avr_t *avr;
    int saved, devnull, rc;
    uint32_t flags = 0;
    memset(&fw, 0, sizeof fw);
    avr_global_logger_set(quiet_log);
    /* the ELF loader prints on stdout */
    fflush(stdout);
    saved = dup(STDOUT_FILENO);
    devnull = open("/dev/null", O_WRONLY);
    if (saved >= 0 && devnull >= 0) {
        dup2(devnull, STDOUT_FILENO);
    }
    rc = elf_read_firmware(elf, &fw);
    fflush(stdout);
    if (saved >= 0) {
        dup2(saved, STDOUT_FILENO);
        close(saved);
    }
    if (devnull >= 0) {
        close(devnull);
    }
    if (rc != 0) {
        fprintf(stderr, "vlsm9ds1: cannot read ELF '%s'\n", elf);
        return NULL;
    }
    avr = avr_make_mcu_by_name(fw.mmcu[0] ? fw.mmcu : "atmega328p");
    if (!avr) {
        fprintf(stderr, "vlsm9ds1: unknown part\n");
        return NULL;
    }
    v = calloc(1, sizeof *v);
    if (!v) {
        return NULL;
    }
    vlsm9ds1_default_options(&v->opt);
    if (o) {
        v->opt = *o;
    }
    v->avr = avr;
    if (v->opt.flash_bytes > (uint32_t)avr->flashend + 1u && v->opt.flash_bytes <= 0x10000u) {
        avr->flashend = v->opt.flash_bytes - 1u; /* before avr_init, which allocates the flash */
    }
    avr_init(avr);
    avr->frequency = fw.frequency ? fw.frequency : 16000000u;
    avr->sleep = no_sleep;
    avr->log = LOG_ERROR;
    avr_load_firmware(avr, &fw);
    free(fw.flash);
    fw.flash = NULL;
    free(fw.eeprom);
    fw.eeprom = NULL;

    reset_ag(v);
    reset_m(v);
    v->die = DIE_NONE;
    v->cs_ag_high = v->cs_m_high = 1;
    v->k_gyro = v->k_accel = v->k_temp = v->k_mag = -1;

    v->spi_in = avr_io_getirq(avr, AVR_IOCTL_SPI_GETIRQ(0), SPI_IRQ_INPUT);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_SPI_GETIRQ(0), SPI_IRQ_OUTPUT),
                            on_spi_byte, v);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), CS_AG_PIN), on_cs_ag,
                            v);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), CS_M_PIN), on_cs_m, v);

    avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
    flags &= ~(uint32_t)AVR_UART_FLAG_STDIO;
    avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
    v->uart_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
                            on_uart, v);
    return v;
}

void vlsm9ds1_close(vlsm9ds1_t *v)
{
    if (!v) {
        return;
    }
    avr_terminate(v->avr);
    free(v->avr);
    free(v->served);
    free(v->uart);
    free(v->tx);
    free(v);
}

void vlsm9ds1_set_trajectory(vlsm9ds1_t *v, const qahrs_sim_sample_t *s, size_t n, double rate_hz)
{
    v->traj = s;
    v->ntraj = n;
    v->traj_rate = rate_hz;
}

void vlsm9ds1_send(vlsm9ds1_t *v, const char *text)
{
    size_t n = strlen(text);
    char *p = realloc(v->tx, v->tx_len + n + 1);
    if (!p) {
        return;
    }
    v->tx = p;
    memcpy(v->tx + v->tx_len, text, n + 1);
    v->tx_len += n;
    if (!v->tx_timer) {
        v->tx_timer = 1;
        avr_cycle_timer_register(v->avr, v->avr->frequency / 1000u, uart_feed, v);
    }
}

int vlsm9ds1_run(vlsm9ds1_t *v, double t_s)
{
    avr_cycle_count_t target = (avr_cycle_count_t)(t_s * (double)v->avr->frequency);
    while (v->avr->cycle < target) {
        int st = avr_run(v->avr);
        if (st == cpu_Done || st == cpu_Crashed) {
            return -1;
        }
    }
    return 0;
}

int vlsm9ds1_run_until(vlsm9ds1_t *v, const char *needle, size_t from, double t_max_s)
{
    for (;;) {
        double t = vlsm9ds1_time(v) + 0.01;
        if (v->uart && v->uart_len > from && strstr(v->uart + from, needle)) {
            return 1;
        }
        if (t > t_max_s) {
            return 0;
        }
        if (vlsm9ds1_run(v, t) != 0) {
            return -1;
        }
    }
}

double vlsm9ds1_time(const vlsm9ds1_t *v)
{
    return now_s(v);
}

const char *vlsm9ds1_uart(const vlsm9ds1_t *v, size_t *len)
{
    if (len) {
        *len = v->uart_len;
    }
    return v->uart ? v->uart : "";
}

size_t vlsm9ds1_gyro_reads(const vlsm9ds1_t *v)
{
    return v->nserved;
}

long vlsm9ds1_served(const vlsm9ds1_t *v, size_t n)
{
    return n >= 1 && n <= v->nserved ? v->served[n - 1] : -1;
}

uint8_t vlsm9ds1_avr_data(const vlsm9ds1_t *v, uint16_t addr)
{
    return addr <= v->avr->ramend ? v->avr->data[addr] : 0;
}

int vlsm9ds1_eeprom(vlsm9ds1_t *v, uint16_t addr, uint8_t *buf, uint16_t n, int write)
{
    /* the EEPROM module's own bytes (its AVR_IOCTL_EEPROM_GET/SET refuse every request in
     * libsimavr 1.6): found by its kind in the MCU's list of I/O modules */
    for (avr_io_t *io = v->avr->io_port; io != NULL; io = io->next) {
        if (io->kind != NULL && strcmp(io->kind, "eeprom") == 0) {
            avr_eeprom_t *e = (avr_eeprom_t *)io;
            if (e->eeprom == NULL || (uint32_t)addr + n > e->size) {
                return -1;
            }
            if (write) {
                memcpy(e->eeprom + addr, buf, n);
            } else {
                memcpy(buf, e->eeprom + addr, n);
            }
            return 0;
        }
    }
    return -1;
}

uint8_t vlsm9ds1_reg(const vlsm9ds1_t *v, int die, uint8_t reg)
{
    return die == DIE_AG ? v->ag[reg & 0x7Fu] : v->m[reg & 0x3Fu];
}

void vlsm9ds1_bus_stats(const vlsm9ds1_t *v, uint64_t *bytes, uint32_t *violations)
{
    if (bytes) {
        *bytes = v->bytes;
    }
    if (violations) {
        *violations = v->violations;
    }
}

uint32_t vlsm9ds1_spi_clock_hz(const vlsm9ds1_t *v, int *mode)
{
    static const uint8_t div_log2[4] = {2, 4, 6, 7}; /* SPR1:0 -> /4 /16 /64 /128 */
    unsigned d = div_log2[v->spcr & 3u] - ((v->spsr & 1u) ? 1u : 0u);
    if (mode) {
        *mode = ((v->spcr >> 2) & 3u); /* CPOL:CPHA */
    }
    return (uint32_t)(v->avr->frequency >> d);
}

void vlsm9ds1_set_absent(vlsm9ds1_t *v, int absent)
{
    if (v->opt.absent && !absent) {
        /* plugged back in: a power-on reset (the trajectory clock keeps running) */
        reset_ag(v);
        reset_m(v);
        v->k_gyro = v->k_accel = v->k_temp = v->k_mag = -1;
    }
    v->opt.absent = absent;
}

long vlsm9ds1_load_csv(const char *path, qahrs_sim_sample_t **out, double *rate_hz)
{
    FILE *f = fopen(path, "r");
    char line[1024];
    qahrs_sim_sample_t *s = NULL;
    size_t n = 0, cap = 0;
    if (!f) {
        return -1;
    }
    while (fgets(line, sizeof line, f)) {
        double c[14];
        if (sscanf(line, "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &c[0], &c[1],
                   &c[2], &c[3], &c[4], &c[5], &c[6], &c[7], &c[8], &c[9], &c[10], &c[11], &c[12],
                   &c[13]) != 14) {
            continue; /* header or malformed */
        }
        if (n == cap) {
            size_t nc = cap ? cap * 2 : 1024;
            qahrs_sim_sample_t *p = realloc(s, nc * sizeof *p);
            if (!p) {
                free(s);
                fclose(f);
                return -1;
            }
            s = p;
            cap = nc;
        }
        memset(&s[n], 0, sizeof s[n]);
        s[n].t = c[0];
        for (int i = 0; i < 3; i++) {
            s[n].gyro[i] = c[1 + i];
            s[n].accel[i] = c[4 + i];
            s[n].mag[i] = c[7 + i];
        }
        s[n].q.w = c[10];
        s[n].q.x = c[11];
        s[n].q.y = c[12];
        s[n].q.z = c[13];
        n++;
    }
    fclose(f);
    if (n < 2 || !(s[1].t > s[0].t)) {
        free(s);
        return -1;
    }
    *rate_hz = (double)(n - 1) / (s[n - 1].t - s[0].t);
    *out = s;
    return (long)n;
}
