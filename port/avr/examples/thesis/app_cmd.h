/**
 * @file app_cmd.h
 * @brief Line-based serial commands of the example firmware (a small table: add a command by
 * adding a row, e.g. the magnetometer calibration mode).
 *
 *   help                 list the commands
 *   odr <Hz>             14.9 | 59.5 | 119 | 238 | 476 | 952: sensor ODR, loop period, filter rate
 *   out <letters>        a = roll/pitch/yaw, q = quaternion, r = raw counts, t = temperature
 *   cal                  redo the still calibration
 *   stat                 print the status line now (overruns, stack peak, temperature)
 *   magcal [end|stop]    magnetometer calibration mode (APP_MAGCAL builds, app_magcal.h)
 *   reboot               watchdog reset (APP_MAGCAL builds)
 */
#ifndef APP_CMD_H
#define APP_CMD_H

#include <stdint.h>

/** @brief One command: name, handler taking the rest of the line (never NULL). */
typedef struct {
    const char *name; /**< in flash (PSTR) */
    void (*run)(const char *args);
} app_cmd_t;

/** @brief The command table (in flash: PROGMEM) and its length (defined by the application). */
extern const app_cmd_t app_cmds[];
extern const uint8_t app_ncmds;

/** @brief Feed received bytes (call often; never blocks). Runs a command at each end of line. */
void app_cmd_poll(void);

/** @brief Parse a decimal with up to one fraction digit ("59.5") into tenths; -1 if malformed. */
int32_t app_cmd_parse_tenths(const char *s);

#endif /* APP_CMD_H */
