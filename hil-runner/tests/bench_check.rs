//! `hil-runner bench check` on this machine, without hardware: every failure path and what it
//! tells the user to do, with a pty standing in for the USB–UART adapter, TEST-NET addresses
//! (192.0.2.x, on no interface) for lab addresses that are not assigned, and loopback ports
//! held by the test for ports that are taken. Binding is all it does to an address: no packet
//! is sent anywhere. Also: a bench `run` whose set-up fails ends its error with the next step.

use std::io::Write;
use std::net::{TcpListener, UdpSocket};
use std::path::Path;
use std::process::{Command, Output};
use std::time::Duration;

mod common;
use common::{adapter, hil_runner, BENCH_WITHOUT_SERIAL, LOOPBACK_BENCH};

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// `bench check` with loopback for the two lab binds, so that only the step under test fails.
fn check(serial: &str, extra: &[&str]) -> Output {
    let serial = format!("bench.serial={serial}");
    let mut args = vec!["bench", "check", "--set", &serial];
    args.extend(LOOPBACK_BENCH);
    args.extend(extra);
    hil_runner(&args)
}

#[test]
fn a_missing_serial_device_says_to_plug_it_in() {
    let o = check("/nonexistent/ttyUSB9", &[]);
    let out = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(
        out.contains("FAIL  serial device /nonexistent/ttyUSB9"),
        "{out}"
    );
    assert!(out.contains("next: plug the USB–UART adapter in"), "{out}");
    assert!(out.contains("--set bench.serial="), "{out}");
    assert!(out.contains("1 of 5 steps failed"), "{out}");
}

#[test]
fn a_file_that_is_no_tty_is_named() {
    let file = Path::new(env!("CARGO_TARGET_TMPDIR")).join("not-a-tty");
    std::fs::write(&file, "").unwrap();
    let o = check(file.to_str().unwrap(), &[]);
    let out = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.contains("not a character device"), "{out}");
}

#[test]
fn a_pty_passes_and_every_other_step_too() {
    let (_esp32, path) = adapter();
    let o = check(&path, &[]);
    let out = text(&o);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(
        out.contains(&format!(
            "ok    serial device {path}: exists, writable, opens"
        )),
        "{out}"
    );
    assert!(
        out.contains("ok    bench.robotat_bind port 0/tcp: free"),
        "{out}"
    );
    assert!(out.contains("all 5 steps passed"), "{out}");
}

#[test]
fn a_device_this_user_cannot_write_names_its_group() {
    // The pty's slave is root:tty 0620: another user cannot write it. Run the check as
    // `nobody` where this test may (root, with runuser); skip by name where it may not.
    // SAFETY: geteuid has no preconditions.
    let is_root = unsafe { libc::geteuid() } == 0;
    let runuser = Path::new("/usr/sbin/runuser").exists() || Path::new("/sbin/runuser").exists();
    if !is_root || !runuser {
        test_support::skipped(
            "a_device_this_user_cannot_write_names_its_group",
            "needs root and runuser to run the check as another user (the hint itself is \
             unit-tested in bench.rs)",
        );
        return;
    }
    let (_esp32, path) = adapter();
    let exe = env!("CARGO_BIN_EXE_hil-runner");
    let o = common::output(
        Command::new("runuser")
            .args(["-u", "nobody", "--", exe, "bench", "check", "--set"])
            .arg(format!("bench.serial={path}"))
            .args(LOOPBACK_BENCH)
            .current_dir("/"),
    );
    let out = text(&o);
    if out.contains("Permission denied") && out.contains(exe) {
        test_support::skipped(
            "a_device_this_user_cannot_write_names_its_group",
            &format!("nobody cannot run {exe} here ({out})"),
        );
        return;
    }
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.contains("not writable by this user"), "{out}");
    let gid = std::fs::metadata(&path)
        .map(|m| std::os::unix::fs::MetadataExt::gid(&m))
        .unwrap();
    let group = std::fs::read_to_string("/etc/group")
        .unwrap()
        .lines()
        .find_map(|l| {
            let f: Vec<&str> = l.split(':').collect();
            (f.len() > 2 && f[2] == gid.to_string()).then(|| f[0].to_string())
        })
        .unwrap_or_else(|| "dialout".into());
    assert!(
        out.contains(&format!("sudo usermod -aG {group} $USER")),
        "{out}"
    );
}

#[test]
fn an_address_on_no_interface_gives_the_ip_addr_add_line() {
    let (_esp32, path) = adapter();
    let serial = format!("bench.serial={path}");
    let o = hil_runner(&[
        "bench",
        "check",
        "--set",
        &serial,
        "--set",
        "bench.robotat_bind=192.0.2.200:1883",
        "--set",
        "bench.telemetry_bind=192.0.2.116:8888",
    ]);
    let out = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(
        out.contains("FAIL  bench.robotat_bind address 192.0.2.200: not assigned to any interface"),
        "{out}"
    );
    assert!(
        out.contains("sudo ip addr add 192.0.2.200/24 dev IFACE"),
        "{out}"
    );
    assert!(
        out.contains("sudo ip addr add 192.0.2.116/24 dev IFACE"),
        "{out}"
    );
}

#[test]
fn a_taken_port_says_who_to_ask() {
    let (_esp32, path) = adapter();
    let tcp = TcpListener::bind("127.0.0.1:0").unwrap();
    let udp = UdpSocket::bind("127.0.0.1:0").unwrap();
    let (tp, up) = (
        tcp.local_addr().unwrap().port(),
        udp.local_addr().unwrap().port(),
    );
    let serial = format!("bench.serial={path}");
    let robotat = format!("bench.robotat_bind=127.0.0.1:{tp}");
    let telemetry = format!("bench.telemetry_bind=127.0.0.1:{up}");
    let o = hil_runner(&[
        "bench", "check", "--set", &serial, "--set", &robotat, "--set", &telemetry,
    ]);
    let out = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(
        out.contains(&format!("FAIL  bench.robotat_bind port {tp}/tcp")),
        "{out}"
    );
    assert!(out.contains(&format!("ss -ltnp 'sport = :{tp}'")), "{out}");
    assert!(out.contains(&format!("ss -lunp 'sport = :{up}'")), "{out}");
}

#[test]
fn the_esp32_answers_with_a_wheel_command() {
    let (mut esp32, path) = adapter();
    // The "ESP32" sends a wheel command every 100 ms, as uart_tx does, until the check is over.
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let stop2 = stop.clone();
    let sender = std::thread::spawn(move || {
        let command = fake_3pi::WheelCommand {
            left_rpm: 120.0,
            right_rpm: -120.0,
        }
        .encode();
        for _ in 0..100 {
            if stop2.load(std::sync::atomic::Ordering::Relaxed) {
                break;
            }
            let _ = esp32.write_all(&command);
            std::thread::sleep(Duration::from_millis(100));
        }
    });
    let o = check(&path, &["--wait-s", "5"]);
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    sender.join().unwrap();
    let out = text(&o);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(out.contains("left 120.0 rpm, right -120.0 rpm"), "{out}");
}

#[test]
fn a_silent_esp32_is_a_failure_with_what_to_check() {
    let (_esp32, path) = adapter();
    let o = check(&path, &["--wait-s", "1"]);
    let out = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.contains("nothing on the line for 1 s"), "{out}");
    assert!(out.contains("check the wiring (ESP32 TX GPIO17"), "{out}");
}

#[test]
fn bench_run_setup_errors_end_with_the_next_step() {
    let o = hil_runner(&BENCH_WITHOUT_SERIAL);
    let out = text(&o);
    assert_eq!(o.status.code(), Some(2), "{out}");
    assert!(out.contains("next: plug the USB–UART adapter in"), "{out}");
    let (_esp32, path) = adapter();
    let serial = format!("bench.serial={path}");
    let o = hil_runner(&[
        "run",
        "fixtures/scenarios/route1.toml",
        "--firmware",
        "bench",
        "--set",
        &serial,
        "--set",
        "bench.robotat_bind=192.0.2.200:1883",
    ]);
    let out = text(&o);
    assert_eq!(o.status.code(), Some(2), "{out}");
    assert!(
        out.contains("next: give this PC the address")
            && out.contains("sudo ip addr add 192.0.2.200/24"),
        "{out}"
    );
}

/// The packets sent on each interface, from `/proc/net/dev` as a shell in the namespace printed
/// it (`lo`, `lab-rig`, …: the transmit packets column).
fn sent_packets(dev: &str) -> Vec<(String, u64)> {
    dev.lines()
        .filter_map(|line| {
            let (name, counters) = line.split_once(':')?;
            let tx_packets = counters.split_whitespace().nth(9)?.parse().ok()?;
            Some((name.trim().to_string(), tx_packets))
        })
        .collect()
}

/// The README: "Checking an address only binds a socket to it: no packet is sent." `bench check`
/// with its defaults — the lab's addresses, 192.168.50.200 and .116 — in a network namespace of
/// its own (`unshare -n`, gone with its last process) where those two are on one end of a veth
/// pair (the bench's Wi-Fi, nothing on its far end) and loopback is up, IPv6 off so the kernel
/// sends nothing by itself: every step passes, and not one packet went out on any interface
/// (a packet to the lab's subnet needs an ARP request on the pair first; one on loopback
/// counts on `lo`). Without the privileges to make a namespace the test says so and skips.
#[test]
fn checking_the_lab_addresses_sends_no_packet() {
    const SCRIPT: &str = "set -e
        echo 1 > /proc/sys/net/ipv6/conf/all/disable_ipv6
        echo 1 > /proc/sys/net/ipv6/conf/default/disable_ipv6
        ip link set lo up
        ip link add lab-rig type veth peer name lab-esp32
        ip addr add 192.168.50.200/24 dev lab-rig
        ip addr add 192.168.50.116/24 dev lab-rig
        ip link set lab-rig up
        ip link set lab-esp32 up
        cat /proc/net/dev
        echo ===
        set +e
        \"$0\" bench check --set bench.serial=\"$1\" --wait-s 5
        echo \"=== exit $?\"
        cat /proc/net/dev";
    let probe = common::output(Command::new("unshare").args(["-n", "true"]));
    if !probe.status.success() {
        test_support::skipped(
            "checking_the_lab_addresses_sends_no_packet",
            &format!(
                "cannot make a network namespace (`unshare -n`: {}); it needs root",
                String::from_utf8_lossy(&probe.stderr).trim()
            ),
        );
        return;
    }
    let (mut esp32, path) = adapter();
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let sender = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            let command = fake_3pi::WheelCommand {
                left_rpm: 60.0,
                right_rpm: 60.0,
            }
            .encode();
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                let _ = esp32.write_all(&command);
                std::thread::sleep(Duration::from_millis(100));
            }
        })
    };
    let o = common::output(
        Command::new("unshare")
            .args(["-n", "sh", "-c", SCRIPT])
            .arg(env!("CARGO_BIN_EXE_hil-runner"))
            .arg(&path),
    );
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    sender.join().unwrap();
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    let stdout = String::from_utf8_lossy(&o.stdout);
    let parts: Vec<&str> = stdout.split("===").collect();
    assert_eq!(parts.len(), 3, "{out}");
    let (before, check, after) = (parts[0], parts[1], parts[2]);
    assert!(
        after.trim_start().starts_with("exit 0") && check.contains("all 6 steps passed"),
        "{out}"
    );
    assert!(
        check.contains("ok    bench.robotat_bind address 192.168.50.200")
            && check.contains("ok    bench.telemetry_bind port 8888/udp: free"),
        "{out}"
    );
    let (before, after) = (sent_packets(before), sent_packets(after));
    assert!(
        before.iter().any(|(name, _)| name == "lab-rig") && before.len() == after.len(),
        "{out}"
    );
    assert_eq!(before, after, "packets sent during the check:\n{out}");
}
