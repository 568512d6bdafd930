//! Headless Chromium for the tests that open a page: Debian's chromium driven over WebDriver
//! (chromedriver), its browser console kept; without it the tests say so and skip, except
//! under CI (`CI` set), where that is a failure. Screenshots go to `target/view-screenshots/`.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use std::sync::mpsc::{self, Receiver};
use std::time::{Duration, Instant};
use test_support::{ChildGuard, TempDir};

use base64::Engine;
use serde_json::{json, Value};

pub const CHROMIUM: &str = "/usr/bin/chromium";
pub const CHROMEDRIVER: &str = "/usr/bin/chromedriver";

/// `target/view-screenshots/`, from the test executable's path (`target/debug/deps/…`).
pub fn screenshots() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let target = exe.ancestors().nth(3).unwrap().to_path_buf();
    let dir = target.join("view-screenshots");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Whether a browser is here; under CI its absence fails the test.
pub fn browser_available() -> bool {
    if Path::new(CHROMIUM).exists() && Path::new(CHROMEDRIVER).exists() {
        return true;
    }
    let message = format!(
        "no {CHROMIUM} or {CHROMEDRIVER}: run scripts/setup (installs Debian's chromium and chromium-driver)"
    );
    test_support::skipped("the browser tests", &message);
    false
}

pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// The lines a child prints on stdout, as they come.
pub fn lines_of(child: &mut Child) -> Receiver<String> {
    let out = child.stdout.take().unwrap();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(out).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    rx
}

/// Waits for the line starting with `prefix`; fails with what came instead.
pub fn wait_line(rx: &Receiver<String>, prefix: &str, limit: Duration) -> String {
    let start = Instant::now();
    let mut seen = Vec::new();
    while let Some(left) = limit.checked_sub(start.elapsed()) {
        match rx.recv_timeout(left) {
            Ok(line) if line.starts_with(prefix) => return line,
            Ok(line) => seen.push(line),
            Err(_) => break,
        }
    }
    panic!("no `{prefix}` line within {limit:?}; got {seen:#?}");
}

/// `hil-runner view ARGS… --bind 127.0.0.1:0` started from the repository root: the process
/// (ended with the guard) and the page's URL from its ready line.
pub fn serve_view<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> (ChildGuard, String) {
    let mut view = ChildGuard::spawn(
        Command::new(env!("CARGO_BIN_EXE_hil-runner"))
            .current_dir(super::root())
            .arg("view")
            .args(args)
            .args(["--bind", "127.0.0.1:0"])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped()),
    )
    .expect("starting hil-runner view");
    let lines = lines_of(&mut view);
    let ready = wait_line(&lines, "view on http://127.0.0.1:", Duration::from_secs(30));
    (view, ready.trim_start_matches("view on ").to_string())
}

/// A headless Chromium session over WebDriver.
pub struct Browser {
    base: String,
    session: String,
    /// Dropped after the session is deleted ([`Drop`]), before the profile is removed.
    _driver: ChildGuard,
    _profile: TempDir,
}

impl Browser {
    pub fn start(name: &str) -> Browser {
        let port = free_port();
        // chromedriver and the chromium it starts share its process group: the guard ends
        // them all, also when a test fails before the session is deleted
        let mut driver = ChildGuard::spawn(
            Command::new(CHROMEDRIVER)
                .arg(format!("--port={port}"))
                .stdout(Stdio::piped())
                .stderr(Stdio::null()),
        )
        .expect("starting chromedriver");
        let lines = lines_of(&mut driver);
        wait_line(&lines, "ChromeDriver was started", Duration::from_secs(10));
        let base = format!("http://127.0.0.1:{port}");
        let profile = test_support::temp_dir(&format!("chromium-profile-{name}"));
        let args = [
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-dev-shm-usage",
            "--window-size=1500,1000",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([format!("--user-data-dir={}", profile.path().display())])
        .collect::<Vec<_>>();
        let caps = json!({"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {"binary": CHROMIUM, "args": args},
            "goog:loggingPrefs": {"browser": "ALL"}
        }}});
        let reply: Value = ureq::post(&format!("{base}/session"))
            .timeout(Duration::from_secs(30))
            .send_json(caps)
            .expect("new WebDriver session")
            .into_json()
            .unwrap();
        let session = reply["value"]["sessionId"]
            .as_str()
            .unwrap_or_else(|| panic!("no session: {reply}"))
            .to_string();
        Browser {
            base,
            session,
            _driver: driver,
            _profile: profile,
        }
    }

    pub fn post(&self, path: &str, body: Value) -> Value {
        let url = format!("{}/session/{}/{path}", self.base, self.session);
        match ureq::post(&url)
            .timeout(Duration::from_secs(20))
            .send_json(body)
        {
            Ok(r) => r.into_json::<Value>().unwrap()["value"].clone(),
            Err(ureq::Error::Status(code, r)) => {
                panic!("{path}: {code} {}", r.into_string().unwrap_or_default())
            }
            Err(e) => panic!("{path}: {e}"),
        }
    }

    /// The browser console's errors (level SEVERE) since the last call: script errors,
    /// resources that failed to load.
    pub fn console_errors(&self) -> Vec<String> {
        let log = self.post("se/log", json!({ "type": "browser" }));
        log.as_array()
            .into_iter()
            .flatten()
            .filter(|entry| entry["level"] == "SEVERE")
            .map(|entry| entry["message"].as_str().unwrap_or_default().to_string())
            .collect()
    }

    pub fn open(&self, url: &str) {
        self.post("url", json!({ "url": url }));
    }

    /// Runs `script` (a function body) in the page and returns its value.
    pub fn js(&self, script: &str) -> Value {
        self.post("execute/sync", json!({ "script": script, "args": [] }))
    }

    /// Polls `script` until it returns something truthy (not null, false, "" or 0).
    pub fn wait_for(&self, what: &str, script: &str, limit: Duration) -> Value {
        let start = Instant::now();
        loop {
            let v = self.js(script);
            let truthy = match &v {
                Value::Null => false,
                Value::Bool(b) => *b,
                Value::String(s) => !s.is_empty(),
                Value::Number(n) => n.as_f64() != Some(0.0),
                _ => true,
            };
            if truthy {
                return v;
            }
            assert!(
                start.elapsed() < limit,
                "{what}: not within {limit:?} (last {v})"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Sets the window to `width` × `height` CSS pixels (headless: the page's viewport).
    pub fn set_size(&self, width: u32, height: u32) {
        self.post("window/rect", json!({ "width": width, "height": height }));
    }

    /// Types `keys` as a person would (WebDriver key actions, to the focused element; the
    /// page's body when nothing is focused). `\u{E00C}`-style codes are WebDriver's special keys.
    pub fn keys(&self, keys: &str) {
        let mut actions = Vec::new();
        for c in keys.chars() {
            actions.push(json!({ "type": "keyDown", "value": c.to_string() }));
            actions.push(json!({ "type": "keyUp", "value": c.to_string() }));
        }
        self.post(
            "actions",
            json!({ "actions": [{ "type": "key", "id": "keyboard", "actions": actions }] }),
        );
    }

    /// Clicks the first element `css` selects, as a person would (WebDriver element click:
    /// scrolled into view, hit-tested).
    pub fn click(&self, css: &str) {
        let found = self.post("element", json!({ "using": "css selector", "value": css }));
        let id = found
            .as_object()
            .and_then(|o| o.values().next())
            .and_then(Value::as_str)
            .unwrap_or_else(|| panic!("no element `{css}`: {found}"))
            .to_string();
        self.post(&format!("element/{id}/click"), json!({}));
    }

    pub fn screenshot(&self, name: &str) -> PathBuf {
        let url = format!("{}/session/{}/screenshot", self.base, self.session);
        let v: Value = ureq::get(&url)
            .timeout(Duration::from_secs(20))
            .call()
            .unwrap()
            .into_json()
            .unwrap();
        let png = base64::engine::general_purpose::STANDARD
            .decode(v["value"].as_str().unwrap())
            .unwrap();
        assert!(png.starts_with(b"\x89PNG"), "a PNG");
        let path = screenshots().join(name);
        std::fs::write(&path, png).unwrap();
        path
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let url = format!("{}/session/{}", self.base, self.session);
        let _ = ureq::delete(&url).timeout(Duration::from_secs(5)).call();
    }
}
