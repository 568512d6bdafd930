#include <math.h>
#include "sdkconfig.h"
#include "odometry.h"

int odometry_wheel_base_mm(void) { return CONFIG_ODOMETRY_WHEEL_BASE_MM; }

double odometry_distance_mm(int left_ticks, int right_ticks) {
    double per_tick = M_PI * CONFIG_ODOMETRY_WHEEL_DIAMETER_MM / CONFIG_ODOMETRY_TICKS_PER_REV;
    return per_tick * (left_ticks + right_ticks) / 2.0;
}
