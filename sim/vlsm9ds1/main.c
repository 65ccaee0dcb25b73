/* vlsm9ds1: run an AVR firmware ELF against the virtual LSM9DS1, print its UART output.
 *   vlsm9ds1 [--duration S] [--absent] [--whoami-ag HEX] [--whoami-m HEX] [--temp C]
 *            [--send TEXT]... firmware.elf [trajectory.csv]
 * The trajectory is a CSV written by qahrs-sim; without one the sensor reads zeros. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vlsm9ds1.h"

static void usage(void)
{
    fputs("usage: vlsm9ds1 [--duration S] [--absent] [--whoami-ag HEX] [--whoami-m HEX]\n"
          "                [--temp C] [--send TEXT]... firmware.elf [trajectory.csv]\n"
          "Runs the firmware in simavr with a virtual LSM9DS1 on SPI (CS_A/G PB2, CS_M PB1)\n"
          "serving the trajectory (qahrs-sim CSV), and prints the firmware's UART output.\n"
          "--send queues text for the UART input (\\n is a newline).\n",
          stderr);
}

static char *unescape(const char *s)
{
    char *o = malloc(strlen(s) + 1), *p = o;
    if (!o) {
        return NULL;
    }
    for (; *s; s++) {
        if (s[0] == '\\' && s[1] == 'n') {
            *p++ = '\n';
            s++;
        } else {
            *p++ = *s;
        }
    }
    *p = '\0';
    return o;
}

int main(int argc, char **argv)
{
    vlsm9ds1_options_t o;
    const char *elf = NULL, *csv = NULL;
    const char *send[16];
    int nsend = 0;
    double duration = 10.0;
    vlsm9ds1_default_options(&o);
    o.echo_uart = 1;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--duration") && i + 1 < argc) {
            duration = atof(argv[++i]);
        } else if (!strcmp(a, "--absent")) {
            o.absent = 1;
        } else if (!strcmp(a, "--whoami-ag") && i + 1 < argc) {
            o.whoami_ag = (uint8_t)strtoul(argv[++i], NULL, 16);
        } else if (!strcmp(a, "--whoami-m") && i + 1 < argc) {
            o.whoami_m = (uint8_t)strtoul(argv[++i], NULL, 16);
        } else if (!strcmp(a, "--temp") && i + 1 < argc) {
            o.temp_c = atof(argv[++i]);
        } else if (!strcmp(a, "--send") && i + 1 < argc && nsend < 16) {
            send[nsend++] = argv[++i];
        } else if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage();
            return 0;
        } else if (a[0] == '-') {
            usage();
            return 2;
        } else if (!elf) {
            elf = a;
        } else if (!csv) {
            csv = a;
        } else {
            usage();
            return 2;
        }
    }
    if (!elf) {
        usage();
        return 2;
    }
    qahrs_sim_sample_t *traj = NULL;
    double rate = 0;
    long n = 0;
    if (csv) {
        n = vlsm9ds1_load_csv(csv, &traj, &rate);
        if (n < 0) {
            fprintf(stderr, "vlsm9ds1: cannot read trajectory '%s'\n", csv);
            return 1;
        }
    }
    vlsm9ds1_t *v = vlsm9ds1_open(elf, &o);
    if (!v) {
        free(traj);
        return 1;
    }
    if (traj) {
        vlsm9ds1_set_trajectory(v, traj, (size_t)n, rate);
    }
    for (int i = 0; i < nsend; i++) {
        char *t = unescape(send[i]);
        if (t) {
            vlsm9ds1_send(v, t);
            free(t);
        }
    }
    int rc = vlsm9ds1_run(v, duration);
    fflush(stdout);
    uint64_t bytes;
    uint32_t viol;
    vlsm9ds1_bus_stats(v, &bytes, &viol);
    fprintf(
        stderr,
        "vlsm9ds1: %.3f s simulated, %llu SPI bytes, %u protocol violations, %zu gyro reads%s\n",
        vlsm9ds1_time(v), (unsigned long long)bytes, viol, vlsm9ds1_gyro_reads(v),
        rc ? ", CPU stopped/crashed" : "");
    vlsm9ds1_close(v);
    free(traj);
    return rc ? 1 : 0;
}
