/**
 * @file qahrs_sim.c
 * @brief Motion and sensor simulator (double precision, host only).
 *
 * Truth model
 * -----------
 * Every scenario defines the body rate as a constant over each sample interval (t_{k-1}, t_k]
 * and the attitude is advanced by the closed-form exponential of that constant rate:
 *
 *     q_k = q_{k-1} * exp([0, w_k] dt / 2),   gyro_true[k] = w_k.
 *
 * Integrating gyro_true with an exact constant-rate step therefore reproduces q to double
 * precision (round-off only). Three ways of choosing w_k are used:
 *  - body-rate profiles (SLOW_ROTATION, VIGOROUS): w_k = w(t_k - dt/2) of a smooth analytic profile;
 *  - single-axis turns (CONST_RATE, STEPS_90): w_k = axis * (angle(t_k) - angle(t_{k-1})) / dt,
 *    so rests are exactly zero and each turn is exactly its nominal angle;
 *  - attitude targets (MULTI_AXIS, HAND_ROTATION): a smooth analytic attitude q*(t) with bounded
 *    tilt; w_k is the constant rate that carries the integrated q_{k-1} onto q*(t_k), so the
 *    history follows the target without drift and still obeys the exact integration rule.
 *
 * For sample 0 (t = 0) gyro_true is the rate of the interval (-dt, 0] of the same profile; q(0) = q0.
 *
 * Sensor model
 * ------------
 *  accel_true = R^T ([0 0 1] + a_lin_E)        (g; +1 g on the axis that points up)
 *  mag_true   = R^T F [cos dip, 0, -sin dip]   (gauss, NWU)
 *  gyro  = gyro_true + bias + N(0, gyro_noise)
 *  accel = accel_true + bias + N(0, accel_noise)
 *  mag   = S_dist mag_true + h + N(0, mag_noise)
 * Randomness: xorshift64* seeded through splitmix64 from `seed`, Gaussian by Box-Muller. The motion
 * parameters and the sensor noise use separate streams, so switching noise on or off never changes
 * the trajectory.
 */
#include "qahrs_sim.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "qahrs/qahrs_error.h"

#define SIM_PI  3.14159265358979323846
#define SIM_DEG (SIM_PI / 180.0)

/* Default sensor noise (LSM9DS1-like; see qahrs_sim_default_config). */
#define SIM_GYRO_DENSITY_DPS_RTHZ 0.03  /* rate noise density, dps/sqrt(Hz) */
#define SIM_ACCEL_NOISE_G         0.0015 /* rms, g */
#define SIM_MAG_NOISE_GAUSS       0.002  /* rms, gauss */

/* STEPS_90 timing */
#define STEP_REST_S 2.0
#define STEP_TURN_S 1.0

/* ---------------------------------------------------------------------------------------------- */
/* Random numbers                                                                                 */

typedef struct {
    uint64_t s;
    int have_spare;
    double spare;
} sim_rng_t;

static uint64_t splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static void rng_seed(sim_rng_t *r, uint32_t seed, uint64_t stream)
{
    uint64_t x = ((uint64_t)seed << 8) ^ (stream * 0xD1B54A32D192ED03ull);
    r->s = splitmix64(&x);
    if (r->s == 0) {
        r->s = 1;
    }
    r->have_spare = 0;
    r->spare = 0.0;
}

static uint64_t rng_next(sim_rng_t *r)
{
    uint64_t x = r->s;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    r->s = x;
    return x * 0x2545F4914F6CDD1Dull;
}

/* uniform in [0, 1) */
static double rng_uniform(sim_rng_t *r)
{
    return (double)(rng_next(r) >> 11) * (1.0 / 9007199254740992.0);
}

static double rng_range(sim_rng_t *r, double lo, double hi)
{
    return lo + (hi - lo) * rng_uniform(r);
}

static double rng_gauss(sim_rng_t *r)
{
    if (r->have_spare) {
        r->have_spare = 0;
        return r->spare;
    }
    double u1 = 1.0 - rng_uniform(r); /* (0, 1] */
    double u2 = rng_uniform(r);
    double rad = sqrt(-2.0 * log(u1));
    r->spare = rad * sin(2.0 * SIM_PI * u2);
    r->have_spare = 1;
    return rad * cos(2.0 * SIM_PI * u2);
}

/* ---------------------------------------------------------------------------------------------- */
/* Quaternions                                                                                    */

qahrs_sim_quat_t qahrs_sim_qmul(qahrs_sim_quat_t a, qahrs_sim_quat_t b)
{
    qahrs_sim_quat_t r;
    r.w = a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z;
    r.x = a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y;
    r.y = a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x;
    r.z = a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w;
    return r;
}

double qahrs_sim_angle_deg(qahrs_sim_quat_t a, qahrs_sim_quat_t b)
{
    /* relative rotation d = a* b; angle = 2 atan2(|vec d|, |w d|) (well conditioned near 0) */
    qahrs_sim_quat_t ac = {a.w, -a.x, -a.y, -a.z};
    qahrs_sim_quat_t d = qahrs_sim_qmul(ac, b);
    double v = sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
    return 2.0 * atan2(v, fabs(d.w)) / SIM_DEG;
}

static qahrs_sim_quat_t q_conj(qahrs_sim_quat_t q)
{
    qahrs_sim_quat_t r = {q.w, -q.x, -q.y, -q.z};
    return r;
}

static qahrs_sim_quat_t q_normalize(qahrs_sim_quat_t q)
{
    double n = sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
    qahrs_sim_quat_t r = {q.w / n, q.x / n, q.y / n, q.z / n};
    return r;
}

/* exp([0, v/2]): the rotation by the rotation vector v (rad). */
static qahrs_sim_quat_t q_exp(const double v[3])
{
    double th = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    double k; /* sin(th/2) / th */
    if (th > 1e-4) {
        k = sin(0.5 * th) / th;
    } else {
        double t2 = th * th;
        k = 0.5 - t2 / 48.0 + t2 * t2 / 3840.0;
    }
    qahrs_sim_quat_t r = {cos(0.5 * th), k * v[0], k * v[1], k * v[2]};
    return r;
}

/* Rotation vector of a unit quaternion (inverse of q_exp; shortest rotation). */
static void q_log(qahrs_sim_quat_t q, double v[3])
{
    if (q.w < 0.0) {
        q.w = -q.w;
        q.x = -q.x;
        q.y = -q.y;
        q.z = -q.z;
    }
    double s = sqrt(q.x * q.x + q.y * q.y + q.z * q.z);
    double k; /* angle / s */
    if (s > 1e-8) {
        k = 2.0 * atan2(s, q.w) / s;
    } else {
        k = 2.0 / q.w; /* 2 atan(s/w)/s = 2/w (1 - s^2/(3w^2) ...), error < 1e-16 here */
    }
    v[0] = k * q.x;
    v[1] = k * q.y;
    v[2] = k * q.z;
}

static qahrs_sim_quat_t q_axis_angle(const double axis[3], double angle)
{
    double v[3] = {axis[0] * angle, axis[1] * angle, axis[2] * angle};
    return q_exp(v);
}

/* R^T e : an earth-frame vector expressed in the sensor frame (v_S = q* v_E q). */
static void q_rotate_to_sensor(qahrs_sim_quat_t q, const double e[3], double s[3])
{
    double w = q.w, x = q.x, y = q.y, z = q.z;
    double r[3][3] = {
        {1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
        {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
        {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)},
    };
    for (int i = 0; i < 3; i++) {
        s[i] = r[0][i] * e[0] + r[1][i] * e[1] + r[2][i] * e[2];
    }
}

static qahrs_sim_quat_t q_from_euler_deg(double roll, double pitch, double yaw)
{
    double ex[3] = {1, 0, 0}, ey[3] = {0, 1, 0}, ez[3] = {0, 0, 1};
    qahrs_sim_quat_t qz = q_axis_angle(ez, yaw * SIM_DEG);
    qahrs_sim_quat_t qy = q_axis_angle(ey, pitch * SIM_DEG);
    qahrs_sim_quat_t qx = q_axis_angle(ex, roll * SIM_DEG);
    return qahrs_sim_qmul(qahrs_sim_qmul(qz, qy), qx);
}

/* ---------------------------------------------------------------------------------------------- */
/* Motion profiles                                                                                */

typedef struct {
    const qahrs_sim_config_t *c;
    double dt;
    double axis[3]; /* CONST_RATE unit axis */
    /* body-rate sums of sines (SLOW_ROTATION, VIGOROUS): w_i = scale * (c_i + sum_j a sin(2 pi f t + p)) */
    double amp[3][3], freq[3][3], phase[3][3], offs[3], scale;
    /* attitude targets (MULTI_AXIS, HAND_ROTATION) */
    double yaw_amp, yaw_f, yaw_rate, tilt_amp, tilt_f, az_f, az0;
    /* STEPS_90 axes: index 0..5 -> +x +y +z -x -y -z, chosen per turn from the seed */
    uint32_t step_seed;
    /* linear acceleration (earth frame) */
    double la_amp, la_f[3], la_p[3];
} sim_motion_t;

static void rate_profile(const sim_motion_t *m, double t, double w[3])
{
    for (int i = 0; i < 3; i++) {
        double s = m->offs[i];
        for (int j = 0; j < 3; j++) {
            s += m->amp[i][j] * sin(2.0 * SIM_PI * m->freq[i][j] * t + m->phase[i][j]);
        }
        w[i] = m->scale * s;
    }
}

/* STEPS_90: the axis of turn j. The axis line cycles through a seed-chosen order of x, y, z (so
 * consecutive turns never share a line); the sign is drawn per turn from the seed. */
static void step_axis(const sim_motion_t *m, long j, double axis[3])
{
    static const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    const int *perm = perms[m->step_seed % 6u];
    uint64_t x = ((uint64_t)m->step_seed << 32) ^ (uint64_t)j;
    double sign = (splitmix64(&x) >> 40) & 1u ? -1.0 : 1.0;
    axis[0] = axis[1] = axis[2] = 0.0;
    axis[perm[j % 3]] = sign;
}

/* STEPS_90: rotation angle of turn j at time t (0 before it, pi/2 after it; minimum jerk). */
static double step_angle(long j, double t)
{
    double t0 = STEP_REST_S + (double)j * (STEP_REST_S + STEP_TURN_S);
    double u = (t - t0) / STEP_TURN_S;
    if (u <= 0.0) {
        return 0.0;
    }
    if (u >= 1.0) {
        return 0.5 * SIM_PI;
    }
    return 0.5 * SIM_PI * u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
}

/* STEPS_90 turn index range that overlaps (ta, tb]. Returns 0 when the interval is at rest. */
static int step_range(double ta, double tb, long *j0, long *j1)
{
    const double period = STEP_REST_S + STEP_TURN_S;
    /* turn j occupies [2 + 3j, 3 + 3j] */
    long a = (long)floor((ta - STEP_REST_S) / period);
    long b = (long)floor((tb - STEP_REST_S) / period);
    if (a < 0) {
        a = 0;
    }
    if (b < 0) {
        return 0;
    }
    /* skip turns that finished before ta */
    while (a <= b && STEP_REST_S + (double)a * period + STEP_TURN_S <= ta) {
        a++;
    }
    /* skip turns that start at or after tb */
    while (b >= a && STEP_REST_S + (double)b * period >= tb) {
        b--;
    }
    if (a > b) {
        return 0;
    }
    *j0 = a;
    *j1 = b;
    return 1;
}

/* Attitude target of MULTI_AXIS / HAND_ROTATION relative to q0: Rz(yaw) * R(h(az), tilt), where
 * h(az) = [cos az, sin az, 0] is horizontal, so the tilt of the sensor z axis from q0's z axis is
 * |tilt| <= tilt_amp exactly. target(0) = identity. */
static qahrs_sim_quat_t target_shape(const sim_motion_t *m, double t)
{
    double yaw = m->yaw_amp * sin(2.0 * SIM_PI * m->yaw_f * t) + m->yaw_rate * t;
    double tilt = m->tilt_amp * sin(2.0 * SIM_PI * m->tilt_f * t);
    double az = m->az0 + 2.0 * SIM_PI * m->az_f * t;
    double ez[3] = {0, 0, 1};
    double h[3] = {cos(az), sin(az), 0.0};
    return qahrs_sim_qmul(q_axis_angle(ez, yaw), q_axis_angle(h, tilt));
}

static void motion_setup(sim_motion_t *m, const qahrs_sim_config_t *c, size_t count)
{
    sim_rng_t r;
    memset(m, 0, sizeof(*m));
    m->c = c;
    m->dt = 1.0 / c->rate_hz;
    m->scale = 1.0;
    rng_seed(&r, c->seed, 1);
    m->step_seed = (uint32_t)rng_next(&r);

    switch (c->scenario) {
    case QAHRS_SIM_CONST_RATE: {
        double n = sqrt(c->axis[0] * c->axis[0] + c->axis[1] * c->axis[1] +
                        c->axis[2] * c->axis[2]);
        for (int i = 0; i < 3; i++) {
            m->axis[i] = c->axis[i] / n;
        }
        break;
    }
    case QAHRS_SIM_SLOW_ROTATION:
        /* each axis: an offset of up to +-1 deg/s and three sines of 0.5..1.5 deg/s,
         * periods 10..100 s: a few deg/s in total */
        for (int i = 0; i < 3; i++) {
            m->offs[i] = rng_range(&r, -1.0, 1.0) * SIM_DEG;
            for (int j = 0; j < 3; j++) {
                m->amp[i][j] = rng_range(&r, 0.5, 1.5) * SIM_DEG;
                m->freq[i][j] = rng_range(&r, 0.01, 0.1);
                m->phase[i][j] = rng_range(&r, 0.0, 2.0 * SIM_PI);
            }
        }
        break;
    case QAHRS_SIM_VIGOROUS: {
        /* three sines per axis, 0.2..2.5 Hz; scaled so that the largest |w| over the run's
         * intervals is exactly rate_dps */
        for (int i = 0; i < 3; i++) {
            for (int j = 0; j < 3; j++) {
                m->amp[i][j] = rng_range(&r, 0.3, 1.0);
                m->freq[i][j] = rng_range(&r, 0.2, 2.5);
                m->phase[i][j] = rng_range(&r, 0.0, 2.0 * SIM_PI);
            }
        }
        double peak = 0.0;
        for (size_t k = 0; k < count; k++) {
            double w[3];
            rate_profile(m, ((double)k - 0.5) * m->dt, w);
            double nw = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
            if (nw > peak) {
                peak = nw;
            }
        }
        m->scale = peak > 0.0 ? c->rate_dps * SIM_DEG / peak : 0.0;
        break;
    }
    case QAHRS_SIM_MULTI_AXIS:
        /* yaw swings +-180 deg (period 35..65 s), tilt up to tilt_deg (period 10..20 s) about a
         * horizontal axis that turns slowly: tens of deg/s */
        m->yaw_amp = SIM_PI;
        m->yaw_f = rng_range(&r, 1.0 / 65.0, 1.0 / 35.0);
        m->tilt_amp = c->tilt_deg * SIM_DEG;
        m->tilt_f = rng_range(&r, 0.05, 0.1);
        m->az_f = rng_range(&r, 0.02, 0.05);
        m->az0 = rng_range(&r, 0.0, 2.0 * SIM_PI);
        break;
    case QAHRS_SIM_HAND_ROTATION:
        /* a full heading turn every 8..12 s (one direction), tilt +-tilt_deg swung every 4..6 s
         * about a horizontal axis that turns every 15..30 s */
        m->yaw_rate = 2.0 * SIM_PI / rng_range(&r, 8.0, 12.0);
        if (rng_uniform(&r) < 0.5) {
            m->yaw_rate = -m->yaw_rate;
        }
        m->tilt_amp = c->tilt_deg * SIM_DEG;
        m->tilt_f = rng_range(&r, 1.0 / 6.0, 1.0 / 4.0);
        m->az_f = rng_range(&r, 1.0 / 30.0, 1.0 / 15.0);
        m->az0 = rng_range(&r, 0.0, 2.0 * SIM_PI);
        break;
    default:
        break;
    }

    /* linear acceleration (earth frame): one sine per axis, 0.3..1.5 Hz, |a| <= lin_accel_g */
    rng_seed(&r, c->seed, 2);
    m->la_amp = c->lin_accel_g / sqrt(3.0);
    for (int i = 0; i < 3; i++) {
        m->la_f[i] = rng_range(&r, 0.3, 1.5);
        m->la_p[i] = rng_range(&r, 0.0, 2.0 * SIM_PI);
    }
}

/* The constant rate over (ta, tb] of the single-axis / profile scenarios (not the target ones). */
static void interval_rate(const sim_motion_t *m, double ta, double tb, double w[3])
{
    const qahrs_sim_config_t *c = m->c;
    double dt = tb - ta;
    w[0] = w[1] = w[2] = 0.0;
    switch (c->scenario) {
    case QAHRS_SIM_CONST_RATE:
        for (int i = 0; i < 3; i++) {
            w[i] = m->axis[i] * c->rate_dps * SIM_DEG;
        }
        break;
    case QAHRS_SIM_SLOW_ROTATION:
    case QAHRS_SIM_VIGOROUS:
        rate_profile(m, 0.5 * (ta + tb), w);
        break;
    case QAHRS_SIM_STEPS_90: {
        long j0, j1;
        if (!step_range(ta, tb, &j0, &j1)) {
            break; /* rest: exactly zero */
        }
        double axis[3];
        if (j0 == j1) {
            step_axis(m, j0, axis);
            double da = step_angle(j0, tb) - step_angle(j0, ta);
            for (int i = 0; i < 3; i++) {
                w[i] = axis[i] * da / dt;
            }
        } else { /* several turns in one interval (very low rates): compose them */
            qahrs_sim_quat_t d = {1, 0, 0, 0};
            for (long j = j0; j <= j1; j++) {
                step_axis(m, j, axis);
                d = qahrs_sim_qmul(d, q_axis_angle(axis, step_angle(j, tb) - step_angle(j, ta)));
            }
            q_log(d, w);
            for (int i = 0; i < 3; i++) {
                w[i] /= dt;
            }
        }
        break;
    }
    default:
        break;
    }
}

static int config_valid(const qahrs_sim_config_t *c)
{
    if (c == NULL || (int)c->scenario < 0 || c->scenario >= QAHRS_SIM_SCENARIO_COUNT) {
        return 0;
    }
    if (!(c->rate_hz > 0.0) || !(c->duration_s >= 0.0) || !isfinite(c->rate_hz * c->duration_s) ||
        c->rate_hz * c->duration_s > 1e9) {
        return 0;
    }
    if (c->scenario == QAHRS_SIM_CONST_RATE &&
        !(c->axis[0] * c->axis[0] + c->axis[1] * c->axis[1] + c->axis[2] * c->axis[2] > 0.0)) {
        return 0;
    }
    double qn = c->q0.w * c->q0.w + c->q0.x * c->q0.x + c->q0.y * c->q0.y + c->q0.z * c->q0.z;
    if (!(qn > 0.0) || !isfinite(qn)) {
        return 0;
    }
    if (c->noise && (c->gyro_noise_dps < 0.0 || c->accel_noise_g < 0.0 || c->mag_noise_gauss < 0.0)) {
        return 0;
    }
    return 1;
}

/* ---------------------------------------------------------------------------------------------- */
/* Public API                                                                                     */

void qahrs_sim_default_config(qahrs_sim_config_t *c, qahrs_sim_scenario_t s, double rate_hz,
                              double duration_s)
{
    if (c == NULL) {
        return;
    }
    memset(c, 0, sizeof(*c));
    c->scenario = s;
    c->rate_hz = rate_hz;
    c->duration_s = duration_s;
    c->seed = 1;
    c->axis[2] = 1.0;
    c->rate_dps = (s == QAHRS_SIM_VIGOROUS) ? 500.0 : 10.0;
    c->tilt_deg = (s == QAHRS_SIM_MULTI_AXIS) ? 60.0 : 45.0;
    if (s == QAHRS_SIM_STATIC) {
        c->q0 = q_from_euler_deg(20.0, -30.0, 50.0);
    } else {
        c->q0.w = 1.0;
    }
    c->field_gauss = 0.5;
    c->dip_deg = 65.0;
    c->noise = 0;
    /* LSM9DS1-like white noise: gyro 0.03 dps/sqrt(Hz) over a bandwidth of rate/2 */
    c->gyro_noise_dps = SIM_GYRO_DENSITY_DPS_RTHZ * (rate_hz > 0.0 ? sqrt(0.5 * rate_hz) : 0.0);
    c->accel_noise_g = SIM_ACCEL_NOISE_G;
    c->mag_noise_gauss = SIM_MAG_NOISE_GAUSS;
    for (int i = 0; i < 3; i++) {
        c->soft_iron[i][i] = 1.0;
    }
    c->lin_accel_g = 0.0;
}

size_t qahrs_sim_count(const qahrs_sim_config_t *c)
{
    if (!config_valid(c)) {
        return 0;
    }
    /* tolerate round-off in duration * rate (e.g. 0.1 s at 952 Hz) */
    return (size_t)floor(c->duration_s * c->rate_hz + 1e-9) + 1;
}

static void fill_sensors(const sim_motion_t *m, sim_rng_t *noise, qahrs_sim_sample_t *s)
{
    const qahrs_sim_config_t *c = m->c;
    double up[3] = {0.0, 0.0, 1.0};
    for (int i = 0; i < 3; i++) {
        up[i] += m->la_amp * sin(2.0 * SIM_PI * m->la_f[i] * s->t + m->la_p[i]);
    }
    q_rotate_to_sensor(s->q, up, s->accel_true);
    double mE[3] = {c->field_gauss * cos(c->dip_deg * SIM_DEG), 0.0,
                    -c->field_gauss * sin(c->dip_deg * SIM_DEG)};
    q_rotate_to_sensor(s->q, mE, s->mag_true);

    double ng[3] = {0, 0, 0}, na[3] = {0, 0, 0}, nm[3] = {0, 0, 0};
    if (c->noise) {
        for (int i = 0; i < 3; i++) {
            ng[i] = c->gyro_noise_dps * SIM_DEG * rng_gauss(noise);
        }
        for (int i = 0; i < 3; i++) {
            na[i] = c->accel_noise_g * rng_gauss(noise);
        }
        for (int i = 0; i < 3; i++) {
            nm[i] = c->mag_noise_gauss * rng_gauss(noise);
        }
    }
    for (int i = 0; i < 3; i++) {
        s->gyro[i] = s->gyro_true[i] + c->gyro_bias_dps[i] * SIM_DEG + ng[i];
        s->accel[i] = s->accel_true[i] + c->accel_bias_g[i] + na[i];
        s->mag[i] = c->soft_iron[i][0] * s->mag_true[0] + c->soft_iron[i][1] * s->mag_true[1] +
                    c->soft_iron[i][2] * s->mag_true[2] + c->hard_iron_gauss[i] + nm[i];
    }
}

struct qahrs_sim_stream {
    qahrs_sim_config_t c; /* own copy: the motion refers to it */
    sim_motion_t m;
    sim_rng_t noise;
    qahrs_sim_quat_t q0, q;
    size_t k, count;
    int target;
};

qahrs_sim_stream_t *qahrs_sim_stream_open(const qahrs_sim_config_t *c)
{
    if (!config_valid(c)) {
        return NULL;
    }
    qahrs_sim_stream_t *st = malloc(sizeof(*st));
    if (st == NULL) {
        return NULL;
    }
    st->c = *c;
    st->count = qahrs_sim_count(&st->c);
    motion_setup(&st->m, &st->c, st->count);
    rng_seed(&st->noise, st->c.seed, 3);
    st->target = (c->scenario == QAHRS_SIM_MULTI_AXIS || c->scenario == QAHRS_SIM_HAND_ROTATION);
    st->q0 = q_normalize(c->q0);
    st->q = st->q0;
    st->k = 0;
    return st;
}

int qahrs_sim_stream_next(qahrs_sim_stream_t *st, qahrs_sim_sample_t *s)
{
    if (st == NULL || s == NULL) {
        return QAHRS_ERR_INVAL;
    }
    if (st->k >= st->count) {
        return 0;
    }
    const qahrs_sim_config_t *c = &st->c;
    const double dt = st->m.dt;
    const size_t k = st->k;
    memset(s, 0, sizeof(*s));
    double tb = (double)k / c->rate_hz;
    double ta = ((double)k - 1.0) / c->rate_hz;
    s->t = tb;
    double w[3];
    if (st->target) {
        /* constant rate that carries the state at ta onto the target at tb */
        qahrs_sim_quat_t qa = (k == 0) ? qahrs_sim_qmul(st->q0, target_shape(&st->m, ta)) : st->q;
        qahrs_sim_quat_t qb = qahrs_sim_qmul(st->q0, target_shape(&st->m, tb));
        q_log(qahrs_sim_qmul(q_conj(qa), qb), w);
        for (int i = 0; i < 3; i++) {
            w[i] /= dt;
        }
    } else {
        interval_rate(&st->m, ta, tb, w);
    }
    if (k > 0) {
        if (c->scenario == QAHRS_SIM_CONST_RATE) {
            /* closed form from q0: no accumulated round-off */
            double v[3] = {w[0] * tb, w[1] * tb, w[2] * tb};
            st->q = qahrs_sim_qmul(st->q0, q_exp(v));
        } else if (w[0] != 0.0 || w[1] != 0.0 || w[2] != 0.0) {
            double v[3] = {w[0] * dt, w[1] * dt, w[2] * dt};
            st->q = q_normalize(qahrs_sim_qmul(st->q, q_exp(v)));
        }
    }
    s->q = st->q;
    for (int i = 0; i < 3; i++) {
        s->gyro_true[i] = w[i];
    }
    fill_sensors(&st->m, &st->noise, s);
    st->k++;
    return 1;
}

void qahrs_sim_stream_close(qahrs_sim_stream_t *st)
{
    free(st);
}

long qahrs_sim_generate(const qahrs_sim_config_t *c, qahrs_sim_sample_t *out, size_t n)
{
    if (!config_valid(c) || (out == NULL && n > 0)) {
        return QAHRS_ERR_INVAL;
    }
    size_t count = qahrs_sim_count(c);
    if (n > count) {
        n = count;
    }
    if (n > (size_t)0x7FFFFFFF) {
        return QAHRS_ERR_RANGE;
    }
    qahrs_sim_stream_t *st = qahrs_sim_stream_open(c);
    if (st == NULL) {
        return QAHRS_ERR_INVAL;
    }
    for (size_t k = 0; k < n; k++) {
        if (qahrs_sim_stream_next(st, &out[k]) != 1) {
            qahrs_sim_stream_close(st);
            return QAHRS_ERR_STATE;
        }
    }
    qahrs_sim_stream_close(st);
    return (long)n;
}

int qahrs_sim_write_csv(FILE *f, const qahrs_sim_sample_t *s, size_t n)
{
    if (f == NULL || (s == NULL && n > 0)) {
        return QAHRS_ERR_INVAL;
    }
    if (fprintf(f, "t,gx,gy,gz,ax,ay,az,mx,my,mz,qw,qx,qy,qz\n") < 0) {
        return QAHRS_ERR_INVAL;
    }
    for (size_t k = 0; k < n; k++) {
        const qahrs_sim_sample_t *p = &s[k];
        if (fprintf(f,
                    "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,"
                    "%.17g,%.17g,%.17g,%.17g\n",
                    p->t, p->gyro[0], p->gyro[1], p->gyro[2], p->accel[0], p->accel[1],
                    p->accel[2], p->mag[0], p->mag[1], p->mag[2], p->q.w, p->q.x, p->q.y,
                    p->q.z) < 0) {
            return QAHRS_ERR_INVAL;
        }
    }
    return QAHRS_OK;
}

long qahrs_sim_read_csv(FILE *f, qahrs_sim_sample_t *out, size_t n)
{
    if (f == NULL || (out == NULL && n > 0)) {
        return QAHRS_ERR_INVAL;
    }
    char line[1024];
    size_t k = 0;
    while (k < n && fgets(line, sizeof(line), f) != NULL) {
        if (line[0] == 't' || line[0] == '#' || line[0] == '\n') {
            continue; /* header, comment, blank */
        }
        qahrs_sim_sample_t *p = &out[k];
        memset(p, 0, sizeof(*p));
        int got = sscanf(line, "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &p->t,
                         &p->gyro[0], &p->gyro[1], &p->gyro[2], &p->accel[0], &p->accel[1],
                         &p->accel[2], &p->mag[0], &p->mag[1], &p->mag[2], &p->q.w, &p->q.x,
                         &p->q.y, &p->q.z);
        if (got != 14) {
            return QAHRS_ERR_INVAL;
        }
        k++;
    }
    return (long)k;
}

const char *qahrs_sim_scenario_name(qahrs_sim_scenario_t s)
{
    static const char *const names[QAHRS_SIM_SCENARIO_COUNT] = {
        "static", "const_rate", "slow_rotation", "steps_90", "vigorous", "multi_axis",
        "hand_rotation"};
    if ((int)s < 0 || s >= QAHRS_SIM_SCENARIO_COUNT) {
        return NULL;
    }
    return names[s];
}

int qahrs_sim_scenario_from_name(const char *name)
{
    if (name == NULL) {
        return QAHRS_ERR_INVAL;
    }
    for (int i = 0; i < (int)QAHRS_SIM_SCENARIO_COUNT; i++) {
        const char *a = qahrs_sim_scenario_name((qahrs_sim_scenario_t)i);
        const char *b = name;
        while (*a != '\0' && (*a == *b || (*a == '_' && *b == '-') ||
                              (*b >= 'A' && *b <= 'Z' && *a == *b - 'A' + 'a'))) {
            a++;
            b++;
        }
        if (*a == '\0' && *b == '\0') {
            return i;
        }
    }
    return QAHRS_ERR_INVAL;
}
