/**
 * @file qahrs_float_api.h
 * @brief Declarations of the float twin, written once for a generic real type.
 *
 * Do not include this file directly: include qahrs_float.h, which expands it twice,
 *  - with R = float  and the prefix qahrs_flt_ (library qahrs_float), and
 *  - with R = double and the prefix qahrs_dbl_ (library qahrs_double).
 * Below, `R` stands for the real type and `PFX_name` for qahrs_flt_name / qahrs_dbl_name.
 * (No include guard on purpose.)
 */
#if !defined(QAHRS_FLT_R) || !defined(QAHRS_FLT_FN) || !defined(QAHRS_FLT_T)
#error "include qahrs_float.h, not qahrs_float_api.h"
#endif

/**
 * @brief Madgwick filter state. Members are public: q is the estimate (w, x, y, z; sensor -> NWU),
 * beta the gradient gain in rad/s (0 = pure gyro integration), dt the sample period in s.
 * Change beta or dt at any time; the next update uses them.
 */
typedef struct {
    QAHRS_FLT_R q[4];
    QAHRS_FLT_R beta;
    QAHRS_FLT_R dt;
} QAHRS_FLT_T(madgwick);

/**
 * @brief Start at the identity attitude with gain @p beta (rad/s) and sample rate @p rate_hz.
 * @return 0, or -1 (QAHRS_ERR_INVAL) for NULL, beta < 0 or a rate that is not > 0 (f untouched).
 */
int QAHRS_FLT_FN(madgwick_init)(QAHRS_FLT_T(madgwick) * f, QAHRS_FLT_R beta, QAHRS_FLT_R rate_hz);

/** @brief Set the attitude (normalised; a zero q is refused with -1 and leaves f unchanged). */
int QAHRS_FLT_FN(madgwick_set_quat)(QAHRS_FLT_T(madgwick) * f, const QAHRS_FLT_R q[4]);

/**
 * @brief 6-axis update (report section 3, IMU form).
 * @param g angular rate, rad/s, sensor frame
 * @param a accelerometer, any unit (direction only); an exactly zero vector skips the gradient
 *          step (gyro integration only)
 */
void QAHRS_FLT_FN(madgwick_update_imu)(QAHRS_FLT_T(madgwick) * f, const QAHRS_FLT_R g[3],
                                       const QAHRS_FLT_R a[3]);

/**
 * @brief 9-axis update (report section 3 with the magnetic distortion compensation of 3.4:
 * h = q m q*, b = [sqrt(hx^2 + hy^2), 0, hz], using the previous estimate).
 * @param m magnetometer, any unit (direction only); an exactly zero vector falls back to the IMU
 *          update. A zero accelerometer vector skips the gradient step.
 */
void QAHRS_FLT_FN(madgwick_update_marg)(QAHRS_FLT_T(madgwick) * f, const QAHRS_FLT_R g[3],
                                        const QAHRS_FLT_R a[3], const QAHRS_FLT_R m[3]);

/**
 * @brief Euler angles ZYX (R = Rz(yaw) Ry(pitch) Rx(roll)) of a unit quaternion, radians:
 * rpy = {roll, pitch, yaw}, roll and yaw in (-pi, pi], pitch in [-pi/2, pi/2].
 * Gimbal lock: when 1 - |sin pitch| < 4 eps (|pitch| within sqrt(8 eps) rad of 90 deg: 2.4e-6 deg
 * for double, 0.056 deg for float) pitch is exactly +-pi/2, roll is 0 and yaw carries the rotation
 * about the vertical (yaw - roll at +90, yaw + roll at -90). Elsewhere pitch = atan2(sin, cos).
 */
void QAHRS_FLT_FN(quat_to_euler)(const QAHRS_FLT_R q[4], QAHRS_FLT_R rpy[3]);

/** @brief As quat_to_euler, in degrees. */
void QAHRS_FLT_FN(quat_to_euler_deg)(const QAHRS_FLT_R q[4], QAHRS_FLT_R rpy[3]);

/** @brief Rotation matrix (row-major) with v_E = R v_S, of a unit quaternion. */
void QAHRS_FLT_FN(quat_to_matrix)(const QAHRS_FLT_R q[4], QAHRS_FLT_R r[9]);

/** @brief The earth's up direction in the sensor frame, R^T [0 0 1] (what a still accel reads). */
void QAHRS_FLT_FN(quat_gravity)(const QAHRS_FLT_R q[4], QAHRS_FLT_R up[3]);

/**
 * @brief LSM9DS1 gyro counts to rad/s. @p fs is the dense full-scale index of qahrs_units.h:
 * 0, 1, 2 = 245, 500, 2000 dps (8.75, 17.5, 70 mdps/LSB). @return 0, or -1 for a bad fs / NULL.
 */
int QAHRS_FLT_FN(units_gyro)(int fs, const int16_t raw[3], QAHRS_FLT_R out[3]);

/** @brief Accel counts to g; fs 0..3 = 2, 4, 8, 16 g (0.061, 0.122, 0.244, 0.732 mg/LSB). */
int QAHRS_FLT_FN(units_accel)(int fs, const int16_t raw[3], QAHRS_FLT_R out[3]);

/** @brief Mag counts to gauss; fs 0..3 = 4, 8, 12, 16 gauss (0.14, 0.29, 0.43, 0.58 mgauss/LSB). */
int QAHRS_FLT_FN(units_mag)(int fs, const int16_t raw[3], QAHRS_FLT_R out[3]);

/** @brief rad/s per gyro count of full-scale index @p fs (as units_gyro); 0 for a bad index. */
QAHRS_FLT_R QAHRS_FLT_FN(units_gyro_per_lsb)(int fs);
/** @brief g per accel count of full-scale index @p fs (as units_accel); 0 for a bad index. */
QAHRS_FLT_R QAHRS_FLT_FN(units_accel_per_lsb)(int fs);
/** @brief Gauss per mag count of full-scale index @p fs (as units_mag); 0 for a bad index. */
QAHRS_FLT_R QAHRS_FLT_FN(units_mag_per_lsb)(int fs);

/** @brief Magnetometer model m = S (u - h): soft-iron matrix s (row-major) and hard-iron h. */
typedef struct {
    QAHRS_FLT_R s[9];
    QAHRS_FLT_R h[3];
} QAHRS_FLT_T(magcal);

/** @brief Identity model (S = I, h = 0). */
void QAHRS_FLT_FN(magcal_identity)(QAHRS_FLT_T(magcal) * c);

/**
 * @brief Model from MATLAB `[A, b] = magcal(...)`, whose correction is the row-vector product
 * corrected = (u - b) * A. Here S = A^T and h = b. @p a is A row-major as MATLAB prints it.
 */
void QAHRS_FLT_FN(magcal_from_matlab)(QAHRS_FLT_T(magcal) * c, const QAHRS_FLT_R a[9],
                                      const QAHRS_FLT_R b[3]);

/** @brief m = S (u - h). */
void QAHRS_FLT_FN(magcal_apply)(const QAHRS_FLT_T(magcal) * c, const QAHRS_FLT_R u[3],
                                QAHRS_FLT_R m[3]);

/** @brief Bias averaging accumulator over raw int16 samples (exact integer sums). */
typedef struct {
    int32_t sum[3];       /**< sum of (raw - first) */
    int16_t first[3];     /**< first sample (offset that keeps the sums small) */
    int16_t min[3], max[3];
    QAHRS_FLT_R sumsq[3]; /**< sum of (raw - first)^2 */
    uint16_t n;
} QAHRS_FLT_T(bias);

/** @brief Result of bias averaging, in counts. */
typedef struct {
    QAHRS_FLT_R mean[3];   /**< per-axis mean */
    QAHRS_FLT_R stddev[3]; /**< per-axis standard deviation (population) */
    int32_t ptp[3];        /**< per-axis peak-to-peak (max - min) */
    int up_axis;           /**< accel variant: +-1, +-2, +-3 for the axis found facing up; else 0 */
} QAHRS_FLT_T(bias_result);

/** @brief Clear the accumulator. */
void QAHRS_FLT_FN(bias_reset)(QAHRS_FLT_T(bias) * b);

/** @brief Add one raw sample. @return 0, or -1 when 65535 samples are already in. */
int QAHRS_FLT_FN(bias_add)(QAHRS_FLT_T(bias) * b, const int16_t raw[3]);

/** @brief Mean, standard deviation and peak-to-peak. @return 0, or -3 (DEGENERATE) for n = 0. */
int QAHRS_FLT_FN(bias_finish)(const QAHRS_FLT_T(bias) * b, QAHRS_FLT_T(bias_result) * out);

/**
 * @brief Accelerometer variant: as bias_finish, then the axis whose mean has the largest
 * magnitude is taken as facing up (either sign) and +-one_g_counts is removed from its mean.
 */
int QAHRS_FLT_FN(bias_finish_accel)(const QAHRS_FLT_T(bias) * b, QAHRS_FLT_R one_g_counts,
                                    QAHRS_FLT_T(bias_result) * out);
