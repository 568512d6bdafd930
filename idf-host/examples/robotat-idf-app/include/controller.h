/* Exponential-approach PID: from the pose and the goal to the wheel speeds in rpm. */
#pragma once

typedef struct {
    double error_sum, last_error;
} controller_t;

void controller_step(controller_t *ctl, double x, double y, double theta, double xg, double yg, float *phi_left,
                     float *phi_right);
