//! Cost of one mocap frame for a fleet: 20 bodies asked for in one request, each new frame, with
//! occlusion by the other bodies off and on (and with the identity swap fault on too). The
//! bodies stand 0.11 m apart in a 5 × 4 block in the middle of the platform, across the lateral
//! cameras' lines of sight: most occluders pass the cheap rejection there, the worst case.
//! At 180 Hz a frame lasts 5.56 ms.
//!
//! `cargo bench -p fake-robotat --bench fleet`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use fake_robotat::{
    AgentConfig, Motion, PlanarPose, Robotat, RobotatConfig, RobotatFaults, ScriptedPoses,
};

const BODIES: u32 = 20;

fn fleet(occlusion: bool, faults: RobotatFaults) -> (Robotat, ScriptedPoses) {
    let mut config = RobotatConfig {
        faults,
        ..RobotatConfig::default()
    };
    config.mocap.occlusion = occlusion;
    let mut poses = ScriptedPoses::new();
    for id in 1..=BODIES {
        config.mocap.agents.push(AgentConfig {
            id,
            ..AgentConfig::default()
        });
        let (column, row) = ((id - 1) % 5, (id - 1) / 5);
        poses.insert(
            id,
            Motion::Static(PlanarPose {
                x: -0.22 + 0.11 * column as f64,
                y: -0.165 + 0.11 * row as f64,
                yaw: 0.3 * id as f64,
            }),
        );
    }
    (Robotat::new(config, 1).expect("valid config"), poses)
}

fn frames(c: &mut Criterion) {
    let ids: Vec<String> = (1..=BODIES).map(|id| id.to_string()).collect();
    let request = format!(r#"{{"dst":1,"cmd":1,"pld":[{}]}}"#, ids.join(","));
    let swaps = RobotatFaults {
        swap_within_m: 0.15,
        swap_probability: 0.01,
        ..RobotatFaults::default()
    };
    let mut group = c.benchmark_group("fleet frame, 20 bodies");
    for (name, occlusion, faults) in [
        ("occlusion off", false, RobotatFaults::default()),
        ("occlusion on", true, RobotatFaults::default()),
        ("occlusion and swaps on", true, swaps),
    ] {
        let (mut robotat, mut poses) = fleet(occlusion, faults);
        let mut session = robotat.session();
        let mut frame = 0u64;
        group.bench_function(name, |b| {
            b.iter(|| {
                frame += 1;
                let now = Duration::from_secs_f64(frame as f64 / 180.0 + 0.001);
                black_box(session.receive(&mut robotat, &mut poses, now, request.as_bytes()))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, frames);
criterion_main!(benches);
