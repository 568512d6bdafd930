//! How a host-built app ends: it lives on after app_main returns, exits 0 on SIGTERM, and
//! stops by itself when the process that started it is gone.

mod common;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn the_app_lives_after_app_main_and_exits_cleanly_on_sigterm() {
    let exe = common::build("idle");
    let mut app = common::spawn(&exe, &[]);
    app.expect_line("running", Duration::from_secs(10));
    assert!(
        app.child.try_wait().unwrap().is_none(),
        "alive after app_main returned"
    );
    let pid = nix::unistd::Pid::from_raw(app.child.id() as i32);
    nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGTERM).unwrap();
    let status = app.wait_exit(Duration::from_secs(5));
    assert_eq!(
        status.code(),
        Some(0),
        "{}",
        idf_host::describe_exit(status)
    );
}

#[test]
fn an_orphaned_app_stops_by_itself() {
    let exe = common::build("idle");
    // sh starts the app in the background, prints its pid and exits a little later (the app
    // then knows its parent): the app is orphaned mid-run, as when the runner dies.
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "'{}' >/dev/null 2>&1 & echo $!; sleep 0.5",
            exe.display()
        ))
        .stdout(Stdio::piped())
        .output()
        .unwrap();
    let pid: i32 = String::from_utf8_lossy(&out.stdout)
        .trim()
        .parse()
        .expect("pid");
    let alive = || std::path::Path::new(&format!("/proc/{pid}")).exists() && !is_zombie(pid);
    let deadline = Instant::now() + Duration::from_secs(5);
    while alive() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(50));
    }
    let still_running = alive();
    if still_running {
        let _ = nix::sys::signal::kill(
            nix::unistd::Pid::from_raw(pid),
            nix::sys::signal::Signal::SIGKILL,
        );
    }
    assert!(!still_running, "orphaned app {pid} still running after 5 s");
}

fn is_zombie(pid: i32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .map(|s| {
            s.rsplit(')')
                .next()
                .unwrap_or("")
                .trim_start()
                .starts_with('Z')
        })
        .unwrap_or(true)
}
