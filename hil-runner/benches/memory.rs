//! Peak memory (resident set) of the rig's main jobs, each the `hil-runner` binary run as a
//! user runs it: one route1 run, a 1000-plan search, a live view watched by 50 browsers, and a
//! 10 000-run search sampled as it goes, whose resident set must not grow with the runs (its
//! figures at a tenth, half and nine tenths of the search are printed beside the peak).
//!
//! `cargo bench -p hil-runner --bench memory` (`BENCH_LONG_RUNS`, default 10000, the long
//! search's budget).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_hil-runner");
/// Browsers watching the live view.
const VIEWERS: usize = 50;
/// Longest any one job may take before the bench gives up on it.
const JOB_LIMIT: Duration = Duration::from_secs(600);

/// The resident set of `pid` now, in KiB (`None` once it has exited).
fn resident_kib(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}

/// What one job used.
struct Usage {
    /// The exit status as `wait4` gave it.
    status: i32,
    peak_kib: u64,
    wall: Duration,
    /// (seconds since the start, resident KiB), every 100 ms.
    samples: Vec<(f64, u64)>,
}

/// Waits for `child` (killed after [`JOB_LIMIT`]), sampling its resident set; its peak from
/// the kernel's own account (`wait4`'s `ru_maxrss`).
fn watch(child: Child, started: Instant) -> Usage {
    let pid = child.id();
    let samples = Arc::new(Mutex::new(Vec::new()));
    let sampler = {
        let samples = samples.clone();
        std::thread::spawn(move || {
            while let Some(kib) = resident_kib(pid) {
                samples
                    .lock()
                    .unwrap()
                    .push((started.elapsed().as_secs_f64(), kib));
                if started.elapsed() > JOB_LIMIT {
                    // SAFETY: signalling our own child, still unreaped.
                    unsafe { libc::kill(pid as i32, libc::SIGKILL) };
                }
                std::thread::sleep(Duration::from_millis(100));
            }
        })
    };
    let mut status = 0;
    // SAFETY: an all-zero rusage is valid; `wait4` fills it for our child.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: `pid` is our unreaped child; both pointers outlive the call.
    let rc = unsafe { libc::wait4(pid as i32, &mut status, 0, &mut usage) };
    assert_eq!(rc, pid as i32, "wait4: {}", std::io::Error::last_os_error());
    let wall = started.elapsed();
    sampler.join().expect("sampler");
    std::mem::forget(child); // reaped above
    let samples = std::mem::take(&mut *samples.lock().unwrap());
    Usage {
        status,
        peak_kib: usage.ru_maxrss as u64,
        wall,
        samples,
    }
}

fn hil_runner(args: &[&str], root: &Path) -> Command {
    let mut command = Command::new(BIN);
    command
        .args(args)
        .current_dir(root)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    command
}

/// Runs `hil-runner ARGS` to its end; exits the bench when it did not exit with one of `ok`
/// (a search that found a failure exits 1).
fn job(name: &str, args: &[&str], root: &Path, ok: &[i32]) -> Usage {
    let started = Instant::now();
    let child = hil_runner(args, root)
        .spawn()
        .unwrap_or_else(|e| panic!("{name}: {BIN}: {e}"));
    let usage = watch(child, started);
    check(name, &usage, ok);
    usage
}

fn check(name: &str, usage: &Usage, ok: &[i32]) {
    let code = libc::WIFEXITED(usage.status).then(|| libc::WEXITSTATUS(usage.status));
    if !code.is_some_and(|c| ok.contains(&c)) {
        eprintln!(
            "{name}: hil-runner ended with wait status {:#x}",
            usage.status
        );
        std::process::exit(2);
    }
}

/// A live view of route1 at twice the wall clock, watched by [`VIEWERS`] browsers reading
/// its event stream from the start to the end of the run.
fn live_view(root: &Path, out: &Path) -> (Usage, usize) {
    let out = out.to_str().expect("UTF-8 path");
    let started = Instant::now();
    let mut child = hil_runner(
        &[
            "run",
            "fixtures/scenarios/route1.toml",
            "--view",
            "127.0.0.1:0",
            "--view-speed",
            "2",
            "--out",
            out,
        ],
        root,
    )
    .stdout(Stdio::piped())
    .spawn()
    .expect("hil-runner run --view");
    let mut stdout = BufReader::new(child.stdout.take().expect("stdout"));
    let mut address = None;
    let mut line = String::new();
    while stdout.read_line(&mut line).unwrap_or(0) > 0 {
        if let Some(at) = line.trim().strip_prefix("view on http://") {
            address = Some(at.trim_end_matches('/').to_string());
            break;
        }
        line.clear();
    }
    let address = address.expect("the view's address on stdout");
    // The rest of stdout drained, so the runner never blocks on it.
    std::thread::spawn(move || std::io::copy(&mut stdout, &mut std::io::sink()));
    let viewers: Vec<_> = (0..VIEWERS)
        .map(|_| {
            let address = address.clone();
            std::thread::spawn(move || -> usize {
                let Ok(mut stream) = TcpStream::connect(&address) else {
                    return 0;
                };
                let _ = stream.set_read_timeout(Some(JOB_LIMIT));
                let request =
                    format!("GET /api/events HTTP/1.1\r\nHost: {address}\r\nAccept: text/event-stream\r\n\r\n");
                if stream.write_all(request.as_bytes()).is_err() {
                    return 0;
                }
                let mut bytes = Vec::new();
                let _ = stream.read_to_end(&mut bytes);
                bytes.len()
            })
        })
        .collect();
    let usage = watch(child, started);
    let received = viewers.into_iter().map(|v| v.join().unwrap_or(0)).sum();
    (usage, received)
}

fn at_fraction(samples: &[(f64, u64)], fraction: f64) -> u64 {
    if samples.is_empty() {
        return 0;
    }
    let i = ((samples.len() - 1) as f64 * fraction).round() as usize;
    samples[i].1
}

fn mib(kib: u64) -> f64 {
    kib as f64 / 1024.0
}

fn main() {
    let root: PathBuf = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let long_runs = std::env::var("BENCH_LONG_RUNS")
        .ok()
        .and_then(|v| v.parse::<u32>().ok())
        .filter(|n| (1..=100_000).contains(n))
        .unwrap_or(10_000)
        .to_string();
    let scratch = test_support::temp_dir("memory-bench");
    let dir = |name: &str| scratch.path().join(name).to_str().unwrap().to_string();
    println!("job                                        peak RSS    wall");
    let one = job(
        "run",
        &[
            "run",
            "fixtures/scenarios/route1.toml",
            "--out",
            &dir("run"),
        ],
        &root,
        &[0],
    );
    println!(
        "run route1                                 {:>6.1} MiB  {:>6.2} s",
        mib(one.peak_kib),
        one.wall.as_secs_f64()
    );
    let search = job(
        "search",
        &[
            "search",
            "fixtures/scenarios/route1.toml",
            "--budget",
            "1000",
            "--keep-searching",
            "--out",
            &dir("search"),
        ],
        &root,
        &[0, 1],
    );
    println!(
        "search route1, 1000 plans                  {:>6.1} MiB  {:>6.2} s",
        mib(search.peak_kib),
        search.wall.as_secs_f64()
    );
    let (view, received) = live_view(&root, &scratch.path().join("view"));
    check("run --view", &view, &[0]);
    println!(
        "run route1 --view, {VIEWERS} browsers             {:>6.1} MiB  {:>6.2} s  ({} KiB streamed to the browsers)",
        mib(view.peak_kib),
        view.wall.as_secs_f64(),
        received / 1024
    );
    let long = job(
        "long search",
        &[
            "search",
            "fixtures/scenarios/route1.toml",
            "--budget",
            &long_runs,
            "--keep-searching",
            "--out",
            &dir("long"),
        ],
        &root,
        &[0, 1],
    );
    println!(
        "search route1, {long_runs} plans                 {:>6.1} MiB  {:>6.2} s  (resident at 10 % / 50 % / 90 % of the search: {:.1} / {:.1} / {:.1} MiB)",
        mib(long.peak_kib),
        long.wall.as_secs_f64(),
        mib(at_fraction(&long.samples, 0.1)),
        mib(at_fraction(&long.samples, 0.5)),
        mib(at_fraction(&long.samples, 0.9)),
    );
}
