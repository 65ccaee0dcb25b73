/* On-target firmware for the EEPROM calibration store test (port/avr/magcal_store.c): the host
 * asks it to load (as at boot), save, or corrupt one EEPROM byte. */
#include <avr/eeprom.h>
#include <stdint.h>

#include "magcal_store.h"
#include "qahrs_avrsim_fw.h"

volatile uint8_t g_op;
volatile uint16_t g_arg;
volatile int16_t g_rc;
volatile uint16_t g_lsb;
qahrs_magcal_result_t g_res;  /* saved from */
qahrs_magcal_result_t g_boot; /* loaded into */

int main(void)
{
    QAHRS_AVRSIM_CALIBRATE();
    for (;;) {
        uint8_t op;
        QAHRS_AVRSIM_COMMAND(1);
        op = g_op;
        if (op == 1u) {
            uint16_t lsb = 0;
            g_rc = (int16_t)qahrs_avr_magcal_load(&g_boot, &lsb);
            g_lsb = lsb;
        } else if (op == 2u) {
            g_rc = (int16_t)qahrs_avr_magcal_save(&g_res, g_lsb);
        } else if (op == 3u) {
            uint8_t *a = (uint8_t *)(uintptr_t)(QAHRS_AVR_MAGCAL_EEPROM_ADDR + g_arg);
            eeprom_write_byte(a, (uint8_t)(eeprom_read_byte(a) ^ 0x10u));
            g_rc = 0;
        } else {
            break;
        }
    }
    QAHRS_AVRSIM_DONE();
    for (;;) {
    }
}
