//! The host links over real loopback sockets and a pty: the pose request on
//! TCP, wheel commands and odometry on the pty, waypoints on TCP, telemetry on
//! UDP, and a reconnect after the Robotat server drops the connection.

use fake_3pi::Fake3piConfig;
use fake_robotat::{
    AgentConfig, Motion, Outcome, PlanarPose, Robotat, RobotatConfig, ScriptedPoses, VisibilityMode,
};
use nix::fcntl::{fcntl, FcntlArg, OFlag};
use nix::pty::openpty;
use robot_wire::{encode_waypoint, Decoded, OdometryReport, WheelCommandDecoder};
use robotat_firmware::control::Point;
use robotat_firmware::host::{self, HostConfig, HostIo};
use robotat_firmware::{Firmware, FirmwareConfig};
use std::fs::File;
use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream, UdpSocket};
use std::os::fd::AsRawFd;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::thread;
use std::time::{Duration, Instant};

/// The robot's own address on loopback (robot 7 of a fleet, 192.168.50.107 in the lab).
const ROBOT_ADDRESS: &str = "127.168.50.107";
const DEADLINE: Duration = Duration::from_secs(10);

/// A Robotat server: fake-robotat's core (agent 125 at the origin, heading 0, marker offset
/// 3.2 rad) behind a blocking loop that reports what it reads and drops the first connection
/// after `drop_after` replies.
fn robotat_server(
    listener: TcpListener,
    drop_after: usize,
    events: mpsc::Sender<String>,
    stop: Arc<AtomicBool>,
) {
    listener.set_nonblocking(true).unwrap();
    let mut config = RobotatConfig::default();
    config.mocap.visibility = VisibilityMode::Everywhere;
    config.mocap.agents.push(AgentConfig {
        id: 125,
        marker_yaw_offset_rad: 3.2,
        ..AgentConfig::default()
    });
    let mut robotat = Robotat::new(config, 1).expect("valid mocap config");
    let mut poses = ScriptedPoses::new();
    poses.insert(125, Motion::Static(PlanarPose::default()));
    let started = Instant::now();
    let mut connection = 0;
    while !stop.load(Ordering::Relaxed) && started.elapsed() < DEADLINE {
        let Ok((mut stream, _)) = listener.accept() else {
            thread::sleep(Duration::from_millis(2));
            continue;
        };
        connection += 1;
        let _ = events.send(format!("connect {connection}"));
        stream
            .set_read_timeout(Some(Duration::from_millis(50)))
            .unwrap();
        let mut session = robotat.session();
        let mut replies = 0;
        let mut buf = [0u8; 256];
        while !stop.load(Ordering::Relaxed) && started.elapsed() < DEADLINE {
            match stream.read(&mut buf) {
                Ok(0) => break,
                Ok(n) => {
                    let _ = events.send(String::from_utf8_lossy(&buf[..n]).into_owned());
                    if connection == 1 && replies == drop_after {
                        break;
                    }
                    let now = started.elapsed();
                    for outcome in session.receive(&mut robotat, &mut poses, now, &buf[..n]) {
                        if let Outcome::Reply { bytes, .. } = outcome {
                            stream.write_all(&bytes).unwrap();
                            replies += 1;
                        }
                    }
                }
                Err(_) => continue,
            }
        }
    }
}

#[test]
fn the_host_links_carry_the_field_bytes() {
    let pty = openpty(None, None).expect("openpty");
    let slave_path = nix::unistd::ttyname(&pty.slave).expect("pty slave name");
    let flags =
        OFlag::from_bits_truncate(fcntl(pty.master.as_raw_fd(), FcntlArg::F_GETFL).unwrap());
    fcntl(
        pty.master.as_raw_fd(),
        FcntlArg::F_SETFL(flags | OFlag::O_NONBLOCK),
    )
    .unwrap();
    let mut master = File::from(pty.master);

    let robotat = TcpListener::bind("127.0.0.1:0").unwrap();
    let robotat_addr = robotat.local_addr().unwrap();
    let telemetry = UdpSocket::bind("127.0.0.1:0").unwrap();
    telemetry
        .set_read_timeout(Some(Duration::from_millis(20)))
        .unwrap();
    let (events_tx, events) = mpsc::channel();
    let stop = Arc::new(AtomicBool::new(false));
    let server = {
        let stop = stop.clone();
        thread::spawn(move || robotat_server(robotat, 5, events_tx, stop))
    };

    let mut io = HostIo::new(HostConfig {
        robotat: robotat_addr,
        serial: slave_path.clone(),
        waypoints_bind: "127.0.0.1:0".parse().unwrap(),
        telemetry: telemetry.local_addr().unwrap(),
        source: Some(ROBOT_ADDRESS.parse().unwrap()),
    })
    .expect("host links");
    let backend = io.serial_backend();
    assert!(
        backend.is_some(),
        "opens the pty slave {}",
        slave_path.display()
    );
    eprintln!("pty slave {} opened with {backend:?}", slave_path.display());
    let waypoints_addr = io.waypoints_addr().unwrap();
    let firmware_thread = {
        let stop = stop.clone();
        thread::spawn(move || {
            let config = FirmwareConfig {
                first_goal: Point { x: 1.0, y: 0.0 },
                ..FirmwareConfig::default()
            };
            let mut firmware = Firmware::new(config);
            host::run(&mut firmware, &mut io, Instant::now(), |_, _, now| {
                !stop.load(Ordering::Relaxed) && now < DEADLINE
            });
            firmware.state()
        })
    };

    // The robot side: the decoder fake-3pi uses reads the commands, each answered with a report of
    // no motion; wait for a driving command.
    let started = Instant::now();
    let mut decoder = WheelCommandDecoder::new(
        Fake3piConfig::default().max_command_rpm,
        Duration::from_millis(50),
    );
    let still = OdometryReport::default().encode();
    let mut driving = None;
    let mut buf = [0u8; 256];
    while driving.is_none() && started.elapsed() < DEADLINE {
        let n = match master.read(&mut buf) {
            Ok(n) => n,
            Err(_) => {
                thread::sleep(Duration::from_millis(2));
                continue;
            }
        };
        let mut decisions = Vec::new();
        decoder.feed(started.elapsed(), &buf[..n], |d| decisions.push(d));
        for decoded in decisions {
            let Decoded::Command(command) = decoded else {
                panic!("not a wheel command on the pty: {decoded:?}");
            };
            master.write_all(still.as_bytes()).unwrap();
            if command.left_rpm > 100.0 {
                driving = Some(command);
            }
        }
    }
    let command = driving.expect("a driving command on the pty within the deadline");
    assert!(
        (command.left_rpm - command.right_rpm).abs() < 1.0,
        "straight to the goal ahead: {command:?}"
    );

    // A waypoint over TCP shows up as the goal in the telemetry.
    let mut client = TcpStream::connect(waypoints_addr).unwrap();
    client
        .write_all(&encode_waypoint(Point { x: -0.5, y: 1.25 }))
        .unwrap();
    let mut seen_goal = false;
    let mut datagram = [0u8; 256];
    while !seen_goal && started.elapsed() < DEADLINE {
        if let Ok((n, from)) = telemetry.recv_from(&mut datagram) {
            // sent from the robot's own address, as the monitor PC tells robots apart
            assert_eq!(from.ip().to_string(), ROBOT_ADDRESS);
            let value: serde_json::Value =
                serde_json::from_slice(&datagram[..n]).expect("telemetry JSON");
            seen_goal = value["xg"] == -0.5 && value["yg"] == 1.25;
        }
    }
    assert!(seen_goal, "telemetry carries the waypoint");

    // Requests were exact; after the server dropped the first connection the firmware came back.
    let mut requests = 0;
    let mut second_connection = false;
    while !second_connection && started.elapsed() < DEADLINE {
        match events.recv_timeout(Duration::from_millis(100)) {
            Ok(event) if event == "connect 2" => second_connection = true,
            Ok(event) if event.starts_with("connect") => {}
            Ok(event) => {
                assert_eq!(event, r#"{"dst":1,"cmd":1,"pld":125}"#);
                requests += 1;
            }
            Err(_) => {}
        }
    }
    assert!(
        requests >= 6 && second_connection,
        "{requests} requests, reconnected: {second_connection}"
    );
    stop.store(true, Ordering::Relaxed);
    let state = firmware_thread.join().expect("firmware thread");
    server.join().unwrap();
    assert!(
        state.mocap.disconnects >= 1 && state.mocap.connects >= 2,
        "{:?}",
        state.mocap
    );
    assert!(
        state.serial.reports >= 1 && state.links.waypoints == 1,
        "{state:?}"
    );
}

/// The serial device goes away (the far end closes) and comes back at the same
/// path: the firmware reopens it and carries on.
#[test]
fn the_serial_device_is_reopened_after_it_goes_away() {
    // removed when the test ends, however it ends
    let dir = test_support::temp_dir("robotat-firmware-test-");
    let link = dir.path().join("uart");
    let open_pty = || {
        let pty = openpty(None, None).expect("openpty");
        let slave = nix::unistd::ttyname(&pty.slave).expect("pty slave name");
        let flags =
            OFlag::from_bits_truncate(fcntl(pty.master.as_raw_fd(), FcntlArg::F_GETFL).unwrap());
        fcntl(
            pty.master.as_raw_fd(),
            FcntlArg::F_SETFL(flags | OFlag::O_NONBLOCK),
        )
        .unwrap();
        let _ = std::fs::remove_file(&link);
        std::os::unix::fs::symlink(&slave, &link).unwrap();
        (File::from(pty.master), pty.slave)
    };
    // Reads commands off a master until one arrives or the deadline passes.
    let command_arrives = |master: &mut File| {
        let started = Instant::now();
        let mut buf = [0u8; 64];
        while started.elapsed() < DEADLINE {
            match master.read(&mut buf) {
                Ok(n) if n >= 11 => return true,
                _ => thread::sleep(Duration::from_millis(2)),
            }
        }
        false
    };
    let (mut master, slave) = open_pty();
    let mut io = HostIo::new(HostConfig {
        robotat: "127.0.0.1:1".parse().unwrap(),
        serial: link.clone(),
        waypoints_bind: "127.0.0.1:0".parse().unwrap(),
        telemetry: "127.0.0.1:9".parse().unwrap(),
        source: None,
    })
    .expect("host links");
    drop(slave);
    let stop = Arc::new(AtomicBool::new(false));
    let firmware_thread = {
        let stop = stop.clone();
        thread::spawn(move || {
            let mut firmware = Firmware::new(FirmwareConfig::default());
            let mut log = Vec::new();
            host::run(&mut firmware, &mut io, Instant::now(), |_, io, now| {
                log.extend(io.take_log());
                !stop.load(Ordering::Relaxed) && now < DEADLINE
            });
            (firmware.state(), log)
        })
    };
    assert!(command_arrives(&mut master), "commands on the first pty");
    drop(master);
    let (mut master, _slave) = open_pty();
    assert!(command_arrives(&mut master), "commands on the second pty");
    stop.store(true, Ordering::Relaxed);
    let (state, log) = firmware_thread.join().expect("firmware thread");
    let opened = log.iter().filter(|m| m.contains("open (")).count();
    assert!(opened >= 2, "reopened: {log:#?}");
    assert!(state.serial.commands_sent >= 2, "{state:?}");
}
