//! The camera layout: where the six OptiTrack cameras stand, where they look, and their optics.
//!
//! Kept as data in `fixtures/cameras.toml`; [`CameraLayout::builtin`] embeds that file.

use std::path::Path;

use serde::{Deserialize, Serialize};

/// The camera fixture shipped with the rig.
const BUILTIN_LAYOUT: &str = include_str!("../../fixtures/cameras.toml");

/// All cameras plus the optics they share.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraLayout {
    /// Platform size (x, y) in metres, centred on the origin.
    pub platform_m: [f64; 2],
    /// A camera sees a marker only from at least this far above the marker's horizon:
    /// the sphere sits on the robot's top plate, which hides it at grazing angles.
    pub min_elevation_deg: f64,
    /// Marker sphere diameter: a marker within this distance of the line of sight to a
    /// farther marker hides it from that camera.
    pub marker_diameter_m: f64,
    pub cameras: Vec<Camera>,
}

/// One camera: a pinhole with a rectangular field of view and a range.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    pub name: String,
    /// Position in platform metres (z up from the platform).
    pub position: [f64; 3],
    /// The point the optical axis passes through.
    pub aim: [f64; 3],
    pub hfov_deg: f64,
    pub vfov_deg: f64,
    pub range_m: f64,
}

/// A camera layout file that could not be used.
#[derive(Debug, thiserror::Error)]
pub enum CameraLayoutError {
    #[error("cannot read camera layout {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("camera layout {path}: {message}")]
    Parse { path: String, message: String },
}

impl CameraLayout {
    /// The layout of `fixtures/cameras.toml`.
    pub fn builtin() -> CameraLayout {
        Self::parse(BUILTIN_LAYOUT).expect("fixtures/cameras.toml is a valid camera layout")
    }

    /// Reads a layout file in the format of `fixtures/cameras.toml`.
    pub fn load(path: &Path) -> Result<CameraLayout, CameraLayoutError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| CameraLayoutError::Read {
            path: shown.clone(),
            source,
        })?;
        Self::parse(&text).map_err(|message| CameraLayoutError::Parse {
            path: shown,
            message,
        })
    }

    /// Parses and validates layout text; the error names line and column.
    pub fn parse(text: &str) -> Result<CameraLayout, String> {
        let layout: CameraLayout = toml::from_str(text).map_err(|e| e.to_string())?;
        layout.validate()?;
        Ok(layout)
    }

    /// Checks the values the types cannot.
    pub fn validate(&self) -> Result<(), String> {
        if !self.platform_m.iter().all(|s| s.is_finite() && *s > 0.0) {
            return Err(format!(
                "platform_m = {:?}: sizes must be positive",
                self.platform_m
            ));
        }
        if self.cameras.is_empty() {
            return Err("no cameras".into());
        }
        for c in &self.cameras {
            let axis = sub(c.aim, c.position);
            if norm(axis) < 1e-9 {
                return Err(format!("camera {}: aim equals position", c.name));
            }
            if norm([axis[0], axis[1], 0.0]) < 1e-9 {
                return Err(format!(
                    "camera {}: looks straight up or down; tilt it a little",
                    c.name
                ));
            }
            let fov_ok = |v: f64| v > 0.0 && v < 180.0;
            if !(fov_ok(c.hfov_deg) && fov_ok(c.vfov_deg) && c.range_m > 0.0) {
                return Err(format!(
                    "camera {}: fields of view must be in (0, 180) degrees and range positive",
                    c.name
                ));
            }
        }
        Ok(())
    }

    /// Half sizes of the platform: x ∈ [−hx, hx], y ∈ [−hy, hy].
    pub fn half_platform(&self) -> (f64, f64) {
        (self.platform_m[0] / 2.0, self.platform_m[1] / 2.0)
    }
}

impl Default for CameraLayout {
    fn default() -> Self {
        CameraLayout::builtin()
    }
}

pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub(crate) fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

pub(crate) fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = norm(a);
    [a[0] / n, a[1] / n, a[2] / n]
}
