/**
 * @file magcal_session.h
 * @brief Double-precision generator of magnetometer calibration sessions for the magcal tests
 * and tools: a distorted LSM9DS1 magnetometer (symmetric soft iron, hard iron, noise, 0.14
 * mgauss/LSB quantisation at +-4 gauss) seen in a sequence of attitudes.
 *
 * Frames as in the project: earth NWU, R maps sensor to earth, field m_E = F [cos dip, 0, -sin
 * dip].
 */
#ifndef MAGCAL_SESSION_H
#define MAGCAL_SESSION_H

#include <stddef.h>
#include <stdint.h>

typedef struct {
    uint64_t s;
} ms_rng_t;

/** @brief Session shapes. */
typedef enum {
    MS_FULL = 0, /**< independent uniformly random attitudes (tumbling over the whole sphere) */
    MS_HAND,     /**< by hand: smooth full-heading turns, tilt within +-tilt_deg */
    MS_FLAT,     /**< turning on a table: heading only */
} ms_kind_t;

typedef struct {
    double w[3][3];  /**< soft iron (symmetric): raw = W B + h */
    double h[3];     /**< hard iron, gauss */
    double field;    /**< gauss */
    double dip_deg;  /**< inclination, positive down */
    double noise[3]; /**< RMS noise per axis, gauss */
    double lsb;      /**< gauss per count */
} ms_sensor_t;

typedef struct {
    ms_kind_t kind;
    double tilt_deg;      /**< MS_HAND tilt limit */
    double rate_hz;       /**< MS_HAND / MS_FLAT sample rate */
    size_t offered;       /**< readings produced */
    double disturb_gauss; /**< >0: an earth-fixed disturbance of this size during the middle 40 % */
} ms_session_t;

void ms_seed(ms_rng_t *r, uint64_t seed);
double ms_uniform(ms_rng_t *r);
double ms_normal(ms_rng_t *r);

/** @brief Random sensor: soft iron 10-20 % per axis with +-10 % coupling, hard iron 0..3 F. */
void ms_random_sensor(ms_rng_t *r, ms_sensor_t *s);

/** @brief Rotation (sensor -> NWU) from ZYX Euler angles in degrees. */
void ms_euler_to_r(double roll_deg, double pitch_deg, double yaw_deg, double rot[3][3]);

/** @brief Noise-free distorted reading in gauss for attitude rot. */
void ms_measure(const ms_sensor_t *s, const double rot[3][3], double out[3]);

/** @brief Generate ses->offered raw readings (counts, noise and quantisation included). */
void ms_generate(ms_rng_t *r, const ms_sensor_t *s, const ms_session_t *ses, int16_t (*raw)[3]);

/**
 * @brief Heading RMS (degrees) of a calibration m = S (raw - h) (S unitless, h in counts), over
 * headings 0..350 step 10 at level and at tilts up to max_tilt_deg, with the true gravity used for
 * tilt compensation and the true (noise-free) distorted reading as input.
 */
double ms_heading_rms(const ms_sensor_t *s, const double S[3][3], const double h_counts[3],
                      double max_tilt_deg);

#endif
