//! The example app (idf-host/examples/robotat-idf-app) end to end on loopback: a tiny pose
//! server, a pty standing in for the 32U4, the waypoint client and the telemetry monitor.
//! Checks the requests, the wheel commands before and after a waypoint, and the telemetry.

mod common;

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream, UdpSocket};
use std::path::Path;
use std::sync::mpsc;
use std::time::{Duration, Instant};

const REQUEST: &[u8] = br#"{"dst":1,"cmd":1,"pld":125}"#;

/// Robot at (0.5, 0.2) heading 0: the marker body's yaw is 0 + 3.2 rad about z.
fn pose_reply() -> Vec<u8> {
    let half = 3.2f64 / 2.0;
    format!(
        "{{\"data\":[0.5,0.2,0.05,{:.6},0,0,{:.6}]}}",
        half.cos(),
        half.sin()
    )
    .into_bytes()
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// Serves pose requests; sends each request's bytes to the test.
fn pose_server(listener: TcpListener, requests: mpsc::Sender<Vec<u8>>) {
    std::thread::spawn(move || {
        let Ok((mut conn, _)) = listener.accept() else {
            return;
        };
        let mut buf = [0u8; 256];
        for _ in 0..1000 {
            let n = match conn.read(&mut buf) {
                Ok(0) | Err(_) => return,
                Ok(n) => n,
            };
            if requests.send(buf[..n].to_vec()).is_err() || conn.write_all(&pose_reply()).is_err() {
                return;
            }
        }
    });
}

/// Reads 11-byte CBOR wheel commands from the pty master, answers each with an odometry line
/// (the robot does not move), and sends the decoded (left, right) rpm to the test.
fn fake_32u4(mut master: std::fs::File, commands: mpsc::Sender<(f32, f32)>) {
    std::thread::spawn(move || {
        let mut pending = Vec::new();
        let mut buf = [0u8; 64];
        for _ in 0..10_000 {
            let n = match master.read(&mut buf) {
                Ok(0) | Err(_) => return,
                Ok(n) => n,
            };
            pending.extend_from_slice(&buf[..n]);
            while pending.len() >= 11 {
                let frame: Vec<u8> = pending.drain(..11).collect();
                assert_eq!(
                    &frame[..2],
                    &[0x82, 0xfa],
                    "wheel command header: {frame:02x?}"
                );
                assert_eq!(frame[6], 0xfa, "second float32: {frame:02x?}");
                let left = f32::from_be_bytes(frame[2..6].try_into().unwrap());
                let right = f32::from_be_bytes(frame[7..11].try_into().unwrap());
                if commands.send((left, right)).is_err() {
                    return;
                }
                let line =
                    b"{\"x\":0.0,\"y\":0.0,\"theta\":0.0000,\"drho\":0.0000,\"dtheta\":0.0000}\n";
                if master.write_all(line).is_err() {
                    return;
                }
            }
        }
    });
}

fn recv_until<T>(
    rx: &mpsc::Receiver<T>,
    timeout: Duration,
    mut done: impl FnMut(&T) -> bool,
) -> Vec<T> {
    let deadline = Instant::now() + timeout;
    let mut got = Vec::new();
    while let Ok(item) = rx.recv_timeout(deadline.saturating_duration_since(Instant::now())) {
        let stop = done(&item);
        got.push(item);
        if stop {
            break;
        }
    }
    got
}

#[test]
fn example_app_asks_for_poses_and_drives_toward_a_waypoint() {
    let _turn = realtime_turn::take();
    let app = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/robotat-idf-app");
    let exe = idf_host::build(&app).unwrap_or_else(|e| panic!("{e}"));

    let robotat = TcpListener::bind("127.0.0.1:0").unwrap();
    let robotat_addr = robotat.local_addr().unwrap();
    let monitor = UdpSocket::bind("127.0.0.1:0").unwrap();
    monitor
        .set_read_timeout(Some(Duration::from_secs(5)))
        .unwrap();
    let waypoint_port = free_port();
    let pty = common::pty();
    let map = format!(
        "192.168.50.200:1883={robotat_addr},192.168.50.116:8888={},0.0.0.0:5005=127.0.0.1:{waypoint_port}",
        monitor.local_addr().unwrap()
    );
    let (req_tx, requests) = mpsc::channel();
    pose_server(robotat, req_tx);
    let (cmd_tx, commands) = mpsc::channel();
    fake_32u4(pty.master.try_clone().unwrap(), cmd_tx);
    let mut running = common::spawn(
        &exe,
        &[("HIL_UART_2", pty.path.clone()), ("HIL_NET_MAP", map)],
    );

    // WiFi, the 2 s pause, the Robotat connection, then the tasks.
    running.expect_line("got ip: 192.168.50.100", Duration::from_secs(10));
    running.expect_line("robotat: connected", Duration::from_secs(10));
    running.expect_line("waypoints: listening", Duration::from_secs(10));

    let asked = recv_until(&requests, Duration::from_secs(5), |_| false).len();
    let first = requests
        .recv_timeout(Duration::from_secs(5))
        .expect("a pose request");
    assert_eq!(first, REQUEST);
    assert!(asked >= 20, "about 10 requests a second: {asked} in 5 s");

    // No waypoint yet: the robot holds still.
    let idle = recv_until(&commands, Duration::from_secs(1), |_| false);
    assert!(idle.len() >= 5, "a wheel command every 100 ms: {idle:?}");
    assert!(idle.iter().all(|&(l, r)| l == 0.0 && r == 0.0), "{idle:?}");

    // A waypoint 1 m straight ahead: full speed, both wheels alike (0.7 m/s = 417.8 rpm).
    let mut client = TcpStream::connect(("127.0.0.1", waypoint_port)).expect("waypoint server");
    client.set_nodelay(true).unwrap();
    let mut point = Vec::new();
    point.extend_from_slice(&1.5f32.to_le_bytes());
    point.extend_from_slice(&0.2f32.to_le_bytes());
    client.write_all(&point).unwrap();
    let driving = recv_until(&commands, Duration::from_secs(5), |&(l, r)| {
        l > 0.0 && r > 0.0
    });
    let &(left, right) = driving.last().expect("wheel commands");
    assert!(
        (left - 417.8).abs() < 5.0 && (right - 417.8).abs() < 5.0,
        "({left}, {right})"
    );

    // Telemetry (older datagrams queue up): the mocap pose through the EKF, and the goal.
    let mut buf = [0u8; 256];
    let mut telemetry = serde_json::Value::Null;
    for _ in 0..500 {
        let n = monitor.recv(&mut buf).expect("telemetry datagram");
        telemetry = serde_json::from_slice(&buf[..n]).expect("telemetry is JSON");
        if telemetry["xg"].as_f64() == Some(1.5) {
            break;
        }
    }
    let get = |k: &str| telemetry[k].as_f64().unwrap_or(f64::NAN);
    assert!(
        (get("x") - 0.5).abs() < 1e-3 && (get("y") - 0.2).abs() < 1e-3,
        "{telemetry}"
    );
    assert!(get("thetaK").abs() < 1e-3, "{telemetry}");
    assert_eq!((get("xg"), get("yg")), (1.5, 0.2), "{telemetry}");
}
