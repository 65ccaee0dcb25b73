/**
 * @file qahrs_replay.h
 * @brief Host-only building blocks of the replay tool and the accuracy report: a strict CSV
 * reader, an independent double-precision reference Madgwick filter, and one "engine" interface
 * over every implementation (fixed-point lib/, float and double twins in float/, the reference).
 *
 * Frames as everywhere in qahrs: earth NWU (x north, y west, z up), q maps sensor to earth,
 * quaternions w first, accelerometer +1 g on the up axis at rest.
 */
#ifndef QAHRS_REPLAY_H
#define QAHRS_REPLAY_H

#include <stddef.h>
#include <stdio.h>

/* Which implementations are built in (compile definitions set by tools/replay/CMakeLists.txt). */
#if QAHRS_REPLAY_HAVE_FIXED
#include "qahrs/qahrs_madgwick.h"
#endif
#if QAHRS_REPLAY_HAVE_FLOAT
#include "qahrs_float.h"
#endif
#if QAHRS_REPLAY_HAVE_THF_FIXED
#include "qahrs/qahrs_thf.h"
#endif
#if QAHRS_REPLAY_HAVE_THF_REF
#include "thf_ref_dbl.h"
#include "thf_ref_flt.h"
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* ---------------------------------------------------------------- CSV reader */

/** @brief Longest accepted input line in bytes (without the newline); longer lines are errors. */
#define QAHRS_CSV_MAX_LINE 4096
/** @brief Most columns a header may have. */
#define QAHRS_CSV_MAX_COLS 64
/** @brief Length of the error message buffer of a reader. */
#define QAHRS_CSV_ERR_LEN 256

/** @brief One requested column. */
typedef struct {
    const char *name; /**< header name (matched case-insensitively, surrounding blanks ignored) */
    int required;     /**< 1: the header must have it; 0: optional (value NaN when absent) */
    int allow_nan;    /**< 1: the literal "nan" (any case) reads as NaN; otherwise an error */
} qahrs_csv_col_t;

/**
 * @brief Strict CSV reader state. Fields are separated by commas; blank lines and lines starting
 * with '#' are skipped; CRLF line ends and a UTF-8 byte-order mark are accepted. Every data row
 * must have as many fields as the header. Requested fields must be finite decimal numbers
 * (strtod, whole field consumed, no overflow); other columns are not parsed at all.
 */
typedef struct {
    FILE *f;
    const char *name; /**< input name for messages ("-" or "<stdin>" for standard input) */
    long line;        /**< 1-based number of the line read last */
    long rows;        /**< data rows returned so far */
    int ncols;        /**< number of header fields */
    size_t nreq;      /**< number of requested columns */
    const qahrs_csv_col_t *cols;
    int index[QAHRS_CSV_MAX_COLS]; /**< header field index of each requested column, -1 absent */
    char buf[QAHRS_CSV_MAX_LINE + 2];
    char err[QAHRS_CSV_ERR_LEN]; /**< message of the last error, "name:line: what" */
} qahrs_csv_reader_t;

/**
 * @brief Read the header line and map the requested columns.
 * @return 0, or -1 with r->err set (empty input, missing or duplicate column, overlong line...).
 */
int qahrs_csv_open(qahrs_csv_reader_t *r, FILE *f, const char *name, const qahrs_csv_col_t *cols,
                   size_t ncols);

/**
 * @brief Read the next data row; vals[i] receives requested column i (NaN if optional and absent).
 * @return 1 for a row, 0 at the end of the input, -1 with r->err set on an error.
 */
int qahrs_csv_next(qahrs_csv_reader_t *r, double *vals);

/** @brief True if requested column i is present in the header. */
int qahrs_csv_has(const qahrs_csv_reader_t *r, size_t i);

/* ---------------------------------------------------------------- double reference filter */

/**
 * @brief Independent double-precision Madgwick filter (2010 report equations: gradient step of
 * the gravity and earth-field objective functions with b = [|h_xy|, 0, h_z], normalised step,
 * first-order integration, renormalisation). Used to check the float twin and the fixed code.
 */
typedef struct {
    double q[4]; /**< w, x, y, z */
    double beta; /**< rad/s */
    double dt;   /**< s */
} qahrs_ref_madgwick_t;

/** @brief Identity attitude with the given gain and period. */
void qahrs_ref_init(qahrs_ref_madgwick_t *f, double beta, double dt);
/** @brief 6-axis update (zero accel: gyro only). */
void qahrs_ref_update_imu(qahrs_ref_madgwick_t *f, const double g[3], const double a[3]);
/** @brief 9-axis update (zero mag: IMU update; zero accel: gyro only). */
void qahrs_ref_update_marg(qahrs_ref_madgwick_t *f, const double g[3], const double a[3],
                           const double m[3]);
/** @brief Gradient J^T f of the MARG objective at f->q (unnormalised), exposed for tests. */
void qahrs_ref_marg_gradient(const double q[4], const double a_unit[3], const double m_unit[3],
                             double grad[4]);

/* ---------------------------------------------------------------- attitude helpers (double) */

/**
 * @brief Attitude "settled" on one sample: z_earth along the accelerometer (up), x_earth along the
 * horizontal part of the magnetometer (magnetic north). Without a usable magnetometer (m NULL,
 * zero or parallel to a) the heading is chosen so that the sensor x axis points north (yaw 0).
 * @return 0, or -1 if the accelerometer vector is zero.
 */
int qahrs_replay_settle(const double a[3], const double *m, double q[4]);

/** @brief Roll, pitch, yaw (ZYX, degrees) of a unit quaternion, double precision. */
void qahrs_replay_euler_deg(const double q[4], double rpy[3]);

/** @brief Hamilton product out = a * b (out may alias neither input). */
void qahrs_replay_qmul(const double a[4], const double b[4], double out[4]);

/* ---------------------------------------------------------------- engines */

/** @brief Implementation behind an engine. */
typedef enum {
    QAHRS_IMPL_FIXED = 0, /**< lib/ (Q16.16 API, Q2.30 state) */
    QAHRS_IMPL_FLOAT,     /**< float twin, float precision (qahrs_flt_*) */
    QAHRS_IMPL_DOUBLE,    /**< float twin, double precision (qahrs_dbl_*) */
    QAHRS_IMPL_REF,       /**< independent reference in this folder (double) */
    QAHRS_IMPL_COUNT
} qahrs_impl_t;

/** @brief Filter algorithm. */
typedef enum {
    QAHRS_FILTER_IMU = 0, /**< Madgwick, gyro + accelerometer */
    QAHRS_FILTER_MARG,    /**< Madgwick, gyro + accelerometer + magnetometer */
    QAHRS_FILTER_THF,     /**< tilt-heading filter (qahrs_thf.h), 9-axis, first-sample field */
    QAHRS_FILTER_THF_LEARN, /**< tilt-heading filter, magnetic reference learned */
    QAHRS_FILTER_COUNT
} qahrs_filter_t;

/** @brief Name of an implementation ("fixed", "float", "double", "ref"). */
const char *qahrs_impl_name(qahrs_impl_t impl);
/** @brief Name of a filter ("imu", "marg", "thf", "thf-learn"). */
const char *qahrs_filter_name(qahrs_filter_t filter);
/** @brief Parse a name; @return the value or -1. */
int qahrs_impl_parse(const char *s);
/** @brief Parse a name; @return the value or -1. */
int qahrs_filter_parse(const char *s);
/** @brief True if the implementation was built into this binary (for some filter). */
int qahrs_impl_available(qahrs_impl_t impl);
/** @brief True if this filter exists in this implementation in this binary. The tilt-heading
 * filter's double/float twins are the reference of tests/thf/ref; "ref" has no THF. */
int qahrs_filter_available(qahrs_impl_t impl, qahrs_filter_t filter);

/** @brief Largest magnitude accepted for a Q16.16 input (exclusive): 32767. */
#define QAHRS_REPLAY_FIX16_MAX 32767.0

/** @brief Engine settings (qahrs_engine_default_config fills them). */
typedef struct {
    double beta;        /**< Madgwick gain, rad/s */
    double dt;          /**< sample period, s */
    double accel_one_g; /**< accelerometer reading at 1 g (THF only; Madgwick uses directions) */
} qahrs_engine_cfg_t;

/** @brief beta 0.1, dt 0.01 s, accelerometer in g. */
void qahrs_engine_default_config(qahrs_engine_cfg_t *c);

/** @brief An engine: one filter of one implementation. */
typedef struct {
    qahrs_impl_t impl;
    qahrs_filter_t filter;
    qahrs_engine_cfg_t cfg;
    union {
        qahrs_ref_madgwick_t ref;
#if QAHRS_REPLAY_HAVE_FIXED
        qahrs_madgwick_t fixed;
#endif
#if QAHRS_REPLAY_HAVE_FLOAT
        qahrs_flt_madgwick_t flt;
        qahrs_dbl_madgwick_t dbl;
#endif
#if QAHRS_REPLAY_HAVE_THF_FIXED
        qahrs_thf_t thf_fixed;
#endif
#if QAHRS_REPLAY_HAVE_THF_REF
        thf_flt_t thf_flt;
        thf_dbl_t thf_dbl;
#endif
    } s; /**< the implementation's filter state */
    char err[QAHRS_CSV_ERR_LEN];
} qahrs_engine_t;

/** @brief True if the filter sets its own initial attitude from the first sample (THF). */
int qahrs_filter_self_starting(qahrs_filter_t filter);

/**
 * @brief Set up an engine at the identity attitude (Madgwick; set another with
 * qahrs_engine_set_quat) or awaiting its first sample (tilt-heading filter).
 * @return 0, or -1 with e->err set (filter not built in, bad beta, dt or accel_one_g).
 */
int qahrs_engine_init(qahrs_engine_t *e, qahrs_impl_t impl, qahrs_filter_t filter,
                      const qahrs_engine_cfg_t *cfg);
/**
 * @brief Change the sample period (keeps the attitude). The tilt-heading filter fixes its gains
 * at init: it accepts periods within 1 % of the initial one (and keeps using that one).
 * @return 0 or -1 with e->err set.
 */
int qahrs_engine_set_dt(qahrs_engine_t *e, double dt);
/** @brief Set the attitude (unit quaternion, double); not for self-starting filters.
 * @return 0 or -1 with e->err set. */
int qahrs_engine_set_quat(qahrs_engine_t *e, const double q[4]);
/**
 * @brief One update. g in rad/s, a and m in any units (m ignored by IMU filters; THF takes a in
 * units of cfg.accel_one_g and treats an all-zero m as "no magnetometer"). For the fixed
 * implementation every value must satisfy |x| < 32767 (Q16.16).
 * @return 0, or -1 with e->err set (value out of range for the implementation).
 */
int qahrs_engine_update(qahrs_engine_t *e, const double g[3], const double a[3], const double m[3]);
/** @brief Current attitude as a double quaternion (w first). */
void qahrs_engine_quat(const qahrs_engine_t *e, double q[4]);
/** @brief Current roll, pitch, yaw in degrees, from the implementation's own conversion. */
void qahrs_engine_euler_deg(const qahrs_engine_t *e, double rpy[3]);

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_REPLAY_H */
