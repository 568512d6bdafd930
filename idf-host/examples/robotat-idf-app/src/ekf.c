/* EKF of the field firmware: Qw = diag(σδρ², σδθ²), Qv = diag(σx², σy², σθ²), P0 = I; the
 * corrected heading is the measured one, as in the field firmware's generated filter. */
#include <math.h>
#include <string.h>
#include "config.h"
#include "ekf.h"

double wrap_angle(double angle) { return atan2(sin(angle), cos(angle)); }

static void mat_mul(const double a[3][3], const double b[3][3], double out[3][3]) {
    double r[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            r[i][j] = 0;
            for (int k = 0; k < 3; k++) r[i][j] += a[i][k] * b[k][j];
        }
    memcpy(out, r, sizeof r);
}

static void mat_transpose(const double a[3][3], double out[3][3]) {
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) out[j][i] = a[i][j];
}

static int mat_inverse(const double m[3][3], double out[3][3]) {
    double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                 m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    if (fabs(det) < 1e-300) return 0;
    out[0][0] = (m[1][1] * m[2][2] - m[1][2] * m[2][1]) / det;
    out[0][1] = (m[0][2] * m[2][1] - m[0][1] * m[2][2]) / det;
    out[0][2] = (m[0][1] * m[1][2] - m[0][2] * m[1][1]) / det;
    out[1][0] = (m[1][2] * m[2][0] - m[1][0] * m[2][2]) / det;
    out[1][1] = (m[0][0] * m[2][2] - m[0][2] * m[2][0]) / det;
    out[1][2] = (m[0][2] * m[1][0] - m[0][0] * m[1][2]) / det;
    out[2][0] = (m[1][0] * m[2][1] - m[1][1] * m[2][0]) / det;
    out[2][1] = (m[0][1] * m[2][0] - m[0][0] * m[2][1]) / det;
    out[2][2] = (m[0][0] * m[1][1] - m[0][1] * m[1][0]) / det;
    return 1;
}

void ekf_init(ekf_t *ekf) {
    memset(ekf, 0, sizeof *ekf);
    for (int i = 0; i < 3; i++) ekf->P[i][i] = 1.0;
}

void ekf_predict(ekf_t *ekf, double drho, double dtheta) {
    double c = cos(ekf->theta), s = sin(ekf->theta);
    double A[3][3] = {{1, 0, -drho * s}, {0, 1, drho * c}, {0, 0, 1}};
    double At[3][3], AP[3][3];
    mat_transpose(A, At);
    mat_mul(A, ekf->P, AP);
    mat_mul(AP, At, ekf->P);
    /* F Qw F^T with F = [[c, 0], [s, 0], [0, 1]] */
    double qr = SIGMA_DRHO * SIGMA_DRHO, qt = SIGMA_DTHETA * SIGMA_DTHETA;
    ekf->P[0][0] += qr * c * c;
    ekf->P[0][1] += qr * c * s;
    ekf->P[1][0] += qr * s * c;
    ekf->P[1][1] += qr * s * s;
    ekf->P[2][2] += qt;
    ekf->x += drho * c;
    ekf->y += drho * s;
    ekf->theta = wrap_angle(ekf->theta + dtheta);
}

void ekf_correct(ekf_t *ekf, double x, double y, double theta) {
    double S[3][3], Sinv[3][3], K[3][3];
    memcpy(S, ekf->P, sizeof S);
    S[0][0] += SIGMA_X * SIGMA_X;
    S[1][1] += SIGMA_Y * SIGMA_Y;
    S[2][2] += SIGMA_THETA * SIGMA_THETA;
    if (!mat_inverse(S, Sinv)) return;
    mat_mul(ekf->P, Sinv, K);
    double innovation[3] = {x - ekf->x, y - ekf->y, wrap_angle(theta - ekf->theta)};
    double step[2] = {0, 0};
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 3; j++) step[i] += K[i][j] * innovation[j];
    double IK[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) IK[i][j] = (i == j ? 1.0 : 0.0) - K[i][j];
    mat_mul(IK, ekf->P, ekf->P);
    ekf->x += step[0];
    ekf->y += step[1];
    /* Like the field firmware's generated EKF: the corrected heading is the mocap heading. With
     * the field noise values the filter would otherwise trust odometry's heading ever more and
     * never take back wheel slip. */
    ekf->theta = wrap_angle(theta);
}
