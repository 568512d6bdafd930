//! The whole loop over real parts: the host firmware on a pty against fake-3pi
//! and on loopback TCP against fake-robotat (object framing, marker offset
//! 3.2 rad, mocap noise and odometry slip on), the robot's true pose from
//! fake-3pi feeding the mocap, waypoints over TCP and telemetry over UDP.

mod common;

use common::{cross_track, fixture_route, start_of};
use fake_3pi::adapters::{Pty, Running, SharedFake3pi};
use fake_3pi::{Fake3pi, Fake3piConfig, TruePose};
use fake_robotat::{
    AgentConfig, Framing, MocapConfig, PlanarPose, PoseSource, Robotat, RobotatConfig,
};
use robotat_firmware::control::{Point, Pose};
use robotat_firmware::host::{self, HostConfig, HostIo};
use robotat_firmware::wire::encode_waypoint;
use robotat_firmware::{ControllerKind, Firmware, FirmwareConfig, FirmwareState};
use std::io::Write;
use std::net::{SocketAddr, TcpStream, UdpSocket};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

const AGENT: u32 = 125;

/// The mocap sees the fake 3pi's true pose.
struct RobotPose(SharedFake3pi);

impl PoseSource for RobotPose {
    fn pose(&mut self, id: u32, t: Duration) -> Option<PlanarPose> {
        if id != AGENT {
            return None;
        }
        let pose = self.0.lock().ok()?.true_pose_at(t);
        Some(PlanarPose {
            x: pose.x,
            y: pose.y,
            yaw: pose.theta,
        })
    }
}

/// fake-3pi on a pty and fake-robotat on loopback, running.
struct Rig {
    start: Instant,
    robot: SharedFake3pi,
    robot_port: Running,
    runtime: tokio::runtime::Runtime,
    server: tokio::task::JoinHandle<std::io::Result<()>>,
    stop_server: tokio::sync::oneshot::Sender<()>,
    core: Arc<Mutex<Robotat>>,
    io: HostIo,
    _telemetry: UdpSocket,
}

impl Rig {
    fn new(start_pose: Pose, seed: u64) -> Rig {
        let start = Instant::now();
        let initial = TruePose {
            x: start_pose.x,
            y: start_pose.y,
            theta: start_pose.theta,
        };
        let robot: SharedFake3pi = Arc::new(Mutex::new(Fake3pi::new(
            Fake3piConfig::default(),
            initial,
            seed,
        )));
        let pty = Pty::open(None).expect("pty");
        let serial = pty.slave_path().to_path_buf();
        let robot_port = pty
            .spawn(robot.clone(), start)
            .expect("fake-3pi on the pty");
        let config = RobotatConfig {
            framing: Framing::Object,
            mocap: MocapConfig {
                agents: vec![AgentConfig {
                    id: AGENT,
                    marker_yaw_offset_rad: 3.2,
                    ..AgentConfig::default()
                }],
                ..MocapConfig::default()
            },
            ..RobotatConfig::default()
        };
        let core = Arc::new(Mutex::new(
            Robotat::new(config, seed + 1).expect("robotat config"),
        ));
        let source: Arc<Mutex<dyn PoseSource>> = Arc::new(Mutex::new(RobotPose(robot.clone())));
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .enable_all()
            .build()
            .unwrap();
        let listener = runtime
            .block_on(tokio::net::TcpListener::bind("127.0.0.1:0"))
            .unwrap();
        let robotat_addr = listener.local_addr().unwrap();
        let (stop_server, stopped) = tokio::sync::oneshot::channel::<()>();
        let server = runtime.spawn(fake_robotat::server::serve(
            listener,
            core.clone(),
            source,
            start,
            async {
                let _ = stopped.await;
            },
        ));
        let telemetry = UdpSocket::bind("127.0.0.1:0").unwrap();
        let io = HostIo::new(HostConfig {
            robotat: robotat_addr,
            serial,
            waypoints_bind: "127.0.0.1:0".parse().unwrap(),
            telemetry: telemetry.local_addr().unwrap(),
        })
        .expect("host links");
        Rig {
            start,
            robot,
            robot_port,
            runtime,
            server,
            stop_server,
            core,
            io,
            _telemetry: telemetry,
        }
    }

    fn waypoints_addr(&self) -> SocketAddr {
        self.io.waypoints_addr().unwrap()
    }

    /// Runs the firmware until `keep_going` says stop; it sees the state, the true pose and the time.
    fn run(
        self,
        config: FirmwareConfig,
        mut keep_going: impl FnMut(&FirmwareState, TruePose, Duration) -> bool + Send + 'static,
    ) -> FirmwareState {
        let robot = self.robot.clone();
        let start = self.start;
        let mut io = self.io;
        let state = thread::spawn(move || {
            let mut firmware = Firmware::new(config);
            host::run(&mut firmware, &mut io, start, |firmware, _, now| {
                let pose = robot.lock().unwrap().true_pose_at(start.elapsed());
                keep_going(&firmware.state(), pose, now)
            });
            firmware.state()
        })
        .join()
        .expect("firmware thread");
        let _ = self.stop_server.send(());
        self.runtime.block_on(self.server).unwrap().unwrap();
        self.robot_port.stop();
        self.robot_port.join().unwrap();
        let counters = self.core.lock().unwrap().counters();
        eprintln!("firmware {state:?}\nserver {counters:?}");
        state
    }
}

fn reaches_a_goal_a_metre_away(controller: ControllerKind) {
    let rig = Rig::new(
        Pose {
            x: -0.5,
            y: 0.0,
            theta: 0.4,
        },
        3,
    );
    let goal = Point { x: 0.5, y: 0.0 };
    let config = FirmwareConfig {
        controller,
        first_goal: goal,
        v_max: 0.5,
        ..FirmwareConfig::default()
    };
    let arrived = Arc::new(Mutex::new(None));
    let arrived_in = arrived.clone();
    let state = rig.run(config, move |state, pose, now| {
        let distance = (pose.x - goal.x).hypot(pose.y - goal.y);
        let mut arrived = arrived_in.lock().unwrap();
        if arrived.is_none() && distance < 0.15 && state.localised && state.wheels.left_rpm == 0.0 {
            *arrived = Some((now, distance));
        }
        // Half a second more to see it stay; at most 20 s.
        now < Duration::from_secs(20)
            && !matches!(*arrived, Some((t, _)) if now >= t + Duration::from_millis(500))
    });
    let arrived = *arrived.lock().unwrap();
    eprintln!("{controller:?}: arrived (time, distance) {arrived:?}");
    assert!(
        arrived.is_some_and(|(_, d)| d < 0.15),
        "{controller:?} did not reach the goal: {state:?}"
    );
    assert!(
        state.mocap.corrections > 5 && state.serial.reports > 5,
        "{state:?}"
    );
    assert_eq!(
        state.mocap.malformed + state.serial.bad_reports,
        0,
        "{state:?}"
    );
}

#[test]
fn the_pid_reaches_a_goal_a_metre_away() {
    reaches_a_goal_a_metre_away(ControllerKind::Pid);
}

#[test]
fn the_lookahead_reaches_a_goal_a_metre_away() {
    reaches_a_goal_a_metre_away(ControllerKind::Lookahead);
}

fn follow_route_2(controller: ControllerKind) -> (f64, f64) {
    follow_route(
        2,
        FirmwareConfig {
            controller,
            ..FirmwareConfig::default()
        },
    )
}

/// Route `n` streamed at 0.7 m/s to a firmware configured by `config` (its
/// first goal and top speed set here); (max, mean) cross-track error.
fn follow_route(n: u8, config: FirmwareConfig) -> (f64, f64) {
    let route = fixture_route(n);
    let rig = Rig::new(start_of(&route), 5);
    let feeder = {
        let addr = rig.waypoints_addr();
        let route = route.clone();
        thread::spawn(move || {
            // Let the firmware localise first.
            thread::sleep(Duration::from_millis(500));
            let mut client = TcpStream::connect(addr).expect("waypoint server");
            client.set_nodelay(true).unwrap();
            let period = Duration::from_secs_f64(0.1 / 0.7);
            let begin = Instant::now();
            for (i, p) in route.iter().enumerate() {
                let due = begin + period * i as u32;
                thread::sleep(due.saturating_duration_since(Instant::now()));
                client
                    .write_all(&encode_waypoint(*p))
                    .expect("send waypoint");
            }
            client
        })
    };
    let end = *route.last().unwrap();
    let config = FirmwareConfig {
        first_goal: route[0],
        v_max: 0.7,
        ..config
    };
    let errors = Arc::new(Mutex::new((0.0f64, 0.0f64, 0u32, Duration::ZERO)));
    let errors_in = errors.clone();
    let route_in = route.clone();
    let state = rig.run(config, move |state, pose, now| {
        let mut e = errors_in.lock().unwrap();
        let here = Point {
            x: pose.x,
            y: pose.y,
        };
        let done = state.links.waypoints as usize == route_in.len() && here.distance(end) < 0.15;
        if now >= e.3 + Duration::from_millis(10) && now > Duration::from_millis(500) {
            let error = cross_track(&route_in, here);
            e.0 = e.0.max(error);
            e.1 += error;
            e.2 += 1;
            e.3 = now;
        }
        !done && now < Duration::from_secs(30)
    });
    drop(feeder.join().expect("feeder"));
    let (max, sum, count, _) = *errors.lock().unwrap();
    assert_eq!(state.links.waypoints as usize, route.len(), "{state:?}");
    (max, sum / f64::from(count.max(1)))
}

#[test]
fn on_route_2_at_0_7_m_s_the_lookahead_beats_the_pid_on_the_rig() {
    let pid = thread::spawn(|| follow_route_2(ControllerKind::Pid));
    let lookahead = follow_route_2(ControllerKind::Lookahead);
    let pid = pid.join().expect("pid run");
    eprintln!("route 2, 0.7 m/s over fake-robotat + fake-3pi: pid max {:.3} mean {:.3}; lookahead max {:.3} mean {:.3}", pid.0, pid.1, lookahead.0, lookahead.1);
    assert!(
        lookahead.0 < pid.0,
        "lookahead {lookahead:?} vs pid {pid:?}"
    );
}

/// The figures for the report, on the rig: `cargo test -p robotat-firmware
/// --test loop_e2e -- --ignored --nocapture` (about a minute).
#[test]
#[ignore]
fn rig_tracking_table() {
    for n in 1..=3 {
        for (name, config) in [
            ("pid field", FirmwareConfig::default()),
            (
                "pid published-sim",
                FirmwareConfig {
                    pid: robotat_firmware::control::PidGains::published_sim(),
                    ..FirmwareConfig::default()
                },
            ),
            (
                "lookahead",
                FirmwareConfig {
                    controller: ControllerKind::Lookahead,
                    ..FirmwareConfig::default()
                },
            ),
        ] {
            let (max, mean) = follow_route(n, config);
            eprintln!("rig route {n} {name:18} 0.7 m/s: max {max:.3} m mean {mean:.3} m");
        }
    }
}
