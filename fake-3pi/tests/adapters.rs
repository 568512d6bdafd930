//! The real-time adapters with real parts: a pty opened as the firmware would, a serial
//! device (a pty slave opened through `serialport`), the TCP agent port on loopback, and the
//! `fake-3pi` binary itself.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{Ipv4Addr, SocketAddr, TcpStream};
use std::os::fd::AsFd;
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use fake_3pi::adapters::{AgentPort, Pty, SerialDevice, SharedFake3pi};
use fake_3pi::{Fake3pi, Fake3piConfig, ReportMode, TruePose, WheelCommand};
use nix::poll::{poll, PollFd, PollFlags};

const PATIENCE: Duration = Duration::from_secs(5);

fn core(report: ReportMode) -> SharedFake3pi {
    let config = Fake3piConfig {
        report,
        ..Fake3piConfig::ideal()
    };
    Arc::new(Mutex::new(Fake3pi::new(config, TruePose::default(), 1)))
}

fn frame(left_rpm: f32, right_rpm: f32) -> [u8; 11] {
    WheelCommand {
        left_rpm,
        right_rpm,
    }
    .encode()
}

/// Reads from `file` until a newline, waiting at most `PATIENCE` in all.
fn read_line(file: &mut File) -> String {
    let deadline = Instant::now() + PATIENCE;
    let mut line = Vec::new();
    while !line.ends_with(b"\n") {
        let left = deadline.saturating_duration_since(Instant::now());
        assert!(
            !left.is_zero(),
            "no full line within {PATIENCE:?}: {line:?}"
        );
        let mut fds = [PollFd::new(file.as_fd(), PollFlags::POLLIN)];
        if poll(&mut fds, 50u16).expect("poll") == 0 {
            continue;
        }
        let mut buf = [0u8; 256];
        let n = file.read(&mut buf).expect("read");
        line.extend_from_slice(&buf[..n]);
    }
    String::from_utf8(line).expect("utf-8 report")
}

fn assert_report(line: &str) {
    assert!(line.len() <= 90 && line.ends_with('\n'), "{line:?}");
    let value: serde_json::Value = serde_json::from_str(line.trim_end()).expect("JSON report");
    let keys: Vec<&str> = value
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    assert_eq!(keys.len(), 5, "{line}");
    for key in ["x", "y", "theta", "drho", "dtheta"] {
        assert!(value[key].is_number(), "{key} in {line}");
    }
}

/// Waits until `check` holds for the core, at most `PATIENCE`.
fn wait_for(core: &SharedFake3pi, what: &str, check: impl Fn(&Fake3pi) -> bool) {
    let deadline = Instant::now() + PATIENCE;
    while !check(&core.lock().unwrap()) {
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn pty_round_trip_as_the_firmware_would() {
    let core = core(ReportMode::Reply);
    let start = Instant::now();
    let pty = Pty::open(None).expect("pty");
    let path = pty.path().to_path_buf();
    let running = pty.spawn(Arc::clone(&core), start).expect("spawn");
    assert_eq!(running.location(), path.display().to_string());

    let mut uart = OpenOptions::new()
        .read(true)
        .write(true)
        .open(&path)
        .expect("open slave");
    uart.write_all(&frame(500.0, 500.0)).unwrap();
    assert_report(&read_line(&mut uart));
    // Split across two writes, as a UART may deliver it.
    let second = frame(500.0, 500.0);
    uart.write_all(&second[..4]).unwrap();
    uart.write_all(&second[4..]).unwrap();
    let line = read_line(&mut uart);
    assert_report(&line);

    // The adapter advances the core as it runs; the true pose is readable meanwhile.
    wait_for(&core, "the robot to move", |c| c.true_pose().x > 0.001);
    let x = core.lock().unwrap().true_pose_at(start.elapsed()).x;
    assert!(x > 0.001, "true pose did not move: {x}");
    running.join().expect("clean stop");
    assert_eq!(core.lock().unwrap().counters().commands, 2);
}

#[test]
fn pty_symlink_is_made_and_removed() {
    // removed when the test ends, however it ends
    let dir = test_support::temp_dir("fake-3pi-link-");
    let link = dir.path().join("ttyFAKE3PI");
    let pty = Pty::open(Some(&link)).expect("pty with link");
    assert_eq!(pty.path(), link);
    assert_eq!(std::fs::read_link(&link).unwrap(), pty.slave_path());
    let running = pty.spawn(core(ReportMode::Reply), Instant::now()).unwrap();
    let mut uart = OpenOptions::new()
        .read(true)
        .write(true)
        .open(&link)
        .unwrap();
    uart.write_all(&frame(0.0, 0.0)).unwrap();
    assert_report(&read_line(&mut uart));
    running.join().unwrap();
    assert!(
        std::fs::symlink_metadata(&link).is_err(),
        "link left behind"
    );
    // A regular file is never replaced.
    std::fs::write(&link, b"keep").unwrap();
    let err = Pty::open(Some(&link)).expect_err("must refuse a regular file");
    assert!(err.to_string().contains("not a symlink"), "{err}");
}

#[test]
fn serial_device_adapter_on_a_pty_slave() {
    // The test plays the ESP32 on the master; the adapter opens the slave as a serial device.
    let pair = nix::pty::openpty(None, None).unwrap();
    let mut termios = nix::sys::termios::tcgetattr(pair.slave.as_fd()).unwrap();
    nix::sys::termios::cfmakeraw(&mut termios);
    nix::sys::termios::tcsetattr(
        pair.slave.as_fd(),
        nix::sys::termios::SetArg::TCSANOW,
        &termios,
    )
    .unwrap();
    let slave = nix::unistd::ttyname(pair.slave.as_fd()).unwrap();
    let core = core(ReportMode::Reply);
    let device = SerialDevice::open(slave.to_str().unwrap(), 115_200).expect("open serial");
    let running = device.spawn(Arc::clone(&core), Instant::now()).unwrap();
    let mut esp32 = File::from(pair.master);
    esp32.write_all(&frame(100.0, -100.0)).unwrap();
    assert_report(&read_line(&mut esp32));
    running.join().unwrap();
    drop(pair.slave);

    let missing = SerialDevice::open("/dev/does-not-exist-3pi", 115_200).expect_err("no device");
    assert!(
        missing.to_string().contains("/dev/does-not-exist-3pi"),
        "{missing}"
    );
}

#[test]
fn tcp_agent_port_takes_toolbox_commands() {
    let core = core(ReportMode::Off);
    let start = Instant::now();
    let agent = AgentPort::bind(SocketAddr::from((Ipv4Addr::LOCALHOST, 0))).unwrap();
    let addr = agent.local_addr().unwrap();
    let running = agent.spawn(Arc::clone(&core), start).unwrap();

    let mut toolbox = TcpStream::connect(addr).unwrap();
    toolbox.write_all(&frame(300.0, 300.0)).unwrap();
    wait_for(&core, "the command", |c| c.counters().commands == 1);
    // under load the stop could otherwise land before the wheels turned at all
    wait_for(&core, "the wheels to turn", |c| {
        c.wheel_speeds_rpm()[0] > 0.0
    });
    // robotat_3pi_force_stop sends [0, 0], from a new connection.
    drop(toolbox);
    let mut toolbox = TcpStream::connect(addr).unwrap();
    toolbox.write_all(&frame(0.0, 0.0)).unwrap();
    wait_for(&core, "the stop", |c| c.counters().commands == 2);
    wait_for(&core, "the wheels to stop", |c| {
        c.wheel_speeds_rpm() != [300.0, 300.0]
    });
    let counters = core.lock().unwrap().counters();
    assert_eq!(counters.reports, 0, "report mode off sends nothing");
    assert!(core.lock().unwrap().true_pose_at(start.elapsed()).x > 0.0);
    running.join().unwrap();
}

#[test]
fn tcp_agent_port_in_reply_mode_answers() {
    let agent = AgentPort::bind(SocketAddr::from((Ipv4Addr::LOCALHOST, 0))).unwrap();
    let addr = agent.local_addr().unwrap();
    let running = agent
        .spawn(core(ReportMode::Reply), Instant::now())
        .unwrap();
    let mut toolbox = TcpStream::connect(addr).unwrap();
    toolbox.set_read_timeout(Some(PATIENCE)).unwrap();
    toolbox.write_all(&frame(200.0, 200.0)).unwrap();
    let mut line = String::new();
    BufReader::new(&toolbox)
        .read_line(&mut line)
        .expect("a report");
    assert_report(&line);
    running.join().unwrap();
}

#[test]
fn binary_serves_a_pty_and_prints_counters_at_sigterm() {
    // under a guard: a failed assertion below leaves no fake-3pi (and no pty) behind
    let mut child = test_support::ChildGuard::spawn(
        Command::new(env!("CARGO_BIN_EXE_fake-3pi"))
            .args([
                "--pty",
                "--report",
                "reply",
                "--edition",
                "standard",
                "--seed",
                "3",
            ])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped()),
    )
    .expect("run fake-3pi");
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    let mut ready = String::new();
    stdout.read_line(&mut ready).unwrap();
    let path = ready
        .trim_end()
        .strip_prefix("fake-3pi ready on ")
        .unwrap_or_else(|| panic!("ready line: {ready:?}"))
        .to_string();
    let mut uart = OpenOptions::new()
        .read(true)
        .write(true)
        .open(&path)
        .unwrap();
    uart.write_all(&frame(400.0, 400.0)).unwrap();
    assert_report(&read_line(&mut uart));
    uart.write_all(b"garbage").unwrap();
    uart.write_all(&frame(400.0, 400.0)).unwrap();
    assert_report(&read_line(&mut uart));

    nix::sys::signal::kill(
        nix::unistd::Pid::from_raw(child.id() as i32),
        nix::sys::signal::Signal::SIGTERM,
    )
    .unwrap();
    let mut rest = String::new();
    stdout.read_to_string(&mut rest).unwrap();
    let status = child.wait().unwrap();
    assert!(status.success(), "{status}: {rest}");
    let json = rest
        .lines()
        .find_map(|l| l.strip_prefix("fake-3pi counters "))
        .unwrap_or_else(|| panic!("counters line in {rest:?}"));
    let counters: serde_json::Value = serde_json::from_str(json).unwrap();
    assert_eq!(counters["core"]["commands"], 2);
    assert_eq!(counters["core"]["reports"], 2);
    assert_eq!(counters["core"]["garbage_bytes"], 7);
    assert_eq!(counters["core"]["decode_errors"], 1);
}

#[test]
fn binary_rejects_bad_flags_with_a_message() {
    let out = Command::new(env!("CARGO_BIN_EXE_fake-3pi"))
        .args(["--pty", "--report", "sometimes"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("unknown report mode"), "{stderr}");
    let out = Command::new(env!("CARGO_BIN_EXE_fake-3pi"))
        .output()
        .unwrap();
    assert!(!out.status.success(), "a port flag is required");
}

/// fake-3pi with the default configuration (a timed wire) in `report` mode on a pty, and the
/// firmware's end of it.
fn on_the_default_wire(report: ReportMode) -> (SharedFake3pi, fake_3pi::adapters::Running, File) {
    let config = Fake3piConfig {
        report,
        ..Fake3piConfig::default()
    };
    assert!(config.wire_timing, "the wire is timed by default");
    let core: SharedFake3pi = Arc::new(Mutex::new(Fake3pi::new(config, TruePose::default(), 1)));
    let pty = Pty::open(None).expect("pty");
    let path = pty.path().to_path_buf();
    let running = pty.spawn(Arc::clone(&core), Instant::now()).expect("spawn");
    let uart = OpenOptions::new()
        .read(true)
        .write(true)
        .open(&path)
        .expect("open slave");
    (core, running, uart)
}

/// The pty on the default (timed) wire: a reply never comes before the command's and its own
/// wire time at 115200 baud (11 + 66-ish bytes · 86.8 µs ≈ 6.6 ms), however fast the host is;
/// how late after that it comes is the host's scheduling, printed for the README's figure —
/// with the adapter's thread under its normal policy, then under `SCHED_FIFO` where allowed.
#[test]
fn on_the_timed_wire_a_reply_takes_at_least_its_wire_time() {
    replies_take_their_wire_time(None);
    replies_take_their_wire_time(Some(10));
}

fn replies_take_their_wire_time(realtime: Option<u8>) {
    let (_core, running, mut uart) = on_the_default_wire(ReportMode::Reply);
    if let Some(p) = realtime {
        if let Err(e) = running.set_realtime_priority(p) {
            eprintln!("SCHED_FIFO {p} refused ({e}): not measured");
            return;
        }
    }
    let byte = Duration::from_secs_f64(10.0 / 115_200.0);
    let mut lateness = Vec::new();
    for _ in 0..20 {
        let sent = Instant::now();
        uart.write_all(&frame(0.0, 0.0)).unwrap();
        let line = read_line(&mut uart);
        let took = sent.elapsed();
        assert_report(&line);
        let wire = byte * (11 + line.len() as u32);
        assert!(
            took >= wire,
            "a reply in {took:?}, its wire time is {wire:?}"
        );
        lateness.push(took - wire);
    }
    lateness.sort();
    eprintln!(
        "reply after its wire time ({}): median {:?}, max {:?}",
        realtime.map_or("normal policy".to_string(), |p| format!("SCHED_FIFO {p}")),
        lateness[lateness.len() / 2],
        lateness.last().unwrap()
    );
    running.join().expect("clean stop");
}

/// A writer faster than the baud rate waits, as on a real UART: the adapter lets no more than
/// the wire's backlog on at once, the pty fills, and 2 s of bytes at 115200 baud (23 040) take
/// most of those 2 s to write (the pty's own buffer, a few KiB, is the only head start); none
/// is dropped for want of room.
#[test]
fn a_writer_faster_than_the_wire_is_held_back_not_dropped() {
    let (core, running, mut uart) = on_the_default_wire(ReportMode::Off);
    let bytes = vec![0x55u8; 23_040];
    let started = Instant::now();
    uart.write_all(&bytes).unwrap();
    let took = started.elapsed();
    assert!(took >= Duration::from_millis(1000), "written in {took:?}");
    // 0x55 is no frame: every byte that crosses is skipped as garbage
    wait_for(&core, "the bytes to cross the wire", |c| {
        c.counters().garbage_bytes >= 20_000
    });
    assert_eq!(core.lock().unwrap().counters().input_overflow_bytes, 0);
    running.join().expect("clean stop");
}
