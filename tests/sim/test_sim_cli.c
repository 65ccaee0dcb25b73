/* qahrs-sim (the CLI) writes exactly what the library generates for the same settings, and
 * refuses bad arguments with exit status 2. argv[1] is the path of the qahrs-sim executable. */
#define _POSIX_C_SOURCE 200809L
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <cmocka.h>

#include "qahrs_sim.h"

static const char *cli;

static int run_status(const char *args)
{
    char cmd[1024];
    snprintf(cmd, sizeof(cmd), "'%s' %s >/dev/null 2>&1", cli, args);
    int st = system(cmd);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static void test_cli_output_equals_library_output(void **state)
{
    (void)state;
    char cmd[1024];
    snprintf(cmd, sizeof(cmd),
             "'%s' --scenario steps-90 --rate 119 --duration 8 --noise 1 --seed 7 "
             "--gyro-bias 1,2,3 --accel-bias 0.01,0,-0.02 --hard-iron 0.1,-0.05,0.2 "
             "--soft-iron 1.1,0.02,0,0.02,0.95,0,0,0,1 --dip 60 --field 0.45",
             cli);
    FILE *p = popen(cmd, "r");
    assert_non_null(p);
    qahrs_sim_config_t c;
    qahrs_sim_default_config(&c, QAHRS_SIM_STEPS_90, 119.0, 8.0);
    c.noise = 1;
    c.seed = 7;
    c.gyro_bias_dps[0] = 1, c.gyro_bias_dps[1] = 2, c.gyro_bias_dps[2] = 3;
    c.accel_bias_g[0] = 0.01, c.accel_bias_g[2] = -0.02;
    c.hard_iron_gauss[0] = 0.1, c.hard_iron_gauss[1] = -0.05, c.hard_iron_gauss[2] = 0.2;
    c.soft_iron[0][0] = 1.1, c.soft_iron[0][1] = 0.02, c.soft_iron[1][0] = 0.02;
    c.soft_iron[1][1] = 0.95;
    c.dip_deg = 60;
    c.field_gauss = 0.45;
    size_t n = qahrs_sim_count(&c);
    qahrs_sim_sample_t *want = malloc(n * sizeof(*want)), *got = calloc(n + 1, sizeof(*got));
    assert_non_null(want);
    assert_non_null(got);
    assert_int_equal(qahrs_sim_generate(&c, want, n), (long)n);
    long r = qahrs_sim_read_csv(p, got, n + 1);
    int st = pclose(p);
    assert_true(WIFEXITED(st) && WEXITSTATUS(st) == 0);
    assert_int_equal(r, (long)n);
    for (size_t k = 0; k < n; k++) {
        assert_true(got[k].t == want[k].t);
        for (int i = 0; i < 3; i++) {
            assert_true(got[k].gyro[i] == want[k].gyro[i]);
            assert_true(got[k].accel[i] == want[k].accel[i]);
            assert_true(got[k].mag[i] == want[k].mag[i]);
        }
        assert_memory_equal(&got[k].q, &want[k].q, sizeof(want[k].q));
    }
    printf("qahrs-sim steps_90 119 Hz 8 s: %zu rows identical to the library\n", n);
    free(want);
    free(got);
}

static void test_cli_help_and_bad_arguments(void **state)
{
    (void)state;
    assert_int_equal(run_status("--help"), 0);
    assert_int_equal(run_status("--scenario wobble"), 2);
    assert_int_equal(run_status("--frobnicate 3"), 2);
    assert_int_equal(run_status("--gyro-bias 1,2"), 2);
    assert_int_equal(run_status("--rate 0"), 2);
    assert_int_equal(run_status("--rate"), 2);
    assert_int_equal(run_status("--scenario const_rate --axis 0,0,0"), 2);
    assert_int_equal(run_status("--scenario hand_rotation --duration 1 --truth"), 0);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_sim_cli <path of qahrs-sim>\n");
        return 1;
    }
    cli = argv[1];
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cli_output_equals_library_output),
        cmocka_unit_test(test_cli_help_and_bad_arguments),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
