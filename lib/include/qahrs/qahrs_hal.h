/**
 * @file qahrs_hal.h
 * @brief The hardware abstraction layer below the sensor drivers: a const table of callbacks plus
 * an opaque context pointer (in the style of littlefs' lfs_config).
 *
 * A port fills one `const qahrs_hal_t` (usually in flash-friendly static storage) and hands a
 * pointer to the driver. The callbacks are used only for bus transfers and time keeping; no
 * per-sample arithmetic goes through a function pointer.
 *
 * Contract:
 *  - spi_transfer() asserts the chip select `cs` (active low), clocks `len` bytes full duplex
 *    (tx[i] out, rx[i] in), then releases the chip select. `rx` may be NULL (write-only);
 *    `tx` is never NULL. It returns 0 on success or a negative value on a bus failure
 *    (the driver reports QAHRS_ERR_BUS).
 *  - delay_ms() blocks for at least `ms` milliseconds.
 *  - tick_ms() returns a monotonic millisecond counter that wraps modulo 2^32; the driver only
 *    uses differences, so wrap-around is harmless. It must advance while the driver polls,
 *    otherwise timeouts cannot expire.
 */
#ifndef QAHRS_HAL_H
#define QAHRS_HAL_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** @brief Chip-select ids: the LSM9DS1 has two dies with separate chip selects. */
typedef enum {
    QAHRS_CS_AG = 0, /**< accelerometer + gyroscope die (CS_A/G) */
    QAHRS_CS_M = 1,  /**< magnetometer die (CS_M) */
} qahrs_cs_t;

/** @brief HAL callbacks and their context. */
typedef struct qahrs_hal {
    /** Opaque pointer handed back to every callback (port state, bus handle, test fake). */
    void *ctx;
    /** Full-duplex transfer of `len` bytes with chip select `cs` held for the whole transfer. */
    int (*spi_transfer)(void *ctx, qahrs_cs_t cs, const uint8_t *tx, uint8_t *rx, uint8_t len);
    /** Busy or sleeping wait of at least `ms` milliseconds. */
    void (*delay_ms)(void *ctx, uint16_t ms);
    /** Monotonic milliseconds (wraps modulo 2^32). */
    uint32_t (*tick_ms)(void *ctx);
} qahrs_hal_t;

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_HAL_H */
