/* Waypoint queue: a ring of the received points, oldest first. */
#include <math.h>
#include "config.h"
#include "ekf.h"
#include "waypoints.h"

bool waypoints_push(waypoints_t *w, float x, float y) {
    if (w->count == WAYPOINT_CAPACITY) return false;
    int i = (w->head + w->count) % WAYPOINT_CAPACITY;
    w->x[i] = x;
    w->y[i] = y;
    w->count++;
    return true;
}

bool waypoints_current(const waypoints_t *w, double *goal_x, double *goal_y) {
    if (w->count == 0) return false;
    *goal_x = w->x[w->head];
    *goal_y = w->y[w->head];
    return true;
}

static bool passed(const waypoints_t *w, double x, double y, double theta) {
    double dx = w->x[w->head] - x, dy = w->y[w->head] - y;
    double distance = hypot(dx, dy);
    bool behind = fabs(wrap_angle(atan2(dy, dx) - theta)) > M_PI / 2;
    return distance < WAYPOINT_REACHED || (behind && distance < 2 * WAYPOINT_REACHED);
}

bool waypoints_goal(waypoints_t *w, double x, double y, double theta, double *goal_x, double *goal_y) {
    while (w->count > 1 && passed(w, x, y, theta)) {
        w->head = (w->head + 1) % WAYPOINT_CAPACITY;
        w->count--;
    }
    return waypoints_current(w, goal_x, goal_y);
}
