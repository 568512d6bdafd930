//! The rig in a few lines, for the virtual-clock tests: a scripted ControlLink peer that answers
//! connects to the Robotat address and "ping"s, accepts on 5005, and delivers scripted messages
//! at their instants.

use std::net::{Ipv4Addr, SocketAddrV4};
use std::process::{Command, Stdio};
use std::time::Duration;

use idf_host::vclock::{self, AppMessage, ControlLink, RigMessage, Turn, TurnEnd};
use test_support::ChildGuard;

pub const ROBOTAT: SocketAddrV4 = SocketAddrV4::new(Ipv4Addr::new(192, 168, 50, 200), 1883);
pub const WALL_LIMIT: Option<Duration> = Some(Duration::from_secs(10));

/// A rig in a few lines: answers the app the way the test script says, moving the clock to the
/// app's next timeout or the next scripted delivery.
pub struct ScriptedRig {
    pub link: ControlLink,
    pub child: ChildGuard,
    now: Duration,
    pub next_timeout: Option<Duration>,
    /// (when, what) deliveries still to make, in time order.
    script: Vec<(Duration, RigMessage)>,
    /// Everything the app said, with the instant it said it.
    said: Vec<(Duration, AppMessage)>,
}

/// Builds `app` and starts it on the virtual clock: the rig's end of the channel, and the app with
/// its stdout piped, killed with its process group when the guard is dropped.
pub fn spawn_virtual(app: &str) -> (ControlLink, ChildGuard) {
    spawn_virtual_exe(&super::build(app))
}

/// Starts the built `exe` on the virtual clock, as [`spawn_virtual`].
pub fn spawn_virtual_exe(exe: &std::path::Path) -> (ControlLink, ChildGuard) {
    let (link, app_end) = ControlLink::pair().unwrap();
    let mut cmd = Command::new(exe);
    cmd.stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .stdin(Stdio::null());
    vclock::attach(&mut cmd, app_end);
    let child = ChildGuard::spawn(&mut cmd).unwrap();
    drop(cmd); // it holds the app's end of the channel: the app's exit must close it
    (link, child)
}

impl ScriptedRig {
    pub fn start(app: &str, script: Vec<(Duration, RigMessage)>) -> ScriptedRig {
        let (link, child) = spawn_virtual(app);
        let mut rig = ScriptedRig {
            link,
            child,
            now: Duration::ZERO,
            next_timeout: None,
            script,
            said: Vec::new(),
        };
        let turn = rig.link.until_idle(WALL_LIMIT).unwrap();
        rig.take(turn);
        rig
    }

    /// Records what the app said and answers what needs an answer at once.
    fn take(&mut self, turn: Turn) -> Vec<RigMessage> {
        self.next_timeout = match turn.end {
            TurnEnd::Idle { next_timeout } => next_timeout,
            TurnEnd::Closed => None,
            TurnEnd::TimedOut(limit) => panic!("the app kept the CPU for {limit:?}"),
        };
        let mut answers = Vec::new();
        for m in turn.said {
            match &m {
                AppMessage::TcpConnect { sock, to } if *to == ROBOTAT => {
                    answers.push(RigMessage::TcpConnected { sock: *sock })
                }
                AppMessage::TcpConnect { sock, .. } => answers.push(RigMessage::TcpRefused {
                    sock: *sock,
                    errno: libc::ECONNREFUSED,
                }),
                AppMessage::TcpSend { sock, bytes } if bytes == b"ping" => {
                    answers.push(RigMessage::TcpData {
                        sock: *sock,
                        bytes: b"pong".to_vec(),
                    })
                }
                AppMessage::TcpListen { sock, port: 5005 } => {
                    let peer = SocketAddrV4::new(Ipv4Addr::new(192, 168, 50, 116), 40000);
                    answers.push(RigMessage::TcpAccepted {
                        listener: *sock,
                        sock: 0x8000_0001,
                        peer,
                    });
                    answers.push(RigMessage::TcpData {
                        sock: 0x8000_0001,
                        bytes: b"12345678".to_vec(),
                    });
                    answers.push(RigMessage::TcpEof { sock: 0x8000_0001 });
                }
                _ => {}
            }
            self.said.push((self.now, m));
        }
        answers
    }

    /// Runs the app until it exits; returns its stdout.
    pub fn run_to_exit(mut self) -> (Vec<String>, Vec<(Duration, AppMessage)>) {
        let mut answers = Vec::new();
        for _ in 0..10_000 {
            let next_script = self.script.first().map(|(t, _)| *t);
            let next = if answers.is_empty() {
                match (self.next_timeout, next_script) {
                    (Some(a), Some(b)) => a.min(b),
                    (a, b) => match a.or(b) {
                        Some(t) => t,
                        None => break, // nothing can happen any more
                    },
                }
            } else {
                self.now
            };
            self.now = next;
            let mut events = std::mem::take(&mut answers);
            while self.script.first().is_some_and(|(t, _)| *t <= next) {
                events.push(self.script.remove(0).1);
            }
            let turn = self.link.resume(next, events, WALL_LIMIT).unwrap();
            let closed = turn.end == TurnEnd::Closed;
            answers = self.take(turn);
            if closed {
                break;
            }
        }
        drop(self.link); // the app stops when the rig goes away
        let out = self.child.wait_with_output().unwrap();
        let lines: Vec<String> = String::from_utf8_lossy(&out.stdout)
            .lines()
            .map(str::to_string)
            .collect();
        assert!(out.status.success(), "{:?}: {lines:#?}", out.status);
        (lines, self.said)
    }
}

pub fn ms(n: f64) -> Duration {
    Duration::from_secs_f64(n / 1000.0)
}

/// UART 2 receives `bytes` at `at_ms`.
pub fn uart_rx(at_ms: f64, bytes: &[u8]) -> (Duration, RigMessage) {
    (
        ms(at_ms),
        RigMessage::UartRx {
            port: 2,
            bytes: bytes.to_vec(),
        },
    )
}
