//! The server's connection limits over loopback: the cap with idle clients making room,
//! refused connections when every client is active, the idle timeout, and a good client
//! served while idle sockets exhaust the server's file descriptors.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::SocketAddr;
use std::os::unix::process::CommandExt;
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use fake_robotat::{
    server, AgentConfig, Counters, Motion, PlanarPose, PoseSource, Robotat, RobotatConfig,
    ScriptedPoses,
};

const REQUEST: &[u8] = br#"{"dst":1,"cmd":1,"pld":1}"#;

/// A server with body 1 and `config`'s limits on its own runtime thread.
struct Server {
    address: SocketAddr,
    core: Arc<Mutex<Robotat>>,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Server {
    fn start(mut config: RobotatConfig) -> Server {
        config.mocap.agents.push(AgentConfig::default());
        let mut poses = ScriptedPoses::new();
        poses.insert(
            1,
            Motion::Static(PlanarPose {
                x: 0.5,
                y: 0.25,
                yaw: 0.0,
            }),
        );
        let core = Arc::new(Mutex::new(Robotat::new(config, 1).unwrap()));
        let source: Arc<Mutex<dyn PoseSource>> = Arc::new(Mutex::new(poses));
        let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        listener.set_nonblocking(true).unwrap();
        let address = listener.local_addr().unwrap();
        let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
        let served = core.clone();
        let thread = std::thread::spawn(move || {
            let rt = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
                .unwrap();
            rt.block_on(async move {
                let listener = tokio::net::TcpListener::from_std(listener).unwrap();
                server::serve(listener, served, source, Instant::now(), async {
                    let _ = stopped.await;
                })
                .await
                .unwrap();
            });
        });
        Server {
            address,
            core,
            stop: Some(stop),
            thread: Some(thread),
        }
    }

    fn counters(&self) -> Counters {
        self.core.lock().unwrap().counters()
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// One request on a fresh connection; the reply, if one came within `wait`.
fn ask(address: SocketAddr, wait: Duration) -> Option<Vec<f64>> {
    let mut s = std::net::TcpStream::connect_timeout(&address, wait).ok()?;
    s.set_read_timeout(Some(wait)).ok()?;
    s.write_all(REQUEST).ok()?;
    let mut buf = [0u8; 512];
    let n = s.read(&mut buf).ok()?;
    serde_json::from_slice(&buf[..n]).ok()
}

/// Asks until a reply comes or `deadline` passes (a refused or evicted connection
/// closes without one); the reply and how many tries it took.
fn served_by(address: SocketAddr, deadline: Duration) -> Option<(Vec<f64>, usize)> {
    let until = Instant::now() + deadline;
    let mut tries = 0;
    while Instant::now() < until {
        tries += 1;
        if let Some(pose) = ask(address, Duration::from_millis(500)) {
            return Some((pose, tries));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    None
}

/// Waits for `cond` on the counters, up to `limit`.
fn wait_for(server: &Server, limit: Duration, cond: impl Fn(&Counters) -> bool) -> Counters {
    let until = Instant::now() + limit;
    loop {
        let c = server.counters();
        if cond(&c) || Instant::now() > until {
            return c;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn over_the_cap_idle_clients_make_room_and_active_ones_are_not_dropped() {
    let _turn = realtime_turn::take();
    let server = Server::start(RobotatConfig {
        max_connections: 4,
        // no greeting: these clients read their first bytes as a reply
        ..RobotatConfig::before_2026()
    });
    let idle: Vec<_> = (0..10)
        .map(|_| std::net::TcpStream::connect(server.address).unwrap())
        .collect();
    // Four are served; the other six find every client active (none idle 1 s yet).
    let c = wait_for(&server, Duration::from_secs(5), |c| {
        c.sessions == 4 && c.refused == 6
    });
    assert_eq!((c.sessions, c.refused), (4, 6), "{c:?}");
    let (pose, _) =
        served_by(server.address, Duration::from_secs(5)).expect("a good client is served");
    assert_eq!(pose.len(), 7);
    assert!(
        (pose[0] - 0.5).abs() < 0.01 && (pose[1] - 0.25).abs() < 0.01,
        "{pose:?}"
    );
    let c = server.counters();
    assert!(c.evicted >= 1, "an idle client made room: {c:?}");
    // A client that keeps asking is never evicted, however many idle ones come.
    let mut active = std::net::TcpStream::connect(server.address).unwrap();
    active
        .set_read_timeout(Some(Duration::from_secs(2)))
        .unwrap();
    let mut buf = [0u8; 512];
    let mut extra = Vec::new();
    for round in 0..30 {
        active.write_all(REQUEST).unwrap();
        let n = active.read(&mut buf).unwrap();
        assert!(n > 0, "round {round}: the active client was dropped");
        if round % 3 == 0 {
            extra.push(std::net::TcpStream::connect(server.address).unwrap());
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    drop(idle);
}

#[test]
fn idle_clients_time_out_and_polling_ones_do_not() {
    let _turn = realtime_turn::take();
    let server = Server::start(RobotatConfig {
        idle_timeout_ms: 300,
        // no greeting: the idle client's first read is its close
        ..RobotatConfig::before_2026()
    });
    let mut idle = std::net::TcpStream::connect(server.address).unwrap();
    let mut polling = std::net::TcpStream::connect(server.address).unwrap();
    idle.set_read_timeout(Some(Duration::from_secs(3))).unwrap();
    polling
        .set_read_timeout(Some(Duration::from_secs(3)))
        .unwrap();
    let started = Instant::now();
    let mut buf = [0u8; 512];
    for _ in 0..12 {
        polling.write_all(REQUEST).unwrap();
        assert!(
            polling.read(&mut buf).unwrap() > 0,
            "the polling client was dropped"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    // The idle one was closed: its read ends (0 bytes, or a reset).
    let n = idle.read(&mut buf).unwrap_or(0);
    assert_eq!(n, 0);
    assert!(started.elapsed() < Duration::from_secs(3));
    let c = wait_for(&server, Duration::from_secs(2), |c| c.timed_out == 1);
    assert_eq!(c.timed_out, 1, "{c:?}");
}

/// The standalone server under `ulimit -n 64` with many idle sockets (issue 12's case).
#[test]
fn a_good_client_is_served_while_idle_sockets_exhaust_the_descriptors() {
    let _turn = realtime_turn::take();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_fake-robotat"));
    // no greeting: the good client reads its first bytes as a reply
    cmd.args([
        "--before-2026",
        "--bind",
        "127.0.0.1:0",
        "--static",
        "1=0.5,0.25,0",
    ])
    .stdout(Stdio::piped())
    .stderr(Stdio::piped());
    // SAFETY: setrlimit is async-signal-safe; nothing else runs between fork and exec.
    unsafe {
        cmd.pre_exec(|| {
            let limit = libc::rlimit {
                rlim_cur: 64,
                rlim_max: 64,
            };
            if libc::setrlimit(libc::RLIMIT_NOFILE, &limit) == -1 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let mut child = test_support::ChildGuard::spawn(&mut cmd).expect("starting fake-robotat");
    let mut stderr = child.stderr.take().unwrap();
    let log = std::thread::spawn(move || {
        let mut text = String::new();
        let _ = stderr.read_to_string(&mut text);
        text
    });
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let address: SocketAddr = line
        .trim()
        .rsplit(' ')
        .next()
        .and_then(|a| a.parse().ok())
        .unwrap_or_else(|| panic!("no address in {line:?}"));
    let idle: Vec<_> = (0..150)
        .filter_map(|_| std::net::TcpStream::connect(address).ok())
        .collect();
    assert!(
        idle.len() > 64,
        "the idle sockets outnumber the server's descriptors"
    );
    let (pose, tries) =
        served_by(address, Duration::from_secs(6)).expect("a good client is served");
    assert_eq!(pose.len(), 7);
    assert!(child.try_wait().unwrap().is_none(), "the server still runs");
    // And again, at once (the served client's descriptor is free again): one try, no retries.
    assert!(
        ask(address, Duration::from_secs(2)).is_some(),
        "not served again at once"
    );
    println!(
        "served after {tries} tries with {} idle sockets",
        idle.len()
    );
    drop(child);
    let log = log.join().unwrap();
    assert!(
        log.contains("out of file descriptors"),
        "the limit was reached: {log}"
    );
    assert!(
        log.contains("evicted the idlest client"),
        "an idle client made room: {log}"
    );
}
