/* The route as received: a queue of waypoints. The goal is the oldest one not yet passed; while a
 * later one is queued, a waypoint is passed once within WAYPOINT_REACHED of the robot, or when it
 * lies behind the robot within twice that (so the robot never circles a point it overshot). The
 * robot thus follows the route point by point instead of cutting toward the newest. */
#pragma once
#include <stdbool.h>

#define WAYPOINT_CAPACITY 1024

typedef struct {
    float x[WAYPOINT_CAPACITY], y[WAYPOINT_CAPACITY];
    int head, count;
} waypoints_t;

bool waypoints_push(waypoints_t *w, float x, float y);
/* The goal for a robot at (x, y) heading theta, dropping the waypoints it has passed; false when empty. */
bool waypoints_goal(waypoints_t *w, double x, double y, double theta, double *goal_x, double *goal_y);
/* The current goal without advancing; false when empty. */
bool waypoints_current(const waypoints_t *w, double *goal_x, double *goal_y);
