//! Fake Robotat: a software stand-in for the Robotat lab's motion-capture server.
//!
//! - [`protocol`]: the request parser and reply encoder (SPEC §3), sans-IO;
//! - [`camera`], [`visibility`], [`mocap`]: cameras, markers, tracking, frames and noise;
//! - [`robotat`]: the server core ([`Robotat`], [`Session`], [`Outcome`]) with faults and counters;
//! - [`pose`]: the [`PoseSource`] trait and the standalone sources;
//! - [`server`]: the tokio adapter that serves the core over TCP, behind a [`link`] (the
//!   network between the server and its clients, as whoever runs it models it).

pub mod camera;
pub mod config;
pub mod link;
pub mod mocap;
pub mod pose;
pub mod protocol;
pub mod robotat;
pub mod server;
pub mod visibility;

pub use camera::{Camera, CameraLayout, CameraLayoutError};
pub use config::{
    AgentConfig, ConfigError, DeadZone, Framing, LatencyModel, LatencyProfile, MarkerLayout,
    MocapConfig, MocapNoise, NeverTracked, RobotatConfig, RobotatFaults, StallWindow, TrackingLoss,
    UntrackedMode, VisibilityMode, GREETING,
};
pub use mocap::Observation;
pub use pose::{Motion, PlanarPose, PoseSource, ScriptedPoses, Trajectory, TrajectoryError};
pub use robotat::{BodySample, CloseReason, Counters, Outcome, Robotat, Session};
pub use visibility::{map_fingerprint, Occluder, Occlusion, Visibility, VisibilityMap};
