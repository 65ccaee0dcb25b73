/*
 * The smallest complete use of qahrs: raw LSM9DS1 counts -> physical units -> magnetometer model
 * -> Madgwick MARG -> roll/pitch/yaw. The same file builds for the host and for AVR.
 * Input here is synthetic: the device lies still, tilted 30 deg in roll, x axis pointing north.
 */
#include <stdint.h>

#include "qahrs/qahrs.h"

#if !defined(__AVR__)
#include <stdio.h>
#endif

int main(void)
{
    /* Still, rolled +30 deg about x: gravity up appears as (0, sin30, cos30) g in the sensor
     * frame; the field (0.5 G, 65 deg dip, NWU north) as (cos65, -sin65 sin30, -sin65 cos30)*0.5.
     * Counts for +-4 g (0.122 mg/LSB) and +-4 gauss (0.14 mgauss/LSB); the gyro reads zero. */
    const int16_t gyro_raw[3] = {0, 0, 0};
    const int16_t accel_raw[3] = {0, 4098, 7099};
    const int16_t mag_raw[3] = {1509, -1618, -2803};

    qahrs_madgwick_t filter;
    const qahrs_madgwick_settings_t settings = {F16(0.1), F16(119)}; /* beta, rate in Hz */
    if (qahrs_madgwick_init(&filter, &settings) != QAHRS_OK) {
        return 1;
    }
    qahrs_magmodel_t mag_model;
    qahrs_magmodel_identity(&mag_model); /* replace by your calibration: m = S (u - h) */

    qahrs_euler_t rpy = {0, 0, 0};
    for (int i = 0; i < 119 * 20; i++) { /* 20 s at 119 Hz */
        qahrs_vec3_t g, a, u, m;
        qahrs_units_gyro(QAHRS_GYRO_FS_500, gyro_raw, &g);
        qahrs_units_accel(QAHRS_ACCEL_FS_4G, accel_raw, &a);
        qahrs_units_mag(QAHRS_MAG_FS_4GS, mag_raw, &u);
        qahrs_magmodel_apply(&mag_model, &u, &m);
        qahrs_madgwick_update_marg(&filter, &g, &a, &m);
    }
    qahrs_quat_to_euler_deg(qahrs_madgwick_quat(&filter), &rpy);
#if !defined(__AVR__)
    printf("roll %.2f pitch %.2f yaw %.2f deg\n", fix16_to_float(rpy.roll),
           fix16_to_float(rpy.pitch), fix16_to_float(rpy.yaw));
    /* Truth: roll 30, pitch 0, yaw 0. */
    if (fix16_abs(rpy.roll - F16(30)) > F16(1) || fix16_abs(rpy.pitch) > F16(1) ||
        fix16_abs(rpy.yaw) > F16(1)) {
        return 2;
    }
#endif
    return rpy.roll == 0; /* keeps the AVR build from discarding the computation */
}
