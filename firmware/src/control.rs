//! The controllers and the robot geometry they command through: the field
//! firmware's exponential-approach PID ([`ExpPid`]) and a pure-pursuit
//! controller that looks ahead along the received waypoints ([`Lookahead`]).
//! Both are plain state machines (pose in, [`Twist`] out) usable on their own,
//! e.g. as the remote PC controller of the published simulation.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

pub use robot_wire::{wrap_angle, Point};

/// A planar pose in the mocap frame: metres and radians.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

/// Body velocity: forward speed (m/s) and turn rate (rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Twist {
    pub v: f64,
    pub omega: f64,
}

/// Wheel speeds in rpm, as sent to the 32U4.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct WheelSpeeds {
    pub left_rpm: f64,
    pub right_rpm: f64,
}

/// The drive geometry the firmware assumes (SPEC §5: r = 16 mm, ℓ = 39.5 mm).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Geometry {
    pub wheel_radius_mm: f64,
    /// Half the wheel separation.
    pub half_axle_mm: f64,
}

impl Default for Geometry {
    fn default() -> Geometry {
        Geometry {
            wheel_radius_mm: 16.0,
            half_axle_mm: 39.5,
        }
    }
}

const RAD_PER_S_TO_RPM: f64 = 60.0 / (2.0 * PI);

impl Geometry {
    /// φL = (v − ℓω)/r · 60/2π, φR = (v + ℓω)/r · 60/2π, each clamped to ±`clamp_rpm`.
    pub fn wheel_speeds(&self, twist: Twist, clamp_rpm: f64) -> WheelSpeeds {
        let r = self.wheel_radius_mm / 1000.0;
        let l = self.half_axle_mm / 1000.0;
        let rpm = |wheel_v: f64| (wheel_v / r * RAD_PER_S_TO_RPM).clamp(-clamp_rpm, clamp_rpm);
        WheelSpeeds {
            left_rpm: rpm(twist.v - l * twist.omega),
            right_rpm: rpm(twist.v + l * twist.omega),
        }
    }

    /// The body velocity that the given wheel speeds produce.
    pub fn twist(&self, wheels: WheelSpeeds) -> Twist {
        let r = self.wheel_radius_mm / 1000.0;
        let l = self.half_axle_mm / 1000.0;
        let left = wheels.left_rpm / RAD_PER_S_TO_RPM * r;
        let right = wheels.right_rpm / RAD_PER_S_TO_RPM * r;
        Twist {
            v: (left + right) / 2.0,
            omega: (right - left) / (2.0 * l),
        }
    }
}

/// Gains of the exponential-approach PID (SPEC §6). The default is the field
/// firmware's; [`PidGains::published_sim`] the published simulation's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PidGains {
    pub alpha: f64,
    pub kp_o: f64,
    pub ki_o: f64,
    pub kd_o: f64,
}

impl Default for PidGains {
    fn default() -> PidGains {
        PidGains {
            alpha: 50.0,
            kp_o: 2.0,
            ki_o: 0.0001,
            kd_o: -1.0,
        }
    }
}

impl PidGains {
    /// α = 1000, kpO = 5, kiO = 0.001, kdO = 0.0001.
    pub fn published_sim() -> PidGains {
        PidGains {
            alpha: 1000.0,
            kp_o: 5.0,
            ki_o: 0.001,
            kd_o: 0.0001,
        }
    }
}

/// Both controllers stop within this distance of their goal (SPEC §6).
pub const STOP_RADIUS_M: f64 = 0.1;

/// The field controller: v = vMax(1 − e^(−α eP²)), ω = kpO eO + kiO ΣeO + kdO ΔeO,
/// stopped within [`STOP_RADIUS_M`]. The sum and difference are per step, as in
/// the field firmware (it runs once per odometry report).
#[derive(Debug, Clone)]
pub struct ExpPid {
    gains: PidGains,
    v_max: f64,
    error_sum: f64,
    last_error: f64,
}

impl ExpPid {
    pub fn new(gains: PidGains, v_max: f64) -> ExpPid {
        ExpPid {
            gains,
            v_max,
            error_sum: 0.0,
            last_error: 0.0,
        }
    }

    /// One control step toward `goal`.
    pub fn step(&mut self, pose: Pose, goal: Point) -> Twist {
        let dx = goal.x - pose.x;
        let dy = goal.y - pose.y;
        let distance = dx.hypot(dy);
        if distance < STOP_RADIUS_M {
            return Twist::default();
        }
        let heading_error = wrap_angle(dy.atan2(dx) - pose.theta);
        self.error_sum += heading_error;
        let error_change = heading_error - self.last_error;
        self.last_error = heading_error;
        let g = &self.gains;
        Twist {
            v: self.v_max * (1.0 - (-g.alpha * distance * distance).exp()),
            omega: g.kp_o * heading_error + g.ki_o * self.error_sum + g.kd_o * error_change,
        }
    }
}

/// Settings of the look-ahead controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LookaheadConfig {
    /// Distance along the path from the robot's projection to the target point.
    pub lookahead_m: f64,
    /// Speed is limited so that v²κ stays below this on the path ahead.
    pub max_lateral_accel: f64,
    /// Speed is limited so the robot can stop at the path's last point with this deceleration.
    pub max_decel: f64,
    /// How far ahead of the projection the path's curvature is looked at.
    pub preview_m: f64,
    /// The pose is projected this far ahead with the last command (the command's latency).
    pub latency_ms: f64,
    /// Turn rate used on the spot while the target is behind the robot.
    pub turn_rate: f64,
}

impl Default for LookaheadConfig {
    fn default() -> LookaheadConfig {
        LookaheadConfig {
            lookahead_m: 0.15,
            max_lateral_accel: 1.2,
            max_decel: 1.0,
            preview_m: 0.3,
            latency_ms: 100.0,
            turn_rate: 4.0,
        }
    }
}

/// With the target further off the heading than this, the look-ahead turns on
/// the spot rather than driving a wide arc toward it.
pub const TURN_ON_THE_SPOT_RAD: f64 = PI / 3.0;

/// The projection is searched this far along the path from the last one, so a
/// route that later passes close by is not jumped to.
pub const PROJECTION_WINDOW_M: f64 = 1.0;

/// How many waypoints the look-ahead keeps (10 cm apart: 12.7 m of path).
pub const PATH_CAPACITY: usize = 128;

/// The most recent waypoints, oldest first, in a fixed ring.
#[derive(Debug, Clone)]
pub struct WaypointPath {
    points: [Point; PATH_CAPACITY],
    start: usize,
    len: usize,
}

impl Default for WaypointPath {
    fn default() -> WaypointPath {
        WaypointPath {
            points: [Point::default(); PATH_CAPACITY],
            start: 0,
            len: 0,
        }
    }
}

impl WaypointPath {
    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The `i`-th point, oldest first.
    pub fn get(&self, i: usize) -> Point {
        self.points[(self.start + i) % PATH_CAPACITY]
    }

    pub fn last(&self) -> Option<Point> {
        self.len.checked_sub(1).map(|i| self.get(i))
    }

    /// Appends a point, dropping the oldest when full; returns whether one was dropped.
    pub fn push(&mut self, point: Point) -> bool {
        if self.len < PATH_CAPACITY {
            self.points[(self.start + self.len) % PATH_CAPACITY] = point;
            self.len += 1;
            false
        } else {
            self.points[self.start] = point;
            self.start = (self.start + 1) % PATH_CAPACITY;
            true
        }
    }

    pub fn clear(&mut self) {
        self.start = 0;
        self.len = 0;
    }
}

/// Pure pursuit along the received waypoints with curvature-limited speed.
///
/// Each step projects the pose ahead by the command latency, finds the robot's
/// projection on the path (searching up to 1 m forward from the last one, so a
/// path that crosses itself or comes back close is followed in order), takes the point `lookahead_m` further
/// along the path as the target and steers on the arc through it
/// (κ = 2 sin α / d). The speed is the least of `v_max`, √(a_lat/κ) over the
/// path ahead and the commanded arc, and √(2·a_dec·remaining), scaled by cos α.
/// With the target well off the heading (|α| > π/3) it turns on the spot. It
/// stops within [`STOP_RADIUS_M`] of the path's end (measured along the path,
/// so a route ending near its start is still driven).
#[derive(Debug, Clone)]
pub struct Lookahead {
    config: LookaheadConfig,
    v_max: f64,
    path: WaypointPath,
    /// Segment index of the last projection (segment i runs from point i to i + 1).
    progress: usize,
    last_twist: Twist,
}

/// Where the robot projects onto the path.
struct Projection {
    segment: usize,
    /// Fraction along the segment, 0..=1.
    along: f64,
}

impl Lookahead {
    pub fn new(config: LookaheadConfig, v_max: f64) -> Lookahead {
        Lookahead {
            config,
            v_max,
            path: WaypointPath::default(),
            progress: 0,
            last_twist: Twist::default(),
        }
    }

    pub fn path(&self) -> &WaypointPath {
        &self.path
    }

    /// Appends a waypoint to the path.
    pub fn push_waypoint(&mut self, point: Point) {
        if self.path.push(point) {
            self.progress = self.progress.saturating_sub(1);
        }
    }

    /// Forgets the path.
    pub fn clear(&mut self) {
        self.path.clear();
        self.progress = 0;
    }

    /// One control step.
    pub fn step(&mut self, pose: Pose) -> Twist {
        let twist = self.compute(pose);
        self.last_twist = twist;
        twist
    }

    /// The command went out slower than [`Lookahead::step`] gave it (a hold
    /// for a robot ahead): the next step's latency projection advances the
    /// pose with what was sent.
    pub fn sent_slower(&mut self, twist: Twist) {
        self.last_twist = twist;
    }

    fn compute(&mut self, pose: Pose) -> Twist {
        if self.path.is_empty() {
            return Twist::default();
        }
        let here = Point {
            x: pose.x,
            y: pose.y,
        };
        if self.distance_to_end(here, &self.project(here)) < STOP_RADIUS_M {
            return Twist::default();
        }
        let pose = self.projected(pose);
        let position = Point {
            x: pose.x,
            y: pose.y,
        };
        let projection = self.project(position);
        self.progress = projection.segment;
        let target = self.walk(&projection, self.config.lookahead_m);
        let dx = target.x - pose.x;
        let dy = target.y - pose.y;
        let distance = dx.hypot(dy).max(1e-6);
        let alpha = wrap_angle(dy.atan2(dx) - pose.theta);
        if alpha.abs() > TURN_ON_THE_SPOT_RAD {
            return Twist {
                v: 0.0,
                omega: self.config.turn_rate.copysign(alpha),
            };
        }
        let curvature = 2.0 * alpha.sin() / distance;
        let path_curvature = self.max_curvature_ahead(&projection);
        let bend = curvature.abs().max(path_curvature);
        let mut v = self.v_max;
        if bend > 1e-9 {
            v = v.min((self.config.max_lateral_accel / bend).sqrt());
        }
        let to_stop = (self.distance_to_end(position, &projection) - STOP_RADIUS_M).max(0.0);
        v = v.min((2.0 * self.config.max_decel * to_stop).sqrt());
        v *= alpha.cos();
        Twist {
            v,
            omega: v * curvature,
        }
    }

    /// The pose advanced by the latency with the last command.
    fn projected(&self, pose: Pose) -> Pose {
        let dt = self.config.latency_ms / 1000.0;
        let Twist { v, omega } = self.last_twist;
        let theta_mid = pose.theta + omega * dt / 2.0;
        Pose {
            x: pose.x + v * dt * theta_mid.cos(),
            y: pose.y + v * dt * theta_mid.sin(),
            theta: pose.theta + omega * dt,
        }
    }

    /// The closest point of the path within [`PROJECTION_WINDOW_M`] after the
    /// last projection.
    fn project(&self, p: Point) -> Projection {
        let segments = self.path.len().saturating_sub(1);
        if segments == 0 {
            return Projection {
                segment: 0,
                along: 0.0,
            };
        }
        let first = self.progress.min(segments - 1);
        let mut best = Projection {
            segment: first,
            along: 0.0,
        };
        let mut best_distance = f64::INFINITY;
        let mut searched = 0.0;
        for segment in first..segments {
            let a = self.path.get(segment);
            let b = self.path.get(segment + 1);
            if searched > PROJECTION_WINDOW_M {
                break;
            }
            searched += a.distance(b);
            let (abx, aby) = (b.x - a.x, b.y - a.y);
            let length_sq = abx * abx + aby * aby;
            let along = if length_sq > 0.0 {
                (((p.x - a.x) * abx + (p.y - a.y) * aby) / length_sq).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let closest = Point {
                x: a.x + along * abx,
                y: a.y + along * aby,
            };
            let distance = p.distance(closest);
            if distance < best_distance {
                best_distance = distance;
                best = Projection { segment, along };
            }
        }
        best
    }

    /// The point `distance` further along the path from the projection, or the last point.
    fn walk(&self, from: &Projection, distance: f64) -> Point {
        let mut left = distance;
        let mut along = from.along;
        for segment in from.segment..self.path.len().saturating_sub(1) {
            let a = self.path.get(segment);
            let b = self.path.get(segment + 1);
            let length = a.distance(b);
            let rest = length * (1.0 - along);
            if left <= rest && length > 0.0 {
                let t = along + left / length;
                return Point {
                    x: a.x + t * (b.x - a.x),
                    y: a.y + t * (b.y - a.y),
                };
            }
            left -= rest;
            along = 0.0;
        }
        self.path.last().unwrap_or_default()
    }

    /// How far `p` is from the path's end: to its projection, then along the
    /// path (for a one-point path, the distance to that point).
    fn distance_to_end(&self, p: Point, projection: &Projection) -> f64 {
        p.distance(self.walk(projection, 0.0)) + self.remaining(projection)
    }

    /// Path length from the projection to the last point.
    fn remaining(&self, from: &Projection) -> f64 {
        let mut along = from.along;
        let mut total = 0.0;
        for segment in from.segment..self.path.len().saturating_sub(1) {
            total += self.path.get(segment).distance(self.path.get(segment + 1)) * (1.0 - along);
            along = 0.0;
        }
        total
    }

    /// The largest curvature of the path (through consecutive point triples)
    /// within `preview_m` after the projection.
    fn max_curvature_ahead(&self, from: &Projection) -> f64 {
        let n = self.path.len();
        let mut travelled = 0.0;
        let mut max = 0.0f64;
        let mut i = from.segment + 1;
        while i + 1 < n && travelled <= self.config.preview_m {
            let (a, b, c) = (self.path.get(i - 1), self.path.get(i), self.path.get(i + 1));
            max = max.max(menger_curvature(a, b, c));
            travelled += b.distance(c);
            i += 1;
        }
        max
    }
}

/// Curvature of the circle through three points (0 when they are collinear or coincide).
fn menger_curvature(a: Point, b: Point, c: Point) -> f64 {
    let cross = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    let product = a.distance(b) * b.distance(c) * c.distance(a);
    if product < 1e-12 {
        0.0
    } else {
        2.0 * cross.abs() / product
    }
}
