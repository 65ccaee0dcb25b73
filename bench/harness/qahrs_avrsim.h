/**
 * @file qahrs_avrsim.h
 * @brief Host-side libsimavr harness: run an AVR ELF, count exact cycles between markers,
 * exchange data with the firmware through SRAM symbols, capture the UART, measure stack depth.
 *
 * Protocol (firmware side: qahrs_avrsim_fw.h):
 *  - GPIOR0 is the command channel. A write of a code (1..0xEF) stops qahrs_avrsim_run() and
 *    returns that code to the host (the firmware continues after the OUT when run again, so the host
 *    can read results and write new inputs in between). Codes 0xF0..0xFF are reserved by the
 *    harness (calibration, done).
 *  - GPIOR1 = start of a timed interval, GPIOR2 = end of it. The harness records the cycle counter
 *    at both writes (avr->cycle, exact) and subtracts the marker overhead (measured by the firmware's
 *    calibration call: an empty interval; it is 1 cycle, the start OUT itself).
 *    Intervals never stop the run; they update running statistics (count/min/max/sum, last value).
 *  - Stack painting (optional): at every interval start the free stack [__heap_start, SP] is filled
 *    with a pattern; at its end the lowest overwritten byte gives the exact depth used inside the
 *    interval (call return address and callee frames included).
 *
 * simavr's ELF loader and logger print to stdout; the harness silences them so report output is
 * clean (simavr errors still go to stderr).
 */
#ifndef QAHRS_AVRSIM_H
#define QAHRS_AVRSIM_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** @brief Opaque simulator session. */
typedef struct qahrs_avrsim qahrs_avrsim_t;

/** @brief Result of qahrs_avrsim_run(). */
typedef enum {
    QAHRS_AVRSIM_COMMAND = 1, /**< the firmware wrote a command code to GPIOR0 */
    QAHRS_AVRSIM_DONE = 2,    /**< the firmware ended (exit(), or cli+sleep) */
    QAHRS_AVRSIM_TIMEOUT = 3, /**< max_cycles elapsed without a command: hung firmware */
    QAHRS_AVRSIM_CRASHED = 4, /**< simavr reported a crash (bad opcode, watchdog...) */
    QAHRS_AVRSIM_ERROR = -1   /**< bad argument */
} qahrs_avrsim_status_t;

/** @brief Reserved GPIOR0 codes (firmware side: qahrs_avrsim_fw.h). */
#define QAHRS_AVRSIM_CMD_CALIBRATE 0xFEu /**< the last interval was empty: it is the overhead */
#define QAHRS_AVRSIM_CMD_DONE 0xFFu      /**< the firmware says it has finished */

/** @brief Statistics over timed intervals since the last qahrs_avrsim_stats_reset(). */
typedef struct {
    uint32_t count;     /**< intervals measured */
    uint64_t min, max;  /**< cycles, overhead subtracted */
    uint64_t sum;       /**< cycles, overhead subtracted */
    uint64_t last;      /**< the most recent interval */
    uint32_t stack_max; /**< deepest stack use inside an interval, bytes (0 if painting is off) */
} qahrs_avrsim_stats_t;

/**
 * @brief Load an ELF and reset the simulated part.
 * @param elf_path firmware
 * @param mmcu part name; NULL: the ELF's .mmcu section if any, else "atmega328p"
 * @param freq_hz clock; 0: the ELF's .mmcu section if any, else 16 MHz
 * @return session, or NULL (message on stderr)
 */
qahrs_avrsim_t *qahrs_avrsim_open(const char *elf_path, const char *mmcu, uint32_t freq_hz);

/** @brief Free the session. NULL is ignored. */
void qahrs_avrsim_close(qahrs_avrsim_t *s);

/**
 * @brief Run until the firmware writes a command to GPIOR0, ends, crashes, or max_cycles pass.
 * @param code receives the command code (QAHRS_AVRSIM_COMMAND); may be NULL
 */
qahrs_avrsim_status_t qahrs_avrsim_run(qahrs_avrsim_t *s, uint64_t max_cycles, uint8_t *code);

/**
 * @brief Run until the firmware writes exactly `code` to GPIOR0 (other commands are an error).
 * @return 0 when reached, -1 otherwise (message on stderr, naming what happened).
 */
int qahrs_avrsim_expect(qahrs_avrsim_t *s, uint64_t max_cycles, uint8_t code);

/** @brief The cycle counter (exact; 16 MHz => 16 cycles per microsecond). */
uint64_t qahrs_avrsim_cycles(const qahrs_avrsim_t *s);

/** @brief Marker overhead subtracted from every interval (set by the firmware's calibration). */
uint32_t qahrs_avrsim_overhead(const qahrs_avrsim_t *s);

/** @brief Statistics of the timed intervals (see qahrs_avrsim_stats_t). */
void qahrs_avrsim_stats(const qahrs_avrsim_t *s, qahrs_avrsim_stats_t *out);

/** @brief Clear the interval statistics. */
void qahrs_avrsim_stats_reset(qahrs_avrsim_t *s);

/** @brief Enable (1) or disable (0) stack painting at every interval start. */
void qahrs_avrsim_paint_stack(qahrs_avrsim_t *s, int enable);

/** @brief Look up an ELF symbol. SRAM symbols get their data-space address (0x800000 removed).
 * @param is_ram receives 1 for an SRAM (data) symbol, 0 for flash; may be NULL
 * @return 0, or -1 when the symbol does not exist */
int qahrs_avrsim_symbol(const qahrs_avrsim_t *s, const char *name, uint32_t *addr, uint32_t *size,
                        int *is_ram);

/** @brief Copy n bytes from the SRAM symbol `name` (+offset) to buf. @return 0, or -1 (bad name
 * or out of the symbol's bounds; message on stderr) */
int qahrs_avrsim_read_sym(const qahrs_avrsim_t *s, const char *name, size_t offset, void *buf,
                          size_t n);

/** @brief Copy n bytes from buf to the SRAM symbol `name` (+offset). @return 0, or -1 */
int qahrs_avrsim_write_sym(qahrs_avrsim_t *s, const char *name, size_t offset, const void *buf,
                           size_t n);

/** @brief Raw SRAM (data space) access. @return 0, or -1 if out of range */
int qahrs_avrsim_read_ram(const qahrs_avrsim_t *s, uint32_t addr, void *buf, size_t n);
/** @brief Raw SRAM (data space) write. @return 0, or -1 if out of range */
int qahrs_avrsim_write_ram(qahrs_avrsim_t *s, uint32_t addr, const void *buf, size_t n);

/** @brief Bytes the firmware sent on UART0 so far (NUL-terminated), and their count. */
const char *qahrs_avrsim_uart(const qahrs_avrsim_t *s, size_t *len);

/** @brief Forget the captured UART output. */
void qahrs_avrsim_uart_clear(qahrs_avrsim_t *s);

/** @brief Per-function profile entry (see qahrs_avrsim_profile). */
typedef struct {
    const char *name;     /**< ELF function symbol */
    uint64_t self_cycles; /**< cycles spent in its own instructions inside timed intervals */
    uint64_t calls;       /**< times its first instruction ran inside timed intervals */
} qahrs_avrsim_fnprof_t;

/** @brief Enable (1, and clear) or disable (0) the per-function profiler. It attributes every
 * instruction executed inside a timed interval to the function containing it (ELF symbols). */
void qahrs_avrsim_profile(qahrs_avrsim_t *s, int enable);

/** @brief Copy up to max non-zero profile entries, in address order. @return entries copied */
size_t qahrs_avrsim_profile_get(const qahrs_avrsim_t *s, qahrs_avrsim_fnprof_t *out, size_t max);

/** @brief Current stack pointer. */
uint16_t qahrs_avrsim_sp(const qahrs_avrsim_t *s);

/**
 * @brief Parse a test runner's "--expect-kernels=0|1" argument.
 * @return 0 and *expect set, or -1 for any other argument.
 */
int qahrs_avrsim_parse_expect_kernels(const char *arg, int *expect);

/**
 * @brief Check the firmware's `g_kernels` byte (1: built with the AVR assembly kernels) against
 * what the build expects (expect < 0: not checked). A bit-exactness test whose firmware ran the
 * portable C would compare the C reference with itself: this makes such a run fail.
 * Prints which arithmetic the firmware runs. @return 0 if as expected, -1 otherwise.
 */
int qahrs_avrsim_check_kernels(const qahrs_avrsim_t *s, int expect, const char *elf_path);

/** @brief Little-endian helpers (the AVR is little-endian, so is x86; these keep code portable). */
static inline int32_t qahrs_avrsim_i32(const uint8_t *p)
{
    return (int32_t)((uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) |
                     ((uint32_t)p[3] << 24));
}
static inline void qahrs_avrsim_put_i32(uint8_t *p, int32_t v)
{
    uint32_t u = (uint32_t)v;
    p[0] = (uint8_t)u;
    p[1] = (uint8_t)(u >> 8);
    p[2] = (uint8_t)(u >> 16);
    p[3] = (uint8_t)(u >> 24);
}

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_AVRSIM_H */
