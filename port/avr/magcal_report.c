/* The progress and result lines of a magnetometer calibration (see magcal_report.h). */
#include "magcal_report.h"

#include <avr/pgmspace.h>

#include "qahrs/qahrs_error.h"
#include "qahrs_avr.h"

static void put_q16_P(const char *name_P, fix16_t v, uint8_t dec)
{
    qahrs_avr_uart_puts_P(name_P);
    qahrs_avr_uart_put_q16(v, dec);
}

void qahrs_avr_magcal_print_progress(const qahrs_magcal_progress_t *p)
{
    qahrs_avr_uart_puts_P(PSTR("# magcal: progress n="));
    qahrs_avr_uart_put_i32(p->accepted);
    qahrs_avr_uart_puts_P(PSTR(" coverage="));
    qahrs_avr_uart_put_i32(p->coverage_pct);
    qahrs_avr_uart_puts_P(PSTR("%\r\n"));
}

void qahrs_avr_magcal_print_result(int rc, const qahrs_magcal_result_t *r)
{
    qahrs_avr_uart_puts_P(PSTR("# magcal: result rc="));
    qahrs_avr_uart_put_i32(rc);
    qahrs_avr_uart_puts_P(rc == QAHRS_OK ? PSTR(" ok")
                          : rc == QAHRS_ERR_MAGCAL_COVERAGE ? PSTR(" rotate more")
                          : rc == QAHRS_ERR_MAGCAL_QUALITY  ? PSTR(" disturbed")
                                                            : PSTR(" too few or degenerate"
                                                                   " samples"));
    put_q16_P(PSTR(" field="), r->field_gauss, 4);
    put_q16_P(PSTR(" rms_mG="), r->rms_mgauss, 2);
    put_q16_P(PSTR(" unc_hard%="), r->hard_unc_pct, 2);
    put_q16_P(PSTR(" unc_soft%="), r->soft_unc_pct, 2);
    put_q16_P(PSTR(" axis_ratio="), r->axis_ratio, 3);
    qahrs_avr_uart_puts_P(PSTR("\r\n"));
}
