//! The fork server's client (`idf_host::fork_server`) against a real app: it becomes ready, forks
//! runs that get the request's environment, directory and descriptors, hands back each run's wait
//! status (an exit and a crash), refuses a request larger than the server takes and a start-up
//! that prints, and ends with its socket, taking its runs with it.

mod common;

use std::ffi::OsStr;
use std::io::Read;
use std::os::fd::{AsFd, OwnedFd};
use std::time::Duration;

use idf_host::fork_server::{read_status, ForkError, ForkRequest, ForkServer, Reply, RunFds};

struct Run {
    pid: i32,
    stdout: OwnedFd,
    status: OwnedFd,
}

/// A stand-in server: a shell script in a temp dir run as the app.
fn script(dir: &test_support::TempDir, body: &str) -> std::path::PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let path = dir.path().join("server");
    std::fs::write(&path, format!("#!/bin/sh\n{body}\n")).unwrap();
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    path
}

fn pipe() -> (OwnedFd, OwnedFd) {
    nix::unistd::pipe().unwrap()
}

/// Forks a run with `env` as its whole environment, in `cwd`.
fn fork(server: &mut ForkServer, env: &[(&OsStr, &OsStr)], cwd: &str) -> Result<Run, ForkError> {
    let (control, _rig_end) = std::os::unix::net::UnixStream::pair().unwrap();
    let (stdout, stdout_w) = pipe();
    let (stderr, stderr_w) = pipe();
    let (status, status_w) = pipe();
    let request = ForkRequest {
        cpus: &[],
        cwd: OsStr::new(cwd),
        cgroup_procs: None,
        env,
    };
    let fds = RunFds {
        control: control.as_fd(),
        stdout: stdout_w.as_fd(),
        stderr: stderr_w.as_fd(),
        status: status_w.as_fd(),
    };
    drop(stderr);
    match server.fork(&request, fds)? {
        Reply::Forked { pid, cgroup_errno } => {
            assert_eq!(cgroup_errno, None, "no cgroup was asked");
            Ok(Run {
                pid,
                stdout,
                status,
            })
        }
        Reply::Refused { errno, words } => Err(ForkError::Refused { errno, words }),
    }
}

/// The run's first console line (its start-up is over: its stop signals are handled).
fn first_line(run: &Run) -> String {
    let mut out = std::fs::File::from(run.stdout.try_clone().unwrap());
    let (mut seen, mut byte) = (Vec::new(), [0u8; 1]);
    while !seen.ends_with(b"\n") || !String::from_utf8_lossy(&seen).contains("constructed") {
        assert_eq!(
            out.read(&mut byte).unwrap(),
            1,
            "the run's console ended: {seen:?}"
        );
        seen.push(byte[0]);
    }
    String::from_utf8_lossy(&seen).into_owned()
}

fn alive(pid: i32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|s| {
        s.rsplit(')')
            .next()
            .and_then(|r| r.split_whitespace().next())
            != Some("Z")
    })
}

#[test]
fn runs_are_forked_with_their_settings_and_their_statuses_come_back() {
    let exe = common::build("fork_state");
    let mut server = ForkServer::start(&exe).unwrap_or_else(|e| panic!("{e}"));
    let server_pid = server.pid() as i32;
    let tmp = std::env::temp_dir();
    assert!(alive(server_pid), "the server runs");
    let env = [(OsStr::new("HIL_TEST_FORK_MARK"), OsStr::new("given"))];
    let run = fork(&mut server, &env, tmp.to_str().unwrap()).unwrap_or_else(|e| panic!("{e}"));
    assert_ne!(run.pid, server_pid);
    // a run on the real clock (no HIL_VCLOCK_FD): its console is the run's stdout; it runs until
    // stopped
    let text = first_line(&run);
    assert!(
        text.contains("constructed 1 counted 7 heap none mark given"),
        "the request's environment: {text}"
    );
    let cwd = std::fs::read_link(format!("/proc/{}/cwd", run.pid)).unwrap();
    assert_eq!(cwd, tmp.canonicalize().unwrap(), "the request's directory");
    assert!(
        read_status(run.status.as_fd(), Duration::ZERO)
            .unwrap()
            .is_none(),
        "no status while it runs"
    );
    nix::sys::signal::kill(
        nix::unistd::Pid::from_raw(run.pid),
        nix::sys::signal::SIGSEGV,
    )
    .unwrap();
    let status = read_status(run.status.as_fd(), Duration::from_secs(10)).unwrap();
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(
        status.and_then(|s| s.signal()),
        Some(11),
        "the crash's signal"
    );

    // the server serves on: a second run, then one that exits by itself
    let second = fork(&mut server, &env, "/").unwrap();
    assert!(
        first_line(&second).contains("mark given"),
        "a fresh copy of the build"
    );
    nix::sys::signal::kill(
        nix::unistd::Pid::from_raw(second.pid),
        nix::sys::signal::SIGTERM,
    )
    .unwrap();
    let status = read_status(second.status.as_fd(), Duration::from_secs(10)).unwrap();
    assert_eq!(
        status.and_then(|s| s.code()),
        Some(0),
        "SIGTERM ends an app with 0"
    );

    // a request of MAX_REQUEST bytes is taken (one datagram), one byte more refused before it
    // is sent
    let cwd = "/";
    let fixed = 4 + 4 + cwd.len() + 4 + 4 + 4 + "BIG=".len();
    let fits = "x".repeat(idf_host::fork_server::MAX_REQUEST - fixed);
    let largest = fork(
        &mut server,
        &[(OsStr::new("BIG"), OsStr::new(fits.as_str()))],
        cwd,
    )
    .unwrap_or_else(|e| panic!("a request of MAX_REQUEST bytes: {e}"));
    nix::sys::signal::kill(
        nix::unistd::Pid::from_raw(largest.pid),
        nix::sys::signal::SIGKILL,
    )
    .unwrap();
    let one_more = format!("{fits}x");
    let too_large = [(OsStr::new("BIG"), OsStr::new(one_more.as_str()))];
    assert!(matches!(
        fork(&mut server, &too_large, cwd),
        Err(ForkError::Protocol(_))
    ));
    // and the server is still there for the next
    let third = fork(&mut server, &env, "/").unwrap();
    assert!(alive(third.pid));
    // closing the socket ends the server and its run
    drop(server);
    // (the run, its server's child, is gone; the server, this process's child, reaped)
    let gone = test_support::wait_until(Duration::from_secs(5), || {
        !alive(third.pid) && !std::path::Path::new(&format!("/proc/{server_pid}")).exists()
    });
    assert!(
        gone.is_ok(),
        "server {server_pid} and run {} gone",
        third.pid
    );
}

#[test]
fn a_start_up_that_prints_is_no_fork_server() {
    let exe = common::build("prints_at_start");
    match ForkServer::start(&exe) {
        Err(ForkError::PrintedAtStart(n)) => assert_eq!(n, "constructor says hello\n".len()),
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("a server whose start-up printed"),
    }
}

#[test]
fn a_server_of_another_version_or_that_closes_at_once_is_refused() {
    let dir = test_support::temp_dir("fork-server-");
    // the ready message, one datagram on descriptor 3: version 2
    let other = script(&dir, r"printf '\002\000\000\000' >&3; sleep 5");
    match ForkServer::start(&other) {
        Err(ForkError::Protocol(words)) => assert!(words.contains("version 2"), "{words}"),
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("a server of version 2"),
    }
    // a program that ends at once
    match ForkServer::start(std::path::Path::new("/bin/true")) {
        Err(ForkError::Closed) => {}
        other => panic!("{:?}", other.err()),
    }
}
