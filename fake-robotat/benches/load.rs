//! Load benchmark over loopback: 20 closed-loop clients, each asking for one agent as fast as
//! it can, against the fake Robotat server and, in the same run, against a bare tokio echo
//! server that answers each request with a reply of the same size (the floor).
//!
//! `cargo bench -p fake-robotat --bench load` (`BENCH_SECONDS`, default 5, per side).

use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use fake_robotat::{
    server, AgentConfig, Motion, PlanarPose, PoseSource, Robotat, RobotatConfig, ScriptedPoses,
};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::runtime::Runtime;

const CLIENTS: u32 = 20;
const REQUEST: &str = r#"{"dst":1,"cmd":1,"pld":ID}"#;
/// Latency samples kept per client (bounds memory on a fast machine).
const MAX_SAMPLES: usize = 1_000_000;

fn runtime() -> Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("tokio runtime")
}

/// The fake Robotat server with one static body per client.
fn start_robotat(rt: &Runtime) -> SocketAddr {
    let mut config = RobotatConfig::default();
    let mut poses = ScriptedPoses::new();
    for id in 1..=CLIENTS {
        config.mocap.agents.push(AgentConfig {
            id,
            ..AgentConfig::default()
        });
        poses.insert(
            id,
            Motion::Static(PlanarPose {
                x: -1.234 + 0.05 * id as f64,
                y: 0.567,
                yaw: 1.0,
            }),
        );
    }
    let core = Arc::new(Mutex::new(Robotat::new(config, 1).expect("valid config")));
    let source: Arc<Mutex<dyn PoseSource>> = Arc::new(Mutex::new(poses));
    rt.block_on(async {
        let listener = TcpListener::bind("127.0.0.1:0").await.expect("bind");
        let address = listener.local_addr().expect("address");
        tokio::spawn(server::serve(
            listener,
            core,
            source,
            Instant::now(),
            std::future::pending(),
        ));
        address
    })
}

/// A bare echo-style server: every read gets one write of `reply_len` bytes.
fn start_echo(rt: &Runtime, reply_len: usize) -> SocketAddr {
    rt.block_on(async {
        let listener = TcpListener::bind("127.0.0.1:0").await.expect("bind");
        let address = listener.local_addr().expect("address");
        tokio::spawn(async move {
            while let Ok((mut stream, _)) = listener.accept().await {
                let _ = stream.set_nodelay(true);
                tokio::spawn(async move {
                    let reply = vec![b'0'; reply_len];
                    let mut buf = [0u8; 4096];
                    while let Ok(n) = stream.read(&mut buf).await {
                        if n == 0 || stream.write_all(&reply).await.is_err() {
                            break;
                        }
                    }
                });
            }
        });
        address
    })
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

struct Figures {
    replies_per_s: f64,
    p50: Duration,
    p99: Duration,
}

fn measure(
    clients: &Runtime,
    address: SocketAddr,
    reply_len: Option<usize>,
    seconds: f64,
) -> Figures {
    let started = Instant::now();
    let deadline = started + Duration::from_secs_f64(seconds);
    let mut latencies: Vec<Duration> = clients.block_on(async {
        let tasks: Vec<_> = (1..=CLIENTS)
            .map(|id| tokio::spawn(client(address, id, reply_len, deadline)))
            .collect();
        let mut all = Vec::new();
        for task in tasks {
            all.extend(task.await.expect("client task"));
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

fn main() {
    let seconds: f64 = std::env::var("BENCH_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5.0);
    let servers = runtime();
    let clients = runtime();
    let robotat = start_robotat(&servers);
    // One reply to learn the size the echo server must answer with.
    let reply_len = clients.block_on(async {
        let mut stream = TcpStream::connect(robotat).await.expect("connect");
        stream
            .write_all(REQUEST.replace("ID", "1").as_bytes())
            .await
            .expect("write");
        let mut buf = [0u8; 4096];
        stream.read(&mut buf).await.expect("read")
    });
    let echo = start_echo(&servers, reply_len);
    println!("load: {CLIENTS} closed-loop clients, {seconds} s per side, reply {reply_len} bytes");
    let floor = measure(&clients, echo, Some(reply_len), seconds);
    let fake = measure(&clients, robotat, None, seconds);
    for (name, f) in [("echo floor", &floor), ("fake-robotat", &fake)] {
        println!(
            "{name:>13}: {:>9.0} replies/s  p50 {:>7.1} µs  p99 {:>7.1} µs",
            f.replies_per_s,
            f.p50.as_secs_f64() * 1e6,
            f.p99.as_secs_f64() * 1e6
        );
    }
    println!(
        "p99 ratio {:.2} (target ≤ 2), throughput {:.0} replies/s (target ≥ 50000)",
        fake.p99.as_secs_f64() / floor.p99.as_secs_f64(),
        fake.replies_per_s
    );
}
