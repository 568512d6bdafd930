//! Car-following (`keep_distance_m`, off by default): the other robots' poses
//! from the same Robotat reply as the robot's own ([`Neighbours`]), the gap to
//! the nearest robot ahead on the robot's path and the speed law that
//! slows down and stops for it, with a hysteresis ([`Follower`]), and the
//! yield before entering a counter-clockwise roundabout ([`Roundabout`]).
//!
//! The rules, in one place (the README's "Car-following" section says the same):
//! - **ahead** ([`PathAhead`]): a neighbour whose centre is within
//!   [`CORRIDOR_HALF_WIDTH_M`] of the arc the robot is about to drive (from
//!   its pose, along its heading, bent by the curvature ω/v of the
//!   controller's command, at most 1/[`MIN_CORRIDOR_RADIUS_M`]; a straight
//!   line when the command does not drive forward) and ahead along it (less
//!   than half a turn; in front, on a straight line). The gap is the distance
//!   between the two centres less one [`ROBOT_DIAMETER_M`] (bumper to bumper).
//! - **speed law**: the controller's command is scaled (v and ω alike, so the
//!   path's curvature stays) by [`follow_scale`]: full speed from a gap of
//!   `keep_distance_m`, falling linearly to zero at `keep_distance_m / 2`.
//!   The robot **holds** (stands still) from a gap of [`HOLD_AT`] ×
//!   `keep_distance_m` and drives again only from [`RESUME_AT`] ×
//!   `keep_distance_m`.
//! - **roundabout yield**: a robot within `entry_margin_m` outside the circle
//!   and heading inward (within [`INWARD_HALF_ANGLE_RAD`] of the centre)
//!   stands still while another robot is inside the circle, at most
//!   [`YIELD_WINDOW_RAD`] upstream of its entry point (counter-clockwise
//!   circulation) and not yet a robot diameter past it.
//! - **neighbours**: a row that is not finite, off the platform, not a unit
//!   quaternion (0.5..1.5, the own row's screening) or the never-tracked zero
//!   pose (x = y = z = 0) is unknown: a neighbour never seen stays unknown (not
//!   an obstacle), one seen before keeps its last pose (the motion capture
//!   losing a robot does not move it: a taxi whose car ahead went untracked
//!   drove into it; `keep_unseen_neighbours = false` is the form before); a
//!   neighbour with no usable row for [`NEIGHBOUR_STALE_MS`] is dropped. A row identical to the previous one is kept (a robot standing
//!   still in a noiseless mocap; stopping for a frozen ghost is the safe side).

use std::f64::consts::{FRAC_PI_2, FRAC_PI_3};
use std::fmt;
use std::time::Duration;

use robot_wire::{wrap_angle, yaw_from_quaternion};
use serde::{Deserialize, Serialize};

use crate::config::FirmwareConfig;
use crate::control::{Pose, Twist};
use crate::counters::FollowingCounters;
use crate::screening::near_unit_quaternion;

/// The 3pi+'s diameter (SPEC §5: 97 mm).
pub const ROBOT_DIAMETER_M: f64 = 0.097;
/// Half-width of the corridor ahead: one robot diameter, so that a neighbour
/// counts when the two bodies overlap sideways. The track's lane centres are
/// 0.191 m apart (183 mm lanes, 8 mm line, `track/`), so a robot in the
/// opposite lane of a two-way road is outside it by a robot's width.
pub const CORRIDOR_HALF_WIDTH_M: f64 = ROBOT_DIAMETER_M;
/// The tightest arc the corridor bends to (m): about the track's tightest
/// lane, the inner lane of the Muxbal hairpins (0.1545 m).
pub const MIN_CORRIDOR_RADIUS_M: f64 = 0.15;
/// Most other robots one firmware follows (20 robots on one platform).
pub const MAX_NEIGHBOURS: usize = 19;
/// A neighbour's pose older than this is dropped: longer than the motion
/// capture's losses the rig's search draws (up to 3 s), so a robot ahead that
/// went untracked stays an obstacle through them; a robot unseen this long may
/// have left the platform.
pub const NEIGHBOUR_STALE_MS: u64 = 5000;
/// With `keep_unseen_neighbours = false` (the form before): a neighbour's pose
/// older than this is dropped (five request periods), and an unknown row
/// forgets it at once.
pub const NEIGHBOUR_STALE_BEFORE_MS: u64 = 500;
/// The robot holds from a gap of this share of `keep_distance_m` (the law
/// would allow a tenth of the speed: a crawl that only creeps up on the stop).
pub const HOLD_AT: f64 = 0.55;
/// And drives again from a gap of this share (the law allows 30 % then): the
/// band, a fifth of the keep distance, is far above the mocap's millimetres.
pub const RESUME_AT: f64 = 0.65;
/// How far upstream of its entry point a circulating robot makes an entering
/// one wait: a quarter turn (0.71 m of the Obelisco's outer lane).
pub const YIELD_WINDOW_RAD: f64 = FRAC_PI_2;
/// An entering robot heads inward when its heading is within this of the
/// direction to the centre.
pub const INWARD_HALF_ANGLE_RAD: f64 = FRAC_PI_3;
/// The platform (SPEC §1): a row outside it is not a robot on it.
const PLATFORM_HALF_X_M: f64 = 1.9;
const PLATFORM_HALF_Y_M: f64 = 2.4;

/// A roundabout to yield at, circulated counter-clockwise (as in Guatemala).
/// The default is the track's Obelisco (`track/src/design/guatemala.rs`:
/// centre (−0.55, −1.06), ring road centre line 0.3545 m, two-lane road
/// 0.44 m wide, so its outer edge is at 0.5745 m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Roundabout {
    /// Centre, m (mocap frame).
    pub x: f64,
    pub y: f64,
    /// The entry line: the circle's radius, m. Robots inside it circulate.
    pub radius_m: f64,
    /// How far outside the circle a robot is about to enter, m. It must be
    /// more than half a robot plus one command period's travel, so that a
    /// robot that stops here stays out of the circle.
    pub entry_margin_m: f64,
}

impl Default for Roundabout {
    fn default() -> Roundabout {
        Roundabout {
            x: -0.55,
            y: -1.06,
            radius_m: 0.5745,
            entry_margin_m: 0.15,
        }
    }
}

/// The speed share the car-following law allows at bumper-to-bumper `gap_m`:
/// 1 from `keep_distance_m` on, 0 up to half of it, linear in between. A
/// distance law rather than a constant time gap: a time gap shrinks to
/// nothing as the leader stops, and at the rig's speeds (0.2–0.7 m/s) a 0.3 s
/// one is about the keep distance itself; a distance stops at a known gap
/// whatever the speed.
pub fn follow_scale(gap_m: f64, keep_distance_m: f64) -> f64 {
    let half = keep_distance_m / 2.0;
    ((gap_m - half) / half).clamp(0.0, 1.0)
}

/// One neighbour's latest known pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NeighbourPose {
    pub agent: u32,
    pub x: f64,
    pub y: f64,
    /// The marker body's yaw (rad): the neighbour's own marker offset is not
    /// known here, so this is not its heading.
    pub body_yaw_rad: f64,
    /// When the reply holding it came.
    pub received_at: Duration,
}

/// A neighbour's mocap row read as a position on the platform, or `None`
/// when it is unknown (see the module's rules).
pub fn neighbour_position(row: [f64; 7]) -> Option<(f64, f64, f64)> {
    let [x, y, z, qw, qx, qy, qz] = row;
    if !row.iter().all(|v| v.is_finite()) || (x == 0.0 && y == 0.0 && z == 0.0) {
        return None;
    }
    if x.abs() > PLATFORM_HALF_X_M || y.abs() > PLATFORM_HALF_Y_M {
        return None;
    }
    if !near_unit_quaternion(qw, qx, qy, qz) {
        return None;
    }
    Some((x, y, yaw_from_quaternion(qw, qx, qy, qz)))
}

/// The other robots' latest poses, by their place in `neighbours`.
#[derive(Debug, Clone)]
pub struct Neighbours {
    agents: [u32; MAX_NEIGHBOURS],
    poses: [Option<NeighbourPose>; MAX_NEIGHBOURS],
    len: usize,
    /// An unknown row leaves the last pose (`keep_unseen_neighbours`).
    keep_unseen: bool,
}

impl Neighbours {
    /// For the agent ids in order (at most [`MAX_NEIGHBOURS`]; more are ignored,
    /// and validation refuses them); `keep_unseen`: an unknown row leaves the
    /// last pose (else it forgets it, the form before).
    pub fn new(agents: &[u32], keep_unseen: bool) -> Neighbours {
        let len = agents.len().min(MAX_NEIGHBOURS);
        let mut table = [0; MAX_NEIGHBOURS];
        table[..len].copy_from_slice(&agents[..len]);
        Neighbours {
            agents: table,
            poses: [None; MAX_NEIGHBOURS],
            len,
            keep_unseen,
        }
    }

    /// The ids asked for after the robot's own.
    pub fn agents(&self) -> &[u32] {
        &self.agents[..self.len]
    }

    /// Takes the rows of one reply (one per neighbour, in order): a usable row
    /// replaces the neighbour's pose, an unknown one leaves the last pose (and
    /// its age) as it was — or, without `keep_unseen`, forgets it.
    pub fn update(&mut self, now: Duration, rows: &[[f64; 7]], counters: &mut FollowingCounters) {
        for (i, row) in rows.iter().take(self.len).enumerate() {
            match neighbour_position(*row) {
                Some((x, y, body_yaw_rad)) => {
                    self.poses[i] = Some(NeighbourPose {
                        agent: self.agents[i],
                        x,
                        y,
                        body_yaw_rad,
                        received_at: now,
                    })
                }
                None => {
                    counters.unknown_rows += 1;
                    if !self.keep_unseen {
                        self.poses[i] = None;
                    }
                }
            }
        }
    }

    /// Forgets poses older than [`NEIGHBOUR_STALE_MS`] ([`NEIGHBOUR_STALE_BEFORE_MS`]
    /// without `keep_unseen`).
    pub fn drop_stale(&mut self, now: Duration, counters: &mut FollowingCounters) {
        let stale = Duration::from_millis(match self.keep_unseen {
            true => NEIGHBOUR_STALE_MS,
            false => NEIGHBOUR_STALE_BEFORE_MS,
        });
        for slot in &mut self.poses[..self.len] {
            if slot.is_some_and(|p| now.saturating_sub(p.received_at) > stale) {
                *slot = None;
                counters.stale_dropped += 1;
            }
        }
    }

    /// The known poses.
    pub fn known(&self) -> impl Iterator<Item = &NeighbourPose> {
        self.poses[..self.len].iter().flatten()
    }
}

/// Why the robot stands still.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HoldReason {
    /// A robot ahead is within the hold gap.
    Following,
    /// It waits at a roundabout's entry for a circulating robot.
    Yielding,
}

/// The robot stands still for another.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Hold {
    pub agent: u32,
    /// Bumper-to-bumper distance to that robot (m).
    pub gap_m: f64,
    pub reason: HoldReason,
}

/// As an event says it: `holding for agent 3, gap 0.11 m` or `yielding to
/// agent 7 at the roundabout, gap 0.25 m`.
impl fmt::Display for Hold {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.reason {
            HoldReason::Following => write!(f, "holding for agent {}", self.agent)?,
            HoldReason::Yielding => {
                write!(f, "yielding to agent {} at the roundabout", self.agent)?
            }
        }
        write!(f, ", gap {:.2} m", self.gap_m)
    }
}

/// The stretch of path the robot is about to drive: the arc of its command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathAhead {
    pose: Pose,
    /// 1/m, positive turning left; 0 on a straight line.
    curvature: f64,
}

impl PathAhead {
    /// From `pose` along the controller's `command` (its ω/v, capped at
    /// 1/[`MIN_CORRIDOR_RADIUS_M`]; straight when it does not drive forward).
    pub fn new(pose: Pose, command: Twist) -> PathAhead {
        let limit = 1.0 / MIN_CORRIDOR_RADIUS_M;
        let curvature = if command.v > 1e-3 && command.omega.is_finite() {
            (command.omega / command.v).clamp(-limit, limit)
        } else {
            0.0
        };
        PathAhead { pose, curvature }
    }

    /// Whether a robot centred at (x, y) is on the path ahead: within
    /// [`CORRIDOR_HALF_WIDTH_M`] of the arc and less than half a turn along it
    /// (in front, on a straight line).
    pub fn contains(&self, x: f64, y: f64) -> bool {
        let (sin, cos) = self.pose.theta.sin_cos();
        let (dx, dy) = (x - self.pose.x, y - self.pose.y);
        let forward = cos * dx + sin * dy;
        let left = -sin * dx + cos * dy;
        if self.curvature.abs() < 1e-3 {
            return forward > 0.0 && left.abs() <= CORRIDOR_HALF_WIDTH_M;
        }
        // the turn's centre is at (0, r) in the robot's frame; (cx, cy) from it
        let r = 1.0 / self.curvature;
        let (cx, cy) = (forward, left - r);
        let lateral = cx.hypot(cy) - r.abs();
        // the angle swept from the robot to the point, in the direction of travel
        let swept = if r > 0.0 { cx.atan2(-cy) } else { cx.atan2(cy) };
        swept > 0.0 && lateral.abs() <= CORRIDOR_HALF_WIDTH_M
    }
}

/// The nearest neighbour on the path ahead and its gap.
pub fn nearest_ahead<'a>(
    path: &PathAhead,
    neighbours: impl Iterator<Item = &'a NeighbourPose>,
) -> Option<(u32, f64)> {
    neighbours
        .filter(|n| path.contains(n.x, n.y))
        .map(|n| {
            let gap = (n.x - path.pose.x).hypot(n.y - path.pose.y) - ROBOT_DIAMETER_M;
            (n.agent, gap)
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
}

impl Roundabout {
    /// Whether a robot at `pose` is about to enter: within the entry margin
    /// outside the circle, heading inward.
    pub fn entering(&self, pose: Pose) -> bool {
        let (dx, dy) = (self.x - pose.x, self.y - pose.y);
        let r = dx.hypot(dy);
        let inward = wrap_angle(dy.atan2(dx) - pose.theta).abs() <= INWARD_HALF_ANGLE_RAD;
        r > self.radius_m && r <= self.radius_m + self.entry_margin_m && inward
    }

    /// Whether a robot at (x, y) inside the circle is approaching the entry
    /// point of a robot at `entering`: at most [`YIELD_WINDOW_RAD`] upstream
    /// (counter-clockwise traffic comes from smaller angles) and less than a
    /// robot diameter past it.
    pub fn approaching(&self, entering: Pose, x: f64, y: f64) -> bool {
        let r = (x - self.x).hypot(y - self.y);
        if r >= self.radius_m || r == 0.0 {
            return false;
        }
        let entry_angle = (entering.y - self.y).atan2(entering.x - self.x);
        let angle = (y - self.y).atan2(x - self.x);
        let upstream = wrap_angle(entry_angle - angle);
        let passed = ROBOT_DIAMETER_M / r;
        upstream > -passed && upstream <= YIELD_WINDOW_RAD
    }
}

/// The car-following behaviour of one robot: its neighbours, the law's
/// state (whom it holds for), and what it counted.
#[derive(Debug, Clone)]
pub struct Follower {
    keep_distance_m: f64,
    roundabout: Option<Roundabout>,
    neighbours: Neighbours,
    hold: Option<Hold>,
    counters: FollowingCounters,
}

impl Follower {
    /// Off (its [`Follower::speed_scale`] always 1, no neighbours) unless
    /// [`FirmwareConfig::car_following`].
    pub fn new(config: &FirmwareConfig) -> Follower {
        let on = config.car_following();
        Follower {
            keep_distance_m: config.keep_distance_m,
            roundabout: config.roundabout,
            neighbours: Neighbours::new(
                if on { &config.neighbours } else { &[] },
                config.keep_unseen_neighbours,
            ),
            hold: None,
            counters: FollowingCounters::default(),
        }
    }

    /// Whether the behaviour is on (and the request names the neighbours).
    pub fn active(&self) -> bool {
        !self.neighbours.agents().is_empty()
    }

    pub fn neighbours(&self) -> &Neighbours {
        &self.neighbours
    }

    /// The rows of a reply after the robot's own.
    pub fn take_rows(&mut self, now: Duration, rows: &[[f64; 7]]) {
        self.neighbours.update(now, rows, &mut self.counters);
    }

    pub fn hold(&self) -> Option<Hold> {
        self.hold
    }

    pub fn counters(&self) -> FollowingCounters {
        self.counters
    }

    /// The share of the controller's `command` to keep for a robot at `pose` now.
    pub fn speed_scale(&mut self, now: Duration, pose: Pose, command: Twist) -> f64 {
        if !self.active() {
            return 1.0;
        }
        self.neighbours.drop_stale(now, &mut self.counters);
        let ahead = nearest_ahead(&PathAhead::new(pose, command), self.neighbours.known());
        let hold = self.yield_to(pose).or_else(|| self.follow(ahead));
        let newly = match (self.hold, hold) {
            (_, None) => None,
            (None, Some(h)) => Some(h.reason),
            (Some(old), Some(h)) => (old.reason != h.reason).then_some(h.reason),
        };
        match newly {
            Some(HoldReason::Following) => self.counters.holds += 1,
            Some(HoldReason::Yielding) => self.counters.yields += 1,
            None => {}
        }
        self.hold = hold;
        if hold.is_some() {
            return 0.0;
        }
        ahead.map_or(1.0, |(_, gap)| follow_scale(gap, self.keep_distance_m))
    }

    /// The car-following hold for the nearest robot `ahead` (its id and gap):
    /// from [`HOLD_AT`], kept until [`RESUME_AT`].
    fn follow(&self, ahead: Option<(u32, f64)>) -> Option<Hold> {
        let (agent, gap_m) = ahead?;
        let holding = self.hold.is_some_and(|h| h.reason == HoldReason::Following);
        let holds = if holding {
            gap_m < RESUME_AT * self.keep_distance_m
        } else {
            gap_m <= HOLD_AT * self.keep_distance_m
        };
        holds.then_some(Hold {
            agent,
            gap_m,
            reason: HoldReason::Following,
        })
    }

    /// The roundabout yield: the nearest circulating robot approaching the entry.
    fn yield_to(&self, pose: Pose) -> Option<Hold> {
        let ring = self.roundabout.filter(|ring| ring.entering(pose))?;
        self.neighbours
            .known()
            .filter(|n| ring.approaching(pose, n.x, n.y))
            .map(|n| Hold {
                agent: n.agent,
                gap_m: (n.x - pose.x).hypot(n.y - pose.y) - ROBOT_DIAMETER_M,
                reason: HoldReason::Yielding,
            })
            .min_by(|a, b| a.gap_m.total_cmp(&b.gap_m))
    }
}
