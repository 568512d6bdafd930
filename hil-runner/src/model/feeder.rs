//! The route feeder, as the lab's route sender: one waypoint per write
//! (two little-endian float32, x then y), every spacing / speed seconds,
//! starting once the firmware's waypoint port accepts. Sans-IO: it says what
//! to send and when; the adapters write it.
//!
//! Its limit: it never sends closer than one waypoint per [`MIN_SPACING_M`] of the route at
//! the feed speed (≈ 700 waypoints/s at 0.7 m/s). A route whose points are closer asks for
//! more than that; it is fed more slowly than its speed, and [`rate_warning`] says so, with
//! how long feeding it takes and whether the run is long enough.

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

/// The smallest spacing the feeder honours (m): points closer than this go out one per
/// `MIN_SPACING_M / speed` seconds all the same.
pub const MIN_SPACING_M: f64 = 1e-3;

/// A route's mean point spacing (0.1 m for the planned routes), at least [`MIN_SPACING_M`].
pub fn spacing(route: &Route) -> f64 {
    mean_spacing(route).max(MIN_SPACING_M)
}

fn mean_spacing(route: &Route) -> f64 {
    let gaps = route.points.len().saturating_sub(1).max(1);
    route.length() / gaps as f64
}

/// The feeder's limit, as a warning for the console and `summary.json`, when `route` asks
/// for more waypoints a second at `speed_m_s` than the feeder sends: how many it asks for,
/// the most the feeder sends, how long feeding takes against the route's own time, and
/// whether a run of `duration` can be completed at all. `None` for a route it keeps up with.
pub fn rate_warning(route: &Route, speed_m_s: f64, duration: Duration) -> Option<String> {
    let mean = mean_spacing(route);
    if route.points.len() < 2 || mean >= MIN_SPACING_M || speed_m_s <= 0.0 {
        return None;
    }
    let most = speed_m_s / MIN_SPACING_M;
    let asked = if mean > 0.0 {
        format!("{:.0} waypoints/s", speed_m_s / mean)
    } else {
        "every waypoint at once".into()
    };
    let feed_s = (route.points.len() - 1) as f64 / most;
    let route_s = route.length() / speed_m_s;
    let run_s = duration.as_secs_f64();
    let verdict = if feed_s > run_s {
        format!("longer than the run's {run_s:.1} s: it cannot be completed")
    } else {
        "the robot follows it more slowly than its speed".into()
    };
    Some(format!(
        "route: {} points {:.3} mm apart on average ask for {asked} at {speed_m_s} m/s; the \
         feeder sends at most {most:.0} waypoints/s (one per {:.0} mm), so feeding it takes \
         {feed_s:.1} s, not {route_s:.1} s; {verdict} (thin the route to points at least {:.0} mm apart)",
        route.points.len(),
        mean * 1000.0,
        MIN_SPACING_M * 1000.0,
        MIN_SPACING_M * 1000.0,
    ))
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
    fn a_route_denser_than_the_feeder_sends_is_a_warning() {
        let duration = Duration::from_secs(20);
        // 0.1 m apart (the planned routes), and exactly the limit: no warning
        assert_eq!(rate_warning(&line(100), 0.7, duration), None);
        let at_limit = Route {
            points: (0..100)
                .map(|i| Point {
                    x: i as f64 * 1e-3,
                    y: 0.0,
                })
                .collect(),
        };
        assert_eq!(rate_warning(&at_limit, 0.7, duration), None);
        // 10⁶ points 0.01 mm apart: 10 m, 14.3 s at 0.7 m/s, fed in 1428.6 s
        let dense = Route {
            points: (0..1_000_000)
                .map(|i| Point {
                    x: i as f64 * 1e-5,
                    y: 0.0,
                })
                .collect(),
        };
        let w = rate_warning(&dense, 0.7, duration).expect("a warning");
        for part in [
            "1000000 points 0.010 mm apart",
            "70000 waypoints/s",
            "at most 700 waypoints/s",
            "takes 1428.6 s, not 14.3 s",
            "longer than the run's 20.0 s: it cannot be completed",
        ] {
            assert!(w.contains(part), "{part}: {w}");
        }
        // the feeder does send at that limit
        let mut f = RouteFeeder::new(&dense, 0.7);
        assert_eq!(f.interval(), Duration::from_secs_f64(MIN_SPACING_M / 0.7));
        f.connected(Duration::ZERO);
        let in_a_second = (0..)
            .take_while(|_| f.poll(Duration::from_secs(1)).is_some())
            .count();
        assert_eq!(in_a_second, 701, "one at t = 0, then one per interval");
        // a long run completes it, more slowly than its speed
        let w = rate_warning(&dense, 0.7, Duration::from_secs(2000)).unwrap();
        assert!(w.contains("more slowly than its speed"), "{w}");
        // points all in one place
        let heap = Route {
            points: vec![Point { x: 1.0, y: 1.0 }; 10],
        };
        assert!(rate_warning(&heap, 0.7, duration)
            .unwrap()
            .contains("every waypoint at once"));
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
