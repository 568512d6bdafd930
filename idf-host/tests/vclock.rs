//! The virtual clock, with the test playing the rig on the app's control channel: scheduling of
//! one core (priority order at one instant, FIFO and round robin among equals, preemption by a
//! UART byte), exact timeouts, sockets, clocks, determinism, a task that never blocks, and the
//! tasks on one thread, each with its own errno.

mod common;

use std::net::{Ipv4Addr, SocketAddrV4};
use std::os::unix::process::ExitStatusExt;
use std::time::Duration;

use common::flood;
use common::rig::{ms, uart_rx, ScriptedRig};
use idf_host::vclock::{self, AppMessage, RigMessage, TurnEnd};

fn script() -> Vec<(Duration, RigMessage)> {
    vec![
        (
            ms(200.0),
            RigMessage::UartRx {
                port: 2,
                bytes: b"X".to_vec(),
            },
        ),
        (
            ms(392.5),
            RigMessage::UartRx {
                port: 2,
                bytes: b"abc".to_vec(),
            },
        ),
    ]
}

#[test]
fn one_core_on_the_rigs_clock() {
    let (lines, said) = ScriptedRig::start("vclock", script()).run_to_exit();
    let lines = common::after_start(lines);
    let expected = [
        // run-before-return: the new task read the creator's local before xTaskCreate returned
        "0 early sees 7",
        "0 after create local=99",
        // tick 10: by priority; equals FIFO in the order they blocked, then round robin on yield
        "10 ranked r7",
        "10 ranked r5",
        "10 equal A 1",
        "10 equal B 1",
        "10 equal A 2",
        "10 equal B 2",
        "10 ranked r3",
        // tick 20: the byte and the tick at one instant: the higher-priority reader runs first
        "20 reader got X",
        "20 ticker",
        // app_main returned at 250 ms (tick 25): ESP-IDF 5.1+'s main_task line
        "I (250) main_task: Returned from app_main()",
        // exact timeouts: 7 ticks with nothing; "abc" arriving mid-tick 39 restarts the 7 ticks
        // (ESP-IDF's timeout is per chunk), so the read ends at tick 46
        "37 read 0 bytes in 7 ticks",
        "46 read 3 bytes 'abc' in 9 ticks",
        // sockets: a refused connect, select's 250 ms = 25 ticks, a reply at the same instant,
        // SO_RCVTIMEO 125 ms = 12 whole ticks
        "50 connect 192.168.50.7 refused errno 111",
        "50 connected",
        "75 select 0 after 25 ticks",
        "75 select 1 after 0 ticks, recv 4 'pong'",
        "87 recv -1 errno EAGAIN after 12 ticks",
        "87 clocks: esp_timer 870000 us, gettimeofday 0.870000, monotonic 0.870000000, time 0",
        // usleep: 25 ms = 3 whole ticks (rounded up, as ESP-IDF's newlib), 3 ms exactly
        "90 usleep 25 ms = 3 ticks",
        "90 usleep 3 ms = 3000 us",
        "90 accepted, got 8 bytes",
        "90 client left (0)",
        "90 done",
    ];
    assert_eq!(lines, expected);
    let uart_tx = said
        .iter()
        .any(|(_, m)| matches!(m, AppMessage::UartTx { .. }));
    assert!(!uart_tx, "the app wrote nothing to the UART");
    let udp: Vec<_> = said
        .iter()
        .filter_map(|(t, m)| match m {
            AppMessage::UdpSend { to, bytes, .. } => Some((*t, *to, bytes.clone())),
            _ => None,
        })
        .collect();
    assert_eq!(
        udp,
        [(
            ms(903.0),
            SocketAddrV4::new(Ipv4Addr::new(192, 168, 50, 116), 8888),
            b"hello".to_vec()
        )]
    );
}

#[test]
fn two_runs_say_the_same_at_the_same_instants() {
    let a = ScriptedRig::start("vclock", script()).run_to_exit();
    let b = ScriptedRig::start("vclock", script()).run_to_exit();
    assert_eq!(a.0, b.0);
    assert_eq!(a.1, b.1);
}

#[test]
fn a_task_that_never_blocks_is_named() {
    let mut rig = ScriptedRig::start("busy", Vec::new());
    assert_eq!(rig.next_timeout, Some(ms(20.0)));
    let stuck = rig
        .link
        .resume(ms(20.0), Vec::new(), Some(Duration::from_secs(2)))
        .unwrap();
    assert_eq!(stuck.end, TurnEnd::TimedOut(Duration::from_secs(2)));
    let pid = rig.child.id();
    assert_eq!(vclock::running_task(pid).as_deref(), Some("spinner"));
    rig.child.kill().unwrap();
    let status = rig.child.wait().unwrap();
    assert_eq!(status.signal(), Some(libc::SIGKILL));
}

#[test]
fn the_tasks_share_one_thread_and_each_keeps_its_errno() {
    let (lines, _) = ScriptedRig::start("one_thread", Vec::new()).run_to_exit();
    let expected = [
        // by their delays (1 + errno % 3 ticks), equals in the order they blocked
        "1 30 keeps errno 30",
        "2 10 keeps errno 10",
        "2 40 keeps errno 40",
        "3 20 keeps errno 20",
        // the main thread, which runs every task, and the signal watcher: none per task
        "10 threads 2",
    ];
    assert_eq!(common::app_lines(lines), expected);
}

#[test]
fn the_app_stops_when_the_rig_says_so_or_goes_away() {
    let mut rig = ScriptedRig::start("busy", Vec::new());
    rig.link.send(&[RigMessage::Stop]).unwrap();
    assert!(rig.child.wait().unwrap().success());
    let rig = ScriptedRig::start("vclock", Vec::new());
    let mut child = rig.child;
    drop(rig.link);
    let status = child.wait().unwrap();
    assert!(status.success(), "{status:?}");
}

/// ESP-IDF's uart_read_bytes, to the tick (see the README's "UART semantics"): the timeout
/// restarts with every chunk; fewer bytes than asked come back when a wait times out; the count
/// ends a read and the rest stays buffered; a zero timeout takes what is there; a 256-byte ring
/// buffer flooded with 600 bytes keeps two 120-byte chunks, holds the third back, keeps 111 bytes
/// of the FIFO and loses 129 to its overflow; a read that frees too little for the held-back
/// chunk waits one tick; a flush drops everything.
#[test]
fn uart_reads_follow_esp_idf_to_the_tick() {
    let script = vec![
        uart_rx(125.0, b"ab"),
        uart_rx(225.0, b"cd"),
        uart_rx(515.0, b"123456"),
        uart_rx(650.0, &flood()),
        uart_rx(1250.0, &flood()),
    ];
    let (lines, _) = ScriptedRig::start("uart_rules", script).run_to_exit();
    let steps: Vec<&str> = lines
        .iter()
        .map(String::as_str)
        .filter(|l| l.starts_with(|c: char| c.is_ascii_digit()))
        .collect();
    assert_eq!(
        steps,
        [
            "0 install rx 128: ESP_FAIL",
            "0 install tx 64: ESP_FAIL",
            // "ab" at tick 12 and "cd" at tick 22 each restart the 20 ticks: 22 + 20 = 42
            "42 chunks: 4 'abcd' in 32 ticks",
            "51 count: 4 '1234' in 1 ticks, 2 left",
            "51 zero: 2 '56' in 0 ticks",
            "51 zero: 0 '' in 0 ticks",
            "110 flood: 240 buffered",
            "111 zero read while a chunk is held back: 10 in 1 ticks",
            "111 then 461 more: 471 in all, sequence breaks at 360 (byte 233), 0 left",
            "170 after flush: 0 buffered, read 0",
            "170 done",
        ]
    );
    let logged = |needle: &str| lines.iter().any(|l| l.contains(needle));
    assert!(logged("uart rx buffer length error"), "{lines:#?}");
    assert!(
        logged("UART_BUFFER_FULL, 120 bytes held back (2 times)"),
        "{lines:#?}"
    );
    assert!(logged("UART_FIFO_OVF, 129 bytes lost in all"), "{lines:#?}");
    assert!(logged("UART_FIFO_OVF, 258 bytes lost in all"), "{lines:#?}");
}
