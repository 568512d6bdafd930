//! The pty adapter: a pseudo-terminal pair in raw mode; the firmware (a host build) opens the
//! slave path as its UART. The adapter keeps the slave open itself, so the firmware may open
//! and close it as it likes, and removes its optional symlink when it ends.

use std::fs::File;
use std::io::{self, Read, Write};
use std::os::fd::{AsFd, AsRawFd, OwnedFd};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use nix::fcntl::{fcntl, FcntlArg, FdFlag, OFlag};
use nix::sys::termios::{cfmakeraw, tcgetattr, tcsetattr, SetArg};

use super::{spawn, wait_readable, Input, Link, Running, SharedFake3pi};

/// An open pty pair, not yet running.
#[derive(Debug)]
pub struct Pty {
    master: File,
    /// Held open so the pty lives while the firmware opens and closes it.
    _slave: OwnedFd,
    slave_path: PathBuf,
    link: Option<PathBuf>,
}

fn nix_err(what: &str) -> impl FnOnce(nix::Error) -> io::Error + '_ {
    move |e| io::Error::new(io::Error::from(e).kind(), format!("{what}: {e}"))
}

impl Pty {
    /// Opens a pty pair in raw mode; with `link`, also makes a symlink there to the slave
    /// (an existing symlink is replaced; any other file there is an error).
    pub fn open(link: Option<&Path>) -> io::Result<Pty> {
        let pair = nix::pty::openpty(None, None).map_err(nix_err("openpty"))?;
        let mut termios = tcgetattr(pair.slave.as_fd()).map_err(nix_err("tcgetattr on the pty"))?;
        cfmakeraw(&mut termios);
        tcsetattr(pair.slave.as_fd(), SetArg::TCSANOW, &termios)
            .map_err(nix_err("tcsetattr on the pty"))?;
        let flags = fcntl(pair.master.as_raw_fd(), FcntlArg::F_GETFL).map_err(nix_err("fcntl"))?;
        fcntl(
            pair.master.as_raw_fd(),
            FcntlArg::F_SETFL(OFlag::from_bits_truncate(flags) | OFlag::O_NONBLOCK),
        )
        .map_err(nix_err("fcntl O_NONBLOCK"))?;
        // openpty(3) leaves both ends inheritable: a firmware child process must not
        // hold the master (or our slave) open after the rig closes them.
        for fd in [pair.master.as_raw_fd(), pair.slave.as_raw_fd()] {
            fcntl(fd, FcntlArg::F_SETFD(FdFlag::FD_CLOEXEC))
                .map_err(nix_err("fcntl FD_CLOEXEC"))?;
        }
        let slave_path = nix::unistd::ttyname(pair.slave.as_fd()).map_err(nix_err("ttyname"))?;
        if let Some(link) = link {
            make_link(&slave_path, link)?;
        }
        Ok(Pty {
            master: File::from(pair.master),
            _slave: pair.slave,
            slave_path,
            link: link.map(Path::to_path_buf),
        })
    }

    /// The slave device, e.g. `/dev/pts/7`.
    pub fn slave_path(&self) -> &Path {
        &self.slave_path
    }

    /// Where the firmware should open its UART: the symlink if one was asked for, else the slave.
    pub fn path(&self) -> &Path {
        self.link.as_deref().unwrap_or(&self.slave_path)
    }

    /// Runs the adapter on its own thread.
    pub fn spawn(self, core: SharedFake3pi, start: Instant) -> io::Result<Running> {
        let location = self.path().display().to_string();
        spawn("pty", location, self, core, start)
    }
}

fn make_link(slave: &Path, link: &Path) -> io::Result<()> {
    match std::fs::symlink_metadata(link) {
        Ok(meta) if meta.file_type().is_symlink() => std::fs::remove_file(link)?,
        Ok(_) => {
            return Err(io::Error::new(
                io::ErrorKind::AlreadyExists,
                format!("--link {}: exists and is not a symlink", link.display()),
            ))
        }
        Err(_) => {}
    }
    std::os::unix::fs::symlink(slave, link).map_err(|e| {
        io::Error::new(
            e.kind(),
            format!("symlink {} -> {}: {e}", link.display(), slave.display()),
        )
    })
}

impl Drop for Pty {
    fn drop(&mut self) {
        if let Some(link) = &self.link {
            let _ = std::fs::remove_file(link);
        }
    }
}

impl Link for Pty {
    fn read_wait(&mut self, buf: &mut [u8], wait: Duration) -> io::Result<Input> {
        let ready = wait_readable(self.master.as_fd(), wait)
            .map_err(|e| io::Error::new(e.kind(), format!("poll on the pty: {e}")))?;
        if !ready {
            return Ok(Input::Nothing);
        }
        match self.master.read(buf) {
            Ok(n) => Ok(Input::Bytes(n)),
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::Interrupted
                ) =>
            {
                Ok(Input::Nothing)
            }
            Err(e) => Err(e),
        }
    }

    fn write(&mut self, bytes: &[u8]) -> io::Result<usize> {
        let mut written = 0;
        while written < bytes.len() {
            match self.master.write(&bytes[written..]) {
                Ok(0) => break,
                Ok(n) => written += n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                // The slave's input buffer is full: nobody reads; the rest is lost.
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => break,
                Err(e) => return Err(e),
            }
        }
        Ok(bytes.len() - written)
    }
}
