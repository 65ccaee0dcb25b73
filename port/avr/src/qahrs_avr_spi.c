/* SPI master for the ATmega328P (datasheet section 19). */
#include <avr/io.h>

#include "qahrs_avr.h"

#define CS_MASK ((uint8_t)((1u << QAHRS_AVR_CS_AG_BIT) | (1u << QAHRS_AVR_CS_M_BIT)))

int qahrs_avr_spi_init(uint8_t clock_div)
{
    /* SPR1:SPR0 and SPI2X for each divider (table 19-5). */
    uint8_t spr, x2;
    switch (clock_div) {
    case 2:
        spr = 0;
        x2 = 1;
        break;
    case 4:
        spr = 0;
        x2 = 0;
        break;
    case 8:
        spr = 1;
        x2 = 1;
        break;
    case 16:
        spr = 1;
        x2 = 0;
        break;
    case 32:
        spr = 2;
        x2 = 1;
        break;
    case 64:
        spr = 2;
        x2 = 0;
        break;
    case 128:
        spr = 3;
        x2 = 0;
        break;
    default:
        return -1;
    }
    PORTB |= CS_MASK;                                 /* deselect before driving the pins */
    DDRB |= CS_MASK | _BV(PB3) | _BV(PB5) | _BV(PB2); /* CS, MOSI, SCK, SS outputs */
    DDRB &= (uint8_t)~_BV(PB4);                       /* MISO input */
    PORTB |= _BV(PB4);                                /* pull-up: an absent sensor reads 0xFF */
    PORTB |= _BV(PB5);                                /* SCK idles high (CPOL = 1) */
    SPCR = (uint8_t)(_BV(SPE) | _BV(MSTR) | _BV(CPOL) | _BV(CPHA) | spr);
    SPSR = x2 ? _BV(SPI2X) : 0;
    return 0;
}

int qahrs_avr_spi_transfer(void *ctx, qahrs_cs_t cs, const uint8_t *tx, uint8_t *rx, uint8_t len)
{
    const uint8_t pin = cs == QAHRS_CS_M ? _BV(QAHRS_AVR_CS_M_BIT) : _BV(QAHRS_AVR_CS_AG_BIT);
    uint8_t i;
    (void)ctx;
    if ((SPCR & _BV(MSTR)) == 0) {
        return -1; /* not initialised, or a low SS pin dropped us to slave mode */
    }
    PORTB &= (uint8_t)~pin;
    for (i = 0; i < len; i++) {
        SPDR = tx[i];
        while ((SPSR & _BV(SPIF)) == 0) {
        }
        if (rx != 0) {
            rx[i] = SPDR;
        } else {
            (void)SPDR;
        }
    }
    PORTB |= pin;
    return 0;
}
