//! What a firmware process is told about the rig: the addresses of its wires and the
//! scenario's settings, as `HIL_*` environment variables and as the placeholders of an
//! `exec:` command; for a host-built ESP-IDF app, the lab's addresses mapped onto the
//! rig's loopback ones; the scenario's `[firmware]` section as a TOML file.

use std::net::{Ipv4Addr, SocketAddr, TcpListener};

use crate::error::RunError;
use crate::model::setup::Setup;

/// Addresses and settings the firmware is handed.
pub struct Wiring {
    pub robotat: SocketAddr,
    pub serial: String,
    pub waypoints: SocketAddr,
    pub telemetry: SocketAddr,
    /// The robot's own address on loopback ([`loopback_of`] its lab address), the source of
    /// its packets; `None` for a lone robot, which sends from wherever it likes.
    pub address: Option<Ipv4Addr>,
    pub settings: Settings,
}

/// A lab address on loopback: `a.b.c.d` → `127.b.c.d` (192.168.50.101 → 127.168.50.101).
/// Linux routes all of 127.0.0.0/8 to the loopback interface, so each robot can send from
/// an address of its own without configuring anything.
pub fn loopback_of(lab: Ipv4Addr) -> Ipv4Addr {
    let [_, b, c, d] = lab.octets();
    Ipv4Addr::new(127, b, c, d)
}

/// The scenario's values a firmware process is told (placeholders and
/// `HIL_*` variables): `speed`, the agent, its marker offset, the
/// controller and the `[firmware]` section written as a TOML file.
pub struct Settings {
    pub speed: f64,
    pub agent: u32,
    pub marker_offset_rad: f64,
    pub controller: String,
    pub firmware_config: String,
}

impl Settings {
    /// The scenario's values, the `[firmware]` section written at `firmware_config`.
    pub fn of(setup: &Setup, firmware_config: &FirmwareConfigFile) -> Settings {
        Settings {
            speed: setup.speed,
            agent: setup.agent,
            marker_offset_rad: setup.firmware.marker_offset_rad,
            controller: match setup.firmware.controller {
                robotat_firmware::ControllerKind::Pid => "pid".into(),
                robotat_firmware::ControllerKind::Lookahead => "lookahead".into(),
            },
            firmware_config: firmware_config.path.display().to_string(),
        }
    }
}

impl Wiring {
    /// The address the firmware sends from: its own, else 127.0.0.1.
    pub fn source(&self) -> Ipv4Addr {
        self.address.unwrap_or(Ipv4Addr::LOCALHOST)
    }

    /// The addresses and settings as `HIL_*` environment variables.
    pub fn env(&self) -> Vec<(String, String)> {
        let s = &self.settings;
        vec![
            ("HIL_ROBOTAT".into(), self.robotat.to_string()),
            ("HIL_SERIAL".into(), self.serial.clone()),
            ("HIL_WAYPOINTS".into(), self.waypoints.to_string()),
            ("HIL_TELEMETRY".into(), self.telemetry.to_string()),
            ("HIL_ADDRESS".into(), self.source().to_string()),
            ("HIL_SPEED".into(), s.speed.to_string()),
            ("HIL_AGENT".into(), s.agent.to_string()),
            ("HIL_MARKER_OFFSET".into(), s.marker_offset_rad.to_string()),
            ("HIL_CONTROLLER".into(), s.controller.clone()),
            ("HIL_FIRMWARE_CONFIG".into(), s.firmware_config.clone()),
        ]
    }
}

/// The scenario's `[firmware]` section (with `v_max` = `speed`) as a TOML
/// file that `robotat-firmware --config FILE` reads, in `$TMPDIR/hil-runner-PID-N/`; removed
/// when dropped, by [`remove_config_files_now`] on a forced exit, and — for a runner that was
/// SIGKILLed — by the next run's sweep of directories whose runner is gone.
pub struct FirmwareConfigFile {
    dir: std::path::PathBuf,
    pub path: std::path::PathBuf,
}

/// The config directories this runner has written and not yet removed.
static CONFIG_DIRS: std::sync::Mutex<Vec<std::path::PathBuf>> = std::sync::Mutex::new(Vec::new());

/// The prefix of a config directory's name.
const CONFIG_DIR_PREFIX: &str = "hil-runner-";

impl FirmwareConfigFile {
    pub fn write(setup: &Setup) -> Result<FirmwareConfigFile, RunError> {
        static RUNS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        sweep_config_dirs(&std::env::temp_dir());
        let n = RUNS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir =
            std::env::temp_dir().join(format!("{CONFIG_DIR_PREFIX}{}-{n}", std::process::id()));
        let text = toml::to_string(&setup.firmware)
            .map_err(|e| RunError::Setup(format!("writing the firmware config: {e}")))?;
        let path = dir.join("firmware.toml");
        if let Ok(mut dirs) = CONFIG_DIRS.lock() {
            dirs.push(dir.clone());
        }
        std::fs::create_dir_all(&dir)
            .and_then(|()| std::fs::write(&path, text))
            .map_err(|e| RunError::Setup(format!("{}: {e}", path.display())))?;
        Ok(FirmwareConfigFile { dir, path })
    }
}

impl Drop for FirmwareConfigFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
        if let Ok(mut dirs) = CONFIG_DIRS.lock() {
            dirs.retain(|d| d != &self.dir);
        }
    }
}

/// Removes every config directory this runner has written: the forced exit of a second
/// signal, which skips the drops.
pub fn remove_config_files_now() {
    let dirs = CONFIG_DIRS.lock().map(|d| d.clone()).unwrap_or_default();
    for dir in dirs {
        let _ = std::fs::remove_dir_all(dir);
    }
}

/// Removes the config directories under `tmp` left by runners that no longer run (killed
/// with SIGKILL): `hil-runner-PID-N/` holding only `firmware.toml`, whose PID is gone.
pub fn sweep_config_dirs(tmp: &std::path::Path) {
    let Ok(entries) = std::fs::read_dir(tmp) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(pid) = name
            .strip_prefix(CONFIG_DIR_PREFIX)
            .and_then(|rest| rest.split_once('-'))
            .and_then(|(pid, n)| n.parse::<u64>().ok().and(pid.parse::<u32>().ok()))
        else {
            continue;
        };
        let dir = entry.path();
        let only_config = std::fs::read_dir(&dir)
            .is_ok_and(|files| files.flatten().all(|f| f.file_name() == "firmware.toml"));
        let gone = !std::path::Path::new(&format!("/proc/{pid}")).exists();
        if gone && only_config {
            let _ = std::fs::remove_dir_all(&dir);
        }
    }
}

/// CMD with `{robotat}`, `{serial}`, `{waypoints}`, `{telemetry}`,
/// `{speed}`, `{agent}`, `{marker_offset}`, `{controller}` and
/// `{firmware_config}` filled in.
pub fn substitute(cmd: &str, w: &Wiring) -> String {
    let s = &w.settings;
    cmd.replace("{robotat}", &w.robotat.to_string())
        .replace("{serial}", &w.serial)
        .replace("{waypoints}", &w.waypoints.to_string())
        .replace("{telemetry}", &w.telemetry.to_string())
        .replace("{address}", &w.source().to_string())
        .replace("{speed}", &s.speed.to_string())
        .replace("{agent}", &s.agent.to_string())
        .replace("{marker_offset}", &s.marker_offset_rad.to_string())
        .replace("{controller}", &s.controller)
        .replace("{firmware_config}", &shell_quote(&s.firmware_config))
}

/// The environment of a host-built ESP-IDF app: UART2 on the pty and the
/// lab's addresses (Robotat server, monitor PC, the app's waypoint server
/// bind) mapped onto the rig's loopback ones; with `gdb`, the app waits for
/// a debugger at start-up.
pub fn idf_env(w: &Wiring, gdb: bool) -> Result<Vec<(String, String)>, RunError> {
    let v4 = |a: SocketAddr| match a {
        SocketAddr::V4(a) => Ok(a),
        SocketAddr::V6(_) => Err(RunError::Setup(format!("{a}: idf apps need IPv4"))),
    };
    let lab = |s: &str| {
        s.parse::<std::net::SocketAddrV4>()
            .expect("valid lab address")
    };
    let map = idf_host::net_map(&[
        (lab("192.168.50.200:1883"), v4(w.robotat)?),
        (lab("192.168.50.116:8888"), v4(w.telemetry)?),
        (lab("0.0.0.0:5005"), v4(w.waypoints)?),
    ]);
    let mut env = vec![
        (idf_host::uart_env_var(2), w.serial.clone()),
        (idf_host::NET_MAP_ENV.to_string(), map),
    ];
    if let Some(address) = w.address {
        env.push(("HIL_NET_SELF".into(), address.to_string()));
    }
    if gdb {
        env.push(("HIL_GDB_WAIT".into(), "1".into()));
    }
    Ok(env)
}

/// A port free right now on `address` (loopback), for a server the firmware will bind. A
/// fleet robot's is on its own address, where only its own sockets live: on 127.0.0.1 the
/// other firmwares' outgoing connections take ephemeral ports too, and one once took the
/// port between this probe and the firmware's bind.
pub fn free_loopback_port(address: Ipv4Addr) -> std::io::Result<SocketAddr> {
    TcpListener::bind((address, 0))?.local_addr()
}

/// `path` quoted for `sh -c`.
pub fn shell_quote(path: &str) -> String {
    format!("'{}'", path.replace('\'', r"'\''"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wiring() -> Wiring {
        Wiring {
            robotat: "127.0.0.1:4000".parse().unwrap(),
            serial: "/dev/pts/9".into(),
            waypoints: "127.0.0.1:4001".parse().unwrap(),
            telemetry: "127.0.0.1:4002".parse().unwrap(),
            address: None,
            settings: Settings {
                speed: 0.7,
                agent: 125,
                marker_offset_rad: 3.2,
                controller: "lookahead".into(),
                firmware_config: "/tmp/hil/firmware.toml".into(),
            },
        }
    }

    #[test]
    fn the_firmware_config_file_reads_back() {
        let config = robotat_firmware::FirmwareConfig {
            controller: robotat_firmware::ControllerKind::Lookahead,
            v_max: 0.2,
            ..Default::default()
        };
        let text = toml::to_string(&config).unwrap();
        let back: robotat_firmware::FirmwareConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, config);
    }

    #[test]
    fn scenario_settings_are_filled() {
        let cmd = substitute(
            "fw --v-max {speed} --agent {agent} --marker-offset {marker_offset} --controller {controller} --config {firmware_config}",
            &wiring(),
        );
        assert_eq!(
            cmd,
            "fw --v-max 0.7 --agent 125 --marker-offset 3.2 --controller lookahead --config '/tmp/hil/firmware.toml'"
        );
        let env = wiring().env();
        let get = |k: &str| env.iter().find(|(n, _)| n == k).map(|(_, v)| v.as_str());
        assert_eq!(get("HIL_SPEED"), Some("0.7"));
        assert_eq!(get("HIL_CONTROLLER"), Some("lookahead"));
        assert_eq!(get("HIL_FIRMWARE_CONFIG"), Some("/tmp/hil/firmware.toml"));
    }

    #[test]
    fn placeholders_are_filled() {
        let cmd = substitute("fw --robotat {robotat} --serial {serial} --waypoints-bind {waypoints} --telemetry {telemetry}", &wiring());
        assert_eq!(
            cmd,
            "fw --robotat 127.0.0.1:4000 --serial /dev/pts/9 --waypoints-bind 127.0.0.1:4001 --telemetry 127.0.0.1:4002"
        );
    }

    #[test]
    fn idf_apps_get_the_lab_addresses_mapped() {
        let env = idf_env(&wiring(), false).unwrap();
        assert_eq!(env[0], ("HIL_UART_2".into(), "/dev/pts/9".into()));
        assert_eq!(
            env[1].1,
            "192.168.50.200:1883=127.0.0.1:4000,192.168.50.116:8888=127.0.0.1:4002,0.0.0.0:5005=127.0.0.1:4001"
        );
        assert_eq!(shell_quote("/a b/it's"), r"'/a b/it'\''s'");
        assert!(
            env.iter().all(|(k, _)| k != "HIL_NET_SELF"),
            "a lone robot: {env:?}"
        );
    }

    #[test]
    fn a_fleet_robot_sends_from_its_own_address() {
        let lab: Ipv4Addr = "192.168.50.107".parse().unwrap();
        assert_eq!(loopback_of(lab), Ipv4Addr::new(127, 168, 50, 107));
        let mut w = wiring();
        assert_eq!(substitute("fw --bind {address}", &w), "fw --bind 127.0.0.1");
        w.address = Some(loopback_of(lab));
        assert_eq!(
            substitute("fw --bind {address}", &w),
            "fw --bind 127.168.50.107"
        );
        let env = w.env();
        assert!(env.contains(&("HIL_ADDRESS".into(), "127.168.50.107".into())));
        let env = idf_env(&w, false).unwrap();
        assert!(env.contains(&("HIL_NET_SELF".into(), "127.168.50.107".into())));
    }
}
