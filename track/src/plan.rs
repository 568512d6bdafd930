//! Route planning on the lane graph: snap the two end points onto lanes, find
//! the shortest lane sequence with Dijkstra, and sample the driven centre line.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::geometry::{self, Point};
use crate::model::{LaneKind, Track};
use crate::route::Route;

/// Why no route could be planned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("the {which} point ({x:.3}, {y:.3}) is off the track: it lies in no lane and no junction", x = point.x, y = point.y)]
    OffTrack { which: &'static str, point: Point },
    #[error("no route from ({:.3}, {:.3}) to ({:.3}, {:.3}): the target cannot be reached along the lanes' directions", from.x, from.y, to.x, to.y)]
    Unreachable { from: Point, to: Point },
    #[error("route spacing must be a positive number of metres, got {0}")]
    BadSpacing(f64),
}

/// A point snapped onto a lane: the lane and the arc length along it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LanePosition {
    pub lane: usize,
    pub s: f64,
}

/// Dijkstra queue entry, ordered so the heap pops the smallest cost first
/// (ties by lane index, for determinism).
#[derive(PartialEq)]
struct Entry {
    cost: f64,
    lane: usize,
}

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .cost
            .total_cmp(&self.cost)
            .then_with(|| other.lane.cmp(&self.lane))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Track {
    /// The lane a point belongs to: the nearest road lane when the point is
    /// within it, otherwise the nearest lane of any kind (a junction
    /// connection). `None` when the point is off the track.
    pub fn snap(&self, p: Point) -> Option<LanePosition> {
        if self.lane_departure(p) {
            return None;
        }
        let nearest = |kind: Option<LaneKind>| {
            self.lanes
                .iter()
                .enumerate()
                .filter(|(_, l)| match kind {
                    Some(k) => l.kind == k,
                    None => true,
                })
                .filter_map(|(i, l)| geometry::project(&l.centre, p).map(|pr| (i, pr, l.width_m)))
                .min_by(|a, b| a.1.distance.total_cmp(&b.1.distance).then(a.0.cmp(&b.0)))
        };
        let (lane, pr, _) = nearest(Some(LaneKind::Road))
            .filter(|(_, pr, w)| pr.distance <= w / 2.0)
            .or_else(|| nearest(None))?;
        Some(LanePosition { lane, s: pr.s })
    }

    /// The shortest sequence of lanes from `from` to `to` (both included).
    pub fn shortest_lanes(&self, from: LanePosition, to: LanePosition) -> Option<Vec<usize>> {
        if from.lane == to.lane && to.s >= from.s {
            return Some(vec![from.lane]);
        }
        let n = self.lanes.len();
        // Cost to reach the start of each lane.
        let mut cost = vec![f64::INFINITY; n];
        let mut prev: Vec<Option<usize>> = vec![None; n];
        let mut done = vec![false; n];
        let mut heap = BinaryHeap::new();
        let first_rest = self.lanes[from.lane].length() - from.s;
        for &next in &self.lanes[from.lane].next {
            if first_rest < cost[next] {
                cost[next] = first_rest;
                prev[next] = Some(from.lane);
                heap.push(Entry {
                    cost: first_rest,
                    lane: next,
                });
            }
        }
        while let Some(Entry { cost: c, lane }) = heap.pop() {
            if done[lane] {
                continue;
            }
            done[lane] = true;
            if lane == to.lane {
                break;
            }
            let through = c + self.lanes[lane].length();
            for &next in &self.lanes[lane].next {
                if through < cost[next] {
                    cost[next] = through;
                    prev[next] = Some(lane);
                    heap.push(Entry {
                        cost: through,
                        lane: next,
                    });
                }
            }
        }
        if !done[to.lane] {
            return None;
        }
        // Walk back to the first hop (the only predecessor link that names
        // the first lane: a full pass through it always costs more).
        let mut path = vec![to.lane];
        let mut at = to.lane;
        for _ in 0..=n {
            let p = prev[at]?;
            path.push(p);
            if p == from.lane {
                break;
            }
            at = p;
        }
        path.reverse();
        Some(path)
    }

    /// Plans the shortest route from `from` to `to` along the lanes and
    /// samples it every `spacing_m` metres (coordinates rounded to 0.1 mm).
    pub fn plan_route(&self, from: Point, to: Point, spacing_m: f64) -> Result<Route, PlanError> {
        if !(spacing_m.is_finite() && spacing_m > 0.0) {
            return Err(PlanError::BadSpacing(spacing_m));
        }
        let start = self.snap(from).ok_or(PlanError::OffTrack {
            which: "start",
            point: from,
        })?;
        let end = self.snap(to).ok_or(PlanError::OffTrack {
            which: "end",
            point: to,
        })?;
        let lanes = self
            .shortest_lanes(start, end)
            .ok_or(PlanError::Unreachable { from, to })?;
        let mut centre: Vec<Point> = Vec::new();
        let last = lanes.len() - 1;
        for (k, &lane) in lanes.iter().enumerate() {
            let pts = &self.lanes[lane].centre;
            let s0 = if k == 0 { start.s } else { 0.0 };
            let s1 = if k == last { end.s } else { f64::INFINITY };
            let part = geometry::slice(pts, s0, s1);
            let skip = usize::from(
                centre
                    .last()
                    .is_some_and(|q| part.first().is_some_and(|p| p.distance(*q) < 1e-6)),
            );
            centre.extend(part.into_iter().skip(skip));
        }
        let points = geometry::resample(&centre, spacing_m)
            .into_iter()
            .map(Point::rounded)
            .collect();
        Ok(Route { points })
    }
}
