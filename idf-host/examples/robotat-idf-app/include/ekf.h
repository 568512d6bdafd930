/* EKF on the robot pose (x, y, theta): predict with odometry (drho, dtheta), correct with the
 * motion-capture pose measured directly (H = I). */
#pragma once

typedef struct {
    double x, y, theta;
    double P[3][3];
} ekf_t;

void ekf_init(ekf_t *ekf);
void ekf_predict(ekf_t *ekf, double drho, double dtheta);
void ekf_correct(ekf_t *ekf, double x, double y, double theta);
double wrap_angle(double angle);
