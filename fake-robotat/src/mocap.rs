//! The motion-capture model: frames at a fixed rate, per-frame noise, tracking from the
//! camera model, and what an untracked body reports.
//!
//! Every request is answered from the latest frame at or before `now`: two requests inside
//! one frame get the same numbers. A frame's noise is drawn from a ChaCha stream seeded by
//! (run seed, frame index, body id), so it does not depend on who asks or how often.

use std::collections::BTreeMap;
use std::time::Duration;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use robot_wire::hash::{splitmix64_mix, GOLDEN_GAMMA};
use robot_wire::wrap_angle;

use crate::config::{
    AgentConfig, DeadZone, MocapConfig, MocapNoise, UntrackedMode, VisibilityMode,
};
use crate::pose::{PlanarPose, PoseSource};
use crate::visibility::Visibility;

/// What a frame says about one requested id.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Observation {
    /// Tracked: x y z qw qx qy qz.
    Tracked([f64; 7]),
    /// Not tracked: the numbers the untracked mode gives, `None` in `silent` mode.
    Untracked(Option<[f64; 7]>),
    /// No body with this id is defined.
    Undefined,
}

#[derive(Clone, Debug)]
struct Body {
    config: AgentConfig,
    markers: Vec<[f64; 2]>,
    /// The last frame computed and its observation.
    frame: Option<(u64, Observation)>,
    last_tracked: Option<[f64; 7]>,
}

/// The cameras and the bodies they follow.
#[derive(Clone, Debug)]
pub struct Mocap {
    bodies: BTreeMap<u32, Body>,
    visibility: Visibility,
    mode: VisibilityMode,
    dead_zones: Vec<DeadZone>,
    frame_rate_hz: f64,
    noise: MocapNoise,
    untracked: UntrackedMode,
    band_depth_m: f64,
    seed: u64,
}

impl Mocap {
    /// The model for a validated configuration.
    pub fn new(config: &MocapConfig, seed: u64) -> Mocap {
        let bodies = config
            .agents
            .iter()
            .map(|a| {
                let body = Body {
                    config: a.clone(),
                    markers: a.markers.positions(),
                    frame: None,
                    last_tracked: None,
                };
                (a.id, body)
            })
            .collect();
        Mocap {
            bodies,
            visibility: Visibility::new(&config.cameras),
            mode: config.visibility,
            dead_zones: config.dead_zones.clone(),
            frame_rate_hz: config.frame_rate_hz,
            noise: config.noise,
            untracked: config.untracked,
            band_depth_m: config.band_depth_m,
            seed,
        }
    }

    /// Index of the latest frame at or before `now`.
    pub fn frame_index(&self, now: Duration) -> u64 {
        (now.as_secs_f64() * self.frame_rate_hz).floor() as u64
    }

    /// Time of frame `index`.
    pub fn frame_time(&self, index: u64) -> Duration {
        Duration::from_secs_f64(index as f64 / self.frame_rate_hz)
    }

    /// Whether body `id` (if defined) would be tracked at this true pose.
    pub fn is_tracked(&self, id: u32, pose: PlanarPose) -> Option<bool> {
        self.bodies.get(&id).map(|body| self.tracks(body, pose))
    }

    fn tracks(&self, body: &Body, pose: PlanarPose) -> bool {
        let in_dead_zone = self.dead_zones.iter().any(|z| z.contains(pose.x, pose.y));
        let seen = match self.mode {
            VisibilityMode::Everywhere => true,
            VisibilityMode::Cameras => {
                let shifted = PlanarPose {
                    y: band_shifted_y(pose.y, self.band_depth_m),
                    ..pose
                };
                self.visibility
                    .is_tracked(&body.markers, body.config.marker_height_m, shifted)
            }
        };
        seen && !in_dead_zone
    }

    /// What the latest frame at `now` reports for `id`.
    pub fn observe(&mut self, source: &mut dyn PoseSource, now: Duration, id: u32) -> Observation {
        let frame = self.frame_index(now);
        let Some(body) = self.bodies.get(&id) else {
            return Observation::Undefined;
        };
        if let Some((cached, observation)) = body.frame {
            if cached == frame {
                return observation;
            }
        }
        let t = self.frame_time(frame).min(now);
        let truth = source.pose(id, t);
        let tracked = truth.is_some_and(|pose| self.tracks(body, pose));
        let observation = match truth {
            Some(pose) if tracked => Observation::Tracked(self.measure(&body.config, pose, frame)),
            _ => Observation::Untracked(match self.untracked {
                UntrackedMode::Freeze => Some(body.last_tracked.unwrap_or([0.0; 7])),
                UntrackedMode::Zeros => Some([0.0; 7]),
                UntrackedMode::Silent => None,
            }),
        };
        let body = self.bodies.get_mut(&id).expect("body looked up above");
        body.frame = Some((frame, observation));
        if let Observation::Tracked(pose) = observation {
            body.last_tracked = Some(pose);
        }
        observation
    }

    /// The reported numbers for a tracked body: x, y, marker height, and the rotation about
    /// z by heading + marker yaw offset (qw ≥ 0), with this frame's noise.
    fn measure(&self, agent: &AgentConfig, pose: PlanarPose, frame: u64) -> [f64; 7] {
        let mut rng = ChaCha8Rng::seed_from_u64(mix(mix(self.seed, frame), u64::from(agent.id)));
        let mut gaussian = |sigma: f64| {
            let n: f64 = rng.sample(StandardNormal);
            n * sigma
        };
        let position_sigma = self.noise.position_sigma_mm / 1000.0;
        let x = pose.x + gaussian(position_sigma);
        let y = pose.y + gaussian(position_sigma);
        let z = agent.marker_height_m + gaussian(position_sigma);
        let yaw = pose.yaw
            + agent.marker_yaw_offset_rad
            + gaussian(self.noise.yaw_sigma_deg.to_radians());
        let half = wrap_angle(yaw) / 2.0;
        [x, y, z, half.cos(), 0.0, 0.0, half.sin()]
    }
}

/// Where the camera model is asked about a pose at `y` when the top and bottom dead bands are
/// `band_depth_m` deeper (+) or shallower (−) than the model's: that much nearer its edge.
pub fn band_shifted_y(y: f64, band_depth_m: f64) -> f64 {
    let edge = if y < 0.0 { -1.0 } else { 1.0 };
    y + edge * band_depth_m
}

/// SplitMix64 finaliser of `a` and `b`: independent seeds for (seed, frame, body).
pub(crate) fn mix(a: u64, b: u64) -> u64 {
    splitmix64_mix(
        a ^ b
            .wrapping_mul(GOLDEN_GAMMA)
            .wrapping_add(0x6A09_E667_F3BC_C909),
    )
}
