//! The standalone binary: its one stdout line, a pose over TCP with the toolboxes' framing,
//! clear flag errors, counters printed when SIGTERM stops it, the `--bind` forms (`:PORT` is
//! loopback, the default 127.0.0.1:1883), `--before-2026` and EXIT with replies still in
//! flight. Every server runs under a [`ChildGuard`], so a failed assertion leaves none behind.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::process::{ChildStdout, Command, Stdio};
use std::time::{Duration, Instant};

use test_support::ChildGuard;

const BINARY: &str = env!("CARGO_BIN_EXE_fake-robotat");

/// Starts the binary with `args`; its guard, its stdout after the listening line, and the
/// address that line names.
fn start(args: &[&str]) -> (ChildGuard, BufReader<ChildStdout>, String) {
    let mut child = ChildGuard::spawn(
        Command::new(BINARY)
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped()),
    )
    .unwrap();
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    stdout.read_line(&mut line).unwrap();
    let address = line
        .trim()
        .strip_prefix("fake-robotat listening on ")
        .unwrap_or_else(|| panic!("the listening line, not {line:?}"))
        .to_string();
    (child, stdout, address)
}

#[test]
fn serves_static_bodies_and_prints_counters_on_sigterm() {
    let dir = test_support::temp_dir("fake-robotat-binary");
    let csv = dir.path().join("square.csv");
    std::fs::write(&csv, "t,x,y,yaw_deg\n0,0,0,0\n1,1,0,90\n2,1,1,180\n").unwrap();
    let trajectory = format!("7={}", csv.display());
    let (child, mut stdout, address) = start(&[
        "--bind",
        "127.0.0.1:0",
        "--static",
        "125=0.5,-0.5,90",
        "--trajectory",
        &trajectory,
        "--markers",
        "4",
        "--seed",
        "3",
    ]);
    assert!(
        address.starts_with("127.0.0.1:") && !address.ends_with(":0"),
        "{address}"
    );

    let mut stream = TcpStream::connect(&address).unwrap();
    stream
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    // the lab's server greets first (the default since 2026; `--before-2026` does not)
    let mut greeting = [0u8; 52];
    stream.read_exact(&mut greeting).unwrap();
    assert_eq!(&greeting, fake_robotat::GREETING);
    stream
        .write_all(br#"{"dst": 1, "cmd": 1, "pld": [125, 7]}"#)
        .unwrap();
    let mut buf = [0u8; 4096];
    let n = stream.read(&mut buf).unwrap();
    let numbers: Vec<f64> = serde_json::from_slice(&buf[..n]).expect("bare array framing");
    assert_eq!(numbers.len(), 14);
    assert!((numbers[0] - 0.5).abs() < 0.001 && (numbers[1] + 0.5).abs() < 0.001);
    stream.write_all(b"EXIT").unwrap();
    assert_eq!(stream.read(&mut buf).unwrap(), 0);

    let status = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let output = child.wait_with_output().unwrap();
    assert!(output.status.success(), "exit status {:?}", output.status);
    let stderr = String::from_utf8_lossy(&output.stderr);
    let counters = stderr
        .lines()
        .find_map(|l| l.strip_prefix("fake-robotat counters: "))
        .expect("counters line");
    let counters: serde_json::Value = serde_json::from_str(counters).unwrap();
    assert_eq!(counters["requests"], 1);
    assert_eq!(counters["exits"], 1);
    let mut rest = String::new();
    stdout.read_to_string(&mut rest).unwrap();
    assert_eq!(rest, "", "stdout holds only the listening line");
}

/// `--before-2026`: no greeting (the first bytes a client reads are its reply) and seven zeros
/// for an id the server does not define; without it the greeting comes first and the same id
/// answers the lab's never-tracked row.
#[test]
fn before_2026_sends_no_greeting_and_zeros_for_an_undefined_id() {
    let ask = |args: &[&str]| {
        let (_child, _stdout, address) = start(args);
        let mut stream = TcpStream::connect(&address).unwrap();
        stream
            .set_read_timeout(Some(Duration::from_secs(10)))
            .unwrap();
        stream
            .write_all(br#"{"dst": 1, "cmd": 1, "pld": [125, 9]}"#)
            .unwrap();
        // the reply ends with its closing bracket (the greeting has none)
        let mut got = Vec::new();
        let mut buf = [0u8; 4096];
        while !got.ends_with(b"]") {
            let n = stream.read(&mut buf).unwrap();
            assert!(n > 0, "closed after {:?}", String::from_utf8_lossy(&got));
            got.extend_from_slice(&buf[..n]);
        }
        String::from_utf8(got).unwrap()
    };
    let old = ask(&[
        "--bind",
        "127.0.0.1:0",
        "--static",
        "125=0.5,-0.5,90",
        "--before-2026",
    ]);
    assert!(old.starts_with('['), "no greeting before 2026: {old:?}");
    assert!(old.ends_with(",0,0,0,0,0,0,0]"), "{old}");
    let new = ask(&["--bind", "127.0.0.1:0", "--static", "125=0.5,-0.5,90"]);
    let reply = new
        .strip_prefix(std::str::from_utf8(fake_robotat::GREETING).unwrap())
        .unwrap_or_else(|| panic!("the greeting first: {new:?}"));
    assert!(reply.ends_with(",0,-0,0,1,0,-0,0]"), "{reply}");
}

#[test]
fn a_bare_port_means_loopback() {
    let (_child, _stdout, address) = start(&["--bind", ":0"]);
    assert!(
        address.starts_with("127.0.0.1:") && !address.ends_with(":0"),
        "`--bind :0` listened on {address}"
    );
}

/// The default address is 127.0.0.1:1883. The test holds that port itself (or finds it held),
/// so the binary must fail to listen there and say so: checked without racing anyone for 1883.
#[test]
fn the_default_address_is_loopback_1883() {
    let _held = TcpListener::bind("127.0.0.1:1883").ok();
    let output = ChildGuard::spawn(
        Command::new(BINARY)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped()),
    )
    .unwrap()
    .wait_with_output()
    .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success(), "{stderr}");
    assert!(
        stderr.contains("cannot listen on 127.0.0.1:1883"),
        "the default bind is not 127.0.0.1:1883: {stderr}"
    );
}

/// README: EXIT — "replies already due go out, then the connection closes". With 300 ms of
/// latency, a request and EXIT sent together: the reply still arrives, then the close.
#[test]
fn exit_sends_the_replies_in_flight_then_closes() {
    let (_child, _stdout, address) = start(&[
        "--bind",
        "127.0.0.1:0",
        "--static",
        "125=0.5,-0.5,90",
        "--latency-ms",
        "300",
    ]);
    let mut stream = TcpStream::connect(&address).unwrap();
    stream
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    let sent = Instant::now();
    stream
        .write_all(br#"{"dst": 1, "cmd": 1, "pld": [125]}EXIT"#)
        .unwrap();
    let mut received = Vec::new();
    stream.read_to_end(&mut received).unwrap();
    assert!(
        sent.elapsed() >= Duration::from_millis(300),
        "closed before the latency passed"
    );
    // the server greets first (SPEC §3a), then the reply in flight, then the close
    let reply = received
        .strip_prefix(fake_robotat::GREETING.as_slice())
        .expect("the greeting first");
    let numbers: Vec<f64> =
        serde_json::from_slice(reply).expect("the reply in flight, then the close");
    assert_eq!(numbers.len(), 7);
    assert!((numbers[0] - 0.5).abs() < 0.001, "{numbers:?}");
}

#[test]
fn bad_flags_get_clear_errors() {
    let run = |args: &[&str]| {
        let output = ChildGuard::spawn(
            Command::new(BINARY)
                .args(args)
                .stdout(Stdio::piped())
                .stderr(Stdio::piped()),
        )
        .unwrap()
        .wait_with_output()
        .unwrap();
        assert!(!output.status.success(), "{args:?} should fail");
        String::from_utf8_lossy(&output.stderr).into_owned()
    };
    assert!(run(&["--static", "125=1,2"]).contains("expected three numbers"));
    assert!(run(&["--bind", "localhost"]).contains("expected IP:PORT"));
    assert!(run(&["--static", "0=1,2,3"]).contains("not a positive rigid-body id"));
    assert!(run(&["--markers", "5"]).contains("5 is not in 3..=4"));
    assert!(run(&["--framing", "json"]).contains("expected `array` or `object`"));
    assert!(run(&["--drop", "2", "--bind", "127.0.0.1:0"]).contains("drop_probability = 2"));
    assert!(run(&["--trajectory", "1=/nonexistent/path.csv"]).contains("cannot read trajectory"));
    assert!(run(&["--cameras", "/nonexistent/cameras.toml"]).contains("cannot read camera layout"));
}
