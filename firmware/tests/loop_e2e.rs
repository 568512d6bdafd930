//! The whole loop over real parts: the host firmware on a pty against fake-3pi
//! and on loopback TCP against fake-robotat (object framing, marker offset
//! 3.2 rad, mocap noise on), with the robot's true pose from fake-3pi feeding
//! the mocap. The robot reaches a goal 1 m away.

use fake_3pi::adapters::{Pty, SharedFake3pi};
use fake_3pi::{Fake3pi, Fake3piConfig, TruePose};
use fake_robotat::{
    AgentConfig, Framing, MocapConfig, PlanarPose, PoseSource, Robotat, RobotatConfig,
};
use robotat_firmware::control::Point;
use robotat_firmware::host::{self, HostConfig, HostIo};
use robotat_firmware::{ControllerKind, Firmware, FirmwareConfig};
use std::net::UdpSocket;
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

const AGENT: u32 = 125;
const DEADLINE: Duration = Duration::from_secs(20);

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

fn reaches_a_goal_a_metre_away(controller: ControllerKind) {
    let start = Instant::now();
    let robot: SharedFake3pi = Arc::new(Mutex::new(Fake3pi::new(
        Fake3piConfig::default(),
        TruePose {
            x: -0.5,
            y: 0.0,
            theta: 0.4,
        },
        3,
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
    let core = Arc::new(Mutex::new(Robotat::new(config, 4).expect("robotat config")));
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
    let mut io = HostIo::new(HostConfig {
        robotat: robotat_addr,
        serial,
        waypoints_bind: "127.0.0.1:0".parse().unwrap(),
        telemetry: telemetry.local_addr().unwrap(),
    })
    .expect("host links");
    let goal = Point { x: 0.5, y: 0.0 };
    let firmware_config = FirmwareConfig {
        controller,
        first_goal: goal,
        v_max: 0.5,
        ..FirmwareConfig::default()
    };
    let firmware_thread = {
        let robot = robot.clone();
        thread::spawn(move || {
            let mut firmware = Firmware::new(firmware_config);
            let mut arrived_at = None;
            host::run(&mut firmware, &mut io, start, |firmware, _, now| {
                let pose = robot.lock().unwrap().true_pose();
                let distance = (pose.x - goal.x).hypot(pose.y - goal.y);
                let stopped = firmware.state().wheels.left_rpm == 0.0 && firmware.state().localised;
                if distance < 0.15 && stopped && arrived_at.is_none() {
                    arrived_at = Some(now);
                }
                // Half a second more to see it stay.
                now < DEADLINE
                    && !matches!(arrived_at, Some(t) if now >= t + Duration::from_millis(500))
            });
            (firmware.state(), arrived_at)
        })
    };
    let (state, arrived_at) = firmware_thread.join().expect("firmware thread");
    let pose = robot.lock().unwrap().true_pose_at(start.elapsed());
    let _ = stop_server.send(());
    runtime.block_on(server).unwrap().unwrap();
    robot_port.stop();
    robot_port.join().unwrap();
    let counters = core.lock().unwrap().counters();
    eprintln!("{controller:?}: arrived at {arrived_at:?}, true pose {pose:?}, {state:?}, server {counters:?}");
    let distance = (pose.x - goal.x).hypot(pose.y - goal.y);
    assert!(
        arrived_at.is_some() && distance < 0.15,
        "{controller:?}: {distance:.3} m from the goal: {state:?}"
    );
    assert!(
        state.mocap.corrections > 5 && state.serial.reports > 5,
        "{state:?}"
    );
    assert_eq!(state.mocap.malformed, 0, "{:?}", state.mocap);
}

#[test]
fn the_pid_reaches_a_goal_a_metre_away() {
    reaches_a_goal_a_metre_away(ControllerKind::Pid);
}

#[test]
fn the_lookahead_reaches_a_goal_a_metre_away() {
    reaches_a_goal_a_metre_away(ControllerKind::Lookahead);
}
