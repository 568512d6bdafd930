//! Sockets of host-built apps: HIL_NET_MAP rewrites lab addresses in connect, sendto and bind;
//! HIL_NET_SELF is the source of what the app connects or sends from without binding;
//! unmapped ones are refused with ENETUNREACH and a log line; blocking calls free the CPU. A build
//! without the map (CONFIG_HIL_NET_DIRECT) refuses to start outside a network namespace that
//! `ip netns add` made.

mod common;

use std::io::{Read, Write};
use std::net::{IpAddr, TcpListener, TcpStream, UdpSocket};
use std::time::Duration;

#[test]
fn lab_addresses_are_mapped_to_loopback_and_others_refused() {
    let sources = net_app(None);
    assert_eq!(sources, ["127.0.0.1".parse::<IpAddr>().unwrap(); 2]);
}

#[test]
fn with_hil_net_self_the_app_sends_from_its_robots_own_address() {
    let own: IpAddr = "127.168.50.105".parse().unwrap();
    // the Robotat connection and the telemetry datagram both come from it; the app's own
    // bind (its waypoint server) is left alone
    assert_eq!(net_app(Some("127.168.50.105")), [own, own]);
}

#[test]
fn a_hil_net_self_off_loopback_stops_the_app_with_a_message() {
    let exe = common::build("net");
    let mut app = common::spawn(&exe, &[("HIL_NET_SELF", "192.168.50.105".into())]);
    let status = app.wait_exit(Duration::from_secs(10));
    app.drain(Duration::from_millis(200));
    assert_eq!(status.code(), Some(2), "{:?}", app.seen);
    assert!(
        app.seen
            .iter()
            .any(|l| l == "hil: HIL_NET_SELF=192.168.50.105: expected a loopback address 127.x.x.x"),
        "{:?}",
        app.seen
    );
}

/// Runs the net app through its steps with the lab's addresses mapped (and HIL_NET_SELF when
/// `own` is given); returns where its Robotat connection and its telemetry came from.
fn net_app(own: Option<&str>) -> [IpAddr; 2] {
    let exe = common::build("net");
    let robotat = TcpListener::bind("127.0.0.1:0").unwrap();
    let monitor = UdpSocket::bind("127.0.0.1:0").unwrap();
    monitor
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    let server_port = TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let map = idf_host::net_map(&[
        (
            "192.168.50.200:1883".parse().unwrap(),
            robotat.local_addr().unwrap().to_string().parse().unwrap(),
        ),
        (
            "192.168.50.116:8888".parse().unwrap(),
            monitor.local_addr().unwrap().to_string().parse().unwrap(),
        ),
        (
            "0.0.0.0:5005".parse().unwrap(),
            format!("127.0.0.1:{server_port}").parse().unwrap(),
        ),
    ]);
    let mut env = vec![(idf_host::NET_MAP_ENV, map)];
    env.extend(own.map(|a| ("HIL_NET_SELF", a.to_string())));
    let mut app = common::spawn(&exe, &env);
    let t = Duration::from_secs(10);

    let (mut conn, peer) = robotat.accept().unwrap();
    conn.set_read_timeout(Some(t)).unwrap();
    let mut buf = [0u8; 16];
    let n = conn.read(&mut buf).unwrap();
    assert_eq!(&buf[..n], b"hello");
    assert_eq!(app.expect_line("connect mapped", t), "connect mapped: 0");
    app.expect_line("background ran", t); // while app_main waits in recv
    conn.write_all(b"world").unwrap();
    assert_eq!(app.expect_line("recv", t), "recv 5 'world'");

    assert_eq!(
        app.expect_line("connect unmapped", t),
        "connect unmapped: -1 ENETUNREACH"
    );
    assert!(
        app.seen
            .iter()
            .any(|l| l.contains("hil-net: connect 192.168.50.7:80 refused: not in HIL_NET_MAP")),
        "{:?}",
        app.seen
    );
    let (n, sender) = monitor.recv_from(&mut buf).unwrap();
    assert_eq!(&buf[..n], b"telemetry");
    assert_eq!(app.expect_line("sendto mapped", t), "sendto mapped: 9");
    assert_eq!(
        app.expect_line("sendto unmapped", t),
        "sendto unmapped: -1 ENETUNREACH"
    );

    assert_eq!(app.expect_line("bind mapped", t), "bind mapped: 0");
    app.expect_line("listening on 5005", t);
    let mut client = TcpStream::connect(("127.0.0.1", server_port))
        .expect("the app's server is on the mapped port");
    client.write_all(b"ping").unwrap();
    assert_eq!(app.expect_line("server got", t), "server got 4 'ping'");
    app.expect_line("done", t);
    [peer.ip(), sender.ip()]
}

#[test]
fn a_malformed_net_map_stops_the_app_with_a_message() {
    let exe = common::build("net");
    let mut app = common::spawn(
        &exe,
        &[(
            idf_host::NET_MAP_ENV,
            "192.168.50.200=127.0.0.1:1".to_string(),
        )],
    );
    let status = app.wait_exit(Duration::from_secs(10));
    app.drain(Duration::from_millis(200));
    assert_eq!(status.code(), Some(2));
    assert!(
        app.seen.iter().any(|l| l == "hil: bad HIL_NET_MAP entry '192.168.50.200=127.0.0.1:1': expected LABIP:PORT=HOSTIP:PORT"),
        "{:?}",
        app.seen
    );
}

#[test]
fn a_build_without_the_map_refuses_to_start_in_the_hosts_network_namespace() {
    let options = idf_host::BuildOptions {
        config: vec![("CONFIG_HIL_NET_DIRECT".into(), "y".into())],
    };
    let exe =
        idf_host::build_with(&common::app_dir("net"), &options).unwrap_or_else(|e| panic!("{e}"));
    assert_ne!(exe, common::build("net"), "the option is part of the build");
    // this test runs where it was started: not in a namespace `ip netns add` made
    let mut app = common::spawn(&exe, &[]);
    let status = app.wait_exit(Duration::from_secs(10));
    app.drain(Duration::from_millis(200));
    assert_eq!(status.code(), Some(2), "{:?}", app.seen);
    assert!(
        app.seen.iter().any(|l| l.starts_with(
            "hil: built with CONFIG_HIL_NET_DIRECT (lab addresses used as written): runs only \
             inside a network namespace made with `ip netns add` (ip netns exec NAME ...); \
             this one is none of /run/netns"
        ) || l
            .contains("no named network namespaces (/run/netns: No such file or directory)")),
        "{:?}",
        app.seen
    );
    assert!(
        !app.seen.iter().any(|l| l.contains("connect")),
        "app_main never ran: {:?}",
        app.seen
    );
}
