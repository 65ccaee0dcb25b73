/**
 * @file qahrs_lsm9ds1.h
 * @brief Portable driver for the ST LSM9DS1 (accelerometer + gyroscope die, magnetometer die)
 * over 4-wire SPI through qahrs_hal.h.
 *
 * SPI protocol (datasheet section 6.2 / register descriptions):
 *  - first byte: bit 7 = 1 for a read, 0 for a write; accel/gyro die: bits 6..0 = address;
 *    magnetometer die: bit 6 = MS (auto-increment the address during multi-byte transfers),
 *    bits 5..0 = address.
 *  - the accel/gyro die auto-increments when CTRL_REG8.IF_ADD_INC = 1 (set by the driver; also
 *    the reset value). The magnetometer die auto-increments only when MS is set in the address
 *    byte, so every multi-byte magnetometer access sets MS.
 *
 * Axis alignment (the ONE place where it happens: qahrs_lsm9ds1_read_mag_raw() and
 * qahrs_lsm9ds1_set_mag_offset()): the datasheet's pin/axis figure (figure 1) draws the
 * magnetometer X axis opposite to the accelerometer/gyroscope X axis; Y and Z agree. The driver
 * therefore returns magnetometer vectors in the accel/gyro frame: (x, y, z)_AG = (-x, y, z)_M.
 * (Cross-checked with independent users of the part: PX4's LSM9DS1 driver negates mag X citing
 * the same figure; Kris Winer's LSM9DS1 AHRS feeds -mx, my, mz to its filter.)
 * Every vector this driver returns (and the hard-iron offsets it accepts) is in the accel/gyro
 * frame, right-handed, so a filter can use all three sensors without further care. -32768 on the
 * magnetometer X axis (never produced inside the full scale) saturates to +32767.
 *
 * No call hangs: every wait polls tick_ms() against a timeout and returns QAHRS_ERR_TIMEOUT.
 */
#ifndef QAHRS_LSM9DS1_H
#define QAHRS_LSM9DS1_H

#include <stdint.h>

#include "qahrs/qahrs_hal.h"
#include "qahrs/qahrs_units.h"

#ifdef __cplusplus
extern "C" {
#endif

/** @name Register addresses, accel/gyro die (CS_A/G) */
/**@{*/
#define QAHRS_LSM9DS1_INT1_CTRL    0x0Cu
#define QAHRS_LSM9DS1_INT2_CTRL    0x0Du
#define QAHRS_LSM9DS1_WHO_AM_I     0x0Fu /**< reads 0x68 */
#define QAHRS_LSM9DS1_CTRL_REG1_G  0x10u
#define QAHRS_LSM9DS1_CTRL_REG2_G  0x11u
#define QAHRS_LSM9DS1_CTRL_REG3_G  0x12u
#define QAHRS_LSM9DS1_ORIENT_CFG_G 0x13u
#define QAHRS_LSM9DS1_OUT_TEMP_L   0x15u
#define QAHRS_LSM9DS1_STATUS_REG   0x17u /**< also mirrored at 0x27 */
#define QAHRS_LSM9DS1_OUT_X_L_G    0x18u
#define QAHRS_LSM9DS1_CTRL_REG4    0x1Eu
#define QAHRS_LSM9DS1_CTRL_REG5_XL 0x1Fu
#define QAHRS_LSM9DS1_CTRL_REG6_XL 0x20u
#define QAHRS_LSM9DS1_CTRL_REG7_XL 0x21u
#define QAHRS_LSM9DS1_CTRL_REG8    0x22u
#define QAHRS_LSM9DS1_CTRL_REG9    0x23u
#define QAHRS_LSM9DS1_CTRL_REG10   0x24u
#define QAHRS_LSM9DS1_STATUS_REG2  0x27u
#define QAHRS_LSM9DS1_OUT_X_L_XL   0x28u
#define QAHRS_LSM9DS1_FIFO_CTRL    0x2Eu
/**@}*/

/** @name Register addresses, magnetometer die (CS_M) */
/**@{*/
#define QAHRS_LSM9DS1_OFFSET_X_REG_L_M                                                             \
    0x05u                                /**< 0x05..0x0A: X, Y, Z hard-iron offsets, LSB first */
#define QAHRS_LSM9DS1_WHO_AM_I_M   0x0Fu /**< reads 0x3D */
#define QAHRS_LSM9DS1_CTRL_REG1_M  0x20u
#define QAHRS_LSM9DS1_CTRL_REG2_M  0x21u
#define QAHRS_LSM9DS1_CTRL_REG3_M  0x22u
#define QAHRS_LSM9DS1_CTRL_REG4_M  0x23u
#define QAHRS_LSM9DS1_CTRL_REG5_M  0x24u
#define QAHRS_LSM9DS1_STATUS_REG_M 0x27u
#define QAHRS_LSM9DS1_OUT_X_L_M    0x28u
#define QAHRS_LSM9DS1_INT_CFG_M    0x30u
/**@}*/

/** @name Protocol and bit fields */
/**@{*/
#define QAHRS_LSM9DS1_WHO_AM_I_AG_VALUE  0x68u
#define QAHRS_LSM9DS1_WHO_AM_I_M_VALUE   0x3Du
#define QAHRS_LSM9DS1_SPI_READ           0x80u /**< address byte bit 7: read */
#define QAHRS_LSM9DS1_SPI_M_MS           0x40u /**< magnetometer address byte bit 6: auto-increment */
#define QAHRS_LSM9DS1_STATUS_XLDA        0x01u /**< STATUS_REG: new accelerometer data */
#define QAHRS_LSM9DS1_STATUS_GDA         0x02u /**< STATUS_REG: new gyroscope data */
#define QAHRS_LSM9DS1_STATUS_TDA         0x04u /**< STATUS_REG: new temperature data */
#define QAHRS_LSM9DS1_STATUS_M_ZYXDA     0x08u /**< STATUS_REG_M: new X, Y and Z data */
#define QAHRS_LSM9DS1_CTRL8_BDU          0x40u
#define QAHRS_LSM9DS1_CTRL8_IF_ADD_INC   0x04u
#define QAHRS_LSM9DS1_CTRL8_SW_RESET     0x01u
#define QAHRS_LSM9DS1_CTRL9_I2C_DISABLE  0x04u
#define QAHRS_LSM9DS1_CTRL2M_SOFT_RST    0x04u
#define QAHRS_LSM9DS1_CTRL3M_I2C_DISABLE 0x80u
#define QAHRS_LSM9DS1_CTRL5M_BDU         0x40u
/**@}*/

/**
 * @brief Gyroscope output data rate; the value is the ODR_G field of CTRL_REG1_G.
 * The accelerometer runs at the same rate (both are on; the datasheet ties the rates together).
 */
typedef enum {
    QAHRS_LSM9DS1_ODR_14_9 = 1, /**< 14.9 Hz */
    QAHRS_LSM9DS1_ODR_59_5 = 2, /**< 59.5 Hz (the thesis rate) */
    QAHRS_LSM9DS1_ODR_119 = 3,  /**< 119 Hz */
    QAHRS_LSM9DS1_ODR_238 = 4,  /**< 238 Hz */
    QAHRS_LSM9DS1_ODR_476 = 5,  /**< 476 Hz */
    QAHRS_LSM9DS1_ODR_952 = 6,  /**< 952 Hz */
} qahrs_lsm9ds1_odr_t;

/** @brief Magnetometer output data rate; the value is the DO field of CTRL_REG1_M. */
typedef enum {
    QAHRS_LSM9DS1_MODR_0_625 = 0, /**< 0.625 Hz */
    QAHRS_LSM9DS1_MODR_1_25 = 1,
    QAHRS_LSM9DS1_MODR_2_5 = 2,
    QAHRS_LSM9DS1_MODR_5 = 3,
    QAHRS_LSM9DS1_MODR_10 = 4,
    QAHRS_LSM9DS1_MODR_20 = 5,
    QAHRS_LSM9DS1_MODR_40 = 6,
    QAHRS_LSM9DS1_MODR_80 = 7, /**< 80 Hz */
} qahrs_lsm9ds1_mag_odr_t;

/** @brief Magnetometer operating mode (OM in CTRL_REG1_M, OMZ in CTRL_REG4_M). */
typedef enum {
    QAHRS_LSM9DS1_MAG_LOW_POWER = 0,
    QAHRS_LSM9DS1_MAG_MEDIUM = 1,
    QAHRS_LSM9DS1_MAG_HIGH = 2,
    QAHRS_LSM9DS1_MAG_ULTRA_HIGH = 3, /**< lowest noise */
} qahrs_lsm9ds1_mag_mode_t;

/** @brief Driver configuration (start from qahrs_lsm9ds1_default_config). */
typedef struct {
    qahrs_lsm9ds1_odr_t odr;           /**< gyro + accel rate */
    qahrs_gyro_fs_t gyro_fs;           /**< gyro full scale */
    qahrs_accel_fs_t accel_fs;         /**< accel full scale */
    qahrs_mag_fs_t mag_fs;             /**< magnetometer full scale */
    uint8_t gyro_bw;                   /**< BW_G, 0..3: LPF2 cut-off (datasheet table 47) */
    uint8_t gyro_lpf2;                 /**< 1: gyro output through LPF1+LPF2 (OUT_SEL = 10b) */
    uint8_t accel_bw;                  /**< 0..3 BW_XL (anti-alias filter) when accel_bw_manual */
    uint8_t accel_bw_manual;           /**< 1: BW_SCAL_ODR = 1, use accel_bw; 0: from the ODR */
    qahrs_lsm9ds1_mag_odr_t mag_odr;   /**< magnetometer rate */
    qahrs_lsm9ds1_mag_mode_t mag_mode; /**< X/Y and Z performance mode */
    uint8_t mag_temp_comp;             /**< 1: magnetometer temperature compensation */
    uint16_t timeout_ms;               /**< data-ready wait limit, > 0 */
} qahrs_lsm9ds1_config_t;

/**
 * @brief Defaults: 119 Hz, +-245 dps, +-2 g, +-4 gauss, gyro LPF2 at BW_G 0, accel anti-alias from
 * the ODR, magnetometer 80 Hz ultra-high performance with temperature compensation, 100 ms timeout.
 */
extern const qahrs_lsm9ds1_config_t qahrs_lsm9ds1_default_config;

/** @brief Driver state (caller-allocated; read the members, do not write them). */
typedef struct {
    const qahrs_hal_t *hal;
    qahrs_lsm9ds1_config_t cfg;
    uint8_t whoami_ag; /**< last WHO_AM_I read from the accel/gyro die (for messages) */
    uint8_t whoami_m;  /**< last WHO_AM_I read from the magnetometer die */
} qahrs_lsm9ds1_t;

/**
 * @brief Check both WHO_AM_I registers, soft-reset both dies (waiting for SW_RESET to clear,
 * bounded by cfg->timeout_ms), write every control register (magnetometer first, CTRL_REG1_G
 * last so the gyro starts fully configured), clear the hard-iron offsets, and read all control
 * registers back as bursts 0x10..0x13, 0x1E..0x24 and 0x20..0x24 (M), which also proves that
 * both auto-increment schemes work.
 * @return QAHRS_OK; QAHRS_ERR_ABSENT_AG / QAHRS_ERR_ABSENT_M when a die reads 0x00 or 0xFF
 * (nothing answers: wiring, power, chip select); QAHRS_ERR_WHOAMI_AG / QAHRS_ERR_WHOAMI_M for
 * any other wrong value (another part); QAHRS_ERR_BUS on a HAL failure; QAHRS_ERR_VERIFY when a
 * register does not read back; QAHRS_ERR_TIMEOUT when the reset bit never clears;
 * QAHRS_ERR_INVAL for NULL pointers or out-of-range settings.
 */
int qahrs_lsm9ds1_init(qahrs_lsm9ds1_t *dev, const qahrs_hal_t *hal,
                       const qahrs_lsm9ds1_config_t *cfg);

/** @brief Only the WHO_AM_I checks of init (same error codes); no register is written. */
int qahrs_lsm9ds1_check_id(qahrs_lsm9ds1_t *dev, const qahrs_hal_t *hal);

/**
 * @brief Change the gyro/accel output data rate while running (rewrites CTRL_REG1_G and
 * CTRL_REG6_XL with the other settings unchanged).
 */
int qahrs_lsm9ds1_set_odr(qahrs_lsm9ds1_t *dev, qahrs_lsm9ds1_odr_t odr);

/** @brief The ODR in tenths of Hz (149, 595, 1190, 2380, 4760, 9520); 0 for an unknown value. */
uint16_t qahrs_lsm9ds1_odr_tenths_hz(qahrs_lsm9ds1_odr_t odr);

/** @brief The ODR in Hz, Q16.16 (for the filter's sample rate); 0 for an unknown value. */
fix16_t qahrs_lsm9ds1_odr_hz(qahrs_lsm9ds1_odr_t odr);

/** @brief Read one register. @return QAHRS_OK or QAHRS_ERR_BUS / QAHRS_ERR_INVAL. */
int qahrs_lsm9ds1_read_reg(const qahrs_lsm9ds1_t *dev, qahrs_cs_t cs, uint8_t reg, uint8_t *val);

/** @brief Write one register. @return QAHRS_OK or QAHRS_ERR_BUS / QAHRS_ERR_INVAL. */
int qahrs_lsm9ds1_write_reg(const qahrs_lsm9ds1_t *dev, qahrs_cs_t cs, uint8_t reg, uint8_t val);

/** @brief Burst read `n` (1..16) registers from `reg` (sets MS on the magnetometer die). */
int qahrs_lsm9ds1_read_regs(const qahrs_lsm9ds1_t *dev, qahrs_cs_t cs, uint8_t reg, uint8_t *buf,
                            uint8_t n);

/** @brief STATUS_REG of the accel/gyro die (XLDA, GDA, TDA bits). */
int qahrs_lsm9ds1_status_ag(const qahrs_lsm9ds1_t *dev, uint8_t *status);

/** @brief STATUS_REG_M of the magnetometer die (ZYXDA and overrun bits). */
int qahrs_lsm9ds1_status_m(const qahrs_lsm9ds1_t *dev, uint8_t *status);

/**
 * @brief Poll STATUS_REG until all bits of `mask` are set (e.g. GDA | XLDA), at most
 * cfg.timeout_ms. @return QAHRS_OK, QAHRS_ERR_TIMEOUT, QAHRS_ERR_BUS.
 */
int qahrs_lsm9ds1_wait_ag(const qahrs_lsm9ds1_t *dev, uint8_t mask);

/** @brief Gyroscope counts x, y, z (one 7-byte burst from OUT_X_L_G). */
int qahrs_lsm9ds1_read_gyro_raw(const qahrs_lsm9ds1_t *dev, int16_t raw[3]);

/** @brief Accelerometer counts x, y, z (one 7-byte burst from OUT_X_L_XL). */
int qahrs_lsm9ds1_read_accel_raw(const qahrs_lsm9ds1_t *dev, int16_t raw[3]);

/** @brief Magnetometer counts, aligned to the accel/gyro frame (see the file comment). */
int qahrs_lsm9ds1_read_mag_raw(const qahrs_lsm9ds1_t *dev, int16_t raw[3]);

/**
 * @brief Temperature counts (16 LSB per degC, 0 = 25 degC): OUT_TEMP_H:OUT_TEMP_L, which the
 * sensor delivers as a two's complement value sign-extended to 16 bits.
 */
int qahrs_lsm9ds1_read_temp_raw(const qahrs_lsm9ds1_t *dev, int16_t *raw);

/** @brief Temperature counts to degC in Q16.16: 25 + raw / 16 (exact). */
fix16_t qahrs_lsm9ds1_temp_to_degc(int16_t raw);

/**
 * @brief Write the hard-iron offset registers (OFFSET_X/Y/Z_REG_L/H_M). `offset` is in counts of
 * the configured magnetometer full scale, in the accel/gyro frame (converted to the magnetometer
 * die's frame here); the sensor subtracts it from every output sample.
 */
int qahrs_lsm9ds1_set_mag_offset(const qahrs_lsm9ds1_t *dev, const int16_t offset[3]);

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_LSM9DS1_H */
