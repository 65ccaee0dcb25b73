/**
 * @file qahrs_madgwick.c
 * @brief Madgwick gradient-descent filter (IMU and MARG) in mixed-precision fixed point.
 *
 * Derived from S. Madgwick, "An efficient orientation filter for inertial and inertial/magnetic
 * sensor arrays" (2010), report equations:
 *   f_g(q, a)    = q* [0 0 1] q - a                           (gravity objective)
 *   f_b(q, b, m) = q* b q - m,  b = [sqrt(hx^2 + hy^2), 0, hz], h = q m q*  (field objective)
 *   grad = J_g^T f_g (+ J_b^T f_b),  qdot = 1/2 q (x) [0 w] - beta grad / |grad|,
 *   q <- normalise(q + qdot dt).
 * With R = R(q) (sensor -> earth), q* d q = R^T d, so f_g = r3 - a and f_b = bx r1 + bz r3 - m
 * (r1, r3: first and third rows of R). Writing J_x = d r1/dq and J_z = d r3/dq, the Jacobian of
 * f_b is bx J_x + bz J_z and the whole gradient factors as
 *   grad = J_z^T (f_g + bz f_b) + J_x^T (bx f_b)
 * which needs 20 products instead of the 36 of the expanded report form.
 *
 * b: since |h| = |m|, sqrt(hx^2 + hy^2) = sqrt(|m|^2 - hz^2), so only hz = r3 . m is formed.
 * The field is not normalised (qahrs_vec3_prep: a power-of-two scaling c and |c|^2, no square
 * root): with L = |c|, b = [sqrt(|c|^2 - hz^2), 0, hz] is L times the unit-field b, f_b is
 * L times the unit-field f_b, so the weights bz / L^2 and bx / L^2 (from the fast rsqrt of
 * |c|^2, qahrs_marg_objective_l) give u = f_g + bz f_b and v = bx f_b of the unit field. A
 * length error of the field then only weights the small f_b against f_g (relative ~1e-4)
 * instead of leaving a radial residual in f_b (which needed |m| to ~1e-6: 3e-5 gave 0.2 deg).
 *
 * Precision split (see qahrs_formats.h), chosen by measurement against the double reference
 * (tests/core/test_madgwick_precision.c):
 *  - The objective values f_g, f_b need about 2^-22 absolute precision: near convergence |f| is
 *    at the noise level and the normalised gradient direction is extremely sensitive to absolute
 *    errors in f (16-bit f gave 0.3 deg differences from double at beta 0.1; even rounding-sized
 *    noise on a double filter gives > 1 deg at beta 0.5, 59.5 Hz). The rows of R and the products
 *    with m and b use the top 24 bits of each Q2.30 operand (qahrs_mul_q30_24, 9 byte products on
 *    AVR instead of 16; rows 1 and 3 of R in one kernel, qahrs_quat_rows13): measured fixed vs
 *    double max 0.023 deg (IMU) / 0.012 deg (MARG), against 0.014 / 0.010 with full 32-bit
 *    products. The normalisation of a keeps a precise 1/|c| (qahrs_vec3_unit_nr: table rsqrt
 *    and one Newton step, ~1e-9) and 24-bit final products (|u| = 1 to ~1.3e-6): a length error
 *    of a leaves a radial residual in f_g that changes the normalised step (for gravity the
 *    reference has length 1, so the trick used for the field does not apply). bx comes from one
 *    Newton step on the table rsqrt (qahrs_sqrt_q30_nr, ~1e-9; bx needs ~1e-6: f_b cancels),
 *    bzh^2 under the square root stays a full product. Measured (2026-12-21,
 *    test_madgwick_precision worst case, limits 0.1 / 0.05 deg): IMU max 0.0224 -> 0.0135 deg,
 *    RMS 0.0027 -> 0.0028; MARG max 0.0314 -> 0.0228, RMS 0.0014 -> 0.0008 (the worst case is
 *    beta 0.1 at 59.5 Hz, where the filter chatters by beta dt = 0.1 deg per step and any
 *    perturbation moves the maximum by ~0.01-0.03 deg).
 *  - The Jacobian products only shape a direction: u = f_g + bz f_b and v = bx f_b are block
 *    scaled (one power of two, rounded 13-bit mantissas) and multiplied with the Q1.15 copy of q
 *    in exact 16 x 16 products. The gradient step beta dt g/|g| uses rounded 14-bit mantissas and
 *    the fast rsqrt for the common length factor. Rounding, not floor: a floor bias points in a
 *    fixed direction and integrates into a yaw drift (measured: 0.07 deg in 120 s).
 *  - The attitude is Q2.30. theta = w dt/2 is Q2.30 (dt/2 is kept in Q2.30: 563,940 LSB at
 *    952 Hz, versus 34 LSB in Q16.16). q (x) theta (qahrs_quat_add_gyro16, whose body is
 *    qahrs_quat_add_dtheta16_c) block scales theta
 *    to 16-bit mantissas (one power of two, rounded: theta itself below 2^15 LSB = 3e-5 rad, else
 *    an error <= 2^-15 of the largest |theta_j|, about as fine as the Q1.15 copy of q it
 *    multiplies),
 *    takes twelve exact 16 x 16 products and rounds each component once (2026-12-21; before:
 *    twelve 32 x 16 products, each rounded). Measured (test_madgwick_precision worst case) IMU
 *    max 0.0224 -> 0.0162 deg, RMS 0.0027 -> 0.0040; MARG max 0.0314 -> 0.0345, RMS 0.0014 ->
 *    0.0016; gyro-only 0.05 deg/s for 600 s unchanged (exact mantissas), 200 deg/s for 360 deg
 *    0.0004 -> 0.0026 deg. A constant rate keeps a constant rounding error: a slow axis next to a
 *    fast one is off by at most 2^-15 of the fast rate (e.g. 0.017 deg/s next to 10 rad/s, one
 *    LSB of the LSM9DS1 at +-500 dps). The state is renormalised every step by
 *    qahrs_quat_renormalize_near (|q|^2 - 1 from the split q_i = h_i 2^16 + l_i with 16 x 16
 *    products, to < 0.6 LSB; the series of 1/sqrt from two 16 x 16 products; exact 32 x 24
 *    scaling; the precise rsqrt beyond |q|^2 - 1 = 2^-7): | |q| - 1 | <= 2.3 LSB measured in the
 *    series range, 8.3-9.8 LSB before (test_madgwick_gyro_precision, 2026-12-21).
 *  - Nothing in the per-sample path divides or uses 64-bit arithmetic in C; products go through
 *    the qahrs_fixed.h / qahrs_vec.h primitives (AVR kernels from port/avr/kernels/, each
 *    bit-exact with its C reference: tests/avr/test_kernels_avr, tests/core/test_core_kernels_avr).
 *
 * Speed (bench/, atmega328p @ 16 MHz, -O2, worst case over the bench trajectory, 2026-12-21,
 * both halves merged): MARG 9,849, IMU 5,971 cycles, pipeline 12,528 (the targets 10,000 / 6,000 /
 * 14,000 are met and gated in bench/budgets.txt). The gradient half alone gave 10,288 / 6,404 /
 * 12,965, the integration half alone 10,826 / 6,330 / 13,500; before both 11,262 / 6,759 / 13,936
 * (11,714 / 7,090 / 14,388 earlier that day, 12,374 / 7,519 on 2026-12-13). Precision of the merged
 * filter (test_madgwick_precision worst case, limits 0.1 / 0.05 deg): IMU max 0.0196 / RMS 0.0040,
 * MARG max 0.0360 / RMS 0.0013 deg; the maximum sits at beta 0.1, 59.5 Hz, where the filter
 * chatters by about one beta dt step, and moves by 0.01-0.03 deg with any change of rounding.
 * Where the MARG time goes (kernel cycles per call from tests/core/test_core_kernels_avr, which
 * include the local routines, listed on their own by bench_runner --profile): the unit vector
 * of a ~1,090 (precise rsqrt and squared norm inline, the rsqrt's correction as a 16 x 16
 * product), the field preparation ~470 (power-of-two scaling and |c|^2: the field's length needs
 * no precision, it was a second unit vector of ~1,180), the MARG objective ~3,390 (rows of R 986,
 * bx by one Newton step ~330, 1/L^2 ~150, nine 24-bit and six 32 x 16 products), the gyro
 * increment with the clamp and theta 1,063-1,237 (twelve 16 x 16 products), the renormalisation
 * ~900, the gradient step ~1,000 (its block scaling ~300 included; for beta dt < 2^-6 its five
 * 32 x 16 products are formed inline from 24-bit operands, the same bits), the Jacobian products
 * ~600, the block scaling of u, v ~420, the Q1.15 copy of q ~130; the IMU objective f_g ~690 (an
 * asm kernel); the C glue of this file ~400. Every helper named in the steps above is an AVR
 * kernel (port/avr/kernels/README.md); the small out-of-line helpers below keep avr-gcc's frames
 * within its 64-byte displacement range. The helpers the filter stopped calling in the speed round
 * (qahrs_marg_objective, qahrs_vec3_unit_q30_24, qahrs_quat_add_dtheta and the entry
 * qahrs_quat_add_dtheta16_avr) went with their kernels and test ops on 2026-12-21: the same
 * cycles and results (the firmware had already dropped them; bench_fixed_core.elf 29,368 ->
 * 29,332 B from the test entry of the square root moved out of the kept section).
 */
#include "qahrs/qahrs_madgwick.h"

#include <stddef.h>

#include "qahrs/qahrs_error.h"
#include "qahrs/qahrs_vec.h"

/* Internal state fields (qahrs_madgwick_t):
 *   beta_q    = beta * dt            Q2.30, <= 1/4 (checked by the settings)
 *   half_dt_q = dt / 2               Q2.30
 *   aux[0]    = gyro clamp 1.5 * rate (Q16.16 rad/s): |w dt/2| <= 0.75 rad per axis, so that
 *               no intermediate can overflow; first-order integration is meaningless beyond.
 *   aux[1]    = beta (Q16.16), aux[2] = rate (Q16.16): the settings as given.  aux[3]: unused. */

const qahrs_madgwick_settings_t qahrs_madgwick_default_settings = {
    (fix16_t)6554,    /* 0.1 rad/s */
    (fix16_t)7798784, /* 119 Hz */
};

/* round(a * 2^s / d) by restoring long division (init only; no 64-bit division in the library).
 * The caller guarantees that the result fits in 31 bits. */
static uint32_t udiv_shift_round(uint32_t a, uint8_t s, uint32_t d)
{
    uint32_t r = 0, q = 0;
    for (int8_t i = (int8_t)(31 + s + 1); i >= 0; i--) {
        uint32_t bit = 0;
        if (i >= (int8_t)(s + 1)) {
            bit = (a >> (uint8_t)(i - (int8_t)(s + 1))) & 1u;
        }
        uint32_t carry = r >> 31;
        r = (r << 1) | bit;
        q <<= 1;
        if (carry != 0u || r >= d) {
            r -= d;
            q |= 1u;
        }
    }
    return (q + 1u) >> 1;
}

int qahrs_madgwick_set_settings(qahrs_madgwick_t *f, const qahrs_madgwick_settings_t *s)
{
    if (f == NULL || s == NULL || s->beta < 0 || s->sample_rate_hz < fix16_one) {
        return QAHRS_ERR_INVAL;
    }
    /* beta dt <= 1/4 keeps every intermediate of the update inside Q2.30. */
    if (s->beta > s->sample_rate_hz / 4) {
        return QAHRS_ERR_INVAL;
    }
    uint32_t rate = (uint32_t)s->sample_rate_hz;
    f->half_dt_q = (int32_t)udiv_shift_round(1u, 45u, rate);             /* 2^30 / (2 rate) */
    f->beta_q = (int32_t)udiv_shift_round((uint32_t)s->beta, 30u, rate); /* 2^30 beta / rate */
    uint32_t lim = rate + (rate >> 1);
    f->aux[0] = lim > 0x7FFFFFFFu ? (int32_t)0x7FFFFFFF : (int32_t)lim;
    f->aux[1] = s->beta;
    f->aux[2] = s->sample_rate_hz;
    f->aux[3] = 0;
    return QAHRS_OK;
}

int qahrs_madgwick_init(qahrs_madgwick_t *f, const qahrs_madgwick_settings_t *s)
{
    if (f == NULL) {
        return QAHRS_ERR_INVAL;
    }
    int rc = qahrs_madgwick_set_settings(f, s);
    if (rc != QAHRS_OK) {
        return rc;
    }
    qahrs_quat_identity(&f->q);
    return QAHRS_OK;
}

int qahrs_madgwick_set_quat(qahrs_madgwick_t *f, const qahrs_quat_t *q)
{
    if (f == NULL || q == NULL) {
        return QAHRS_ERR_INVAL;
    }
    qahrs_quat_t t = *q;
    if (qahrs_quat_normalize(&t) != QAHRS_OK) {
        return QAHRS_ERR_DEGENERATE;
    }
    f->q = t;
    return QAHRS_OK;
}

/* step = beta dt g / |g| in Q2.30 (g: any int32 4-vector, not all zero). g comes from 16-bit
 * Jacobian products (about 13 significant bits), so a 15-bit mantissa keeps its direction; the
 * length factor comes from the fast rsqrt (relative error < 3.2e-5 of beta dt). Rounded block
 * scaling (no bias), then qahrs_grad_step (qahrs_vec.h; an AVR kernel where available). */
static void gradient_step(const int32_t *g, int32_t bdt, int32_t *step)
{
    qahrs_grad_step(g, bdt, step);
}

/* Block scale n int32 values to int16 mantissas (common power of two), largest |value| in
 * [2^12, 2^13): the Jacobian sums below then stay inside int32 (|g_i| <= 2 |u| + 2 |v|). */
static void block13(const int32_t *in, int16_t *out, uint8_t n)
{
    qahrs_block_scale16(in, out, n, 13u);
}

/* IMU gradient step (beta dt grad f_g / |grad f_g|, Q2.30; 0 if the gradient vanishes).
 * f_g is formed from the Q2.30 attitude and the Q2.30 unit accelerometer vector: near
 * convergence |f_g| is tiny and its direction must stay exact to the last bits; the Jacobian
 * (a direction only) uses the Q1.15 copy of q. */
static void grad_imu(const qahrs_madgwick_t *f, const int16_t *qs, const int32_t *a,
                     int32_t *step)
{
    int32_t fg[3], g[4];
    int16_t u[3];
    /* f_g = r3 - a in Q3.29 (qahrs_vec.h; an AVR kernel where available) */
    qahrs_imu_objective(&f->q, a, fg);
    /* (an all-zero f_g block scales to zeros, g = 0, and the step is then 0: no test) */
    block13(fg, u, 3);
    qahrs_quat_rows13_grad(qs, u, g, 0u); /* g = J_z^T u (halved) */
    gradient_step(g, f->beta_q, step);
}

/* Objective values of the MARG step, f_g = r3 - a and f_b = bx r1 + bz r3 - m in Q4.28, and
 * from them the Jacobian weights u = f_g + bz f_b into fv[0..2] and v = bx f_b into fv[3..5]
 * (Q4.28). b = [bx, 0, bz] in Q2.30. h = R m (earth-frame field direction), b = [sqrt(hx^2 + hy^2),
 * 0, hz]. As |h| = |m| = 1, sqrt(hx^2 + hy^2) = sqrt(1 - hz^2): only hz = r3 . m is formed (saves
 * 11 products). */
__attribute__((noinline)) static void marg_objective(const qahrs_quat_t *q, const int32_t *a,
                                                     const qahrs_vec3_prep_t *m, int32_t *fv)
{
    /* qahrs_vec.h: the steps above as one function (an AVR kernel where available) */
    qahrs_marg_objective_l(q, a, m, fv);
}

/* MARG gradient step, Q2.30 (0 if the gradient vanishes). */
__attribute__((noinline)) static void grad_marg(const qahrs_madgwick_t *f, const int16_t *qs,
                                                const int32_t *a, const qahrs_vec3_prep_t *m,
                                                int32_t *step)
{
    int32_t fv[6]; /* u, v (Q4.28) */
    marg_objective(&f->q, a, m, fv);
    /* (all-zero u, v block scale to zeros, g = 0, and the step is then 0: no test) */
    int32_t g[4];
    int16_t uv[6];
    block13(fv, uv, 6);                    /* one block scale: u = uv[0..2], v = uv[3..5] */
    qahrs_quat_rows13_grad(qs, uv, g, 1u); /* g = J_z^T u + J_x^T v (halved) */
    gradient_step(g, f->beta_q, step);
}

/* q <- normalise(q + q (x) [0, w dt/2] - step); qs is the Q1.15 copy of q. The gyro clamp
 * (|w dt/2| <= 0.75 rad per axis, aux[0]), theta = w dt/2 (three qahrs_mul_q16), the block
 * scaling of theta, the twelve 16 x 16 products, the step and the sums are one kernel
 * (qahrs_quat_add_gyro16). */
static void integrate(qahrs_madgwick_t *f, const qahrs_vec3_t *gyro, const int16_t *qs,
                      const int32_t *step)
{
    qahrs_quat_add_gyro16(&f->q, qs, gyro, step, f->half_dt_q, f->aux[0]);
    qahrs_quat_renormalize_near(&f->q);
}

void qahrs_madgwick_update_imu(qahrs_madgwick_t *f, const qahrs_vec3_t *gyro,
                               const qahrs_vec3_t *accel)
{
    int16_t qs[4]; /* Q1.15 copy of q */
    int32_t a[3], step[4];
    uint8_t have = 0;
    qahrs_quat_to_q15(&f->q, qs);
    if (f->beta_q != 0 && qahrs_vec3_unit_nr(accel, a) == QAHRS_OK) {
        grad_imu(f, qs, a, step);
        have = 1u;
    }
    integrate(f, gyro, qs, have ? step : NULL);
}

void qahrs_madgwick_update_marg(qahrs_madgwick_t *f, const qahrs_vec3_t *gyro,
                                const qahrs_vec3_t *accel, const qahrs_vec3_t *mag)
{
    int16_t qs[4]; /* Q1.15 copy of q */
    int32_t a[3], step[4];
    qahrs_vec3_prep_t m;
    uint8_t have = 0;
    qahrs_quat_to_q15(&f->q, qs);
    if (f->beta_q != 0 && qahrs_vec3_unit_nr(accel, a) == QAHRS_OK) {
        if (qahrs_vec3_prep(mag, &m) == QAHRS_OK) {
            grad_marg(f, qs, a, &m, step);
        } else {
            grad_imu(f, qs, a, step);
        }
        have = 1u;
    }
    integrate(f, gyro, qs, have ? step : NULL);
}
