/**
 * @file qahrs_magcal.h
 * @brief On-device magnetometer calibration (hard iron + symmetric soft iron), 264 bytes of state.
 *
 * Model: a raw reading r (counts) of a field B is r = W B + h + noise, W the soft-iron matrix,
 * h the hard-iron offset. The calibration returns h and a symmetric S with det(S) = 1 such that
 *
 *     m = lsb * S (r - h)      (gauss; lsb = sensor sensitivity in gauss/LSB)
 *
 * lies on a sphere of radius field_gauss. (S recovers W^-1 up to a scale and a rotation; a
 * symmetric S is the usual choice and what MATLAB's magcal returns.) MATLAB equivalent, row
 * vectors: corrected = (u - b) * A with A = S (symmetric) and b = lsb * h (gauss); see
 * qahrs_magcal_to_matlab().
 *
 * How it works (the sample path is integer only; the one-off solve is single-precision float,
 * bit-exact between avr-libc and IEEE hosts, see qahrs_magcal.c):
 *  1. Sampling, qahrs_magcal_add() (or in parts: qahrs_magcal_offer() + _step()): a
 *     reading is accepted when it moved at least `min_step` counts on some axis since the last
 *     accepted one (dwelling in one orientation would weight it). It is centred on the first
 *     accepted reading and reduced to u = (r - r0 + 8) >> 4 (|u| <= 1023). The 35 exact sums of
 *     x^a y^b z^c (a+b+c <= 4) are accumulated: degree 1..2 in int32, degree 3..4 as 64-bit sums
 *     kept in two 32-bit words. The sums are exact and independent of sample order.
 *  2. Solve, qahrs_magcal_solve() (once, outside the sample loop): the sums are re-centred
 *     exactly on their mean (int64) and only then converted to float; the noise bias of every
 *     moment is removed (adjusted least squares: Hermite-polynomial correction with the
 *     configured sensor noise; without it
 *     partial coverage biases the hard iron in proportion to noise^2: in a double-precision
 *     prototype, 2047 by-hand samples gave 2.7 deg median heading RMS without it, 0.35 with it);
 *     the 10-parameter quadric is fitted by least squares with the constant term fixed (the mean
 *     lies inside the ellipsoid), through a Cholesky factorisation of the 10x10 moment
 *     matrix. A 3x3 cyclic Jacobi eigen-decomposition of A gives the centre h = -A^-1 b / 2,
 *     k = h'Ah - 1, the shape M = A/k and its symmetric square root S (normalised to det 1);
 *     results leave as Q16.16 / Q2.30, saturated (never NaN).
 *  3. Quality gate, from the solve itself:
 *     - QAHRS_ERR_MAGCAL_QUALITY ("disturbed"): RMS radial residual > 2x the expected noise
 *       (sensor noise and the 16-count reduction step), or field outside 0.15 .. 0.80 gauss;
 *     - QAHRS_ERR_MAGCAL_COVERAGE ("rotate more"): not an ellipsoid (an eigenvalue <= 0), axis
 *       ratio > 2, or predicted 1-sigma hard-iron or soft-iron uncertainty > 1 %. The
 *       uncertainty is the least-squares covariance (Cholesky factor and measured residual)
 *       propagated to h and S, evaluated across the mean field direction of the session (the
 *       direction from the centre to the mean of the samples). Along that direction a by-hand
 *       session (+-30 deg tilt) determines offset and scale only to ~2 % (reported in
 *       hard_unc_axial_pct / soft_unc_axial_pct); it matters for heading only at large tilts.
 *     Deliberate deviation from the literal rule ("hard- and soft-iron uncertainty
 *     <= 1 %" in every direction): that rule rejects every by-hand session (tests/magcal, 100
 *     sessions +-30 deg tilt: mean predicted uncertainty across the field 0.42 % hard / 0.34 %
 *     soft, along it 2.06 % / 1.30 %; none of the 98 accepted ones is <= 1 % along it, yet their
 *     heading RMS median is 0.43 deg). All four figures are in the result, printed by
 *     qahrs-magcal and by the tests; a caller wanting the literal rule checks
 *     hard_unc_axial_pct and soft_unc_axial_pct <= 1 % as well.
 *
 * Accuracy (tests/magcal, 100 simulated sessions each, LSM9DS1 noise 3.2/3.2/4.1 mgauss and
 * 0.14 mgauss/LSB, soft iron 10-20 % with +-10 % coupling, hard iron up to 3x the field): heading
 * RMS median / 90th percentile 0.054 / 0.075 deg (full coverage, 2047 samples), 0.17 / 0.28 deg
 * (200 samples), 0.43 / 0.78 deg (by hand, +-30 deg tilt, 60 s, ~1000 samples); with the
 * project simulator's slower by-hand motion (qahrs_sim HAND_ROTATION, one turn per 8-12 s) 120 s
 * (~1100 samples) give 0.38 / 0.84 deg, 60 s (~570 samples) only 0.54 / 1.26 deg: rotate until
 * about 1000 samples are accepted.
 *
 * Cost (ATmega328P, avr-gcc 5.4, simavr, tests/magcal/test_magcal_avr and the bench, measured
 * 2026-12-21): state 264 bytes; add <= 6.6 k cycles per accepted sample (offer <= 0.73 k, then 4
 * steps <= 2.09 k each), <= 0.78 k for a skipped one; solve ~1.05 M cycles (0.066 s), 134 bytes of
 * stack plus the 670-byte work area (transient, caller-provided: it may overlay any other buffer).
 * Flash: on AVR the file is compiled for size without inlining (and -mcall-prologues -mstrict-X,
 * lib/CMakeLists.txt), except the sampling work (-O2): the sampling half is 1.70 KB, the whole
 * module 9.3 KB (with the 176 B kernel qahrs_acc_mul24), 8,025 B of it linked into a firmware that
 * calibrates (bench: bench_fixed_magcal.elf), plus avr-libc's float routines (1,316 B, shared with
 * any other float user; no libm function is used) and 468 B of libgcc 64-bit helpers (the
 * example firmware builds its calibration mode as one -Os LTO program, thesis_magcal.elf:
 * 36,792 B in all, port/avr/README.md). The 64-bit fixed-point solve this replaced
 * was 18,085 B plus 1.1 KB of libgcc. The linked part is within the 8 KB (8,192 B) since
 * the third size round (2026-12-21; 8,456 B linked before it); port/avr/examples/calibrate
 * is also a separate calibration firmware that stores the EEPROM record (port/avr/magcal_store.h)
 * an application loads at boot (qahrs_avr_magcal_load).
 */
#ifndef QAHRS_MAGCAL_H
#define QAHRS_MAGCAL_H

#include <stdint.h>

#include <fix16.h>

#include "qahrs/qahrs_error.h"
#include "qahrs/qahrs_fixed.h"
#include "qahrs/qahrs_magmodel.h"

#ifdef __cplusplus
extern "C" {
#endif

#define QAHRS_MAGCAL_MAX_SAMPLES 2047u /**< accepted samples at most (int32 degree-2 sums) */
#define QAHRS_MAGCAL_MIN_SAMPLES 30u   /**< fewer accepted samples: QAHRS_ERR_DEGENERATE */
#define QAHRS_MAGCAL_U_MAX       1023  /**< |r - r0| must stay below 16 * 1023.5 counts */
#define QAHRS_MAGCAL_BINS        26u   /**< coverage directions (cube faces, edges, corners) */

/** @brief A 64-bit sum kept as two 32-bit words (value = hi * 2^32 + lo; qahrs_fixed.h): 8-bit
 * targets add to it with 32-bit operations only. */
typedef qahrs_sum64_t qahrs_magcal_sum64_t;

/**
 * @brief Streaming state (persistent; 264 bytes, the same layout on AVR and 32/64-bit hosts).
 * Fill with qahrs_magcal_start(). The small fields come first (8-bit targets reach the first 64
 * bytes of a structure with displacement loads).
 */
typedef struct {
    int32_t s1[3];               /**< sums of degree 1: x, y, z */
    int32_t s2[6];               /**< sums of degree 2: xx, xy, xz, yy, yz, zz */
    uint32_t bins;               /**< coverage: bit i set when a sample fell in direction bin i */
    int16_t r0[3];               /**< first accepted raw reading (centre of u) */
    int16_t last[3];             /**< last accepted raw reading */
    int16_t pend[3];             /**< accepted by qahrs_magcal_offer(), not summed yet */
    uint16_t n;                  /**< accepted samples */
    uint16_t min_step;           /**< acceptance step, counts */
    uint8_t rejected;            /**< samples refused as out of range (saturating) */
    uint8_t pending;             /**< next part of pend[] to sum (qahrs_magcal_step()), 0: none */
    union {
        struct {
            qahrs_magcal_sum64_t s3[10]; /**< sums of degree 3 (graded order, qahrs_magcal.c) */
            qahrs_magcal_sum64_t s4[15]; /**< sums of degree 4 */
        };
        qahrs_magcal_sum64_t s34[25]; /**< the same 25 sums as one array */
    };
} qahrs_magcal_t;

/** @brief Sensor description used by the solve. */
typedef struct {
    uint16_t lsb_ugauss;      /**< sensitivity, micro-gauss per LSB (LSM9DS1 +-4 gauss: 140) */
    uint16_t noise_ugauss[3]; /**< RMS sensor noise per axis, micro-gauss (the 16-count reduction
                                   step is added by the solve) */
} qahrs_magcal_config_t;

/**
 * @brief Default config: LSM9DS1 at +-4 gauss (0.14 mgauss/LSB) and the RMS noise of its
 * magnetometer die in ultra-high-performance mode (3.2 / 3.2 / 4.1 mgauss; LIS3MDL datasheet).
 */
#define QAHRS_MAGCAL_CONFIG_LSM9DS1_4GS                                                            \
    {                                                                                              \
        140u,                                                                                      \
        {                                                                                          \
            3200u, 3200u, 4100u                                                                    \
        }                                                                                          \
    }

/** @brief Progress during sampling. */
typedef struct {
    uint16_t accepted;    /**< accepted samples */
    uint8_t coverage_pct; /**< share of the 26 direction bins visited, 0..100 */
    uint8_t full;         /**< 1 when QAHRS_MAGCAL_MAX_SAMPLES are stored */
    uint32_t bins;        /**< visited bins (bit mask) */
} qahrs_magcal_progress_t;

/** @brief Internal: geometry of the fit (part of qahrs_magcal_work_t; fields not API). The order
 * is the smallest code measured on AVR (2026-12-21): the scalars in the first 64 bytes, which
 * 8-bit targets reach with displacement loads. */
typedef struct {
    int16_t cen[3]; /* integer mean of u */
    float e2;       /* measured mean squared algebraic residual */
    float rw;       /* radius, u units */
    float kk;       /* k = h'Ah - 1 */
    float v[9];     /* eigenvectors of A (columns) */
    float s_v[4];   /* noise variance per axis, u^2 (and 1) */
    float h[3];     /* centre in v */
    float a[9];     /* A (quadric v'Av + b'v + 1 = 0, v = u - cen), row-major; then its
                       eigenvalues (diagonal) */
    float lam[3];   /* eigenvalues of M = A / k */
} qahrs_magcal_geo_t;

/** @brief Internal: scratch of the uncertainty stage (part of qahrs_magcal_work_t). */
typedef struct {
    float out[20]; /* the results in the order of qahrs_magcal_result_t, before the rounding */
    float fr[20];  /* rows of 4 (homogeneous): frame p1, p2, c, A^-1 times a frame vector, h */
    float z[9];    /* forward substitution */
} qahrs_magcal_unc_t;

/**
 * @brief Transient work area of qahrs_magcal_solve() (caller-allocated, 670 bytes on AVR: it may
 * overlay any buffer not in use while the solve runs; big arrays live here, not on the stack).
 * The solve computes in float (isolated in qahrs_magcal.c; the sample path is integer).
 */
typedef struct { /* (order: code size on AVR, see qahrs_magcal_geo_t) */
    float theta[10];        /**< quadric (constant term 1) */
    qahrs_magcal_geo_t geo; /**< internal */
    union {
        struct {
            float mu[35]; /**< centred, noise-corrected moments (stages 1-4) */
            float nz[35]; /**< their noise corrections (corrected - raw) */
        };
        float mz[70];           /**< internal, mu and nz as one array */
        int64_t cm[35];         /**< internal, exact centred sums (stage 1, before mu) */
        qahrs_magcal_unc_t unc; /**< internal, uncertainty stage (after the moments are done) */
    };
    float l[55];            /**< Cholesky factor, packed lower triangle */
} qahrs_magcal_work_t;

/** @brief Result of a solve; every field is finite and filled whenever the fit got that far. */
typedef struct {
    qahrs_q30_t s[3][3];  /**< soft-iron correction S (symmetric, det 1), Q2.30 */
    fix16_t h[3];         /**< hard-iron offset, raw counts, Q16.16 */
    fix16_t field_gauss;  /**< radius of the corrected sphere, gauss */
    fix16_t rms_mgauss;   /**< RMS radial residual, mgauss */
    fix16_t noise_mgauss; /**< the expected radial noise it is compared with, mgauss */
    fix16_t hard_unc_pct; /**< predicted 1-sigma hard-iron uncertainty across the mean field
                               direction of the session, % of the field (gated) */
    fix16_t soft_unc_pct; /**< predicted 1-sigma soft-iron uncertainty, worst entry touching the
                               across directions, % (gated) */
    fix16_t hard_unc_axial_pct; /**< the same along the mean field direction (reported) */
    fix16_t soft_unc_axial_pct; /**< soft iron, along-along entry (reported) */
    fix16_t axis_ratio;         /**< longest / shortest ellipsoid axis (>= 1) */
    uint16_t n;                 /**< samples used */
    uint8_t valid;              /**< 1 when the solve returned QAHRS_OK (the gate passed) */
} qahrs_magcal_result_t;

/**
 * @brief Start (or restart) a session.
 * @param min_step acceptance step in counts (0 selects 143 = 20 mgauss at 0.14 mgauss/LSB).
 */
int qahrs_magcal_start(qahrs_magcal_t *mc, uint16_t min_step);

/**
 * @brief Offer one raw reading (counts, any units consistent with the config).
 * @return 1 accepted, 0 skipped (too close to the last accepted one, or the session is full),
 *         QAHRS_ERR_RANGE when the reading is too far from the first one (|r - r0| > ~16368),
 *         QAHRS_ERR_INVAL on NULL.
 */
int qahrs_magcal_add(qahrs_magcal_t *mc, const int16_t raw[3]);

/**
 * @brief The same work as qahrs_magcal_add() in small parts, for loops with a tight budget (a
 * 952 Hz loop has 16,807 cycles at 16 MHz). offer() only applies the acceptance rule and keeps
 * the accepted sample; each later qahrs_magcal_step() call sums one part of it (degrees 1-2 with
 * the count and coverage, degree 3, then degree 4 in three parts): call it once per loop
 * iteration until it returns 0, then offer() the next reading. The magnetometer delivers at most
 * 80 Hz in normal modes, so a 952 Hz loop has about 12 iterations per reading for the 5 parts.
 * finish() does all parts still waiting at once. While a sample waits, offer() skips new readings
 * (returns 0) and solve() returns QAHRS_ERR_STATE. The sums are identical to qahrs_magcal_add()'s.
 * Worst case per call (bench, see bench/README.md): offer and step each well below the slack a
 * 952 Hz loop leaves next to the Madgwick pipeline.
 * @return offer: as qahrs_magcal_add(); step: 1 if it summed a part, 0 if none was waiting;
 *         finish: 1 if it summed a sample (or its remaining parts), 0 if none was waiting;
 *         QAHRS_ERR_INVAL on NULL.
 */
int qahrs_magcal_offer(qahrs_magcal_t *mc, const int16_t raw[3]);
/** @copydoc qahrs_magcal_offer */
int qahrs_magcal_step(qahrs_magcal_t *mc);
/** @copydoc qahrs_magcal_offer */
int qahrs_magcal_finish(qahrs_magcal_t *mc);

/** @brief Accepted count and coverage. */
int qahrs_magcal_progress(const qahrs_magcal_t *mc, qahrs_magcal_progress_t *p);

/**
 * @brief Fit the ellipsoid and gate it. Runs once (not in the sample loop).
 * @return QAHRS_OK (res->valid = 1);
 *         QAHRS_ERR_DEGENERATE: too few samples, identical or planar data (res not usable);
 *         QAHRS_ERR_MAGCAL_COVERAGE: "rotate more": not an ellipsoid, axis ratio > 2, or
 *         predicted uncertainty > 1 %;
 *         QAHRS_ERR_MAGCAL_QUALITY: "disturbed": residual > 2x noise or field outside
 *         0.15 .. 0.80 gauss. In both gated cases res holds the figures (valid = 0).
 */
int qahrs_magcal_solve(const qahrs_magcal_t *mc, const qahrs_magcal_config_t *cfg,
                       qahrs_magcal_work_t *work, qahrs_magcal_result_t *res);

/**
 * @brief Apply a result: m = lsb * S (raw - h), in gauss (Q16.16).
 */
int qahrs_magcal_apply(const qahrs_magcal_result_t *res, const qahrs_magcal_config_t *cfg,
                       const int16_t raw[3], fix16_t m_gauss[3]);

/**
 * @brief MATLAB magcal form: corrected = (u - b) * A, u in gauss (row vector).
 * @param a A = S (Q16.16) ; @param b b = lsb * h, gauss (Q16.16).
 */
int qahrs_magcal_to_matlab(const qahrs_magcal_result_t *res, const qahrs_magcal_config_t *cfg,
                           fix16_t a[3][3], fix16_t b[3]);

/**
 * @brief Build the core's magnetometer model (qahrs_magmodel.h: m = S (u - h), u in gauss from
 * qahrs_units_mag()) from a result: S as is, h converted from counts to gauss.
 * @return as qahrs_magmodel_init(); QAHRS_ERR_INVAL for NULL pointers
 */
int qahrs_magcal_to_model(const qahrs_magcal_result_t *res, const qahrs_magcal_config_t *cfg,
                          qahrs_magmodel_t *mm);

/**
 * @name Storage record (EEPROM, flash, file): 60 bytes, little-endian, version and CRC.
 * Layout: 'Q' 'M', version, flags (bit 0: the gate passed), lsb_ugauss (u16), S (9 x i32, Q2.30,
 * row-major), h (3 x i32, counts Q16.16), field (i32, gauss Q16.16), CRC-16/CCITT-FALSE
 * (poly 0x1021, init 0xFFFF) of the 58 bytes before it (u16).
 * @{
 */
#define QAHRS_MAGCAL_RECORD_BYTES   60u
#define QAHRS_MAGCAL_RECORD_VERSION 1u

/** @brief Serialise a result (and the sensitivity it belongs to) into a record. */
int qahrs_magcal_record_pack(const qahrs_magcal_result_t *res, uint16_t lsb_ugauss,
                             uint8_t rec[QAHRS_MAGCAL_RECORD_BYTES]);

/**
 * @brief Check and read a record. res->valid is the stored gate flag; the figures not stored
 * (residual, uncertainties) read as 0.
 * @return QAHRS_OK, or QAHRS_ERR_MAGCAL_RECORD for a wrong magic/version or CRC (res untouched:
 * run without calibration and say so)
 */
int qahrs_magcal_record_unpack(const uint8_t rec[QAHRS_MAGCAL_RECORD_BYTES],
                               qahrs_magcal_result_t *res, uint16_t *lsb_ugauss);

/** @brief CRC-16/CCITT-FALSE of n bytes (the record's checksum). */
uint16_t qahrs_magcal_crc16(const uint8_t *p, uint16_t n);
/** @} */

#ifdef __cplusplus
}
#endif

#endif /* QAHRS_MAGCAL_H */
