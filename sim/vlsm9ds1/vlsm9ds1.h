/**
 * @file vlsm9ds1.h
 * @brief A virtual LSM9DS1 on the SPI bus of a simulated ATmega328P (libsimavr).
 *
 * The model: both dies' register files (reset values, read-only WHO_AM_I, soft resets), the SPI
 * protocol (bit 7 read; accel/gyro auto-increment while CTRL_REG8.IF_ADD_INC = 1; magnetometer
 * auto-increment only with the MS bit), chip selects on PB2 (accel/gyro) and PB1 (magnetometer),
 * data-ready bits that follow the ODR programmed in CTRL_REG1_G / CTRL_REG1_M, block data update
 * (the output registers are latched when a read of them starts), hard-iron offset registers
 * (subtracted from the output) and the temperature sensor.
 *
 * Samples come from a trajectory (qahrs_sim_sample_t: measured gyro rad/s, accel g, mag gauss in
 * the accel/gyro frame): sample k of the current ODR is taken from the trajectory at the same
 * time since the sensor was switched on, converted to counts with the programmed full scales; the
 * magnetometer value is turned into the magnetometer die's own axes (X reversed) before the
 * offset registers apply. UART output of the firmware is captured; UART input can be queued.
 */
#ifndef VLSM9DS1_H
#define VLSM9DS1_H

#include <stddef.h>
#include <stdint.h>

#include "qahrs_sim.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct vlsm9ds1 vlsm9ds1_t;

/** @brief Options (vlsm9ds1_default_options, then adjust). */
typedef struct {
    uint8_t whoami_ag; /**< value of WHO_AM_I (0x68 for a real part) */
    uint8_t whoami_m;  /**< value of WHO_AM_I_M (0x3D) */
    int absent;        /**< 1: no sensor: MISO stays high, every byte reads 0xFF */
    double temp_c;     /**< die temperature */
    int echo_uart;     /**< 1: copy the firmware's UART output to stdout */
    double odr_scale;  /**< real accel/gyro rate / nominal ODR (the part's oscillator is not
                            exact: 0.99 = 1 % slow); 1 by default */
    int mag_sync;      /**< 1: the magnetometer serves the sample of the last accel/gyro read
                            instead of running at its own ODR: its data then depends only on the
                            sample sequence, not on when the firmware reads (for comparing builds
                            of different speed bit for bit) */
    uint32_t flash_bytes; /**< 0: the part's flash (32 KB); larger: a simulated part with that
                               much flash, to run a build that does not fit the real part yet
                               (development only: it says nothing about fitting) */
} vlsm9ds1_options_t;

void vlsm9ds1_default_options(vlsm9ds1_options_t *o);

/** @brief Load the firmware and attach the sensor. NULL on failure (message on stderr). */
vlsm9ds1_t *vlsm9ds1_open(const char *elf, const vlsm9ds1_options_t *o);
void vlsm9ds1_close(vlsm9ds1_t *v);

/** @brief Samples to serve, at `rate_hz` (the array is not copied: keep it alive). */
void vlsm9ds1_set_trajectory(vlsm9ds1_t *v, const qahrs_sim_sample_t *s, size_t n, double rate_hz);

/** @brief Unplug (1) or plug back (0) the sensor while running; plugging back is a power-on
 * reset of both dies. */
void vlsm9ds1_set_absent(vlsm9ds1_t *v, int absent);

/** @brief Queue text for the firmware's UART input (one byte per millisecond). */
void vlsm9ds1_send(vlsm9ds1_t *v, const char *text);

/** @brief Run until simulated time `t_s`. @return 0, or -1 if the CPU crashed or stopped. */
int vlsm9ds1_run(vlsm9ds1_t *v, double t_s);

/**
 * @brief Run until `needle` appears in the UART output after offset `from` (or max time).
 * @return 1 found, 0 not found by `t_max_s`, -1 crashed.
 */
int vlsm9ds1_run_until(vlsm9ds1_t *v, const char *needle, size_t from, double t_max_s);

/** @brief Simulated time in seconds. */
double vlsm9ds1_time(const vlsm9ds1_t *v);

/** @brief Captured UART output (NUL-terminated) and its length. */
const char *vlsm9ds1_uart(const vlsm9ds1_t *v, size_t *len);

/** @brief Number of gyro burst reads served so far. */
size_t vlsm9ds1_gyro_reads(const vlsm9ds1_t *v);

/** @brief Trajectory index served by gyro read number `n` (1-based), or -1. */
long vlsm9ds1_served(const vlsm9ds1_t *v, size_t n);

/** @brief A byte of the AVR's data space (I/O registers at 0x20.., SRAM at 0x100..). */
uint8_t vlsm9ds1_avr_data(const vlsm9ds1_t *v, uint16_t addr);

/**
 * @brief Read (write = 0) or write (write = 1) n bytes of the AVR's EEPROM at addr (the EEPROM
 * persists across the firmware's resets; write before running to preload a record).
 * @return 0, or -1 when the range is outside the EEPROM
 */
int vlsm9ds1_eeprom(vlsm9ds1_t *v, uint16_t addr, uint8_t *buf, uint16_t n, int write);

/** @brief A register of the model (die 0 = accel/gyro, 1 = magnetometer). */
uint8_t vlsm9ds1_reg(const vlsm9ds1_t *v, int die, uint8_t reg);

/** @brief SPI bytes clocked so far, and protocol violations seen (both chip selects low, not
 * SPI mode 3 / MSB first / master). */
void vlsm9ds1_bus_stats(const vlsm9ds1_t *v, uint64_t *bytes, uint32_t *violations);

/** @brief SPI clock the master used for the last byte, and its mode (CPOL:CPHA, 3 = mode 3). */
uint32_t vlsm9ds1_spi_clock_hz(const vlsm9ds1_t *v, int *mode);

/**
 * @brief Read a CSV written by qahrs-sim (t,gx,gy,gz,ax,ay,az,mx,my,mz,qw,qx,qy,qz[,...]).
 * @return sample count (>= 2) with *out malloc'ed and *rate_hz from the time column, or -1.
 */
long vlsm9ds1_load_csv(const char *path, qahrs_sim_sample_t **out, double *rate_hz);

#ifdef __cplusplus
}
#endif

#endif /* VLSM9DS1_H */
