/**
 * @file qahrs_sim.h
 * @brief Host-side motion and sensor simulator (double precision) for tests, benches and the
 * virtual LSM9DS1. Frames as in qahrs_types.h: earth NWU, q maps sensor to earth.
 */
#ifndef QAHRS_SIM_H
#define QAHRS_SIM_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

/** @brief Quaternion (w first), double precision. */
typedef struct {
    double w, x, y, z;
} qahrs_sim_quat_t;

/** @brief Motion scenarios. */
typedef enum {
    QAHRS_SIM_STATIC = 0,    /**< fixed tilted attitude */
    QAHRS_SIM_CONST_RATE,    /**< exact constant body rate `rate_dps` about `axis` */
    QAHRS_SIM_SLOW_ROTATION, /**< slow smooth multi-axis rotation (a few deg/s) */
    QAHRS_SIM_STEPS_90,      /**< 90-degree turns about changing axes with rests between */
    QAHRS_SIM_VIGOROUS,      /**< random smooth motion with rates up to `rate_dps` (default 500) */
    QAHRS_SIM_MULTI_AXIS,    /**< moderate multi-axis motion (tens of deg/s), tilts up to ~60 deg */
    QAHRS_SIM_HAND_ROTATION, /**< magnetometer calibration by hand: full heading, tilt +-`tilt_deg` */
    QAHRS_SIM_SCENARIO_COUNT
} qahrs_sim_scenario_t;

/** @brief Simulation settings (fill with qahrs_sim_default_config, then adjust). */
typedef struct {
    qahrs_sim_scenario_t scenario;
    double rate_hz;    /**< sample rate */
    double duration_s; /**< length */
    uint32_t seed;     /**< all randomness is deterministic in the seed */
    double axis[3];    /**< rotation axis (CONST_RATE), sensor frame, need not be unit */
    double rate_dps;   /**< CONST_RATE rate, or peak rate for VIGOROUS */
    double tilt_deg;   /**< HAND_ROTATION tilt range */
    qahrs_sim_quat_t q0; /**< initial attitude */
    /* earth */
    double field_gauss; /**< magnetic field strength (default 0.5) */
    double dip_deg;     /**< inclination, positive down (default 65) */
    /* sensor errors (applied to the measured values only) */
    int noise;                 /**< 0: no noise */
    double gyro_noise_dps;     /**< white noise std per sample (default LSM9DS1-like) */
    double accel_noise_g;      /**< white noise std per sample */
    double mag_noise_gauss;    /**< white noise std per sample */
    double gyro_bias_dps[3];   /**< constant gyro bias */
    double accel_bias_g[3];    /**< constant accelerometer bias */
    double hard_iron_gauss[3]; /**< h: measured = S_dist * true + h */
    double soft_iron[3][3];    /**< S_dist (identity by default) */
    double lin_accel_g;        /**< peak linear acceleration added to the specific force (0 default) */
} qahrs_sim_config_t;

/** @brief One sample: truth and measurement, sensor frame. */
typedef struct {
    double t;               /**< seconds from 0 */
    qahrs_sim_quat_t q;     /**< true attitude at t, sensor -> NWU */
    double gyro_true[3];    /**< true body rate, rad/s (mean over the interval ending at t) */
    double accel_true[3];   /**< true specific force, g (+1 g up at rest) */
    double mag_true[3];     /**< true field, gauss */
    double gyro[3];         /**< measured, rad/s (bias + noise) */
    double accel[3];        /**< measured, g */
    double mag[3];          /**< measured, gauss (iron distortion + noise) */
} qahrs_sim_sample_t;

/** @brief Defaults for a scenario: no sensor errors, noise off, 0.5 G field at 65 deg dip. */
void qahrs_sim_default_config(qahrs_sim_config_t *c, qahrs_sim_scenario_t s, double rate_hz,
                              double duration_s);

/** @brief Number of samples the configuration produces (floor(duration*rate) + 1). */
size_t qahrs_sim_count(const qahrs_sim_config_t *c);

/**
 * @brief Generate up to n samples into out (out[0] at t = 0).
 * The true attitude history is integrated exactly (closed-form per step) so that
 * gyro_true reproduces q to double precision.
 * @return number of samples written, or a negative qahrs error code.
 */
long qahrs_sim_generate(const qahrs_sim_config_t *c, qahrs_sim_sample_t *out, size_t n);

/** @brief Write samples as CSV: t,gx,gy,gz,ax,ay,az,mx,my,mz,qw,qx,qy,qz (rad/s, g, gauss). */
int qahrs_sim_write_csv(FILE *f, const qahrs_sim_sample_t *s, size_t n);

/** @brief Hamilton product a*b. */
qahrs_sim_quat_t qahrs_sim_qmul(qahrs_sim_quat_t a, qahrs_sim_quat_t b);

/** @brief Angle in degrees between two attitudes (0..180), sign of q ignored. */
double qahrs_sim_angle_deg(qahrs_sim_quat_t a, qahrs_sim_quat_t b);

/* ---- additions (after the original contract) ---- */

/**
 * @brief Read a CSV written by qahrs_sim_write_csv (header and '#' lines skipped).
 * Fills t, gyro, accel, mag and q of up to n samples (the *_true fields are zeroed).
 * @return number of samples read, or QAHRS_ERR_INVAL (-1) for a malformed line.
 */
long qahrs_sim_read_csv(FILE *f, qahrs_sim_sample_t *out, size_t n);

/** @brief Lower-case name of a scenario ("static", "const_rate", ...), NULL if out of range. */
const char *qahrs_sim_scenario_name(qahrs_sim_scenario_t s);

/** @brief Scenario from its name (case-insensitive, '-' or '_'), or QAHRS_ERR_INVAL (-1). */
int qahrs_sim_scenario_from_name(const char *name);

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_SIM_H */
