//! Runs of a host-built ESP-IDF app forked from its fork server ([`idf_host::fork_server`])
//! instead of started afresh: one server per executable, shared by every run of it in this
//! process — the runs of a seed sweep or of several scenarios, `compare`'s, `search`'s plans on
//! any thread, a fleet's robots — so a run costs a fork, not an exec, a dynamic link and a
//! runtime start. Each forked run's child is the process a fresh start would have made (its
//! process group, cgroup, CPUs, directory and environment the run's), and its wait status comes
//! back through a status pipe of its own ([`ForkedChild`]).
//!
//! A server is started on the first run of its executable and kept until the executable
//! changes (another build at the same path) or the server dies; an app whose server cannot be
//! used — its start-up prints (output every run would then have to show), it does not become
//! ready — runs as fresh processes from then on, as it does with `HIL_FORK_SERVER=off`
//! ([`FORK_SERVER_ENV`]). A server ends when the runner closes its socket, whatever ends the
//! runner, and takes any child still running with it.

use std::ffi::{CStr, OsStr, OsString};
use std::os::fd::{AsFd, BorrowedFd, OwnedFd};
use std::os::unix::ffi::OsStrExt;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};
use std::process::ExitStatus;
use std::sync::Mutex;
use std::time::Duration;

use idf_host::fork_server::{self, ForkRequest, ForkServer, Reply, RunFds};

/// Environment variable that turns the fork servers off (`off` or `0`: every run a fresh
/// process).
pub const FORK_SERVER_ENV: &str = "HIL_FORK_SERVER";

/// An executable as built: a rebuild at the same path is another one.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Build {
    path: PathBuf,
    dev: u64,
    ino: u64,
    mtime_ns: i128,
    len: u64,
}

impl Build {
    fn of(exe: &Path) -> Option<Build> {
        let meta = std::fs::metadata(exe).ok()?;
        Some(Build {
            path: exe.to_path_buf(),
            dev: meta.dev(),
            ino: meta.ino(),
            mtime_ns: i128::from(meta.mtime()) * 1_000_000_000 + i128::from(meta.mtime_nsec()),
            len: meta.len(),
        })
    }
}

/// A running server and the CPU mask it was last given.
struct Server {
    server: ForkServer,
    cpus: Vec<u8>,
}

/// The servers of this process: per build, a running server or none (not usable).
static SERVERS: Mutex<Vec<(Build, Option<Server>)>> = Mutex::new(Vec::new());

/// A run forked from its app's server: the child and the read ends of its console.
pub struct ForkedRun {
    pub child: ForkedChild,
    pub stdout: OwnedFd,
    pub stderr: OwnedFd,
    /// Why the child is not in the run's cgroup, when it was to enter one.
    pub cgroup_error: Option<std::io::Error>,
}

/// A forked run's process, as [`std::process::Child`] is a started one's: its pid and its
/// wait status, read from the status pipe its server writes when it reaps it.
pub struct ForkedChild {
    pid: u32,
    status: OwnedFd,
    ended: Option<ExitStatus>,
}

impl ForkedChild {
    pub fn id(&self) -> u32 {
        self.pid
    }

    /// The exit status within `limit` (zero: only if it has ended), `Ok(None)` if it has not.
    pub fn wait_timeout(&mut self, limit: Duration) -> std::io::Result<Option<ExitStatus>> {
        if self.ended.is_none() {
            self.ended = fork_server::read_status(self.status.as_fd(), limit)?;
        }
        Ok(self.ended)
    }
}

/// Whether runs may be forked (not turned off by [`FORK_SERVER_ENV`]).
fn enabled() -> bool {
    !matches!(
        std::env::var(FORK_SERVER_ENV).as_deref(),
        Ok("off" | "0" | "no" | "false")
    )
}

/// Forks a run of `exe` from its server, starting the server on its first run: `None` when the
/// app has no usable server (the caller starts the run afresh). `env` is added to the runner's
/// environment, `control` becomes the child's descriptor 3, `cgroup_procs` is entered first.
pub fn fork_run(
    exe: &Path,
    env: &[(&OsStr, &OsStr)],
    control: BorrowedFd<'_>,
    cgroup_procs: Option<&CStr>,
) -> Option<std::io::Result<ForkedRun>> {
    if !enabled() {
        return None;
    }
    let build = Build::of(exe)?;
    let mut servers = SERVERS.lock().ok()?;
    // another build at the same path replaces its server
    servers.retain(|(b, _)| b.path != build.path || *b == build);
    let at = match servers.iter().position(|(b, _)| *b == build) {
        Some(at) => at,
        None => {
            let server = match ForkServer::start(exe) {
                Ok(server) => {
                    tracing::info!(
                        "{}: runs forked from its fork server (pid {})",
                        exe.display(),
                        server.pid()
                    );
                    Some(Server {
                        server,
                        cpus: Vec::new(),
                    })
                }
                Err(e) => {
                    tracing::info!(
                        "{}: no fork server ({e}); each run starts the app afresh",
                        exe.display()
                    );
                    None
                }
            };
            servers.push((build, server));
            servers.len() - 1
        }
    };
    let server = servers[at].1.as_mut()?;
    // the server forks on the run's CPU: woken where its run's loop waits for it, and the child
    // starts there (a server left on another CPU, busy with other work, answers a time slice late)
    let cpus = own_cpus();
    if server.cpus != cpus && set_cpus(server.server.pid(), &cpus) {
        server.cpus = cpus.clone();
    }
    let result = fork(&mut server.server, env, control, &cpus, cgroup_procs);
    if let Err(e) = &result {
        // a server that failed a request is not trusted with the next: a new one then
        tracing::info!("{}: fork server: {e}; starting it again", exe.display());
        servers.remove(at);
        return None;
    }
    Some(result.map_err(|e| std::io::Error::other(e.to_string())))
}

fn fork(
    server: &mut ForkServer,
    env: &[(&OsStr, &OsStr)],
    control: BorrowedFd<'_>,
    cpus: &[u8],
    cgroup_procs: Option<&CStr>,
) -> Result<ForkedRun, fork_server::ForkError> {
    let (stdout, stdout_w) = pipe()?;
    let (stderr, stderr_w) = pipe()?;
    let (status, status_w) = pipe()?;
    let inherited: Vec<(OsString, OsString)> = std::env::vars_os()
        .filter(|(k, _)| !env.iter().any(|(key, _)| *key == k.as_os_str()))
        .collect();
    let whole: Vec<(&OsStr, &OsStr)> = inherited
        .iter()
        .map(|(k, v)| (k.as_os_str(), v.as_os_str()))
        .chain(env.iter().copied())
        .collect();
    let cwd = std::env::current_dir().unwrap_or_default();
    let request = ForkRequest {
        cpus,
        cwd: cwd.as_os_str(),
        cgroup_procs: cgroup_procs.map(|p| OsStr::from_bytes(p.to_bytes())),
        env: &whole,
    };
    let fds = RunFds {
        control,
        stdout: stdout_w.as_fd(),
        stderr: stderr_w.as_fd(),
        status: status_w.as_fd(),
    };
    match server.fork(&request, fds)? {
        Reply::Forked { pid, cgroup_errno } => Ok(ForkedRun {
            child: ForkedChild {
                pid: pid as u32,
                status,
                ended: None,
            },
            stdout,
            stderr,
            cgroup_error: cgroup_errno.map(std::io::Error::from_raw_os_error),
        }),
        Reply::Refused { errno, words } => Err(fork_server::ForkError::Refused { errno, words }),
    }
}

/// A close-on-exec pipe: (read end, write end).
fn pipe() -> std::io::Result<(OwnedFd, OwnedFd)> {
    nix::unistd::pipe2(nix::fcntl::OFlag::O_CLOEXEC).map_err(std::io::Error::from)
}

/// The calling thread's CPU mask, as the child of a fresh start inherits it (a pinned loop's:
/// [`crate::io::affinity`]); empty where it cannot be read.
fn own_cpus() -> Vec<u8> {
    // SAFETY: cpu_set_t is plain data; the call writes at most its size.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    let size = std::mem::size_of::<libc::cpu_set_t>();
    if unsafe { libc::sched_getaffinity(0, size, &mut set) } != 0 {
        return Vec::new();
    }
    // SAFETY: the set's bytes, read while it lives.
    unsafe { std::slice::from_raw_parts((&set as *const libc::cpu_set_t).cast::<u8>(), size) }
        .to_vec()
}

/// Gives process `pid` the CPU mask `cpus` (a `cpu_set_t`'s bytes); whether it took it.
fn set_cpus(pid: u32, cpus: &[u8]) -> bool {
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    let size = std::mem::size_of::<libc::cpu_set_t>();
    if cpus.len() != size {
        return false;
    }
    // SAFETY: `set` is plain data of exactly `size` bytes, and so is `cpus`.
    unsafe {
        std::ptr::copy_nonoverlapping(
            cpus.as_ptr(),
            (&mut set as *mut libc::cpu_set_t).cast(),
            size,
        );
        libc::sched_setaffinity(pid as libc::pid_t, size, &set) == 0
    }
}
