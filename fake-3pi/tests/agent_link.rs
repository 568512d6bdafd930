//! The agent port's link faults over loopback TCP (SPEC §3a): a dropped link leaves the
//! robot executing its last wheel command, an idle link is reset, and connections are refused
//! for the reconnect delay after either.

use std::io::{ErrorKind, Read, Write};
use std::net::{Ipv4Addr, SocketAddr, TcpStream};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use fake_3pi::adapters::{AgentLinkFaults, AgentPort, Running, SharedFake3pi};
use fake_3pi::{Fake3pi, Fake3piConfig, ReportMode, TruePose, WheelCommand};

const PATIENCE: Duration = Duration::from_secs(5);

fn start(faults: AgentLinkFaults) -> (SharedFake3pi, SocketAddr, Running, Instant) {
    let config = Fake3piConfig {
        report: ReportMode::Off,
        ..Fake3piConfig::ideal()
    };
    let core = Arc::new(Mutex::new(Fake3pi::new(config, TruePose::default(), 1)));
    let agent = AgentPort::bind(SocketAddr::from((Ipv4Addr::LOCALHOST, 0)))
        .unwrap()
        .with_faults(faults);
    let addr = agent.local_addr().unwrap();
    let start = Instant::now();
    let running = agent.spawn(Arc::clone(&core), start).unwrap();
    (core, addr, running, start)
}

fn command(rpm: f32) -> [u8; 11] {
    WheelCommand {
        left_rpm: rpm,
        right_rpm: rpm,
    }
    .encode()
}

/// Waits until `check` holds for the core, at most `PATIENCE`.
fn wait_for(core: &SharedFake3pi, what: &str, check: impl Fn(&mut Fake3pi) -> bool) {
    let deadline = Instant::now() + PATIENCE;
    while !check(&mut core.lock().unwrap()) {
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Waits for the server to end the connection (EOF or reset); how long it took.
fn ended(stream: &mut TcpStream) -> Duration {
    let since = Instant::now();
    stream.set_read_timeout(Some(PATIENCE)).unwrap();
    let mut buf = [0u8; 16];
    match stream.read(&mut buf) {
        Ok(0) => {}
        Err(e) if matches!(e.kind(), ErrorKind::ConnectionReset | ErrorKind::BrokenPipe) => {}
        other => panic!("expected the link to end, got {other:?}"),
    }
    since.elapsed()
}

#[test]
fn a_dropped_link_leaves_the_robot_executing_its_last_command() {
    let (core, addr, running, start) = start(AgentLinkFaults {
        link_drops: vec![Duration::from_millis(400)],
        reconnect_delay: Duration::from_millis(300),
        ..AgentLinkFaults::default()
    });
    let mut toolbox = TcpStream::connect(addr).unwrap();
    toolbox.write_all(&command(200.0)).unwrap();
    wait_for(&core, "the wheels to turn", |c| {
        c.wheel_speeds_rpm()[0] > 150.0
    });
    ended(&mut toolbox);
    let dropped_at = start.elapsed();
    assert!(dropped_at >= Duration::from_millis(400), "{dropped_at:?}");
    let x_at_drop = core.lock().unwrap().true_pose_at(start.elapsed()).x;
    // nobody tells the robot: it drives on at its last command
    wait_for(&core, "the robot to drive on 5 cm", |c| {
        c.true_pose_at(start.elapsed()).x > x_at_drop + 0.05
    });
    assert!(core.lock().unwrap().wheel_speeds_rpm()[0] > 150.0);
    // inside the reconnect delay a new connection is reset at once, its command lost
    let mut early = TcpStream::connect(addr).unwrap();
    let _ = early.write_all(&command(0.0));
    ended(&mut early);
    if start.elapsed() < dropped_at + Duration::from_millis(300) {
        assert!(core.lock().unwrap().wheel_speeds_rpm()[0] > 150.0);
    }
    // after it, the stop gets through
    let deadline = Instant::now() + PATIENCE;
    loop {
        let mut late = TcpStream::connect(addr).unwrap();
        let _ = late.write_all(&command(0.0));
        let stopped = Instant::now() + Duration::from_millis(500);
        while Instant::now() < stopped && core.lock().unwrap().wheel_speeds_rpm()[0] > 1.0 {
            std::thread::sleep(Duration::from_millis(5));
        }
        if core.lock().unwrap().wheel_speeds_rpm()[0] <= 1.0 {
            break;
        }
        assert!(Instant::now() < deadline, "the stop never got through");
    }
    assert!(start.elapsed() >= dropped_at + Duration::from_millis(300));
    running.join().unwrap();
}

#[test]
fn an_idle_link_is_reset_and_a_busy_one_is_not() {
    let (core, addr, running, _start) = start(AgentLinkFaults {
        idle_reset: Some(Duration::from_millis(300)),
        ..AgentLinkFaults::default()
    });
    // a client sending every 50 ms for a second keeps its link
    let mut busy = TcpStream::connect(addr).unwrap();
    for _ in 0..20 {
        busy.write_all(&command(100.0)).unwrap();
        std::thread::sleep(Duration::from_millis(50));
    }
    wait_for(&core, "twenty commands", |c| c.counters().commands == 20);
    // then silent: reset after the idle time
    let silent_for = ended(&mut busy);
    assert!(
        silent_for >= Duration::from_millis(200),
        "reset after {silent_for:?} of silence"
    );
    running.join().unwrap();
}

#[test]
fn without_faults_the_link_stays_up() {
    let (core, addr, running, _start) = start(AgentLinkFaults::default());
    let mut toolbox = TcpStream::connect(addr).unwrap();
    toolbox.write_all(&command(100.0)).unwrap();
    wait_for(&core, "the command", |c| c.counters().commands == 1);
    std::thread::sleep(Duration::from_millis(300));
    toolbox.write_all(&command(50.0)).unwrap();
    wait_for(&core, "the second command on the same link", |c| {
        c.counters().commands == 2
    });
    running.join().unwrap();
}
