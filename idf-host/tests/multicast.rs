//! IPv4 multicast (tests/apps/multicast) on both clocks: lwIP's address helpers on a group
//! address; IP_MULTICAST_TTL/_LOOP/_IF and IP_ADD_MEMBERSHIP/IP_DROP_MEMBERSHIP; the member
//! hears its own datagram (loop on) and one from outside, a socket on the same port that did not
//! join hears neither, and after leaving the member hears nothing. On the virtual clock the
//! options are kept per socket and the rig delivers the group's datagram; on the real clock the
//! datagrams never leave the host (TTL 0 on loopback, whatever the app asked).

mod common;

use std::net::{Ipv4Addr, SocketAddrV4, UdpSocket};
use std::os::fd::AsRawFd;
use std::time::Duration;

use common::rig::{ms, ScriptedRig};
use idf_host::vclock::{AppMessage, RigMessage};

const GROUP: SocketAddrV4 = SocketAddrV4::new(Ipv4Addr::new(232, 10, 11, 12), 3333);

/// The app's lines from its helpers to its end; `own` is where its own datagram comes from,
/// `peer` the sender of the outside one, `options` its getsockopt line, `plain_ttl` the TTL of a
/// socket that set no option after it sent to the group.
fn expected(own: &str, peer: &str, options: &str, plain_ttl: &str) -> Vec<String> {
    [
        "inet_aton: 1",
        "group 232.10.11.12 multicast 1 1",
        "ip4_addr 232.10.11.12 multicast 1, 192.168.50.1 0",
        "interface 192.168.50.100",
        "bind: 0",
        "ttl: 0",
        "loop: 0",
        "if: 0",
        "join: 0",
        "bind: 0",
        options,
        "send: 11",
        &format!("own: 'hello group' from {own}"),
        "waiting for the group",
        &format!("member: 'from the rig' from {peer}"),
        "not joined: -1 EAGAIN",
        "leave: 0",
        "leave again: -1 EADDRNOTAVAIL",
        "waiting after leaving",
        "after leaving: -1 EAGAIN",
        "plain send: 5",
        plain_ttl,
        "done",
    ]
    .map(String::from)
    .to_vec()
}

/// The app's lines from the first of `expected`'s on (the connect's log lines before are not
/// this test's).
fn from_helpers(lines: &[String]) -> Vec<String> {
    let start = lines
        .iter()
        .position(|l| l.starts_with("inet_aton"))
        .unwrap_or_else(|| panic!("{lines:#?}"));
    lines[start..]
        .iter()
        .filter(|l| !l.contains("hil-net") && !l.contains("main_task"))
        .cloned()
        .collect()
}

#[test]
fn a_member_of_a_group_hears_it_until_it_leaves_on_the_virtual_clock() {
    let peer = SocketAddrV4::new(Ipv4Addr::new(192, 168, 50, 116), 40000);
    let to_group = |at: f64, text: &str| {
        (
            ms(at),
            RigMessage::UdpMulticast {
                group: GROUP,
                from: peer,
                bytes: text.as_bytes().to_vec(),
            },
        )
    };
    // the first while the member waits; the second after it left; one to another port of the
    // group, that nobody bound, in between
    let other_port = (
        ms(3150.0),
        RigMessage::UdpMulticast {
            group: SocketAddrV4::new(*GROUP.ip(), 3334),
            from: peer,
            bytes: b"elsewhere".to_vec(),
        },
    );
    let script = vec![
        to_group(3100.0, "from the rig"),
        other_port,
        to_group(3300.0, "after leaving"),
    ];
    let (lines, said) = ScriptedRig::start("multicast", script).run_to_exit();
    assert_eq!(
        from_helpers(&lines),
        expected(
            "192.168.50.100",
            "192.168.50.116",
            "options: ttl 3 loop 1 if 192.168.50.100",
            "plain ttl 64"
        )
    );
    // the datagram to the group went to the rig like any other
    let sent: Vec<_> = said
        .iter()
        .filter_map(|(_, m)| match m {
            AppMessage::UdpSend { to, bytes, .. } => Some((*to, bytes.clone())),
            _ => None,
        })
        .collect();
    assert_eq!(
        sent,
        [(GROUP, b"hello group".to_vec()), (GROUP, b"plain".to_vec())]
    );
}

#[test]
fn a_member_of_a_group_hears_it_until_it_leaves_on_the_real_clock_and_nothing_leaves_the_host() {
    let _turn = realtime_turn::take();
    let exe = common::build("multicast");
    let mut app = common::spawn(&exe, &[]);
    let t = Duration::from_secs(20);
    app.expect_line("waiting for the group", t);
    let sender = loopback_group_sender();
    sender.send_to(b"from the rig", GROUP).unwrap();
    app.expect_line("waiting after leaving", t);
    sender.send_to(b"after leaving", GROUP).unwrap();
    app.expect_line("done", t);
    app.drain(Duration::from_millis(200));
    let sender_ip = sender.local_addr().unwrap().ip().to_string();
    assert_eq!(sender_ip, "127.0.0.1");
    // whatever the app asked (TTL 3, its lab interface), the kernel's options keep the group's
    // datagrams on loopback
    assert_eq!(
        from_helpers(&app.seen),
        expected(
            "127.0.0.1",
            &sender_ip,
            "options: ttl 0 loop 1 if 127.0.0.1",
            // sending to a group set it too
            "plain ttl 0"
        )
    );
    assert!(
        app.seen.iter().any(|l| l.contains(
            "hil-net: multicast stays on this host: TTL 0, interface 127.0.0.1, loop on"
        )),
        "{:#?}",
        app.seen
    );
    // its wildcard bind stayed on loopback; joining rebinds it to the group
    assert!(
        app.seen.iter().any(|l| l.contains(
            "hil-net: socket on 127.0.0.1:3333 rebound to 232.10.11.12:3333 to hear the group"
        )),
        "{:#?}",
        app.seen
    );
}

/// A socket that sends to the group on loopback only: TTL 0, interface 127.0.0.1.
fn loopback_group_sender() -> UdpSocket {
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    socket.set_multicast_ttl_v4(0).unwrap();
    let lo = libc::in_addr {
        s_addr: u32::from(Ipv4Addr::LOCALHOST).to_be(),
    };
    // SAFETY: a valid socket and a struct in_addr of the size given
    let rc = unsafe {
        libc::setsockopt(
            socket.as_raw_fd(),
            libc::IPPROTO_IP,
            libc::IP_MULTICAST_IF,
            (&lo as *const libc::in_addr).cast(),
            std::mem::size_of::<libc::in_addr>() as libc::socklen_t,
        )
    };
    assert_eq!(rc, 0, "{}", std::io::Error::last_os_error());
    socket
}
