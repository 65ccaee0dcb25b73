/*
 * LSM9DS1 driver over qahrs_hal.h. Register facts: ST LSM9DS1 datasheet (DocID025715),
 * register map table 21 and sections 7 (accel/gyro) and 8 (magnetometer); every address and bit
 * field used here was cross-checked against the register description in ST's reference driver
 * (lsm9ds1_reg.h): FS_XL order 2/16/4/8 g, FS_G 245/500/-/2000 dps, SIM = 0 is 4-wire SPI on
 * both dies, ZYXDA = STATUS_REG_M bit 3, and the matching ODR_G / ODR_XL codes.
 */
#include "qahrs/qahrs_lsm9ds1.h"

#include <stddef.h>

#include "qahrs/qahrs_error.h"

/* Longest burst the driver issues: address byte + 16 data bytes. */
#define BURST_MAX 16u

const qahrs_lsm9ds1_config_t qahrs_lsm9ds1_default_config = {
    .odr = QAHRS_LSM9DS1_ODR_119,
    .gyro_fs = QAHRS_GYRO_FS_245,
    .accel_fs = QAHRS_ACCEL_FS_2G,
    .mag_fs = QAHRS_MAG_FS_4GS,
    .gyro_bw = 0,
    .gyro_lpf2 = 1,
    .accel_bw = 0,
    .accel_bw_manual = 0,
    .mag_odr = QAHRS_LSM9DS1_MODR_80,
    .mag_mode = QAHRS_LSM9DS1_MAG_ULTRA_HIGH,
    .mag_temp_comp = 1,
    .timeout_ms = 100,
};

/* FS_G field (CTRL_REG1_G bits 4:3): 245 dps = 00, 500 dps = 01, 2000 dps = 11 (10 is n/a). */
static uint8_t fs_g_bits(qahrs_gyro_fs_t fs)
{
    return fs == QAHRS_GYRO_FS_245 ? 0u : fs == QAHRS_GYRO_FS_500 ? 1u : 3u;
}

/* FS_XL field (CTRL_REG6_XL bits 4:3): 2 g = 00, 16 g = 01, 4 g = 10, 8 g = 11. */
static uint8_t fs_xl_bits(qahrs_accel_fs_t fs)
{
    switch (fs) {
    case QAHRS_ACCEL_FS_2G:
        return 0u;
    case QAHRS_ACCEL_FS_16G:
        return 1u;
    case QAHRS_ACCEL_FS_4G:
        return 2u;
    default:
        return 3u;
    }
}

static int config_valid(const qahrs_lsm9ds1_config_t *c)
{
    return c->odr >= QAHRS_LSM9DS1_ODR_14_9 && c->odr <= QAHRS_LSM9DS1_ODR_952 &&
           (unsigned)c->gyro_fs <= (unsigned)QAHRS_GYRO_FS_2000 &&
           (unsigned)c->accel_fs <= (unsigned)QAHRS_ACCEL_FS_16G &&
           (unsigned)c->mag_fs <= (unsigned)QAHRS_MAG_FS_16GS && c->gyro_bw <= 3u &&
           c->gyro_lpf2 <= 1u && c->accel_bw <= 3u && c->accel_bw_manual <= 1u &&
           (unsigned)c->mag_odr <= (unsigned)QAHRS_LSM9DS1_MODR_80 &&
           (unsigned)c->mag_mode <= (unsigned)QAHRS_LSM9DS1_MAG_ULTRA_HIGH &&
           c->mag_temp_comp <= 1u && c->timeout_ms > 0u;
}

static uint8_t reg1_g(const qahrs_lsm9ds1_config_t *c)
{
    return (uint8_t)(((uint8_t)c->odr << 5) | (fs_g_bits(c->gyro_fs) << 3) | c->gyro_bw);
}

static uint8_t reg6_xl(const qahrs_lsm9ds1_config_t *c)
{
    /* ODR_XL uses the same codes 1..6 for 10/50/119/238/476/952 Hz; with the gyro on, the
     * accelerometer runs at the gyro ODR anyway, so write the matching code. */
    return (uint8_t)(((uint8_t)c->odr << 5) | (fs_xl_bits(c->accel_fs) << 3) |
                     (c->accel_bw_manual ? 0x04u : 0x00u) | c->accel_bw);
}

/* The full register image init writes, in order. Exposed to the verify step below. */
typedef struct {
    uint8_t reg;
    uint8_t val;
} reg_val_t;

static void build_ag_image(const qahrs_lsm9ds1_config_t *c, reg_val_t img[13])
{
    img[0] = (reg_val_t){QAHRS_LSM9DS1_CTRL_REG8,
                         QAHRS_LSM9DS1_CTRL8_BDU | QAHRS_LSM9DS1_CTRL8_IF_ADD_INC};
    img[1] = (reg_val_t){QAHRS_LSM9DS1_CTRL_REG9, QAHRS_LSM9DS1_CTRL9_I2C_DISABLE};
    img[2] = (reg_val_t){QAHRS_LSM9DS1_INT1_CTRL, 0x00u};
    img[3] = (reg_val_t){QAHRS_LSM9DS1_INT2_CTRL, 0x00u};
    img[4] = (reg_val_t){QAHRS_LSM9DS1_FIFO_CTRL, 0x00u};                          /* bypass */
    img[5] = (reg_val_t){QAHRS_LSM9DS1_CTRL_REG2_G, c->gyro_lpf2 ? 0x02u : 0x00u}; /* OUT_SEL */
    img[6] = (reg_val_t){QAHRS_LSM9DS1_CTRL_REG3_G, 0x00u};  /* no low-power, no HPF */
    img[7] = (reg_val_t){QAHRS_LSM9DS1_ORIENT_CFG_G, 0x00u}; /* no sign flips */
    img[8] = (reg_val_t){QAHRS_LSM9DS1_CTRL_REG4, 0x38u};    /* gyro X, Y, Z on */
    img[9] = (reg_val_t){QAHRS_LSM9DS1_CTRL_REG5_XL, 0x38u}; /* accel X, Y, Z on, no decimation */
    img[10] = (reg_val_t){QAHRS_LSM9DS1_CTRL_REG6_XL, reg6_xl(c)};
    img[11] = (reg_val_t){QAHRS_LSM9DS1_CTRL_REG7_XL, 0x00u}; /* normal resolution, no filter */
    img[12] = (reg_val_t){QAHRS_LSM9DS1_CTRL_REG10, 0x00u};   /* no self-test */
}

static void build_m_image(const qahrs_lsm9ds1_config_t *c, uint8_t img[5])
{
    /* CTRL_REG1_M..CTRL_REG5_M (0x20..0x24), written and verified as one burst. */
    img[0] = (uint8_t)((c->mag_temp_comp ? 0x80u : 0x00u) | ((uint8_t)c->mag_mode << 5) |
                       ((uint8_t)c->mag_odr << 2));
    img[1] = (uint8_t)((uint8_t)c->mag_fs << 5); /* FS: 4/8/12/16 gauss = 00/01/10/11 */
    /* I2C off, SIM = 0 (4-wire SPI: SDO_M drives reads), MD = 00 continuous conversion. */
    img[2] = QAHRS_LSM9DS1_CTRL3M_I2C_DISABLE;
    img[3] = (uint8_t)((uint8_t)c->mag_mode << 2); /* OMZ */
    img[4] = QAHRS_LSM9DS1_CTRL5M_BDU;
}

static int xfer(const qahrs_lsm9ds1_t *dev, qahrs_cs_t cs, const uint8_t *tx, uint8_t *rx,
                uint8_t n)
{
    const qahrs_hal_t *h = dev->hal;
    return h->spi_transfer(h->ctx, cs, tx, rx, n) == 0 ? QAHRS_OK : QAHRS_ERR_BUS;
}

static uint8_t addr_byte(qahrs_cs_t cs, uint8_t reg, uint8_t n, uint8_t read)
{
    uint8_t a = (uint8_t)(reg & (cs == QAHRS_CS_M ? 0x3Fu : 0x7Fu));
    if (read) {
        a |= QAHRS_LSM9DS1_SPI_READ;
    }
    if (cs == QAHRS_CS_M && n > 1u) {
        a |= QAHRS_LSM9DS1_SPI_M_MS;
    }
    return a;
}

int qahrs_lsm9ds1_read_regs(const qahrs_lsm9ds1_t *dev, qahrs_cs_t cs, uint8_t reg, uint8_t *buf,
                            uint8_t n)
{
    uint8_t tx[BURST_MAX + 1u];
    uint8_t rx[BURST_MAX + 1u];
    uint8_t i;
    int err;
    if (dev == NULL || dev->hal == NULL || buf == NULL || n == 0u || n > BURST_MAX) {
        return QAHRS_ERR_INVAL;
    }
    tx[0] = addr_byte(cs, reg, n, 1u);
    for (i = 1u; i <= n; i++) {
        tx[i] = 0x00u;
    }
    err = xfer(dev, cs, tx, rx, (uint8_t)(n + 1u));
    if (err != QAHRS_OK) {
        return err;
    }
    for (i = 0u; i < n; i++) {
        buf[i] = rx[i + 1u];
    }
    return QAHRS_OK;
}

static int write_regs(const qahrs_lsm9ds1_t *dev, qahrs_cs_t cs, uint8_t reg, const uint8_t *val,
                      uint8_t n)
{
    uint8_t tx[BURST_MAX + 1u];
    uint8_t i;
    tx[0] = addr_byte(cs, reg, n, 0u);
    for (i = 0u; i < n; i++) {
        tx[i + 1u] = val[i];
    }
    return xfer(dev, cs, tx, NULL, (uint8_t)(n + 1u));
}

int qahrs_lsm9ds1_read_reg(const qahrs_lsm9ds1_t *dev, qahrs_cs_t cs, uint8_t reg, uint8_t *val)
{
    return qahrs_lsm9ds1_read_regs(dev, cs, reg, val, 1u);
}

int qahrs_lsm9ds1_write_reg(const qahrs_lsm9ds1_t *dev, qahrs_cs_t cs, uint8_t reg, uint8_t val)
{
    if (dev == NULL || dev->hal == NULL) {
        return QAHRS_ERR_INVAL;
    }
    return write_regs(dev, cs, reg, &val, 1u);
}

static int check_one_id(qahrs_lsm9ds1_t *dev, qahrs_cs_t cs, uint8_t *out, uint8_t expect,
                        int err_absent, int err_wrong)
{
    int err = qahrs_lsm9ds1_read_reg(dev, cs, QAHRS_LSM9DS1_WHO_AM_I, out);
    if (err != QAHRS_OK) {
        return err;
    }
    if (*out == expect) {
        return QAHRS_OK;
    }
    /* MISO pulled up or floating high reads 0xFF, a grounded/undriven line 0x00. */
    return (*out == 0x00u || *out == 0xFFu) ? err_absent : err_wrong;
}

int qahrs_lsm9ds1_check_id(qahrs_lsm9ds1_t *dev, const qahrs_hal_t *hal)
{
    int err;
    if (dev == NULL || hal == NULL || hal->spi_transfer == NULL || hal->delay_ms == NULL ||
        hal->tick_ms == NULL) {
        return QAHRS_ERR_INVAL;
    }
    dev->hal = hal;
    dev->whoami_ag = 0u;
    dev->whoami_m = 0u;
    err = check_one_id(dev, QAHRS_CS_AG, &dev->whoami_ag, QAHRS_LSM9DS1_WHO_AM_I_AG_VALUE,
                       QAHRS_ERR_ABSENT_AG, QAHRS_ERR_WHOAMI_AG);
    if (err != QAHRS_OK) {
        return err;
    }
    return check_one_id(dev, QAHRS_CS_M, &dev->whoami_m, QAHRS_LSM9DS1_WHO_AM_I_M_VALUE,
                        QAHRS_ERR_ABSENT_M, QAHRS_ERR_WHOAMI_M);
}

static int verify_burst(const qahrs_lsm9ds1_t *dev, qahrs_cs_t cs, uint8_t reg, const uint8_t *want,
                        uint8_t n)
{
    uint8_t got[BURST_MAX];
    uint8_t i;
    int err = qahrs_lsm9ds1_read_regs(dev, cs, reg, got, n);
    if (err != QAHRS_OK) {
        return err;
    }
    for (i = 0u; i < n; i++) {
        if (got[i] != want[i]) {
            return QAHRS_ERR_VERIFY;
        }
    }
    return QAHRS_OK;
}

static int write_ag_config(const qahrs_lsm9ds1_t *dev)
{
    reg_val_t img[13];
    uint8_t want[7];
    uint8_t i;
    int err;
    build_ag_image(&dev->cfg, img);
    for (i = 0u; i < 13u; i++) {
        err = qahrs_lsm9ds1_write_reg(dev, QAHRS_CS_AG, img[i].reg, img[i].val);
        if (err != QAHRS_OK) {
            return err;
        }
    }
    /* CTRL_REG1_G last: the gyro starts at the configured rate once everything else is set. */
    err = qahrs_lsm9ds1_write_reg(dev, QAHRS_CS_AG, QAHRS_LSM9DS1_CTRL_REG1_G, reg1_g(&dev->cfg));
    if (err != QAHRS_OK) {
        return err;
    }
    /* Read back 0x10..0x13 and 0x1E..0x24 as bursts (this also proves IF_ADD_INC works). */
    want[0] = reg1_g(&dev->cfg);
    want[1] = img[5].val;
    want[2] = img[6].val;
    want[3] = img[7].val;
    err = verify_burst(dev, QAHRS_CS_AG, QAHRS_LSM9DS1_CTRL_REG1_G, want, 4u);
    if (err != QAHRS_OK) {
        return err;
    }
    want[0] = img[8].val;  /* CTRL_REG4 */
    want[1] = img[9].val;  /* CTRL_REG5_XL */
    want[2] = img[10].val; /* CTRL_REG6_XL */
    want[3] = img[11].val; /* CTRL_REG7_XL */
    want[4] = img[0].val;  /* CTRL_REG8 */
    want[5] = img[1].val;  /* CTRL_REG9 */
    want[6] = img[12].val; /* CTRL_REG10 */
    return verify_burst(dev, QAHRS_CS_AG, QAHRS_LSM9DS1_CTRL_REG4, want, 7u);
}

static int write_m_config(const qahrs_lsm9ds1_t *dev)
{
    uint8_t img[5];
    int err;
    build_m_image(&dev->cfg, img);
    err = write_regs(dev, QAHRS_CS_M, QAHRS_LSM9DS1_CTRL_REG1_M, img, 5u);
    if (err != QAHRS_OK) {
        return err;
    }
    return verify_burst(dev, QAHRS_CS_M, QAHRS_LSM9DS1_CTRL_REG1_M, img, 5u);
}

int qahrs_lsm9ds1_init(qahrs_lsm9ds1_t *dev, const qahrs_hal_t *hal,
                       const qahrs_lsm9ds1_config_t *cfg)
{
    static const int16_t zero[3] = {0, 0, 0};
    uint32_t t0;
    uint8_t v;
    int err;
    if (cfg == NULL || !config_valid(cfg)) {
        return QAHRS_ERR_INVAL;
    }
    err = qahrs_lsm9ds1_check_id(dev, hal);
    if (err != QAHRS_OK) {
        return err;
    }
    dev->cfg = *cfg;
    /* Soft reset of both dies; the accel/gyro SW_RESET bit clears itself when done. */
    err = qahrs_lsm9ds1_write_reg(dev, QAHRS_CS_AG, QAHRS_LSM9DS1_CTRL_REG8,
                                  QAHRS_LSM9DS1_CTRL8_SW_RESET | QAHRS_LSM9DS1_CTRL8_IF_ADD_INC);
    if (err == QAHRS_OK) {
        err = qahrs_lsm9ds1_write_reg(dev, QAHRS_CS_M, QAHRS_LSM9DS1_CTRL_REG2_M,
                                      QAHRS_LSM9DS1_CTRL2M_SOFT_RST);
    }
    if (err != QAHRS_OK) {
        return err;
    }
    hal->delay_ms(hal->ctx, 10u);
    t0 = hal->tick_ms(hal->ctx);
    for (;;) {
        err = qahrs_lsm9ds1_read_reg(dev, QAHRS_CS_AG, QAHRS_LSM9DS1_CTRL_REG8, &v);
        if (err != QAHRS_OK) {
            return err;
        }
        if ((v & QAHRS_LSM9DS1_CTRL8_SW_RESET) == 0u) {
            break;
        }
        if ((uint32_t)(hal->tick_ms(hal->ctx) - t0) > cfg->timeout_ms) {
            return QAHRS_ERR_TIMEOUT;
        }
    }
    err = write_m_config(dev);
    if (err == QAHRS_OK) {
        err = qahrs_lsm9ds1_set_mag_offset(dev, zero);
    }
    if (err == QAHRS_OK) {
        err = write_ag_config(dev);
    }
    return err;
}

int qahrs_lsm9ds1_set_odr(qahrs_lsm9ds1_t *dev, qahrs_lsm9ds1_odr_t odr)
{
    int err;
    if (dev == NULL || dev->hal == NULL || odr < QAHRS_LSM9DS1_ODR_14_9 ||
        odr > QAHRS_LSM9DS1_ODR_952) {
        return QAHRS_ERR_INVAL;
    }
    dev->cfg.odr = odr;
    err = qahrs_lsm9ds1_write_reg(dev, QAHRS_CS_AG, QAHRS_LSM9DS1_CTRL_REG6_XL, reg6_xl(&dev->cfg));
    if (err == QAHRS_OK) {
        err =
            qahrs_lsm9ds1_write_reg(dev, QAHRS_CS_AG, QAHRS_LSM9DS1_CTRL_REG1_G, reg1_g(&dev->cfg));
    }
    return err;
}

uint16_t qahrs_lsm9ds1_odr_tenths_hz(qahrs_lsm9ds1_odr_t odr)
{
    switch (odr) {
    case QAHRS_LSM9DS1_ODR_14_9:
        return 149u;
    case QAHRS_LSM9DS1_ODR_59_5:
        return 595u;
    case QAHRS_LSM9DS1_ODR_119:
        return 1190u;
    case QAHRS_LSM9DS1_ODR_238:
        return 2380u;
    case QAHRS_LSM9DS1_ODR_476:
        return 4760u;
    case QAHRS_LSM9DS1_ODR_952:
        return 9520u;
    default:
        return 0u;
    }
}

fix16_t qahrs_lsm9ds1_odr_hz(qahrs_lsm9ds1_odr_t odr)
{
    /* tenths * 2^16 / 10, rounded; 9520 * 65536 fits in int32. */
    int32_t t = (int32_t)qahrs_lsm9ds1_odr_tenths_hz(odr);
    return (fix16_t)((t * 65536L + 5L) / 10L);
}

int qahrs_lsm9ds1_status_ag(const qahrs_lsm9ds1_t *dev, uint8_t *status)
{
    return qahrs_lsm9ds1_read_reg(dev, QAHRS_CS_AG, QAHRS_LSM9DS1_STATUS_REG, status);
}

int qahrs_lsm9ds1_status_m(const qahrs_lsm9ds1_t *dev, uint8_t *status)
{
    return qahrs_lsm9ds1_read_reg(dev, QAHRS_CS_M, QAHRS_LSM9DS1_STATUS_REG_M, status);
}

int qahrs_lsm9ds1_wait_ag(const qahrs_lsm9ds1_t *dev, uint8_t mask)
{
    uint32_t t0;
    uint8_t st;
    int err;
    if (dev == NULL || dev->hal == NULL) {
        return QAHRS_ERR_INVAL;
    }
    t0 = dev->hal->tick_ms(dev->hal->ctx);
    for (;;) {
        err = qahrs_lsm9ds1_status_ag(dev, &st);
        if (err != QAHRS_OK) {
            return err;
        }
        if ((st & mask) == mask) {
            return QAHRS_OK;
        }
        if ((uint32_t)(dev->hal->tick_ms(dev->hal->ctx) - t0) > dev->cfg.timeout_ms) {
            return QAHRS_ERR_TIMEOUT;
        }
    }
}

static int read_vec(const qahrs_lsm9ds1_t *dev, qahrs_cs_t cs, uint8_t reg, int16_t raw[3])
{
    uint8_t b[6];
    uint8_t i;
    int err;
    if (raw == NULL) {
        return QAHRS_ERR_INVAL;
    }
    err = qahrs_lsm9ds1_read_regs(dev, cs, reg, b, 6u);
    if (err != QAHRS_OK) {
        return err;
    }
    for (i = 0u; i < 3u; i++) {
        raw[i] = (int16_t)(uint16_t)((uint16_t)b[2u * i] | ((uint16_t)b[2u * i + 1u] << 8));
    }
    return QAHRS_OK;
}

int qahrs_lsm9ds1_read_gyro_raw(const qahrs_lsm9ds1_t *dev, int16_t raw[3])
{
    return read_vec(dev, QAHRS_CS_AG, QAHRS_LSM9DS1_OUT_X_L_G, raw);
}

int qahrs_lsm9ds1_read_accel_raw(const qahrs_lsm9ds1_t *dev, int16_t raw[3])
{
    return read_vec(dev, QAHRS_CS_AG, QAHRS_LSM9DS1_OUT_X_L_XL, raw);
}

/* Magnetometer die frame -> accel/gyro frame: the X axis is reversed (datasheet figure 1). */
static int16_t neg_sat(int16_t v)
{
    return v == INT16_MIN ? INT16_MAX : (int16_t)-v;
}

int qahrs_lsm9ds1_read_mag_raw(const qahrs_lsm9ds1_t *dev, int16_t raw[3])
{
    int err = read_vec(dev, QAHRS_CS_M, QAHRS_LSM9DS1_OUT_X_L_M, raw);
    if (err == QAHRS_OK) {
        raw[0] = neg_sat(raw[0]);
    }
    return err;
}

int qahrs_lsm9ds1_read_temp_raw(const qahrs_lsm9ds1_t *dev, int16_t *raw)
{
    uint8_t b[2];
    int err;
    if (raw == NULL) {
        return QAHRS_ERR_INVAL;
    }
    err = qahrs_lsm9ds1_read_regs(dev, QAHRS_CS_AG, QAHRS_LSM9DS1_OUT_TEMP_L, b, 2u);
    if (err == QAHRS_OK) {
        *raw = (int16_t)(uint16_t)((uint16_t)b[0] | ((uint16_t)b[1] << 8));
    }
    return err;
}

fix16_t qahrs_lsm9ds1_temp_to_degc(int16_t raw)
{
    /* 25 degC + raw / 16 degC, in Q16.16: raw * 2^12 exactly. */
    return (fix16_t)(25L * 65536L + (int32_t)raw * 4096L);
}

int qahrs_lsm9ds1_set_mag_offset(const qahrs_lsm9ds1_t *dev, const int16_t offset[3])
{
    uint8_t b[6];
    int16_t die[3];
    uint8_t i;
    if (dev == NULL || dev->hal == NULL || offset == NULL) {
        return QAHRS_ERR_INVAL;
    }
    /* Same alignment as qahrs_lsm9ds1_read_mag_raw, inverted: die X = -AG X. */
    die[0] = neg_sat(offset[0]);
    die[1] = offset[1];
    die[2] = offset[2];
    for (i = 0u; i < 3u; i++) {
        b[2u * i] = (uint8_t)((uint16_t)die[i] & 0xFFu);
        b[2u * i + 1u] = (uint8_t)((uint16_t)die[i] >> 8);
    }
    return write_regs(dev, QAHRS_CS_M, QAHRS_LSM9DS1_OFFSET_X_REG_L_M, b, 6u);
}
