/**
 * @file magcal_report.h
 * @brief The result line of a magnetometer calibration solve on the UART (AVR firmware).
 *
 * One printer for every firmware that runs the calibration (the example firmware's calibration
 * mode, the calibration firmware of the tests), so that hosts and tests parse one format.
 */
#ifndef QAHRS_AVR_MAGCAL_REPORT_H
#define QAHRS_AVR_MAGCAL_REPORT_H

#include "qahrs/qahrs_magcal.h"

/**
 * @brief Print "# magcal: result rc=<rc> <ok|rotate more|disturbed|too few or degenerate
 * samples> field=... rms_mG=... unc_hard%=... unc_soft%=... axis_ratio=...\r\n".
 * @param rc  the return code of qahrs_magcal_solve()
 * @param r   its result (the quality figures are printed whatever rc is)
 */
void qahrs_avr_magcal_print_result(int rc, const qahrs_magcal_result_t *r);

#endif
