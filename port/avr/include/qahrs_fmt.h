/**
 * @file qahrs_fmt.h
 * @brief Decimal formatting of fixed-point and integer values without printf (no libprintf_flt).
 *
 * Portable C (used by the AVR port, tested on the host). Every function writes a NUL-terminated
 * string into `buf` and returns the number of characters written (without the NUL).
 */
#ifndef QAHRS_FMT_H
#define QAHRS_FMT_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** @brief Buffer size that fits every string these functions produce. */
#define QAHRS_FMT_BUF 16

/**
 * @brief A Q16.16 value with `decimals` (0..5) fraction digits, rounded half away from zero
 * (as printf's "%.*f" does for values that are exact in binary). Negative values start with '-';
 * a value that rounds to zero prints without a sign.
 */
uint8_t qahrs_fmt_q16(char *buf, int32_t v, uint8_t decimals);

/** @brief A signed 32-bit integer. */
uint8_t qahrs_fmt_i32(char *buf, int32_t v);

/** @brief An unsigned 32-bit integer. */
uint8_t qahrs_fmt_u32(char *buf, uint32_t v);

/** @brief Two upper-case hex digits. */
uint8_t qahrs_fmt_hex8(char *buf, uint8_t v);

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_FMT_H */
