//! The world: every robot's true pose over time (from its fake-3pi) as the Robotat's pose
//! source ([`Poses`], with the Robotat itself the [`Platform`] every robot shares), and the
//! metrics of how well a robot follows its route (cross-track error, lane departures,
//! completion).

use std::collections::VecDeque;
use std::time::Duration;

use fake_3pi::TruePose;
use fake_robotat::{PlanarPose, PoseSource, Robotat};
use robot_wire::wrap_angle;
use track::{Point, Route, Track};

/// How much true-pose history is kept for the Robotat's frame times.
const HISTORY: Duration = Duration::from_secs(2);

/// The true pose of the tracked robot over the last seconds, answering the
/// fake Robotat's pose requests for the robot's agent id.
pub struct PoseHistory {
    agent: u32,
    samples: VecDeque<(Duration, TruePose)>,
}

impl PoseHistory {
    pub fn new(agent: u32, t: Duration, pose: TruePose) -> PoseHistory {
        PoseHistory {
            agent,
            samples: VecDeque::from([(t, pose)]),
        }
    }

    /// Records the true pose at `t` (non-decreasing).
    pub fn record(&mut self, t: Duration, pose: TruePose) {
        if let Some(last) = self.samples.back_mut() {
            if last.0 == t {
                last.1 = pose;
                return;
            }
        }
        self.samples.push_back((t, pose));
        while self.samples.len() > 2 && t.saturating_sub(self.samples[1].0) > HISTORY {
            self.samples.pop_front();
        }
    }

    /// The true pose at `t`, interpolated between records (held outside them).
    pub fn at(&self, t: Duration) -> TruePose {
        let i = self.samples.partition_point(|(ts, _)| *ts <= t);
        match (
            i.checked_sub(1).map(|j| self.samples[j]),
            self.samples.get(i),
        ) {
            (Some((t0, p0)), Some(&(t1, p1))) => {
                let f = (t - t0).as_secs_f64() / (t1 - t0).as_secs_f64();
                TruePose {
                    x: p0.x + f * (p1.x - p0.x),
                    y: p0.y + f * (p1.y - p0.y),
                    theta: p0.theta + f * wrap_angle(p1.theta - p0.theta),
                }
            }
            (Some((_, p)), None) | (None, Some(&(_, p))) => p,
            (None, None) => unreachable!("history is never empty"),
        }
    }
}

/// The true poses of every robot on the platform, one history each: the Robotat answers a
/// request for any list of ids from them, its own robot's or the others'.
pub struct Poses {
    bodies: Vec<PoseHistory>,
}

impl Poses {
    pub fn new(bodies: Vec<PoseHistory>) -> Poses {
        Poses { bodies }
    }

    /// Records robot `index`'s true pose at `t`.
    pub fn record(&mut self, index: usize, t: Duration, pose: TruePose) {
        self.bodies[index].record(t, pose);
    }
}

impl PoseSource for Poses {
    fn pose(&mut self, id: u32, t: Duration) -> Option<PlanarPose> {
        self.bodies.iter_mut().find_map(|b| b.pose(id, t))
    }
}

/// What every robot's plant shares: the platform's motion capture (fake-robotat) and the
/// true poses it answers from.
pub struct Platform {
    pub robotat: Robotat,
    pub poses: Poses,
}

impl PoseSource for PoseHistory {
    fn pose(&mut self, id: u32, t: Duration) -> Option<PlanarPose> {
        (id == self.agent).then(|| {
            let p = self.at(t);
            PlanarPose {
                x: p.x,
                y: p.y,
                yaw: p.theta,
            }
        })
    }
}

/// One metrics sample: where the robot truly was and how far off the route.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathSample {
    pub t: f64,
    pub x: f64,
    pub y: f64,
    pub cross_track_m: f64,
}

/// Cross-track error, lane departures and completion, sampled every
/// [`Metrics::PERIOD`] from the first waypoint sent.
pub struct Metrics {
    route: Route,
    end: Point,
    completion_radius_m: f64,
    path: Vec<PathSample>,
    out_of_lane: bool,
    lane_departures: u64,
    first_lane_departure_s: Option<f64>,
    completed_at: Option<f64>,
}

/// The error statistics of a run, in metres.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ErrorStats {
    pub max: f64,
    pub mean: f64,
    pub p95: f64,
}

impl Metrics {
    /// Sampling period of the metrics.
    pub const PERIOD: Duration = Duration::from_millis(20);

    pub fn new(route: Route, completion_radius_m: f64) -> Metrics {
        let end = *route.points.last().expect("routes have points");
        Metrics {
            route,
            end,
            completion_radius_m,
            path: Vec::new(),
            out_of_lane: false,
            lane_departures: 0,
            first_lane_departure_s: None,
            completed_at: None,
        }
    }

    /// Samples the true pose at `t`. `all_sent`: the whole route has been fed,
    /// so reaching its end completes the run.
    pub fn sample(&mut self, track: &Track, t: Duration, pose: TruePose, all_sent: bool) {
        let p = Point {
            x: pose.x,
            y: pose.y,
        };
        let out = track.lane_departure(p);
        if out && !self.out_of_lane {
            self.lane_departures += 1;
            self.first_lane_departure_s.get_or_insert(t.as_secs_f64());
        }
        self.out_of_lane = out;
        self.path.push(PathSample {
            t: t.as_secs_f64(),
            x: p.x,
            y: p.y,
            cross_track_m: self.route.cross_track_error(p),
        });
        let near_end = (p.x - self.end.x).hypot(p.y - self.end.y) <= self.completion_radius_m;
        if all_sent && near_end && self.completed_at.is_none() {
            self.completed_at = Some(t.as_secs_f64());
        }
    }

    pub fn completed(&self) -> bool {
        self.completed_at.is_some()
    }

    /// The last sample was outside its lane.
    pub fn out_of_lane(&self) -> bool {
        self.out_of_lane
    }

    pub fn lane_departures(&self) -> u64 {
        self.lane_departures
    }

    /// Run time of the first lane departure, if any.
    pub fn first_lane_departure_s(&self) -> Option<f64> {
        self.first_lane_departure_s
    }

    pub fn path(&self) -> &[PathSample] {
        &self.path
    }

    pub fn route(&self) -> &Route {
        &self.route
    }

    /// Max, mean and 95th percentile of the cross-track error.
    pub fn errors(&self) -> ErrorStats {
        error_stats(self.path.iter().map(|s| s.cross_track_m))
    }
}

/// Max, mean and nearest-rank 95th percentile of `errors` (zeros when empty).
pub fn error_stats(errors: impl Iterator<Item = f64>) -> ErrorStats {
    let mut e: Vec<f64> = errors.collect();
    if e.is_empty() {
        return ErrorStats::default();
    }
    e.sort_by(f64::total_cmp);
    let rank = ((0.95 * e.len() as f64).ceil() as usize).clamp(1, e.len());
    ErrorStats {
        max: e[e.len() - 1],
        mean: e.iter().sum::<f64>() / e.len() as f64,
        p95: e[rank - 1],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn history_interpolates_across_the_wrap() {
        let mut h = PoseHistory::new(
            125,
            Duration::ZERO,
            TruePose {
                x: 0.0,
                y: 0.0,
                theta: 3.1,
            },
        );
        h.record(
            Duration::from_millis(100),
            TruePose {
                x: 1.0,
                y: 0.0,
                theta: -3.1,
            },
        );
        let p = h.pose(125, Duration::from_millis(50)).unwrap();
        assert!((p.x - 0.5).abs() < 1e-12);
        assert!(wrap_angle(p.yaw - std::f64::consts::PI).abs() < 1e-9);
        assert!(h.pose(1, Duration::from_millis(50)).is_none());
    }

    #[test]
    fn stats_of_known_values() {
        let s = error_stats((1..=100).map(f64::from));
        assert_eq!(s.max, 100.0);
        assert_eq!(s.mean, 50.5);
        assert_eq!(s.p95, 95.0);
        assert_eq!(error_stats(std::iter::empty()), ErrorStats::default());
    }
}
