#pragma once
int odometry_wheel_base_mm(void);
double odometry_distance_mm(int left_ticks, int right_ticks);
