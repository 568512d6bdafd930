//! True poses: the [`PoseSource`] trait through which the runner's world hands them in, and
//! the standalone sources (static bodies, looped CSV trajectories).

use std::collections::BTreeMap;
use std::time::Duration;

use robot_wire::wrap_angle;
use serde::{Deserialize, Serialize};

/// A robot's pose on the platform: metres, and heading in radians in the mocap frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlanarPose {
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
}

/// A reported row `[x, y, z, qw, qx, qy, qz]` rotated by `tilt_rad` about the horizontal
/// axis at `axis_rad` from x (in the mocap frame, applied after the body's own rotation): its
/// position as it was, its z axis leaning `tilt_rad` from the vertical.
pub(crate) fn tilted(row: [f64; 7], tilt_rad: f64, axis_rad: f64) -> [f64; 7] {
    let [x, y, z, w2, x2, y2, z2] = row;
    let (sin, w1) = (tilt_rad / 2.0).sin_cos();
    let (x1, y1) = (sin * axis_rad.cos(), sin * axis_rad.sin());
    // the Hamilton product (w1, x1, y1, 0) ⊗ (w2, x2, y2, z2)
    [
        x,
        y,
        z,
        w1 * w2 - x1 * x2 - y1 * y2,
        w1 * x2 + x1 * w2 + y1 * z2,
        w1 * y2 - x1 * z2 + y1 * w2,
        w1 * z2 + x1 * y2 - y1 * x2,
    ]
}

/// Where the server learns where bodies truly are.
pub trait PoseSource: Send {
    /// True pose of agent `id` at time `t` (a frame time, never in the future).
    /// `None`: the body is not on the platform (reported as untracked).
    fn pose(&mut self, id: u32, t: Duration) -> Option<PlanarPose>;
}

/// Scripted motion of one body.
#[derive(Clone, Debug, PartialEq)]
pub enum Motion {
    Static(PlanarPose),
    Trajectory(Trajectory),
}

/// Bodies that stand still or follow looped trajectories: the standalone binary's world.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ScriptedPoses {
    motions: BTreeMap<u32, Motion>,
}

impl ScriptedPoses {
    pub fn new() -> ScriptedPoses {
        ScriptedPoses::default()
    }

    /// Sets (or replaces) the motion of body `id`.
    pub fn insert(&mut self, id: u32, motion: Motion) {
        self.motions.insert(id, motion);
    }

    /// The ids that have a motion.
    pub fn ids(&self) -> impl Iterator<Item = u32> + '_ {
        self.motions.keys().copied()
    }
}

impl PoseSource for ScriptedPoses {
    fn pose(&mut self, id: u32, t: Duration) -> Option<PlanarPose> {
        match self.motions.get(&id)? {
            Motion::Static(pose) => Some(*pose),
            Motion::Trajectory(trajectory) => Some(trajectory.at(t)),
        }
    }
}

/// A time-stamped path, linearly interpolated and looped over its duration.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// (t seconds, pose), strictly increasing in t.
    samples: Vec<(f64, PlanarPose)>,
}

/// A trajectory CSV that could not be read.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum TrajectoryError {
    #[error("line {line}: {message}")]
    Line { line: usize, message: String },
    #[error("no samples (expected lines `t,x,y,yaw_deg`)")]
    Empty,
}

impl Trajectory {
    /// Parses `t,x,y,yaw_deg` lines (seconds, metres, degrees); an optional header line, blank
    /// lines and `#` comments are skipped. Times must increase strictly.
    pub fn parse_csv(text: &str) -> Result<Trajectory, TrajectoryError> {
        let mut samples: Vec<(f64, PlanarPose)> = Vec::new();
        for (index, raw) in text.lines().enumerate() {
            let line = index + 1;
            let content = raw.trim();
            if content.is_empty()
                || content.starts_with('#')
                || (samples.is_empty() && content.starts_with('t'))
            {
                continue;
            }
            let error = |message: String| TrajectoryError::Line { line, message };
            let fields: Vec<&str> = content.split(',').map(str::trim).collect();
            if fields.len() != 4 {
                return Err(error(format!(
                    "expected 4 fields `t,x,y,yaw_deg`, found {}",
                    fields.len()
                )));
            }
            let mut values = [0.0; 4];
            for (value, field) in values.iter_mut().zip(&fields) {
                *value = field
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| error(format!("`{field}` is not a number")))?;
            }
            let [t, x, y, yaw_deg] = values;
            if let Some((last, _)) = samples.last() {
                if t <= *last {
                    return Err(error(format!(
                        "time {t} does not increase (previous {last})"
                    )));
                }
            }
            samples.push((
                t,
                PlanarPose {
                    x,
                    y,
                    yaw: yaw_deg.to_radians(),
                },
            ));
        }
        if samples.is_empty() {
            return Err(TrajectoryError::Empty);
        }
        Ok(Trajectory { samples })
    }

    /// The pose at `t`, looping over `[t_first, t_last)`.
    pub fn at(&self, t: Duration) -> PlanarPose {
        let (first, last) = (self.samples[0].0, self.samples[self.samples.len() - 1].0);
        let period = last - first;
        if period <= 0.0 {
            return self.samples[0].1;
        }
        let local = first + (t.as_secs_f64() - first).rem_euclid(period);
        let next = self
            .samples
            .partition_point(|(ts, _)| *ts <= local)
            .clamp(1, self.samples.len() - 1);
        let (t0, a) = self.samples[next - 1];
        let (t1, b) = self.samples[next];
        let u = ((local - t0) / (t1 - t0)).clamp(0.0, 1.0);
        let turn = wrap_angle(b.yaw - a.yaw);
        PlanarPose {
            x: a.x + u * (b.x - a.x),
            y: a.y + u * (b.y - a.y),
            yaw: a.yaw + u * turn,
        }
    }
}
