//! Fuzz target: arbitrary bytes, split into reads at arbitrary points, through a whole server
//! session and the connection's request parser. Nothing may panic, the parser's buffer stays
//! within its cap, a session that closed stays closed and replies are arrays. (The request
//! framing and decoding alone are fuzzed in robot-wire/fuzz, `robotat_request`.)
#![no_main]

use std::time::Duration;

use fake_robotat::protocol::RequestParser;
use fake_robotat::{AgentConfig, Motion, Outcome, PlanarPose, Robotat, RobotatConfig, ScriptedPoses};
use libfuzzer_sys::fuzz_target;

const CAP: usize = 1024;

fuzz_target!(|data: &[u8]| {
    let Some((&split, bytes)) = data.split_first() else { return };
    let chunk = usize::from(split % 64) + 1;

    let mut parser = RequestParser::new(CAP);
    for read in bytes.chunks(chunk) {
        parser.feed(read);
        while parser.next_request().is_some() {}
        assert!(parser.buffered() <= CAP + chunk, "parser holds {} bytes", parser.buffered());
    }

    let mut config = RobotatConfig { max_request_bytes: CAP, ..RobotatConfig::default() };
    config.mocap.agents.push(AgentConfig { id: 1, ..AgentConfig::default() });
    let mut robotat = Robotat::new(config, 0).expect("valid config");
    let mut poses = ScriptedPoses::new();
    poses.insert(1, Motion::Static(PlanarPose { x: 0.1, y: 0.2, yaw: 0.3 }));
    let mut session = robotat.session();
    let mut ended = false;
    for (k, read) in bytes.chunks(chunk).enumerate() {
        let outcomes = session.receive(&mut robotat, &mut poses, Duration::from_millis(k as u64), read);
        assert!(!(ended && !outcomes.is_empty()), "a closed session answered");
        ended |= outcomes.iter().any(|o| matches!(o, Outcome::Close { .. } | Outcome::Reset));
        for outcome in outcomes {
            if let Outcome::Reply { bytes, .. } = outcome {
                assert!(bytes.first() == Some(&b'[') && bytes.last() == Some(&b']'), "reply is not an array");
            }
        }
    }
});
