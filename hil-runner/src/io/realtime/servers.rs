//! The rig's ends of the firmware's wires on the real clock: fake-3pi on its adapter
//! (the bench's serial device, the agent port for the remote PC, else a pty),
//! fake-robotat's tokio server on its own runtime thread (its clients behind the Wi-Fi
//! link, [`super::wifi`]), and the telemetry monitor's UDP socket.

use std::net::{SocketAddr, TcpListener, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use fake_3pi::adapters::{AgentPort, Pty, Running, SerialDevice, SharedFake3pi};
use fake_robotat::link::SharedLink;
use fake_robotat::{PoseSource, Robotat};

use super::poses::SharedPoses;
use super::wifi::SharedRealLink;
use crate::error::RunError;
use crate::model::link::{Direction, InFlight};
use crate::model::scenario::Control;
use crate::model::setup::Setup;
use crate::model::trace::TraceStep;

/// fake-3pi on the adapter the run needs: the bench's serial device, the agent port
/// (127.0.0.1:0) when the remote PC drives, else a pty.
pub fn open_robot(
    setup: &Setup,
    bench: bool,
    core: &SharedFake3pi,
    start: Instant,
) -> Result<Running, RunError> {
    let setup_err =
        |what: &'static str| move |e: std::io::Error| RunError::Setup(format!("{what}: {e}"));
    if bench {
        let path = &setup.bench.serial;
        SerialDevice::open(path, setup.robot.baud)
            .map_err(|e| {
                RunError::Setup(format!(
                    "serial device {path}: {e}{}",
                    crate::io::bench::next_step_for_device("bench.serial", path, &e)
                ))
            })?
            .spawn(core.clone(), start)
    } else if setup.control == Control::Remote {
        AgentPort::bind(([127, 0, 0, 1], 0).into())
            .map_err(setup_err("agent port"))?
            .spawn(core.clone(), start)
    } else {
        Pty::open(None)
            .map_err(setup_err("pty"))?
            .spawn(core.clone(), start)
    }
    .map_err(setup_err("fake-3pi adapter"))
}

/// fake-robotat's tokio server on its own runtime thread.
pub struct RobotatServer {
    pub addr: SocketAddr,
    shutdown: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl RobotatServer {
    /// Binds `bind` and serves `core`'s answers with the poses of `poses`, each client
    /// behind `link`, its sessions under `tag` (one robot's, on a core several robots share);
    /// the error names what failed beside the I/O error.
    pub fn start(
        bind: &str,
        core: Arc<Mutex<Robotat>>,
        poses: SharedPoses,
        link: SharedLink,
        start: Instant,
        tag: u32,
    ) -> Result<RobotatServer, (String, std::io::Error)> {
        let failed = |e: std::io::Error| (format!("fake-robotat on {bind}: {e}"), e);
        let listener = TcpListener::bind(bind).map_err(failed)?;
        let addr = listener
            .local_addr()
            .and_then(|a| listener.set_nonblocking(true).map(|()| a))
            .map_err(failed)?;
        let (tx, rx) = tokio::sync::oneshot::channel::<()>();
        let source: Arc<Mutex<dyn PoseSource>> = poses;
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .map_err(|e| (format!("tokio runtime: {e}"), e))?;
        let thread = std::thread::Builder::new()
            .name("fake-robotat".into())
            .spawn(move || {
                runtime.block_on(async move {
                    let listener = match tokio::net::TcpListener::from_std(listener) {
                        Ok(l) => l,
                        Err(e) => return tracing::error!("fake-robotat listener: {e}"),
                    };
                    let shutdown = async {
                        let _ = rx.await;
                    };
                    if let Err(e) = fake_robotat::server::serve_tagged(
                        listener, core, source, link, start, tag, shutdown,
                    )
                    .await
                    {
                        tracing::error!("fake-robotat server: {e}");
                    }
                })
            })
            .map_err(|e| (format!("fake-robotat thread: {e}"), e))?;
        Ok(RobotatServer {
            addr,
            shutdown: Some(tx),
            thread: Some(thread),
        })
    }

    pub fn stop(mut self) {
        if let Some(tx) = self.shutdown.take() {
            let _ = tx.send(());
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The monitor PC's UDP socket: the firmware's telemetry datagrams. A reader thread takes
/// each one in as it comes (its send time, to the thread's wake-up) and puts it on the Wi-Fi
/// link; the run loop decodes those that have arrived.
pub struct TelemetryMonitor {
    addr: SocketAddr,
    received: Arc<Mutex<Received>>,
    stop: Arc<AtomicBool>,
    reader: Option<std::thread::JoinHandle<()>>,
}

/// Datagrams on their way to the monitor, and how many found the queue full.
#[derive(Default)]
struct Received {
    in_flight: InFlight<Vec<u8>>,
    overflowed: u64,
}

impl TelemetryMonitor {
    /// Binds `bind` and starts the reader; datagrams cross `link` if there is one.
    pub fn start(
        bind: &str,
        start: Instant,
        link: Option<SharedRealLink>,
    ) -> std::io::Result<TelemetryMonitor> {
        let socket = UdpSocket::bind(bind)?;
        socket.set_read_timeout(Some(READER_POLL))?;
        let addr = socket.local_addr()?;
        let received = Arc::new(Mutex::new(Received::default()));
        let stop = Arc::new(AtomicBool::new(false));
        let reader = {
            let (received, stop) = (received.clone(), stop.clone());
            std::thread::Builder::new()
                .name("telemetry-monitor".into())
                .spawn(move || read_datagrams(&socket, start, link, &received, &stop))?
        };
        Ok(TelemetryMonitor {
            addr,
            received,
            stop,
            reader: Some(reader),
        })
    }

    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// Decodes the datagrams arrived by `now` into the step: the latest one's telemetry, an
    /// event for each undecodable one, and one for datagrams the full queue turned away.
    pub fn receive(&self, now: Duration, step: &mut TraceStep) {
        let Ok(mut received) = self.received.lock() else {
            return;
        };
        while let Some(datagram) = received.in_flight.arrived(now) {
            match robot_wire::decode_telemetry(&datagram) {
                Some(t) => step.telemetry = Some(t),
                None => step.events.push(format!(
                    "telemetry: undecodable datagram ({} bytes)",
                    datagram.len()
                )),
            }
        }
        if received.overflowed > 0 {
            step.events.push(format!(
                "telemetry: {} datagrams dropped (more than {MAX_IN_FLIGHT} on their way)",
                received.overflowed
            ));
            received.overflowed = 0;
        }
    }
}

impl Drop for TelemetryMonitor {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(reader) = self.reader.take() {
            let _ = reader.join();
        }
    }
}

/// How long the reader waits for a datagram before it looks whether to stop.
const READER_POLL: Duration = Duration::from_millis(20);
/// Datagrams on their way at most (a firmware sends one per control period).
const MAX_IN_FLIGHT: usize = 1024;

/// The reader: each datagram onto the link at the time it came, until `stop`.
fn read_datagrams(
    socket: &UdpSocket,
    start: Instant,
    link: Option<SharedRealLink>,
    received: &Mutex<Received>,
    stop: &AtomicBool,
) {
    let mut datagram = [0u8; 512];
    while !stop.load(Ordering::Relaxed) {
        let Ok((n, _)) = socket.recv_from(&mut datagram) else {
            continue;
        };
        let sent = start.elapsed();
        let at = link
            .as_ref()
            .and_then(|l| {
                l.lock()
                    .ok()
                    .map(|mut l| l.arrival(sent, Direction::Uplink))
            })
            .unwrap_or(sent);
        let Ok(mut received) = received.lock() else {
            return;
        };
        if received.in_flight.len() < MAX_IN_FLIGHT {
            received.in_flight.send(at, datagram[..n].to_vec());
        } else {
            received.overflowed += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::realtime::wifi::RealLink;
    use crate::model::link::{LinkConfig, Profile, WifiLink};
    use robot_wire::{encode_telemetry, Telemetry};

    #[test]
    fn telemetry_arrives_over_the_link_and_garbage_is_named() {
        let start = Instant::now();
        let link = RealLink::new(WifiLink::new(
            LinkConfig {
                profile: Profile::Esp32NoSleep,
                ..LinkConfig::default()
            },
            3,
        ));
        let monitor =
            TelemetryMonitor::start("127.0.0.1:0", start, Some(Arc::new(Mutex::new(link))))
                .unwrap();
        let firmware = UdpSocket::bind("127.0.0.1:0").unwrap();
        let sent = Telemetry {
            x: 1.25,
            y: -0.5,
            theta_k: 0.75,
            xg: 2.0,
            yg: 0.0,
        };
        firmware
            .send_to(encode_telemetry(&sent).as_bytes(), monitor.local_addr())
            .unwrap();
        firmware
            .send_to(b"{not telemetry", monitor.local_addr())
            .unwrap();
        // nothing has crossed the link at t = 0: each way takes 1.5 ms at least
        let mut step = TraceStep::default();
        monitor.receive(Duration::ZERO, &mut step);
        assert!(step.telemetry.is_none() && step.events.is_empty());
        let mut telemetry = None;
        let mut events = Vec::new();
        let deadline = Instant::now() + Duration::from_secs(5);
        while (telemetry.is_none() || events.is_empty()) && Instant::now() < deadline {
            let mut step = TraceStep::default();
            monitor.receive(start.elapsed(), &mut step);
            telemetry = telemetry.or(step.telemetry);
            events.extend(step.events);
            std::thread::sleep(Duration::from_millis(2));
        }
        assert_eq!(telemetry, Some(sent));
        assert_eq!(events.len(), 1, "{events:?}");
        assert!(events[0].contains("undecodable"), "{events:?}");
    }
}
