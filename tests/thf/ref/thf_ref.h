/**
 * @file thf_ref.h
 * @brief Floating-point reference of the tilt-heading filter (qahrs_thf), compiled twice from one
 * source: REAL = double (functions thf_dbl_*) and REAL = float (thf_flt_*).
 *
 * Written from the design in the issue, independently of the fixed-point code in lib/: it is the
 * yardstick the fixed-point filter is tested against. Earth frame NWU, q maps sensor to earth.
 * Include with THF_REAL and THF_PFX defined, or include thf_ref_dbl.h / thf_ref_flt.h.
 */
#if !defined(THF_REAL) || !defined(THF_PFX)
#error "define THF_REAL and THF_PFX (or include thf_ref_dbl.h / thf_ref_flt.h)"
#endif

#include <stdint.h>

#define THF_CAT2(a, b) a##b
#define THF_CAT(a, b)  THF_CAT2(a, b)
#define THF_N(name)    THF_CAT(THF_PFX, name)

/** @brief Settings (SI units; thresholds are fixed to VQF's published values in the source). */
typedef struct {
    THF_REAL rate_hz;  /**< sample rate */
    THF_REAL tau_acc;  /**< inclination: time constant of each low-pass section and of the
                            correction loop, s (0 = no accelerometer correction) */
    THF_REAL tau_mag;  /**< heading correction time constant, s (0 = no heading correction) */
    int rest_bias;     /**< 1: estimate the gyro bias at rest */
    int mag_rejection; /**< 1: magnetic disturbance rejection */
    int learn_ref;     /**< 0: the first sample's field is the reference; 1: learn it */
} THF_N(settings_t);

/** @brief State. */
typedef struct {
    THF_N(settings_t) s;
    THF_REAL dt, k_rest, k_acc, k_mag, k_ref, k_cur;
    long und_n; /* 0.5 s in samples; the other durations are multiples of it */
    long rest_n, block_n, reject_n, new_n, first_n;
    int started;
    THF_REAL q[4];
    THF_REAL glp[3], alp[3];
    long rest_count;
    THF_REAL bsum[3], bias[3];
    long bcount;
    int rest;
    THF_REAL s1[2], s2[2];
    THF_REAL ref_h, ref_v, cand_h, cand_v, cur_h, cur_v; /* cur: smoothed field (tau 0.05 s) */
    int has_ref, disturbed;
    long reject_count, cand_count, und_count; /* und: consistent samples in a row */
} THF_N(t);

void THF_N(default_settings)(THF_N(settings_t) * s, THF_REAL rate_hz);
void THF_N(init)(THF_N(t) * f, const THF_N(settings_t) * s);
/** gyro rad/s, accel in g, mag in any unit (NULL = no magnetometer). */
void THF_N(update)(THF_N(t) * f, const THF_REAL gyro[3], const THF_REAL acc_g[3],
                   const THF_REAL *mag);
