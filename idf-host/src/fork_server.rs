//! The rig's end of an app's fork server (`csrc/fork_server.c`): a host-built app started with
//! [`SERVER_FD_ENV`] boots once — dynamic linking, the C library, its constructors, the
//! runtime's registrations — and forks a child per run where a run would go on into `app_main`.
//! Each run's child gets the run's descriptors (control channel, stdout, stderr, a status pipe)
//! and settings ([`ForkRequest`]: CPUs, working directory, cgroup, the whole environment) and
//! is from then on exactly the process a fresh start would have made; its wait status comes back
//! through the status pipe ([`read_status`]). So a run costs a fork, not an exec, a dynamic link
//! and a runtime start.
//!
//! The messages' bytes ([`encode_request`], [`decode_reply`]) are sans-IO; [`ForkServer`] is the
//! blocking client over the server's `SOCK_SEQPACKET` socket.

use std::ffi::OsStr;
use std::io::{self, IoSlice, IoSliceMut, Read};
use std::os::fd::{AsRawFd, BorrowedFd, OwnedFd, RawFd};
use std::os::unix::ffi::OsStrExt;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::Duration;

use nix::sys::socket::{
    recvmsg, sendmsg, socketpair, AddressFamily, ControlMessage, MsgFlags, SockFlag, SockType,
};

/// Environment variable naming the server's socket; when set, the app serves forks instead of
/// running.
pub const SERVER_FD_ENV: &str = "HIL_FORK_SERVER_FD";
/// The descriptor number the socket is given in the server.
pub const SERVER_FD: RawFd = 3;
/// Protocol version the server says when it is ready.
pub const VERSION: u32 = 1;
/// Longest request sent: one datagram, so within a socket's default send buffer (Linux's
/// `wmem_default`, 208 KiB; the server reads up to 1 MiB).
pub const MAX_REQUEST: usize = 128 << 10;
/// Wall time a server gets to boot and say it is ready.
const READY_LIMIT: Duration = Duration::from_secs(5);
/// Wall time a server gets to stop its children and exit once its socket is closed.
const STOP_LIMIT: Duration = Duration::from_secs(2);

/// One run's settings.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ForkRequest<'a> {
    /// The run's CPU mask (a `cpu_set_t`'s bytes); empty: the server's.
    pub cpus: &'a [u8],
    /// The run's working directory.
    pub cwd: &'a OsStr,
    /// The `cgroup.procs` file of the run's cgroup, entered before the child runs the app.
    pub cgroup_procs: Option<&'a OsStr>,
    /// The run's whole environment.
    pub env: &'a [(&'a OsStr, &'a OsStr)],
}

/// A run's descriptors as its child gets them: control channel (descriptor 3), stdout, stderr,
/// and the write end of the pipe its wait status comes back through.
pub struct RunFds<'a> {
    pub control: BorrowedFd<'a>,
    pub stdout: BorrowedFd<'a>,
    pub stderr: BorrowedFd<'a>,
    pub status: BorrowedFd<'a>,
}

/// What the server said to a request.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Reply {
    /// A child runs: its pid; `cgroup_errno` when it could not be moved into the run's cgroup.
    Forked { pid: i32, cgroup_errno: Option<i32> },
    /// No child: the errno and the server's words.
    Refused { errno: i32, words: String },
}

/// Why a server could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ForkError {
    #[error("the fork server closed its socket")]
    Closed,
    #[error("the fork server's start-up printed {0} bytes (output every run would have to show)")]
    PrintedAtStart(usize),
    #[error("the fork server did not say it was ready within {0:?}")]
    NotReady(Duration),
    #[error("the fork server refused: {words} (errno {errno})")]
    Refused { errno: i32, words: String },
    #[error("the fork server's reply: {0}")]
    Protocol(String),
    #[error("fork server: {0}")]
    Io(#[from] io::Error),
}

/// A request's bytes: each field a `u32` length and its bytes, the environment a count and its
/// `KEY=VALUE` entries (`csrc/fork_server.c` reads them).
pub fn encode_request(request: &ForkRequest<'_>) -> Vec<u8> {
    fn field(out: &mut Vec<u8>, bytes: &[u8]) {
        out.extend_from_slice(&(bytes.len() as u32).to_le_bytes());
        out.extend_from_slice(bytes);
    }
    let mut out = Vec::new();
    field(&mut out, request.cpus);
    field(&mut out, request.cwd.as_bytes());
    field(
        &mut out,
        request
            .cgroup_procs
            .map(OsStr::as_bytes)
            .unwrap_or_default(),
    );
    out.extend_from_slice(&(request.env.len() as u32).to_le_bytes());
    let mut entry = Vec::new();
    for (key, value) in request.env {
        entry.clear();
        entry.extend_from_slice(key.as_bytes());
        entry.push(b'=');
        entry.extend_from_slice(value.as_bytes());
        field(&mut out, &entry);
    }
    out
}

/// A reply's bytes: `i32` pid (or `-errno`), `i32` errno of entering the cgroup, words.
pub fn decode_reply(bytes: &[u8]) -> Result<Reply, ForkError> {
    let word = |at: usize| {
        bytes
            .get(at..at + 4)
            .map(|b| i32::from_le_bytes(b.try_into().expect("four bytes")))
    };
    let (Some(pid), Some(cgroup_errno)) = (word(0), word(4)) else {
        return Err(ForkError::Protocol(format!(
            "{} bytes, shorter than a reply",
            bytes.len()
        )));
    };
    let words = String::from_utf8_lossy(&bytes[8..]).into_owned();
    Ok(match pid {
        pid if pid > 0 => Reply::Forked {
            pid,
            cgroup_errno: (cgroup_errno != 0).then_some(cgroup_errno),
        },
        errno => Reply::Refused {
            errno: -errno,
            words,
        },
    })
}

/// A wait status from a status pipe's four bytes.
pub fn decode_status(bytes: [u8; 4]) -> ExitStatus {
    ExitStatus::from_raw(i32::from_le_bytes(bytes))
}

/// A running fork server: the app's process, waiting for requests.
pub struct ForkServer {
    process: Child,
    /// The rig's end; closing it ends the server.
    socket: Option<OwnedFd>,
}

impl ForkServer {
    /// Starts `exe` as a fork server (in a process group of its own, stdin `/dev/null`) and
    /// waits until it is ready; refused when its start-up printed anything.
    pub fn start(exe: &Path) -> Result<ForkServer, ForkError> {
        let (rig, server) = socketpair(
            AddressFamily::Unix,
            SockType::SeqPacket,
            None,
            SockFlag::SOCK_CLOEXEC,
        )
        .map_err(io::Error::from)?;
        let mut cmd = Command::new(exe);
        cmd.env(SERVER_FD_ENV, SERVER_FD.to_string())
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .process_group(0);
        crate::vclock::link::pass_fd(&mut cmd, server, SERVER_FD);
        let process = cmd.spawn()?;
        // the command holds the server's end until it is dropped: without it, a server that
        // ends before it is ready is seen at once
        drop(cmd);
        let mut server = ForkServer {
            process,
            socket: Some(rig),
        };
        let mut ready = [0u8; 4];
        match server.receive(&mut ready, Some(READY_LIMIT))? {
            None => return Err(ForkError::NotReady(READY_LIMIT)),
            Some(4) if u32::from_le_bytes(ready) == VERSION => {}
            Some(0) => return Err(ForkError::Closed),
            Some(n) => {
                return Err(ForkError::Protocol(format!(
                    "a ready message of {n} bytes, version {}",
                    u32::from_le_bytes(ready)
                )))
            }
        }
        // the server flushed its stdio before it said so: what its start-up printed is there
        let printed: usize = [
            server.process.stdout.take().map(OwnedFd::from),
            server.process.stderr.take().map(OwnedFd::from),
        ]
        .iter()
        .flatten()
        .map(|fd| unread(fd.as_raw_fd()))
        .sum();
        if printed > 0 {
            return Err(ForkError::PrintedAtStart(printed));
        }
        Ok(server)
    }

    /// The server's pid.
    pub fn pid(&self) -> u32 {
        self.process.id()
    }

    /// Forks a run: its child's pid, or why not.
    pub fn fork(&mut self, request: &ForkRequest<'_>, fds: RunFds<'_>) -> Result<Reply, ForkError> {
        let bytes = encode_request(request);
        if bytes.len() > MAX_REQUEST {
            return Err(ForkError::Protocol(format!(
                "a request of {} bytes, more than the server takes",
                bytes.len()
            )));
        }
        let raw = [
            fds.control.as_raw_fd(),
            fds.stdout.as_raw_fd(),
            fds.stderr.as_raw_fd(),
            fds.status.as_raw_fd(),
        ];
        let control = [ControlMessage::ScmRights(&raw)];
        loop {
            match sendmsg::<()>(
                self.socket_fd()?,
                &[IoSlice::new(&bytes)],
                &control,
                MsgFlags::MSG_NOSIGNAL,
                None,
            ) {
                Ok(_) => break,
                Err(nix::errno::Errno::EINTR) => continue,
                Err(nix::errno::Errno::EPIPE | nix::errno::Errno::ECONNRESET) => {
                    return Err(ForkError::Closed)
                }
                Err(e) => return Err(ForkError::Io(e.into())),
            }
        }
        let mut reply = [0u8; 512];
        match self.receive(&mut reply, None)? {
            Some(0) | None => Err(ForkError::Closed),
            Some(n) => decode_reply(&reply[..n]),
        }
    }

    fn socket_fd(&self) -> Result<RawFd, ForkError> {
        self.socket
            .as_ref()
            .map(|s| s.as_raw_fd())
            .ok_or(ForkError::Closed)
    }

    /// One message into `buf`: its length (0: the server closed), or `None` when `limit`
    /// passed first.
    fn receive(&self, buf: &mut [u8], limit: Option<Duration>) -> Result<Option<usize>, ForkError> {
        let fd = self.socket_fd()?;
        if let Some(limit) = limit {
            if !readable(fd, limit)? {
                return Ok(None);
            }
        }
        loop {
            let mut iov = [IoSliceMut::new(buf)];
            match recvmsg::<()>(fd, &mut iov, None, MsgFlags::empty()) {
                Ok(msg) => return Ok(Some(msg.bytes)),
                Err(nix::errno::Errno::EINTR) => continue,
                Err(nix::errno::Errno::ECONNRESET) => return Ok(Some(0)),
                Err(e) => return Err(ForkError::Io(e.into())),
            }
        }
    }
}

impl Drop for ForkServer {
    /// Closing the socket ends the server (and any child of it still running); it is then reaped.
    fn drop(&mut self) {
        drop(self.socket.take());
        let deadline = std::time::Instant::now() + STOP_LIMIT;
        while matches!(self.process.try_wait(), Ok(None)) {
            if std::time::Instant::now() >= deadline {
                let _ = self.process.kill();
                let _ = self.process.wait();
                return;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}

/// Reads a run's wait status from its status pipe within `limit`: `Ok(None)` when it has not
/// ended yet, an error when the pipe closed without one (the server is gone).
pub fn read_status(pipe: BorrowedFd<'_>, limit: Duration) -> io::Result<Option<ExitStatus>> {
    if !readable(pipe.as_raw_fd(), limit)? {
        return Ok(None);
    }
    let mut word = [0u8; 4];
    let mut pipe = std::fs::File::from(pipe.try_clone_to_owned()?);
    match pipe.read_exact(&mut word) {
        Ok(()) => {}
        Err(e) if e.kind() == io::ErrorKind::UnexpectedEof => {
            return Err(io::Error::new(
                io::ErrorKind::UnexpectedEof,
                "the fork server closed the status pipe without a status",
            ))
        }
        Err(e) => return Err(e),
    }
    Ok(Some(decode_status(word)))
}

/// Whether `fd` becomes readable (or hung up) within `limit`.
fn readable(fd: RawFd, limit: Duration) -> io::Result<bool> {
    let deadline = std::time::Instant::now() + limit;
    loop {
        let left = deadline.saturating_duration_since(std::time::Instant::now());
        let mut pfd = libc::pollfd {
            fd,
            events: libc::POLLIN,
            revents: 0,
        };
        let ms = left.as_millis().min(i32::MAX as u128) as i32;
        // SAFETY: one valid pollfd for the duration of the call.
        match unsafe { libc::poll(&mut pfd, 1, ms) } {
            0 if left.is_zero() => return Ok(false),
            0 => {}
            n if n > 0 => return Ok(true),
            _ if io::Error::last_os_error().kind() == io::ErrorKind::Interrupted => {}
            _ => return Err(io::Error::last_os_error()),
        }
    }
}

/// Bytes waiting in a pipe.
fn unread(fd: RawFd) -> usize {
    let mut n: libc::c_int = 0;
    // SAFETY: FIONREAD writes one int.
    if unsafe { libc::ioctl(fd, libc::FIONREAD, &mut n) } == 0 {
        n.max(0) as usize
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use std::os::fd::AsFd;

    use super::*;

    fn u32_at(bytes: &[u8], at: usize) -> u32 {
        u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap())
    }

    #[test]
    fn a_request_is_its_fields_each_with_its_length_then_the_environment() {
        let env = [
            (OsStr::new("A"), OsStr::new("1")),
            (OsStr::new("PATH"), OsStr::new("/bin")),
        ];
        let request = ForkRequest {
            cpus: &[1, 0],
            cwd: OsStr::new("/w"),
            cgroup_procs: Some(OsStr::new("/cg/cgroup.procs")),
            env: &env,
        };
        let bytes = encode_request(&request);
        let mut at = 0;
        let field = |at: &mut usize| {
            let n = u32_at(&bytes, *at) as usize;
            let f = bytes[*at + 4..*at + 4 + n].to_vec();
            *at += 4 + n;
            f
        };
        assert_eq!(field(&mut at), [1, 0]);
        assert_eq!(field(&mut at), b"/w");
        assert_eq!(field(&mut at), b"/cg/cgroup.procs");
        assert_eq!(u32_at(&bytes, at), 2, "two entries");
        at += 4;
        assert_eq!(field(&mut at), b"A=1");
        assert_eq!(field(&mut at), b"PATH=/bin");
        assert_eq!(at, bytes.len(), "nothing after the environment");
    }

    #[test]
    fn no_cgroup_and_no_cpus_are_empty_fields() {
        let request = ForkRequest {
            cpus: &[],
            cwd: OsStr::new(""),
            cgroup_procs: None,
            env: &[],
        };
        assert_eq!(encode_request(&request), [0u8; 16]);
    }

    #[test]
    fn a_reply_is_a_child_or_a_refusal_in_words() {
        let reply = |pid: i32, cgroup: i32, words: &str| {
            let mut b = pid.to_le_bytes().to_vec();
            b.extend_from_slice(&cgroup.to_le_bytes());
            b.extend_from_slice(words.as_bytes());
            decode_reply(&b).unwrap()
        };
        assert_eq!(
            reply(4242, 0, ""),
            Reply::Forked {
                pid: 4242,
                cgroup_errno: None
            }
        );
        assert_eq!(
            reply(1, 13, "the run's cgroup could not be entered"),
            Reply::Forked {
                pid: 1,
                cgroup_errno: Some(13)
            }
        );
        assert_eq!(
            reply(-11, 0, "fork: Resource temporarily unavailable"),
            Reply::Refused {
                errno: 11,
                words: "fork: Resource temporarily unavailable".into()
            }
        );
        assert_eq!(
            reply(0, 0, "x"),
            Reply::Refused {
                errno: 0,
                words: "x".into()
            },
            "pid 0 is no child"
        );
        assert!(matches!(
            decode_reply(&[1, 0, 0, 0, 0, 0, 0]),
            Err(ForkError::Protocol(_))
        ));
    }

    #[test]
    fn a_status_is_the_wait_status_the_server_reaped() {
        let exited_3 = decode_status((3i32 << 8).to_le_bytes());
        assert_eq!(exited_3.code(), Some(3));
        let segv = decode_status(11i32.to_le_bytes());
        assert_eq!(segv.signal(), Some(11));
    }

    #[test]
    fn a_status_pipe_gives_the_status_or_says_it_closed_without_one() {
        use std::io::Write;
        let (r, w) = nix::unistd::pipe().unwrap();
        assert!(read_status(r.as_fd(), Duration::ZERO).unwrap().is_none());
        let mut w = std::fs::File::from(w);
        w.write_all(&(7i32 << 8).to_le_bytes()).unwrap();
        let status = read_status(r.as_fd(), Duration::from_secs(5)).unwrap();
        assert_eq!(status.and_then(|s| s.code()), Some(7));
        drop(w);
        let closed = read_status(r.as_fd(), Duration::from_secs(5)).unwrap_err();
        assert_eq!(closed.kind(), io::ErrorKind::UnexpectedEof);
    }
}
