//! `hil-runner compare`'s core: one scenario and seed run on several firmwares and clocks,
//! compared — each run's verdict, cause and figures; per figure the values side by side and
//! whether a series (one firmware on one clock, its repeats together) differs from the
//! reference series beyond the figure's tolerance, the real clock's spread over repeats
//! counting as noise; and the first instant a run's true pose parts from the reference run's,
//! with the trace records of both around it. Pure: summaries and traces in, a
//! [`Comparison`] out.

use serde::{Deserialize, Serialize};

use crate::model::summary::Summary;
use crate::model::target::ClockKind;
use crate::model::trace::TraceStep;
use crate::model::verdict::Verdict;

/// Two runs' true positions this far apart (m) have parted.
pub const PARTING_THRESHOLD_M: f64 = 0.05;
/// The trace records kept around the parting instant: within this long of it (s)…
pub const WINDOW_S: f64 = 0.5;
/// …and at most this many per run, the nearest to it.
pub const WINDOW_RECORDS: usize = 40;

/// One run to compare: where it sits in the comparison and what it left.
pub struct RunToCompare<'a> {
    /// Its run directory's name, `reference-virtual`, `idf-robotat-idf-app-real-2`.
    pub label: String,
    /// Its firmware × clock, `idf-robotat-idf-app-real`: the repeats of one series share it.
    pub series: String,
    /// The firmware target as given (`idf:idf-host/examples/robotat-idf-app`).
    pub firmware: String,
    pub clock: ClockKind,
    /// Its run directory, as the user named it.
    pub dir: String,
    pub summary: &'a Summary,
    pub trace: &'a [TraceStep],
}

/// What `compare.json` holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    pub scenario: String,
    pub seed: u64,
    /// The reference series: the first firmware on the first clock.
    pub reference: String,
    pub runs: Vec<ComparedRun>,
    pub figures: Vec<FigureComparison>,
    /// Every run has the same verdict.
    pub verdicts_agree: bool,
    /// No counted figure ([`FigureComparison::counted`]) differs beyond its tolerance.
    pub figures_agree: bool,
    pub parting_threshold_m: f64,
    /// The earliest (since the first waypoint fed) a run's true position parted from the
    /// reference run's by more than [`PARTING_THRESHOLD_M`]; absent when no run did.
    pub parting: Option<Parting>,
    /// 0 all agree, 1 verdicts disagree or a figure differs, 3 every run's firmware crashed or
    /// hung (nothing was driven to compare).
    pub exit_code: i32,
}

/// One run: its verdict, cause and where it parted from the reference run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ComparedRun {
    pub label: String,
    pub series: String,
    pub firmware: String,
    pub clock: ClockKind,
    pub dir: String,
    pub verdict: Verdict,
    pub verdict_at_s: f64,
    pub cause: String,
    /// Why the firmware stopped, when it crashed or hung.
    pub firmware_failure: Option<String>,
    /// When its true position first parted from the reference run's, in its own run time
    /// (absent: never, or it is the reference run).
    pub parted_at_s: Option<f64>,
}

/// One figure of summary.json across the runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FigureComparison {
    pub name: String,
    pub unit: String,
    /// The tolerance before noise: `abs + rel × |the reference series' largest value|`.
    pub abs: f64,
    pub rel: f64,
    /// Each run's value, in the order of `runs` (absent: the run has no such figure).
    pub values: Vec<Option<f64>>,
    /// Each series' spread and whether it differs from the reference series.
    pub series: Vec<SeriesSpread>,
    /// Some series differs from the reference series.
    pub differs: bool,
    /// Whether a difference here decides the exit code: not for the figures the rig measures
    /// by the arrival of the firmware's telemetry ([`Figure::by_arrival`]) once a series runs
    /// on the real clock, where the host's scheduling and the link move every arrival.
    pub counted: bool,
}

/// One series' values of one figure: their range over its repeats (one value: min = max).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeriesSpread {
    pub series: String,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// How far its range lies from the reference series' (0 when they overlap).
    pub gap: Option<f64>,
    /// The figure's `abs + rel × |the reference series' largest value|`, widened by the
    /// spread (max − min) of this series and of the reference series: their repeats' noise.
    pub tolerance: f64,
    /// The gap is beyond the tolerance, or the figure is present in one series and not the
    /// other.
    pub differs: bool,
}

/// The first instant two runs' true positions part.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Parting {
    /// The run that parted from the reference run.
    pub run: String,
    pub reference_run: String,
    /// The instant in the run's own time, in the reference run's, and since the first
    /// waypoint fed (the same in both: the runs are compared at equal times since then).
    pub t_s: f64,
    pub reference_t_s: f64,
    pub since_start_s: f64,
    pub distance_m: f64,
    /// True poses `[x, y, θ]` then: the run's, and the reference run's at the same instant
    /// (interpolated between its samples).
    pub pose: [f64; 3],
    pub reference_pose: [f64; 3],
    /// Each run's trace records (trace.jsonl's steps with something in them besides the
    /// pose: mocap replies and odometry it saw, wheel commands it sent, telemetry, events)
    /// within [`WINDOW_S`] of the instant.
    pub records: Vec<TraceStep>,
    pub reference_records: Vec<TraceStep>,
}

/// One figure: its name, unit, tolerance and how to read it from a summary.
struct Figure {
    name: &'static str,
    unit: &'static str,
    abs: f64,
    rel: f64,
    read: fn(&Summary) -> Option<f64>,
    /// Measured by pairing each telemetry datagram with the true pose when it arrives (the
    /// estimate's error and lag): on the real clock that instant carries host scheduling and
    /// link jitter — the same app's estimate error max spread 0.013–0.35 m over twelve real
    /// runs against 0.034 m on the virtual clock — so a difference is shown, not counted.
    by_arrival: bool,
}

/// The figures compared, with their tolerances (the README's table).
const FIGURES: &[Figure] = &[
    Figure {
        name: "cross_track_max_m",
        unit: "m",
        abs: 0.01,
        rel: 0.10,
        read: |s| Some(s.cross_track_error_m.max),
        by_arrival: false,
    },
    Figure {
        name: "cross_track_mean_m",
        unit: "m",
        abs: 0.005,
        rel: 0.10,
        read: |s| Some(s.cross_track_error_m.mean),
        by_arrival: false,
    },
    Figure {
        name: "cross_track_p95_m",
        unit: "m",
        abs: 0.01,
        rel: 0.10,
        read: |s| Some(s.cross_track_error_m.p95),
        by_arrival: false,
    },
    Figure {
        name: "lane_departures",
        unit: "",
        abs: 1.0,
        rel: 0.0,
        read: |s| Some(s.lane_departures as f64),
        by_arrival: false,
    },
    Figure {
        name: "completion_s",
        unit: "s",
        abs: 0.5,
        rel: 0.05,
        read: |s| s.completed.then_some(s.duration_s),
        by_arrival: false,
    },
    Figure {
        name: "achieved_speed_m_s",
        unit: "m/s",
        abs: 0.02,
        rel: 0.05,
        read: |s| s.achieved_speed_m_s,
        by_arrival: false,
    },
    Figure {
        name: "estimate_error_max_m",
        unit: "m",
        abs: 0.01,
        rel: 0.20,
        read: |s| s.estimate_error_m.map(|e| e.max),
        by_arrival: true,
    },
    Figure {
        name: "estimate_error_mean_m",
        unit: "m",
        abs: 0.005,
        rel: 0.20,
        read: |s| s.estimate_error_m.map(|e| e.mean),
        by_arrival: true,
    },
    Figure {
        name: "estimate_lag_s",
        unit: "s",
        abs: 0.02,
        rel: 0.20,
        read: |s| s.estimate_lag_s,
        by_arrival: true,
    },
];

/// Compares `runs`; the first is the reference run and its series the reference series.
/// `None` for no runs.
pub fn compare(runs: &[RunToCompare]) -> Option<Comparison> {
    let reference = runs.first()?;
    let series = series_order(runs);
    let real = runs.iter().any(|r| r.clock == ClockKind::Real);
    let figures: Vec<FigureComparison> = FIGURES
        .iter()
        .map(|f| compare_figure(f, runs, &series, !(real && f.by_arrival)))
        .collect();
    let partings: Vec<Option<Parting>> = runs
        .iter()
        .skip(1)
        .map(|run| parting(reference, run))
        .collect();
    let compared = runs
        .iter()
        .enumerate()
        .map(|(i, run)| ComparedRun {
            label: run.label.clone(),
            series: run.series.clone(),
            firmware: run.firmware.clone(),
            clock: run.clock,
            dir: run.dir.clone(),
            verdict: run.summary.verdict,
            verdict_at_s: run.summary.verdict_at_s,
            cause: run.summary.cause.clone(),
            firmware_failure: run.summary.firmware_failure.clone(),
            parted_at_s: i
                .checked_sub(1)
                .and_then(|k| partings[k].as_ref())
                .map(|p| p.t_s),
        })
        .collect();
    let verdicts_agree = runs
        .iter()
        .all(|r| r.summary.verdict == reference.summary.verdict);
    let figures_agree = figures.iter().all(|f| !f.counted || !f.differs);
    let all_failed = runs
        .iter()
        .all(|r| crate::model::record::exit_code(r.summary) == 3);
    let exit_code = match () {
        _ if all_failed => 3,
        _ if !verdicts_agree || !figures_agree => 1,
        _ => 0,
    };
    Some(Comparison {
        scenario: reference.summary.scenario.clone(),
        seed: reference.summary.seed,
        reference: reference.series.clone(),
        runs: compared,
        figures,
        verdicts_agree,
        figures_agree,
        parting_threshold_m: PARTING_THRESHOLD_M,
        parting: partings
            .into_iter()
            .flatten()
            .min_by(|a, b| a.since_start_s.total_cmp(&b.since_start_s)),
        exit_code,
    })
}

/// The series in the order their first run comes.
fn series_order(runs: &[RunToCompare]) -> Vec<String> {
    let mut order: Vec<String> = Vec::new();
    for run in runs {
        if !order.contains(&run.series) {
            order.push(run.series.clone());
        }
    }
    order
}

/// One figure across the runs, each series against the reference (the first).
fn compare_figure(
    f: &Figure,
    runs: &[RunToCompare],
    series: &[String],
    counted: bool,
) -> FigureComparison {
    let values: Vec<Option<f64>> = runs.iter().map(|r| (f.read)(r.summary)).collect();
    let of = |name: &String| -> Vec<Option<f64>> {
        runs.iter()
            .zip(&values)
            .filter(|(r, _)| &r.series == name)
            .map(|(_, v)| *v)
            .collect()
    };
    let reference = of(&series[0]);
    let reference_range = range(&reference);
    let scale = reference_range.map_or(0.0, |(lo, hi)| lo.abs().max(hi.abs()));
    let width = |r: Option<(f64, f64)>| r.map_or(0.0, |(lo, hi)| hi - lo);
    let spreads: Vec<SeriesSpread> = series
        .iter()
        .map(|name| {
            let these = of(name);
            let own = range(&these);
            // the repeats' spread is noise: it widens the tolerance
            let tolerance = f.abs + f.rel * scale + width(own) + width(reference_range);
            let present =
                |v: &[Option<f64>]| (v.iter().all(Option::is_some), v.iter().any(Option::is_some));
            let (gap, differs) = match (own, reference_range) {
                (Some((lo, hi)), Some((rlo, rhi))) => {
                    let gap = (lo - rhi).max(rlo - hi).max(0.0);
                    (
                        Some(gap),
                        gap > tolerance || present(&these) != present(&reference),
                    )
                }
                (None, None) => (None, false),
                _ => (None, true),
            };
            SeriesSpread {
                series: name.clone(),
                min: own.map(|r| r.0),
                max: own.map(|r| r.1),
                gap,
                tolerance,
                differs,
            }
        })
        .collect();
    FigureComparison {
        name: f.name.into(),
        unit: f.unit.into(),
        abs: f.abs,
        rel: f.rel,
        values,
        differs: spreads.iter().any(|s| s.differs),
        series: spreads,
        counted,
    }
}

/// The smallest and largest of the values present.
fn range(values: &[Option<f64>]) -> Option<(f64, f64)> {
    values.iter().flatten().fold(None, |r, &v| match r {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

/// The first step of `run` (inside the reference run's time span) whose true position is
/// more than [`PARTING_THRESHOLD_M`] from the reference run's at the same time since the
/// first waypoint fed (a firmware that connects later starts the route later); none when
/// either run was fed no waypoint.
fn parting(reference: &RunToCompare, run: &RunToCompare) -> Option<Parting> {
    let (first, last) = (reference.trace.first()?.t, reference.trace.last()?.t);
    let (start, reference_start) = (route_start(run.trace)?, route_start(reference.trace)?);
    run.trace.iter().find_map(|s| {
        let since_start = s.t - start;
        let reference_t = reference_start + since_start;
        if reference_t < first || reference_t > last {
            return None;
        }
        let at = pose_at(reference.trace, reference_t);
        let distance = (s.pose[0] - at[0]).hypot(s.pose[1] - at[1]);
        (distance > PARTING_THRESHOLD_M).then(|| Parting {
            run: run.label.clone(),
            reference_run: reference.label.clone(),
            t_s: s.t,
            reference_t_s: reference_t,
            since_start_s: since_start,
            distance_m: distance,
            pose: s.pose,
            reference_pose: at,
            records: records_around(run.trace, s.t),
            reference_records: records_around(reference.trace, reference_t),
        })
    })
}

/// When a run's route began: its first waypoint fed (none: the firmware never took the
/// route — it crashed or hung first —, and its poses say nothing of how it drove).
fn route_start(trace: &[TraceStep]) -> Option<f64> {
    trace.iter().find(|s| s.waypoint.is_some()).map(|s| s.t)
}

/// The true pose at `t` of a trace that spans it: positions interpolated between the steps
/// either side, the heading the earlier step's.
fn pose_at(trace: &[TraceStep], t: f64) -> [f64; 3] {
    let after = trace.partition_point(|s| s.t < t).min(trace.len() - 1);
    let b = &trace[after];
    let a = &trace[after.saturating_sub(1)];
    if b.t <= a.t || b.t <= t {
        return b.pose;
    }
    let k = (t - a.t) / (b.t - a.t);
    [
        a.pose[0] + k * (b.pose[0] - a.pose[0]),
        a.pose[1] + k * (b.pose[1] - a.pose[1]),
        a.pose[2],
    ]
}

/// The steps with something in them besides the pose within [`WINDOW_S`] of `t`: at most
/// [`WINDOW_RECORDS`], the nearest to `t`, in time order.
fn records_around(trace: &[TraceStep], t: f64) -> Vec<TraceStep> {
    let mut near: Vec<&TraceStep> = trace
        .iter()
        .filter(|s| !s.is_idle() && (s.t - t).abs() <= WINDOW_S)
        .collect();
    if near.len() > WINDOW_RECORDS {
        near.sort_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()));
        near.truncate(WINDOW_RECORDS);
        near.sort_by(|a, b| a.t.total_cmp(&b.t));
    }
    near.into_iter().cloned().collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::summary::MaxMean;

    fn summary(verdict: Verdict, max: f64, mean: f64) -> Summary {
        let mut s: Summary = serde_json::from_str(
            r#"{"scenario":"route1","firmware":"reference","clock":"virtual","seed":1,
            "duration_s":20.0,"wall_s":0.1,"waypoints_sent":60,"completed":true,
            "cross_track_error_m":{"max":0.0,"mean":0.0,"p95":0.0},"lane_departures":0,
            "verdict":"passed","verdict_at_s":20.0,"cause":"all held",
            "mocap":{"requests":0,"replies":0,"dropped":0,"untracked":0},
            "serial":{"commands":0,"reports":0,"decode_errors":0},"assertions":[]}"#,
        )
        .expect("a summary");
        s.verdict = verdict;
        s.cross_track_error_m.max = max;
        s.cross_track_error_m.mean = mean;
        s.cross_track_error_m.p95 = max;
        s.estimate_error_m = Some(MaxMean {
            max: 0.02,
            mean: 0.01,
        });
        s
    }

    /// A straight run along x at 0.5 m/s, sampled every 20 ms for 2 s, bent off by `bend` m/s
    /// in y from `from` s on; the first waypoint at 0 s, one wheel command every 0.1 s.
    fn straight(from: f64, bend: f64) -> Vec<TraceStep> {
        (0..=100)
            .map(|i| {
                let t = i as f64 * 0.02;
                let y = if t > from { (t - from) * bend } else { 0.0 };
                TraceStep {
                    t,
                    pose: [0.5 * t, y, 0.0],
                    wheel: (i % 5 == 0).then_some([100.0, 100.0]),
                    waypoint: (i == 0).then_some([0.0, 0.0]),
                    ..TraceStep::default()
                }
            })
            .collect()
    }

    fn run<'a>(
        label: &str,
        series: &str,
        clock: ClockKind,
        summary: &'a Summary,
        trace: &'a [TraceStep],
    ) -> RunToCompare<'a> {
        RunToCompare {
            label: label.into(),
            series: series.into(),
            firmware: "reference".into(),
            clock,
            dir: format!("runs/{label}"),
            summary,
            trace,
        }
    }

    fn figure<'a>(c: &'a Comparison, name: &str) -> &'a FigureComparison {
        c.figures.iter().find(|f| f.name == name).expect(name)
    }

    #[test]
    fn equal_runs_agree_and_never_part() {
        let s = summary(Verdict::Passed, 0.04, 0.02);
        let trace = straight(10.0, 0.0);
        let runs = [
            run("a-virtual", "a-virtual", ClockKind::Virtual, &s, &trace),
            run("b-virtual", "b-virtual", ClockKind::Virtual, &s, &trace),
        ];
        let c = compare(&runs).expect("two runs");
        assert!(c.verdicts_agree && c.figures_agree, "{c:#?}");
        assert_eq!(c.exit_code, 0);
        assert_eq!(c.parting, None);
        assert_eq!(c.reference, "a-virtual");
        assert_eq!(c.figures.len(), FIGURES.len());
        let max = figure(&c, "cross_track_max_m");
        assert_eq!(max.values, vec![Some(0.04), Some(0.04)]);
        assert!(max.series.iter().all(|s| s.gap == Some(0.0) && !s.differs));
    }

    #[test]
    fn a_figure_beyond_its_tolerance_differs_and_one_within_does_not() {
        let a = summary(Verdict::Passed, 0.100, 0.020);
        // max: tolerance 0.01 + 10 % of 0.100 = 0.020; 0.119 is within, mean 0.040 is not
        // (0.005 + 0.002)
        let b = summary(Verdict::Passed, 0.119, 0.040);
        let trace = straight(10.0, 0.0);
        let runs = [
            run("a", "a", ClockKind::Virtual, &a, &trace),
            run("b", "b", ClockKind::Virtual, &b, &trace),
        ];
        let c = compare(&runs).unwrap();
        let max = figure(&c, "cross_track_max_m");
        assert!(!max.differs, "{max:#?}");
        assert!((max.series[1].tolerance - 0.020).abs() < 1e-12);
        let mean = figure(&c, "cross_track_mean_m");
        assert!(mean.differs && mean.series[1].differs && !mean.series[0].differs);
        assert!(c.verdicts_agree && !c.figures_agree);
        assert_eq!(c.exit_code, 1);
    }

    #[test]
    fn estimate_figures_differ_but_decide_nothing_once_a_run_is_on_the_real_clock() {
        let a = summary(Verdict::Passed, 0.100, 0.020);
        let mut b = a.clone();
        b.estimate_error_m = Some(crate::model::summary::MaxMean {
            max: 0.15,
            mean: 0.012,
        });
        let trace = straight(10.0, 0.0);
        for (clock, counted) in [(ClockKind::Virtual, true), (ClockKind::Real, false)] {
            let runs = [
                run("a", "a", ClockKind::Virtual, &a, &trace),
                run("b", "b", clock, &b, &trace),
            ];
            let c = compare(&runs).unwrap();
            let est = figure(&c, "estimate_error_max_m");
            assert!(est.differs, "{est:#?}");
            assert_eq!(est.counted, counted, "{clock:?}");
            assert!(figure(&c, "cross_track_max_m").counted);
            assert_eq!(c.figures_agree, !counted, "{clock:?}");
            assert_eq!(c.exit_code, if counted { 1 } else { 0 }, "{clock:?}");
        }
    }

    #[test]
    fn the_real_clocks_spread_over_repeats_counts_as_noise() {
        let virtual_run = summary(Verdict::Passed, 0.100, 0.020);
        // alone, 0.140 is 0.040 beyond 0.100 (tolerance 0.020); with its repeat at 0.110 the
        // real series' range 0.110..0.140 overlaps the reference's within it
        let (r1, r2) = (
            summary(Verdict::Passed, 0.140, 0.020),
            summary(Verdict::Passed, 0.110, 0.020),
        );
        let trace = straight(10.0, 0.0);
        let alone = [
            run("v", "x-virtual", ClockKind::Virtual, &virtual_run, &trace),
            run("r-1", "x-real", ClockKind::Real, &r1, &trace),
        ];
        assert!(figure(&compare(&alone).unwrap(), "cross_track_max_m").differs);
        let repeated = [
            run("v", "x-virtual", ClockKind::Virtual, &virtual_run, &trace),
            run("r-1", "x-real", ClockKind::Real, &r1, &trace),
            run("r-2", "x-real", ClockKind::Real, &r2, &trace),
        ];
        let c = compare(&repeated).unwrap();
        let max = figure(&c, "cross_track_max_m");
        assert!(!max.differs, "{max:#?}");
        assert_eq!(max.series.len(), 2, "one spread per series");
        assert_eq!(
            (max.series[1].min, max.series[1].max),
            (Some(0.110), Some(0.140))
        );
        assert!((max.series[1].gap.unwrap() - 0.010).abs() < 1e-12);
        // 0.130..0.160 lies 0.030 beyond 0.100: more than the tolerance's 0.020, less once
        // the spread of 0.030 widens it; a tight 0.140..0.150 does not widen it enough
        let (wide1, wide2) = (
            summary(Verdict::Passed, 0.160, 0.020),
            summary(Verdict::Passed, 0.130, 0.020),
        );
        let (tight1, tight2) = (
            summary(Verdict::Passed, 0.150, 0.020),
            summary(Verdict::Passed, 0.140, 0.020),
        );
        for ((a, b), differs) in [((&wide1, &wide2), false), ((&tight1, &tight2), true)] {
            let runs = [
                run("v", "x-virtual", ClockKind::Virtual, &virtual_run, &trace),
                run("r-1", "x-real", ClockKind::Real, a, &trace),
                run("r-2", "x-real", ClockKind::Real, b, &trace),
            ];
            let c = compare(&runs).unwrap();
            let max = figure(&c, "cross_track_max_m");
            assert_eq!(max.differs, differs, "{max:#?}");
            let widened = 0.020 + (a.cross_track_error_m.max - b.cross_track_error_m.max);
            assert!((max.series[1].tolerance - widened).abs() < 1e-12);
        }
    }

    #[test]
    fn disagreeing_verdicts_exit_1_and_a_figure_present_in_one_series_only_differs() {
        let a = summary(Verdict::Passed, 0.04, 0.02);
        let mut b = summary(Verdict::Lost, 0.04, 0.02);
        b.estimate_error_m = None;
        let trace = straight(10.0, 0.0);
        let runs = [
            run("a", "a", ClockKind::Virtual, &a, &trace),
            run("b", "b", ClockKind::Virtual, &b, &trace),
        ];
        let c = compare(&runs).unwrap();
        assert!(!c.verdicts_agree);
        assert_eq!(c.exit_code, 1);
        let est = figure(&c, "estimate_error_max_m");
        assert_eq!(est.values, vec![Some(0.02), None]);
        assert!(est.differs && est.series[1].gap.is_none());
    }

    #[test]
    fn every_firmware_crashed_is_exit_3() {
        let mut a = summary(Verdict::Crashed, 0.0, 0.0);
        a.firmware_failure = Some("killed by signal 11".into());
        let trace = straight(10.0, 0.0);
        let runs = [
            run("a", "a", ClockKind::Virtual, &a, &trace),
            run("b", "b", ClockKind::Virtual, &a, &trace),
        ];
        let c = compare(&runs).unwrap();
        assert_eq!(c.exit_code, 3);
        assert_eq!(
            c.runs[1].firmware_failure.as_deref(),
            Some("killed by signal 11")
        );
        assert_eq!(compare(&[]), None);
    }

    #[test]
    fn the_parting_is_the_first_step_beyond_the_threshold_with_the_records_around_it() {
        let s = summary(Verdict::Passed, 0.04, 0.02);
        let reference = straight(10.0, 0.0);
        // bends off at 1 s at 0.2 m/s: 0.05 m is passed after 0.25 s, the first sample beyond
        // it at 1.26 s (0.052 m)
        let bent = straight(1.0, 0.2);
        let late = straight(1.5, 0.2);
        let runs = [
            run("ref", "ref", ClockKind::Virtual, &s, &reference),
            run("late", "late", ClockKind::Virtual, &s, &late),
            run("bent", "bent", ClockKind::Virtual, &s, &bent),
        ];
        let c = compare(&runs).unwrap();
        let p = c.parting.expect("the bent run parts");
        assert_eq!(p.run, "bent", "the earliest parting of all runs");
        assert_eq!(p.reference_run, "ref");
        assert!((p.t_s - 1.26).abs() < 1e-9, "{}", p.t_s);
        assert!(p.distance_m > PARTING_THRESHOLD_M && p.distance_m < 0.055);
        assert_eq!(c.runs[0].parted_at_s, None);
        assert!((c.runs[1].parted_at_s.unwrap() - 1.76).abs() < 1e-9);
        assert!((c.runs[2].parted_at_s.unwrap() - 1.26).abs() < 1e-9);
        // wheel commands every 0.1 s: 0.76..1.76 s holds 0.8, 0.9, … 1.7
        assert_eq!(p.records.len(), 10);
        assert!(p.records.iter().all(|r| r.wheel.is_some()));
        assert!(p.records.windows(2).all(|w| w[0].t < w[1].t));
        assert_eq!(p.reference_records.len(), 10);
    }

    #[test]
    fn runs_are_aligned_on_their_first_waypoint() {
        let s = summary(Verdict::Passed, 0.04, 0.02);
        let reference = straight(10.0, 0.0);
        // the same path started 2 s later: parked at the start until then
        let mut late = vec![TraceStep {
            t: 0.0,
            ..TraceStep::default()
        }];
        late.extend(straight(10.0, 0.0).into_iter().map(|mut step| {
            step.t += 2.0;
            step
        }));
        let runs = [
            run("ref", "ref", ClockKind::Virtual, &s, &reference),
            run("late", "late", ClockKind::Virtual, &s, &late),
        ];
        assert_eq!(compare(&runs).unwrap().parting, None);
        // without the alignment it would part at once: bend the late run off at 3 s (1 s
        // after its start) and the parting is at 1.26 s since the start in both runs' terms
        let mut bent = late.clone();
        for step in bent.iter_mut().filter(|step| step.t > 3.0) {
            step.pose[1] = (step.t - 3.0) * 0.2;
        }
        let runs = [
            run("ref", "ref", ClockKind::Virtual, &s, &reference),
            run("bent", "bent", ClockKind::Virtual, &s, &bent),
        ];
        let p = compare(&runs).unwrap().parting.expect("parts");
        assert!((p.since_start_s - 1.26).abs() < 1e-9, "{p:?}");
        assert!((p.t_s - 3.26).abs() < 1e-9 && (p.reference_t_s - 1.26).abs() < 1e-9);
    }

    #[test]
    fn a_run_fed_no_waypoint_never_parts() {
        let s = summary(Verdict::Passed, 0.04, 0.02);
        let reference = straight(10.0, 0.0);
        // a firmware that died at once: one step, the pose not yet placed
        let died = [TraceStep {
            t: 0.013,
            pose: [2.0, 2.0, 0.0],
            events: vec!["firmware: process ended".into()],
            ..TraceStep::default()
        }];
        let runs = [
            run("ref", "ref", ClockKind::Virtual, &s, &reference),
            run("died", "died", ClockKind::Real, &s, &died),
        ];
        let c = compare(&runs).unwrap();
        assert_eq!((c.parting, c.runs[1].parted_at_s), (None, None));
    }

    #[test]
    fn the_reference_pose_is_interpolated_between_its_samples() {
        let trace = straight(10.0, 0.0);
        let at = pose_at(&trace, 0.03);
        assert!((at[0] - 0.015).abs() < 1e-12, "{at:?}");
        assert_eq!(pose_at(&trace, 0.0), [0.0, 0.0, 0.0]);
        assert_eq!(pose_at(&trace, 5.0), trace[100].pose);
    }

    #[test]
    fn records_around_keep_the_nearest_within_the_cap() {
        let trace: Vec<TraceStep> = (0..200)
            .map(|i| TraceStep {
                t: i as f64 * 0.001,
                odometry: Some(format!("{i}")),
                ..TraceStep::default()
            })
            .collect();
        let kept = records_around(&trace, 0.1);
        assert_eq!(kept.len(), WINDOW_RECORDS);
        assert!(kept.iter().all(|s| (s.t - 0.1).abs() <= 0.0205), "{kept:?}");
        assert!(kept.windows(2).all(|w| w[0].t < w[1].t));
    }
}
