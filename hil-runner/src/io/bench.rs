//! Bench set-up: `hil-runner bench check` walks through what a `--firmware bench` run needs,
//! one step at a time, and says what to do about each step that fails — the serial device
//! wired to the ESP32's UART2 (there, and writable: the `dialout` group), the ESP32's USB
//! console when `bench.console` is set, the lab addresses the rig binds (assigned to an
//! interface of this PC: the `ip addr add …` line), their ports (free), and, when asked, the
//! ESP32 itself (a CBOR wheel command on the serial line within a few seconds).
//!
//! The same hints end the setup errors of a bench run ([`next_step_for_device`],
//! [`next_step_for_bind`]). Checking an address only binds a socket to it: no packet is sent.
//! Linux only (`ip`, `ss`, the `dialout` group, `/dev/ttyUSB*`).

use std::io;
use std::net::{IpAddr, SocketAddr, TcpListener, UdpSocket};
use std::os::unix::fs::{FileTypeExt, MetadataExt};
use std::time::{Duration, Instant};

use robot_wire::{Decoded, WheelCommandDecoder};

use crate::model::scenario::BenchSection;

/// One step of the check.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// What was checked: `serial device /dev/ttyUSB0`.
    pub what: String,
    pub ok: bool,
    /// What was found.
    pub found: String,
    /// What to do next, when it failed.
    pub next: Option<String>,
}

impl Step {
    fn pass(what: impl Into<String>, found: impl Into<String>) -> Step {
        Step {
            what: what.into(),
            ok: true,
            found: found.into(),
            next: None,
        }
    }

    fn fail(what: impl Into<String>, found: impl Into<String>, next: impl Into<String>) -> Step {
        Step {
            what: what.into(),
            ok: false,
            found: found.into(),
            next: Some(next.into()),
        }
    }

    /// `  ok    what: found` or `  FAIL  what: found` and the `next:` line.
    pub fn lines(&self) -> String {
        let mut s = format!(
            "  {}  {}: {}",
            if self.ok { "ok  " } else { "FAIL" },
            self.what,
            self.found
        );
        if let Some(next) = &self.next {
            s.push_str(&format!("\n        next: {next}"));
        }
        s
    }
}

/// Checks the bench set-up `bench` describes. `answer_wait`: also wait this long for a wheel
/// command from the ESP32 on the serial line (none: that step is left out).
pub fn check(bench: &BenchSection, baud: u32, answer_wait: Option<Duration>) -> Vec<Step> {
    let mut steps = Vec::new();
    let serial_ok = device_steps(&mut steps, "serial device", "bench.serial", &bench.serial);
    if let Some(console) = &bench.console {
        device_steps(&mut steps, "console", "bench.console", console);
    }
    address_steps(
        &mut steps,
        "bench.robotat_bind",
        &bench.robotat_bind,
        Proto::Tcp,
    );
    address_steps(
        &mut steps,
        "bench.telemetry_bind",
        &bench.telemetry_bind,
        Proto::Udp,
    );
    match bench.waypoints.parse::<SocketAddr>() {
        Ok(_) => {}
        Err(e) => steps.push(Step::fail(
            "bench.waypoints",
            format!("`{}`: {e}", bench.waypoints),
            "set it to the ESP32's address and waypoint port, e.g. --set bench.waypoints=192.168.50.100:5005",
        )),
    }
    if let (Some(wait), true) = (answer_wait, serial_ok) {
        steps.push(esp32_answers(&bench.serial, baud, wait));
    }
    steps
}

/// The device steps: it exists, is a character device, is writable, opens. Returns whether
/// it opened.
fn device_steps(steps: &mut Vec<Step>, what: &str, key: &str, path: &str) -> bool {
    let what = format!("{what} {path}");
    let meta = match std::fs::metadata(path) {
        Ok(m) => m,
        Err(e) => {
            steps.push(Step::fail(
                &what,
                e.to_string(),
                device_hint(key, path, e.kind(), None),
            ));
            return false;
        }
    };
    if !meta.file_type().is_char_device() {
        steps.push(Step::fail(
            &what,
            "not a character device",
            format!("{key} must name the USB–UART adapter's tty (`ls /dev/ttyUSB* /dev/ttyACM*`)"),
        ));
        return false;
    }
    if let Err(e) = nix::unistd::access(path, nix::unistd::AccessFlags::W_OK) {
        let e = io::Error::from(e);
        steps.push(Step::fail(
            &what,
            format!("exists, not writable by this user ({e})"),
            device_hint(key, path, e.kind(), Some(meta.gid())),
        ));
        return false;
    }
    match serialport::new(path, 115_200)
        .timeout(Duration::from_millis(10))
        .open()
    {
        Ok(_) => {
            steps.push(Step::pass(&what, "exists, writable, opens"));
            true
        }
        Err(e) => {
            let e = io::Error::from(e);
            steps.push(Step::fail(
                &what,
                format!("does not open: {e}"),
                device_hint(key, path, e.kind(), Some(meta.gid())),
            ));
            false
        }
    }
}

/// What to do about a serial device that did not open (`kind`), `gid` its group.
fn device_hint(key: &str, path: &str, kind: io::ErrorKind, gid: Option<u32>) -> String {
    match kind {
        io::ErrorKind::NotFound => format!(
            "plug the USB–UART adapter in and find its name with `ls /dev/ttyUSB* /dev/ttyACM*` \
             (or `dmesg | tail`), then pass it: --set {key}=/dev/ttyUSB0"
        ),
        io::ErrorKind::PermissionDenied => {
            let group = gid.and_then(group_name).unwrap_or_else(|| "dialout".into());
            format!(
                "join the group that owns {path}: `sudo usermod -aG {group} $USER`, then log out \
                 and in again (or run `newgrp {group}`)"
            )
        }
        _ => format!(
            "close whatever holds {path} (a serial monitor, `idf.py monitor`, ModemManager: \
             `fuser -v {path}` shows it) and try again"
        ),
    }
}

/// The name of group `gid`, from /etc/group.
fn group_name(gid: u32) -> Option<String> {
    let groups = std::fs::read_to_string("/etc/group").ok()?;
    groups.lines().find_map(|line| {
        let mut f = line.split(':');
        let name = f.next()?;
        let id = f.nth(1)?.parse::<u32>().ok()?;
        (id == gid).then(|| name.to_string())
    })
}

/// `"; next: …"` to end a bench run's error about the serial device or console at `path`.
pub fn next_step_for_device(key: &str, path: &str, e: &io::Error) -> String {
    let gid = std::fs::metadata(path).ok().map(|m| m.gid());
    let kind = match e.kind() {
        // serialport reports a missing device as "Unknown" with ENOENT inside
        io::ErrorKind::Other if !std::path::Path::new(path).exists() => io::ErrorKind::NotFound,
        k => k,
    };
    format!(
        "; next: {} (`hil-runner bench check` checks the whole set-up)",
        device_hint(key, path, kind, gid)
    )
}

#[derive(Clone, Copy, PartialEq)]
enum Proto {
    Tcp,
    Udp,
}

/// The address steps: the host is assigned to an interface, the port is free.
fn address_steps(steps: &mut Vec<Step>, key: &str, value: &str, proto: Proto) {
    let addr: SocketAddr = match value.parse() {
        Ok(a) => a,
        Err(e) => {
            steps.push(Step::fail(
                key,
                format!("`{value}`: {e}"),
                format!("set it to HOST:PORT, e.g. --set {key}=192.168.50.200:1883"),
            ));
            return;
        }
    };
    let host = SocketAddr::new(addr.ip(), 0);
    if let Err(e) = UdpSocket::bind(host) {
        steps.push(Step::fail(
            format!("{key} address {}", addr.ip()),
            format!("not assigned to any interface of this PC ({e})"),
            address_hint(addr.ip()),
        ));
        return;
    }
    steps.push(Step::pass(
        format!("{key} address {}", addr.ip()),
        "assigned to an interface",
    ));
    let bound = match proto {
        Proto::Tcp => TcpListener::bind(addr).map(drop),
        Proto::Udp => UdpSocket::bind(addr).map(drop),
    };
    let what = format!(
        "{key} port {}/{}",
        addr.port(),
        if proto == Proto::Tcp { "tcp" } else { "udp" }
    );
    match bound {
        Ok(()) => steps.push(Step::pass(what, "free")),
        Err(e) => steps.push(Step::fail(
            what,
            e.to_string(),
            port_hint(addr, proto, e.kind()),
        )),
    }
}

/// The `ip addr add` line for a lab address.
fn address_hint(ip: IpAddr) -> String {
    format!(
        "give this PC the address on the interface of the bench network: \
         `sudo ip addr add {ip}/24 dev IFACE` (`ip -br link` lists the interfaces; \
         hil-runner/README.md, bench section)"
    )
}

fn port_hint(addr: SocketAddr, proto: Proto, kind: io::ErrorKind) -> String {
    let ss = if proto == Proto::Tcp {
        "-ltnp"
    } else {
        "-lunp"
    };
    match kind {
        io::ErrorKind::AddrInUse => format!(
            "something listens there already (another hil-runner, the lab's own server?): \
             `ss {ss} 'sport = :{}'` shows it; stop it or pick another port",
            addr.port()
        ),
        io::ErrorKind::PermissionDenied => format!(
            "ports below 1024 need privileges: pick a port ≥ 1024 (the firmware must use the \
             same) or grant it: `sudo setcap cap_net_bind_service=+ep $(which hil-runner)` ({})",
            addr
        ),
        _ => format!("check {addr} with `ss {ss}`"),
    }
}

/// `"; next: …"` to end a bench run's error binding `addr` (`key`).
pub fn next_step_for_bind(key: &str, addr: &str, e: &io::Error, tcp: bool) -> String {
    let proto = if tcp { Proto::Tcp } else { Proto::Udp };
    let hint = match (addr.parse::<SocketAddr>(), e.kind()) {
        (Ok(a), io::ErrorKind::AddrNotAvailable) => address_hint(a.ip()),
        (Ok(a), kind) => port_hint(a, proto, kind),
        (Err(_), _) => format!("set {key} to HOST:PORT"),
    };
    format!("; next: {hint} (`hil-runner bench check` checks the whole set-up)")
}

/// Waits up to `wait` for one well-formed CBOR wheel command on the serial line.
fn esp32_answers(path: &str, baud: u32, wait: Duration) -> Step {
    let what = format!("ESP32 on {path}");
    let mut port = match serialport::new(path, baud)
        .timeout(Duration::from_millis(50))
        .open()
    {
        Ok(p) => p,
        Err(e) => return Step::fail(what, e.to_string(), "see the serial device step"),
    };
    let mut decoder = WheelCommandDecoder::new(10_000.0, Duration::from_millis(50));
    let start = Instant::now();
    let mut buf = [0u8; 256];
    let mut garbage = 0usize;
    let mut bytes = 0usize;
    while start.elapsed() < wait {
        let n = match io::Read::read(&mut port, &mut buf) {
            Ok(n) => n,
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
                ) =>
            {
                continue
            }
            Err(e) => {
                return Step::fail(
                    what,
                    format!("read failed: {e}"),
                    "see the serial device step",
                )
            }
        };
        bytes += n;
        let mut command = None;
        decoder.feed(start.elapsed(), &buf[..n], |d| match d {
            Decoded::Command(c) => command = command.or(Some(c)),
            Decoded::Garbage { bytes, .. } => garbage += bytes,
            Decoded::Rejected(_) => {}
        });
        if let Some(c) = command {
            return Step::pass(
                what,
                format!(
                    "wheel command after {:.1} s: left {:.1} rpm, right {:.1} rpm",
                    start.elapsed().as_secs_f64(),
                    c.left_rpm,
                    c.right_rpm
                ),
            );
        }
    }
    let found = match (bytes, garbage) {
        (0, _) => format!("nothing on the line for {:.0} s", wait.as_secs_f64()),
        (b, g) => format!(
            "{b} bytes in {:.0} s, no wheel command ({g} undecodable)",
            wait.as_secs_f64()
        ),
    };
    let next = if bytes == 0 {
        "check the wiring (ESP32 TX GPIO17 → adapter RX, GND–GND), that the ESP32 is flashed \
         and powered, and that it got onto the Wi-Fi and reached the Robotat server: the field \
         firmware stops when that connect fails, so run the check again during \
         `hil-runner run … --firmware bench` or with the fake Robotat up"
    } else {
        "bytes arrive but none is a wheel command: check the baud rate (115200 8N1 on both \
         ends) and that the UART is UART2 (GPIO17/16), not the console"
    };
    Step::fail(what, found, next)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_device_without_permission_names_the_group() {
        let hint = device_hint(
            "bench.serial",
            "/dev/ttyUSB0",
            io::ErrorKind::PermissionDenied,
            None,
        );
        assert!(hint.contains("sudo usermod -aG dialout $USER"), "{hint}");
        let hint = device_hint(
            "bench.serial",
            "/dev/ttyUSB0",
            io::ErrorKind::NotFound,
            None,
        );
        assert!(hint.contains("--set bench.serial="), "{hint}");
    }

    #[test]
    fn bind_errors_say_what_to_run() {
        let e = io::Error::from(io::ErrorKind::AddrNotAvailable);
        let next = next_step_for_bind("bench.robotat_bind", "192.168.50.200:1883", &e, true);
        assert!(
            next.contains("sudo ip addr add 192.168.50.200/24 dev IFACE"),
            "{next}"
        );
        let e = io::Error::from(io::ErrorKind::AddrInUse);
        let next = next_step_for_bind("bench.telemetry_bind", "192.168.50.116:8888", &e, false);
        assert!(next.contains("ss -lunp 'sport = :8888'"), "{next}");
    }
}
