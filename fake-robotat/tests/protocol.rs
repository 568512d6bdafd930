//! Protocol transcripts (request bytes → reply bytes) for both framings and every kind of
//! bad input, and the property that how a request stream is split into reads does not matter.

use std::time::Duration;

use fake_robotat::{
    AgentConfig, CloseReason, Counters, Framing, LatencyProfile, MocapNoise, Motion, Outcome,
    PlanarPose, Robotat, RobotatConfig, ScriptedPoses,
};
use proptest::prelude::*;

fn server(framing: Framing) -> (Robotat, ScriptedPoses) {
    let mut config = RobotatConfig {
        framing,
        ..RobotatConfig::default()
    };
    config.mocap.noise = MocapNoise::OFF;
    // replies at their request's instant: the lab's latency (the default) is lab2026.rs's subject
    config.faults.latency_profile = LatencyProfile::None;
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

/// A session fed one read every 100 ms: each read with what the core made of it, and the
/// counters at the end.
struct Transcript {
    reads: Vec<(Vec<u8>, Vec<Outcome>)>,
    counters: Counters,
}

/// Feeds each chunk as one read, the i-th at 100·i ms.
fn transcript(framing: Framing, reads: &[&[u8]]) -> Transcript {
    let (mut robotat, mut poses) = server(framing);
    let mut session = robotat.session();
    let reads = reads
        .iter()
        .enumerate()
        .map(|(i, bytes)| {
            let now = Duration::from_millis(100 * i as u64);
            let outcomes = session.receive(&mut robotat, &mut poses, now, bytes);
            (bytes.to_vec(), outcomes)
        })
        .collect();
    Transcript {
        reads,
        counters: robotat.counters(),
    }
}

impl Transcript {
    /// What happened, one line per read (`>`) and per outcome (`<` a reply, `=` the rest).
    fn render(&self) -> String {
        let mut out = String::new();
        for (bytes, outcomes) in &self.reads {
            out.push_str(&format!("> {}\n", String::from_utf8_lossy(bytes)));
            for outcome in outcomes {
                let line = match outcome {
                    Outcome::Reply { bytes, send_at, .. } => {
                        format!(
                            "< {} (at {} ms)",
                            String::from_utf8_lossy(bytes),
                            send_at.as_millis()
                        )
                    }
                    other => format!("= {other:?}"),
                };
                out.push_str(&line);
                out.push('\n');
            }
        }
        out.push_str(&format!("counters: {:?}\n", self.counters));
        out
    }

    /// The replies: (read index, send time in ms, the numbers sent).
    fn replies(&self) -> Vec<(usize, u128, Vec<f64>)> {
        self.reads
            .iter()
            .enumerate()
            .flat_map(|(i, (_, outcomes))| {
                outcomes.iter().filter_map(move |o| match o {
                    Outcome::Reply { bytes, send_at, .. } => {
                        Some((i, send_at.as_millis(), numbers(bytes)))
                    }
                    _ => None,
                })
            })
            .collect()
    }

    /// Every outcome that is not a reply, with the read it came from.
    fn others(&self) -> Vec<(usize, &Outcome)> {
        self.reads
            .iter()
            .enumerate()
            .flat_map(|(i, (_, outcomes))| {
                outcomes
                    .iter()
                    .filter(|o| !matches!(o, Outcome::Reply { .. }))
                    .map(move |o| (i, o))
            })
            .collect()
    }
}

/// The numbers of a reply, in either framing.
fn numbers(reply: &[u8]) -> Vec<f64> {
    let value: serde_json::Value = serde_json::from_slice(reply).expect("a reply is JSON");
    let array = value.get("data").unwrap_or(&value);
    array
        .as_array()
        .expect("an array of numbers")
        .iter()
        .map(|n| n.as_f64().expect("a number"))
        .collect()
}

/// Body `id`'s seven numbers as the scripted pose gives them: x, y, marker height, and the
/// rotation by the yaw about z.
fn body(id: u32) -> [f64; 7] {
    let (x, y, yaw_deg): (f64, f64, f64) = match id {
        1 => (0.5, -0.25, 30.0),
        2 => (-1.2, 1.0, -135.0),
        125 => (0.0, 0.0, 0.0),
        _ => return RobotatConfig::default().mocap.never_tracked.row(),
    };
    let half = yaw_deg.to_radians() / 2.0;
    let z = AgentConfig::default().marker_height_m;
    [x, y, z, half.cos(), 0.0, 0.0, half.sin()]
}

/// `got` holds the bodies `ids`, in order, to the reply's six decimals.
fn holds(got: &[f64], ids: &[u32]) -> bool {
    let want: Vec<f64> = ids.iter().flat_map(|id| body(*id)).collect();
    got.len() == want.len() && got.iter().zip(&want).all(|(g, w)| (g - w).abs() < 1e-6)
}

#[test]
fn array_framing_one_and_several_ids() {
    let t = transcript(
        Framing::Array,
        &[
            br#"{"dst":1,"cmd":1,"pld":1}"#,
            br#"{"dst": 1, "cmd": 1, "pld": [1, 2, 125]}"#,
            b"{\"dst\":1,\"cmd\":1,\"pld\":[2]}{\"dst\":1,\"cmd\":1,\"pld\":125}",
            b"EXIT",
            br#"{"dst":1,"cmd":1,"pld":1}"#,
        ],
    );
    insta::assert_snapshot!(t.render());
    // one reply a request, sent as it arrives, with the bodies asked for in order; two
    // requests in one read get two replies; nothing after EXIT
    let r = t.replies();
    let at: Vec<(usize, u128)> = r.iter().map(|(i, ms, _)| (*i, *ms)).collect();
    assert_eq!(at, [(0, 0), (1, 100), (2, 200), (2, 200)]);
    for ((_, _, got), ids) in r.iter().zip([&[1][..], &[1, 2, 125], &[2], &[125]]) {
        assert!(holds(got, ids), "{ids:?}: {got:?}");
    }
    assert!(matches!(
        t.others()[..],
        [(
            3,
            Outcome::Close {
                reason: CloseReason::Exit
            }
        )]
    ));
    let c = t.counters;
    assert_eq!((c.requests, c.replies, c.exits), (4, 4, 1));
}

#[test]
fn object_framing_one_and_several_ids() {
    let t = transcript(
        Framing::Object,
        &[
            br#"{"dst":1,"cmd":1,"pld":125}"#,
            b"  {\n \"pld\": [125, 1], \"cmd\": 1, \"dst\": 1\n}\r\n",
            b"EXIT",
        ],
    );
    insta::assert_snapshot!(t.render());
    // `{"data":[…]}` around the numbers; white space and key order do not matter
    for (_, bytes, _) in t.reads.iter().flat_map(|(_, o)| o).filter_map(|o| match o {
        Outcome::Reply {
            send_at,
            bytes,
            samples,
        } => Some((send_at, bytes, samples)),
        _ => None,
    }) {
        assert!(bytes.starts_with(b"{\"data\":[") && bytes.ends_with(b"]}"));
    }
    let r = t.replies();
    assert_eq!(r.len(), 2);
    assert!(holds(&r[0].2, &[125]) && holds(&r[1].2, &[125, 1]), "{r:?}");
    assert_eq!((t.counters.requests, t.counters.exits), (2, 1));
}

#[test]
fn split_request_and_partial_exit() {
    let t = transcript(
        Framing::Array,
        &[b"{\"dst\":1,", b"\"cmd\":1,\"pld\"", b":[1,2]}EX", b"IT"],
    );
    insta::assert_snapshot!(t.render());
    // answered once the request is whole (the third read), EXIT once its last letters arrive
    let r = t.replies();
    assert_eq!(r.len(), 1);
    assert_eq!((r[0].0, r[0].1), (2, 200));
    assert!(holds(&r[0].2, &[1, 2]), "{r:?}");
    assert!(matches!(
        t.others()[..],
        [(
            3,
            Outcome::Close {
                reason: CloseReason::Exit
            }
        )]
    ));
}

#[test]
fn unknown_command_and_undefined_ids_keep_the_session() {
    let t = transcript(
        Framing::Array,
        &[
            br#"{"dst":2,"cmd":1,"pld":1}"#,
            br#"{"dst":1,"cmd":7,"pld":1}"#,
            br#"{"dst":1,"cmd":1,"pld":[1,99]}"#,
            br#"{"dst":1,"cmd":1,"pld":[]}"#,
            br#"{"dst":1,"cmd":1,"pld":1}"#,
        ],
    );
    insta::assert_snapshot!(t.render());
    // other commands are ignored, not answered, and the session goes on
    assert!(matches!(
        t.others()[..],
        [
            (0, Outcome::Ignored { dst: 2, cmd: 1 }),
            (1, Outcome::Ignored { dst: 1, cmd: 7 })
        ]
    ));
    // an undefined id is the never-tracked row (the lab's identity) in its place; no ids, an
    // empty reply
    let r = t.replies();
    let reads: Vec<usize> = r.iter().map(|(i, _, _)| *i).collect();
    assert_eq!(reads, [2, 3, 4]);
    assert!(holds(&r[0].2, &[1, 99]) && r[1].2.is_empty() && holds(&r[2].2, &[1]));
    let c = t.counters;
    assert_eq!((c.unknown_commands, c.undefined_ids, c.requests), (2, 1, 3));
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
    let transcripts: Vec<Transcript> = cases
        .iter()
        .map(|case| transcript(Framing::Array, &[case, br#"{"dst":1,"cmd":1,"pld":1}"#]))
        .collect();
    let text: String = transcripts
        .iter()
        .map(Transcript::render)
        .collect::<Vec<_>>()
        .join("\n");
    insta::assert_snapshot!(text);
    // each closes the session at once, saying why; the good request after it is not answered
    for (case, t) in cases.iter().zip(&transcripts) {
        let closed = matches!(
            t.others()[..],
            [(
                0,
                Outcome::Close {
                    reason: CloseReason::Malformed(_)
                }
            )]
        );
        assert!(closed, "{:?}", String::from_utf8_lossy(case));
        assert!(t.replies().is_empty());
        assert_eq!((t.counters.malformed, t.counters.requests), (1, 0));
    }
}

#[test]
fn oversized_input_closes_the_session() {
    let long = format!(
        "{{\"dst\":1,\"cmd\":1,\"pld\":[{}]}}",
        vec!["1"; 200].join(",")
    );
    let unterminated = format!("{{\"dst\":1,\"cmd\":1,\"pld\":\"{}", "x".repeat(300));
    let whole = transcript(Framing::Array, &[long.as_bytes()]);
    let halves = transcript(
        Framing::Array,
        &[
            &unterminated.as_bytes()[..200],
            &unterminated.as_bytes()[200..],
        ],
    );
    insta::assert_snapshot!(format!("{}\n{}", whole.render(), halves.render()));
    // past max_request_bytes (256) without a whole request: closed, naming the size, once the
    // limit is crossed (the halves: at the second read)
    for (t, read, bytes) in [(&whole, 0, long.len()), (&halves, 1, unterminated.len())] {
        let others = t.others();
        let [(
            at,
            Outcome::Close {
                reason: CloseReason::Oversized { bytes: b },
            },
        )] = others[..]
        else {
            panic!("{others:?}");
        };
        assert_eq!((at, *b), (read, bytes));
        assert!(*b > 256);
        assert_eq!((t.counters.oversized, t.counters.requests), (1, 0));
    }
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
