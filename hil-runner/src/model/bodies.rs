//! Robots as bodies on one platform: discs of the 3pi+'s footprint that never
//! interpenetrate. At each step of the world the [`Bodies`] look at every pair: two discs
//! that overlap are pushed apart along the line of their centres, half each (the wheels
//! slip against the contact: the encoders go on counting what the motors turn, the body
//! stays put), and the contact is an event with time, place and both names. The world's own
//! figures — the smallest separation (where and when), near misses and collisions — are
//! kept here; they belong to the world, not to a robot.

use serde::{Deserialize, Serialize};

/// Two bodies that touched: when, where (the contact point), who.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactEvent {
    pub t: f64,
    pub x: f64,
    pub y: f64,
    /// The two robots' names.
    pub robots: [String; 2],
}

impl ContactEvent {
    /// The contact as an event of robot `name`'s trace (naming the other robot), if it is one
    /// of the two.
    pub fn event_for(&self, name: &str) -> Option<String> {
        let other = match &self.robots {
            [me, other] | [other, me] if me == name => other,
            _ => return None,
        };
        Some(format!(
            "world: contact with {other} at ({:.3}, {:.3})",
            self.x, self.y
        ))
    }
}

/// The smallest gap between two robots' bodies over a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Separation {
    /// Gap between the bodies (m): centre distance less the diameter; 0 in contact.
    pub gap_m: f64,
    pub t: f64,
    /// Midpoint between the two centres.
    pub x: f64,
    pub y: f64,
    pub robots: [String; 2],
}

/// The world's figures of a run with several robots.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WorldFigures {
    /// The closest two robots came; none with a single robot.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_separation: Option<Separation>,
    /// Approaches closer than `world.near_miss_m` that did not touch.
    pub near_misses: u64,
    /// Contacts: a pair that starts touching counts once until it is apart again.
    pub collisions: u64,
    pub contacts: Vec<ContactEvent>,
}

/// What a pair of robots is doing now.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
enum PairState {
    #[default]
    Apart,
    /// Within the near-miss distance, not touching.
    Near,
    /// Touching (this approach already counted as a collision).
    Touching,
}

/// The bodies of the robots of one world.
pub struct Bodies {
    names: Vec<String>,
    diameter_m: f64,
    near_miss_m: f64,
    pairs: Vec<PairState>,
    /// A near approach becomes a near miss once the pair is apart again without touching.
    near_touched: Vec<bool>,
    figures: WorldFigures,
}

/// Two bodies in contact are apart again once their gap exceeds this (m): bumping along
/// behind another robot is one collision, not one per bump.
const CONTACT_RELEASE_M: f64 = 0.01;
/// Passes of pushing overlapping pairs apart per step.
const RELAXATION_PASSES: usize = 16;
/// An overlap this small (m) is contact, not overlap: pushing stops there.
const OVERLAP_TOLERANCE_M: f64 = 1e-9;

/// The pairs (i < j) of `n` bodies, in a fixed order.
fn pairs(n: usize) -> impl Iterator<Item = (usize, usize)> {
    (0..n).flat_map(move |i| (i + 1..n).map(move |j| (i, j)))
}

/// How far apart (gap, m) the world steps bodies at most [`Bodies::CLOSE_STEP`] apart in time.
const CLOSE_GAP_M: f64 = 0.05;

impl Bodies {
    /// The world steps at least this often while two bodies are within [`CLOSE_GAP_M`], so
    /// a contact is found before the bodies overlap by more than a few millimetres.
    pub const CLOSE_STEP: std::time::Duration = std::time::Duration::from_millis(5);

    pub fn new(names: Vec<String>, diameter_m: f64, near_miss_m: f64) -> Bodies {
        let n = names.len();
        let pairs = n * n.saturating_sub(1) / 2;
        Bodies {
            names,
            diameter_m,
            near_miss_m,
            pairs: vec![PairState::Apart; pairs],
            near_touched: vec![false; pairs],
            figures: WorldFigures::default(),
        }
    }

    /// At `t`, with the bodies' centres `positions` (one per robot, in order): pushes apart
    /// those that overlap and returns how far each centre moved, plus the contacts that began
    /// (to be events). Returns whether two bodies are close (the world should step again
    /// within [`Bodies::CLOSE_STEP`]).
    pub fn step(
        &mut self,
        t: f64,
        positions: &[(f64, f64)],
    ) -> (Vec<(f64, f64)>, Vec<ContactEvent>, bool) {
        let n = positions.len();
        let mut moved = vec![(0.0, 0.0); n];
        let at = |moved: &[(f64, f64)], i: usize| {
            (positions[i].0 + moved[i].0, positions[i].1 + moved[i].1)
        };
        // the gaps before any push: the smallest separation, who is close, who touches
        // (squared distances: one square root for the closest pair only)
        let d = self.diameter_m;
        let mut touched = vec![false; self.pairs.len()];
        let mut close = false;
        let mut closest: Option<(f64, usize, usize)> = None;
        for (pair, (i, j)) in pairs(n).enumerate() {
            let ((xi, yi), (xj, yj)) = (at(&moved, i), at(&moved, j));
            let d2 = (xj - xi).powi(2) + (yj - yi).powi(2);
            if closest.map_or(true, |(c, _, _)| d2 < c) {
                closest = Some((d2, i, j));
            }
            close |= d2 < (d + CLOSE_GAP_M).powi(2);
            touched[pair] = d2 < d * d;
        }
        if let Some((d2, i, j)) = closest {
            let ((xi, yi), (xj, yj)) = (at(&moved, i), at(&moved, j));
            let gap = (d2.sqrt() - d).max(0.0);
            self.separation(t, gap, ((xi + xj) / 2.0, (yi + yj) / 2.0), i, j);
        }
        // push overlapping pairs apart until none overlaps (a chain settles in a few passes)
        for _ in 0..RELAXATION_PASSES {
            let mut pushed = false;
            for (pair, (i, j)) in pairs(n).enumerate() {
                let ((xi, yi), (xj, yj)) = (at(&moved, i), at(&moved, j));
                let (dx, dy) = (xj - xi, yj - yi);
                if dx * dx + dy * dy >= (d - OVERLAP_TOLERANCE_M).powi(2) {
                    continue;
                }
                let distance = dx.hypot(dy);
                // along the centre line (any line when the centres coincide)
                let (ux, uy) = if distance > 1e-12 {
                    (dx / distance, dy / distance)
                } else {
                    (1.0, 0.0)
                };
                let push = (d - distance) / 2.0;
                moved[i].0 -= ux * push;
                moved[i].1 -= uy * push;
                moved[j].0 += ux * push;
                moved[j].1 += uy * push;
                touched[pair] = true;
                pushed = true;
            }
            if !pushed {
                break;
            }
        }
        let mut began = Vec::new();
        for (pair, (i, j)) in pairs(n).enumerate() {
            let ((xi, yi), (xj, yj)) = (at(&moved, i), at(&moved, j));
            let d2 = (xj - xi).powi(2) + (yj - yi).powi(2);
            let within = |gap: f64| d2 < (d + gap).powi(2);
            let state = if touched[pair]
                || (self.pairs[pair] == PairState::Touching && within(CONTACT_RELEASE_M))
            {
                PairState::Touching
            } else if within(self.near_miss_m) {
                PairState::Near
            } else {
                PairState::Apart
            };
            let mid = ((xi + xj) / 2.0, (yi + yj) / 2.0);
            self.pair_changed(pair, state, t, mid, i, j, &mut began);
        }
        (moved, began, close)
    }

    fn separation(&mut self, t: f64, gap: f64, at: (f64, f64), i: usize, j: usize) {
        let smaller = self
            .figures
            .min_separation
            .as_ref()
            .map_or(true, |s| gap < s.gap_m);
        if smaller {
            self.figures.min_separation = Some(Separation {
                gap_m: gap,
                t,
                x: at.0,
                y: at.1,
                robots: [self.names[i].clone(), self.names[j].clone()],
            });
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn pair_changed(
        &mut self,
        pair: usize,
        state: PairState,
        t: f64,
        at: (f64, f64),
        i: usize,
        j: usize,
        began: &mut Vec<ContactEvent>,
    ) {
        let before = self.pairs[pair];
        match state {
            PairState::Touching if before != PairState::Touching => {
                self.figures.collisions += 1;
                self.near_touched[pair] = true;
                let contact = ContactEvent {
                    t,
                    x: at.0,
                    y: at.1,
                    robots: [self.names[i].clone(), self.names[j].clone()],
                };
                self.figures.contacts.push(contact.clone());
                began.push(contact);
            }
            PairState::Apart if before != PairState::Apart => {
                if !self.near_touched[pair] {
                    self.figures.near_misses += 1;
                }
                self.near_touched[pair] = false;
            }
            _ => {}
        }
        self.pairs[pair] = state;
    }

    /// The world's figures so far.
    pub fn figures(&self) -> &WorldFigures {
        &self.figures
    }

    /// The world's figures at the end of a run: a pair still near counts as a near miss.
    pub fn finish(mut self) -> WorldFigures {
        for pair in 0..self.pairs.len() {
            if self.pairs[pair] == PairState::Near && !self.near_touched[pair] {
                self.figures.near_misses += 1;
            }
        }
        self.figures
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bodies(n: usize) -> Bodies {
        Bodies::new((0..n).map(|i| format!("r{i}")).collect(), 0.097, 0.05)
    }

    #[test]
    fn a_contact_is_an_event_of_each_of_its_two_robots_naming_the_other() {
        let c = ContactEvent {
            t: 1.0,
            x: 0.5,
            y: -0.25,
            robots: ["bus".into(), "taxi".into()],
        };
        assert_eq!(
            c.event_for("bus").as_deref(),
            Some("world: contact with taxi at (0.500, -0.250)")
        );
        assert_eq!(
            c.event_for("taxi").as_deref(),
            Some("world: contact with bus at (0.500, -0.250)")
        );
        assert_eq!(c.event_for("moto"), None);
    }

    #[test]
    fn overlapping_bodies_are_pushed_to_touching_distance() {
        let mut b = bodies(2);
        let (moved, began, close) = b.step(1.0, &[(0.0, 0.0), (0.08, 0.0)]);
        let (x0, x1) = (0.0 + moved[0].0, 0.08 + moved[1].0);
        assert!(((x1 - x0) - 0.097).abs() < 1e-12, "{x0} {x1}");
        assert!((moved[0].0 + 0.0085).abs() < 1e-12 && (moved[1].0 - 0.0085).abs() < 1e-12);
        assert_eq!(moved[0].1, 0.0);
        assert!(close);
        assert_eq!(began.len(), 1);
        assert_eq!(began[0].robots, ["r0".to_string(), "r1".to_string()]);
        assert!((began[0].x - 0.04).abs() < 1e-12);
        // still touching, then bumping within the release gap: no new collision
        let (_, began, _) = b.step(1.1, &[(-0.0085, 0.0), (0.0885, 0.0)]);
        assert!(began.is_empty());
        b.step(1.2, &[(0.0, 0.0), (0.105, 0.0)]);
        let (_, began, _) = b.step(1.3, &[(0.0, 0.0), (0.09, 0.0)]);
        assert!(began.is_empty());
        b.step(1.4, &[(0.0, 0.0), (0.2, 0.0)]);
        let (_, began, _) = b.step(1.5, &[(0.0, 0.0), (0.09, 0.0)]);
        assert_eq!(began.len(), 1);
        assert_eq!(b.figures().collisions, 2);
        let s = b.figures().min_separation.clone().unwrap();
        assert_eq!((s.gap_m, s.t), (0.0, 1.0));
    }

    #[test]
    fn bodies_touching_on_a_diagonal_are_pushed_along_it() {
        let mut b = bodies(2);
        // 0.08 m apart along (0.6, 0.8): each pushed 8.5 mm back along that line
        let (moved, began, _) = b.step(0.0, &[(0.0, 0.0), (0.048, 0.064)]);
        let want = [(-0.0051, -0.0068), (0.0051, 0.0068)];
        for (m, w) in moved.iter().zip(want) {
            assert!(
                (m.0 - w.0).abs() < 1e-12 && (m.1 - w.1).abs() < 1e-12,
                "{moved:?}"
            );
        }
        assert_eq!(began.len(), 1);
        assert!((began[0].x - 0.024).abs() < 1e-12 && (began[0].y - 0.032).abs() < 1e-12);
    }

    #[test]
    fn the_smallest_separation_is_the_closest_pair_and_the_first_of_a_tie() {
        let mut b = bodies(3);
        // r0–r2 are 0.1 m apart (a 3 mm gap), r0–r1 0.5 m, r1–r2 0.4 m
        b.step(0.0, &[(0.0, 0.0), (0.3, 0.4), (0.06, 0.08)]);
        let s = b.figures().min_separation.clone().unwrap();
        assert_eq!(s.robots, ["r0".to_string(), "r2".to_string()]);
        assert!((s.gap_m - 0.003).abs() < 1e-12, "{s:?}");
        assert!(
            (s.x - 0.03).abs() < 1e-12 && (s.y - 0.04).abs() < 1e-12,
            "{s:?}"
        );
        // two pairs 0.2 m apart: the first pair in order is the one named
        let mut b = bodies(3);
        b.step(0.0, &[(0.0, 0.0), (0.2, 0.0), (0.4, 0.0)]);
        let s = b.figures().min_separation.clone().unwrap();
        assert_eq!(s.robots, ["r0".to_string(), "r1".to_string()]);
    }

    #[test]
    fn a_near_approach_is_a_near_miss_once_apart_again() {
        let mut b = bodies(2);
        b.step(0.0, &[(0.0, 0.0), (0.5, 0.0)]);
        b.step(0.1, &[(0.0, 0.0), (0.12, 0.0)]);
        b.step(0.2, &[(0.0, 0.0), (0.13, 0.0)]);
        assert_eq!(b.figures().near_misses, 0);
        let (_, _, close) = b.step(0.3, &[(0.0, 0.0), (0.5, 0.0)]);
        assert!(!close);
        assert_eq!(b.figures().near_misses, 1);
        // a near approach that ends in contact is a collision, not a near miss
        b.step(0.4, &[(0.0, 0.0), (0.12, 0.0)]);
        b.step(0.5, &[(0.0, 0.0), (0.09, 0.0)]);
        b.step(0.6, &[(0.0, 0.0), (0.5, 0.0)]);
        let f = b.finish();
        assert_eq!((f.near_misses, f.collisions), (1, 1));
        let s = f.min_separation.unwrap();
        assert!((s.gap_m - 0.0).abs() < 1e-12 && s.t == 0.5);
    }

    #[test]
    fn a_lone_robot_has_no_world_figures() {
        let mut b = bodies(1);
        let (moved, began, close) = b.step(0.0, &[(0.3, 0.2)]);
        assert_eq!(moved, vec![(0.0, 0.0)]);
        assert!(began.is_empty() && !close);
        assert_eq!(b.finish(), WorldFigures::default());
    }

    #[test]
    fn three_in_a_row_end_apart() {
        let mut b = bodies(3);
        let start = [(0.0, 0.0), (0.05, 0.0), (0.1, 0.0)];
        let (moved, began, _) = b.step(0.0, &start);
        assert_eq!(began.len(), 2);
        let x: Vec<f64> = start.iter().zip(&moved).map(|(p, m)| p.0 + m.0).collect();
        for (a, b) in [(0, 1), (1, 2)] {
            assert!(x[b] - x[a] >= 0.097 - 1e-6, "{x:?}");
        }
    }
}
