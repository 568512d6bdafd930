/* Uses two components: odometry (SRCS, INCLUDE_DIRS, Kconfig) and filters (SRC_DIRS). */
#include <stdio.h>
#include "odometry.h"
#include "filters.h"

void app_main(void) {
    printf("wheel_base_mm=%d\n", odometry_wheel_base_mm());
    printf("distance_mm=%.1f\n", odometry_distance_mm(358, 358));
    printf("smoothed=%.2f\n", filters_smooth(10.0, 20.0));
}
