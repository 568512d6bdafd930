//! `hil-runner search`: finds the planted fragility of the fragile example app
//! (a JSON read that assumes one whole report per read), shrinks the plan to
//! the fault that matters, and writes a reproducer that fails the same way,
//! byte for byte; the reference firmware survives it on routes 1, 2 and 3
//! (and, with its published Robotat client and no safety stop, does not on
//! route 3); plans and shrinking are deterministic; budgets hold.

use std::time::{Duration, Instant};

use hil_runner::search::{self, FaultKind, Plan, SearchRequest, SearchSpace};
use hil_runner::verdict::Verdict;
use hil_runner::FirmwareTarget;
use rig_tests::{out_dir, root};

fn request(
    firmware: FirmwareTarget,
    out: &str,
    budget: usize,
    overrides: &[&str],
) -> SearchRequest {
    on_route(1, firmware, out, budget, overrides)
}

fn on_route(
    route: u8,
    firmware: FirmwareTarget,
    out: &str,
    budget: usize,
    overrides: &[&str],
) -> SearchRequest {
    SearchRequest {
        scenario_path: root().join(format!("fixtures/demos/search-route{route}.toml")),
        overrides: overrides.iter().map(|s| s.to_string()).collect(),
        firmware,
        budget,
        time: None,
        seed: 1,
        jobs: 2,
        out: out_dir(out),
        keep_searching: false,
        progress: false,
    }
}

fn fragile() -> FirmwareTarget {
    FirmwareTarget::Idf(root().join("idf-host/examples/fragile-idf-app"))
}

#[test]
fn the_fragile_app_is_found_out_and_the_reproducer_fails_the_same_way() {
    let req = request(fragile(), "search-fragile", 40, &[]);
    let summary = search::search(&req).unwrap();
    assert!(summary.found, "{summary:?}");
    assert_eq!(summary.verdict, Some(Verdict::Crashed), "{summary:?}");
    let minimal = summary.minimal_plan.clone().unwrap();
    let serial = [
        FaultKind::ByteDrops,
        FaultKind::BitFlips,
        FaultKind::Splits,
        FaultKind::Concatenations,
        FaultKind::Delays,
        FaultKind::Periodic,
    ];
    assert!(
        !minimal.faults.is_empty() && minimal.kinds().iter().all(|k| serial.contains(k)),
        "the faults that matter are on the serial line: {minimal:?}"
    );
    assert!(minimal.faults.len() <= summary.failing_plan.as_ref().unwrap().faults.len());
    assert!(summary.shrink_steps > 0 && summary.shrink_attempts >= summary.shrink_steps);
    // the reproducer: a complete scenario that fails the same way, byte for byte
    let text = std::fs::read_to_string(req.out.join("minimal.toml")).unwrap();
    assert!(text.starts_with("# Minimal reproducer"), "{text}");
    assert!(text.contains("verdict = \"crashed\""), "{text}");
    let dir = out_dir("search-fragile-rerun");
    let rerun = hil_runner::Scenario::load(req.out.join("minimal.toml"))
        .unwrap()
        .firmware(fragile())
        .out_dir(&dir)
        .run()
        .unwrap();
    assert_eq!(rerun.verdict, Verdict::Crashed);
    let a = std::fs::read(dir.join("trace.jsonl")).unwrap();
    let b = std::fs::read(req.out.join("minimal/trace.jsonl")).unwrap();
    assert!(a == b, "the reproducer's trace equals the minimal run's");
    // every run is logged
    let log = std::fs::read_to_string(req.out.join("search.jsonl")).unwrap();
    assert_eq!(log.lines().count(), summary.runs);
    assert!(req.out.join("failing/summary.json").is_file());
    // the same search again: the same plans, the same shrinking
    let again = search::search(&request(fragile(), "search-fragile-again", 40, &[])).unwrap();
    assert_eq!(again.minimal_plan, summary.minimal_plan);
    assert_eq!(again.shrink_steps, summary.shrink_steps);
}

#[test]
fn the_reference_firmware_survives_the_search_on_route1() {
    // five bugs this search found in it, fixed (fixtures/regressions/); five times the demo's
    // budget finds nothing more
    let req = request(FirmwareTarget::Reference, "search-reference", 200, &[]);
    let summary = search::search(&req).unwrap();
    assert!(!summary.found, "{summary:?}");
    assert_eq!(summary.runs, 200, "{summary:?}");
    assert!(!req.out.join("minimal.toml").exists());
}

/// Routes 2 and 3 pass 0.135 m and 0.125 m from the platform's edge (route 1: 0.32 m): the
/// search found the reference firmware leaving the platform there (a dropped reply cost the
/// whole 1 s timeout; a stall left it driving on odometry into a camera dead band) until the
/// Robotat client asked again after a missing reply and the safety stop near a stale pose.
#[test]
fn the_reference_firmware_survives_the_search_on_route2() {
    survives_200_plans_on(2);
}

#[test]
fn the_reference_firmware_survives_the_search_on_route3() {
    survives_200_plans_on(3);
}

/// 200 plans of `fixtures/demos/search-routeN.toml` against the reference firmware find
/// nothing.
fn survives_200_plans_on(route: u8) {
    let name = format!("search-reference-route{route}");
    let req = on_route(route, FirmwareTarget::Reference, &name, 200, &[]);
    let summary = search::search(&req).unwrap();
    assert!(!summary.found, "{summary:?}");
    assert_eq!(summary.runs, 200, "{summary:?}");
}

/// The same search on route 3 with the published firmware's client and no safety stop finds
/// it out: what the two settings hold.
#[test]
fn the_published_firmware_leaves_the_platform_on_route3() {
    let req = on_route(
        3,
        FirmwareTarget::Reference,
        "search-published-route3",
        200,
        &[
            "firmware.robotat_retry_ms=0",
            "firmware.stale_pose_stop_m=0",
        ],
    );
    let summary = search::search(&req).unwrap();
    assert!(summary.found, "{summary:?}");
    assert_eq!(summary.verdict, Some(Verdict::LeftPlatform), "{summary:?}");
}

#[test]
fn plans_are_drawn_from_the_seed() {
    let space = SearchSpace::default();
    assert_eq!(Plan::draw(&space, 7, 3), Plan::draw(&space, 7, 3));
    assert_ne!(Plan::draw(&space, 7, 3), Plan::draw(&space, 7, 4));
    assert_ne!(Plan::draw(&space, 7, 3), Plan::draw(&space, 8, 3));
    let narrow = SearchSpace {
        faults: vec![FaultKind::Splits],
        fault_probability: 1.0,
        ..SearchSpace::default()
    };
    for i in 0..20 {
        assert_eq!(Plan::draw(&narrow, 1, i).kinds(), [FaultKind::Splits]);
    }
}

#[test]
fn budgets_and_time_limits_hold() {
    // no faults to draw: every run passes, the whole budget is spent
    let req = request(
        FirmwareTarget::Reference,
        "search-budget",
        3,
        &["search.faults=[]"],
    );
    let summary = search::search(&req).unwrap();
    assert!(!summary.found, "{summary:?}");
    assert_eq!((summary.runs, summary.search_runs), (3, 3));
    // The time limit is measured on the wall clock: no other real-time test beside it.
    let _turn = realtime_turn::take();
    let mut req = request(
        FirmwareTarget::Reference,
        "search-time",
        usize::MAX,
        &["search.faults=[]"],
    );
    req.time = Some(Duration::from_secs(1));
    let started = Instant::now();
    let summary = search::search(&req).unwrap();
    assert!(summary.runs > 3, "{summary:?}");
    assert!(
        started.elapsed() < Duration::from_secs(3),
        "{:?}",
        started.elapsed()
    );
}

#[test]
fn exec_targets_are_refused() {
    let req = request("exec:true".parse().unwrap(), "search-exec", 3, &[]);
    let e = search::search(&req).unwrap_err();
    assert!(e.to_string().contains("virtual clock"), "{e}");
}
