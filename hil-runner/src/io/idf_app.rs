//! An ESP-IDF app built for the host, as one more peer of the virtual-clock loop: a child
//! process whose every UART byte and socket operation arrives over its control channel
//! (`idf_host::vclock`) and lands on the same in-memory links the reference firmware uses
//! ([`MemoryIo`]) — the 32U4's UART, the Robotat connection, the waypoint port, the telemetry
//! datagrams. The app runs until every task is blocked; the loop then moves the clock to the
//! next instant anything happens and the app sees what the rig delivered by then.
//!
//! The lab's addresses are the app's own: a connect to the Robotat server (192.168.50.200:1883)
//! reaches fake-robotat, datagrams to the monitor PC (192.168.50.116:8888) the telemetry
//! monitor, and a listener on the waypoint port (5005) gets the route feeder's connection.
//! Anything else is refused, as on a lab network where nothing answers there.
//!
//! The colours of the app's LED strips (`espressif/led_strip`'s refreshes) are events of the
//! trace: `firmware: LED strip GPIO8: #ff0000, #000000`.
//!
//! The app's `esp_wifi_set_ps(mode)` reaches the rig too ([`IdfApp::take_power_save`]): the
//! run loop switches the Wi-Fi link's model ([`crate::model::link`]) to the mode the app chose.
//! The app's console (stdout, stderr) is read by [`FirmwareProcess`]'s threads; each line is
//! timed with the virtual instant of the turn in which the app printed it: before the clock
//! moves on, [`FirmwareProcess::settle_output`] waits until the readers have taken what the app
//! wrote ([`crate::model::console`] says what the time means).

use std::net::{Ipv4Addr, SocketAddrV4};
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use idf_host::vclock::{self, AppMessage, ControlLink, RigMessage, TurnEnd, WifiPs};
use robotat_firmware::memory::MemoryIo;
use robotat_firmware::RobotatLink;

use crate::error::RunError;
use crate::io::affinity::{self, LoopPin};
use crate::io::process::{FirmwareProcess, LineClock};
use crate::model::console::ConsoleLine;
use crate::model::failure::{FailureKind, FirmwareFailure};

/// The Robotat server in the lab.
pub const ROBOTAT: SocketAddrV4 = SocketAddrV4::new(Ipv4Addr::new(192, 168, 50, 200), 1883);
/// The monitor PC's telemetry port.
pub const MONITOR: SocketAddrV4 = SocketAddrV4::new(Ipv4Addr::new(192, 168, 50, 116), 8888);
/// The firmware's waypoint server port.
pub const WAYPOINT_PORT: u16 = 5005;
/// Where the route feeder connects from (the lab PC).
const FEEDER: SocketAddrV4 = SocketAddrV4::new(Ipv4Addr::new(192, 168, 50, 116), 50_500);
/// The UART wired to the 32U4.
const ROBOT_UART: u8 = 2;
/// Wall time a task may keep the CPU before it counts as never blocking.
pub const BUSY_LIMIT: Duration = Duration::from_secs(2);
/// Wall time a stopped app gets to close its channel and exit before it is signalled.
const STOP_LIMIT: Duration = Duration::from_millis(200);
/// Turns at one instant before the app counts as spinning on the rig.
const MAX_TURNS_AT_ONE_INSTANT: usize = 1000;
/// Socket ids the rig gives the connections it makes (the app counts its own from 1).
const RIG_SOCKETS: u32 = 0x8000_0000;

/// A host-built ESP-IDF app on the virtual clock.
pub struct IdfApp {
    /// The loop's thread on one CPU while the app runs.
    _cpu: LoopPin,
    process: FirmwareProcess,
    link: ControlLink,
    /// The app's earliest timeout, or none (it waits for the rig).
    next_timeout: Option<Duration>,
    started: bool,
    /// The channel closed: the app has ended.
    ended: bool,
    busy_limit: Option<Duration>,
    /// The app's socket connected to the Robotat server.
    robotat: Option<u32>,
    waypoint_listener: Option<u32>,
    /// The feeder's connection to the app (a rig socket id), once the app listens.
    waypoint_conn: Option<u32>,
    next_rig_socket: u32,
    /// Deliveries for the app's next turn.
    pending: Vec<RigMessage>,
    /// Last wheel command or pose request (run time), for the hang rule.
    last_activity: Option<Duration>,
    /// Events for the trace.
    events: Vec<String>,
    /// The power-save mode the app last set and the rig has not applied yet.
    power_save: Option<WifiPs>,
    /// The run time of the app's current turn (µs), which times its console lines.
    turn_at: Arc<AtomicU64>,
}

impl IdfApp {
    /// Starts the executable with a control channel; `gdb` holds it until a debugger attaches
    /// (and turns the busy-task limit off).
    pub fn start(exe: &Path, gdb: bool) -> Result<IdfApp, RunError> {
        let (link, app_end) =
            ControlLink::pair().map_err(|e| RunError::Setup(format!("control channel: {e}")))?;
        let mut env = vec![(
            vclock::CONTROL_FD_ENV.to_string(),
            vclock::CHILD_FD.to_string(),
        )];
        if gdb {
            env.push(("HIL_GDB_WAIT".into(), "1".into()));
        }
        // the app is the process itself: its pid is what /proc is peeked at and gdb attaches to
        let turn_at = Arc::new(AtomicU64::new(0));
        let clock = LineClock::Turn(turn_at.clone());
        // the loop's thread and the app take turns: one CPU for both (the app inherits it)
        let cpu = affinity::pin_loop_thread();
        // a run forked from the app's fork server costs no exec; under gdb, a process of its own
        let process = match gdb {
            true => FirmwareProcess::spawn_program(exe, &env, Some(app_end), clock)?,
            false => FirmwareProcess::fork_program(exe, &env, Some(app_end), clock)?,
        };
        if gdb {
            eprintln!(
                "hil-runner: firmware pid {}; {}; the busy-task limit is off",
                process.pid(),
                idf_host::gdb_hint(exe, process.pid())
            );
        }
        Ok(IdfApp {
            _cpu: cpu,
            process,
            link,
            next_timeout: None,
            started: false,
            ended: false,
            busy_limit: (!gdb).then_some(BUSY_LIMIT),
            robotat: None,
            waypoint_listener: None,
            waypoint_conn: None,
            next_rig_socket: RIG_SOCKETS,
            pending: Vec::new(),
            last_activity: None,
            events: Vec::new(),
            power_save: None,
            turn_at,
        })
    }

    /// When the app next wants the CPU by itself.
    pub fn next_wakeup(&self) -> Option<Duration> {
        if self.ended {
            return None;
        }
        self.next_timeout
    }

    /// Whether the app listens on the waypoint port (the feeder is connected from then on).
    pub fn waypoint_port_open(&self) -> bool {
        self.waypoint_conn.is_some()
    }

    /// The power-save mode the app set with `esp_wifi_set_ps` since the last call, if any.
    pub fn take_power_save(&mut self) -> Option<WifiPs> {
        self.power_save.take()
    }

    /// The events of the last polls, for the trace.
    pub fn take_events(&mut self) -> Vec<String> {
        std::mem::take(&mut self.events)
    }

    /// Gives the app what the rig delivered by `now` and runs it until it is idle again; what
    /// it sent lands in `io`. An `Err` is the firmware's failure (crash, hang, busy task).
    pub fn poll(&mut self, now: Duration, io: &mut MemoryIo) -> Result<(), FirmwareFailure> {
        if self.ended {
            io.serial_to_firmware.clear();
            io.robotat_to_firmware.clear();
            io.waypoints_to_firmware.clear();
            return Ok(());
        }
        if !self.started {
            // boot: the app runs from t = 0 until its tasks first block
            self.started = true;
            let turn = self.link.until_idle(self.busy_limit);
            self.take_turn(now, turn, io)?;
        }
        self.collect_deliveries(io);
        let due = self.next_timeout.is_some_and(|t| t <= now);
        if self.pending.is_empty() && !due {
            return self.check_alive(now);
        }
        self.begin_turns_at(now);
        for _ in 0..MAX_TURNS_AT_ONE_INSTANT {
            let events = std::mem::take(&mut self.pending);
            let turn = self.link.resume(now, events, self.busy_limit);
            self.take_turn(now, turn, io)?;
            if self.ended || self.pending.is_empty() {
                return self.check_alive(now);
            }
        }
        Err(FirmwareFailure::new(
            FailureKind::Hung,
            format!(
                "firmware spins at t = {:.3} s: {MAX_TURNS_AT_ONE_INSTANT} exchanges with the rig at one instant",
                now.as_secs_f64()
            ),
        ))
    }

    /// Moves the console's clock to `now`, once what the app printed before is read (so each
    /// line keeps the instant of the turn that printed it).
    fn begin_turns_at(&mut self, now: Duration) {
        let micros = now.as_micros().min(u128::from(u64::MAX)) as u64;
        if self.turn_at.load(Ordering::SeqCst) != micros {
            self.process.settle_output();
            self.turn_at.store(micros, Ordering::SeqCst);
        }
    }

    /// Bytes the rig's parts left for the app in `io`, as deliveries.
    fn collect_deliveries(&mut self, io: &mut MemoryIo) {
        if !io.serial_to_firmware.is_empty() {
            let bytes: Vec<u8> = io.serial_to_firmware.drain(..).collect();
            self.pending.push(RigMessage::UartRx {
                port: ROBOT_UART,
                bytes,
            });
        }
        if let Some(sock) = self.robotat {
            if !io.robotat_connected {
                // fake-robotat closed or reset the connection
                self.robotat = None;
                self.pending.push(RigMessage::TcpReset { sock });
            } else if !io.robotat_to_firmware.is_empty() {
                let bytes = io.robotat_to_firmware.drain(..).collect();
                self.pending.push(RigMessage::TcpData { sock, bytes });
            }
        }
        if let Some(sock) = self.waypoint_conn {
            if !io.waypoints_to_firmware.is_empty() {
                let bytes = io.waypoints_to_firmware.drain(..).collect();
                self.pending.push(RigMessage::TcpData { sock, bytes });
            }
        }
    }

    /// Applies what the app said in one turn.
    fn take_turn(
        &mut self,
        now: Duration,
        turn: Result<vclock::Turn, vclock::LinkError>,
        io: &mut MemoryIo,
    ) -> Result<(), FirmwareFailure> {
        let turn = turn.map_err(|e| {
            FirmwareFailure::new(
                FailureKind::Crashed,
                format!("firmware broke its control channel: {e}"),
            )
        })?;
        for message in turn.said {
            self.apply(now, message, io);
        }
        match turn.end {
            TurnEnd::Idle { next_timeout } => {
                self.next_timeout = next_timeout;
                Ok(())
            }
            TurnEnd::Closed => self.ended(now),
            TurnEnd::TimedOut(limit) => {
                let task = vclock::running_task(self.process.pid());
                let who = match task {
                    Some(name) => format!("task \"{name}\" never blocks"),
                    None => "no task gives the CPU back (a host call that never returns?)".into(),
                };
                Err(FirmwareFailure::new(
                    FailureKind::Hung,
                    format!(
                        "firmware hung at t = {:.3} s: {who} — it kept the CPU for {:.0} s of wall time \
                         while virtual time cannot move (a busy loop, or polling a clock instead of waiting)",
                        now.as_secs_f64(),
                        limit.as_secs_f64()
                    ),
                ))
            }
        }
    }

    /// The app closed its channel: it exited or crashed. Either ends its run as `crashed`,
    /// whatever the status, as on the real clock and for `exec:`: a firmware runs until the
    /// rig stops it (`app_main` returning leaves the process running its tasks).
    fn ended(&mut self, now: Duration) -> Result<(), FirmwareFailure> {
        self.ended = true;
        self.robotat = None;
        let status = self.process.wait_exit(Duration::from_secs(2));
        match status {
            Some(s) => {
                let failure = self.process.exit_failure(s);
                Err(FirmwareFailure::new(
                    failure.kind,
                    format!("{} at t = {:.3} s", failure.text, now.as_secs_f64()),
                ))
            }
            None => Err(FirmwareFailure::new(
                FailureKind::Crashed,
                format!(
                    "firmware closed its control channel at t = {:.3} s but did not exit",
                    now.as_secs_f64()
                ),
            )),
        }
    }

    fn apply(&mut self, now: Duration, message: AppMessage, io: &mut MemoryIo) {
        match message {
            AppMessage::UartTx { port, bytes } if port == ROBOT_UART => {
                self.last_activity = Some(now);
                io.serial_from_firmware.extend_from_slice(&bytes);
            }
            AppMessage::UartTx { port, bytes } => self.events.push(format!(
                "firmware: {} bytes to UART{port}, which is wired to nothing",
                bytes.len()
            )),
            AppMessage::TcpConnect { sock, to } if to == ROBOTAT => {
                if self.robotat.take().is_some() {
                    io.robotat_disconnect();
                }
                match io.robotat_connect() {
                    Ok(()) => {
                        self.robotat = Some(sock);
                        self.pending.push(RigMessage::TcpConnected { sock });
                    }
                    Err(_) => self.pending.push(RigMessage::TcpRefused {
                        sock,
                        errno: libc::ECONNREFUSED,
                    }),
                }
            }
            AppMessage::TcpConnect { sock, to } => {
                self.events.push(format!(
                    "firmware: connect to {to} refused (nothing answers there on the rig)"
                ));
                self.pending.push(RigMessage::TcpRefused {
                    sock,
                    errno: libc::ECONNREFUSED,
                });
            }
            AppMessage::TcpSend { sock, bytes } if Some(sock) == self.robotat => {
                self.last_activity = Some(now);
                io.robotat_from_firmware.extend_from_slice(&bytes);
            }
            AppMessage::TcpSend { .. } => {} // the feeder reads nothing
            AppMessage::TcpListen { sock, port } if port == WAYPOINT_PORT => {
                self.waypoint_listener = Some(sock);
                if self.waypoint_conn.is_none() {
                    let conn = self.next_rig_socket;
                    self.next_rig_socket += 1;
                    self.waypoint_conn = Some(conn);
                    self.pending.push(RigMessage::TcpAccepted {
                        listener: sock,
                        sock: conn,
                        peer: FEEDER,
                    });
                }
            }
            AppMessage::TcpListen { port, .. } => self.events.push(format!(
                "firmware: listens on port {port}; nothing on the rig connects there"
            )),
            AppMessage::Close { sock } => {
                if Some(sock) == self.robotat {
                    self.robotat = None;
                    io.robotat_disconnect();
                } else if Some(sock) == self.waypoint_conn {
                    self.waypoint_conn = None;
                    self.events
                        .push("firmware: closed the waypoint connection".into());
                } else if Some(sock) == self.waypoint_listener {
                    self.waypoint_listener = None;
                }
            }
            AppMessage::UdpSend { to, bytes, .. } if to == MONITOR => io.telemetry.push(bytes),
            AppMessage::UdpSend { to, bytes, .. } => self.events.push(format!(
                "firmware: {} byte datagram to {to}, which nothing on the rig receives",
                bytes.len()
            )),
            AppMessage::WifiPowerSave { mode } => self.power_save = Some(mode),
            AppMessage::LedStrip(strip) => self.events.push(format!(
                "firmware: LED strip GPIO{}: {}",
                strip.gpio,
                strip.hex_colors().join(", ")
            )),
            AppMessage::UdpBind { .. } | AppMessage::Hello { .. } | AppMessage::Idle { .. } => {}
        }
    }

    /// The hang rule of the real clock, on run time ([`crate::model::liveness::silence`]).
    fn check_alive(&self, now: Duration) -> Result<(), FirmwareFailure> {
        if self.ended || self.busy_limit.is_none() {
            return Ok(());
        }
        match crate::model::liveness::silence(
            self.last_activity,
            crate::model::liveness::STARTUP_GRACE,
            now,
        ) {
            Some(hung) => Err(hung),
            None => Ok(()),
        }
    }

    /// Ends the app (its whole process group); returns the failure to add, if it had ended by
    /// itself badly, its last output lines, its console and the console's timed lines.
    pub fn finish(mut self) -> (Option<FirmwareFailure>, String, String, Vec<ConsoleLine>) {
        self.process.settle_output();
        // a stopped app exits at once: once its channel closes its process is gone or going,
        // and `stop` has nothing left to signal (no grace period to sit out)
        if self.link.send(&[RigMessage::Stop]).is_ok() && self.link.wait_closed(STOP_LIMIT) {
            self.process.wait_exit(STOP_LIMIT);
        }
        let exited = self.process.stop();
        let failure = exited
            .filter(|s| !s.success() && s.signal() != Some(libc::SIGKILL))
            .map(|s| self.process.exit_failure(s));
        (
            failure,
            self.process.last_output(),
            self.process.console_log(),
            self.process.console_lines(),
        )
    }
}
