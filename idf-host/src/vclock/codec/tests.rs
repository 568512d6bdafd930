//! The codec's unit tests: every message round-trips, bad frames are errors and not panics,
//! frames that arrive in one chunk come out one by one.

use super::*;
use crate::vclock::VERSION;

fn round_trip_app(m: AppMessage) {
    let mut out = Vec::new();
    m.encode(&mut out);
    let mut r = FrameReader::default();
    // split at every byte boundary: frames come whole only once all their bytes are in
    for b in &out[..out.len() - 1] {
        r.push(std::slice::from_ref(b));
        assert_eq!(r.next_frame().unwrap(), None);
    }
    r.push(&out[out.len() - 1..]);
    let (kind, payload) = r.next_frame().unwrap().unwrap();
    assert_eq!(AppMessage::decode(kind, &payload).unwrap(), m);
}

fn round_trip_rig(m: RigMessage) {
    let mut out = Vec::new();
    m.encode(&mut out);
    let mut r = FrameReader::default();
    r.push(&out);
    let (kind, payload) = r.next_frame().unwrap().unwrap();
    assert_eq!(RigMessage::decode(kind, &payload).unwrap(), m);
    assert_eq!(r.next_frame().unwrap(), None);
}

#[test]
fn every_message_round_trips() {
    let lab = SocketAddrV4::new(Ipv4Addr::new(192, 168, 50, 200), 1883);
    for m in [
        AppMessage::Hello { version: VERSION },
        AppMessage::Idle { next_timeout: None },
        AppMessage::Idle {
            next_timeout: Some(Duration::from_millis(120)),
        },
        AppMessage::UartTx {
            port: 2,
            bytes: vec![0x82, 0xfa],
        },
        AppMessage::TcpConnect { sock: 7, to: lab },
        AppMessage::TcpListen {
            sock: 8,
            port: 5005,
        },
        AppMessage::TcpSend {
            sock: 7,
            bytes: b"{}".to_vec(),
        },
        AppMessage::Close { sock: 7 },
        AppMessage::UdpSend {
            sock: 9,
            to: lab,
            bytes: vec![1, 2, 3],
        },
        AppMessage::UdpBind {
            sock: 9,
            port: 8888,
        },
        AppMessage::WifiPowerSave { mode: WifiPs::None },
        AppMessage::WifiPowerSave {
            mode: WifiPs::MinModem,
        },
        AppMessage::WifiPowerSave {
            mode: WifiPs::MaxModem,
        },
        AppMessage::LedStrip(LedStrip {
            gpio: 8,
            components: 3,
            bytes_per_color: 1,
            colors: vec![0xff, 0, 0, 0, 0, 0],
        }),
        AppMessage::LedStrip(LedStrip {
            gpio: 33,
            components: 4,
            bytes_per_color: 2,
            colors: vec![0; 8],
        }),
    ] {
        round_trip_app(m);
    }
    for m in [
        RigMessage::Resume {
            now: Duration::from_nanos(1_234_567_890),
        },
        RigMessage::Stop,
        RigMessage::UartRx {
            port: 2,
            bytes: b"{\"x\":1}\n".to_vec(),
        },
        RigMessage::TcpConnected { sock: 7 },
        RigMessage::TcpRefused {
            sock: 7,
            errno: libc::ECONNREFUSED,
        },
        RigMessage::TcpAccepted {
            listener: 8,
            sock: 0x8000_0001,
            peer: lab,
        },
        RigMessage::TcpData {
            sock: 7,
            bytes: vec![0; 300],
        },
        RigMessage::TcpEof { sock: 7 },
        RigMessage::TcpReset { sock: 7 },
        RigMessage::UdpData {
            sock: 9,
            from: lab,
            bytes: vec![4],
        },
        RigMessage::UdpMulticast {
            group: "232.10.11.12:3333".parse().unwrap(),
            from: lab,
            bytes: b"hi".to_vec(),
        },
    ] {
        round_trip_rig(m);
    }
}

#[test]
fn bad_frames_are_errors_not_panics() {
    let mut r = FrameReader::default();
    r.push(&0u32.to_le_bytes());
    assert!(r.next_frame().is_err());
    let mut r = FrameReader::default();
    r.push(&(MAX_FRAME as u32 + 1).to_le_bytes());
    assert!(r.next_frame().is_err());
    assert!(AppMessage::decode(0x7f, &[]).is_err());
    assert!(AppMessage::decode(kind::IDLE, &[1, 2, 3]).is_err());
    assert!(AppMessage::decode(kind::TCP_CONNECT, &[1, 0, 0, 0, 127]).is_err());
    assert!(RigMessage::decode(kind::STOP, &[1]).is_err());
    // a power-save mode ESP-IDF does not have, or trailing bytes
    assert!(AppMessage::decode(kind::WIFI_PS, &[3]).is_err());
    assert!(AppMessage::decode(kind::WIFI_PS, &[]).is_err());
    assert!(AppMessage::decode(kind::WIFI_PS, &[0, 0]).is_err());
    assert!(RigMessage::decode(kind::RESUME, &[]).is_err());
    // a LED strip of 5 components, of 3-byte colours, or with half a pixel
    assert!(AppMessage::decode(kind::LED_STRIP, &[8, 5, 1, 0, 0, 0, 0, 0]).is_err());
    assert!(AppMessage::decode(kind::LED_STRIP, &[8, 3, 3, 0, 0, 0]).is_err());
    assert!(AppMessage::decode(kind::LED_STRIP, &[8, 3, 1, 0xff, 0]).is_err());
    assert!(AppMessage::decode(kind::LED_STRIP, &[8, 3]).is_err());
}

#[test]
fn led_strip_colours_read_as_hex_per_pixel() {
    let frame = |components, bytes_per_color, colors: &[u8]| {
        let mut p = vec![8, components, bytes_per_color];
        p.extend(colors);
        match AppMessage::decode(kind::LED_STRIP, &p).unwrap() {
            AppMessage::LedStrip(strip) => strip.hex_colors(),
            other => panic!("{other:?}"),
        }
    };
    assert_eq!(
        frame(3, 1, &[0xff, 0, 0, 0x10, 0x20, 0x30]),
        ["#ff0000", "#102030"]
    );
    assert_eq!(frame(4, 1, &[1, 2, 3, 4]), ["#01020304"]);
    assert_eq!(frame(3, 2, &[0xab, 0xcd, 0, 1, 0, 0]), ["#abcd00010000"]);
    // a strip of no pixels (max_leds 0) says so
    assert_eq!(frame(3, 1, &[]), Vec::<String>::new());
}

#[test]
fn frames_in_one_chunk_come_out_one_by_one() {
    let mut out = Vec::new();
    AppMessage::Close { sock: 1 }.encode(&mut out);
    AppMessage::Idle { next_timeout: None }.encode(&mut out);
    let mut r = FrameReader::default();
    r.push(&out);
    assert_eq!(r.next_frame().unwrap().unwrap().0, kind::CLOSE);
    assert_eq!(r.next_frame().unwrap().unwrap().0, kind::IDLE);
    assert_eq!(r.next_frame().unwrap(), None);
}
