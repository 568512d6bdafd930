//! Every command in the READMEs runs as written (issue 13, part 1).
//!
//! The shell blocks of `README.md`, `hil-runner/README.md`,
//! `idf-host/README.md` and `python/pytest-embedded-hil/README.md` (fenced ```` ``` ````/```` ```sh ```` blocks and
//! 4-space indented blocks) are read, continuation lines joined, and every
//! line that starts a command (`cargo`, `hil-runner`, `scripts/…`, `ip`,
//! `python3`, `VAR=value …`) is either run here or named in [`NOT_RUN`] with the reason
//! (bench hardware, placeholders, the test suite itself). Diagrams and
//! synopses are ```` ```text ```` blocks and are not read. Both ways are
//! checked: a command the READMEs gain is run (or the test fails until it
//! is named), and a [`NOT_RUN`] entry the READMEs lost fails the test.
//!
//! Running "as written": `cargo run [--release] -p PKG --` becomes the binary
//! of PKG built for this test; `target/release/robotat-firmware` becomes the
//! built reference firmware; the command runs under `sh -c` from the
//! repository root; outputs (`--out`, `--csv`, `--junit`, a `run` without
//! `--out`) go to a fresh directory. Every command must exit 0 (or the N of a
//! trailing `# exit N` comment), as the
//! READMEs promise. The two emulators (`fake-robotat`, `fake-3pi`) are
//! servers: they must print their ready line, and fake-robotat must answer
//! a pose request, before the test stops them.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use rig_tests::{binaries, out_dir, root};
use test_support::ChildGuard;

/// The READMEs whose commands must run.
const READMES: &[&str] = &[
    "README.md",
    "hil-runner/README.md",
    "idf-host/README.md",
    "python/pytest-embedded-hil/README.md",
];

/// Commands shown in the READMEs that this test does not run, by a part of
/// their text, with the reason.
const NOT_RUN: &[(&str, &str)] = &[
    ("scripts/test", "the whole test suite, which runs this test"),
    (
        "cargo test -p hil-runner -p rig-tests",
        "the test suite, which runs this test",
    ),
    (
        "--firmware bench",
        "hardware-only: needs an ESP32 on the bench (tests/tests/bench_netns.rs runs it against the example app in network namespaces)",
    ),
    (
        "bench check --set bench.serial",
        "hardware-only: checks the bench's serial devices and lab addresses (hil-runner/tests/bench_check.rs runs each failure path)",
    ),
    (
        "exec:path/to/your-firmware",
        "placeholder for the user's own firmware (hil-runner/README.md runs the reference firmware the same way)",
    ),
    (
        "idf build DIR --set-config",
        "DIR is a placeholder for an app with that Kconfig option",
    ),
    ("target/idf-host/<hash>/app", "placeholder path of a built app"),
    (
        "pytest python/pytest-embedded-hil/tests -q",
        "the package's whole suite, which tests/tests/pytest_embedded.rs runs",
    ),
    (
        "hil-runner merge runs/",
        "merges the --out directories of the shard commands before it, which this test sends to fresh directories of their own; hil-runner/tests/shards.rs merges run and search shards",
    ),
    (
        "--view",
        "serves the browser view on the fixed port 8700 while it runs; hil-runner/tests/view.rs runs it on a free port in headless Chromium, and on 8700 itself in view_without_an_address_serves_on_loopback_port_8700",
    ),
    (
        "-- view runs/",
        "serves until Ctrl-C, and <timestamp> is a placeholder; hil-runner/tests/view.rs replays a run in headless Chromium",
    ),
];

/// How long one command may take (the real-time route run is ~15 s).
const COMMAND_TIMEOUT: Duration = Duration::from_secs(180);

/// A command found in a README.
#[derive(Debug, Clone, PartialEq)]
struct Found {
    readme: &'static str,
    line: usize,
    text: String,
}

/// The command lines of a README's shell blocks.
fn commands(readme: &'static str, text: &str) -> Vec<Found> {
    let mut out = Vec::new();
    let mut fence: Option<bool> = None; // Some(shell?) inside a fenced block
    let mut pending: Option<(usize, String)> = None;
    let mut previous_blank = true;
    for (i, raw) in text.lines().enumerate() {
        let trimmed = raw.trim_start();
        if let Some(info) = trimmed.strip_prefix("```") {
            fence = match fence {
                Some(_) => None,
                None => Some(matches!(
                    info.trim(),
                    "" | "sh" | "bash" | "shell" | "console"
                )),
            };
            previous_blank = false;
            continue;
        }
        let in_block = match fence {
            Some(shell) => shell,
            // Indented block: 4 spaces after a blank line (or continuing one).
            None => raw.starts_with("    ") && (previous_blank || pending.is_some()),
        };
        previous_blank = raw.trim().is_empty();
        if !in_block {
            pending = None;
            continue;
        }
        let line = raw.trim();
        let (start, mut joined) = match pending.take() {
            Some((start, so_far)) => (start, so_far + " " + line),
            None if is_command(line) => (i + 1, line.to_string()),
            None => continue,
        };
        if joined.ends_with('\\') {
            joined.pop();
            pending = Some((start, joined.trim_end().to_string()));
            continue;
        }
        out.push(Found {
            readme,
            line: start,
            text: joined,
        });
    }
    out
}

/// A line that starts a command (not a comment, diagram or output).
fn is_command(line: &str) -> bool {
    let first = line.split_whitespace().next().unwrap_or("");
    let env_assignment = first.split_once('=').is_some_and(|(k, _)| {
        !k.is_empty()
            && k.chars()
                .all(|c| c.is_ascii_uppercase() || c == '_' || c.is_ascii_digit())
    });
    matches!(first, "cargo" | "hil-runner" | "ip" | "gdb" | "python3")
        || first.starts_with("scripts/")
        || env_assignment
}

/// `text` as this test runs it: built binaries for `cargo run`, outputs
/// into `out`.
fn translate(text: &str, bin: &Path, out: &Path) -> String {
    let mut s = text.to_string();
    for package in ["hil-runner", "fake-robotat", "fake-3pi", "robotat-firmware"] {
        let exe = bin.join(package).display().to_string();
        for form in [
            format!("cargo run --release -p {package} --"),
            format!("cargo run -p {package} --"),
        ] {
            s = s.replace(&form, &exe);
        }
    }
    if let Some(rest) = s.strip_prefix("hil-runner ") {
        s = format!("{} {rest}", bin.join("hil-runner").display());
    }
    s = s.replace(
        "target/release/robotat-firmware",
        &bin.join("robotat-firmware").display().to_string(),
    );
    let mut words: Vec<String> = s.split(' ').map(str::to_string).collect();
    for i in 1..words.len() {
        if matches!(words[i - 1].as_str(), "--out" | "--csv" | "--junit")
            && !words[i].starts_with('/')
        {
            words[i] = out.join(&words[i]).display().to_string();
        }
    }
    let is_run =
        words.get(1).map(String::as_str) == Some("run") && words[0].ends_with("hil-runner");
    let mut s = words.join(" ");
    if is_run && !words.iter().any(|w| w == "--out") {
        s.push_str(&format!(" --out {}", out.join("run").display()));
    }
    s
}

/// Runs `cmd` under `sh -c` from the repository root; its exit code and output. On a
/// timeout (or a panic) `sh` and everything it started are killed, as a process group.
fn run(cmd: &str, bin: &Path) -> (Option<i32>, String) {
    let path = std::env::var_os("PATH").unwrap_or_default();
    let path = std::env::join_paths(
        std::iter::once(bin.to_path_buf()).chain(std::env::split_paths(&path)),
    )
    .expect("PATH entries without `:`");
    let mut child = ChildGuard::spawn(
        Command::new("sh")
            .args(["-c", cmd])
            .current_dir(root())
            .env("PATH", path)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped()),
    )
    .expect("starting sh");
    let mut readers = Vec::new();
    for mut pipe in [
        Box::new(child.stdout.take().unwrap()) as Box<dyn Read + Send>,
        Box::new(child.stderr.take().unwrap()),
    ] {
        readers.push(std::thread::spawn(move || {
            let mut text = String::new();
            let _ = pipe.read_to_string(&mut text);
            text
        }));
    }
    let status = child.wait_timeout(COMMAND_TIMEOUT).expect("waiting for sh");
    // what `sh` left running would hold the pipes open: the group goes before the readers end
    drop(child);
    let output: String = readers
        .into_iter()
        .map(|r| r.join().unwrap_or_default())
        .collect();
    (status.and_then(|s| s.code()), output)
}

/// A server command: started, its ready line awaited, then stopped. Returns
/// the ready line.
fn start_server(cmd: &str, ready: &str) -> (ChildGuard, String) {
    let mut child = ChildGuard::spawn(
        Command::new("sh")
            .args(["-c", &format!("exec {cmd}")])
            .current_dir(root())
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit()),
    )
    .expect("starting sh");
    let stdout = child.stdout.take().unwrap();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        match rx.recv_timeout(left) {
            Ok(line) if line.contains(ready) => return (child, line),
            Ok(_) => continue,
            Err(_) => panic!("`{cmd}`: no `{ready}` line within 30 s"),
        }
    }
}

#[test]
fn every_readme_command_runs_as_written() {
    let mut found = Vec::new();
    for readme in READMES {
        let text = std::fs::read_to_string(root().join(readme)).expect("README readable");
        for f in commands(readme, &text) {
            if !found.iter().any(|g: &Found| g.text == f.text) {
                found.push(f);
            }
        }
    }
    assert!(found.len() >= 10, "too few commands found: {found:#?}");
    for (key, why) in NOT_RUN {
        assert!(
            found.iter().any(|f| f.text.contains(key)),
            "NOT_RUN lists `{key}` ({why}) but no README shows it any more"
        );
    }
    let bin = binaries();
    let out = out_dir("readme-commands");
    let mut ran = 0;
    for (n, f) in found.iter().enumerate() {
        let place = format!("{}:{}", f.readme, f.line);
        if let Some((_, why)) = NOT_RUN.iter().find(|(key, _)| f.text.contains(key)) {
            eprintln!("skipped {place}: `{}`: {why}", f.text);
            continue;
        }
        let dir = out.join(format!("{n:02}"));
        std::fs::create_dir_all(&dir).unwrap();
        let cmd = translate(&f.text, bin, &dir);
        eprintln!("running {place}: {cmd}");
        if f.text.contains("-p fake-robotat") {
            let (child, line) = start_server(&cmd, "listening on");
            let addr = line.rsplit(' ').next().unwrap().to_string();
            let reply = pose_reply(&addr);
            drop(child);
            let reply = reply.unwrap_or_else(|e| panic!("{place}: `{cmd}`: no pose reply: {e}"));
            assert!(reply.starts_with('['), "{place}: array framing: {reply}");
        } else if f.text.contains("-p fake-3pi") {
            let (child, line) = start_server(&cmd, "ready on");
            drop(child);
            assert!(line.contains("/tmp/ttyFAKE3PI"), "{place}: {line}");
        } else {
            let _turn = realtime_turn::take();
            let started = Instant::now();
            let (code, output) = run(&cmd, bin);
            // a command the README says fails ends with `# exit N`
            let expected = f
                .text
                .rsplit_once("# exit ")
                .and_then(|(_, n)| n.trim().parse::<i32>().ok())
                .unwrap_or(0);
            assert_eq!(
                code,
                Some(expected),
                "{place}: `{}` exited {code:?} after {:.1} s, not {expected} as the README promises:\n{output}",
                f.text,
                started.elapsed().as_secs_f64()
            );
        }
        ran += 1;
    }
    assert!(ran >= 8, "only {ran} commands ran");
}

/// One pose request for agent 1 to fake-robotat at `addr`; the reply text.
fn pose_reply(addr: &str) -> std::io::Result<String> {
    let mut s = TcpStream::connect(addr)?;
    s.set_read_timeout(Some(Duration::from_secs(5)))?;
    // the server greets first, as the lab's does (SPEC §3a); the toolbox flushes it
    let mut greeting = [0u8; fake_robotat::GREETING.len()];
    s.read_exact(&mut greeting)?;
    if &greeting != fake_robotat::GREETING {
        return Err(std::io::Error::other(format!(
            "not the greeting: {}",
            String::from_utf8_lossy(&greeting)
        )));
    }
    s.write_all(br#"{"dst":1,"cmd":1,"pld":1}"#)?;
    let mut buf = [0u8; 512];
    let n = s.read(&mut buf)?;
    Ok(String::from_utf8_lossy(&buf[..n]).into_owned())
}

#[test]
fn commands_are_found_in_shell_blocks_only() {
    let text = "intro\n\n    cargo run -p a -- x\n\n```toml\ncargo = 1\n```\n\n```sh\n# comment\nhil-runner run a.toml \\\n  --set b=1\nHIL_X=1 \\\n  prog\n```\n\n```rust\ncargo run\n```\nnot    cargo\n";
    let found: Vec<String> = commands("R", text).into_iter().map(|f| f.text).collect();
    assert_eq!(
        found,
        [
            "cargo run -p a -- x",
            "hil-runner run a.toml --set b=1",
            "HIL_X=1 prog"
        ]
    );
    let t = translate(
        "cargo run --release -p hil-runner -- map --out map.svg",
        Path::new("/b"),
        Path::new("/o"),
    );
    assert_eq!(t, "/b/hil-runner map --out /o/map.svg");
    let t = translate(
        "cargo run --release -p hil-runner -- run s.toml",
        Path::new("/b"),
        Path::new("/o"),
    );
    assert_eq!(t, "/b/hil-runner run s.toml --out /o/run");
}
