//! The bench run end to end without hardware. The ESP-IDF example app, built with no address map
//! (`CONFIG_HIL_NET_DIRECT`), plays the ESP32 at 192.168.50.100 in a network namespace of its
//! own; `hil-runner run … --firmware bench` runs in a second one holding the lab server's and the
//! monitor PC's addresses (192.168.50.200, .116); a veth pair joins the two (the bench's Wi-Fi),
//! and two ptys joined back to back stand for the USB–UART adapter (fake-3pi's end,
//! `bench.serial`) and its wire to the ESP32's UART2 (the app's end, `HIL_UART_2`). Route 1 must
//! be driven to completion with the verdict `passed` and exit 0. The namespaces have no interface
//! but loopback and the pair, and no route but the lab subnet: no packet leaves them. They are
//! deleted, and the processes killed, however the test ends; without the privileges to make a
//! namespace the test says so and skips. A real-time run: it takes its turn with the others.

use std::fs::File;
use std::io::{Read, Write};
use std::os::fd::{AsRawFd, OwnedFd};
use std::path::Path;
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use hil_runner::summary::Summary;
use hil_runner::verdict::Verdict;
use rig_tests::{binaries, out_dir, root};
use test_support::ChildGuard;

/// The lab server's and the monitor PC's addresses, on the rig's side of the pair.
const RIG_ADDRESSES: [&str; 2] = ["192.168.50.200/24", "192.168.50.116/24"];
/// The ESP32's address (`ROBOT_IP` in the example app's `include/config.h`).
const ESP32_ADDRESS: &str = "192.168.50.100/24";
/// The two ends of the veth pair.
const RIG_LINK: &str = "lab-rig";
const ESP32_LINK: &str = "lab-esp32";
/// Namespace names start so; the process id and the lab's number within the process follow
/// (a run killed before its clean-up leaves names that the next run deletes).
const PREFIX: &str = "hil-bench-";

/// Numbers the labs made in this process: two tests of this file never share a name.
static LABS_MADE: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// How long the rig may take to listen on the lab server's address.
const LISTEN_WITHIN: Duration = Duration::from_secs(10);
/// How long the whole run may take (route 1 at 0.7 m/s completes in about 13 s).
const RUN_WITHIN: Duration = Duration::from_secs(120);

/// Makes the lab's two namespaces, or says why the test is skipped.
fn lab_or_skip(test: &str) -> Option<Lab> {
    match Lab::create() {
        Ok(lab) => Some(lab),
        Err(Unavailable(reason)) => {
            test_support::skipped(
                test,
                &format!(
                    "cannot create a network namespace ({reason}); it needs root \
                     (CAP_SYS_ADMIN and CAP_NET_ADMIN) and iproute2's `ip`"
                ),
            );
            None
        }
    }
}

/// What a bench run left: its exit, its outputs, and both sides' logs for a failure message.
struct BenchRun {
    status: ExitStatus,
    out: std::path::PathBuf,
    app_log: std::path::PathBuf,
    context: String,
}

impl BenchRun {
    fn summary(&self) -> Summary {
        let text =
            std::fs::read_to_string(self.out.join("run/summary.json")).expect("summary.json");
        serde_json::from_str(&text).expect("summary.json parses")
    }
}

/// Builds the example app without an address map, runs `hil-runner run SCENARIO --firmware
/// bench ARGS…` in the rig's namespace and the app as the ESP32 in its own, the two joined by
/// the serial wire and the veth pair, until the rig ends.
fn bench_run(lab: &mut Lab, name: &str, scenario: &Path, args: &[&str]) -> BenchRun {
    let bin = binaries().join("hil-runner");
    let build = Command::new(&bin)
        .current_dir(root())
        .args(["idf", "build", "idf-host/examples/robotat-idf-app"])
        .args(["--set-config", "CONFIG_HIL_NET_DIRECT=y"])
        .output()
        .expect("running hil-runner idf build");
    assert!(
        build.status.success(),
        "idf build: {}",
        String::from_utf8_lossy(&build.stderr)
    );
    let app = String::from_utf8(build.stdout).unwrap().trim().to_string();
    let out = out_dir(name);
    let wire = SerialWire::new();

    let rig_log = out.join("hil-runner.log");
    let rig_ns = lab.rig.clone();
    let rig = lab.exec(&rig_ns, &bin, &rig_log, |c| {
        c.arg("run")
            .arg(scenario)
            .args(["--firmware", "bench"])
            .arg("--set")
            .arg(format!("bench.serial={}", wire.adapter))
            // the app connects 2 s after start-up: well within
            .args(["--set", "bench.wait_s=15"])
            .args(args)
            .arg("--out")
            .arg(out.join("run"))
            .arg("-q");
    });
    // The app connects to the Robotat server once, as the field firmware does: the rig must be
    // listening first.
    let listening = lab.await_listener(rig, 1883, LISTEN_WITHIN);
    assert!(listening, "{}", log("hil-runner", &rig_log));
    let app_log = out.join("esp32.log");
    let esp32 = lab.esp32.clone();
    lab.exec(&esp32, Path::new(&app), &app_log, |c| {
        c.env("HIL_UART_2", &wire.uart)
            .env_remove("HIL_NET_MAP")
            .env_remove("HIL_SERIAL");
    });

    let status = lab.wait(rig, RUN_WITHIN);
    let status = status.unwrap_or_else(|| {
        panic!(
            "no end within {RUN_WITHIN:?}\n{}\n{}",
            log("hil-runner", &rig_log),
            log("esp32", &app_log)
        )
    });
    let context = format!(
        "{}\n{}",
        log("hil-runner", &rig_log),
        log("esp32", &app_log)
    );
    BenchRun {
        status,
        out,
        app_log,
        context,
    }
}

/// The app's own words: it reached the lab server over the pair, with no address map.
fn assert_app_reached_the_lab(run: &BenchRun) {
    let app_said = std::fs::read_to_string(&run.app_log).unwrap();
    assert!(
        app_said.contains("robotat: connected to 192.168.50.200:1883")
            && app_said.contains("no address map (CONFIG_HIL_NET_DIRECT)")
            && !app_said.contains("refused"),
        "{}",
        run.context
    );
}

#[test]
fn the_bench_run_drives_route1_against_the_example_app_in_network_namespaces() {
    let test = "the_bench_run_drives_route1_against_the_example_app_in_network_namespaces";
    let _turn = realtime_turn::take();
    let Some(mut lab) = lab_or_skip(test) else {
        return;
    };
    let started = Instant::now();
    let run = bench_run(
        &mut lab,
        "bench-netns",
        &root().join("fixtures/scenarios/idf-route1.toml"),
        // the real clock under the suite's load (tests/tests/realtime.rs measures the app
        // there); the virtual clock is the gate for the figures
        &["--set", "assertions.mean_cross_track_m=0.10"],
    );
    let run_s = started.elapsed().as_secs_f64();
    let context = &run.context;
    assert_eq!(run.status.code(), Some(0), "{context}");
    let summary = run.summary();
    assert_eq!(summary.verdict, Verdict::Passed, "{summary:?}\n{context}");
    assert!(summary.completed, "{summary:?}");
    assert_eq!(
        (
            summary.firmware.as_str(),
            summary.clock.as_str(),
            summary.network.as_str()
        ),
        ("bench", "real", "bench"),
        "the bench's radio (here the veth pair) is no model"
    );
    // the UART both ways over the wire, the Robotat server and the waypoint feeder over the pair
    assert!(
        summary.serial.commands > 50 && summary.serial.reports > 50,
        "{:?}",
        summary.serial
    );
    assert!(summary.mocap.replies > 50, "{:?}", summary.mocap);
    assert!(summary.waypoints_sent > 10, "{summary:?}");
    let trace = std::fs::read_to_string(run.out.join("run/trace.jsonl")).unwrap();
    assert!(
        trace.contains("\"telemetry\""),
        "the monitor at 192.168.50.116:8888 heard the app"
    );
    assert_app_reached_the_lab(&run);
    // What crossed the pair, and that nothing else could be crossed.
    for (ns, link) in [(&lab.rig, RIG_LINK), (&lab.esp32, ESP32_LINK)] {
        let (rx, tx) = packets(ns, link);
        assert!(
            rx > 100 && tx > 100,
            "{ns} {link}: {rx} packets in, {tx} out"
        );
        let links = ip_json(&["-n", ns, "link", "show"]);
        assert_eq!(
            names(&links, "ifname"),
            ["lo", link],
            "{ns}: only loopback and the pair"
        );
        let routes = ip_json(&["-n", ns, "route", "show"]);
        assert_eq!(
            names(&routes, "dst"),
            ["192.168.50.0/24"],
            "{ns}: no route out"
        );
    }
    eprintln!(
        "{test}: route 1 driven in {:.1} s of run time; {run_s:.1} s from the rig's start to its end",
        summary.duration_s
    );
}

/// A fleet of two on the real clock: the bench ESP32 (the app in its namespace) on route 1, and
/// the host-built reference firmware under `exec:` beside it in the rig's namespace on Avenida
/// Reforma; one Robotat core answers both, one loop drives both.
#[test]
fn a_bench_robot_drives_in_a_fleet_beside_a_host_process() {
    let test = "a_bench_robot_drives_in_a_fleet_beside_a_host_process";
    let _turn = realtime_turn::take();
    let Some(mut lab) = lab_or_skip(test) else {
        return;
    };
    let dir = out_dir("bench-netns-fleet-scenario");
    let scenario = dir.join("bench-fleet.toml");
    let routes = root().join("fixtures/routes");
    std::fs::write(
        &scenario,
        format!(
            r#"seed = 1
duration = 60.0
speed = 0.7

[robot]
edition = "standard"
report = "reply"

[mocap]
framing = "object"
untracked = "freeze"

# the host robot's reference firmware, set up as the app is (field marker offset)
[firmware]
marker_offset_rad = 3.2
controller = "lookahead"

[assertions]
mean_cross_track_m = 0.10
completed = true
max_collisions = 0

[[robots]]
name = "esp32"
agent = 125
# the ESP32's own static address (the example app's ROBOT_IP)
address = "192.168.50.100"
route = "{route1}"

[[robots]]
name = "host"
agent = 7
firmware = "exec:{firmware} --quiet"
route = "{reforma}"
"#,
            route1 = routes.join("route1.csv").display(),
            reforma = routes.join("reforma-west-lane-0.99.csv").display(),
            firmware = rig_tests::reference_firmware().display(),
        ),
    )
    .unwrap();
    let run = bench_run(&mut lab, "bench-netns-fleet", &scenario, &[]);
    let context = &run.context;
    assert_eq!(run.status.code(), Some(0), "{context}");
    let summary = run.summary();
    assert_eq!(summary.verdict, Verdict::Passed, "{summary:?}\n{context}");
    assert_eq!(summary.clock, "real");
    let robots: Vec<(&str, &str)> = summary
        .robots
        .iter()
        .map(|r| (r.robot.as_deref().unwrap(), r.firmware.as_str()))
        .collect();
    assert_eq!(robots.len(), 2, "{robots:?}");
    assert_eq!(robots[0], ("esp32", "bench"));
    assert!(robots[1].1.starts_with("exec:"), "{robots:?}");
    for r in &summary.robots {
        let name = r.robot.as_deref().unwrap();
        assert!(r.completed, "{name}: {r:?}");
        assert!(
            r.mocap.replies > 50 && r.serial.commands > 50,
            "{name}: {:?} {:?}",
            r.mocap,
            r.serial
        );
    }
    // each robot's telemetry reached its own monitor: the bench's over the pair, the host's
    // over loopback from its own address
    let trace = std::fs::read_to_string(run.out.join("run/trace.jsonl")).unwrap();
    for name in ["esp32", "host"] {
        let heard = trace
            .lines()
            .filter(|l| l.contains(&format!("\"robot\":\"{name}\"")) && l.contains("\"telemetry\""))
            .count();
        assert!(heard > 10, "{name}: {heard} steps with telemetry");
    }
    assert_app_reached_the_lab(&run);
}

/// Why the test cannot make its namespaces here.
struct Unavailable(String);

/// Two network namespaces joined by a veth pair, `rig` with the lab server's and the monitor's
/// addresses, `esp32` with the ESP32's; loopback up in both. Dropped: the processes started in
/// them are ended with their process groups and reaped ([`ChildGuard`]), then the namespaces
/// (and the pair with them) deleted.
struct Lab {
    rig: String,
    esp32: String,
    made: Vec<String>,
    processes: Vec<ChildGuard>,
}

impl Lab {
    fn create() -> Result<Lab, Unavailable> {
        delete_stale_namespaces();
        let id = std::process::id();
        let n = LABS_MADE.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let mut lab = Lab {
            rig: format!("{PREFIX}{id}-{n}-rig"),
            esp32: format!("{PREFIX}{id}-{n}-esp32"),
            made: Vec::new(),
            processes: Vec::new(),
        };
        // the first namespace tells whether this may be done here at all
        ip(&["netns", "add", &lab.rig]).map_err(Unavailable)?;
        lab.made.push(lab.rig.clone());
        let (rig, esp32) = (lab.rig.clone(), lab.esp32.clone());
        let steps: [&[&str]; 9] = [
            &["netns", "add", &esp32],
            &["-n", &rig, "link", "add", RIG_LINK, "type", "veth"],
            &["-n", &rig, "addr", "add", RIG_ADDRESSES[0], "dev", RIG_LINK],
            &["-n", &rig, "addr", "add", RIG_ADDRESSES[1], "dev", RIG_LINK],
            &[
                "-n",
                &esp32,
                "addr",
                "add",
                ESP32_ADDRESS,
                "dev",
                ESP32_LINK,
            ],
            &["-n", &rig, "link", "set", "lo", "up"],
            &["-n", &esp32, "link", "set", "lo", "up"],
            &["-n", &rig, "link", "set", RIG_LINK, "up"],
            &["-n", &esp32, "link", "set", ESP32_LINK, "up"],
        ];
        for step in steps {
            let peer: &[&str] = match step.get(2..4) {
                Some(["link", "add"]) => &["peer", "name", ESP32_LINK, "netns", &esp32],
                _ => &[],
            };
            ip(&[step, peer].concat())
                .unwrap_or_else(|e| panic!("setting up the lab network: {e}"));
            if step[..2] == ["netns", "add"] {
                lab.made.push(esp32.clone());
            }
        }
        Ok(lab)
    }

    /// Starts `program` in namespace `ns` from the repository root, its output to `log`;
    /// `configure` adds the arguments and environment. `ip netns exec` execs the program: the
    /// process is the program itself, the leader of its own process group.
    fn exec(
        &mut self,
        ns: &str,
        program: &Path,
        log: &Path,
        configure: impl FnOnce(&mut Command),
    ) -> Process {
        let log = File::create(log).unwrap();
        let mut cmd = Command::new("ip");
        cmd.args(["netns", "exec", ns])
            .arg(program)
            .current_dir(root())
            .stdin(Stdio::null())
            .stdout(log.try_clone().unwrap())
            .stderr(log);
        configure(&mut cmd);
        self.processes
            .push(ChildGuard::spawn(&mut cmd).expect("running ip netns exec"));
        Process(self.processes.len() - 1)
    }

    /// Waits for `process` to end, at most `timeout`.
    fn wait(&mut self, process: Process, timeout: Duration) -> Option<ExitStatus> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(status) = self.processes[process.0].try_wait().expect("wait") {
                return Some(status);
            }
            if Instant::now() >= deadline {
                return None;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Waits until a TCP socket listens on `port` in the rig's namespace, at most `timeout`;
    /// false when none does, or when `process` ended first.
    fn await_listener(&mut self, process: Process, port: u16, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        let filter = format!("sport = :{port}");
        while Instant::now() < deadline {
            let listeners = Command::new("ip")
                .args(["netns", "exec", &self.rig, "ss", "-Hltn", &filter])
                .output()
                .expect("running ss in the rig's namespace");
            if !String::from_utf8_lossy(&listeners.stdout).trim().is_empty() {
                return true;
            }
            if self.wait(process, Duration::ZERO).is_some() {
                return false;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        false
    }
}

impl Drop for Lab {
    fn drop(&mut self) {
        // each guard ends its process's group and reaps it, before the namespaces go
        self.processes.clear();
        for ns in &self.made {
            if let Err(e) = ip(&["netns", "del", ns]) {
                eprintln!("bench_netns: {e}");
            }
        }
    }
}

/// A process the [`Lab`] started (and kills when dropped).
#[derive(Clone, Copy)]
struct Process(usize);

/// Deletes the namespaces of earlier runs of this test that ended before their clean-up.
fn delete_stale_namespaces() {
    let Ok(entries) = std::fs::read_dir("/run/netns") else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(pid) = name
            .strip_prefix(PREFIX)
            .and_then(|rest| rest.split('-').next())
        else {
            continue;
        };
        if !Path::new("/proc").join(pid).exists() {
            let _ = ip(&["netns", "del", &name]);
        }
    }
}

/// Runs `ip ARGS…`; its error output when it fails.
fn ip(args: &[&str]) -> Result<(), String> {
    let out = Command::new("ip")
        .args(args)
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("ip: {e}"))?;
    match out.status.success() {
        true => Ok(()),
        false => Err(format!(
            "`ip {}`: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        )),
    }
}

/// `ip -j ARGS…` parsed.
fn ip_json(args: &[&str]) -> serde_json::Value {
    let out = Command::new("ip")
        .arg("-j")
        .args(args)
        .output()
        .expect("running ip");
    assert!(out.status.success(), "ip -j {}", args.join(" "));
    serde_json::from_slice(&out.stdout).expect("ip -j prints JSON")
}

/// The `key` of every object in `list`.
fn names<'a>(list: &'a serde_json::Value, key: &str) -> Vec<&'a str> {
    list.as_array()
        .map(|items| items.iter().filter_map(|i| i[key].as_str()).collect())
        .unwrap_or_default()
}

/// Packets received and sent by `link` in namespace `ns`.
fn packets(ns: &str, link: &str) -> (u64, u64) {
    let stats = ip_json(&["-n", ns, "-s", "link", "show", link]);
    let counts = &stats[0]["stats64"];
    (
        counts["rx"]["packets"].as_u64().unwrap_or(0),
        counts["tx"]["packets"].as_u64().unwrap_or(0),
    )
}

/// A log file's text under a heading, for a failure message.
fn log(what: &str, path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    format!("--- {what} ({}):\n{text}", path.display())
}

/// Two ptys joined back to back: what is written to one slave is read from the other. One
/// slave is the USB–UART adapter that fake-3pi holds (`adapter`), the other the ESP32's UART2
/// (`uart`). Both are raw from the start, so neither echoes what it is sent. Two threads carry
/// the bytes between the masters; each ends when its master fails to read, once every holder
/// of its slave (this one, dropped with the wire, and the process that opened it) is gone.
struct SerialWire {
    adapter: String,
    uart: String,
    _slaves: [OwnedFd; 2],
}

impl SerialWire {
    fn new() -> SerialWire {
        let (adapter_master, adapter_slave, adapter) = raw_pty();
        let (uart_master, uart_slave, uart) = raw_pty();
        carry(
            adapter_master.try_clone().unwrap(),
            uart_master.try_clone().unwrap(),
        );
        carry(uart_master, adapter_master);
        SerialWire {
            adapter,
            uart,
            _slaves: [adapter_slave, uart_slave],
        }
    }
}

/// A pty in raw mode, not inherited by children: its master, its slave and the slave's path.
fn raw_pty() -> (File, OwnedFd, String) {
    use nix::fcntl::{fcntl, FcntlArg, FdFlag};
    use nix::sys::termios;
    let pair = nix::pty::openpty(None, None).expect("openpty");
    let mut tio = termios::tcgetattr(&pair.slave).expect("tcgetattr");
    termios::cfmakeraw(&mut tio);
    termios::tcsetattr(&pair.slave, termios::SetArg::TCSANOW, &tio).expect("tcsetattr");
    for fd in [pair.master.as_raw_fd(), pair.slave.as_raw_fd()] {
        fcntl(fd, FcntlArg::F_SETFD(FdFlag::FD_CLOEXEC)).expect("FD_CLOEXEC");
    }
    let path = nix::unistd::ttyname(&pair.slave).expect("ttyname");
    (
        File::from(pair.master),
        pair.slave,
        path.display().to_string(),
    )
}

/// Copies what `from` reads to `to` on a thread of its own, until either fails.
fn carry(mut from: File, mut to: File) {
    std::thread::spawn(move || {
        let mut buf = [0u8; 512];
        while let Ok(n @ 1..) = from.read(&mut buf) {
            if to.write_all(&buf[..n]).is_err() {
                break;
            }
        }
    });
}
