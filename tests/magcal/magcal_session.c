/* Session generator for the magcal tests (double precision, independent of lib/). */
#include "magcal_session.h"

#include <math.h>

#define PI 3.14159265358979323846

void ms_seed(ms_rng_t *r, uint64_t seed)
{
    r->s = seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull;
    if (r->s == 0) {
        r->s = 1;
    }
}

static uint64_t next_u64(ms_rng_t *r)
{
    uint64_t x = r->s;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    r->s = x;
    return x * 0x2545F4914F6CDD1Dull;
}

double ms_uniform(ms_rng_t *r)
{
    return (double)(next_u64(r) >> 11) * (1.0 / 9007199254740992.0);
}

double ms_normal(ms_rng_t *r)
{
    double u1 = ms_uniform(r), u2 = ms_uniform(r);
    if (u1 < 1e-300) {
        u1 = 1e-300;
    }
    return sqrt(-2.0 * log(u1)) * cos(2.0 * PI * u2);
}

void ms_random_sensor(ms_rng_t *r, ms_sensor_t *s)
{
    int i, j;
    double dir[3], nrm = 0.0, mag;
    for (i = 0; i < 3; i++) {
        for (j = 0; j < 3; j++) {
            s->w[i][j] = (i == j) ? 1.0 : 0.0;
        }
    }
    for (i = 0; i < 3; i++) {
        double e = 0.10 + 0.10 * ms_uniform(r);
        s->w[i][i] += (ms_uniform(r) < 0.5) ? -e : e;
    }
    for (i = 0; i < 3; i++) {
        for (j = i + 1; j < 3; j++) {
            s->w[i][j] = s->w[j][i] = 0.2 * (ms_uniform(r) - 0.5);
        }
    }
    s->field = 0.5;
    s->dip_deg = 65.0;
    for (i = 0; i < 3; i++) {
        dir[i] = ms_normal(r);
        nrm += dir[i] * dir[i];
    }
    nrm = sqrt(nrm);
    mag = 3.0 * s->field * ms_uniform(r);
    for (i = 0; i < 3; i++) {
        s->h[i] = dir[i] / nrm * mag;
    }
    s->noise[0] = 3.2e-3;
    s->noise[1] = 3.2e-3;
    s->noise[2] = 4.1e-3;
    s->lsb = 0.14e-3;
}

void ms_euler_to_r(double roll_deg, double pitch_deg, double yaw_deg, double rot[3][3])
{
    double cr = cos(roll_deg * PI / 180), sr = sin(roll_deg * PI / 180);
    double cp = cos(pitch_deg * PI / 180), sp = sin(pitch_deg * PI / 180);
    double cy = cos(yaw_deg * PI / 180), sy = sin(yaw_deg * PI / 180);
    /* R = Rz(yaw) Ry(pitch) Rx(roll) */
    rot[0][0] = cy * cp;
    rot[0][1] = cy * sp * sr - sy * cr;
    rot[0][2] = cy * sp * cr + sy * sr;
    rot[1][0] = sy * cp;
    rot[1][1] = sy * sp * sr + cy * cr;
    rot[1][2] = sy * sp * cr - cy * sr;
    rot[2][0] = -sp;
    rot[2][1] = cp * sr;
    rot[2][2] = cp * cr;
}

static void field_earth(const ms_sensor_t *s, double me[3])
{
    me[0] = s->field * cos(s->dip_deg * PI / 180);
    me[1] = 0.0;
    me[2] = -s->field * sin(s->dip_deg * PI / 180);
}

static void measure_field(const ms_sensor_t *s, const double rot[3][3], const double me[3],
                          double out[3])
{
    double ms[3];
    int i, j;
    for (i = 0; i < 3; i++) { /* m_S = R^T m_E */
        ms[i] = rot[0][i] * me[0] + rot[1][i] * me[1] + rot[2][i] * me[2];
    }
    for (i = 0; i < 3; i++) {
        out[i] = s->h[i];
        for (j = 0; j < 3; j++) {
            out[i] += s->w[i][j] * ms[j];
        }
    }
}

void ms_measure(const ms_sensor_t *s, const double rot[3][3], double out[3])
{
    double me[3];
    field_earth(s, me);
    measure_field(s, rot, me, out);
}

static void random_rotation(ms_rng_t *r, double rot[3][3])
{
    double q[4], n = 0.0;
    int i;
    for (i = 0; i < 4; i++) {
        q[i] = ms_normal(r);
        n += q[i] * q[i];
    }
    n = sqrt(n);
    for (i = 0; i < 4; i++) {
        q[i] /= n;
    }
    rot[0][0] = 1 - 2 * (q[2] * q[2] + q[3] * q[3]);
    rot[0][1] = 2 * (q[1] * q[2] - q[0] * q[3]);
    rot[0][2] = 2 * (q[1] * q[3] + q[0] * q[2]);
    rot[1][0] = 2 * (q[1] * q[2] + q[0] * q[3]);
    rot[1][1] = 1 - 2 * (q[1] * q[1] + q[3] * q[3]);
    rot[1][2] = 2 * (q[2] * q[3] - q[0] * q[1]);
    rot[2][0] = 2 * (q[1] * q[3] - q[0] * q[2]);
    rot[2][1] = 2 * (q[2] * q[3] + q[0] * q[1]);
    rot[2][2] = 1 - 2 * (q[1] * q[1] + q[2] * q[2]);
}

void ms_generate(ms_rng_t *r, const ms_sensor_t *s, const ms_session_t *ses, int16_t (*raw)[3])
{
    size_t k;
    double me[3], dist[3] = {0, 0, 0};
    double yaw = 360.0 * ms_uniform(r);
    double ph1 = 2 * PI * ms_uniform(r), ph2 = 2 * PI * ms_uniform(r);
    double f1 = 0.15 + 0.2 * ms_uniform(r), f2 = 0.15 + 0.2 * ms_uniform(r);
    double yaw_rate = (ms_uniform(r) < 0.5 ? -1 : 1) * (60.0 + 60.0 * ms_uniform(r));
    double dt = 1.0 / (ses->rate_hz > 0 ? ses->rate_hz : 80.0);
    field_earth(s, me);
    if (ses->disturb_gauss > 0) {
        /* A disturbance that leaves |B| unchanged cannot be seen by a magnitude fit (and does
         * not bias it); draw directions that change |B| (|cos(d, B)| >= 0.5). */
        double n, cosang;
        int i;
        do {
            n = 0;
            cosang = 0;
            for (i = 0; i < 3; i++) {
                dist[i] = ms_normal(r);
                n += dist[i] * dist[i];
                cosang += dist[i] * me[i];
            }
            cosang /= sqrt(n) * s->field;
        } while (fabs(cosang) < 0.5);
        for (i = 0; i < 3; i++) {
            dist[i] *= ses->disturb_gauss / sqrt(n);
        }
    }
    for (k = 0; k < ses->offered; k++) {
        double rot[3][3], m[3], mek[3];
        double t = (double)k * dt;
        int i;
        if (ses->kind == MS_FULL) {
            random_rotation(r, rot);
        } else {
            double tilt = ses->kind == MS_FLAT ? 0.0 : ses->tilt_deg;
            yaw += yaw_rate * dt * (1.0 + 0.5 * sin(0.7 * t + ph1));
            ms_euler_to_r(tilt * sin(2 * PI * f1 * t + ph1), tilt * sin(2 * PI * f2 * t + ph2), yaw,
                          rot);
        }
        {
            /* magnet approaching and leaving during the middle 40 % (smooth bump) */
            double x = ((double)k / (double)ses->offered - 0.3) / 0.4;
            double bump = (x > 0 && x < 1) ? sin(PI * x) * sin(PI * x) : 0.0;
            for (i = 0; i < 3; i++) {
                mek[i] = me[i] + bump * dist[i];
            }
        }
        measure_field(s, rot, mek, m);
        for (i = 0; i < 3; i++) {
            double c = floor((m[i] + s->noise[i] * ms_normal(r)) / s->lsb + 0.5);
            if (c > 32767) {
                c = 32767;
            }
            if (c < -32768) {
                c = -32768;
            }
            raw[k][i] = (int16_t)c;
        }
    }
}

double ms_heading_rms(const ms_sensor_t *s, const double S[3][3], const double h_counts[3],
                      double max_tilt_deg)
{
    static const double tilts[][2] = {{0, 0},  {1, 0},     {-1, 0},    {0, 1},
                                      {0, -1}, {0.7, 0.7}, {-0.7, 0.7}};
    double sum = 0.0;
    int cnt = 0;
    size_t t;
    int yaw;
    for (t = 0; t < sizeof(tilts) / sizeof(tilts[0]); t++) {
        for (yaw = 0; yaw < 360; yaw += 10) {
            double rot[3][3], m[3], c[3], e[3], err;
            int i, j;
            ms_euler_to_r(tilts[t][0] * max_tilt_deg, tilts[t][1] * max_tilt_deg, yaw, rot);
            ms_measure(s, rot, m);
            for (i = 0; i < 3; i++) {
                c[i] = 0.0;
                for (j = 0; j < 3; j++) {
                    c[i] += S[i][j] * (m[j] / s->lsb - h_counts[j]);
                }
            }
            for (i = 0; i < 3; i++) {
                e[i] = rot[i][0] * c[0] + rot[i][1] * c[1] + rot[i][2] * c[2];
            }
            /* the true field points north (y_E = 0): heading error = atan2(-y, x) */
            err = atan2(-e[1], e[0]) * 180.0 / PI;
            sum += err * err;
            cnt++;
        }
    }
    return sqrt(sum / cnt);
}
