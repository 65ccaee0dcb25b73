/*
 * Shared by the firmware tests (test_firmware_sim, test_magcal_loop_rates): the distortion the
 * calibration sessions use and the heading check of a calibration against it, in double
 * precision with the true attitude.
 */
#ifndef QAHRS_TEST_HEADING_CHECK_H
#define QAHRS_TEST_HEADING_CHECK_H

#include "qahrs_sim.h"

/** q = qz(yaw) qy(pitch) qx(roll) (ZYX), radians. */
qahrs_sim_quat_t hc_euler_to_quat(double roll, double pitch, double yaw);

/** out = q v q* */
void hc_qrot(qahrs_sim_quat_t q, const double v[3], double out[3]);

/** A distortion unlike app_config.h's: symmetric soft iron 8-15 %, hard iron about the field,
 * LSM9DS1-like magnetometer noise (3.2 / 4.1 mgauss). */
void hc_other_iron(qahrs_sim_config_t *c);

/**
 * Heading RMS (deg) of a calibration m = S (raw - h_counts) (raw in 0.14 mgauss counts, not
 * rounded, noise-free) against c's field and distortion, with the true attitude for tilt
 * compensation: headings 0..350 step 10 at level and at tilt_deg roll or pitch either way.
 */
double hc_heading_rms(const qahrs_sim_config_t *c, const double S[3][3], const double h_counts[3],
                      double tilt_deg);

#endif
