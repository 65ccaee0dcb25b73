/**
 * @file magcal_report.h
 * @brief The progress and result lines of a magnetometer calibration on the UART (AVR firmware).
 *
 * One printer for every firmware that runs the calibration (the example firmware's calibration
 * mode, the calibration firmware examples/calibrate), so that hosts and tests parse one format.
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

/** @brief Print "# magcal: progress n=<accepted> coverage=<coverage_pct>%\r\n". */
void qahrs_avr_magcal_print_progress(const qahrs_magcal_progress_t *p);

#endif
