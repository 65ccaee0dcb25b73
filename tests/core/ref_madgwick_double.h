/* Double-precision references for the core tests (written from the report, independently of lib/).
 *  - ref_madgwick_*: Madgwick's 2010 report, equations written out with explicit 3x4 Jacobians.
 *  - copied_madgwick_marg: the MARG step as the widely copied MadgwickAHRS.c computes it, i.e. with
 *    the earth-field components bx, bz used where the report has 2 bx, 2 bz. */
#ifndef REF_MADGWICK_DOUBLE_H
#define REF_MADGWICK_DOUBLE_H

typedef struct {
    double q[4]; /* w x y z, sensor -> earth (NWU) */
    double beta; /* rad/s */
    double dt;   /* s */
} ref_madgwick_t;

void ref_madgwick_init(ref_madgwick_t *r, double beta, double rate_hz);
void ref_madgwick_imu(ref_madgwick_t *r, const double g[3], const double a[3]);
void ref_madgwick_marg(ref_madgwick_t *r, const double g[3], const double a[3], const double m[3]);
void copied_madgwick_marg(ref_madgwick_t *r, const double g[3], const double a[3],
                          const double m[3]);

#endif
