#include "app_cmd.h"

#include <avr/pgmspace.h>

#include "qahrs_avr.h"

#define LINE_MAX 24

static char line[LINE_MAX];
static uint8_t len;
static uint8_t overflow;

int32_t app_cmd_parse_tenths(const char *s)
{
    int32_t v = 0;
    uint8_t digits = 0;
    while (*s >= '0' && *s <= '9') {
        v = v * 10 + (*s++ - '0');
        if (++digits > 5) {
            return -1;
        }
    }
    if (digits == 0) {
        return -1;
    }
    v *= 10;
    if (*s == '.') {
        s++;
        if (*s >= '0' && *s <= '9') {
            v += *s++ - '0';
        }
    }
    return *s == '\0' ? v : -1;
}

static void dispatch(void)
{
    uint8_t i, n;
    const char *args;
    for (n = 0; line[n] != '\0' && line[n] != ' '; n++) {
    }
    args = line[n] == ' ' ? line + n + 1 : line + n;
    for (i = 0; i < app_ncmds; i++) {
        const char *name = (const char *)pgm_read_word(&app_cmds[i].name);
        if (strncmp_P(line, name, n) == 0 && pgm_read_byte(name + n) == 0) {
            ((void (*)(const char *))pgm_read_word(&app_cmds[i].run))(args);
            return;
        }
    }
    qahrs_avr_uart_puts_P(PSTR("# unknown command '"));
    qahrs_avr_uart_puts(line);
    qahrs_avr_uart_puts_P(PSTR("' (try help)\r\n"));
}

void app_cmd_poll(void)
{
    int c;
    while ((c = qahrs_avr_uart_getc()) >= 0) {
        if (c == '\r' || c == '\n') {
            if (overflow) {
                qahrs_avr_uart_puts_P(PSTR("# command too long\r\n"));
            } else if (len > 0) {
                line[len] = '\0';
                dispatch();
            }
            len = 0;
            overflow = 0;
        } else if (len < LINE_MAX - 1) {
            line[len++] = (char)c;
        } else {
            overflow = 1;
        }
    }
}
