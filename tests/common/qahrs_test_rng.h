/* Marsaglia's xorshift32 (13, 17, 5): the reproducible pseudo-random source of the tests.
 * Each test keeps its own state word and seed. */
#ifndef QAHRS_TEST_RNG_H
#define QAHRS_TEST_RNG_H

#include <stdint.h>

/* the next value of the sequence; *s must not be 0 */
static inline uint32_t qahrs_test_xorshift32(uint32_t *s)
{
    uint32_t x = *s;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    *s = x;
    return x;
}

#endif
