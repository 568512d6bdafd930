//! The standalone binary: its one stdout line, a pose over TCP with the toolboxes' framing,
//! clear flag errors, and counters printed when SIGTERM stops it.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Command, Stdio};
use std::time::Duration;

const BINARY: &str = env!("CARGO_BIN_EXE_fake-robotat");

#[test]
fn serves_static_bodies_and_prints_counters_on_sigterm() {
    let dir = std::env::temp_dir().join(format!("fake-robotat-binary-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("square.csv");
    std::fs::write(&csv, "t,x,y,yaw_deg\n0,0,0,0\n1,1,0,90\n2,1,1,180\n").unwrap();
    let mut child = Command::new(BINARY)
        .args([
            "--bind",
            "127.0.0.1:0",
            "--static",
            "125=0.5,-0.5,90",
            "--trajectory",
        ])
        .arg(format!("7={}", csv.display()))
        .args(["--markers", "4", "--seed", "3"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    stdout.read_line(&mut line).unwrap();
    let address = line
        .trim()
        .strip_prefix("fake-robotat listening on ")
        .expect("the listening line")
        .to_string();
    assert!(
        address.starts_with("127.0.0.1:") && !address.ends_with(":0"),
        "{line}"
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
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_flags_get_clear_errors() {
    let run = |args: &[&str]| {
        let output = Command::new(BINARY).args(args).output().unwrap();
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
