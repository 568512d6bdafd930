//! The firmware under test as a child process, supervised like a service
//! manager would: started in its own process group and its own cgroup
//! ([`crate::io::cgroup`]: the kernel tracks every descendant, whatever it does to its
//! session or environment), its direct process killed with the runner (`PR_SET_PDEATHSIG`);
//! where cgroups are not writable, the runner is a child subreaper and tags the firmware's
//! environment instead, so that descendants that `setsid` away or outlive their parent are
//! still caught while they keep the tag. When the run ends every descendant is stopped
//! (SIGTERM, then SIGKILL after [`STOP_GRACE`]) and reaped. Output is read by bounded readers that never
//! hold `stop()` up: lines are cut at [`MAX_LINE_BYTES`], the console log
//! (`firmware.log`) keeps the first [`CONSOLE_LOG_BYTES`] and says how much
//! more there was, whatever the firmware prints. Every kept line carries the run time it was
//! read at ([`LineClock`]), for console expectations ([`crate::model::console`]).

use std::ffi::OsStr;
use std::os::fd::{AsFd, AsRawFd, OwnedFd};
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use nix::sys::signal::{kill, killpg, Signal};
use nix::unistd::Pid;

use crate::error::RunError;
use crate::io::cgroup::{self, FirmwareCgroup};
use crate::io::fork_server::{self, ForkedChild};
use crate::io::line_reader::{ByteSource, LineReader, Read};
use crate::io::tagged::{proc_stat, set_subreaper, tagged_descendants, TAG_ENV};
use crate::model::console::{ConsoleLine, ConsoleLog};
use crate::model::failure::{FailureKind, FirmwareFailure};

pub use crate::io::line_reader::LineClock;
pub use crate::model::console::{CONSOLE_LOG_BYTES, MAX_LINE_BYTES};
/// Time the firmware's processes get between SIGTERM and SIGKILL.
pub const STOP_GRACE: Duration = Duration::from_millis(500);
/// How often a pipe's reader looks whether it is to stop.
const READER_POLL: Duration = Duration::from_millis(50);
/// Longest wall time [`FirmwareProcess::settle_output`] waits for the readers to take what
/// the firmware wrote.
pub const SETTLE_LIMIT: Duration = Duration::from_millis(50);

/// The descriptor number a control channel gets in the child.
pub const CONTROL_FD: i32 = idf_host::vclock::CHILD_FD;

/// A running firmware for [`kill_all_now`]: its process group, its tag, its cgroup.
type Running = (i32, String, Option<std::path::PathBuf>);

/// The firmware processes running now, for [`kill_all_now`].
static RUNNING: Mutex<Vec<Running>> = Mutex::new(Vec::new());

/// Kills every firmware process the runner has started and not yet
/// stopped, with SIGKILL and without waiting: the forced exit of a second
/// Ctrl-C. Descendants that left the group are found by their cgroup, or their tag.
pub fn kill_all_now() {
    let running = RUNNING.lock().map(|r| r.clone()).unwrap_or_default();
    let me = std::process::id() as i32;
    for (group, tag, cgroup) in running {
        let _ = killpg(Pid::from_raw(group), Signal::SIGKILL);
        match cgroup {
            Some(dir) => cgroup::kill_now(&dir),
            None => {
                for pid in tagged_descendants(me, &tag) {
                    let _ = kill(Pid::from_raw(pid), Signal::SIGKILL);
                }
            }
        }
    }
}

/// The firmware under test as a child process, with its last output lines.
pub struct FirmwareProcess {
    child: ChildProcess,
    tag: String,
    /// Its cgroup, where the machine allows one; else descendants are found by their tag.
    cgroup: Option<FirmwareCgroup>,
    console: Arc<Mutex<ConsoleLog>>,
    /// Bytes the firmware printed in all (kept or not).
    printed: Arc<AtomicU64>,
    stop_readers: Arc<AtomicBool>,
    readers: Vec<std::thread::JoinHandle<()>>,
    /// Each reader's pipe (raw, for FIONREAD), whether it is between a read and the lines'
    /// push, and whether it still runs.
    pipes: Vec<(i32, Arc<AtomicBool>, Arc<AtomicBool>)>,
    /// Descendants seen so far (pids), to reap those that end as our children.
    seen: Vec<i32>,
    ended: Option<std::process::ExitStatus>,
}

impl FirmwareProcess {
    /// Starts `command` (a shell command line) in its own process group,
    /// killed if the runner dies, with `env` added to its environment and,
    /// when given, `control` as its descriptor [`CONTROL_FD`].
    pub fn spawn(
        command: &str,
        env: &[(String, String)],
        control: Option<OwnedFd>,
    ) -> Result<FirmwareProcess, RunError> {
        FirmwareProcess::spawn_timed(command, env, control, LineClock::Wall(Instant::now()))
    }

    /// [`spawn`](Self::spawn), its console lines timed by `clock`.
    pub fn spawn_timed(
        command: &str,
        env: &[(String, String)],
        control: Option<OwnedFd>,
        clock: LineClock,
    ) -> Result<FirmwareProcess, RunError> {
        FirmwareProcess::spawn_scheduled(command, env, control, clock, None)
    }

    /// [`spawn_timed`](Self::spawn_timed), the process asked to run under `SCHED_FIFO` at
    /// `realtime_priority` when given (whether it does, [`crate::io::scheduling::is_realtime`]
    /// says).
    pub fn spawn_scheduled(
        command: &str,
        env: &[(String, String)],
        control: Option<OwnedFd>,
        clock: LineClock,
        realtime_priority: Option<u8>,
    ) -> Result<FirmwareProcess, RunError> {
        FirmwareProcess::launch(
            Launch::Shell(command),
            env,
            control,
            clock,
            realtime_priority,
        )
    }

    /// [`spawn_timed`](Self::spawn_timed) for a program run as the process itself, with no
    /// shell in between (one exec fewer per run; its pid is the program's).
    pub fn spawn_program(
        program: &Path,
        env: &[(String, String)],
        control: Option<OwnedFd>,
        clock: LineClock,
    ) -> Result<FirmwareProcess, RunError> {
        FirmwareProcess::launch(Launch::Program(program), env, control, clock, None)
    }

    /// [`spawn_program`](Self::spawn_program) for a host-built ESP-IDF app, forked from its
    /// fork server ([`crate::io::fork_server`]) where it has one.
    pub fn fork_program(
        program: &Path,
        env: &[(String, String)],
        control: Option<OwnedFd>,
        clock: LineClock,
    ) -> Result<FirmwareProcess, RunError> {
        FirmwareProcess::launch(Launch::Forked(program), env, control, clock, None)
    }

    fn launch(
        launch: Launch<'_>,
        env: &[(String, String)],
        control: Option<OwnedFd>,
        clock: LineClock,
        realtime_priority: Option<u8>,
    ) -> Result<FirmwareProcess, RunError> {
        let command = launch.to_string();
        let mut cgroup = FirmwareCgroup::create();
        if cgroup.is_none() {
            set_subreaper();
        }
        static NEXT: AtomicU64 = AtomicU64::new(0);
        let tag = format!(
            "{}-{}",
            std::process::id(),
            NEXT.fetch_add(1, Ordering::Relaxed)
        );
        let forked = match (&launch, &control) {
            (Launch::Forked(program), Some(control)) => {
                let env: Vec<(&OsStr, &OsStr)> = env
                    .iter()
                    .map(|(k, v)| (OsStr::new(k), OsStr::new(v)))
                    .chain([(OsStr::new(TAG_ENV), OsStr::new(&tag))])
                    .collect();
                let procs = cgroup.as_ref().map(|c| c.procs());
                fork_server::fork_run(program, &env, control.as_fd(), procs.as_deref())
            }
            _ => None,
        };
        let (child, pipes) = match forked {
            Some(run) => {
                let run = run.map_err(|e| RunError::Setup(format!("starting `{command}`: {e}")))?;
                if let Some(e) = run.cgroup_error {
                    // a cgroup the child could not enter: without it, as where there are none
                    tracing::warn!("a cgroup for `{command}`: {e}; tracking its processes by tag");
                    if let Some(c) = cgroup.take() {
                        c.remove(Duration::ZERO, || {});
                    }
                    set_subreaper();
                }
                (
                    ChildProcess::Forked(run.child),
                    [Some(run.stdout), Some(run.stderr)],
                )
            }
            None => {
                let control_raw = control.as_ref().map(|fd| fd.as_raw_fd());
                let start = |cgroup: Option<&FirmwareCgroup>| {
                    start(&launch, env, &tag, control_raw, cgroup, realtime_priority)
                };
                let started = match start(cgroup.as_ref()) {
                    // a cgroup the child could not enter: without it, as where there are none
                    Err(e) if cgroup.is_some() => {
                        tracing::warn!(
                            "a cgroup for `{command}`: {e}; tracking its processes by tag"
                        );
                        if let Some(c) = cgroup.take() {
                            c.remove(Duration::ZERO, || {});
                        }
                        set_subreaper();
                        start(None)
                    }
                    other => other,
                };
                let mut child =
                    started.map_err(|e| RunError::Setup(format!("starting `{command}`: {e}")))?;
                let pipes = [
                    child.stdout.take().map(OwnedFd::from),
                    child.stderr.take().map(OwnedFd::from),
                ];
                (ChildProcess::Spawned(child), pipes)
            }
        };
        drop(control);
        if let Ok(mut running) = RUNNING.lock() {
            running.push((
                child.id() as i32,
                tag.clone(),
                cgroup.as_ref().map(|c| c.dir().to_path_buf()),
            ));
        }
        let console = Arc::new(Mutex::new(ConsoleLog::default()));
        let printed = Arc::new(AtomicU64::new(0));
        let stop_readers = Arc::new(AtomicBool::new(false));
        let mut readers = Vec::new();
        let mut watched = Vec::new();
        for pipe in pipes.into_iter().flatten() {
            let reader = LineReader {
                printed: printed.clone(),
                ..LineReader::new(console.clone(), stop_readers.clone(), clock.clone())
            };
            watched.push((
                pipe.as_raw_fd(),
                reader.busy.clone(),
                reader.running.clone(),
            ));
            readers.push(std::thread::spawn(move || reader.run(Pipe(pipe))));
        }
        Ok(FirmwareProcess {
            child,
            tag,
            cgroup,
            console,
            printed,
            stop_readers,
            readers,
            pipes: watched,
            seen: Vec::new(),
            ended: None,
        })
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// The exit status if the process has ended.
    pub fn exited(&mut self) -> Option<std::process::ExitStatus> {
        if self.ended.is_none() {
            self.ended = self.child.wait_timeout(Duration::ZERO);
        }
        self.ended
    }

    /// Waits up to `limit` for the process to end by itself.
    pub fn wait_exit(&mut self, limit: std::time::Duration) -> Option<std::process::ExitStatus> {
        if let ChildProcess::Forked(_) = self.child {
            // its status pipe says when
            if self.ended.is_none() {
                self.ended = self.child.wait_timeout(limit);
            }
            return self.ended;
        }
        let deadline = std::time::Instant::now() + limit;
        // a process on its way out ends within microseconds: look again soon, then every 2 ms
        let mut pause = Duration::from_micros(50);
        loop {
            if let Some(status) = self.exited() {
                return Some(status);
            }
            if std::time::Instant::now() >= deadline {
                return None;
            }
            std::thread::sleep(pause);
            pause = (pause * 2).min(Duration::from_millis(2));
        }
    }

    /// How it ended, in words ("firmware killed by signal 11 (SIGSEGV, …)").
    pub fn describe_exit(&self, status: std::process::ExitStatus) -> String {
        format!("firmware {}", describe_shell_exit(status))
    }

    /// How it ended, as a failure: crashed when a signal ended it (or its shell said so with
    /// 128 + N), exited when it returned a status.
    pub fn exit_failure(&self, status: std::process::ExitStatus) -> FirmwareFailure {
        FirmwareFailure::new(exit_kind(status), self.describe_exit(status))
    }

    /// Stops the process and every descendant (its process group, and any
    /// that left it with `setsid`): SIGTERM, then SIGKILL after
    /// [`STOP_GRACE`]; reaps them and stops the output readers. Returns how
    /// the firmware had ended on its own, if it had.
    pub fn stop(&mut self) -> Option<std::process::ExitStatus> {
        let ended = self.exited();
        let group = Pid::from_raw(self.child.id() as i32);
        let mut stragglers = self.descendants();
        let alive = ended.is_none() || !stragglers.is_empty();
        if alive {
            let _ = killpg(group, Signal::SIGTERM);
            for &pid in &stragglers {
                let _ = kill(Pid::from_raw(pid), Signal::SIGTERM);
            }
            let deadline = Instant::now() + STOP_GRACE;
            loop {
                self.exited();
                self.reap();
                stragglers = self.descendants();
                if (self.ended.is_some() && stragglers.is_empty()) || Instant::now() >= deadline {
                    break;
                }
                std::thread::sleep(Duration::from_millis(10));
            }
            let _ = killpg(group, Signal::SIGKILL);
            if let Some(cgroup) = &self.cgroup {
                cgroup.kill_all();
            }
            // Until none is left: a dying process may still have started one.
            for _ in 0..50 {
                stragglers = self.descendants();
                if stragglers.is_empty() {
                    break;
                }
                for &pid in &stragglers {
                    let _ = kill(Pid::from_raw(pid), Signal::SIGKILL);
                }
                self.reap();
                std::thread::sleep(Duration::from_millis(5));
            }
        }
        if self.ended.is_none() {
            self.ended = self.child.wait();
        }
        self.reap();
        if let Some(cgroup) = self.cgroup.take() {
            // what the firmware started while it was being stopped, too
            cgroup.kill_all();
            let left = cgroup.remove(STOP_GRACE, || self.reap());
            if left > 0 {
                tracing::warn!(
                    "{left} of the firmware's processes would not die ({})",
                    cgroup.dir().display()
                );
            }
        }
        let group = self.child.id() as i32;
        if let Ok(mut running) = RUNNING.lock() {
            running.retain(|(g, _, _)| *g != group);
        }
        // what it wrote before it ended is read before the readers stop (a firmware that
        // prints and exits at once keeps its last words)
        self.settle_output();
        self.stop_readers.store(true, Ordering::Relaxed);
        for r in self.readers.drain(..) {
            let _ = r.join();
        }
        ended
    }

    /// The last lines it printed, as a block to append to a failure.
    pub fn last_output(&self) -> String {
        let lines = self
            .console
            .lock()
            .map(|c| c.last_lines())
            .unwrap_or_default();
        if lines.is_empty() {
            return "; it printed nothing".into();
        }
        format!("; its last output:\n  {}", lines.join("\n  "))
    }

    /// The output lines, the first [`CONSOLE_LOG_BYTES`] of them, then a line saying how much
    /// more there was.
    pub fn console_log(&self) -> String {
        self.console.lock().map(|c| c.text()).unwrap_or_default()
    }

    /// The kept console lines with the run time each was read at.
    pub fn console_lines(&self) -> Vec<ConsoleLine> {
        self.console
            .lock()
            .map(|c| c.lines().to_vec())
            .unwrap_or_default()
    }

    /// Waits (at most [`SETTLE_LIMIT`]) until the readers have taken every byte the firmware
    /// has written so far and pushed its lines: on the virtual clock, before time moves on,
    /// so that a line is timed by the turn that printed it. Returns whether they had.
    pub fn settle_output(&self) -> bool {
        let deadline = Instant::now() + SETTLE_LIMIT;
        loop {
            let settled = self.pipes.iter().all(|(fd, busy, running)| {
                if !running.load(Ordering::SeqCst) {
                    return true;
                }
                // Unread bytes first, then whether a read is being handled: a reader marks
                // itself busy before it reads, so "none unread and not busy" means taken.
                let mut unread: libc::c_int = 0;
                // SAFETY: FIONREAD writes one int; the fd stays open while its reader runs.
                let r = unsafe { libc::ioctl(*fd, libc::FIONREAD, &mut unread) };
                r == 0 && unread == 0 && !busy.load(Ordering::SeqCst)
            });
            if settled {
                return true;
            }
            if Instant::now() >= deadline {
                return false;
            }
            std::thread::yield_now();
        }
    }

    /// Bytes the firmware printed in all, kept or not.
    pub fn printed_bytes(&self) -> u64 {
        self.printed.load(Ordering::Relaxed)
    }

    /// Live descendants: the processes in its cgroup, or where it has none, those carrying
    /// this run's tag whose parent chain leads to the runner (with the runner a subreaper,
    /// orphans stay in that chain). Zombies are left to [`reap`](Self::reap).
    fn descendants(&mut self) -> Vec<i32> {
        let me = std::process::id() as i32;
        let main = self.child.id() as i32;
        let mut found = match &self.cgroup {
            Some(cgroup) => cgroup.pids(),
            None => tagged_descendants(me, &self.tag),
        };
        if self.ended.is_some() {
            found.retain(|&p| p != main);
        }
        for &pid in &found {
            if !self.seen.contains(&pid) && self.seen.len() < 4096 {
                self.seen.push(pid);
            }
        }
        found
    }

    /// Reaps the descendants seen that ended as the runner's children (not
    /// the main child: [`ChildProcess`] reaps it).
    fn reap(&mut self) {
        let main = self.child.id() as i32;
        let me = std::process::id() as i32;
        self.seen.retain(|&pid| {
            if pid == main {
                return false;
            }
            match proc_stat(pid) {
                Some((_, ppid)) if ppid == me => {
                    use nix::sys::wait::{waitpid, WaitPidFlag, WaitStatus};
                    !matches!(
                        waitpid(Pid::from_raw(pid), Some(WaitPidFlag::WNOHANG)),
                        Ok(WaitStatus::Exited(..)) | Ok(WaitStatus::Signaled(..)) | Err(_)
                    )
                }
                Some(_) => true,
                None => false,
            }
        });
    }
}

impl Drop for FirmwareProcess {
    fn drop(&mut self) {
        if !self.readers.is_empty() || self.ended.is_none() {
            self.stop();
        }
    }
}

/// What a firmware process runs.
enum Launch<'a> {
    /// `sh -c COMMAND`.
    Shell(&'a str),
    /// The program itself.
    Program(&'a Path),
    /// A host-built app, forked from its fork server where it has one, else as `Program`.
    Forked(&'a Path),
}

impl std::fmt::Display for Launch<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Launch::Shell(command) => f.write_str(command),
            Launch::Program(program) | Launch::Forked(program) => {
                write!(f, "{}", program.display())
            }
        }
    }
}

/// The firmware's process: started by the runner, or forked by its app's fork server.
enum ChildProcess {
    Spawned(Child),
    Forked(ForkedChild),
}

impl ChildProcess {
    fn id(&self) -> u32 {
        match self {
            ChildProcess::Spawned(child) => child.id(),
            ChildProcess::Forked(child) => child.id(),
        }
    }

    /// Its exit status, waiting at most `limit` (a started child: only whether it has ended).
    fn wait_timeout(&mut self, limit: Duration) -> Option<std::process::ExitStatus> {
        match self {
            ChildProcess::Spawned(child) => child.try_wait().ok().flatten(),
            ChildProcess::Forked(child) => child.wait_timeout(limit).ok().flatten(),
        }
    }

    /// Its exit status once it has ended (`None`: it cannot be known).
    fn wait(&mut self) -> Option<std::process::ExitStatus> {
        match self {
            ChildProcess::Spawned(child) => child.wait().ok(),
            // killed by then: its server reaps it at once
            ChildProcess::Forked(child) => child.wait_timeout(STOP_GRACE).ok().flatten(),
        }
    }
}

/// Starts `launch` in its own process group, in `cgroup` when given (the child
/// moves itself in before exec, so all it starts is inside), killed when the runner dies.
fn start(
    launch: &Launch<'_>,
    env: &[(String, String)],
    tag: &str,
    control_raw: Option<i32>,
    cgroup: Option<&FirmwareCgroup>,
    realtime_priority: Option<u8>,
) -> std::io::Result<Child> {
    // `sh -c CMD`, as documented: assignments, `cd … &&`, `;` lists work as in a terminal
    // and the status is CMD's (a command killed by a signal comes back as the shell's
    // status 128 + N, said as the signal: `describe_exit`); a program that is to be the
    // process itself (an ESP-IDF app: its pid) runs with no shell
    let mut cmd = match launch {
        Launch::Shell(command) => {
            let mut cmd = Command::new("/bin/sh");
            cmd.arg("-c").arg(command);
            cmd
        }
        Launch::Program(program) | Launch::Forked(program) => Command::new(program),
    };
    cmd.envs(env.iter().map(|(k, v)| (k, v)))
        .env(TAG_ENV, tag)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .process_group(0);
    let procs = cgroup.map(|c| c.procs());
    let runner = std::process::id() as libc::pid_t;
    // SAFETY: only async-signal-safe calls (open, write, close, prctl, getppid, dup2,
    // fcntl, sched_setscheduler) between fork and exec, on memory allocated before the fork. The firmware dies
    // with the runner (a killed or crashed runner leaves no orphan driving a pty nobody
    // reads); a runner that died before the death signal was set is seen by the parent pid.
    unsafe {
        cmd.pre_exec(move || {
            if let Some(procs) = &procs {
                cgroup::enter(procs)?;
            }
            if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) == -1 {
                return Err(std::io::Error::last_os_error());
            }
            if libc::getppid() != runner {
                libc::_exit(137);
            }
            if let Some(priority) = realtime_priority {
                crate::io::scheduling::set_process_in_child(priority);
            }
            // dup2 clears close-on-exec on the copy; the original closes at exec.
            if let Some(fd) = control_raw {
                if fd != CONTROL_FD && libc::dup2(fd, CONTROL_FD) == -1 {
                    return Err(std::io::Error::last_os_error());
                }
                if fd == CONTROL_FD {
                    let flags = libc::fcntl(fd, libc::F_GETFD);
                    libc::fcntl(fd, libc::F_SETFD, flags & !libc::FD_CLOEXEC);
                }
            }
            Ok(())
        });
    }
    cmd.spawn()
}

/// One output pipe of the child, read by a [`LineReader`]: a wait never blocks longer than
/// [`READER_POLL`], so a descendant holding the pipe cannot hold the reader.
struct Pipe(OwnedFd);

impl ByteSource for Pipe {
    fn wait(&mut self) -> Read {
        let mut pfd = libc::pollfd {
            fd: self.0.as_raw_fd(),
            events: libc::POLLIN,
            revents: 0,
        };
        // SAFETY: one valid pollfd for the duration of the call.
        let ready = unsafe { libc::poll(&mut pfd, 1, READER_POLL.as_millis() as i32) };
        if ready == 0 || (ready < 0 && interrupted()) {
            Read::Again
        } else if ready < 0 {
            Read::Closed
        } else {
            Read::Ready(0)
        }
    }

    fn read(&mut self, buf: &mut [u8]) -> Read {
        // SAFETY: reads into a buffer we own, at most its length.
        let n = unsafe { libc::read(self.0.as_raw_fd(), buf.as_mut_ptr().cast(), buf.len()) };
        match n {
            n if n > 0 => Read::Ready(n as usize),
            n if n < 0 && interrupted() => Read::Again,
            _ => Read::Closed,
        }
    }
}

/// How a `sh -c CMD` process ended, in words: the shell reports a command killed by signal N
/// as its own status 128 + N, which is said as the signal (with the status beside it).
fn describe_shell_exit(status: std::process::ExitStatus) -> String {
    match status.code() {
        Some(code @ 129..=192) => match idf_host::signal_name(code - 128) {
            Some((name, meaning)) => format!(
                "killed by signal {} ({name}, {meaning}; its shell's status {code})",
                code - 128
            ),
            None => idf_host::describe_exit(status),
        },
        _ => idf_host::describe_exit(status),
    }
}

/// The kind of an end: a signal (or a shell's 128 + N for one) is a crash, a status an exit.
fn exit_kind(status: std::process::ExitStatus) -> FailureKind {
    match status.code() {
        Some(129..=192) | None => FailureKind::Crashed,
        Some(_) => FailureKind::Exited,
    }
}

/// Whether the last system call was interrupted by a signal.
fn interrupted() -> bool {
    std::io::Error::last_os_error().kind() == std::io::ErrorKind::Interrupted
}

#[cfg(test)]
mod tests {
    use std::os::unix::process::ExitStatusExt;
    use std::process::ExitStatus;

    use super::{describe_shell_exit, exit_kind};
    use crate::model::failure::FailureKind;

    #[test]
    fn a_signal_or_its_shell_status_is_a_crash_a_status_an_exit() {
        let kind = |raw| exit_kind(ExitStatus::from_raw(raw));
        assert_eq!(kind(11), FailureKind::Crashed, "SIGSEGV");
        assert_eq!(kind(139 << 8), FailureKind::Crashed, "the shell's 128 + 11");
        assert_eq!(kind(129 << 8), FailureKind::Crashed, "the shell's 128 + 1");
        assert_eq!(kind(192 << 8), FailureKind::Crashed, "the shell's 128 + 64");
        for code in [0, 1, 128, 193, 255] {
            assert_eq!(kind(code << 8), FailureKind::Exited, "status {code}");
        }
    }

    #[test]
    fn a_shell_status_above_128_is_said_as_its_signal() {
        let segv = describe_shell_exit(ExitStatus::from_raw(139 << 8));
        assert!(
            segv.contains("signal 11 (SIGSEGV") && segv.contains("status 139"),
            "{segv}"
        );
        assert_eq!(
            describe_shell_exit(ExitStatus::from_raw(7 << 8)),
            "exited with status 7"
        );
        assert_eq!(
            describe_shell_exit(ExitStatus::from_raw(128 << 8)),
            "exited with status 128"
        );
        assert!(describe_shell_exit(ExitStatus::from_raw(6)).contains("SIGABRT"));
    }
}
