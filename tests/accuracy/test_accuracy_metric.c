/* Tests of the BROAD error metric (tools/accuracy/accuracy_metric.h) on analytic cases: a pure
 * heading error, a pure tilt error, a mixed error, the NWU -> ENU rotation and the RMSE. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>

#include <cmocka.h>

#include "accuracy_metric.h"
#include "qahrs_replay.h"

#define PI 3.14159265358979323846
#define D2R (PI / 180)

static void axis_angle(double ax, double ay, double az, double deg, double q[4])
{
    double n = sqrt(ax * ax + ay * ay + az * az), h = deg * D2R / 2;
    q[0] = cos(h);
    q[1] = sin(h) * ax / n;
    q[2] = sin(h) * ay / n;
    q[3] = sin(h) * az / n;
}

/* A sensor attitude in ENU and the same attitude expressed in NWU. */
static void some_attitude(double q_enu[4], double q_nwu[4])
{
    double a[4], b[4], t[4];
    axis_angle(0.3, -0.5, 0.8, 70, a);
    axis_angle(1, 0.2, 0, -35, b);
    qahrs_replay_qmul(a, b, q_enu);
    /* NWU = ENU rotated by -90 deg about up: north is ENU +y, west is ENU -x */
    axis_angle(0, 0, 1, -90, t);
    qahrs_replay_qmul(t, q_enu, q_nwu);
}

static void test_identical_attitude_gives_zero(void **state)
{
    (void)state;
    double qe[4], qn[4], t, h, i;
    some_attitude(qe, qn);
    qahrs_acc_errors(qn, qe, &t, &h, &i);
    print_message("  errors of the same attitude: %.2e %.2e %.2e deg\n", t, h, i);
    assert_true(t < 1e-5 && h < 1e-5 && i < 1e-5);
}

static void test_nwu_to_enu_maps_north_to_enu_y(void **state)
{
    (void)state;
    /* identity in NWU: sensor x points north = ENU +y */
    const double id[4] = {1, 0, 0, 0};
    double qe[4], v[4], t[4];
    qahrs_acc_nwu_to_enu(id, qe);
    const double x[4] = {0, 1, 0, 0}, qc[4] = {qe[0], -qe[1], -qe[2], -qe[3]};
    qahrs_replay_qmul(qe, x, t);
    qahrs_replay_qmul(t, qc, v);
    assert_true(fabs(v[1]) < 1e-12 && fabs(v[2] - 1) < 1e-12 && fabs(v[3]) < 1e-12);
    double back[4];
    qahrs_acc_enu_to_nwu(qe, back);
    assert_true(fabs(back[0] - 1) < 1e-12);
}

static void test_pure_heading_error(void **state)
{
    (void)state;
    double qe[4], qn[4], dz[4], est[4], t, h, i;
    some_attitude(qe, qn);
    axis_angle(0, 0, 1, 12.5, dz); /* earth-frame rotation about the vertical */
    qahrs_replay_qmul(dz, qn, est);
    qahrs_acc_errors(est, qe, &t, &h, &i);
    print_message("  12.5 deg about up: total %.6f heading %.6f inclination %.2e\n", t, h, i);
    assert_true(fabs(t - 12.5) < 1e-9 && fabs(h - 12.5) < 1e-9 && i < 1e-5);
}

static void test_pure_tilt_error(void **state)
{
    (void)state;
    double qe[4], qn[4], dx[4], est[4], t, h, i;
    some_attitude(qe, qn);
    axis_angle(0.6, 0.8, 0, 7.0, dx); /* earth-frame rotation about a horizontal axis */
    qahrs_replay_qmul(dx, qn, est);
    qahrs_acc_errors(est, qe, &t, &h, &i);
    print_message("  7 deg about a horizontal axis: total %.6f heading %.2e inclination %.6f\n", t,
                  h, i);
    assert_true(fabs(t - 7) < 1e-9 && h < 1e-5 && fabs(i - 7) < 1e-9);
}

static void test_mixed_error_and_sign_of_q(void **state)
{
    (void)state;
    double qe[4], qn[4], dz[4], dx[4], d[4], est[4], t, h, i;
    some_attitude(qe, qn);
    axis_angle(0, 0, 1, 20, dz);
    axis_angle(1, 0, 0, 10, dx);
    qahrs_replay_qmul(dz, dx, d); /* e = heading(20) * tilt(10) */
    qahrs_replay_qmul(d, qn, est);
    for (int k = 0; k < 4; k++)
        est[k] = -est[k]; /* -q is the same attitude */
    qahrs_acc_errors(est, qe, &t, &h, &i);
    /* e = [c20 c10, c20 s10, s20 s10, s20 c10] (half angles): heading 2 atan(tan 10) = 20,
     * inclination 2 acos(sqrt(c10^2)) = 10 ... with half angles 10 and 5 deg */
    const double ew = cos(10 * D2R) * cos(5 * D2R), ez = sin(10 * D2R) * cos(5 * D2R);
    const double tt = 2 * acos(ew) / D2R, hh = 2 * atan(ez / ew) / D2R,
                 ii = 2 * acos(sqrt(ew * ew + ez * ez)) / D2R;
    print_message("  20 deg heading + 10 deg tilt: total %.4f heading %.4f inclination %.4f\n", t,
                  h, i);
    assert_true(fabs(t - tt) < 1e-9 && fabs(h - hh) < 1e-9 && fabs(i - ii) < 1e-9);
    assert_true(fabs(h - 20) < 1e-9 && fabs(i - 10) < 1e-9);
}

static void test_rmse(void **state)
{
    (void)state;
    qahrs_acc_rmse_t a = {0};
    double t, h, i;
    qahrs_acc_rmse_get(&a, &t, &h, &i);
    assert_true(isnan(t) && isnan(h) && isnan(i));
    qahrs_acc_rmse_add(&a, 3, 0, 4);
    qahrs_acc_rmse_add(&a, 4, 0, 3);
    qahrs_acc_rmse_get(&a, &t, &h, &i);
    assert_true(fabs(t - sqrt(12.5)) < 1e-12 && h == 0 && fabs(i - sqrt(12.5)) < 1e-12);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_identical_attitude_gives_zero),
        cmocka_unit_test(test_nwu_to_enu_maps_north_to_enu_y),
        cmocka_unit_test(test_pure_heading_error),
        cmocka_unit_test(test_pure_tilt_error),
        cmocka_unit_test(test_mixed_error_and_sign_of_q),
        cmocka_unit_test(test_rmse),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
