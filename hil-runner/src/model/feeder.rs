//! The route feeder, as the lab's route sender: one waypoint per write
//! (two little-endian float32, x then y), every spacing / speed seconds,
//! starting once the firmware's waypoint port accepts. Sans-IO: it says what
//! to send and when; the adapters write it.

use std::time::Duration;

use robot_wire::encode_waypoint;
use track::{Point, Route};

/// Feeds a route's points at a fixed interval.
pub struct RouteFeeder {
    points: Vec<Point>,
    interval: Duration,
    sent: usize,
    next_at: Option<Duration>,
    first_sent_at: Option<Duration>,
}

impl RouteFeeder {
    /// A feeder for `route` at `speed_m_s`: the interval is the route's mean
    /// point spacing divided by the speed.
    pub fn new(route: &Route, speed_m_s: f64) -> RouteFeeder {
        RouteFeeder {
            points: route.points.clone(),
            interval: Duration::from_secs_f64(spacing(route) / speed_m_s),
            sent: 0,
            next_at: None,
            first_sent_at: None,
        }
    }

    /// The time between two waypoints.
    pub fn interval(&self) -> Duration {
        self.interval
    }

    /// The waypoint port accepted at `now`: the first point goes out at once.
    pub fn connected(&mut self, now: Duration) {
        if self.next_at.is_none() && self.sent == 0 {
            self.next_at = Some(now);
        }
    }

    /// When the next waypoint is due, if any is left and the port accepted.
    pub fn next_due(&self) -> Option<Duration> {
        self.next_at.filter(|_| self.sent < self.points.len())
    }

    /// The next waypoint's bytes if it is due by `now`.
    pub fn poll(&mut self, now: Duration) -> Option<[u8; 8]> {
        let due = self.next_due().filter(|t| *t <= now)?;
        let p = self.points[self.sent];
        self.sent += 1;
        self.first_sent_at.get_or_insert(due);
        self.next_at = Some(due + self.interval);
        Some(encode_waypoint(robot_wire::Point { x: p.x, y: p.y }))
    }

    pub fn sent(&self) -> usize {
        self.sent
    }

    pub fn all_sent(&self) -> bool {
        self.sent == self.points.len()
    }

    /// When the first waypoint went out: errors count from then.
    pub fn first_sent_at(&self) -> Option<Duration> {
        self.first_sent_at
    }
}

/// A route's mean point spacing (0.1 m for the planned routes).
pub fn spacing(route: &Route) -> f64 {
    let gaps = route.points.len().saturating_sub(1).max(1);
    (route.length() / gaps as f64).max(1e-3)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(n: usize) -> Route {
        Route {
            points: (0..n)
                .map(|i| Point {
                    x: i as f64 * 0.1,
                    y: 0.0,
                })
                .collect(),
        }
    }

    #[test]
    fn feeds_one_point_per_interval_after_connect() {
        let mut f = RouteFeeder::new(&line(3), 0.7);
        assert_eq!(f.interval().as_millis(), 142);
        assert!(f.poll(Duration::from_secs(5)).is_none(), "not connected");
        let t0 = Duration::from_secs(2);
        f.connected(t0);
        let first = f.poll(t0).unwrap();
        assert_eq!(first, [0; 8], "(0, 0) as two float32");
        assert!(f.poll(t0 + Duration::from_millis(100)).is_none());
        assert_eq!(f.next_due(), Some(t0 + f.interval()));
        assert!(f.poll(t0 + f.interval()).is_some());
        assert!(f.poll(t0 + 2 * f.interval()).is_some());
        assert!(f.all_sent());
        assert_eq!(f.next_due(), None);
        assert_eq!(f.first_sent_at(), Some(t0));
    }
}
