//! Which markers the cameras see, whether a body is tracked, and maps of that over the platform.
//!
//! A camera sees a marker when the marker lies inside its horizontal and vertical field of
//! view and range, the camera stands at least `min_elevation_deg` above the marker's horizon,
//! no nearer marker of the same body lies within one marker diameter of the line of sight,
//! and the line of sight does not pass through the robot's electronics stack, which stands
//! in the middle of the top plate a little above the markers. From a camera that sees the
//! robot at a low elevation (below 30–37°, by marker: the lateral cameras, the high cameras
//! of the far edge) the stack hides the marker behind it; that is why a fourth marker shrinks
//! the dead zones (three of four still count when one is hidden). A marker counts when at
//! least two cameras see it; a body is tracked when at least three of its markers count
//! (SPEC §2).
//!
//! With several bodies on the platform, the others stand in the lines of sight too
//! ([`Occluder`]): each one's body (a vertical cylinder, 3pi+ 97 mm × 39 mm, SPEC §5), its
//! electronics stack (the same cylinder as above) and its markers (one within a marker diameter
//! of the line of sight to a farther marker hides it). A line of sight rises from the marker to
//! the camera, so a body lower than the marker never hides it; what does is a neighbour's stack
//! or markers, from a camera that sees the marker low (in practice the lateral cameras). Bodies
//! whose footprints overlap are not ray-tested against each other (robots cannot overlap).

use crate::camera::{cross, dot, norm, sub, unit, CameraLayout};
use crate::config::{AgentConfig, MarkerLayout};
use crate::pose::PlanarPose;

/// Cameras needed to triangulate one marker.
const CAMERAS_PER_MARKER: usize = 2;
/// Counted markers needed for a rigid-body pose.
const MARKERS_PER_BODY: usize = 3;
/// The electronics stack (ESP32 board, wiring) standing in the middle of the robot's top
/// plate: a cylinder of this radius rising this far above the markers.
const MAST_RADIUS_M: f64 = 0.02;
const MAST_RISE_M: f64 = 0.01;
/// Headings tried by [`VisibilityMap::compute`] (every 5°).
const MAP_HEADINGS: usize = 72;

/// A camera with its optical frame precomputed.
#[derive(Clone, Debug)]
struct CameraFrame {
    position: [f64; 3],
    forward: [f64; 3],
    right: [f64; 3],
    up: [f64; 3],
    tan_half_h: f64,
    tan_half_v: f64,
    range_m: f64,
}

/// The camera layout ready for visibility queries.
#[derive(Clone, Debug)]
pub struct Visibility {
    cameras: Vec<CameraFrame>,
    sin_min_elevation: f64,
    marker_diameter_m: f64,
}

impl Visibility {
    pub fn new(layout: &CameraLayout) -> Visibility {
        let cameras = layout
            .cameras
            .iter()
            .map(|c| {
                let forward = unit(sub(c.aim, c.position));
                let right = unit(cross(forward, [0.0, 0.0, 1.0]));
                CameraFrame {
                    position: c.position,
                    forward,
                    right,
                    up: cross(right, forward),
                    tan_half_h: (c.hfov_deg.to_radians() / 2.0).tan(),
                    tan_half_v: (c.vfov_deg.to_radians() / 2.0).tan(),
                    range_m: c.range_m,
                }
            })
            .collect();
        Visibility {
            cameras,
            sin_min_elevation: layout.min_elevation_deg.to_radians().sin(),
            marker_diameter_m: layout.marker_diameter_m,
        }
    }

    /// World positions of a body's markers at a pose (markers turn with the robot's heading).
    pub fn marker_positions(
        markers: &[[f64; 2]],
        marker_height_m: f64,
        pose: PlanarPose,
    ) -> Vec<[f64; 3]> {
        let (s, c) = pose.yaw.sin_cos();
        markers
            .iter()
            .map(|[mx, my]| {
                [
                    pose.x + c * mx - s * my,
                    pose.y + s * mx + c * my,
                    marker_height_m,
                ]
            })
            .collect()
    }

    /// How many cameras see each marker (world coordinates) of a body centred at `centre`.
    pub fn cameras_per_marker(&self, markers: &[[f64; 3]], centre: [f64; 2]) -> Vec<usize> {
        (0..markers.len())
            .map(|i| {
                self.cameras
                    .iter()
                    .filter(|camera| self.sees(camera, markers, i, centre))
                    .count()
            })
            .collect()
    }

    /// Whether a body with these markers is tracked at this pose.
    pub fn is_tracked(&self, markers: &[[f64; 2]], marker_height_m: f64, pose: PlanarPose) -> bool {
        self.is_tracked_among(markers, marker_height_m, pose, &[])
    }

    /// Whether a body with these markers is tracked at this pose while the `occluders` (the
    /// other bodies) stand in the lines of sight. Stops
    /// counting as soon as the answer is known, and ray-tests the occluders only for the lines
    /// of sight the camera model keeps.
    pub fn is_tracked_among(
        &self,
        markers: &[[f64; 2]],
        marker_height_m: f64,
        pose: PlanarPose,
        occluders: &[&Occluder],
    ) -> bool {
        let world = Self::marker_positions(markers, marker_height_m, pose);
        let centre = [pose.x, pose.y];
        let counted = (0..world.len())
            .filter(|&i| {
                self.cameras
                    .iter()
                    .filter(|camera| {
                        self.sees(camera, &world, i, centre)
                            && self.hidden_by(camera, world[i], occluders).is_none()
                    })
                    .take(CAMERAS_PER_MARKER)
                    .count()
                    == CAMERAS_PER_MARKER
            })
            .take(MARKERS_PER_BODY)
            .count();
        counted >= MARKERS_PER_BODY
    }

    /// The lines of sight the camera model keeps for a body at this pose that an occluder
    /// hides: which marker, which camera (index into the layout's `cameras`), which body.
    pub fn occlusions(
        &self,
        markers: &[[f64; 2]],
        marker_height_m: f64,
        pose: PlanarPose,
        occluders: &[&Occluder],
    ) -> Vec<Occlusion> {
        let world = Self::marker_positions(markers, marker_height_m, pose);
        let centre = [pose.x, pose.y];
        let mut hidden = Vec::new();
        for (c, camera) in self.cameras.iter().enumerate() {
            for (i, marker) in world.iter().enumerate() {
                if !self.sees(camera, &world, i, centre) {
                    continue;
                }
                if let Some(by) = self.hidden_by(camera, *marker, occluders) {
                    hidden.push(Occlusion {
                        marker: i,
                        camera: c,
                        by,
                    });
                }
            }
        }
        hidden
    }

    /// Another body as it stands in lines of sight: `agent`'s body cylinder, electronics stack
    /// and markers (`markers` in its robot frame) at `pose`.
    pub fn occluder(
        &self,
        agent: &AgentConfig,
        markers: &[[f64; 2]],
        pose: PlanarPose,
    ) -> Occluder {
        let world = Self::marker_positions(markers, agent.marker_height_m, pose);
        let marker_reach = markers
            .iter()
            .map(|[x, y]| x.hypot(*y) + self.marker_diameter_m)
            .fold(0.0, f64::max);
        let stack_top_m = agent.marker_height_m + MAST_RISE_M;
        Occluder {
            id: agent.id,
            centre: [pose.x, pose.y],
            body_radius_m: agent.body_radius_m,
            body_height_m: agent.body_height_m,
            stack_top_m,
            markers: world,
            reach_m: agent.body_radius_m.max(MAST_RADIUS_M).max(marker_reach),
            top_m: agent
                .body_height_m
                .max(stack_top_m)
                .max(agent.marker_height_m + self.marker_diameter_m),
        }
    }

    /// Whether `camera` sees marker `i` of a body centred at `centre`, other bodies aside.
    fn sees(&self, camera: &CameraFrame, markers: &[[f64; 3]], i: usize, centre: [f64; 2]) -> bool {
        let others = markers
            .iter()
            .enumerate()
            .filter(|&(j, _)| j != i)
            .map(|(_, m)| m);
        self.in_view(camera, markers[i])
            && !covered(camera.position, markers[i], others, self.marker_diameter_m)
            && !behind_cylinder(
                camera.position,
                markers[i],
                centre,
                MAST_RADIUS_M,
                MAST_RISE_M,
            )
    }

    /// The first of `occluders` that hides `marker` from `camera`.
    fn hidden_by(
        &self,
        camera: &CameraFrame,
        marker: [f64; 3],
        occluders: &[&Occluder],
    ) -> Option<u32> {
        if occluders.is_empty() {
            return None;
        }
        let sight = Sight::new(camera.position, marker);
        occluders
            .iter()
            .find(|o| o.hides(&sight, self.marker_diameter_m))
            .map(|o| o.id)
    }

    fn in_view(&self, camera: &CameraFrame, point: [f64; 3]) -> bool {
        let d = sub(point, camera.position);
        let distance = norm(d);
        let depth = dot(d, camera.forward);
        depth > 0.0
            && distance <= camera.range_m
            && (camera.position[2] - point[2]) >= self.sin_min_elevation * distance
            && dot(d, camera.right).abs() <= camera.tan_half_h * depth
            && dot(d, camera.up).abs() <= camera.tan_half_v * depth
    }
}

/// A marker of `body`'s that one camera would see but another body hides.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Occlusion {
    /// Index of the marker in the body's marker layout.
    pub marker: usize,
    /// Index of the camera in the layout's `cameras`.
    pub camera: usize,
    /// Id of the body in the way.
    pub by: u32,
}

/// Another body standing in lines of sight: its body (a vertical cylinder on the platform),
/// its electronics stack (the cylinder every body carries, see the module comment) and its
/// markers (one hides a marker whose line of sight passes within one marker diameter of it).
#[derive(Clone, Debug, PartialEq)]
pub struct Occluder {
    id: u32,
    centre: [f64; 2],
    body_radius_m: f64,
    body_height_m: f64,
    stack_top_m: f64,
    markers: Vec<[f64; 3]>,
    /// A vertical cylinder about `centre` holding all of the above: radius and top.
    reach_m: f64,
    top_m: f64,
}

impl Occluder {
    /// The body's id.
    pub fn id(&self) -> u32 {
        self.id
    }

    /// Whether this body's footprint overlaps that of a body of `radius` centred at `centre`.
    pub fn overlaps(&self, centre: [f64; 2], radius: f64) -> bool {
        (self.centre[0] - centre[0]).hypot(self.centre[1] - centre[1]) < self.body_radius_m + radius
    }

    /// Whether this body hides the marker (of another body) at the near end of `sight`.
    fn hides(&self, sight: &Sight, diameter: f64) -> bool {
        let Sight {
            eye,
            marker,
            towards: (hx, hy),
            horizontal,
        } = *sight;
        // Cheap rejection: the line of sight rises from the marker; it misses the bounding
        // cylinder when that lies behind the marker, beside the line, or below the line where
        // the line first comes within reach.
        let (cx, cy) = (self.centre[0] - marker[0], self.centre[1] - marker[1]);
        let ahead = (cx * hx + cy * hy) / horizontal;
        let off_axis_sq = cx * cx + cy * cy - ahead * ahead;
        let nearest = (ahead - self.reach_m).max(0.0);
        let height_there = marker[2] + nearest * (eye[2] - marker[2]) / horizontal;
        if ahead + self.reach_m <= 0.0
            || off_axis_sq >= self.reach_m * self.reach_m
            || height_there >= self.top_m
        {
            return false;
        }
        behind_cylinder(
            eye,
            marker,
            self.centre,
            self.body_radius_m,
            self.body_height_m - marker[2],
        ) || behind_cylinder(
            eye,
            marker,
            self.centre,
            MAST_RADIUS_M,
            self.stack_top_m - marker[2],
        ) || covered(eye, marker, self.markers.iter(), diameter)
    }
}

/// A line of sight from a marker up to a camera's eye, with its horizontal run worked out once
/// for every occluder it is tested against.
#[derive(Clone, Copy)]
struct Sight {
    eye: [f64; 3],
    marker: [f64; 3],
    /// The eye minus the marker, in the platform's plane.
    towards: (f64, f64),
    /// The length of `towards`.
    horizontal: f64,
}

impl Sight {
    fn new(eye: [f64; 3], marker: [f64; 3]) -> Sight {
        let towards = (eye[0] - marker[0], eye[1] - marker[1]);
        Sight {
            eye,
            marker,
            towards,
            horizontal: towards.0.hypot(towards.1),
        }
    }
}

/// Whether one of `others`, nearer to the eye, lies within one marker diameter of the line of
/// sight to `target` (its image covers the target's).
fn covered<'a>(
    eye: [f64; 3],
    target: [f64; 3],
    mut others: impl Iterator<Item = &'a [f64; 3]>,
    diameter: f64,
) -> bool {
    let axis = unit(sub(target, eye));
    let range = norm(sub(target, eye));
    others.any(|other| {
        let d = sub(*other, eye);
        let along = dot(d, axis);
        let across = [
            d[0] - along * axis[0],
            d[1] - along * axis[1],
            d[2] - along * axis[2],
        ];
        norm(d) < range && norm(across) < diameter
    })
}

/// Whether a vertical cylinder standing on the platform at `centre` hides `marker` from `eye`:
/// the line of sight enters it less than `rise` above the marker (the cylinder's top minus the
/// marker's height; an electronics stack rises above its own markers, a 3pi+ body stays below
/// them). A marker inside the cylinder's footprint is not hidden.
fn behind_cylinder(
    eye: [f64; 3],
    marker: [f64; 3],
    centre: [f64; 2],
    radius: f64,
    rise: f64,
) -> bool {
    let (hx, hy) = (eye[0] - marker[0], eye[1] - marker[1]);
    let horizontal = hx.hypot(hy);
    let (ux, uy) = (hx / horizontal, hy / horizontal);
    let (cx, cy) = (centre[0] - marker[0], centre[1] - marker[1]);
    let ahead = cx * ux + cy * uy;
    let off_axis_sq = cx * cx + cy * cy - ahead * ahead;
    if off_axis_sq >= radius * radius {
        return false;
    }
    let entry = ahead - (radius * radius - off_axis_sq).sqrt();
    let rise_at_entry = entry * (eye[2] - marker[2]) / horizontal;
    entry > 0.0 && rise_at_entry < rise
}

/// Tracked/untracked cells over the whole platform.
///
/// A cell is tracked when the body at its centre is tracked at **every** heading tried
/// (every 5°): the map shows where a robot is reliably reported whichever way it faces.
#[derive(Clone, Debug, PartialEq)]
pub struct VisibilityMap {
    cell_m: f64,
    columns: usize,
    rows: usize,
    half_x: f64,
    half_y: f64,
    /// Row-major from the bottom row (y = −half_y) up.
    tracked: Vec<bool>,
}

impl VisibilityMap {
    /// Computes the map with cells of `cell_m` (the last row/column may be cut by the edge).
    pub fn compute(
        cameras: &CameraLayout,
        markers: &MarkerLayout,
        marker_height_m: f64,
        cell_m: f64,
    ) -> VisibilityMap {
        let fingerprint = map_fingerprint(cameras, markers, marker_height_m, cell_m);
        STORED_MAPS
            .iter()
            .find(|stored| stored.fingerprint() == Some(fingerprint))
            .and_then(|stored| Self::from_ascii(cameras, cell_m, stored.cells()))
            .unwrap_or_else(|| Self::compute_fresh(cameras, markers, marker_height_m, cell_m))
    }

    /// [`VisibilityMap::compute`] without the stored maps: the heading sweep itself.
    pub fn compute_fresh(
        cameras: &CameraLayout,
        markers: &MarkerLayout,
        marker_height_m: f64,
        cell_m: f64,
    ) -> VisibilityMap {
        let headings: Vec<f64> = (0..MAP_HEADINGS)
            .map(|k| k as f64 * std::f64::consts::TAU / MAP_HEADINGS as f64)
            .collect();
        Self::compute_over(cameras, markers, marker_height_m, cell_m, &headings)
    }

    /// The map for a body facing `heading` (radians) everywhere.
    pub fn compute_at_heading(
        cameras: &CameraLayout,
        markers: &MarkerLayout,
        marker_height_m: f64,
        cell_m: f64,
        heading: f64,
    ) -> VisibilityMap {
        Self::compute_over(cameras, markers, marker_height_m, cell_m, &[heading])
    }

    /// Cells tracked at every one of `headings`.
    fn compute_over(
        cameras: &CameraLayout,
        markers: &MarkerLayout,
        marker_height_m: f64,
        cell_m: f64,
        headings: &[f64],
    ) -> VisibilityMap {
        let visibility = Visibility::new(cameras);
        let positions = markers.positions();
        let mut map = Self::empty(cameras, cell_m);
        for row in 0..map.rows {
            for column in 0..map.columns {
                let (x, y) = Self::centre(map.half_x, map.half_y, cell_m, column, row);
                map.tracked.push(headings.iter().all(|&yaw| {
                    visibility.is_tracked(&positions, marker_height_m, PlanarPose { x, y, yaw })
                }));
            }
        }
        map
    }

    /// The grid of `cameras`' platform in cells of `cell_m`, no cell filled in yet.
    fn empty(cameras: &CameraLayout, cell_m: f64) -> VisibilityMap {
        let (half_x, half_y) = cameras.half_platform();
        let columns = (2.0 * half_x / cell_m).ceil() as usize;
        let rows = (2.0 * half_y / cell_m).ceil() as usize;
        VisibilityMap {
            cell_m,
            columns,
            rows,
            half_x,
            half_y,
            tracked: Vec::with_capacity(columns * rows),
        }
    }

    fn centre(half_x: f64, half_y: f64, cell_m: f64, column: usize, row: usize) -> (f64, f64) {
        let x = (-half_x + (column as f64 + 0.5) * cell_m).min(half_x);
        let y = (-half_y + (row as f64 + 0.5) * cell_m).min(half_y);
        (x, y)
    }

    /// Whether the cell holding (x, y) is tracked; false off the platform.
    pub fn is_tracked(&self, x: f64, y: f64) -> bool {
        if x.abs() > self.half_x || y.abs() > self.half_y {
            return false;
        }
        let column = (((x + self.half_x) / self.cell_m) as usize).min(self.columns - 1);
        let row = (((y + self.half_y) / self.cell_m) as usize).min(self.rows - 1);
        self.tracked[row * self.columns + column]
    }

    /// Every cell: centre x, centre y, tracked.
    pub fn cells(&self) -> impl Iterator<Item = (f64, f64, bool)> + '_ {
        self.tracked.iter().enumerate().map(|(i, &t)| {
            let (x, y) = Self::centre(
                self.half_x,
                self.half_y,
                self.cell_m,
                i % self.columns,
                i / self.columns,
            );
            (x, y, t)
        })
    }

    /// Area of the untracked cells (clipped at the platform edge), in m².
    pub fn dead_area_m2(&self) -> f64 {
        let extent = |index: usize, count: usize, half: f64| {
            if index + 1 == count {
                2.0 * half - index as f64 * self.cell_m
            } else {
                self.cell_m
            }
        };
        self.tracked
            .iter()
            .enumerate()
            .filter(|(_, &t)| !t)
            .map(|(i, _)| {
                extent(i % self.columns, self.columns, self.half_x)
                    * extent(i / self.columns, self.rows, self.half_y)
            })
            .sum()
    }

    /// A map of `cameras`' platform in cells of `cell_m` from its text ([`Self::to_ascii`]);
    /// `None` when the text does not fit that grid.
    pub fn from_ascii(cameras: &CameraLayout, cell_m: f64, text: &str) -> Option<VisibilityMap> {
        let mut map = Self::empty(cameras, cell_m);
        let lines: Vec<&str> = text.lines().collect();
        if lines.len() != map.rows || lines.iter().any(|l| l.len() != map.columns) {
            return None;
        }
        for line in lines.iter().rev() {
            for c in line.chars() {
                map.tracked.push(match c {
                    '.' => true,
                    '#' => false,
                    _ => return None,
                });
            }
        }
        Some(map)
    }

    /// The map as text: one line per row, top (y = +half) first; `.` tracked, `#` dead.
    pub fn to_ascii(&self) -> String {
        let mut out = String::with_capacity((self.columns + 1) * self.rows);
        for row in (0..self.rows).rev() {
            for column in 0..self.columns {
                out.push(if self.tracked[row * self.columns + column] {
                    '.'
                } else {
                    '#'
                });
            }
            out.push('\n');
        }
        out
    }
}

/// A map computed once and kept as text in `fixtures/visibility/` (the heading sweep costs
/// ~0.1 s, and every run's route.svg and report shade the dead zones): a first line
/// `# fingerprint HEX` of its inputs ([`map_fingerprint`]), then [`VisibilityMap::to_ascii`].
/// The test `the_stored_maps_are_what_the_model_computes` (tests/visibility.rs) recomputes
/// each and writes `NAME.txt.new` when the model has moved away from it.
struct StoredMap {
    text: &'static str,
}

impl StoredMap {
    /// The fingerprint on its first line.
    fn fingerprint(&self) -> Option<u64> {
        let first = self.text.lines().next()?;
        u64::from_str_radix(first.strip_prefix("# fingerprint ")?, 16).ok()
    }

    /// The cells, after the first line.
    fn cells(&self) -> &'static str {
        self.text.split_once('\n').map_or("", |(_, cells)| cells)
    }
}

/// The stored maps: the built-in cameras, both standard marker layouts at the default marker
/// height, in 10 cm cells (the runs' dead zones) and 5 cm cells (`hil-runner map`).
const STORED_MAPS: [StoredMap; 4] = [
    StoredMap {
        text: include_str!("../../fixtures/visibility/builtin-4-markers-10cm.txt"),
    },
    StoredMap {
        text: include_str!("../../fixtures/visibility/builtin-3-markers-10cm.txt"),
    },
    StoredMap {
        text: include_str!("../../fixtures/visibility/builtin-4-markers-5cm.txt"),
    },
    StoredMap {
        text: include_str!("../../fixtures/visibility/builtin-3-markers-5cm.txt"),
    },
];

/// The inputs of a map, hashed (FNV-1a over their debug text, stable across builds): the
/// cameras, the marker positions and height, the cell size and the headings swept.
pub fn map_fingerprint(
    cameras: &CameraLayout,
    markers: &MarkerLayout,
    marker_height_m: f64,
    cell_m: f64,
) -> u64 {
    let text = format!(
        "{cameras:?}|{:?}|{marker_height_m:?}|{cell_m:?}|{MAP_HEADINGS}",
        markers.positions()
    );
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |hash, byte| {
        (hash ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3)
    })
}
