/**
 * @file qahrs_sim.h
 * @brief Host-side motion and sensor simulator (double precision) for tests, benches and the
 * virtual LSM9DS1. Frames as in qahrs_types.h: earth NWU, q maps sensor to earth.
 *
 * Library `qahrs_sim` (host only) and the command-line tool `qahrs-sim` (sim/cli, `--help`),
 * which writes the CSV of qahrs_sim_write_csv to stdout.
 *
 * Truth: the body rate is constant over each sample interval (t_{k-1}, t_k] and the attitude is
 * advanced by the exact exponential of that rate, so integrating gyro_true with an exact
 * constant-rate step reproduces q to round-off (tests/sim: < 1e-11 deg over 14k-570k samples).
 *
 * Scenarios (all randomness from `seed`; q(0) = q0 and the motion is applied on the sensor side):
 *  - STATIC: q0 (default roll 20, pitch -30, yaw 50 deg), rates exactly 0.
 *  - CONST_RATE: rate_dps (default 10) about axis (default z); q(t) = q0 exp(w t) in closed form.
 *  - SLOW_ROTATION: per axis an offset of up to +-1 dps plus three sines of 0.5-1.5 dps with periods
 *    10-100 s (peak |w| a few dps).
 *  - STEPS_90: rest 2 s, 90-degree minimum-jerk turn in 1 s (peak 168.75 dps), repeated; the
 *    turn axis is a sensor axis (random sign) and changes every turn. Rests are exactly still.
 *  - VIGOROUS: three sines per axis (0.2-2.5 Hz), scaled so that the largest |w| over the run
 *    equals rate_dps (default 500).
 *  - MULTI_AXIS: yaw swings +-180 deg (35-65 s period), tilt up to tilt_deg (default 60) about a
 *    slowly turning horizontal axis (10-20 s period): tens of dps.
 *  - HAND_ROTATION: a full heading turn every 8-12 s, tilt +-tilt_deg (default 45) swung every
 *    4-6 s about a horizontal axis turning every 15-30 s (magnetometer calibration by hand).
 *  Tilt bounds are relative to q0's z axis (from the earth's up when q0 is level, as by default).
 *
 * Sensor model: accel_true = R^T ([0 0 1] + a_lin), mag_true = R^T F [cos dip, 0, -sin dip];
 * gyro = gyro_true + bias + n_g, accel = accel_true + bias + n_a, mag = S_dist mag_true + h + n_m
 * with white Gaussian noise when `noise` is set (xorshift64* + Box-Muller; motion and noise use
 * separate random streams, so the trajectory does not depend on `noise`).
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
    double rate_dps;   /**< CONST_RATE rate (default 10), or peak rate for VIGOROUS (default 500) */
    double tilt_deg;   /**< HAND_ROTATION tilt range (default 45); MULTI_AXIS tilt bound (60) */
    qahrs_sim_quat_t q0; /**< initial attitude */
    /* earth */
    double field_gauss; /**< magnetic field strength (default 0.5) */
    double dip_deg;     /**< inclination, positive down (default 65) */
    /* sensor errors (applied to the measured values only) */
    int noise;                 /**< 0: no noise (default); the figures below apply when set */
    double gyro_noise_dps;     /**< std per sample; default 0.03 dps/sqrt(Hz) * sqrt(rate/2) */
    double accel_noise_g;      /**< std per sample; default 0.0015 g */
    double mag_noise_gauss;    /**< std per sample; default 0.002 gauss */
    double gyro_bias_dps[3];   /**< constant gyro bias, deg/s (gyro output is in rad/s) */
    double accel_bias_g[3];    /**< constant accelerometer bias */
    double hard_iron_gauss[3]; /**< h: measured = S_dist * true + h */
    double soft_iron[3][3];    /**< S_dist (identity by default) */
    double lin_accel_g;        /**< peak linear acceleration added to the specific force (0 default);
                                    earth frame, one 0.3-1.5 Hz sine per axis, |a_lin| <= this */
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

/**
 * @brief Write samples as CSV: a header line, then t,gx,gy,gz,ax,ay,az,mx,my,mz,qw,qx,qy,qz per
 * sample (s, rad/s, g, gauss; the MEASURED readings and the TRUE attitude), printed with %.17g so
 * that qahrs_sim_read_csv gets back the same doubles. @return 0 or QAHRS_ERR_INVAL.
 */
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

/**
 * @brief Streaming generation, for runs too long to hold in memory (600 s at 952 Hz is 105 MB as
 * an array). The samples are identical to qahrs_sim_generate's.
 *
 *     qahrs_sim_stream_t *st = qahrs_sim_stream_open(&cfg);
 *     qahrs_sim_sample_t s;
 *     while (qahrs_sim_stream_next(st, &s) == 1) { ... }
 *     qahrs_sim_stream_close(st);
 */
typedef struct qahrs_sim_stream qahrs_sim_stream_t;

/** @brief Start a run (copies the configuration). @return NULL if invalid or out of memory. */
qahrs_sim_stream_t *qahrs_sim_stream_open(const qahrs_sim_config_t *c);

/** @brief Next sample. @return 1 when one was written, 0 at the end, QAHRS_ERR_INVAL for NULL. */
int qahrs_sim_stream_next(qahrs_sim_stream_t *st, qahrs_sim_sample_t *out);

/** @brief End a run (NULL is fine). */
void qahrs_sim_stream_close(qahrs_sim_stream_t *st);

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_SIM_H */
