//! The server behind a [`ClientLink`] over real loopback TCP: a read is handled only when the
//! link says it reached the server, a reply written only when the link says it reached the
//! client, in order, and a request still on its way when the client closes its side is
//! answered before the connection ends.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use fake_robotat::link::{ClientLink, Passage};
use fake_robotat::{
    server, AgentConfig, Motion, PlanarPose, Robotat, RobotatConfig, ScriptedPoses,
};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::time::timeout;

const LIMIT: Duration = Duration::from_secs(20);
const UP: Duration = Duration::from_millis(150);
const DOWN: Duration = Duration::from_millis(100);

/// A link with one delay each way that writes down what the server asked of it.
struct Fixed {
    replies: Arc<Mutex<Vec<(Passage, Duration)>>>,
}

impl ClientLink for Fixed {
    fn request_arrival(&mut self, read_at: Duration) -> Duration {
        read_at + UP
    }

    fn reply_arrival(&mut self, request: Passage, send_at: Duration) -> Duration {
        self.replies.lock().unwrap().push((request, send_at));
        send_at + DOWN
    }
}

/// Reads replies (JSON arrays) until `n` have come or the server closes; the poses and
/// whether the connection was closed after them.
async fn replies(stream: &mut TcpStream, n: usize) -> (Vec<Vec<f64>>, bool) {
    let mut bytes = Vec::new();
    let mut buf = [0u8; 1024];
    loop {
        let poses: Vec<Vec<f64>> = serde_json::Deserializer::from_slice(&bytes)
            .into_iter::<Vec<f64>>()
            .map_while(Result::ok)
            .collect();
        if poses.len() >= n {
            return (poses, false);
        }
        let read = timeout(LIMIT, stream.read(&mut buf))
            .await
            .expect("the server answers or closes")
            .unwrap();
        if read == 0 {
            return (poses, true);
        }
        bytes.extend_from_slice(&buf[..read]);
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn reads_and_replies_wait_for_the_link_in_order() {
    // the server before 2026 (no greeting, no modelled latency): the link's delays alone
    let mut config = RobotatConfig::before_2026();
    config.mocap.agents.push(AgentConfig {
        id: 3,
        ..AgentConfig::default()
    });
    let mut poses = ScriptedPoses::new();
    let pose = PlanarPose {
        x: 0.25,
        y: -0.5,
        yaw: 0.0,
    };
    poses.insert(3, Motion::Static(pose));
    let mut robotat = Robotat::new(config, 1).unwrap();
    robotat.keep_journal();
    let core = Arc::new(Mutex::new(robotat));
    let asked = Arc::new(Mutex::new(Vec::new()));
    let link = Arc::new(Mutex::new(Fixed {
        replies: asked.clone(),
    }));
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let address = listener.local_addr().unwrap();
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let start = Instant::now();
    let task = tokio::spawn(server::serve_over(
        listener,
        core.clone(),
        Arc::new(Mutex::new(poses)),
        link,
        start,
        async {
            let _ = stopped.await;
        },
    ));

    // two requests in one write: one read, two replies, each only after both delays
    let mut stream = TcpStream::connect(address).await.unwrap();
    let request = r#"{"dst":1,"cmd":1,"pld":3}"#;
    let sent = Instant::now();
    stream
        .write_all(format!("{request}{request}").as_bytes())
        .await
        .unwrap();
    let (got, closed) = replies(&mut stream, 2).await;
    assert!(sent.elapsed() >= UP + DOWN, "{:?}", sent.elapsed());
    assert!(!closed);
    assert_eq!(got.len(), 2);
    assert!(got
        .iter()
        .all(|p| (p[0] - 0.25).abs() < 1e-3 && (p[1] + 0.5).abs() < 1e-3));
    {
        let asked = asked.lock().unwrap();
        assert_eq!(asked.len(), 2, "one arrival asked per reply");
        let (passage, send_at) = asked[0];
        assert_eq!(asked[1].0, passage, "both from the one read");
        assert_eq!(passage.arrival, passage.read_at + UP);
        assert!(send_at >= passage.arrival);
        let journal = core.lock().unwrap().take_journal();
        let handled: Vec<Duration> = journal.iter().map(|(at, _)| *at).collect();
        assert_eq!(
            handled,
            vec![passage.arrival; 2],
            "the core saw the requests at their arrival"
        );
    }

    // a request on its way when the client closes its side is still answered, then the end
    let sent = Instant::now();
    stream.write_all(request.as_bytes()).await.unwrap();
    stream.shutdown().await.unwrap();
    let (got, _) = replies(&mut stream, 1).await;
    assert_eq!(got.len(), 1, "answered after the client's FIN");
    assert!(sent.elapsed() >= UP + DOWN, "{:?}", sent.elapsed());
    let (more, closed) = replies(&mut stream, 1).await;
    assert!(more.is_empty() && closed, "then the server closes");

    stop.send(()).unwrap();
    timeout(LIMIT, task).await.unwrap().unwrap().unwrap();
}
