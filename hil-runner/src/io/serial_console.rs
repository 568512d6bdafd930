//! The bench ESP32's USB console (`bench.console`, e.g. `/dev/ttyUSB1`), read on a thread
//! through `serialport` by the one bounded line reader ([`crate::io::line_reader`]), each
//! line with the wall time since the run's start: cut and kept within the same limits as a
//! process's output ([`crate::model::console`]).

use std::io::ErrorKind;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crate::io::line_reader::{ByteSource, LineClock, LineReader, Read};
use crate::model::console::{ConsoleLine, ConsoleLog};

/// How long one read of the port waits for bytes.
const PORT_POLL: Duration = Duration::from_millis(50);

/// The bench ESP32's USB console, read on a thread.
pub struct SerialConsole {
    console: Arc<Mutex<ConsoleLog>>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
    path: String,
}

impl SerialConsole {
    /// Opens `path` at `baud` 8N1 and starts reading it.
    pub fn open(path: &str, baud: u32, start: Instant) -> std::io::Result<SerialConsole> {
        let port = serialport::new(path, baud)
            .timeout(PORT_POLL)
            .open()
            .map_err(|e| std::io::Error::other(format!("console {path}: {e}")))?;
        let console = Arc::new(Mutex::new(ConsoleLog::default()));
        let stop = Arc::new(AtomicBool::new(false));
        let reader = LineReader::new(console.clone(), stop.clone(), LineClock::Wall(start));
        let thread = std::thread::Builder::new()
            .name("bench-console".into())
            .spawn(move || reader.run(Port(port)))?;
        Ok(SerialConsole {
            console,
            stop,
            thread: Some(thread),
            path: path.to_string(),
        })
    }

    /// The lines read so far.
    pub fn lines(&self) -> Vec<ConsoleLine> {
        self.console
            .lock()
            .map(|c| c.lines().to_vec())
            .unwrap_or_default()
    }

    /// Stops the reader and gives the lines it read.
    pub fn finish(mut self) -> Vec<ConsoleLine> {
        self.stop_reader();
        let lines = self.lines();
        tracing::debug!("bench console {}: {} lines", self.path, lines.len());
        lines
    }

    fn stop_reader(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for SerialConsole {
    fn drop(&mut self) {
        self.stop_reader();
    }
}

/// The console's serial port: a read waits at most [`PORT_POLL`].
struct Port(Box<dyn serialport::SerialPort>);

impl ByteSource for Port {
    fn wait(&mut self) -> Read {
        Read::Ready(0)
    }

    fn read(&mut self, buf: &mut [u8]) -> Read {
        match std::io::Read::read(&mut self.0, buf) {
            Ok(0) => Read::Again,
            Ok(n) => Read::Ready(n),
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::TimedOut | ErrorKind::WouldBlock | ErrorKind::Interrupted
                ) =>
            {
                Read::Again
            }
            Err(e) => {
                tracing::warn!("bench console: {e}; no more console lines");
                Read::Closed
            }
        }
    }
}
