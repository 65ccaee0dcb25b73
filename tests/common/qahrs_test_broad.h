/* BROAD-data skips for CMocka test executables (header only; include after <cmocka.h> as
 * "../common/qahrs_test_broad.h").
 *
 * A CMocka skip() alone makes the executable exit 0, so ctest would report "Passed" for a test
 * whose BROAD cases never ran. Instead:
 *   - a case that finds the data absent calls QAHRS_TEST_BROAD_ABSENT(...): it fails the case
 *     when QAHRS_REQUIRE_BROAD=1 is set in the environment (CI), else counts a skip and skip()s;
 *   - main() returns qahrs_test_broad_exit(cmocka_run_group_tests(...)): 77 (ctest
 *     SKIP_RETURN_CODE) when some BROAD case was skipped and nothing failed. */
#ifndef QAHRS_TEST_BROAD_H
#define QAHRS_TEST_BROAD_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define QAHRS_TEST_EXIT_SKIP 77

static int qahrs_test_broad_skips;

static inline int qahrs_test_broad_required(void)
{
    const char *r = getenv("QAHRS_REQUIRE_BROAD");
    return r && strcmp(r, "1") == 0;
}

/* From inside a CMocka test, when the BROAD data is absent (arguments: a printf format and its
 * arguments saying what was looked for). Does not return. */
#define QAHRS_TEST_BROAD_ABSENT(...)                                                               \
    do {                                                                                           \
        printf("BROAD data absent: ");                                                             \
        printf(__VA_ARGS__);                                                                       \
        printf("\n");                                                                              \
        if (qahrs_test_broad_required()) {                                                         \
            fail_msg("QAHRS_REQUIRE_BROAD=1 but the BROAD data is absent (QAHRS_BROAD_DIR='%s')",  \
                     getenv("QAHRS_BROAD_DIR") ? getenv("QAHRS_BROAD_DIR") : "");                  \
        }                                                                                          \
        printf("SKIP (set QAHRS_BROAD_DIR to the trials; QAHRS_REQUIRE_BROAD=1 makes this a "      \
               "failure)\n");                                                                      \
        qahrs_test_broad_skips++;                                                                  \
        skip();                                                                                    \
    } while (0)

/* main()'s exit status from cmocka_run_group_tests()'s result. */
static inline int qahrs_test_broad_exit(int failed)
{
    if (failed == 0 && qahrs_test_broad_skips > 0) {
        printf("%d BROAD case(s) skipped: exit %d (ctest: skipped)\n", qahrs_test_broad_skips,
               QAHRS_TEST_EXIT_SKIP);
        return QAHRS_TEST_EXIT_SKIP;
    }
    return failed;
}

#endif
