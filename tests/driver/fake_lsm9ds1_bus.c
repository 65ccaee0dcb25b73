#include "fake_lsm9ds1_bus.h"

#include <string.h>

/* Reset values (datasheet register map): WHO_AM_I 0x68 / 0x3D, CTRL_REG4 and CTRL_REG5_XL 0x38,
 * CTRL_REG8 0x04 (IF_ADD_INC), CTRL_REG1_M 0x10, CTRL_REG3_M 0x03, INT_CFG_M 0x08. */
static void reset_ag(fake_bus_t *b)
{
    memset(b->ag + 0x04, 0, 0x24 - 0x04 + 1);
    b->ag[0x0F] = 0x68;
    b->ag[0x1E] = 0x38;
    b->ag[0x1F] = 0x38;
    b->ag[0x22] = 0x04;
}

static void reset_m(fake_bus_t *b)
{
    memset(b->m + 0x05, 0, 6);
    memset(b->m + 0x20, 0, 5);
    b->m[0x0F] = 0x3D;
    b->m[0x20] = 0x10;
    b->m[0x22] = 0x03;
    b->m[0x30] = 0x08;
}

void fake_bus_init(fake_bus_t *b)
{
    memset(b, 0, sizeof(*b));
    reset_ag(b);
    reset_m(b);
    b->idle_ag = 0xFF;
    b->idle_m = 0xFF;
}

static void write_ag(fake_bus_t *b, uint8_t reg, uint8_t v)
{
    if (reg == 0x0F) {
        return; /* read-only */
    }
    if (reg == 0x22 && (v & 0x01u)) {
        reset_ag(b);
        b->ag[0x22] = b->reset_stuck ? (uint8_t)(0x04u | 0x01u) : 0x04u;
        return;
    }
    b->ag[reg] = v;
}

static void write_m(fake_bus_t *b, uint8_t reg, uint8_t v)
{
    if (reg == 0x0F) {
        return;
    }
    if (reg == 0x21 && (v & 0x04u)) {
        reset_m(b);
        b->m[0x21] = (uint8_t)(v & ~0x0Cu);
        return;
    }
    b->m[reg] = (uint8_t)(v & (reg == 0x21 ? ~0x0Cu : 0xFFu)); /* REBOOT/SOFT_RST read 0 */
}

static int xfer(void *ctx, qahrs_cs_t cs, const uint8_t *tx, uint8_t *rx, uint8_t len)
{
    fake_bus_t *b = ctx;
    uint8_t i;
    b->transfers++;
    b->last_cs = cs;
    b->last_len = len;
    memcpy(b->last_tx, tx, len < sizeof(b->last_tx) ? len : sizeof(b->last_tx));
    if (b->fail_at != 0 && b->transfers == b->fail_at) {
        return -1;
    }
    if (len == 0) {
        return 0;
    }
    if (rx != NULL) {
        rx[0] = 0xFF;
    }
    if ((cs == QAHRS_CS_AG && b->absent_ag) || (cs == QAHRS_CS_M && b->absent_m)) {
        if (rx != NULL) {
            memset(rx, cs == QAHRS_CS_AG ? b->idle_ag : b->idle_m, len);
        }
        return 0;
    }
    {
        const int read = (tx[0] & 0x80u) != 0;
        uint8_t addr;
        int inc;
        if (cs == QAHRS_CS_AG) {
            addr = tx[0] & 0x7Fu;
        } else {
            addr = tx[0] & 0x3Fu;
        }
        for (i = 1; i < len; i++) {
            if (cs == QAHRS_CS_AG) {
                if (read) {
                    if (rx != NULL) {
                        rx[i] = b->ag[addr & 0x7Fu];
                    }
                } else {
                    if (b->nlog < FAKE_LOG_MAX) {
                        b->log[b->nlog++] = (fake_write_t){0, addr, tx[i]};
                    }
                    write_ag(b, addr & 0x7Fu, tx[i]);
                }
                inc = (b->ag[0x22] & 0x04u) && !b->ignore_add_inc;
                if (inc) {
                    addr = (uint8_t)((addr + 1u) & 0x7Fu);
                }
            } else {
                if (read) {
                    if (rx != NULL) {
                        rx[i] = b->m[addr & 0x3Fu];
                    }
                } else {
                    if (b->nlog < FAKE_LOG_MAX) {
                        b->log[b->nlog++] = (fake_write_t){1, addr, tx[i]};
                    }
                    write_m(b, addr & 0x3Fu, tx[i]);
                }
                if (tx[0] & 0x40u) {
                    addr = (uint8_t)((addr + 1u) & 0x3Fu);
                }
            }
        }
    }
    return 0;
}

static void delay(void *ctx, uint16_t ms)
{
    ((fake_bus_t *)ctx)->now_ms += ms;
}

static uint32_t tick(void *ctx)
{
    fake_bus_t *b = ctx;
    return b->now_ms++; /* advances on every look, so polling loops must time out */
}

void fake_bus_hal(fake_bus_t *b, qahrs_hal_t *hal)
{
    hal->ctx = b;
    hal->spi_transfer = xfer;
    hal->delay_ms = delay;
    hal->tick_ms = tick;
}

int fake_bus_last_write(const fake_bus_t *b, uint8_t die, uint8_t reg)
{
    int i;
    for (i = b->nlog - 1; i >= 0; i--) {
        if (b->log[i].die == die && b->log[i].reg == reg) {
            return b->log[i].val;
        }
    }
    return -1;
}
