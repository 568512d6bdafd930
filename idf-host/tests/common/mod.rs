//! Shared by the idf-host tests: build a test app from tests/apps/, run it with a time limit and
//! collect its output, and make pty pairs to stand in for the 3pi's serial line.
#![allow(dead_code)]

pub mod rig;

use std::io::Read;
use std::os::fd::{AsRawFd, OwnedFd};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use std::sync::mpsc;
use std::time::{Duration, Instant};
use test_support::ChildGuard;

pub fn app_dir(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/apps")
        .join(name)
}

pub fn build(name: &str) -> PathBuf {
    match idf_host::build(&app_dir(name)) {
        Ok(exe) => exe,
        Err(e) => panic!("{e}"),
    }
}

/// How late (in 10 ms ticks) a real-clock wake-up may come on a shared, loaded 2-core machine:
/// generous, because lateness there is the host's, not the app's. Never early is strict; the
/// exact tick belongs to the virtual clock's tests (vclock.rs, timers.rs' `run_virtual`).
pub const LATE_TICKS: u32 = 25;

/// Replaces the number before `unit` in `line` with `~expected` after checking it lies in
/// expected..=expected+[`LATE_TICKS`]: never early, late within a generous bound.
pub fn ticks_about(line: &str, unit: &str, expected: u32) -> String {
    let Some(end) = line.find(unit) else {
        return line.to_string();
    };
    let start = line[..end].trim_end().rfind(' ').map_or(0, |i| i + 1);
    let n: u32 = line[start..end]
        .trim()
        .parse()
        .unwrap_or_else(|_| panic!("no count before {unit:?} in {line:?}"));
    assert!(n >= expected, "{line:?}: early, expected {expected}");
    assert!(
        n <= expected + LATE_TICKS,
        "{line:?}: expected {expected} (+{LATE_TICKS} for load)"
    );
    format!("{}~{expected} {}", &line[..start], &line[end..])
}

/// A running app whose stdout lines arrive on a channel; killed with its process group when
/// dropped (also when a test's assertion fails).
pub struct Running {
    pub child: ChildGuard,
    lines: mpsc::Receiver<String>,
    pub seen: Vec<String>,
}

pub fn spawn(exe: &Path, env: &[(&str, String)]) -> Running {
    let mut cmd = Command::new(exe);
    cmd.stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .stdin(Stdio::null());
    cmd.env_remove("HIL_NET_MAP").env_remove("HIL_SERIAL");
    for (k, v) in env {
        cmd.env(k, v);
    }
    let mut child = ChildGuard::spawn(&mut cmd).expect("spawn app");
    let (tx, lines) = mpsc::channel();
    for stream in [
        Box::new(child.stdout.take().unwrap()) as Box<dyn Read + Send>,
        Box::new(child.stderr.take().unwrap()),
    ] {
        let tx = tx.clone();
        std::thread::spawn(move || {
            let mut reader = std::io::BufReader::new(stream);
            let mut line = String::new();
            while std::io::BufRead::read_line(&mut reader, &mut line)
                .map(|n| n > 0)
                .unwrap_or(false)
            {
                if tx.send(line.trim_end().to_string()).is_err() {
                    break;
                }
                line.clear();
            }
        });
    }
    Running {
        child,
        lines,
        seen: Vec::new(),
    }
}

impl Running {
    /// Waits for a line containing `needle`; panics with everything seen after `timeout`.
    pub fn expect_line(&mut self, needle: &str, timeout: Duration) -> String {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(line) => {
                    self.seen.push(line.clone());
                    if line.contains(needle) {
                        return line;
                    }
                }
                Err(_) => panic!(
                    "no line with {needle:?} within {timeout:?}; output:\n{}",
                    self.seen.join("\n")
                ),
            }
        }
    }

    /// Waits for the process to end by itself.
    pub fn wait_exit(&mut self, timeout: Duration) -> std::process::ExitStatus {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(status) = self.child.try_wait().expect("wait") {
                return status;
            }
            assert!(
                Instant::now() < deadline,
                "app still running after {timeout:?}; output:\n{}",
                self.seen.join("\n")
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Drains what the app printed so far (until it is quiet for `quiet`).
    pub fn drain(&mut self, quiet: Duration) {
        while let Ok(line) = self.lines.recv_timeout(quiet) {
            self.seen.push(line);
        }
    }
}

/// 600 bytes, byte i = i % 256, so the reader can tell which were lost.
pub fn flood() -> Vec<u8> {
    (0..600u32).map(|i| (i % 256) as u8).collect()
}

/// The lines the app writes to a pty, as they come (without the '\n'; a '\r' stays).
pub struct PtyLines(mpsc::Receiver<String>);

impl PtyLines {
    /// The next line; panics after `timeout`.
    pub fn next(&self, timeout: Duration) -> String {
        self.0
            .recv_timeout(timeout)
            .unwrap_or_else(|_| panic!("no line from the app on the pty within {timeout:?}"))
    }

    /// Reads lines into `seen` up to and with `line` (each within `timeout`).
    pub fn until(&self, line: &str, timeout: Duration, seen: &mut Vec<String>) {
        loop {
            let got = self.next(timeout);
            let done = got == line;
            seen.push(got);
            if done {
                return;
            }
        }
    }
}

/// A pty pair in raw mode: the master for the test, the slave's path for the app.
pub struct Pty {
    pub master: std::fs::File,
    _slave: OwnedFd,
    pub path: String,
}

impl Pty {
    /// Reads the master on a thread of its own, line by line.
    pub fn lines(&self) -> PtyLines {
        let master = self.master.try_clone().expect("clone the pty master");
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let mut reader = std::io::BufReader::new(master);
            let mut line = Vec::new();
            while std::io::BufRead::read_until(&mut reader, b'\n', &mut line)
                .map(|n| n > 0)
                .unwrap_or(false)
            {
                let text = String::from_utf8_lossy(&line);
                if tx.send(text.trim_end_matches('\n').to_string()).is_err() {
                    break;
                }
                line.clear();
            }
        });
        PtyLines(rx)
    }
}

pub fn pty() -> Pty {
    use nix::sys::termios;
    let pair = nix::pty::openpty(None, None).expect("openpty");
    let mut tio = termios::tcgetattr(&pair.slave).expect("tcgetattr");
    termios::cfmakeraw(&mut tio);
    termios::tcsetattr(&pair.slave, termios::SetArg::TCSANOW, &tio).expect("tcsetattr");
    let path = std::fs::read_link(format!("/proc/self/fd/{}", pair.slave.as_raw_fd()))
        .expect("slave path")
        .to_string_lossy()
        .into_owned();
    Pty {
        master: std::fs::File::from(pair.master),
        _slave: pair.slave,
        path,
    }
}

/// The runtime's main_task lines (ESP-IDF 5.1+'s `components/freertos/app_startup.c`): two
/// before app_main, one when it returns.
pub const MAIN_TASK_LINES: [&str; 3] = [
    "main_task: Started on CPU0",
    "main_task: Calling app_main()",
    "main_task: Returned from app_main()",
];

/// Which of [`MAIN_TASK_LINES`] `line` is (`I (ms) main_task: …`), if any.
pub fn main_task_line(line: &str) -> Option<usize> {
    let (ms, text) = line.strip_prefix("I (")?.split_once(") ")?;
    if !ms.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    MAIN_TASK_LINES.iter().position(|l| *l == text)
}

/// Whether `line` is one of the runtime's main_task lines.
pub fn is_main_task_line(line: &str) -> bool {
    main_task_line(line).is_some()
}

/// `lines` less the two main_task lines before app_main, which must come first (an app that
/// may not return: its `Returned from app_main()` line, if any, stays).
pub fn after_start(lines: Vec<String>) -> Vec<String> {
    let first: Vec<Option<usize>> = lines.iter().take(2).map(|l| main_task_line(l)).collect();
    assert_eq!(
        first,
        [Some(0), Some(1)],
        "main_task's start lines first: {lines:#?}"
    );
    lines.into_iter().skip(2).collect()
}

/// The app's own lines: `lines` less the main_task lines, which must be there once each, in
/// order (the app returned from app_main).
pub fn app_lines(lines: Vec<String>) -> Vec<String> {
    let found: Vec<usize> = lines.iter().filter_map(|l| main_task_line(l)).collect();
    assert_eq!(
        found,
        [0, 1, 2],
        "main_task's three lines once each: {lines:#?}"
    );
    lines
        .into_iter()
        .filter(|l| !is_main_task_line(l))
        .collect()
}

/// The app's own output: `stdout` less the main_task lines ([`app_lines`]).
pub fn app_output(stdout: &str) -> String {
    let lines = app_lines(stdout.lines().map(str::to_string).collect());
    lines.iter().map(|l| format!("{l}\n")).collect()
}
