//! What `hil-runner search` draws from: the [`SearchSpace`] (narrowed or widened by a
//! scenario's `[search]` table), the fault kinds and faults, a run's [`Plan`] (drawn from its
//! own ChaCha stream split from the search seed, so plan `i` is the same on every machine), the
//! shrinking candidates of a plan, and how one run ended ([`Outcome`]). A `[[robots]]`
//! scenario's plans (faults per robot, world faults, robots shrunk away) are drawn and shrunk
//! in [`crate::model::fleet_plan`].

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::model::verdict::Verdict;

/// The search space, narrowed or widened by a scenario's `[search]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SearchSpace {
    /// Fault kinds to draw from (default: all of [`FaultKind::ALL`]).
    pub faults: Vec<FaultKind>,
    /// Chance that a drawn plan includes a given kind.
    pub fault_probability: f64,
    /// Largest Robotat latency and jitter (ms).
    pub max_latency_ms: f64,
    /// Largest probability of a fault per reply or per report (drops, splits, delays…).
    pub max_probability: f64,
    /// Largest probability of a fault per serial byte (byte drops, bit flips).
    pub max_byte_probability: f64,
    /// Longest stall window (s).
    pub max_stall_s: f64,
    /// Draw the run seed too.
    pub seeds: bool,
    /// Routes to choose from (built-in numbers; empty: the scenario's own route).
    pub routes: Vec<u8>,
    /// Largest start pose perturbation: position (m) and heading (rad); 0 turns it off.
    pub start_offset_m: f64,
    pub start_heading_rad: f64,
    /// Kinds a `[[robots]]` search draws besides `faults` (default: both, `swap` and
    /// `tracking_loss`); a one-robot search never draws them.
    pub fleet_faults: Vec<FaultKind>,
}

impl Default for SearchSpace {
    fn default() -> Self {
        SearchSpace {
            faults: FaultKind::ALL.to_vec(),
            fault_probability: 0.3,
            max_latency_ms: 200.0,
            max_probability: 0.3,
            max_byte_probability: 0.003,
            max_stall_s: 3.0,
            seeds: true,
            routes: Vec::new(),
            start_offset_m: 0.05,
            start_heading_rad: 0.3,
            fleet_faults: FaultKind::FLEET.to_vec(),
        }
    }
}

/// A kind of fault the search can inject.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    Latency,
    Drops,
    Resets,
    Stall,
    Untracked,
    ByteDrops,
    BitFlips,
    Splits,
    Concatenations,
    Delays,
    Periodic,
    /// The Robotat's marker-set confusion of two near bodies (a world fault; fleets only).
    Swap,
    /// One robot's rigid body untracked for a window (per robot; fleets only).
    TrackingLoss,
}

impl FaultKind {
    pub const ALL: [FaultKind; 11] = [
        FaultKind::Latency,
        FaultKind::Drops,
        FaultKind::Resets,
        FaultKind::Stall,
        FaultKind::Untracked,
        FaultKind::ByteDrops,
        FaultKind::BitFlips,
        FaultKind::Splits,
        FaultKind::Concatenations,
        FaultKind::Delays,
        FaultKind::Periodic,
    ];

    /// The kinds only a `[[robots]]` search draws (the default `fleet_faults`).
    pub const FLEET: [FaultKind; 2] = [FaultKind::Swap, FaultKind::TrackingLoss];

    /// Whether a fleet search draws this kind per robot (its serial line, its 32U4's report
    /// mode, its rigid body's tracking) rather than once for the world (the platform's
    /// Robotat and mocap).
    pub fn per_robot(self) -> bool {
        matches!(
            self,
            FaultKind::ByteDrops
                | FaultKind::BitFlips
                | FaultKind::Splits
                | FaultKind::Concatenations
                | FaultKind::Delays
                | FaultKind::Periodic
                | FaultKind::TrackingLoss
        )
    }
}

/// One fault with its parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Fault {
    Latency {
        latency_ms: f64,
        jitter_ms: f64,
    },
    Drops {
        probability: f64,
    },
    Resets {
        probability: f64,
    },
    Stall {
        start_s: f64,
        length_s: f64,
    },
    Untracked {
        mode: String,
    },
    ByteDrops {
        probability: f64,
    },
    BitFlips {
        probability: f64,
    },
    Splits {
        probability: f64,
        gap_ms: f64,
    },
    Concatenations {
        probability: f64,
    },
    Delays {
        probability: f64,
        delay_ms: f64,
    },
    Periodic {
        period_ms: u64,
    },
    Swap {
        within_m: f64,
        probability: f64,
    },
    /// A window of the robot's own rigid body untracked (its agent is the robot's).
    TrackingLoss {
        start_s: f64,
        length_s: f64,
    },
}

impl Fault {
    pub fn kind(&self) -> FaultKind {
        match self {
            Fault::Latency { .. } => FaultKind::Latency,
            Fault::Drops { .. } => FaultKind::Drops,
            Fault::Resets { .. } => FaultKind::Resets,
            Fault::Stall { .. } => FaultKind::Stall,
            Fault::Untracked { .. } => FaultKind::Untracked,
            Fault::ByteDrops { .. } => FaultKind::ByteDrops,
            Fault::BitFlips { .. } => FaultKind::BitFlips,
            Fault::Splits { .. } => FaultKind::Splits,
            Fault::Concatenations { .. } => FaultKind::Concatenations,
            Fault::Delays { .. } => FaultKind::Delays,
            Fault::Periodic { .. } => FaultKind::Periodic,
            Fault::Swap { .. } => FaultKind::Swap,
            Fault::TrackingLoss { .. } => FaultKind::TrackingLoss,
        }
    }

    /// The scenario keys that set it (a tracking loss: none, it names its robot's agent,
    /// [`crate::model::fleet_plan`] writes it).
    pub fn overrides(&self) -> Vec<String> {
        let r = "faults.robotat";
        let s = "faults.serial";
        match self {
            Fault::Latency {
                latency_ms,
                jitter_ms,
            } => vec![
                format!("{r}.latency_ms={latency_ms}"),
                format!("{r}.jitter_ms={jitter_ms}"),
            ],
            Fault::Drops { probability } => vec![format!("{r}.drop_probability={probability}")],
            Fault::Resets { probability } => vec![format!("{r}.reset_probability={probability}")],
            Fault::Stall { start_s, length_s } => vec![format!(
                "{r}.stalls=[{{ start_s = {start_s}, end_s = {} }}]",
                start_s + length_s
            )],
            Fault::Untracked { mode } => vec![format!("mocap.untracked=\"{mode}\"")],
            Fault::ByteDrops { probability } => {
                vec![format!("{s}.byte_drop_probability={probability}")]
            }
            Fault::BitFlips { probability } => {
                vec![format!("{s}.bit_flip_probability={probability}")]
            }
            Fault::Splits {
                probability,
                gap_ms,
            } => vec![
                format!("{s}.split_probability={probability}"),
                format!("{s}.split_gap_ms={gap_ms}"),
            ],
            Fault::Concatenations { probability } => {
                vec![format!("{s}.concatenate_probability={probability}")]
            }
            Fault::Delays {
                probability,
                delay_ms,
            } => vec![
                format!("{s}.delay_probability={probability}"),
                format!("{s}.delay_ms={delay_ms}"),
            ],
            Fault::Periodic { period_ms } => vec![format!("robot.report=\"periodic:{period_ms}\"")],
            Fault::Swap {
                within_m,
                probability,
            } => vec![
                format!("{r}.swap_within_m={within_m}"),
                format!("{r}.swap_probability={probability}"),
            ],
            Fault::TrackingLoss { .. } => Vec::new(),
        }
    }

    /// Smaller versions of this fault, most reduced first (none when it cannot shrink).
    pub(crate) fn smaller(&self) -> Vec<Fault> {
        let half = |v: f64| (v / 2.0 * 1e5).round() / 1e5;
        match self {
            Fault::Latency {
                latency_ms,
                jitter_ms,
            } => [
                (*jitter_ms > 1.0).then_some(Fault::Latency {
                    latency_ms: *latency_ms,
                    jitter_ms: 0.0,
                }),
                (*latency_ms > 1.0).then(|| Fault::Latency {
                    latency_ms: half(*latency_ms),
                    jitter_ms: *jitter_ms,
                }),
                (*jitter_ms > 1.0).then(|| Fault::Latency {
                    latency_ms: *latency_ms,
                    jitter_ms: half(*jitter_ms),
                }),
            ]
            .into_iter()
            .flatten()
            .collect(),
            Fault::Drops { probability } if *probability > 0.005 => vec![Fault::Drops {
                probability: half(*probability),
            }],
            Fault::Resets { probability } if *probability > 0.005 => vec![Fault::Resets {
                probability: half(*probability),
            }],
            Fault::ByteDrops { probability } if *probability > 0.00005 => vec![Fault::ByteDrops {
                probability: half(*probability),
            }],
            Fault::BitFlips { probability } if *probability > 0.00005 => vec![Fault::BitFlips {
                probability: half(*probability),
            }],
            Fault::Splits {
                probability,
                gap_ms,
            } if *probability > 0.005 => vec![Fault::Splits {
                probability: half(*probability),
                gap_ms: *gap_ms,
            }],
            Fault::Concatenations { probability } if *probability > 0.005 => {
                vec![Fault::Concatenations {
                    probability: half(*probability),
                }]
            }
            Fault::Delays {
                probability,
                delay_ms,
            } => [
                (*probability > 0.005).then(|| Fault::Delays {
                    probability: half(*probability),
                    delay_ms: *delay_ms,
                }),
                (*delay_ms > 1.0).then(|| Fault::Delays {
                    probability: *probability,
                    delay_ms: half(*delay_ms),
                }),
            ]
            .into_iter()
            .flatten()
            .collect(),
            Fault::Stall { start_s, length_s } => [
                (*length_s > 0.1).then(|| Fault::Stall {
                    start_s: *start_s,
                    length_s: half(*length_s),
                }),
                (*length_s > 0.1).then(|| Fault::Stall {
                    start_s: round3(start_s + length_s / 2.0),
                    length_s: half(*length_s),
                }),
            ]
            .into_iter()
            .flatten()
            .collect(),
            Fault::TrackingLoss { start_s, length_s } => [
                (*length_s > 0.1).then(|| Fault::TrackingLoss {
                    start_s: *start_s,
                    length_s: half(*length_s),
                }),
                (*length_s > 0.1).then(|| Fault::TrackingLoss {
                    start_s: round3(start_s + length_s / 2.0),
                    length_s: half(*length_s),
                }),
            ]
            .into_iter()
            .flatten()
            .collect(),
            Fault::Swap {
                within_m,
                probability,
            } => [
                (*probability > 0.005).then(|| Fault::Swap {
                    within_m: *within_m,
                    probability: half(*probability),
                }),
                (*within_m > 0.01).then(|| Fault::Swap {
                    within_m: half(*within_m),
                    probability: *probability,
                }),
            ]
            .into_iter()
            .flatten()
            .collect(),
            _ => Vec::new(),
        }
    }
}

/// `v` rounded to three decimals, as plans and their overrides write numbers.
pub fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

/// One run's plan: what the search changes in the scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// The run seed, when the search draws it.
    pub seed: Option<u64>,
    /// A built-in route instead of the scenario's.
    pub route: Option<u8>,
    /// Only this many of the route's points (shrinking keeps a prefix).
    pub route_points: Option<usize>,
    /// Start pose perturbation (dx, dy, dθ) from the scenario's start.
    pub start_offset: Option<[f64; 3]>,
    /// One robot's plan: the faults of the Robotat and mocap (and of its serial line, its
    /// report mode). A fleet's: the world's faults only, each robot's in `robots`.
    pub faults: Vec<Fault>,
    /// A `[[robots]]` scenario's: each robot's own plan, in the scenario's order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub robots: Vec<crate::model::fleet_plan::RobotPlan>,
    /// A `[[robots]]` scenario's: the robots shrinking removed from it.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub removed: Vec<String>,
}

impl Plan {
    /// Plan `index` of a search seeded with `seed`.
    pub fn draw(space: &SearchSpace, seed: u64, index: u64) -> Plan {
        let mut rng = ChaCha8Rng::seed_from_u64(crate::model::seeds::derive(
            seed,
            &format!("search plan {index}"),
        ));
        let mut faults = Vec::new();
        for kind in &space.faults {
            if rng.random::<f64>() >= space.fault_probability {
                continue;
            }
            faults.push(draw_fault(*kind, space, &mut rng));
        }
        let offset = draw_offset(space, &mut rng);
        Plan {
            seed: space.seeds.then(|| rng.random_range(1..1_000_000)),
            route: (!space.routes.is_empty())
                .then(|| space.routes[rng.random_range(0..space.routes.len())]),
            route_points: None,
            start_offset: offset,
            faults,
            robots: Vec::new(),
            removed: Vec::new(),
        }
    }

    /// The names of its fault kinds, for the log and the reproducer (a fleet's: the world's,
    /// then each robot's).
    pub fn kinds(&self) -> Vec<FaultKind> {
        self.faults
            .iter()
            .chain(self.robots.iter().flat_map(|r| &r.faults))
            .map(Fault::kind)
            .collect()
    }

    /// Simpler plans, in the order shrinking tries them.
    pub fn candidates(&self) -> Vec<Plan> {
        let mut out = Vec::new();
        self.push_without_each_fault(&mut out);
        if self.start_offset.is_some() {
            out.push(Plan {
                start_offset: None,
                ..self.clone()
            });
        }
        self.push_without_seed_and_smaller_faults(&mut out);
        out
    }

    /// The plan without each of its (world) faults in turn, onto `out`.
    pub(crate) fn push_without_each_fault(&self, out: &mut Vec<Plan>) {
        for i in 0..self.faults.len() {
            let mut p = self.clone();
            p.faults.remove(i);
            out.push(p);
        }
    }

    /// The plan without its seed, then with each (world) fault made smaller, onto `out`.
    pub(crate) fn push_without_seed_and_smaller_faults(&self, out: &mut Vec<Plan>) {
        if self.seed.is_some() {
            out.push(Plan {
                seed: None,
                ..self.clone()
            });
        }
        for (i, f) in self.faults.iter().enumerate() {
            for smaller in f.smaller() {
                let mut p = self.clone();
                p.faults[i] = smaller;
                out.push(p);
            }
        }
    }
}

/// One fault of `kind`, its parameters drawn from `rng` within `space`.
pub(crate) fn draw_fault(kind: FaultKind, space: &SearchSpace, rng: &mut ChaCha8Rng) -> Fault {
    let p = |rng: &mut ChaCha8Rng| round3(rng.random_range(0.0..space.max_probability));
    let byte_p = |rng: &mut ChaCha8Rng| {
        (rng.random_range(0.0..space.max_byte_probability) * 1e5).round() / 1e5
    };
    match kind {
        FaultKind::Latency => Fault::Latency {
            latency_ms: round3(rng.random_range(0.0..space.max_latency_ms)),
            jitter_ms: round3(rng.random_range(0.0..space.max_latency_ms)),
        },
        FaultKind::Drops => Fault::Drops {
            probability: p(rng),
        },
        FaultKind::Resets => Fault::Resets {
            probability: round3(p(rng) / 10.0),
        },
        FaultKind::Stall => Fault::Stall {
            start_s: round3(rng.random_range(0.0..15.0)),
            length_s: round3(rng.random_range(0.2..space.max_stall_s.max(0.3))),
        },
        FaultKind::Untracked => Fault::Untracked {
            mode: ["freeze", "zeros", "silent"][rng.random_range(0..3)].into(),
        },
        FaultKind::ByteDrops => Fault::ByteDrops {
            probability: byte_p(rng),
        },
        FaultKind::BitFlips => Fault::BitFlips {
            probability: byte_p(rng),
        },
        FaultKind::Splits => Fault::Splits {
            probability: p(rng),
            gap_ms: round3(rng.random_range(0.0..50.0)),
        },
        FaultKind::Concatenations => Fault::Concatenations {
            probability: p(rng),
        },
        FaultKind::Delays => Fault::Delays {
            probability: p(rng),
            delay_ms: round3(rng.random_range(0.0..100.0)),
        },
        FaultKind::Periodic => Fault::Periodic {
            period_ms: rng.random_range(10..200),
        },
        FaultKind::Swap => Fault::Swap {
            within_m: round3(rng.random_range(0.1..0.5)),
            probability: p(rng),
        },
        FaultKind::TrackingLoss => Fault::TrackingLoss {
            start_s: round3(rng.random_range(0.0..15.0)),
            length_s: round3(rng.random_range(0.2..space.max_stall_s.max(0.3))),
        },
    }
}

/// A start pose perturbation (dx, dy, dθ) drawn within `space`, if it perturbs starts.
pub(crate) fn draw_offset(space: &SearchSpace, rng: &mut ChaCha8Rng) -> Option<[f64; 3]> {
    (space.start_offset_m > 0.0 || space.start_heading_rad > 0.0).then(|| {
        let d = |rng: &mut ChaCha8Rng, max: f64| {
            if max > 0.0 {
                round3(rng.random_range(-max..max))
            } else {
                0.0
            }
        };
        [
            d(rng, space.start_offset_m),
            d(rng, space.start_offset_m),
            d(rng, space.start_heading_rad),
        ]
    })
}

/// How one run ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    pub verdict: Verdict,
    pub cause: String,
    pub verdict_at_s: f64,
    /// A fleet's: the robots whose own verdict is a failure, by name, in the scenario's order
    /// (shrinking keeps a step only when the same robots fail).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub failing: Vec<String>,
}
