/* v = vMax (1 - e^(-α eP²)), ω = kpO eO + kiO ΣeO + kdO ΔeO; wheels φ = (v ∓ ℓω)/r · 60/2π,
 * clamped to ±MAX_RPM; stopped within GOAL_RADIUS of the goal. */
#include <math.h>
#include "config.h"
#include "controller.h"
#include "ekf.h"

static float clamp_rpm(double rpm) {
    if (rpm > MAX_RPM) return (float)MAX_RPM;
    if (rpm < -MAX_RPM) return (float)-MAX_RPM;
    return (float)rpm;
}

void controller_step(controller_t *ctl, double x, double y, double theta, double xg, double yg, float *phi_left,
                     float *phi_right) {
    double ex = xg - x, ey = yg - y;
    double eP = sqrt(ex * ex + ey * ey);
    if (eP < GOAL_RADIUS) {
        *phi_left = *phi_right = 0.0f;
        return;
    }
    double eO = wrap_angle(atan2(ey, ex) - theta);
    ctl->error_sum += eO;
    double de = eO - ctl->last_error;
    ctl->last_error = eO;
    double v = VMAX * (1.0 - exp(-ALPHA * eP * eP));
    double w = KP_O * eO + KI_O * ctl->error_sum + KD_O * de;
    double to_rpm = 60.0 / (2.0 * M_PI);
    *phi_left = clamp_rpm((v - HALF_WHEEL_BASE * w) / WHEEL_RADIUS * to_rpm);
    *phi_right = clamp_rpm((v + HALF_WHEEL_BASE * w) / WHEEL_RADIUS * to_rpm);
}
