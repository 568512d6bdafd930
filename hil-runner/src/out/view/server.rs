//! The view's HTTP server: axum on a tokio runtime of its own thread, so the
//! run loops (sync, either clock) are never held up by it. It serves the page
//! (built into the binary), the scene (`/api/scene`), a live run's frames as
//! server-sent events (`/api/events`: `history`, then `frame`s, `lag` when a
//! browser fell behind, `end`) and its report.html once it ended, a recorded run whole
//! (`/api/recording`) for the page's own player, and several recorded runs: their index
//! (`/api/runs`) and each run's scene, recording and report (`/api/runs/ID/…`).

use std::convert::Infallible;
use std::net::{SocketAddr, ToSocketAddrs};
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

use axum::extract::{Path, State};
use axum::http::{header, StatusCode};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use tokio::sync::broadcast::error::RecvError;

use super::replay::Served;
use super::runs::Catalogue;
use super::{LiveFeed, Message};

const INDEX_HTML: &str = include_str!("assets/index.html");
const VIEW_JS: &str = include_str!("assets/view.js");
const VIEW_CSS: &str = include_str!("assets/view.css");

/// Where the frames come from.
pub enum Source {
    /// A run going on now.
    Live(Arc<LiveFeed>),
    /// A recorded run, read once and shared by every request.
    Replay(Arc<Served>),
    /// Several recorded runs (`/api/scene` is then `{"mode": "runs", …}`).
    Runs(Arc<Catalogue>),
}

struct App {
    scene: Arc<str>,
    source: Source,
}

/// A running view server; [`ViewServer::stop`] ends it.
pub struct ViewServer {
    addr: SocketAddr,
    shutdown: Option<tokio::sync::oneshot::Sender<()>>,
    done: std::sync::mpsc::Receiver<()>,
}

impl ViewServer {
    /// Binds `bind` (`IP:PORT`; port 0 picks a free one) and serves `source`, its scene
    /// `scene` (JSON). Errors name the address.
    pub fn start(bind: &str, scene: String, source: Source) -> Result<ViewServer, String> {
        let addr = bind
            .to_socket_addrs()
            .map_err(|e| format!("view address `{bind}`: {e} (expected IP:PORT)"))?
            .next()
            .ok_or_else(|| format!("view address `{bind}`: no address"))?;
        let listener =
            std::net::TcpListener::bind(addr).map_err(|e| format!("view address {addr}: {e}"))?;
        listener
            .set_nonblocking(true)
            .map_err(|e| format!("view address {addr}: {e}"))?;
        let addr = listener
            .local_addr()
            .map_err(|e| format!("view address {addr}: {e}"))?;
        let scene: Arc<str> = scene.into();
        let app = Arc::new(App { scene, source });
        let router = Router::new()
            .route("/", get(index))
            .route("/view.js", get(script))
            .route("/view.css", get(style))
            .route("/api/scene", get(scene_json))
            .route("/api/events", get(events))
            .route("/api/recording", get(recording))
            .route("/report.html", get(report))
            .route("/api/runs", get(runs))
            .route("/api/runs/{id}/scene", get(run_scene))
            .route("/api/runs/{id}/recording", get(run_recording))
            .route("/api/runs/{id}/report.html", get(run_report))
            .with_state(app);
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .map_err(|e| format!("view server runtime: {e}"))?;
        let (shutdown, stop) = tokio::sync::oneshot::channel::<()>();
        let (finished, done) = std::sync::mpsc::channel();
        std::thread::Builder::new()
            .name("view-server".into())
            .spawn(move || {
                runtime.block_on(async move {
                    match tokio::net::TcpListener::from_std(listener) {
                        Ok(listener) => {
                            let served = axum::serve(listener, router)
                                .with_graceful_shutdown(async {
                                    let _ = stop.await;
                                })
                                .await;
                            if let Err(e) = served {
                                tracing::warn!("view server: {e}");
                            }
                        }
                        Err(e) => tracing::warn!("view server: {e}"),
                    }
                });
                let _ = finished.send(());
            })
            .map_err(|e| format!("view server thread: {e}"))?;
        Ok(ViewServer {
            addr,
            shutdown: Some(shutdown),
            done,
        })
    }

    /// The address it listens on.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// `http://IP:PORT/`.
    pub fn url(&self) -> String {
        format!("http://{}/", self.addr)
    }

    /// Stops serving: open connections get up to a second to finish, then are dropped
    /// with the process.
    pub fn stop(mut self) {
        if let Some(shutdown) = self.shutdown.take() {
            let _ = shutdown.send(());
        }
        let _ = self.done.recv_timeout(Duration::from_secs(1));
    }
}

fn with_type(content_type: &'static str, body: impl IntoResponse) -> Response {
    (
        [
            (header::CONTENT_TYPE, content_type),
            (header::CACHE_CONTROL, "no-store"),
        ],
        body,
    )
        .into_response()
}

async fn index() -> Response {
    with_type("text/html; charset=utf-8", INDEX_HTML)
}

async fn script() -> Response {
    with_type("text/javascript; charset=utf-8", VIEW_JS)
}

async fn style() -> Response {
    with_type("text/css; charset=utf-8", VIEW_CSS)
}

async fn scene_json(State(app): State<Arc<App>>) -> Response {
    with_type("application/json", app.scene.to_string())
}

async fn recording(State(app): State<Arc<App>>) -> Response {
    match &app.source {
        Source::Replay(served) => with_type("application/json", served.recording.clone()),
        Source::Live(_) => (StatusCode::NOT_FOUND, "a live run: /api/events").into_response(),
        Source::Runs(_) => (StatusCode::NOT_FOUND, "several runs: /api/runs").into_response(),
    }
}

async fn report(State(app): State<Arc<App>>) -> Response {
    match &app.source {
        Source::Replay(served) => report_of(served),
        Source::Live(feed) => match feed.report() {
            Some(html) => with_type("text/html; charset=utf-8", html.to_string()),
            None => (
                StatusCode::NOT_FOUND,
                "report.html is written when the run ends",
            )
                .into_response(),
        },
        Source::Runs(_) => (
            StatusCode::NOT_FOUND,
            "several runs: /api/runs/ID/report.html",
        )
            .into_response(),
    }
}

fn report_of(served: &Served) -> Response {
    match &served.report {
        Some(html) => with_type("text/html; charset=utf-8", html.clone()),
        None => (StatusCode::NOT_FOUND, "this run has no report.html").into_response(),
    }
}

async fn runs(State(app): State<Arc<App>>) -> Response {
    match &app.source {
        Source::Runs(catalogue) => with_type("application/json", catalogue.to_json()),
        _ => (StatusCode::NOT_FOUND, "one run: /api/recording").into_response(),
    }
}

/// Run `id` of the catalogue, loaded on its first request (off the server's thread).
async fn run_of(app: &App, id: usize) -> Result<Arc<Served>, Response> {
    let Source::Runs(catalogue) = &app.source else {
        return Err((StatusCode::NOT_FOUND, "one run: /api/recording").into_response());
    };
    let catalogue = catalogue.clone();
    match tokio::task::spawn_blocking(move || catalogue.get(id)).await {
        Ok(Ok(served)) => Ok(served),
        Ok(Err(e)) => Err((StatusCode::NOT_FOUND, e).into_response()),
        Err(e) => Err((StatusCode::INTERNAL_SERVER_ERROR, e.to_string()).into_response()),
    }
}

async fn run_scene(State(app): State<Arc<App>>, Path(id): Path<usize>) -> Response {
    match run_of(&app, id).await {
        Ok(served) => with_type("application/json", served.scene.clone()),
        Err(r) => r,
    }
}

async fn run_recording(State(app): State<Arc<App>>, Path(id): Path<usize>) -> Response {
    match run_of(&app, id).await {
        Ok(served) => with_type("application/json", served.recording.clone()),
        Err(r) => r,
    }
}

async fn run_report(State(app): State<Arc<App>>, Path(id): Path<usize>) -> Response {
    match run_of(&app, id).await {
        Ok(served) => report_of(&served),
        Err(r) => r,
    }
}

/// Counts a browser watching while its stream lives.
struct Watching(Arc<LiveFeed>);

impl Watching {
    fn new(feed: Arc<LiveFeed>) -> Watching {
        feed.watching.fetch_add(1, Ordering::Relaxed);
        feed.connected.fetch_add(1, Ordering::Relaxed);
        Watching(feed)
    }
}

impl Drop for Watching {
    fn drop(&mut self) {
        self.0.watching.fetch_sub(1, Ordering::Relaxed);
    }
}

/// Where one browser's stream is.
struct Stream {
    history: Option<String>,
    end: Option<Arc<str>>,
    receiver: tokio::sync::broadcast::Receiver<Message>,
    watching: Watching,
    done: bool,
}

async fn events(State(app): State<Arc<App>>) -> Response {
    let Source::Live(feed) = &app.source else {
        return (StatusCode::NOT_FOUND, "a recorded run: /api/recording").into_response();
    };
    let (history, end, receiver) = feed.join();
    let mut all = String::with_capacity(history.iter().map(|f| f.len() + 1).sum::<usize>() + 2);
    all.push('[');
    for (i, f) in history.iter().enumerate() {
        if i > 0 {
            all.push(',');
        }
        all.push_str(f);
    }
    all.push(']');
    let start = Stream {
        history: Some(all),
        end,
        receiver,
        watching: Watching::new(feed.clone()),
        done: false,
    };
    let stream = futures_util::stream::unfold(start, |mut s| async move {
        if s.done {
            return None;
        }
        if let Some(history) = s.history.take() {
            return Some((
                Ok::<_, Infallible>(Event::default().event("history").data(history)),
                s,
            ));
        }
        if let Some(end) = s.end.take() {
            s.done = true;
            return Some((Ok(Event::default().event("end").data(&*end)), s));
        }
        let event = match s.receiver.recv().await {
            Ok(Message::Frame(json)) => Event::default().event("frame").data(&*json),
            Ok(Message::End(json)) => {
                s.done = true;
                Event::default().event("end").data(&*json)
            }
            Err(RecvError::Lagged(n)) => {
                s.watching.0.dropped.fetch_add(n, Ordering::Relaxed);
                Event::default()
                    .event("lag")
                    .data(format!("{{\"dropped\":{n}}}"))
            }
            Err(RecvError::Closed) => return None,
        };
        Some((Ok(event), s))
    });
    Sse::new(stream)
        .keep_alive(KeepAlive::default())
        .into_response()
}

#[cfg(test)]
mod tests {
    use std::io::{Read, Write};
    use std::time::Instant;

    use super::*;
    use crate::out::view::{RunEnd, Scene, ViewFrame};

    #[test]
    fn a_browser_that_stops_reading_never_holds_the_run_and_is_told_what_it_lost() {
        let feed = LiveFeed::new();
        let route = track::Route::builtin(1).unwrap();
        let scene = Scene::new(
            "test".into(),
            &track::Track::builtin(),
            &route,
            &[],
            "live",
            None,
        );
        let scene = serde_json::to_string(&scene).unwrap();
        let server = ViewServer::start("127.0.0.1:0", scene, Source::Live(feed.clone())).unwrap();
        let mut client = std::net::TcpStream::connect(server.addr()).unwrap();
        client
            .write_all(b"GET /api/events HTTP/1.1\r\nHost: test\r\n\r\n")
            .unwrap();
        let start = Instant::now();
        while feed.watching.load(Ordering::Relaxed) == 0 {
            assert!(start.elapsed() < Duration::from_secs(5), "never connected");
            std::thread::sleep(Duration::from_millis(10));
        }
        // ~30 MB of frames, far more than the socket buffers hold, while the client reads nothing
        let frame = |i: usize| ViewFrame {
            t: i as f64 * 0.05,
            pose: [0.0, 0.0, 0.0],
            estimate: None,
            waypoints: Vec::new(),
            fed: 0,
            mocap: None,
            cross_track_m: None,
            events: vec![
                crate::model::timeline::trace_event(0.0, &"x".repeat(1000), None).expect("a note"),
            ],
            events_dropped: 0,
            hidden: Vec::new(),
            robot: None,
            others: Vec::new(),
        };
        // the run's side never waits for a browser: pushing would block for ever on one that
        // does not read, so it must finish, on its own thread, while the client reads nothing
        let (pushed, done) = std::sync::mpsc::channel();
        let pusher = {
            let feed = feed.clone();
            std::thread::spawn(move || {
                for i in 0..30_000 {
                    feed.push(&frame(i));
                }
                let _ = pushed.send(());
            })
        };
        done.recv_timeout(Duration::from_secs(120))
            .expect("every push returned while the browser read nothing");
        pusher.join().unwrap();
        feed.finish(
            &RunEnd {
                verdict: "passed".into(),
                at_s: 1.0,
                cause: "test".into(),
                passed: true,
                warnings: Vec::new(),
                report: None,
            },
            None,
        );
        // now it reads: it is told how many frames it lost, then gets the end
        client
            .set_read_timeout(Some(Duration::from_secs(10)))
            .unwrap();
        let mut seen = Vec::new();
        let mut buf = vec![0u8; 1 << 16];
        let reading = Instant::now();
        let text = loop {
            let n = client.read(&mut buf).unwrap_or(0);
            seen.extend_from_slice(&buf[..n]);
            let text = String::from_utf8_lossy(&seen);
            if text.contains("event: end") || n == 0 {
                break text.into_owned();
            }
            assert!(reading.elapsed() < Duration::from_secs(20), "no end");
            // keep only the tail: the events that matter are short
            if seen.len() > 1 << 20 && !text.contains("event: lag") {
                seen.drain(..seen.len() - 4096);
            }
        };
        assert!(text.contains("event: lag"), "told it lost frames");
        assert!(text.contains("event: end"), "and the end");
        assert!(feed.dropped.load(Ordering::Relaxed) > 0);
        server.stop();
    }
}
