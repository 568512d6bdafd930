//! Protocol transcripts (request bytes → reply bytes) for both framings and every kind of
//! bad input, and the property that how a request stream is split into reads does not matter.

use std::time::Duration;

use fake_robotat::{
    AgentConfig, Framing, MocapNoise, Motion, Outcome, PlanarPose, Robotat, RobotatConfig,
    ScriptedPoses,
};
use proptest::prelude::*;

fn server(framing: Framing) -> (Robotat, ScriptedPoses) {
    let mut config = RobotatConfig {
        framing,
        ..RobotatConfig::default()
    };
    config.mocap.noise = MocapNoise::OFF;
    config.max_request_bytes = 256;
    for id in [1, 2, 125] {
        config.mocap.agents.push(AgentConfig {
            id,
            ..AgentConfig::default()
        });
    }
    let mut poses = ScriptedPoses::new();
    poses.insert(
        1,
        Motion::Static(PlanarPose {
            x: 0.5,
            y: -0.25,
            yaw: 30f64.to_radians(),
        }),
    );
    poses.insert(
        2,
        Motion::Static(PlanarPose {
            x: -1.2,
            y: 1.0,
            yaw: -135f64.to_radians(),
        }),
    );
    poses.insert(
        125,
        Motion::Static(PlanarPose {
            x: 0.0,
            y: 0.0,
            yaw: 0.0,
        }),
    );
    (Robotat::new(config, 7).expect("valid config"), poses)
}

/// Feeds each chunk as one read and writes what happened, one line per event.
fn transcript(framing: Framing, reads: &[&[u8]]) -> String {
    let (mut robotat, mut poses) = server(framing);
    let mut session = robotat.session();
    let mut out = String::new();
    for (i, bytes) in reads.iter().enumerate() {
        out.push_str(&format!("> {}\n", String::from_utf8_lossy(bytes)));
        let now = Duration::from_millis(100 * i as u64);
        for outcome in session.receive(&mut robotat, &mut poses, now, bytes) {
            let line = match outcome {
                Outcome::Reply { bytes, send_at, .. } => {
                    format!(
                        "< {} (at {} ms)",
                        String::from_utf8_lossy(&bytes),
                        send_at.as_millis()
                    )
                }
                other => format!("= {other:?}"),
            };
            out.push_str(&line);
            out.push('\n');
        }
    }
    out.push_str(&format!("counters: {:?}\n", robotat.counters()));
    out
}

#[test]
fn array_framing_one_and_several_ids() {
    insta::assert_snapshot!(transcript(
        Framing::Array,
        &[
            br#"{"dst":1,"cmd":1,"pld":1}"#,
            br#"{"dst": 1, "cmd": 1, "pld": [1, 2, 125]}"#,
            b"{\"dst\":1,\"cmd\":1,\"pld\":[2]}{\"dst\":1,\"cmd\":1,\"pld\":125}",
            b"EXIT",
            br#"{"dst":1,"cmd":1,"pld":1}"#,
        ]
    ));
}

#[test]
fn object_framing_one_and_several_ids() {
    insta::assert_snapshot!(transcript(
        Framing::Object,
        &[
            br#"{"dst":1,"cmd":1,"pld":125}"#,
            b"  {\n \"pld\": [125, 1], \"cmd\": 1, \"dst\": 1\n}\r\n",
            b"EXIT"
        ]
    ));
}

#[test]
fn split_request_and_partial_exit() {
    insta::assert_snapshot!(transcript(
        Framing::Array,
        &[b"{\"dst\":1,", b"\"cmd\":1,\"pld\"", b":[1,2]}EX", b"IT"]
    ));
}

#[test]
fn unknown_command_and_undefined_ids_keep_the_session() {
    insta::assert_snapshot!(transcript(
        Framing::Array,
        &[
            br#"{"dst":2,"cmd":1,"pld":1}"#,
            br#"{"dst":1,"cmd":7,"pld":1}"#,
            br#"{"dst":1,"cmd":1,"pld":[1,99]}"#,
            br#"{"dst":1,"cmd":1,"pld":[]}"#,
            br#"{"dst":1,"cmd":1,"pld":1}"#,
        ]
    ));
}

#[test]
fn malformed_inputs_close_the_session() {
    let cases: [&[u8]; 9] = [
        b"hello",
        b"EXIF",
        b"[1,2,3]",
        br#"{"dst":1,"cmd":1,"pld":1,}"#,
        br#"{"dst":"1","cmd":1,"pld":1}"#,
        br#"{"dst":1,"cmd":1}"#,
        br#"{"dst":1,"cmd":1,"pld":-3}"#,
        br#"{"dst":1,"cmd":1,"pld":[1,"2"]}"#,
        b"\xff\xfe{}",
    ];
    let text: String = cases
        .iter()
        .map(|case| transcript(Framing::Array, &[case, br#"{"dst":1,"cmd":1,"pld":1}"#]))
        .collect::<Vec<_>>()
        .join("\n");
    insta::assert_snapshot!(text);
}

#[test]
fn oversized_input_closes_the_session() {
    let long = format!(
        "{{\"dst\":1,\"cmd\":1,\"pld\":[{}]}}",
        vec!["1"; 200].join(",")
    );
    let unterminated = format!("{{\"dst\":1,\"cmd\":1,\"pld\":\"{}", "x".repeat(300));
    insta::assert_snapshot!(format!(
        "{}\n{}",
        transcript(Framing::Array, &[long.as_bytes()]),
        transcript(
            Framing::Array,
            &[
                &unterminated.as_bytes()[..200],
                &unterminated.as_bytes()[200..]
            ]
        )
    ));
}

#[test]
fn too_many_ids_is_malformed() {
    use fake_robotat::protocol::{RequestError, RequestParser, MAX_IDS_PER_REQUEST};
    let ids = vec!["1"; MAX_IDS_PER_REQUEST + 1].join(",");
    let mut parser = RequestParser::new(64 * 1024);
    parser.feed(format!("{{\"dst\":1,\"cmd\":1,\"pld\":[{ids}]}}").as_bytes());
    assert!(
        matches!(parser.next_request(), Some(Err(RequestError::Malformed(m))) if m.to_string().contains("at most 256"))
    );
    assert_eq!(
        parser.next_request(),
        None,
        "a parser that failed ignores the rest"
    );
}

/// A stream of valid requests in every accepted form.
const STREAM: &[u8] = b"{\"dst\":1,\"cmd\":1,\"pld\":125}  {\"dst\": 1, \"cmd\": 1, \"pld\": [1, 2]}\n\
{\"pld\":[2,125,1],\"dst\":1,\"cmd\":1}{\"dst\":1,\"cmd\":1,\"pld\":[ 1 ] }\r\n{\"dst\":1,\"cmd\":1,\"pld\":2}EXIT";

fn replies(reads: &[&[u8]]) -> Vec<Outcome> {
    let (mut robotat, mut poses) = server(Framing::Object);
    let mut session = robotat.session();
    reads
        .iter()
        .flat_map(|bytes| {
            session.receive(&mut robotat, &mut poses, Duration::from_millis(3), bytes)
        })
        .collect()
}

proptest! {
    #[test]
    fn any_split_of_a_request_stream_gives_the_same_replies(mut cuts in proptest::collection::vec(0..STREAM.len(), 0..12)) {
        cuts.sort_unstable();
        cuts.dedup();
        let mut reads = Vec::new();
        let mut start = 0;
        for cut in cuts {
            reads.push(&STREAM[start..cut]);
            start = cut;
        }
        reads.push(&STREAM[start..]);
        let whole = replies(&[STREAM]);
        prop_assert_eq!(whole.len(), 6);
        prop_assert_eq!(replies(&reads), whole);
    }
}
