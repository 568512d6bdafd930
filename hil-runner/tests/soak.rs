//! Fault soak: many short runs with random faults, misbehaving firmware
//! processes (issue 12's table) and signals at random instants, then: no
//! panic, no orphan process, no leaked descriptor, a parseable summary in
//! every run directory (but after a forced double Ctrl-C, which exits at
//! once by design). Bounded: `HIL_SOAK_SECONDS` of runs (default 40, at
//! most 600), every run with its own deadline.
//!
//! `HIL_SOAK_SECONDS=600 cargo test -p hil-runner --test soak -- --nocapture`

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use test_support::{wait_until, ChildGuard};

/// Every firmware command line carries this, so survivors can be found.
const MARKER: &str = "hil-soak-marker";

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

fn survivors() -> Vec<String> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let name = entry.file_name();
        let Some(pid) = name.to_str().and_then(|s| s.parse::<u32>().ok()) else {
            continue;
        };
        if let Ok(cmdline) = std::fs::read(format!("/proc/{pid}/cmdline")) {
            let cmdline = String::from_utf8_lossy(&cmdline).replace('\0', " ");
            if cmdline.contains(MARKER) && !cmdline.contains("hil-runner run") {
                found.push(format!("{pid}: {cmdline}"));
            }
        }
    }
    found
}

/// [`survivors`] once they are gone, or whoever is still there after `limit`.
fn survivors_after(limit: Duration) -> Vec<String> {
    let deadline = Instant::now() + limit;
    loop {
        let left = survivors();
        if left.is_empty() || Instant::now() >= deadline {
            return left;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn open_fds() -> usize {
    std::fs::read_dir("/proc/self/fd").map_or(0, |d| d.count())
}

/// The misbehaving firmwares (each carries [`MARKER`]).
const FIRMWARES: &[&str] = &[
    "sh -c 'sleep 3001 & exit 0 # MARK'",
    "sh -c 'setsid sh -c \"sleep 3002 # MARK\" & exit 1 # MARK'",
    "sh -c '(sleep 3003; true) & sleep 3004 # MARK'",
    "sh -c 'kill -SEGV $$ # MARK'",
    "sh -c 'while :; do head -c 4096 /dev/urandom; done > {serial} # MARK'",
    "sh -c 'while :; do printf \"%01000d\" 0; done # MARK'",
    "sh -c 'trap \"\" TERM; sleep 3005 # MARK'",
    "sh -c 'exit 0 # MARK'",
];

#[test]
fn fault_soak() {
    let _turn = realtime_turn::take();
    let seconds: f64 = std::env::var("HIL_SOAK_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .filter(|s: &f64| s.is_finite() && *s > 0.0)
        .unwrap_or(40.0)
        .min(600.0);
    let out_root = Path::new(env!("CARGO_TARGET_TMPDIR")).join("soak");
    let _ = std::fs::remove_dir_all(&out_root);
    std::fs::create_dir_all(&out_root).unwrap();
    let fds_before = open_fds();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let started = Instant::now();
    let (mut runs, mut signals, mut firmwares, mut faulted) = (0, 0, 0, 0);
    // runs a signal cut short (by the summary's verdict)
    let mut interrupted = 0;
    let mut codes = std::collections::BTreeMap::<i32, usize>::new();
    while started.elapsed().as_secs_f64() < seconds && runs < 10_000 {
        runs += 1;
        let dir = out_root.join(format!("run{runs}"));
        let mut args: Vec<String> = vec![
            "run".into(),
            "fixtures/scenarios/route1.toml".into(),
            "--out".into(),
            dir.display().to_string(),
            "--seed".into(),
            rng.random_range(1..1000u64).to_string(),
        ];
        let virtual_run = rng.random_bool(0.4);
        if virtual_run {
            faulted += 1;
            for (key, p) in [
                (
                    "faults.robotat.drop_probability",
                    rng.random_range(0.0..0.5),
                ),
                (
                    "faults.robotat.reset_probability",
                    rng.random_range(0.0..0.05),
                ),
                (
                    "faults.serial.split_probability",
                    rng.random_range(0.0..0.3),
                ),
                (
                    "faults.serial.byte_drop_probability",
                    rng.random_range(0.0..0.01),
                ),
            ] {
                args.extend(["--set".into(), format!("{key}={p:.3}")]);
            }
            args.extend(["--set".into(), "duration=30".into()]);
        } else {
            firmwares += 1;
            let fw = FIRMWARES[rng.random_range(0..FIRMWARES.len())].replace("MARK", MARKER);
            args.extend([
                "--firmware".into(),
                format!("exec:{fw}"),
                "--set".into(),
                format!("duration={:.1}", rng.random_range(1.0..3.0)),
            ]);
        }
        let mut child = ChildGuard::spawn(
            Command::new(env!("CARGO_BIN_EXE_hil-runner"))
                .current_dir(root())
                .args(&args)
                .stdout(Stdio::null())
                .stderr(Stdio::null()),
        )
        .unwrap();
        let mut forced = false;
        let mut sent = None;
        if !virtual_run && rng.random_bool(0.4) {
            // A signal at a random instant of the run, once the handlers are in place: the
            // runner installs them before it starts the firmware, so wait for the firmware's
            // process (or the run's end, for a firmware that is gone at once), then a while.
            let after_start = Duration::from_millis(rng.random_range(0..1350));
            wait_until(Duration::from_secs(10), || {
                !survivors().is_empty() || child.try_wait().is_ok_and(|s| s.is_some())
            })
            .unwrap_or_else(|e| panic!("run {runs} {args:?}: no firmware started: {e}"));
            std::thread::sleep(after_start);
            let sig = [libc::SIGINT, libc::SIGTERM, libc::SIGHUP][rng.random_range(0..3)];
            let twice = rng.random_bool(0.2);
            // a runner already reaped is not signalled (its pid may be another's by now)
            if child.try_wait().is_ok_and(|s| s.is_none()) {
                child.signal(sig).unwrap();
                signals += 1;
                sent = Some(sig);
                if twice {
                    forced = true;
                    signals += 1;
                    child.signal(sig).unwrap();
                }
            }
        }
        let status = child
            .wait_timeout(Duration::from_secs(40))
            .unwrap()
            .unwrap_or_else(|| panic!("run {runs} {args:?} did not end within 40 s"));
        let code = status.code().unwrap_or(-1);
        *codes.entry(code).or_default() += 1;
        assert_ne!(code, 101, "run {runs} {args:?} panicked");
        assert!(
            [0, 1, 3, 129, 130, 143].contains(&code),
            "run {runs} {args:?}: exit {status:?}"
        );
        if !forced {
            let text = std::fs::read_to_string(dir.join("summary.json"))
                .unwrap_or_else(|e| panic!("run {runs} {args:?} (exit {code}): no summary ({e})"));
            let summary: serde_json::Value = serde_json::from_str(&text)
                .unwrap_or_else(|e| panic!("run {runs}: summary.json does not parse: {e}"));
            // cut short by the signal sent, or ended before it came: the exit code, the
            // summary's flag and its verdict say the same, and name the signal that was sent
            let cut_short = summary["verdict"] == "interrupted";
            assert_eq!(
                summary["interrupted"] == true,
                cut_short,
                "run {runs} {args:?} (exit {code}): {text}"
            );
            if cut_short {
                interrupted += 1;
                let sig = sent.unwrap_or_else(|| panic!("run {runs}: interrupted unsignalled"));
                assert_eq!(code, 128 + sig, "run {runs} {args:?}: {text}");
                let name = [(libc::SIGINT, "SIGINT"), (libc::SIGTERM, "SIGTERM")]
                    .into_iter()
                    .find(|(s, _)| *s == sig)
                    .map_or("SIGHUP", |(_, name)| name);
                let cause = summary["cause"].as_str().unwrap_or_default();
                assert!(
                    cause.starts_with(&format!("interrupted by {name}")),
                    "run {runs}: {cause}"
                );
            } else {
                assert!(code < 129, "run {runs} {args:?} (exit {code}): {text}");
            }
            assert!(dir.join("trace.jsonl").exists(), "run {runs}: trace.jsonl");
        }
        // a SIGKILLed process can take a moment to go under load: wait for it, bounded
        let left = survivors_after(Duration::from_secs(3));
        assert!(left.is_empty(), "run {runs} {args:?} left {left:?}");
    }
    assert!(runs >= 5, "only {runs} runs");
    // a signal comes within 1.35 s of the firmware's start and about half the firmwares run
    // for their whole 1-3 s: with no run cut short, no signal path was tried
    assert!(
        signals == 0 || interrupted > 0,
        "{signals} signals, no run cut short: exit codes {codes:?}"
    );
    assert_eq!(open_fds(), fds_before, "descriptors leaked");
    println!(
        "soak: {runs} runs in {:.0} s ({faulted} with random faults, {firmwares} misbehaving firmwares, {signals} signals, {interrupted} runs cut short); exit codes {codes:?}; panics 0, orphans 0, summaries missing 0",
        started.elapsed().as_secs_f64()
    );
}
