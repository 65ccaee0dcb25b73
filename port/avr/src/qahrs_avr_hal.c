#include "qahrs_avr.h"

const qahrs_hal_t qahrs_avr_hal = {
    .ctx = 0,
    .spi_transfer = qahrs_avr_spi_transfer,
    .delay_ms = qahrs_avr_delay_ms,
    .tick_ms = qahrs_avr_tick_ms,
};
