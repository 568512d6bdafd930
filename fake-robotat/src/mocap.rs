//! The motion-capture model: frames at a fixed rate, per-frame noise, tracking from the
//! camera model (with the other bodies in the lines of sight), what an untracked body reports,
//! and the mocap faults: identity swaps and per-body tracking loss.
//!
//! Every request is answered from the latest published frame at or before `now` (poses are
//! published at `pose_rate_hz`, on a fixed grid from t = 0; at or above the frame rate every
//! frame is): two requests inside one published frame get the same numbers, and all ids of
//! one request come from the same frame. A
//! frame's noise is drawn from a ChaCha stream seeded by (run seed, frame index, body id), and
//! a swap from (run seed, frame index, pair of ids), so neither depends on who asks or how
//! often. While the motion-capture software is down ([`Mocap::garbage`]) every row is frozen
//! garbage, drawn from (run seed, window, id).

use std::collections::BTreeMap;
use std::time::Duration;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use robot_wire::hash::{splitmix64_mix, GOLDEN_GAMMA};
use robot_wire::wrap_angle;

use crate::config::{
    AgentConfig, DeadZone, MocapConfig, MocapNoise, NeverTracked, RobotatFaults, TrackingLoss,
    UntrackedMode, VisibilityMode,
};
use crate::pose::{PlanarPose, PoseSource};
use crate::visibility::{Occluder, Occlusion, Visibility};

/// What a frame says about one requested id.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Observation {
    /// Tracked: x y z qw qx qy qz.
    Tracked([f64; 7]),
    /// Tracked, but the identity swap fault gave it body `with`'s measured pose (x y z qw qx
    /// qy qz) for this frame.
    Swapped { pose: [f64; 7], with: u32 },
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

/// What is known of one frame, filled as it is needed: the bodies' true poses, every body on
/// the platform as an occluder (for occlusion) and who swaps with whom (for the swap fault).
#[derive(Clone, Debug)]
struct FrameTruth {
    index: u64,
    t: Duration,
    poses: BTreeMap<u32, Option<PlanarPose>>,
    occluders: Option<Vec<Occluder>>,
    partners: Option<BTreeMap<u32, u32>>,
}

/// The cameras and the bodies they follow.
#[derive(Clone, Debug)]
pub struct Mocap {
    bodies: BTreeMap<u32, Body>,
    visibility: Visibility,
    mode: VisibilityMode,
    dead_zones: Vec<DeadZone>,
    frame_rate_hz: f64,
    pose_rate_hz: f64,
    noise: MocapNoise,
    untracked: UntrackedMode,
    never_tracked: NeverTracked,
    band_depth_m: f64,
    occlusion: bool,
    swap_within_m: f64,
    swap_probability: f64,
    tracking_loss: Vec<TrackingLoss>,
    seed: u64,
    truth: Option<FrameTruth>,
}

/// Tag of the swap draws' seeds (apart from the noise seeds of the same frame).
const SWAP_STREAM: u64 = 0x5357_4150;
/// Tag of the garbage rows' seeds (mocap software down).
const GARBAGE_STREAM: u64 = 0x4741_5242;

impl Mocap {
    /// The model for a validated configuration, without faults.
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
            pose_rate_hz: config.pose_rate_hz,
            noise: config.noise,
            untracked: config.untracked,
            never_tracked: config.never_tracked,
            band_depth_m: config.band_depth_m,
            occlusion: config.occlusion,
            swap_within_m: 0.0,
            swap_probability: 0.0,
            tracking_loss: Vec::new(),
            seed,
            truth: None,
        }
    }

    /// The model with the mocap faults of a validated configuration: identity swaps and
    /// tracking loss.
    pub fn with_faults(mut self, faults: &RobotatFaults) -> Mocap {
        self.swap_within_m = faults.swap_within_m;
        self.swap_probability = faults.swap_probability;
        self.tracking_loss = faults.tracking_loss.clone();
        self
    }

    /// Index of the frame a request at `now` is answered from: the latest frame at or before
    /// `now`, or, when poses are published more slowly than frames come, the latest published
    /// frame. The server publishes at the ticks `k / pose_rate_hz` (a fixed grid from t = 0),
    /// each the first camera frame at or after its tick, so published poses are two or three
    /// frames apart at 82 Hz of 180 (11.1 or 16.7 ms): two requests 14 ms apart can get the
    /// same frame (SPEC §3a).
    pub fn frame_index(&self, now: Duration) -> u64 {
        let latest = (now.as_secs_f64() * self.frame_rate_hz).floor();
        if self.pose_rate_hz >= self.frame_rate_hz {
            return latest as u64;
        }
        // A hair of slack both ways so a tick that falls on a frame keeps that frame.
        let per_tick = self.frame_rate_hz / self.pose_rate_hz;
        let tick = (latest / per_tick + 1e-9).floor();
        (tick * per_tick - 1e-9).ceil().max(0.0) as u64
    }

    /// Time of frame `index`.
    pub fn frame_time(&self, index: u64) -> Duration {
        Duration::from_secs_f64(index as f64 / self.frame_rate_hz)
    }

    /// Whether body `id` (if defined) would be tracked at this true pose by the camera model
    /// alone (no other body in the way, no fault).
    pub fn is_tracked(&self, id: u32, pose: PlanarPose) -> Option<bool> {
        self.bodies
            .get(&id)
            .map(|body| self.tracks(body, pose, &[]))
    }

    fn tracks(&self, body: &Body, pose: PlanarPose, occluders: &[&Occluder]) -> bool {
        let in_dead_zone = self.dead_zones.iter().any(|z| z.contains(pose.x, pose.y));
        let seen = match self.mode {
            VisibilityMode::Everywhere => true,
            VisibilityMode::Cameras => self.visibility.is_tracked_among(
                &body.markers,
                body.config.marker_height_m,
                self.camera_pose(pose),
                occluders,
            ),
        };
        seen && !in_dead_zone
    }

    /// Where the camera model is asked about a true pose (the band depth shift).
    fn camera_pose(&self, pose: PlanarPose) -> PlanarPose {
        PlanarPose {
            y: band_shifted_y(pose.y, self.band_depth_m),
            ..pose
        }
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
        let observation = match self.measured(source, frame, t, id) {
            Some(own) => match self.swap_partner(source, frame, t, id) {
                Some(with) => match self.measured(source, frame, t, with) {
                    Some(pose) => Observation::Swapped { pose, with },
                    None => Observation::Tracked(own),
                },
                None => Observation::Tracked(own),
            },
            None => {
                let body = &self.bodies[&id];
                Observation::Untracked(match self.untracked {
                    UntrackedMode::Freeze => {
                        Some(body.last_tracked.unwrap_or(self.never_tracked.row()))
                    }
                    UntrackedMode::Zeros => Some([0.0; 7]),
                    UntrackedMode::Silent => None,
                })
            }
        };
        let body = self.bodies.get_mut(&id).expect("body looked up above");
        body.frame = Some((frame, observation));
        if let Observation::Tracked(pose) | Observation::Swapped { pose, .. } = observation {
            body.last_tracked = Some(pose);
        }
        observation
    }

    /// The lines of sight to body `id`'s markers that the other bodies hide at the latest frame
    /// at `now` (empty when occlusion is off, with one body, or when `id` is undefined or off
    /// the platform). For drawing; tracking goes by [`Mocap::observe`].
    pub fn occlusions(
        &mut self,
        source: &mut dyn PoseSource,
        now: Duration,
        id: u32,
    ) -> Vec<Occlusion> {
        let frame = self.frame_index(now);
        let t = self.frame_time(frame).min(now);
        let Some(pose) = self
            .bodies
            .contains_key(&id)
            .then(|| self.true_pose(source, frame, t, id))
            .flatten()
        else {
            return Vec::new();
        };
        self.place_occluders(source, frame, t);
        let seen_at = self.camera_pose(pose);
        let body = &self.bodies[&id];
        self.visibility.occlusions(
            &body.markers,
            body.config.marker_height_m,
            seen_at,
            &self.occluders(id, seen_at),
        )
    }

    /// Body `id`'s own measured pose at frame `frame` (time `t`), `None` when it is untracked
    /// there (off the platform, a tracking-loss window, or unseen by the cameras).
    fn measured(
        &mut self,
        source: &mut dyn PoseSource,
        frame: u64,
        t: Duration,
        id: u32,
    ) -> Option<[f64; 7]> {
        let pose = self.true_pose(source, frame, t, id)?;
        let t_s = t.as_secs_f64();
        if self.tracking_loss.iter().any(|l| l.covers(id, t_s)) {
            return None;
        }
        self.place_occluders(source, frame, t);
        let occluders = self.occluders(id, self.camera_pose(pose));
        let body = &self.bodies[&id];
        self.tracks(body, pose, &occluders)
            .then(|| self.measure(&body.config, pose, frame))
    }

    /// Body `id`'s true pose at frame `frame` (time `t`), asked of `source` once per frame.
    fn true_pose(
        &mut self,
        source: &mut dyn PoseSource,
        frame: u64,
        t: Duration,
        id: u32,
    ) -> Option<PlanarPose> {
        let truth = self.frame_truth(frame, t);
        *truth
            .poses
            .entry(id)
            .or_insert_with(|| source.pose(id, truth.t))
    }

    /// What is known of frame `frame`, forgetting an earlier frame.
    fn frame_truth(&mut self, frame: u64, t: Duration) -> &mut FrameTruth {
        if self.truth.as_ref().map(|truth| truth.index) != Some(frame) {
            self.truth = Some(FrameTruth {
                index: frame,
                t,
                poses: BTreeMap::new(),
                occluders: None,
                partners: None,
            });
        }
        self.truth.as_mut().expect("set above")
    }

    /// Builds frame `frame`'s occluders, every body on the platform, unless they are not
    /// needed: occlusion off, the camera model off, or one body alone.
    fn place_occluders(&mut self, source: &mut dyn PoseSource, frame: u64, t: Duration) {
        let needed =
            self.occlusion && self.mode == VisibilityMode::Cameras && self.bodies.len() > 1;
        if !needed || self.frame_truth(frame, t).occluders.is_some() {
            return;
        }
        let ids: Vec<u32> = self.bodies.keys().copied().collect();
        let mut occluders = Vec::with_capacity(ids.len());
        for other in ids {
            if let Some(pose) = self.true_pose(source, frame, t, other) {
                let body = &self.bodies[&other];
                occluders.push(self.visibility.occluder(
                    &body.config,
                    &body.markers,
                    self.camera_pose(pose),
                ));
            }
        }
        self.frame_truth(frame, t).occluders = Some(occluders);
    }

    /// The placed occluders (see [`Mocap::place_occluders`]) that stand in the way of body
    /// `id` at `pose` (as the camera model sees it): every other body but those whose footprint
    /// overlaps its own. Robots cannot overlap; poses that do (scripted bodies a centimetre
    /// apart, a collision the world let through) have no geometry to ray-test.
    fn occluders(&self, id: u32, pose: PlanarPose) -> Vec<&Occluder> {
        let radius = self.bodies[&id].config.body_radius_m;
        self.truth
            .iter()
            .flat_map(|truth| truth.occluders.iter().flatten())
            .filter(|o| o.id() != id && !o.overlaps([pose.x, pose.y], radius))
            .collect()
    }

    /// The body whose observation `id` takes at frame `frame` under the identity swap fault.
    /// Pairs of bodies nearer than `swap_within_m` are taken in id order (lower id first, then
    /// the higher); a pair swaps when its draw falls under `swap_probability` and neither body
    /// already swaps with another.
    fn swap_partner(
        &mut self,
        source: &mut dyn PoseSource,
        frame: u64,
        t: Duration,
        id: u32,
    ) -> Option<u32> {
        if self.swap_within_m <= 0.0 || self.swap_probability <= 0.0 {
            return None;
        }
        if self.frame_truth(frame, t).partners.is_none() {
            let ids: Vec<u32> = self.bodies.keys().copied().collect();
            let mut placed = Vec::with_capacity(ids.len());
            for other in ids {
                if let Some(pose) = self.true_pose(source, frame, t, other) {
                    placed.push((other, pose));
                }
            }
            let mut partners = BTreeMap::new();
            for (i, (a, pa)) in placed.iter().enumerate() {
                for (b, pb) in &placed[i + 1..] {
                    let near = (pa.x - pb.x).hypot(pa.y - pb.y) <= self.swap_within_m;
                    if near
                        && !partners.contains_key(a)
                        && !partners.contains_key(b)
                        && self.swap_draw(frame, *a, *b) < self.swap_probability
                    {
                        partners.insert(*a, *b);
                        partners.insert(*b, *a);
                    }
                }
            }
            self.frame_truth(frame, t).partners = Some(partners);
        }
        self.truth
            .as_ref()
            .and_then(|truth| truth.partners.as_ref()?.get(&id).copied())
    }

    /// Body `id`'s row while the motion-capture software is down (the `window`-th of
    /// `faults.mocap_down`): seven doubles of random bits, as memory the server never wrote
    /// reads (SPEC §3a saw values like 9.083e+223), redrawn until finite; the same for the
    /// whole window.
    pub fn garbage(&self, window: usize, id: u32) -> [f64; 7] {
        let seed = mix(
            mix(mix(self.seed, GARBAGE_STREAM), window as u64),
            u64::from(id),
        );
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        std::array::from_fn(|_| loop {
            let value = f64::from_bits(rng.random::<u64>());
            if value.is_finite() {
                break value;
            }
        })
    }

    /// The swap draw of the pair (`low`, `high`) at frame `frame`, uniform in [0, 1).
    fn swap_draw(&self, frame: u64, low: u32, high: u32) -> f64 {
        let bits = mix(
            mix(mix(mix(self.seed, SWAP_STREAM), frame), u64::from(low)),
            u64::from(high),
        );
        (bits >> 11) as f64 / (1u64 << 53) as f64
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
