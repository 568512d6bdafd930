//! The rig's ends of the firmware's wires on the real clock: fake-3pi on its adapter
//! (the bench's serial device, the agent port for the remote PC, else a pty),
//! fake-robotat's tokio server on its own runtime thread (its clients behind the Wi-Fi
//! link, [`super::wifi`]), and the telemetry monitor's UDP socket.

use std::net::{IpAddr, SocketAddr, TcpListener, UdpSocket};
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

/// The monitor PC's UDP socket: every robot's telemetry datagrams, told apart by their source
/// address as the lab's monitor PC tells them (each robot sends from its own static address;
/// on loopback, [`crate::io::realtime::wiring::loopback_of`] its lab address). A reader thread
/// takes each datagram in as it comes (its send time, to the thread's wake-up) and puts it on
/// its robot's Wi-Fi link; each robot's run loop decodes those of its own that have arrived
/// ([`TelemetryStation::receive`]).
pub struct TelemetryMonitor {
    addr: SocketAddr,
    stations: Arc<Mutex<Stations>>,
    stop: Arc<AtomicBool>,
    reader: Option<std::thread::JoinHandle<()>>,
}

/// The robots the monitor knows, and the datagrams that came from none of them.
#[derive(Default)]
struct Stations {
    list: Vec<Station>,
    strays: u64,
    stray_from: Option<SocketAddr>,
}

/// One robot at the monitor: where its datagrams come from, the link they cross, and those on
/// their way.
struct Station {
    source: Option<IpAddr>,
    link: Option<SharedRealLink>,
    received: Received,
}

/// Datagrams on their way to the monitor, and how many found the queue full.
#[derive(Default)]
struct Received {
    in_flight: InFlight<Vec<u8>>,
    overflowed: u64,
}

/// Which of the stations (their source addresses, in order) a datagram from `from` belongs to:
/// the station with that address; a lone station that gave none takes every datagram (one
/// robot, as the monitor of a single-robot run hears it).
fn station_for(sources: &[Option<IpAddr>], from: IpAddr) -> Option<usize> {
    match sources {
        [None] => Some(0),
        _ => sources.iter().position(|s| *s == Some(from)),
    }
}

impl TelemetryMonitor {
    /// Binds `bind` and starts the reader.
    pub fn start(bind: &str, start: Instant) -> std::io::Result<Arc<TelemetryMonitor>> {
        let socket = UdpSocket::bind(bind)?;
        socket.set_read_timeout(Some(READER_POLL))?;
        let addr = socket.local_addr()?;
        let stations = Arc::new(Mutex::new(Stations::default()));
        let stop = Arc::new(AtomicBool::new(false));
        let reader = {
            let (stations, stop) = (stations.clone(), stop.clone());
            std::thread::Builder::new()
                .name("telemetry-monitor".into())
                .spawn(move || read_datagrams(&socket, start, &stations, &stop))?
        };
        Ok(Arc::new(TelemetryMonitor {
            addr,
            stations,
            stop,
            reader: Some(reader),
        }))
    }

    /// A robot's place at the monitor: its datagrams come from `source` (any source when it is
    /// the monitor's only robot and says none) and cross `link` if there is one.
    pub fn station(
        self: &Arc<Self>,
        source: Option<IpAddr>,
        link: Option<SharedRealLink>,
    ) -> TelemetryStation {
        let mut stations = self.stations.lock().unwrap_or_else(|e| e.into_inner());
        stations.list.push(Station {
            source,
            link,
            received: Received::default(),
        });
        TelemetryStation {
            monitor: self.clone(),
            index: stations.list.len() - 1,
        }
    }

    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }
}

/// One robot's telemetry at the monitor ([`TelemetryMonitor::station`]).
pub struct TelemetryStation {
    monitor: Arc<TelemetryMonitor>,
    index: usize,
}

impl TelemetryStation {
    /// Where the robot's firmware sends its telemetry.
    pub fn local_addr(&self) -> SocketAddr {
        self.monitor.addr
    }

    /// Decodes the robot's datagrams arrived by `now` into the step: the latest one's
    /// telemetry, an event for each undecodable one, and one for datagrams the full queue
    /// turned away. The first robot's step also names datagrams that came from no robot's
    /// address.
    pub fn receive(&self, now: Duration, step: &mut TraceStep) {
        let Ok(mut stations) = self.monitor.stations.lock() else {
            return;
        };
        if self.index == 0 && stations.strays > 0 {
            let from = stations
                .stray_from
                .map(|a| a.to_string())
                .unwrap_or_default();
            step.events.push(format!(
                "telemetry: {} datagrams from {from}, which is no robot's address (a firmware \
                 that does not send from HIL_ADDRESS)",
                stations.strays
            ));
            stations.strays = 0;
        }
        let Some(station) = stations.list.get_mut(self.index) else {
            return;
        };
        let received = &mut station.received;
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
/// Datagrams on their way at most, per robot (a firmware sends one per control period).
const MAX_IN_FLIGHT: usize = 1024;

/// The reader: each datagram onto its robot's link at the time it came, until `stop`.
fn read_datagrams(
    socket: &UdpSocket,
    start: Instant,
    stations: &Mutex<Stations>,
    stop: &AtomicBool,
) {
    let mut datagram = [0u8; 512];
    while !stop.load(Ordering::Relaxed) {
        let Ok((n, from)) = socket.recv_from(&mut datagram) else {
            continue;
        };
        let sent = start.elapsed();
        let Ok(mut stations) = stations.lock() else {
            return;
        };
        let sources: Vec<Option<IpAddr>> = stations.list.iter().map(|s| s.source).collect();
        let Some(index) = station_for(&sources, from.ip()) else {
            stations.strays += 1;
            stations.stray_from = Some(from);
            continue;
        };
        let station = &mut stations.list[index];
        let at = station
            .link
            .as_ref()
            .and_then(|l| {
                l.lock()
                    .ok()
                    .map(|mut l| l.arrival(sent, Direction::Uplink))
            })
            .unwrap_or(sent);
        if station.received.in_flight.len() < MAX_IN_FLIGHT {
            station.received.in_flight.send(at, datagram[..n].to_vec());
        } else {
            station.received.overflowed += 1;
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
        let monitor = TelemetryMonitor::start("127.0.0.1:0", start)
            .unwrap()
            .station(None, Some(Arc::new(Mutex::new(link))));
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

    /// What the stations take in, per station, and their events, until `until` holds of
    /// them (or 5 s).
    fn collect(
        stations: &[&TelemetryStation],
        start: Instant,
        until: impl Fn(&[Vec<Telemetry>], &[String]) -> bool,
    ) -> (Vec<Vec<Telemetry>>, Vec<String>) {
        let mut got = vec![Vec::new(); stations.len()];
        let mut events = Vec::new();
        let deadline = Instant::now() + Duration::from_secs(5);
        while !until(&got, &events) && Instant::now() < deadline {
            for (i, station) in stations.iter().enumerate() {
                let mut step = TraceStep::default();
                station.receive(start.elapsed(), &mut step);
                got[i].extend(step.telemetry);
                events.extend(step.events);
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        (got, events)
    }

    #[test]
    fn robots_are_told_apart_by_source_address_and_strays_are_named() {
        let start = Instant::now();
        let monitor = TelemetryMonitor::start("127.0.0.1:0", start).unwrap();
        let a: IpAddr = "127.168.50.101".parse().unwrap();
        let b: IpAddr = "127.168.50.102".parse().unwrap();
        let (first, second) = (
            monitor.station(Some(a), None),
            monitor.station(Some(b), None),
        );
        let telemetry = |x: f64| Telemetry {
            x,
            y: 0.0,
            theta_k: 0.0,
            xg: 0.0,
            yg: 0.0,
        };
        let send = |from: IpAddr, x: f64| {
            let socket = UdpSocket::bind((from, 0)).unwrap();
            socket
                .send_to(
                    encode_telemetry(&telemetry(x)).as_bytes(),
                    monitor.local_addr(),
                )
                .unwrap();
        };
        send(b, 2.0);
        send(a, 1.0);
        send("127.0.0.1".parse().unwrap(), 9.0);
        let (got, events) = collect(&[&first, &second], start, |got, events| {
            got.iter().all(|g| !g.is_empty()) && !events.is_empty()
        });
        assert_eq!(got, vec![vec![telemetry(1.0)], vec![telemetry(2.0)]]);
        assert_eq!(events.len(), 1, "{events:?}");
        assert!(
            events[0].contains("1 datagrams from 127.0.0.1:") && events[0].contains("no robot's"),
            "{events:?}"
        );
    }

    #[test]
    fn a_lone_robot_without_an_address_hears_every_source() {
        let sources = [None];
        assert_eq!(station_for(&sources, "127.0.0.1".parse().unwrap()), Some(0));
        assert_eq!(station_for(&sources, "127.9.9.9".parse().unwrap()), Some(0));
        let a: IpAddr = "127.168.50.101".parse().unwrap();
        assert_eq!(station_for(&[Some(a)], "127.0.0.1".parse().unwrap()), None);
        assert_eq!(station_for(&[None, Some(a)], a), Some(1));
        assert_eq!(
            station_for(&[None, Some(a)], "127.0.0.1".parse().unwrap()),
            None
        );
    }
}
