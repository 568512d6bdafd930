//! The rig's ends of the firmware's wires on the real clock: fake-3pi on its adapter
//! (the bench's serial device, the agent port for the remote PC, else a pty),
//! fake-robotat's tokio server on its own runtime thread (its clients behind the Wi-Fi
//! link, [`super::wifi`]), and the telemetry monitor's UDP socket.

use std::net::{SocketAddr, TcpListener, UdpSocket};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use fake_3pi::adapters::{AgentPort, Pty, Running, SerialDevice, SharedFake3pi};
use fake_robotat::link::SharedLink;
use fake_robotat::{PoseSource, Robotat};

use super::poses::SharedPoses;
use super::wifi::SharedRealLink;
use crate::link::{Direction, InFlight};
use crate::run::{RunError, Setup};
use crate::scenario::Control;
use crate::trace::TraceStep;

/// Datagrams the monitor takes in one tick, at most.
const MAX_DATAGRAMS_PER_TICK: usize = 64;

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
                    crate::bench::next_step_for_device("bench.serial", path, &e)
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
    /// behind `link`; the error names what failed beside the I/O error.
    pub fn start(
        bind: &str,
        core: Arc<Mutex<Robotat>>,
        poses: SharedPoses,
        link: SharedLink,
        start: Instant,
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
                    if let Err(e) = fake_robotat::server::serve_over(
                        listener, core, source, link, start, shutdown,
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

/// The monitor PC's UDP socket: the firmware's telemetry datagrams, each taken in when the
/// Wi-Fi link says it arrives.
pub struct TelemetryMonitor {
    socket: UdpSocket,
    in_flight: InFlight<Vec<u8>>,
}

impl TelemetryMonitor {
    /// Binds `bind` (non-blocking).
    pub fn bind(bind: &str) -> std::io::Result<TelemetryMonitor> {
        let socket = UdpSocket::bind(bind)?;
        socket.set_nonblocking(true)?;
        Ok(TelemetryMonitor {
            socket,
            in_flight: InFlight::new(),
        })
    }

    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// Reads the datagrams waiting (sent about `now`) onto the link, and decodes those
    /// arrived by `now` into the step: the latest one's telemetry, an event for each
    /// undecodable one.
    pub fn receive(&mut self, now: Duration, link: Option<&SharedRealLink>, step: &mut TraceStep) {
        let mut datagram = [0u8; 512];
        for _ in 0..MAX_DATAGRAMS_PER_TICK {
            let Ok((n, _)) = self.socket.recv_from(&mut datagram) else {
                break;
            };
            let at = link
                .and_then(|l| l.lock().ok().map(|mut l| l.arrival(now, Direction::Uplink)))
                .unwrap_or(now);
            self.in_flight.send(at, datagram[..n].to_vec());
        }
        while let Some(datagram) = self.in_flight.arrived(now) {
            match robot_wire::decode_telemetry(&datagram) {
                Some(t) => step.telemetry = Some(t),
                None => step.events.push(format!(
                    "telemetry: undecodable datagram ({} bytes)",
                    datagram.len()
                )),
            }
        }
    }
}
