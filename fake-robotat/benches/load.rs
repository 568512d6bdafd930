//! Load benchmark over loopback: fake-robotat against the floor — a plain epoll server on one
//! thread that answers each complete pose request (`{…}`) with one write of a fixed reply the
//! size of fake-robotat's — under the same load generator, in the same run. The two sides take
//! turns for `BENCH_ROUNDS` rounds so machine noise falls on both; the medians are compared.
//!
//! Two loads:
//! - **64 clients**: closed-loop clients, each asking for its own body as fast as it can.
//!   Targets: fake-robotat ≥ 0.9× the floor's replies/s, p99 ≤ 1.5× the floor's.
//! - **1000 connections, 100 hostile**: 900 closed-loop clients and 100 hostile ones — 50 slow
//!   readers (they keep sending requests and never read, so their replies back up) and 50
//!   half-senders (half a request, then silence). A hostile client that is dropped connects
//!   again. Target: the good clients' p99 ≤ 2× the floor's.
//!
//! `cargo bench -p fake-robotat --bench load` (`BENCH_SECONDS`, default 3, per side and
//! round; `BENCH_ROUNDS`, default 3; `BENCH_LOADS`, `64`, `1000` or both, the default;
//! fake-robotat is served on a current-thread runtime of its own, as the `fake-robotat` binary
//! and the rig's real-clock runs serve it; `BENCH_SERVER_THREADS=2` serves it on two workers
//! instead).

use std::collections::HashMap;
use std::io::{ErrorKind, Read, Write};
use std::net::SocketAddr;
use std::os::fd::AsRawFd;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use fake_robotat::{
    server, AgentConfig, LatencyProfile, Motion, PlanarPose, PoseSource, Robotat, RobotatConfig,
    ScriptedPoses,
};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;
use tokio::runtime::Runtime;

const REQUEST: &str = r#"{"dst":1,"cmd":1,"pld":ID}"#;
/// Bodies the server knows; client `i` asks for body `1 + i % BODIES`.
const BODIES: u32 = 64;
/// Latency samples kept per client (bounds memory on a fast machine).
const MAX_SAMPLES: usize = 1_000_000;
/// A hostile connection's pause between two attempts (a reconnect or a burst of requests).
const HOSTILE_PAUSE: Duration = Duration::from_millis(20);

/// One load: how many good and hostile clients, and the targets.
struct Load {
    name: &'static str,
    good: u32,
    slow_readers: u32,
    half_senders: u32,
    /// Least fake-robotat/floor throughput ratio, if the load has a throughput target.
    min_throughput: Option<f64>,
    max_p99: f64,
}

const LOADS: [Load; 2] = [
    Load {
        name: "64 clients",
        good: 64,
        slow_readers: 0,
        half_senders: 0,
        min_throughput: Some(0.9),
        max_p99: 1.5,
    },
    Load {
        name: "1000 connections, 100 hostile",
        good: 900,
        slow_readers: 50,
        half_senders: 50,
        min_throughput: None,
        max_p99: 2.0,
    },
];

fn runtime(name: &str) -> Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .thread_name(name)
        .enable_all()
        .build()
        .expect("tokio runtime")
}

/// The fake Robotat server with one static body per id, room for every connection: the
/// defaults but for the modelled network latency (the lab's 2.6 ms median would be measured,
/// not the server) and the greeting.
fn start_robotat(rt: &Runtime) -> SocketAddr {
    let mut config = RobotatConfig {
        max_connections: 1200,
        greeting: false,
        ..RobotatConfig::default()
    };
    config.faults.latency_profile = LatencyProfile::None;
    let mut poses = ScriptedPoses::new();
    for id in 1..=BODIES {
        config.mocap.agents.push(AgentConfig {
            id,
            ..AgentConfig::default()
        });
        poses.insert(
            id,
            Motion::Static(PlanarPose {
                x: -1.234 + 0.03 * id as f64,
                y: 0.567,
                yaw: 1.0,
            }),
        );
    }
    let core = Arc::new(Mutex::new(Robotat::new(config, 1).expect("valid config")));
    let source: Arc<Mutex<dyn PoseSource>> = Arc::new(Mutex::new(poses));
    let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    listener.set_nonblocking(true).expect("nonblocking");
    let address = listener.local_addr().expect("address");
    let serve = move || async move {
        let listener = tokio::net::TcpListener::from_std(listener).expect("listener");
        let _ = server::serve(
            listener,
            core,
            source,
            Instant::now(),
            std::future::pending(),
        )
        .await;
    };
    if std::env::var("BENCH_SERVER_THREADS").as_deref() != Ok("2") {
        std::thread::Builder::new()
            .name("robotat".into())
            .spawn(move || {
                tokio::runtime::Builder::new_current_thread()
                    .enable_all()
                    .build()
                    .expect("runtime")
                    .block_on(serve())
            })
            .expect("server thread");
    } else {
        rt.spawn(async move { serve().await });
    }
    address
}

/// The floor: a plain level-triggered epoll loop on one thread.
struct Floor {
    address: SocketAddr,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Floor {
    fn start(reply_len: usize) -> Floor {
        let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
        listener.set_nonblocking(true).expect("nonblocking");
        let address = listener.local_addr().expect("address");
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let stop = stop.clone();
            std::thread::Builder::new()
                .name("floor".into())
                .spawn(move || floor_loop(listener, vec![b'0'; reply_len], &stop))
                .expect("floor thread")
        };
        Floor {
            address,
            stop,
            thread: Some(thread),
        }
    }
}

impl Drop for Floor {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

fn epoll_add(epoll: i32, fd: i32, token: u64) {
    let mut event = libc::epoll_event {
        events: libc::EPOLLIN as u32,
        u64: token,
    };
    // SAFETY: `epoll` and `fd` are open descriptors; `event` outlives the call.
    let rc = unsafe { libc::epoll_ctl(epoll, libc::EPOLL_CTL_ADD, fd, &mut event) };
    assert_eq!(rc, 0, "epoll_ctl: {}", std::io::Error::last_os_error());
}

/// Accepts, reads, and answers every `}` read with `reply`; a client whose reply does not
/// fit its socket at once is closed. Returns when `stop` is set (within 50 ms).
fn floor_loop(listener: std::net::TcpListener, reply: Vec<u8>, stop: &AtomicBool) {
    const LISTENER: u64 = u64::MAX;
    // SAFETY: plain system call; the descriptor is closed below.
    let epoll = unsafe { libc::epoll_create1(libc::EPOLL_CLOEXEC) };
    assert!(epoll >= 0, "epoll_create1");
    epoll_add(epoll, listener.as_raw_fd(), LISTENER);
    let mut connections: HashMap<u64, std::net::TcpStream> = HashMap::new();
    let mut next_token = 0u64;
    let mut events = vec![libc::epoll_event { events: 0, u64: 0 }; 256];
    let mut buf = [0u8; 4096];
    let mut out = Vec::new();
    while !stop.load(Ordering::Relaxed) {
        // SAFETY: `events` holds `events.len()` entries.
        let n = unsafe { libc::epoll_wait(epoll, events.as_mut_ptr(), events.len() as i32, 50) };
        for event in &events[..n.max(0) as usize] {
            let token = event.u64;
            if token == LISTENER {
                while let Ok((stream, _)) = listener.accept() {
                    let _ = stream.set_nodelay(true);
                    stream.set_nonblocking(true).expect("nonblocking");
                    epoll_add(epoll, stream.as_raw_fd(), next_token);
                    connections.insert(next_token, stream);
                    next_token += 1;
                }
                continue;
            }
            let Some(stream) = connections.get_mut(&token) else {
                continue;
            };
            let keep = match stream.read(&mut buf) {
                Ok(0) => false,
                Ok(n) => {
                    out.clear();
                    for _ in buf[..n].iter().filter(|&&b| b == b'}') {
                        out.extend_from_slice(&reply);
                    }
                    out.is_empty() || matches!(stream.write(&out), Ok(w) if w == out.len())
                }
                Err(e) => e.kind() == ErrorKind::WouldBlock,
            };
            if !keep {
                connections.remove(&token);
            }
        }
    }
    // SAFETY: `epoll` is ours and open.
    unsafe { libc::close(epoll) };
}

/// One closed-loop client until `deadline`: the latency of every reply.
async fn client(
    address: SocketAddr,
    id: u32,
    reply_len: Option<usize>,
    deadline: Instant,
) -> Vec<Duration> {
    let mut stream = TcpStream::connect(address).await.expect("connect");
    stream.set_nodelay(true).expect("nodelay");
    let request = REQUEST.replace("ID", &id.to_string());
    let mut buf = [0u8; 4096];
    let mut latencies = Vec::new();
    while Instant::now() < deadline && latencies.len() < MAX_SAMPLES {
        let sent = Instant::now();
        stream.write_all(request.as_bytes()).await.expect("write");
        let mut got = 0;
        loop {
            let n = stream.read(&mut buf[got..]).await.expect("read");
            assert!(n > 0, "server closed the connection");
            got += n;
            let complete = match reply_len {
                Some(len) => got >= len,
                None => buf[got - 1] == b']',
            };
            if complete {
                break;
            }
        }
        latencies.push(sent.elapsed());
    }
    latencies
}

/// A slow reader until `deadline`: sends bursts of requests and never reads; connects again
/// when dropped.
async fn slow_reader(address: SocketAddr, deadline: Instant) {
    let burst = REQUEST.replace("ID", "1").repeat(64);
    while Instant::now() < deadline {
        if let Ok(mut stream) = TcpStream::connect(address).await {
            while Instant::now() < deadline {
                match tokio::time::timeout(HOSTILE_PAUSE, stream.write_all(burst.as_bytes())).await
                {
                    Ok(Ok(())) => tokio::time::sleep(HOSTILE_PAUSE).await,
                    Ok(Err(_)) => break,
                    Err(_) => {} // the server stopped reading us: keep the connection open
                }
            }
        }
        tokio::time::sleep(HOSTILE_PAUSE).await;
    }
}

/// A half-sender until `deadline`: half a request, then silence; connects again when closed.
async fn half_sender(address: SocketAddr, deadline: Instant) {
    let half = &REQUEST[..REQUEST.len() / 2];
    let mut buf = [0u8; 64];
    while Instant::now() < deadline {
        if let Ok(mut stream) = TcpStream::connect(address).await {
            if stream.write_all(half.as_bytes()).await.is_ok() {
                let left = deadline.saturating_duration_since(Instant::now());
                let _ = tokio::time::timeout(left, stream.read(&mut buf)).await;
            }
        }
        tokio::time::sleep(HOSTILE_PAUSE).await;
    }
}

struct Figures {
    replies_per_s: f64,
    p50: Duration,
    p99: Duration,
}

fn measure(
    clients: &Runtime,
    load: &Load,
    address: SocketAddr,
    reply_len: Option<usize>,
    seconds: f64,
) -> Figures {
    let started = Instant::now();
    let deadline = started + Duration::from_secs_f64(seconds);
    let mut latencies: Vec<Duration> = clients.block_on(async {
        let hostile: Vec<_> = (0..load.slow_readers)
            .map(|_| tokio::spawn(slow_reader(address, deadline)))
            .chain((0..load.half_senders).map(|_| tokio::spawn(half_sender(address, deadline))))
            .collect();
        let good: Vec<_> = (0..load.good)
            .map(|i| tokio::spawn(client(address, 1 + i % BODIES, reply_len, deadline)))
            .collect();
        let mut all = Vec::new();
        for task in good {
            all.extend(task.await.expect("client task"));
        }
        for task in hostile {
            task.await.expect("hostile task");
        }
        all
    });
    let elapsed = started.elapsed().as_secs_f64();
    latencies.sort_unstable();
    let quantile = |q: f64| latencies[((latencies.len() as f64 - 1.0) * q) as usize];
    Figures {
        replies_per_s: latencies.len() as f64 / elapsed,
        p50: quantile(0.50),
        p99: quantile(0.99),
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn verdict(ok: bool) -> &'static str {
    if ok {
        "ok"
    } else {
        "MISSED"
    }
}

fn main() {
    let env = |name: &str, default: f64| {
        std::env::var(name)
            .ok()
            .and_then(|s| s.parse::<f64>().ok())
            .filter(|v| v.is_finite() && *v > 0.0)
            .unwrap_or(default)
    };
    let seconds = env("BENCH_SECONDS", 3.0).min(60.0);
    let rounds = (env("BENCH_ROUNDS", 3.0) as usize).clamp(1, 20);
    let loads = std::env::var("BENCH_LOADS").unwrap_or_default();
    let servers = runtime("robotat");
    let clients = runtime("load-client");
    let robotat = start_robotat(&servers);
    // One reply to learn the size the floor must answer with.
    let reply_len = clients.block_on(async {
        let mut stream = TcpStream::connect(robotat).await.expect("connect");
        stream
            .write_all(REQUEST.replace("ID", "1").as_bytes())
            .await
            .expect("write");
        let mut buf = [0u8; 4096];
        stream.read(&mut buf).await.expect("read")
    });
    let floor = Floor::start(reply_len);
    for load in LOADS
        .iter()
        .filter(|l| loads.is_empty() || loads.split(',').any(|n| l.name.starts_with(n)))
    {
        println!(
            "load {}: {rounds} rounds of {seconds} s per side; reply {reply_len} bytes",
            load.name
        );
        let (mut throughput, mut p99) = (Vec::new(), Vec::new());
        for round in 1..=rounds {
            let base = measure(&clients, load, floor.address, Some(reply_len), seconds);
            let fake = measure(&clients, load, robotat, None, seconds);
            for (name, f) in [("epoll floor", &base), ("fake-robotat", &fake)] {
                println!(
                    "round {round} {name:>13}: {:>9.0} replies/s  p50 {:>8.1} µs  p99 {:>8.1} µs",
                    f.replies_per_s,
                    f.p50.as_secs_f64() * 1e6,
                    f.p99.as_secs_f64() * 1e6
                );
            }
            throughput.push(fake.replies_per_s / base.replies_per_s);
            p99.push(fake.p99.as_secs_f64() / base.p99.as_secs_f64());
        }
        let (t, p) = (median(throughput), median(p99));
        let throughput_target = match load.min_throughput {
            Some(min) => format!("(target ≥ {min}) {}", verdict(t >= min)),
            None => "(no target)".to_string(),
        };
        println!(
            "load {}: median ratios: throughput {t:.2}× the floor {throughput_target}, \
             p99 {p:.2}× the floor (target ≤ {}) {}",
            load.name,
            load.max_p99,
            verdict(p <= load.max_p99),
        );
    }
}
