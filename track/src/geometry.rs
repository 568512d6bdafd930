//! Plane geometry for the track: points, polylines (length, projection,
//! slicing, resampling) and the curve pieces roads and junction connections are
//! built from (straights, circular arcs, corner fillets, cubic Béziers).

use serde::{Deserialize, Serialize};

/// A point on the platform, in metres, in the mocap frame (origin at the
/// platform's centre, x across the 3.8 m side, y along the 4.8 m side).
/// Serialised as `[x, y]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "[f64; 2]", into = "[f64; 2]")]
pub struct Point {
    pub x: f64,
    pub y: f64,
}

impl From<[f64; 2]> for Point {
    fn from([x, y]: [f64; 2]) -> Point {
        Point { x, y }
    }
}

impl From<Point> for [f64; 2] {
    fn from(p: Point) -> [f64; 2] {
        [p.x, p.y]
    }
}

impl Point {
    pub const fn new(x: f64, y: f64) -> Point {
        Point { x, y }
    }

    /// The unit vector at angle `heading` (radians from +x, counter-clockwise).
    pub fn unit(heading: f64) -> Point {
        Point::new(heading.cos(), heading.sin())
    }

    pub fn plus(self, o: Point) -> Point {
        Point::new(self.x + o.x, self.y + o.y)
    }

    pub fn minus(self, o: Point) -> Point {
        Point::new(self.x - o.x, self.y - o.y)
    }

    pub fn scale(self, k: f64) -> Point {
        Point::new(self.x * k, self.y * k)
    }

    pub fn dot(self, o: Point) -> f64 {
        self.x * o.x + self.y * o.y
    }

    /// z component of the cross product: > 0 when `o` is to the left of `self`.
    pub fn cross(self, o: Point) -> f64 {
        self.x * o.y - self.y * o.x
    }

    pub fn norm(self) -> f64 {
        self.x.hypot(self.y)
    }

    pub fn distance(self, o: Point) -> f64 {
        self.minus(o).norm()
    }

    /// This vector turned 90° to the left.
    pub fn left(self) -> Point {
        Point::new(-self.y, self.x)
    }

    /// Rounded to a tenth of a millimetre (what the fixtures store).
    pub fn rounded(self) -> Point {
        let r = |v: f64| {
            let v = (v * 1e4).round() / 1e4;
            if v == 0.0 {
                0.0
            } else {
                v
            }
        };
        Point::new(r(self.x), r(self.y))
    }
}

/// Angle `a` wrapped into (−π, π].
pub use robot_wire::wrap_angle;

/// Total length of a polyline.
pub fn length(points: &[Point]) -> f64 {
    points.windows(2).map(|w| w[0].distance(w[1])).sum()
}

/// Where a point projects onto a polyline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projection {
    /// Arc length from the polyline's start to the foot point.
    pub s: f64,
    /// Distance from the point to the foot point.
    pub distance: f64,
    pub foot: Point,
}

/// The nearest point of a polyline to `p`. `None` for an empty polyline.
pub fn project(points: &[Point], p: Point) -> Option<Projection> {
    let first = *points.first()?;
    let mut best = Projection {
        s: 0.0,
        distance: first.distance(p),
        foot: first,
    };
    let mut s0 = 0.0;
    for w in points.windows(2) {
        let d = w[1].minus(w[0]);
        let len = d.norm();
        if len > 0.0 {
            let t = (p.minus(w[0]).dot(d) / (len * len)).clamp(0.0, 1.0);
            let foot = w[0].plus(d.scale(t));
            let distance = foot.distance(p);
            if distance < best.distance {
                best = Projection {
                    s: s0 + t * len,
                    distance,
                    foot,
                };
            }
        }
        s0 += len;
    }
    Some(best)
}

/// The part of a polyline between arc lengths `from` and `to` (clamped).
pub fn slice(points: &[Point], from: f64, to: f64) -> Vec<Point> {
    let mut out = Vec::new();
    let mut s0 = 0.0;
    for w in points.windows(2) {
        let len = w[0].distance(w[1]);
        let s1 = s0 + len;
        let at = |s: f64| {
            if len > 0.0 {
                w[0].plus(w[1].minus(w[0]).scale((s - s0) / len))
            } else {
                w[0]
            }
        };
        if s1 >= from && s0 <= to {
            if out.is_empty() {
                out.push(at(from.max(s0)));
            }
            out.push(at(to.min(s1)));
        }
        s0 = s1;
    }
    if out.is_empty() {
        if let Some(&p) = points.first() {
            out.push(p);
        }
    }
    out.dedup_by(|a, b| a.distance(*b) < 1e-12);
    out
}

/// Points every `spacing` metres of arc length along a polyline, starting at
/// its first point and ending with its last point.
pub fn resample(points: &[Point], spacing: f64) -> Vec<Point> {
    let Some(&first) = points.first() else {
        return Vec::new();
    };
    let mut out = vec![first];
    let mut next = spacing;
    let mut s0 = 0.0;
    for w in points.windows(2) {
        let len = w[0].distance(w[1]);
        while len > 0.0 && next <= s0 + len {
            out.push(w[0].plus(w[1].minus(w[0]).scale((next - s0) / len)));
            next += spacing;
        }
        s0 += len;
    }
    let last = *points.last().expect("non-empty");
    if out
        .last()
        .is_some_and(|p| p.distance(last) > spacing * 1e-6)
    {
        out.push(last);
    }
    out
}

/// Radius of the circle through three points (infinite when collinear).
pub fn circumradius(a: Point, b: Point, c: Point) -> f64 {
    let twice_area = b.minus(a).cross(c.minus(a)).abs();
    if twice_area < 1e-15 {
        return f64::INFINITY;
    }
    a.distance(b) * b.distance(c) * c.distance(a) / (2.0 * twice_area)
}

/// A position with a heading (radians), the state of a turtle drawing a road.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    pub at: Point,
    pub heading: f64,
}

impl Pose {
    pub const fn new(x: f64, y: f64, heading: f64) -> Pose {
        Pose {
            at: Point::new(x, y),
            heading,
        }
    }

    /// The point `d` metres to the left of this pose.
    pub fn offset(self, d: f64) -> Point {
        self.at.plus(Point::unit(self.heading).left().scale(d))
    }
}

/// One piece of a road's centre line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Piece {
    Straight(f64),
    /// Circular arc of the given centre-line radius turning by `angle`
    /// radians (positive: left, counter-clockwise).
    Arc {
        radius: f64,
        angle: f64,
    },
}

/// Largest chord used when sampling arcs into polylines.
pub const ARC_STEP_M: f64 = 0.02;

/// Samples the curve drawn by `pieces` from `start`, offset `offset` metres to
/// the left of the centre line (an arc's offset radius is `radius ∓ offset`).
/// Returns the polyline and the final pose of the centre line.
pub fn trace(start: Pose, pieces: &[Piece], offset: f64) -> (Vec<Point>, Pose) {
    let mut pose = start;
    let mut out = vec![pose.offset(offset)];
    for piece in pieces {
        match *piece {
            Piece::Straight(len) => {
                pose.at = pose.at.plus(Point::unit(pose.heading).scale(len));
                out.push(pose.offset(offset));
            }
            Piece::Arc { radius, angle } => {
                let side = angle.signum();
                let centre = pose
                    .at
                    .plus(Point::unit(pose.heading).left().scale(side * radius));
                let r = radius - side * offset;
                let steps = ((r * angle.abs()) / ARC_STEP_M).ceil().max(1.0) as usize;
                let a0 = pose.heading - side * std::f64::consts::FRAC_PI_2;
                for i in 1..=steps {
                    let a = a0 + angle * i as f64 / steps as f64;
                    out.push(centre.plus(Point::unit(a).scale(r)));
                }
                pose.heading += angle;
                pose.at = centre.plus(Point::unit(a0 + angle).scale(radius));
            }
        }
    }
    (out, pose)
}

/// Arc of radius `radius` around `centre` from angle `from` to `to`
/// (counter-clockwise when `to > from`), sampled into a polyline.
pub fn arc(centre: Point, radius: f64, from: f64, to: f64) -> Vec<Point> {
    let steps = ((radius * (to - from).abs()) / ARC_STEP_M).ceil().max(1.0) as usize;
    (0..=steps)
        .map(|i| {
            centre.plus(Point::unit(from + (to - from) * i as f64 / steps as f64).scale(radius))
        })
        .collect()
}

/// Cubic Bézier from `a` (leaving along unit `da`) to `b` (arriving along
/// unit `db`), with handles a third of the chord long.
pub fn bezier(a: Point, da: Point, b: Point, db: Point) -> Vec<Point> {
    let k = a.distance(b) / 3.0;
    let p1 = a.plus(da.scale(k));
    let p2 = b.minus(db.scale(k));
    let chord = a.distance(b);
    let steps = (chord / (ARC_STEP_M / 2.0)).ceil().max(2.0) as usize;
    (0..=steps)
        .map(|i| {
            let t = i as f64 / steps as f64;
            let u = 1.0 - t;
            a.scale(u * u * u)
                .plus(p1.scale(3.0 * u * u * t))
                .plus(p2.scale(3.0 * u * t * t))
                .plus(b.scale(t * t * t))
        })
        .collect()
}

/// The path a lane takes through a junction from pose `a` to pose `b`: a
/// straight line when they are aligned, a corner fillet (straight, circular
/// arc, straight) when the two headings meet ahead of `a` and behind `b`, a
/// cubic Bézier otherwise. Tangent-continuous with both lanes.
pub fn connection(a: Pose, b: Pose) -> Vec<Point> {
    let da = Point::unit(a.heading);
    let db = Point::unit(b.heading);
    let ab = b.at.minus(a.at);
    let turn = wrap_angle(b.heading - a.heading);
    if turn.abs() < 1e-6 {
        if da.cross(ab).abs() < 1e-6 {
            return vec![a.at, b.at];
        }
        return bezier(a.at, da, b.at, db);
    }
    // Solve a + s·da = b − t·db.
    let det = da.cross(db);
    let s = ab.cross(db) / det;
    let t = da.cross(ab) / det;
    if s <= 1e-6 || t <= 1e-6 || turn.abs() > 3.0 {
        return bezier(a.at, da, b.at, db);
    }
    let corner = a.at.plus(da.scale(s));
    let tangent = s.min(t);
    let radius = tangent / (turn.abs() / 2.0).tan();
    let start = corner.minus(da.scale(tangent));
    let side = turn.signum();
    let centre = start.plus(da.left().scale(side * radius));
    let a0 = a.heading - side * std::f64::consts::FRAC_PI_2;
    let mut out = vec![a.at];
    out.extend(arc(centre, radius, a0, a0 + turn));
    out.dedup_by(|p, q| p.distance(*q) < 1e-9);
    match out.last_mut() {
        Some(last) if last.distance(b.at) < 1e-9 => *last = b.at,
        _ => out.push(b.at),
    }
    out
}

/// Whether `p` lies inside the polygon (even-odd rule).
pub fn polygon_contains(polygon: &[Point], p: Point) -> bool {
    let mut inside = false;
    let n = polygon.len();
    for i in 0..n {
        let a = polygon[i];
        let b = polygon[(i + n - 1) % n];
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y) {
            inside = !inside;
        }
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn projection_onto_a_corner() {
        let l = [
            Point::new(0.0, 0.0),
            Point::new(1.0, 0.0),
            Point::new(1.0, 1.0),
        ];
        let p = project(&l, Point::new(0.5, 0.2)).unwrap();
        assert!((p.s - 0.5).abs() < 1e-12 && (p.distance - 0.2).abs() < 1e-12);
        let p = project(&l, Point::new(1.3, 0.6)).unwrap();
        assert!((p.s - 1.6).abs() < 1e-12 && (p.distance - 0.3).abs() < 1e-12);
    }

    #[test]
    fn resample_keeps_spacing_and_end() {
        let l = [Point::new(0.0, 0.0), Point::new(0.25, 0.0)];
        let r = resample(&l, 0.1);
        assert_eq!(r.len(), 4);
        assert!((r[2].x - 0.2).abs() < 1e-12 && (r[3].x - 0.25).abs() < 1e-12);
    }

    #[test]
    fn traced_arc_has_offset_radius() {
        let (pts, end) = trace(
            Pose::new(0.0, 0.0, 0.0),
            &[Piece::Arc {
                radius: 0.5,
                angle: FRAC_PI_2,
            }],
            0.1,
        );
        assert!(end.at.distance(Point::new(0.5, 0.5)) < 1e-12);
        for p in &pts {
            assert!((p.distance(Point::new(0.0, 0.5)) - 0.4).abs() < 1e-12);
        }
    }

    #[test]
    fn fillet_turns_with_the_shorter_leg_as_tangent() {
        let pts = connection(Pose::new(0.0, 0.0, 0.0), Pose::new(0.5, 0.2, FRAC_PI_2));
        let r = circumradius(pts[1], pts[pts.len() / 2], pts[pts.len() - 2]);
        assert!((r - 0.2).abs() < 1e-3, "radius {r}");
        assert_eq!(*pts.last().unwrap(), Point::new(0.5, 0.2));
    }

    #[test]
    fn slice_interpolates_ends() {
        let l = [
            Point::new(0.0, 0.0),
            Point::new(1.0, 0.0),
            Point::new(1.0, 1.0),
        ];
        let s = slice(&l, 0.5, 1.5);
        assert_eq!(
            s,
            vec![
                Point::new(0.5, 0.0),
                Point::new(1.0, 0.0),
                Point::new(1.0, 0.5)
            ]
        );
    }
}
