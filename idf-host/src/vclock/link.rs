//! The blocking end of the control channel: [`ControlLink`] sends the rig's messages and waits,
//! with a wall-clock limit, for the app's until it is idle — one [`Turn`] on the CPU; [`attach`]
//! gives a command the app's end.

use std::io::{self, Read, Write};
use std::os::fd::OwnedFd;
use std::os::unix::net::UnixStream;
use std::time::{Duration, Instant};

use super::codec::{AppMessage, FrameReader, ProtocolError, RigMessage};
use super::{CHILD_FD, CONTROL_FD_ENV, VERSION};

/// Why the app did not answer.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// The app closed the channel: it exited or crashed.
    #[error("the app closed its control channel")]
    Closed,
    /// The app said nothing for the wall-clock limit: a task that never blocks.
    #[error("the app did not become idle within {0:?} of wall time")]
    TimedOut(Duration),
    #[error(transparent)]
    Protocol(#[from] ProtocolError),
    #[error("control channel: {0}")]
    Io(#[from] io::Error),
}

/// The rig's end of an app's control channel.
pub struct ControlLink {
    stream: UnixStream,
    reader: FrameReader,
    out: Vec<u8>,
    /// The socket's read timeout as last set (`None`: none set yet).
    read_timeout: Option<Option<Duration>>,
}

impl ControlLink {
    /// A connected pair: the rig's end, and the app's (close-on-exec; give it to the app as
    /// [`CHILD_FD`] and set [`CONTROL_FD_ENV`], e.g. with [`attach`]).
    pub fn pair() -> io::Result<(ControlLink, OwnedFd)> {
        let (rig, app) = UnixStream::pair()?;
        Ok((
            ControlLink {
                stream: rig,
                reader: FrameReader::default(),
                out: Vec::new(),
                read_timeout: None,
            },
            app.into(),
        ))
    }

    /// Sends `messages` in one write.
    pub fn send(&mut self, messages: &[RigMessage]) -> Result<(), LinkError> {
        self.out.clear();
        for m in messages {
            m.encode(&mut self.out);
        }
        match self.stream.write_all(&self.out) {
            Ok(()) => Ok(()),
            Err(e) if e.kind() == io::ErrorKind::BrokenPipe => Err(LinkError::Closed),
            Err(e) => Err(LinkError::Io(e)),
        }
    }

    /// The next message, waiting at most `limit` of wall time (`None`: no limit).
    pub fn recv(&mut self, limit: Option<Duration>) -> Result<AppMessage, LinkError> {
        let deadline = limit.map(|l| Instant::now() + l);
        let mut buf = [0u8; 64 * 1024];
        loop {
            if let Some((kind, payload)) = self.reader.next_frame()? {
                return Ok(AppMessage::decode(kind, &payload)?);
            }
            if let Some(d) = deadline {
                if d <= Instant::now() {
                    return Err(LinkError::TimedOut(limit.unwrap_or_default()));
                }
            }
            // each read waits at most the whole limit, so the timeout is set once, not before
            // every read (a message that comes in pieces may take up to twice the limit)
            if self.read_timeout != Some(limit) {
                self.stream.set_read_timeout(limit)?;
                self.read_timeout = Some(limit);
            }
            match self.stream.read(&mut buf) {
                Ok(0) => return Err(LinkError::Closed),
                Ok(n) => self.reader.push(&buf[..n]),
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                    ) =>
                {
                    return Err(LinkError::TimedOut(limit.unwrap_or_default()))
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) if e.kind() == io::ErrorKind::ConnectionReset => {
                    return Err(LinkError::Closed)
                }
                Err(e) => return Err(LinkError::Io(e)),
            }
        }
    }

    /// Waits at most `limit` of wall time for the app to close its channel (as it does when it
    /// exits), dropping what it still says; whether it closed.
    pub fn wait_closed(&mut self, limit: Duration) -> bool {
        let deadline = Instant::now() + limit;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.recv(Some(left)) {
                Err(LinkError::Closed) => return true,
                Ok(_) if !left.is_zero() => {}
                _ => return false,
            }
        }
    }

    /// Everything the app says until it is idle, exits, or keeps the CPU past `limit` (wall
    /// time; `None`: no limit).
    pub fn until_idle(&mut self, limit: Option<Duration>) -> Result<Turn, LinkError> {
        let mut said = Vec::new();
        loop {
            let end = match self.recv(limit) {
                Ok(AppMessage::Idle { next_timeout }) => TurnEnd::Idle { next_timeout },
                Ok(AppMessage::Hello { version }) if version != VERSION => {
                    return Err(ProtocolError(format!(
                        "the app speaks version {version}, the rig {VERSION}: rebuild it"
                    ))
                    .into())
                }
                Ok(AppMessage::Hello { .. }) => continue,
                Ok(other) => {
                    said.push(other);
                    continue;
                }
                Err(LinkError::Closed) => TurnEnd::Closed,
                Err(LinkError::TimedOut(limit)) => TurnEnd::TimedOut(limit),
                Err(e) => return Err(e),
            };
            return Ok(Turn { said, end });
        }
    }

    /// Delivers `events`, moves the clock to `now` and collects what the app says until it is
    /// idle again.
    pub fn resume(
        &mut self,
        now: Duration,
        mut events: Vec<RigMessage>,
        limit: Option<Duration>,
    ) -> Result<Turn, LinkError> {
        events.push(RigMessage::Resume { now });
        match self.send(&events) {
            Ok(()) => {}
            Err(LinkError::Closed) => {
                return Ok(Turn {
                    said: Vec::new(),
                    end: TurnEnd::Closed,
                })
            }
            Err(e) => return Err(e),
        }
        self.until_idle(limit)
    }
}

/// What the app did in one turn on the CPU.
#[derive(Debug)]
pub struct Turn {
    /// Its messages, in order.
    pub said: Vec<AppMessage>,
    pub end: TurnEnd,
}

/// How a turn ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TurnEnd {
    /// Every task is blocked; the earliest timeout (run time), if any.
    Idle { next_timeout: Option<Duration> },
    /// The app closed the channel: it exited or crashed.
    Closed,
    /// The app kept the CPU for this much wall time: a task that never blocks.
    TimedOut(Duration),
}

/// Makes `cmd` run its app on the virtual clock, with `app_end` as its control channel.
pub fn attach(cmd: &mut std::process::Command, app_end: OwnedFd) {
    cmd.env(CONTROL_FD_ENV, CHILD_FD.to_string());
    pass_fd(cmd, app_end, CHILD_FD);
}

/// Gives `cmd`'s process `fd` as its descriptor `number` (open across the exec).
pub(crate) fn pass_fd(cmd: &mut std::process::Command, fd: OwnedFd, number: i32) {
    use std::os::fd::AsRawFd;
    use std::os::unix::process::CommandExt;
    let raw = fd.as_raw_fd();
    // SAFETY: dup2 and fcntl are async-signal-safe; `fd` outlives the spawn (moved in).
    unsafe {
        cmd.pre_exec(move || {
            let _keep = &fd;
            if raw == number {
                let flags = libc::fcntl(raw, libc::F_GETFD);
                if flags == -1 || libc::fcntl(raw, libc::F_SETFD, flags & !libc::FD_CLOEXEC) == -1 {
                    return Err(io::Error::last_os_error());
                }
            } else if libc::dup2(raw, number) == -1 {
                return Err(io::Error::last_os_error());
            }
            Ok(())
        });
    }
}
