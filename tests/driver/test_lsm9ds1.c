/*
 * LSM9DS1 driver against a fake bus that models both register files (fake_lsm9ds1_bus.c).
 * Expected register values are composed here from the datasheet's bit fields, not taken from
 * the driver.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "fake_lsm9ds1_bus.h"
#include "qahrs/qahrs_error.h"
#include "qahrs/qahrs_lsm9ds1.h"

typedef struct {
    fake_bus_t bus;
    qahrs_hal_t hal;
    qahrs_lsm9ds1_t dev;
} fixture_t;

static int setup(void **state)
{
    static fixture_t f;
    memset(&f, 0, sizeof(f));
    fake_bus_init(&f.bus);
    fake_bus_hal(&f.bus, &f.hal);
    *state = &f;
    return 0;
}

#define AG 0
#define M  1

/* Datasheet field helpers (CTRL_REG1_G: ODR_G[7:5] FS_G[4:3] BW_G[1:0]). */
static uint8_t ctrl1g(unsigned odr_code, unsigned fs_code, unsigned bw)
{
    return (uint8_t)((odr_code << 5) | (fs_code << 3) | bw);
}

static void test_init_writes_every_control_register_with_datasheet_values(void **state)
{
    fixture_t *f = *state;
    qahrs_lsm9ds1_config_t c = qahrs_lsm9ds1_default_config;
    int i;
    /* every register a configured LSM9DS1 depends on, with its expected value */
    static const struct {
        uint8_t die, reg, val;
        const char *name;
    } expect[] = {
        {AG, 0x10, 0x60, "CTRL_REG1_G: 119 Hz (011), 245 dps (00), BW 00"},
        {AG, 0x11, 0x02, "CTRL_REG2_G: OUT_SEL=10 (LPF2)"},
        {AG, 0x12, 0x00, "CTRL_REG3_G: no HPF, no low power"},
        {AG, 0x13, 0x00, "ORIENT_CFG_G: no sign change"},
        {AG, 0x1E, 0x38, "CTRL_REG4: Zen_G Yen_G Xen_G"},
        {AG, 0x1F, 0x38, "CTRL_REG5_XL: Zen_XL Yen_XL Xen_XL"},
        {AG, 0x20, 0x60, "CTRL_REG6_XL: ODR 011, 2 g (00), BW from ODR"},
        {AG, 0x21, 0x00, "CTRL_REG7_XL"},
        {AG, 0x22, 0x44, "CTRL_REG8: BDU | IF_ADD_INC"},
        {AG, 0x23, 0x04, "CTRL_REG9: I2C_DISABLE"},
        {AG, 0x24, 0x00, "CTRL_REG10: no self-test"},
        {AG, 0x0C, 0x00, "INT1_CTRL"},
        {AG, 0x0D, 0x00, "INT2_CTRL"},
        {AG, 0x2E, 0x00, "FIFO_CTRL: bypass"},
        {M, 0x20, 0xFC, "CTRL_REG1_M: TEMP_COMP, OM=11, DO=111 (80 Hz)"},
        {M, 0x21, 0x00, "CTRL_REG2_M: +-4 gauss"},
        {M, 0x22, 0x80, "CTRL_REG3_M: I2C_DISABLE, SIM=0, continuous"},
        {M, 0x23, 0x0C, "CTRL_REG4_M: OMZ=11"},
        {M, 0x24, 0x40, "CTRL_REG5_M: BDU"},
        {M, 0x05, 0x00, "OFFSET_X_REG_L_M"},
        {M, 0x0A, 0x00, "OFFSET_Z_REG_H_M"},
    };
    assert_int_equal(qahrs_lsm9ds1_init(&f->dev, &f->hal, &c), QAHRS_OK);
    for (i = 0; i < (int)(sizeof(expect) / sizeof(expect[0])); i++) {
        int got = fake_bus_last_write(&f->bus, expect[i].die, expect[i].reg);
        const uint8_t *file = expect[i].die == AG ? f->bus.ag : f->bus.m;
        printf("  %-48s written 0x%02X (expected 0x%02X)\n", expect[i].name, got, expect[i].val);
        assert_int_equal(got, expect[i].val);
        assert_int_equal(file[expect[i].reg], expect[i].val); /* and it is in the register file */
    }
    /* both soft resets were issued */
    for (i = 0; i < f->bus.nlog; i++) {
        if (f->bus.log[i].die == AG && f->bus.log[i].reg == 0x22 && (f->bus.log[i].val & 1)) {
            break;
        }
    }
    assert_true(i < f->bus.nlog);
    for (i = 0; i < f->bus.nlog; i++) {
        if (f->bus.log[i].die == M && f->bus.log[i].reg == 0x21 && (f->bus.log[i].val & 4)) {
            break;
        }
    }
    assert_true(i < f->bus.nlog);
    /* no write ever reached a register outside the expected set */
    for (i = 0; i < f->bus.nlog; i++) {
        int j, known = 0;
        for (j = 0; j < (int)(sizeof(expect) / sizeof(expect[0])); j++) {
            if (expect[j].die == f->bus.log[i].die && expect[j].reg >= 0x05 &&
                ((expect[j].reg == f->bus.log[i].reg) ||
                 (f->bus.log[i].die == M && f->bus.log[i].reg >= 0x05 &&
                  f->bus.log[i].reg <= 0x0A))) {
                known = 1;
            }
        }
        assert_true(known);
    }
    printf("  %d register writes, %d transfers\n", f->bus.nlog, f->bus.transfers);
}

static void test_odr_and_full_scale_fields(void **state)
{
    fixture_t *f = *state;
    static const struct {
        qahrs_lsm9ds1_odr_t odr;
        unsigned code;
        uint16_t tenths;
    } odrs[] = {{QAHRS_LSM9DS1_ODR_14_9, 1, 149}, {QAHRS_LSM9DS1_ODR_59_5, 2, 595},
                {QAHRS_LSM9DS1_ODR_119, 3, 1190}, {QAHRS_LSM9DS1_ODR_238, 4, 2380},
                {QAHRS_LSM9DS1_ODR_476, 5, 4760}, {QAHRS_LSM9DS1_ODR_952, 6, 9520}};
    /* FS_G: 245 = 00, 500 = 01, 2000 = 11 ; FS_XL: 2 = 00, 16 = 01, 4 = 10, 8 = 11;
     * magnetometer FS: 4 = 00, 8 = 01, 12 = 10, 16 = 11 (bits 6:5). */
    static const unsigned gfs[3] = {0, 1, 3};
    static const unsigned xfs[4] = {0, 2, 3, 1};
    size_t i;
    unsigned g, a, m, bw;
    for (i = 0; i < sizeof(odrs) / sizeof(odrs[0]); i++) {
        for (g = 0; g < 3; g++) {
            for (a = 0; a < 4; a++) {
                m = (unsigned)((i + g + a) % 4);
                bw = (unsigned)(i % 4);
                qahrs_lsm9ds1_config_t c = qahrs_lsm9ds1_default_config;
                c.odr = odrs[i].odr;
                c.gyro_fs = (qahrs_gyro_fs_t)g;
                c.accel_fs = (qahrs_accel_fs_t)a;
                c.mag_fs = (qahrs_mag_fs_t)m;
                c.gyro_bw = (uint8_t)bw;
                c.accel_bw_manual = 1;
                c.accel_bw = (uint8_t)(3 - bw);
                fake_bus_init(&f->bus);
                assert_int_equal(qahrs_lsm9ds1_init(&f->dev, &f->hal, &c), QAHRS_OK);
                assert_int_equal(f->bus.ag[0x10], ctrl1g(odrs[i].code, gfs[g], bw));
                assert_int_equal(f->bus.ag[0x20],
                                 (odrs[i].code << 5) | (xfs[a] << 3) | 0x04 | (3 - bw));
                assert_int_equal(f->bus.m[0x21], m << 5);
            }
        }
        assert_int_equal(qahrs_lsm9ds1_odr_tenths_hz(odrs[i].odr), odrs[i].tenths);
        /* Q16.16 rate: tenths / 10 * 65536, rounded */
        assert_int_equal(qahrs_lsm9ds1_odr_hz(odrs[i].odr),
                         (int32_t)((odrs[i].tenths * 65536.0) / 10.0 + 0.5));
    }
    /* set_odr at run time rewrites both rate fields */
    assert_int_equal(qahrs_lsm9ds1_set_odr(&f->dev, QAHRS_LSM9DS1_ODR_952), QAHRS_OK);
    assert_int_equal(f->bus.ag[0x10] >> 5, 6);
    assert_int_equal(f->bus.ag[0x20] >> 5, 6);
    assert_int_equal(qahrs_lsm9ds1_set_odr(&f->dev, (qahrs_lsm9ds1_odr_t)7), QAHRS_ERR_INVAL);
}

static void put16(uint8_t *p, int16_t v)
{
    p[0] = (uint8_t)((uint16_t)v & 0xFF);
    p[1] = (uint8_t)((uint16_t)v >> 8);
}

static void test_burst_reads_use_read_bit_and_auto_increment(void **state)
{
    fixture_t *f = *state;
    int16_t v[3];
    assert_int_equal(qahrs_lsm9ds1_init(&f->dev, &f->hal, &qahrs_lsm9ds1_default_config), 0);
    put16(&f->bus.ag[0x18], 1234);
    put16(&f->bus.ag[0x1A], -2);
    put16(&f->bus.ag[0x1C], -32768);
    put16(&f->bus.ag[0x28], 16384);
    put16(&f->bus.ag[0x2A], -16384);
    put16(&f->bus.ag[0x2C], 7);
    put16(&f->bus.m[0x28], 1000);
    put16(&f->bus.m[0x2A], -2000);
    put16(&f->bus.m[0x2C], 3000);

    assert_int_equal(qahrs_lsm9ds1_read_gyro_raw(&f->dev, v), QAHRS_OK);
    assert_int_equal(f->bus.last_cs, QAHRS_CS_AG);
    assert_int_equal(f->bus.last_len, 7);
    assert_int_equal(f->bus.last_tx[0], 0x98); /* read | 0x18 */
    assert_int_equal(v[0], 1234);
    assert_int_equal(v[1], -2);
    assert_int_equal(v[2], -32768);

    assert_int_equal(qahrs_lsm9ds1_read_accel_raw(&f->dev, v), QAHRS_OK);
    assert_int_equal(f->bus.last_tx[0], 0xA8); /* read | 0x28 */
    assert_int_equal(v[0], 16384);
    assert_int_equal(v[1], -16384);
    assert_int_equal(v[2], 7);

    /* Magnetometer: read | MS | 0x28; X is reversed into the accel/gyro frame. */
    assert_int_equal(qahrs_lsm9ds1_read_mag_raw(&f->dev, v), QAHRS_OK);
    assert_int_equal(f->bus.last_cs, QAHRS_CS_M);
    assert_int_equal(f->bus.last_len, 7);
    assert_int_equal(f->bus.last_tx[0], 0xE8);
    assert_int_equal(v[0], -1000);
    assert_int_equal(v[1], -2000);
    assert_int_equal(v[2], 3000);
    put16(&f->bus.m[0x28], -32768); /* the one value whose negation saturates */
    assert_int_equal(qahrs_lsm9ds1_read_mag_raw(&f->dev, v), QAHRS_OK);
    assert_int_equal(v[0], 32767);

    /* The fake really needs MS: a single-register read of OUT_X_L_M carries no MS bit. */
    {
        uint8_t b;
        assert_int_equal(qahrs_lsm9ds1_read_reg(&f->dev, QAHRS_CS_M, 0x28, &b), QAHRS_OK);
        assert_int_equal(f->bus.last_tx[0], 0xA8);
        assert_int_equal(f->bus.last_len, 2);
    }
}

static void test_temperature_and_status(void **state)
{
    fixture_t *f = *state;
    int16_t t;
    uint8_t st;
    assert_int_equal(qahrs_lsm9ds1_init(&f->dev, &f->hal, &qahrs_lsm9ds1_default_config), 0);
    put16(&f->bus.ag[0x15], -16 * 5); /* 5 degC below 25 */
    assert_int_equal(qahrs_lsm9ds1_read_temp_raw(&f->dev, &t), QAHRS_OK);
    assert_int_equal(f->bus.last_tx[0], 0x95);
    assert_int_equal(t, -80);
    assert_int_equal(qahrs_lsm9ds1_temp_to_degc(t), 20 * 65536);
    assert_int_equal(qahrs_lsm9ds1_temp_to_degc(8), 25 * 65536 + 32768); /* 25.5 degC */

    f->bus.ag[0x17] = 0x07;
    f->bus.m[0x27] = 0x08;
    assert_int_equal(qahrs_lsm9ds1_status_ag(&f->dev, &st), QAHRS_OK);
    assert_int_equal(f->bus.last_tx[0], 0x97);
    assert_int_equal(st, 0x07);
    assert_int_equal(qahrs_lsm9ds1_status_m(&f->dev, &st), QAHRS_OK);
    assert_int_equal(f->bus.last_tx[0], 0xA7);
    assert_int_equal(st, 0x08);
    assert_int_equal(
        qahrs_lsm9ds1_wait_ag(&f->dev, QAHRS_LSM9DS1_STATUS_GDA | QAHRS_LSM9DS1_STATUS_XLDA),
        QAHRS_OK);
}

static void test_data_ready_timeout_never_hangs(void **state)
{
    fixture_t *f = *state;
    uint32_t t0;
    assert_int_equal(qahrs_lsm9ds1_init(&f->dev, &f->hal, &qahrs_lsm9ds1_default_config), 0);
    f->bus.ag[0x17] = QAHRS_LSM9DS1_STATUS_XLDA; /* accel ready, gyro never */
    t0 = f->bus.now_ms;
    assert_int_equal(
        qahrs_lsm9ds1_wait_ag(&f->dev, QAHRS_LSM9DS1_STATUS_GDA | QAHRS_LSM9DS1_STATUS_XLDA),
        QAHRS_ERR_TIMEOUT);
    printf("  timed out after %u fake ms (limit %u)\n", (unsigned)(f->bus.now_ms - t0),
           (unsigned)f->dev.cfg.timeout_ms);
    assert_true(f->bus.now_ms - t0 >= f->dev.cfg.timeout_ms);
    assert_true(f->bus.now_ms - t0 <= 2u * f->dev.cfg.timeout_ms + 2u);
}

static void test_hard_iron_offset_registers_in_magnetometer_frame(void **state)
{
    fixture_t *f = *state;
    const int16_t off[3] = {100, -200, 300}; /* accel/gyro frame */
    assert_int_equal(qahrs_lsm9ds1_init(&f->dev, &f->hal, &qahrs_lsm9ds1_default_config), 0);
    assert_int_equal(qahrs_lsm9ds1_set_mag_offset(&f->dev, off), QAHRS_OK);
    assert_int_equal(f->bus.last_tx[0], 0x45); /* write | MS | 0x05 */
    assert_int_equal(f->bus.last_len, 7);
    /* die X = -(AG X) */
    assert_int_equal((int16_t)(f->bus.m[0x05] | (f->bus.m[0x06] << 8)), -100);
    assert_int_equal((int16_t)(f->bus.m[0x07] | (f->bus.m[0x08] << 8)), -200);
    assert_int_equal((int16_t)(f->bus.m[0x09] | (f->bus.m[0x0A] << 8)), 300);
}

static void expect_init_error(fixture_t *f, int err, const char *what)
{
    int got = qahrs_lsm9ds1_init(&f->dev, &f->hal, &qahrs_lsm9ds1_default_config);
    printf("  %-40s -> %d (%s)\n", what, got, qahrs_strerror(got));
    assert_int_equal(got, err);
}

static void test_absent_and_wrong_part_give_distinct_errors(void **state)
{
    fixture_t *f = *state;
    f->bus.absent_ag = 1;
    f->bus.idle_ag = 0xFF;
    expect_init_error(f, QAHRS_ERR_ABSENT_AG, "no sensor, MISO pulled up (0xFF)");
    assert_int_equal(f->dev.whoami_ag, 0xFF);
    assert_int_equal(f->bus.nlog, 0); /* nothing was written */
    fake_bus_init(&f->bus);
    f->bus.absent_ag = 1;
    f->bus.idle_ag = 0x00;
    expect_init_error(f, QAHRS_ERR_ABSENT_AG, "no sensor, MISO low (0x00)");
    fake_bus_init(&f->bus);
    f->bus.absent_m = 1;
    expect_init_error(f, QAHRS_ERR_ABSENT_M, "magnetometer chip select dead");
    fake_bus_init(&f->bus);
    f->bus.ag[0x0F] = 0x69; /* e.g. an LSM6DS3 on the bus */
    expect_init_error(f, QAHRS_ERR_WHOAMI_AG, "accel/gyro WHO_AM_I 0x69");
    assert_int_equal(f->dev.whoami_ag, 0x69);
    fake_bus_init(&f->bus);
    f->bus.m[0x0F] = 0x3C;
    expect_init_error(f, QAHRS_ERR_WHOAMI_M, "magnetometer WHO_AM_I 0x3C");
    assert_int_equal(f->dev.whoami_m, 0x3C);
    assert_int_equal(qahrs_lsm9ds1_check_id(&f->dev, &f->hal), QAHRS_ERR_WHOAMI_M);
}

static void test_bus_error_at_every_transfer_is_reported(void **state)
{
    fixture_t *f = *state;
    int n, total;
    fake_bus_init(&f->bus);
    assert_int_equal(qahrs_lsm9ds1_init(&f->dev, &f->hal, &qahrs_lsm9ds1_default_config), 0);
    total = f->bus.transfers;
    for (n = 1; n <= total; n++) {
        fake_bus_init(&f->bus);
        f->bus.fail_at = n;
        assert_int_equal(qahrs_lsm9ds1_init(&f->dev, &f->hal, &qahrs_lsm9ds1_default_config),
                         QAHRS_ERR_BUS);
    }
    printf("  a failure at each of the %d init transfers returns QAHRS_ERR_BUS\n", total);
    fake_bus_init(&f->bus);
    assert_int_equal(qahrs_lsm9ds1_init(&f->dev, &f->hal, &qahrs_lsm9ds1_default_config), 0);
    {
        int16_t v[3];
        f->bus.fail_at = f->bus.transfers + 1;
        assert_int_equal(qahrs_lsm9ds1_read_gyro_raw(&f->dev, v), QAHRS_ERR_BUS);
        f->bus.fail_at = f->bus.transfers + 1;
        assert_int_equal(qahrs_lsm9ds1_read_mag_raw(&f->dev, v), QAHRS_ERR_BUS);
        f->bus.fail_at = f->bus.transfers + 1;
        assert_int_equal(qahrs_lsm9ds1_wait_ag(&f->dev, 1), QAHRS_ERR_BUS);
    }
}

static void test_reset_stuck_and_no_auto_increment_are_detected(void **state)
{
    fixture_t *f = *state;
    f->bus.reset_stuck = 1;
    expect_init_error(f, QAHRS_ERR_TIMEOUT, "SW_RESET never clears");
    fake_bus_init(&f->bus);
    f->bus.ignore_add_inc = 1;
    expect_init_error(f, QAHRS_ERR_VERIFY, "accel/gyro ignores IF_ADD_INC");
}

static void test_invalid_arguments(void **state)
{
    fixture_t *f = *state;
    qahrs_lsm9ds1_config_t c = qahrs_lsm9ds1_default_config;
    qahrs_hal_t h = f->hal;
    int16_t v[3];
    assert_int_equal(qahrs_lsm9ds1_init(NULL, &f->hal, &c), QAHRS_ERR_INVAL);
    assert_int_equal(qahrs_lsm9ds1_init(&f->dev, NULL, &c), QAHRS_ERR_INVAL);
    assert_int_equal(qahrs_lsm9ds1_init(&f->dev, &f->hal, NULL), QAHRS_ERR_INVAL);
    h.tick_ms = NULL;
    assert_int_equal(qahrs_lsm9ds1_init(&f->dev, &h, &c), QAHRS_ERR_INVAL);
    c.odr = (qahrs_lsm9ds1_odr_t)0;
    assert_int_equal(qahrs_lsm9ds1_init(&f->dev, &f->hal, &c), QAHRS_ERR_INVAL);
    c = qahrs_lsm9ds1_default_config;
    c.gyro_bw = 4;
    assert_int_equal(qahrs_lsm9ds1_init(&f->dev, &f->hal, &c), QAHRS_ERR_INVAL);
    c = qahrs_lsm9ds1_default_config;
    c.timeout_ms = 0;
    assert_int_equal(qahrs_lsm9ds1_init(&f->dev, &f->hal, &c), QAHRS_ERR_INVAL);
    assert_int_equal(f->bus.transfers, 0);
    assert_int_equal(qahrs_lsm9ds1_init(&f->dev, &f->hal, &qahrs_lsm9ds1_default_config), 0);
    assert_int_equal(qahrs_lsm9ds1_read_gyro_raw(&f->dev, NULL), QAHRS_ERR_INVAL);
    assert_int_equal(qahrs_lsm9ds1_read_regs(&f->dev, QAHRS_CS_AG, 0x18, (uint8_t *)v, 17),
                     QAHRS_ERR_INVAL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_init_writes_every_control_register_with_datasheet_values,
                               setup),
        cmocka_unit_test_setup(test_odr_and_full_scale_fields, setup),
        cmocka_unit_test_setup(test_burst_reads_use_read_bit_and_auto_increment, setup),
        cmocka_unit_test_setup(test_temperature_and_status, setup),
        cmocka_unit_test_setup(test_data_ready_timeout_never_hangs, setup),
        cmocka_unit_test_setup(test_hard_iron_offset_registers_in_magnetometer_frame, setup),
        cmocka_unit_test_setup(test_absent_and_wrong_part_give_distinct_errors, setup),
        cmocka_unit_test_setup(test_bus_error_at_every_transfer_is_reported, setup),
        cmocka_unit_test_setup(test_reset_stuck_and_no_auto_increment_are_detected, setup),
        cmocka_unit_test_setup(test_invalid_arguments, setup),
    };
    return cmocka_run_group_tests_name("lsm9ds1_driver", tests, NULL, NULL);
}
