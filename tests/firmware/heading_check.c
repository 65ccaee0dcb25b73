/* The heading check of the firmware tests (see heading_check.h). */
#include "heading_check.h"

#include <math.h>
#include <string.h>

#define HC_DEG (3.14159265358979323846 / 180.0)

qahrs_sim_quat_t hc_euler_to_quat(double roll, double pitch, double yaw)
{
    qahrs_sim_quat_t qx = {cos(roll / 2), sin(roll / 2), 0, 0};
    qahrs_sim_quat_t qy = {cos(pitch / 2), 0, sin(pitch / 2), 0};
    qahrs_sim_quat_t qz = {cos(yaw / 2), 0, 0, sin(yaw / 2)};
    return qahrs_sim_qmul(qz, qahrs_sim_qmul(qy, qx));
}

void hc_qrot(qahrs_sim_quat_t q, const double v[3], double out[3])
{
    qahrs_sim_quat_t p = {0, v[0], v[1], v[2]};
    qahrs_sim_quat_t qc = {q.w, -q.x, -q.y, -q.z};
    qahrs_sim_quat_t r = qahrs_sim_qmul(q, qahrs_sim_qmul(p, qc));
    out[0] = r.x;
    out[1] = r.y;
    out[2] = r.z;
}

void hc_other_iron(qahrs_sim_config_t *c)
{
    static const double w[3][3] = {{1.12, 0.06, -0.04}, {0.06, 0.91, 0.05}, {-0.04, 0.05, 1.08}};
    static const double h[3] = {0.21, -0.34, 0.17};
    c->mag_noise_gauss = 0.0035;
    memcpy(c->soft_iron, w, sizeof w);
    memcpy(c->hard_iron_gauss, h, sizeof h);
}

double hc_heading_rms(const qahrs_sim_config_t *c, const double S[3][3], const double h_counts[3],
                      double tilt_deg)
{
    const double dip = c->dip_deg * HC_DEG;
    const double be[3] = {c->field_gauss * cos(dip), 0.0, -c->field_gauss * sin(dip)};
    const double tl = tilt_deg;
    const double tilt[5][2] = {{0, 0}, {tl, 0}, {-tl, 0}, {0, tl}, {0, -tl}};
    double sum2 = 0;
    int n = 0;
    for (int t = 0; t < 5; t++) {
        for (int yd = 0; yd < 360; yd += 10) {
            qahrs_sim_quat_t q =
                hc_euler_to_quat(tilt[t][0] * HC_DEG, tilt[t][1] * HC_DEG, yd * HC_DEG);
            qahrs_sim_quat_t qc = {q.w, -q.x, -q.y, -q.z};
            double bs[3], raw[3], m[3], me[3];
            hc_qrot(qc, be, bs); /* earth field in the sensor frame */
            for (int i = 0; i < 3; i++) {
                raw[i] = (c->soft_iron[i][0] * bs[0] + c->soft_iron[i][1] * bs[1] +
                          c->soft_iron[i][2] * bs[2] + c->hard_iron_gauss[i]) /
                             0.00014 -
                         h_counts[i];
            }
            for (int i = 0; i < 3; i++) {
                m[i] = S[i][0] * raw[0] + S[i][1] * raw[1] + S[i][2] * raw[2];
            }
            hc_qrot(q, m, me); /* back to the earth frame with the true attitude */
            double e = atan2(me[1], me[0]) / HC_DEG; /* the true field points along +x (north) */
            sum2 += e * e;
            n++;
        }
    }
    return sqrt(sum2 / n);
}
