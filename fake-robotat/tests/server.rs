//! The tokio server over real loopback TCP: many concurrent clients, and well-behaved
//! clients that keep getting timely replies while garbage, slow and silent clients run
//! beside them.

use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use fake_robotat::{
    server, AgentConfig, Counters, Motion, PlanarPose, PoseSource, Robotat, RobotatConfig,
    RobotatFaults, ScriptedPoses,
};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::oneshot;
use tokio::task::JoinHandle;
use tokio::time::timeout;

const LIMIT: Duration = Duration::from_secs(20);

struct Running {
    address: SocketAddr,
    core: Arc<Mutex<Robotat>>,
    stop: oneshot::Sender<()>,
    task: JoinHandle<std::io::Result<()>>,
}

async fn start(ids: &[u32]) -> Running {
    start_with(ids, RobotatConfig::before_2026().faults).await
}

/// The server before 2026 (no greeting, no modelled latency): these clients read their first
/// bytes as a reply and time replies to the millisecond; the greeting's and the lab latency's
/// own tests are `tests/lab2026.rs`.
async fn start_with(ids: &[u32], faults: RobotatFaults) -> Running {
    let mut config = RobotatConfig {
        faults,
        ..RobotatConfig::before_2026()
    };
    let mut poses = ScriptedPoses::new();
    for &id in ids {
        config.mocap.agents.push(AgentConfig {
            id,
            ..AgentConfig::default()
        });
        poses.insert(
            id,
            Motion::Static(PlanarPose {
                x: 0.01 * id as f64,
                y: 0.0,
                yaw: 0.0,
            }),
        );
    }
    let core = Arc::new(Mutex::new(Robotat::new(config, 1).unwrap()));
    let source: Arc<Mutex<dyn PoseSource>> = Arc::new(Mutex::new(poses));
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let address = listener.local_addr().unwrap();
    let (stop, stopped) = oneshot::channel::<()>();
    let task = tokio::spawn(server::serve(
        listener,
        core.clone(),
        source,
        Instant::now(),
        async {
            let _ = stopped.await;
        },
    ));
    Running {
        address,
        core,
        stop,
        task,
    }
}

impl Running {
    async fn shut_down(self) -> Counters {
        self.stop.send(()).unwrap();
        timeout(LIMIT, self.task)
            .await
            .expect("server stops")
            .unwrap()
            .unwrap();
        let counters = self.core.lock().unwrap().counters();
        counters
    }
}

/// Asks for `id` `rounds` times, one request at a time; returns the slowest reply time.
async fn well_behaved(address: SocketAddr, id: u32, rounds: usize) -> Duration {
    well_behaved_from(address, id, rounds, None).await
}

/// [`well_behaved`], waiting at `first_reply` (when given) once its first reply came: the
/// troublemakers start while it is mid-way.
async fn well_behaved_from(
    address: SocketAddr,
    id: u32,
    rounds: usize,
    first_reply: Option<Arc<tokio::sync::Barrier>>,
) -> Duration {
    let mut stream = TcpStream::connect(address).await.unwrap();
    let request = format!("{{\"dst\": 1, \"cmd\": 1, \"pld\": {id}}}");
    let mut buf = [0u8; 256];
    let mut slowest = Duration::ZERO;
    for round in 0..rounds {
        let sent = Instant::now();
        stream.write_all(request.as_bytes()).await.unwrap();
        let n = timeout(LIMIT, stream.read(&mut buf))
            .await
            .expect("a reply")
            .unwrap();
        slowest = slowest.max(sent.elapsed());
        let pose: Vec<f64> = serde_json::from_slice(&buf[..n]).expect("one whole reply per read");
        assert_eq!(pose.len(), 7);
        assert!((pose[0] - 0.01 * id as f64).abs() < 0.001);
        if let Some(barrier) = &first_reply {
            if round == 0 {
                barrier.wait().await;
            }
        }
    }
    stream.write_all(b"EXIT").await.unwrap();
    assert_eq!(
        timeout(LIMIT, stream.read(&mut buf))
            .await
            .unwrap()
            .unwrap(),
        0,
        "closed after EXIT"
    );
    slowest
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sixty_four_concurrent_clients() {
    let ids: Vec<u32> = (1..=64).collect();
    let server = start(&ids).await;
    let clients: Vec<_> = ids
        .iter()
        .map(|&id| tokio::spawn(well_behaved(server.address, id, 25)))
        .collect();
    for client in clients {
        timeout(LIMIT, client)
            .await
            .expect("client finishes")
            .unwrap();
    }
    let counters = server.shut_down().await;
    assert_eq!(
        (
            counters.sessions,
            counters.requests,
            counters.replies,
            counters.exits
        ),
        (64, 64 * 25, 64 * 25, 64)
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn garbage_slow_and_silent_clients_do_not_delay_the_others() {
    // requests per good client: long enough that the troublemakers act while they ask
    const ROUNDS: usize = 1000;
    let _turn = realtime_turn::take();
    let server = start(&[1, 2, 3, 4]).await;
    let address = server.address;
    // The baseline, measured here on this machine's load: the same four clients alone.
    let mut baseline = Duration::ZERO;
    let alone: Vec<_> = (1..=4)
        .map(|id| tokio::spawn(well_behaved(address, id, ROUNDS)))
        .collect();
    for client in alone {
        baseline = baseline.max(timeout(LIMIT, client).await.expect("alone").unwrap());
    }
    // The same four again, the troublemakers let loose once each has its first reply: they
    // act while the good clients are mid-way.
    let first_reply = Arc::new(tokio::sync::Barrier::new(5));
    let good: Vec<_> = (1..=4)
        .map(|id| {
            tokio::spawn(well_behaved_from(
                address,
                id,
                ROUNDS,
                Some(first_reply.clone()),
            ))
        })
        .collect();
    first_reply.wait().await;
    let mut troublemakers = Vec::new();
    // Garbage: the server closes the connection.
    for k in 0..4u8 {
        troublemakers.push(tokio::spawn(async move {
            let mut stream = TcpStream::connect(address).await.unwrap();
            let _ = stream
                .write_all(&[k.wrapping_mul(37).wrapping_add(0x80); 512])
                .await;
            let mut buf = [0u8; 64];
            let closed = timeout(LIMIT, stream.read(&mut buf))
                .await
                .expect("server closes garbage");
            assert!(matches!(closed, Ok(0) | Err(_)));
        }));
    }
    // Oversized: an object that never ends.
    troublemakers.push(tokio::spawn(async move {
        let mut stream = TcpStream::connect(address).await.unwrap();
        let _ = stream.write_all(b"{\"dst\":1,\"pld\":\"").await;
        let _ = stream.write_all(&[b'x'; 70 * 1024]).await;
        let mut buf = [0u8; 64];
        let closed = timeout(LIMIT, stream.read(&mut buf))
            .await
            .expect("server closes oversized input");
        assert!(matches!(closed, Ok(0) | Err(_)));
    }));
    // Trickling: one byte every 20 ms, then it gets its reply.
    troublemakers.push(tokio::spawn(async move {
        let mut stream = TcpStream::connect(address).await.unwrap();
        for byte in br#"{"dst":1,"cmd":1,"pld":2}"# {
            stream.write_all(&[*byte]).await.unwrap();
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        let mut buf = [0u8; 256];
        let n = timeout(LIMIT, stream.read(&mut buf))
            .await
            .unwrap()
            .unwrap();
        assert!(n > 0);
    }));
    // Never reads: floods requests until the server gives up on it.
    troublemakers.push(tokio::spawn(async move {
        let mut stream = TcpStream::connect(address).await.unwrap();
        let burst = br#"{"dst":1,"cmd":1,"pld":[1,2,3,4]}"#.repeat(1000);
        let flood = async {
            for _ in 0..400 {
                if stream.write_all(&burst).await.is_err() {
                    break;
                }
            }
        };
        let _ = timeout(LIMIT, flood).await;
    }));
    // Silent: connected, says nothing.
    let silent: Vec<TcpStream> = {
        let mut v = Vec::new();
        for _ in 0..4 {
            v.push(TcpStream::connect(address).await.unwrap());
        }
        v
    };
    for client in good {
        let slowest = timeout(LIMIT, client)
            .await
            .expect("well-behaved client finishes")
            .unwrap();
        // Not delayed: the slowest reply among the troublemakers within a bound relative to
        // the slowest without them (the firmware gives up after 1 s; the wall-clock figure
        // on a quiet machine is the load benchmark's).
        assert!(
            slowest <= baseline * 10 + Duration::from_millis(100),
            "a reply took {slowest:?}, {baseline:?} at most without the troublemakers"
        );
    }
    for task in troublemakers {
        timeout(LIMIT, task)
            .await
            .expect("troublemaker finishes")
            .unwrap();
    }
    drop(silent);
    let counters = server.shut_down().await;
    assert_eq!(counters.malformed, 4);
    assert_eq!(counters.oversized, 1);
    assert_eq!(counters.slow_clients, 1, "{counters:?}");
    assert_eq!(
        counters.exits, 8,
        "four clients alone, four among the troublemakers"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shutdown_closes_open_connections() {
    let server = start(&[1]).await;
    let mut idle = TcpStream::connect(server.address).await.unwrap();
    // Make sure the connection is being served before stopping.
    idle.write_all(br#"{"dst":1,"cmd":1,"pld":1}"#)
        .await
        .unwrap();
    let mut buf = [0u8; 256];
    assert!(timeout(LIMIT, idle.read(&mut buf)).await.unwrap().unwrap() > 0);
    let counters = server.shut_down().await;
    assert_eq!(counters.replies, 1);
    assert!(matches!(
        timeout(LIMIT, idle.read(&mut buf)).await.unwrap(),
        Ok(0) | Err(_)
    ));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn latency_delays_replies_and_reset_sends_rst() {
    let _turn = realtime_turn::take();
    let server = start_with(
        &[1],
        RobotatFaults {
            latency_ms: 150.0,
            ..RobotatConfig::before_2026().faults
        },
    )
    .await;
    let mut stream = TcpStream::connect(server.address).await.unwrap();
    let sent = Instant::now();
    stream
        .write_all(br#"{"dst":1,"cmd":1,"pld":1}"#)
        .await
        .unwrap();
    let mut buf = [0u8; 256];
    assert!(
        timeout(LIMIT, stream.read(&mut buf))
            .await
            .unwrap()
            .unwrap()
            > 0
    );
    assert!(
        sent.elapsed() >= Duration::from_millis(150),
        "reply after {:?}",
        sent.elapsed()
    );
    server.shut_down().await;

    let server = start_with(
        &[1],
        RobotatFaults {
            reset_probability: 1.0,
            ..RobotatConfig::before_2026().faults
        },
    )
    .await;
    let mut stream = TcpStream::connect(server.address).await.unwrap();
    stream
        .write_all(br#"{"dst":1,"cmd":1,"pld":1}"#)
        .await
        .unwrap();
    let read = timeout(LIMIT, stream.read(&mut buf)).await.unwrap();
    assert_eq!(
        read.unwrap_err().kind(),
        std::io::ErrorKind::ConnectionReset
    );
    assert_eq!(server.shut_down().await.resets, 1);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn pipelined_requests_are_all_answered_in_order_a_few_a_turn() {
    // Many more than one turn's share in one write, then EXIT: every request answered, in
    // order (each asks for the next of three bodies), then the connection closed.
    const REQUESTS: usize = 25 * fake_robotat::server::ANSWERS_PER_TURN + 3;
    let server = start(&[1, 2, 3]).await;
    let mut stream = TcpStream::connect(server.address).await.unwrap();
    let mut requests = String::new();
    for k in 0..REQUESTS {
        requests.push_str(&format!("{{\"dst\":1,\"cmd\":1,\"pld\":{}}}", 1 + k % 3));
    }
    requests.push_str("EXIT");
    stream.write_all(requests.as_bytes()).await.unwrap();
    let mut replies = Vec::new();
    timeout(LIMIT, stream.read_to_end(&mut replies))
        .await
        .expect("the server answers and closes")
        .unwrap();
    let text = String::from_utf8(replies).unwrap();
    let xs: Vec<f64> = text
        .split_inclusive(']')
        .map(|reply| serde_json::from_str::<Vec<f64>>(reply).expect("a whole reply")[0])
        .collect();
    assert_eq!(xs.len(), REQUESTS, "{text}");
    for (k, x) in xs.iter().enumerate() {
        assert!(
            (x - 0.01 * (1 + k % 3) as f64).abs() < 0.001,
            "reply {k}: x {x}"
        );
    }
    let counters = server.shut_down().await;
    assert_eq!(counters.replies, REQUESTS as u64);
    assert_eq!(counters.exits, 1);
}
