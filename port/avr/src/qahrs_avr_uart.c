/* Interrupt-driven USART0 (datasheet section 20) with ring buffers. */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/pgmspace.h>
#include <util/atomic.h>

#include "qahrs_avr.h"
#include "qahrs_fmt.h"

#ifndef QAHRS_AVR_UART_TX_SIZE
#define QAHRS_AVR_UART_TX_SIZE 128u /* power of two */
#endif
#ifndef QAHRS_AVR_UART_RX_SIZE
#define QAHRS_AVR_UART_RX_SIZE 32u /* power of two */
#endif

static volatile uint8_t tx_buf[QAHRS_AVR_UART_TX_SIZE];
static volatile uint8_t tx_head, tx_tail;
static volatile uint8_t tx_sent; /* a byte went to UDR0 since the last flush */
static volatile uint8_t rx_buf[QAHRS_AVR_UART_RX_SIZE];
static volatile uint8_t rx_head, rx_tail;

void qahrs_avr_uart_init(uint32_t baud)
{
    /* U2X mode: UBRR = F_CPU / (8 baud) - 1, rounded. */
    uint16_t ubrr = (uint16_t)((F_CPU + 4u * baud) / (8u * baud) - 1u);
    UBRR0H = (uint8_t)(ubrr >> 8);
    UBRR0L = (uint8_t)ubrr;
    UCSR0A = _BV(U2X0);
    UCSR0C = _BV(UCSZ01) | _BV(UCSZ00); /* 8N1 */
    UCSR0B = _BV(RXEN0) | _BV(TXEN0) | _BV(RXCIE0);
}

ISR(USART_UDRE_vect)
{
    uint8_t t = tx_tail;
    if (t == tx_head) {
        UCSR0B &= (uint8_t)~_BV(UDRIE0);
        return;
    }
    UCSR0A |= _BV(TXC0); /* writing 1 clears TXC0: it is set again when this byte has left */
    UDR0 = tx_buf[t];
    tx_sent = 1;
    tx_tail = (uint8_t)((t + 1u) & (QAHRS_AVR_UART_TX_SIZE - 1u));
}

ISR(USART_RX_vect)
{
    uint8_t c = UDR0;
    uint8_t h = rx_head;
    uint8_t n = (uint8_t)((h + 1u) & (QAHRS_AVR_UART_RX_SIZE - 1u));
    if (n != rx_tail) { /* drop the byte when full */
        rx_buf[h] = c;
        rx_head = n;
    }
}

void qahrs_avr_uart_putc(char c)
{
    uint8_t h = tx_head;
    uint8_t n = (uint8_t)((h + 1u) & (QAHRS_AVR_UART_TX_SIZE - 1u));
    while (n == tx_tail) {
        /* ring full: wait for the UDRE interrupt to make room */
    }
    tx_buf[h] = (uint8_t)c;
    tx_head = n;
    UCSR0B |= _BV(UDRIE0);
}

void qahrs_avr_uart_puts(const char *s)
{
    while (*s != '\0') {
        qahrs_avr_uart_putc(*s++);
    }
}

void qahrs_avr_uart_puts_P(const char *s)
{
    char c;
    while ((c = (char)pgm_read_byte(s++)) != '\0') {
        qahrs_avr_uart_putc(c);
    }
}

int qahrs_avr_uart_getc(void)
{
    uint8_t t = rx_tail;
    int c;
    if (t == rx_head) {
        return -1;
    }
    c = rx_buf[t];
    rx_tail = (uint8_t)((t + 1u) & (QAHRS_AVR_UART_RX_SIZE - 1u));
    return c;
}

void qahrs_avr_uart_flush(void)
{
    while (tx_head != tx_tail) {
        /* the UDRE interrupt is still moving bytes into UDR0 */
    }
    if (tx_sent) {
        while ((UCSR0A & _BV(TXC0)) == 0) {
            /* the last byte is still in the shift register */
        }
        tx_sent = 0;
    }
}

void qahrs_avr_uart_put_q16(int32_t v, uint8_t decimals)
{
    char b[QAHRS_FMT_BUF];
    qahrs_fmt_q16(b, v, decimals);
    qahrs_avr_uart_puts(b);
}

void qahrs_avr_uart_put_i32(int32_t v)
{
    char b[QAHRS_FMT_BUF];
    qahrs_fmt_i32(b, v);
    qahrs_avr_uart_puts(b);
}

void qahrs_avr_uart_put_hex8(uint8_t v)
{
    char b[4];
    qahrs_fmt_hex8(b, v);
    qahrs_avr_uart_puts(b);
}
