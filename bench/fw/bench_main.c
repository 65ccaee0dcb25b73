/* AVR bench firmware main: runs every operation group over the PROGMEM trajectory; the host
 * runner (bench/runner) times the marked intervals in simavr. Protocol: per op the firmware puts
 * its description in g_desc and signals BEGIN (or MISSING), runs the vectors, signals END. */
#include <string.h>

#define BENCH_TRAJ_DEFINE /* bench_traj[] lives here */
#include "bench.h"
#include "bench_groups.h" /* generated: BENCH_GROUP(name) for every ops_<name>.c */

#define CMD_BEGIN 1
#define CMD_END 2
#define CMD_MISSING 3

bench_sample_t bench_cur;
char g_desc[128];
volatile uint16_t g_nvec = BENCH_NVEC;
volatile uint8_t g_sink[16];

const bench_sample_t *bench_sample(uint16_t i)
{
    memcpy_P(&bench_cur, &bench_traj[i], sizeof bench_cur);
    return &bench_cur;
}

void bench_truth_q15(uint16_t i, int16_t q[4])
{
    memcpy_P(q, bench_traj_q[i], 4 * sizeof(int16_t));
}

void bench_sink(const void *p, uint8_t n)
{
    const uint8_t *b = p;
    for (uint8_t i = 0; i < n && i < sizeof g_sink; i++) {
        g_sink[i] = b[i];
    }
}

static void set_desc(const char *desc_P)
{
    strncpy_P(g_desc, desc_P, sizeof g_desc - 1);
    g_desc[sizeof g_desc - 1] = '\0';
}

void bench_run_op(const char *desc_P, void (*setup)(void), void (*run)(uint16_t i))
{
    set_desc(desc_P);
    if (setup) {
        setup();
    }
    QAHRS_AVRSIM_COMMAND(CMD_BEGIN);
    for (uint16_t i = 0; i < BENCH_NVEC; i++) {
        run(i);
    }
    QAHRS_AVRSIM_COMMAND(CMD_END);
}

void bench_missing(const char *desc_P)
{
    set_desc(desc_P);
    QAHRS_AVRSIM_COMMAND(CMD_MISSING);
}

#define BENCH_GROUP(name) void bench_group_##name(void);
BENCH_GROUPS
#undef BENCH_GROUP

int main(void)
{
    QAHRS_AVRSIM_CALIBRATE();
#define BENCH_GROUP(name) bench_group_##name();
    BENCH_GROUPS
#undef BENCH_GROUP
    QAHRS_AVRSIM_DONE();
    for (;;) {
    }
}
