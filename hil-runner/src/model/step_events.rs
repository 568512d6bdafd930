//! What a step's parts said, as the trace records it on either clock: fake-3pi's device
//! events (the wheel command it accepted, its odometry lines, the rest as events), what
//! became of each pose request at fake-robotat, and counters diffed into events (the
//! reference firmware's own, fake-robotat's server's). The virtual-clock loop
//! ([`crate::drive::sim`]) and the real-time one ([`crate::drive::realtime`]) both translate here.

use fake_3pi::DeviceEvent;
use fake_robotat::Outcome;
use robotat_firmware::FirmwareState;

use crate::model::trace::{MocapBody, MocapRecord, UntrackedSent};

/// How a counter's growth becomes events.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tally {
    /// One event for each count.
    Each,
    /// One event a step, however many were counted.
    Once,
}

/// The events counters stand for: each `(was, is, event)` whose counter grew adds `event`
/// once, or once per count.
pub fn counter_events(changes: &[(u64, u64, &str)], tally: Tally, log: &mut Vec<String>) {
    for &(was, is, event) in changes {
        let n = match tally {
            Tally::Each => is.saturating_sub(was),
            Tally::Once => u64::from(is > was),
        };
        log.extend((0..n).map(|_| event.to_string()));
    }
}

/// What the reference firmware counted during a step, one event per kind.
pub fn firmware_events(before: &FirmwareState, after: &FirmwareState, log: &mut Vec<String>) {
    let changes = [
        (
            before.mocap.timeouts,
            after.mocap.timeouts,
            "firmware: pose reply timed out",
        ),
        (
            before.mocap.malformed,
            after.mocap.malformed,
            "firmware: malformed pose reply",
        ),
        (
            before.mocap.heading_resets,
            after.mocap.heading_resets,
            "firmware: heading reset to the mocap heading",
        ),
        (
            before.mocap.untracked,
            after.mocap.untracked,
            "firmware: untracked pose skipped",
        ),
        (
            before.mocap.frozen,
            after.mocap.frozen,
            "firmware: frozen pose skipped",
        ),
        (
            before.serial.bad_reports,
            after.serial.bad_reports,
            "firmware: bad odometry report",
        ),
        (
            before.links.bad_waypoints,
            after.links.bad_waypoints,
            "firmware: bad waypoint",
        ),
    ];
    counter_events(&changes, Tally::Once, log);
    // car-following: when a hold begins, changes whom it is for, and ends
    let agent = |s: &FirmwareState| s.holding_for.map(|h| (h.agent, h.reason));
    if agent(before) != agent(after) {
        match &after.holding_for {
            Some(hold) => log.push(format!("firmware: {hold}")),
            None => log.push("firmware: driving on".into()),
        }
    }
}

/// What the Robotat server counted since the last look, one event per count (the server
/// answers on its own thread on the real clock, so the trace sees its counters only).
pub fn robotat_events(
    was: &fake_robotat::Counters,
    is: &fake_robotat::Counters,
    log: &mut Vec<String>,
) {
    let changes = [
        (was.sessions, is.sessions, "robotat: client connected"),
        (
            was.slow_clients,
            is.slow_clients,
            "robotat: client not reading, dropped",
        ),
        (
            was.refused,
            is.refused,
            "robotat: connection refused (cap reached or out of descriptors)",
        ),
        (
            was.timed_out,
            is.timed_out,
            "robotat: idle client timed out",
        ),
        (
            was.evicted,
            is.evicted,
            "robotat: idle client closed to make room",
        ),
    ];
    counter_events(&changes, Tally::Each, log);
}

/// Sorts fake-3pi's events: returns the last wheel command accepted and
/// logs everything else but the (separately traced) reports.
pub fn device_events(events: Vec<DeviceEvent>, log: &mut Vec<String>) -> Option<[f32; 2]> {
    let mut wheel = None;
    for event in events {
        match event {
            DeviceEvent::CommandAccepted { command, .. } => {
                wheel = Some([command.left_rpm, command.right_rpm])
            }
            DeviceEvent::Report { .. } => {}
            other => log.push(format!("3pi: {other:?}")),
        }
    }
    wheel
}

/// When fake-3pi took each wheel command among `events` (s, its own clock).
pub fn command_times(events: &[DeviceEvent]) -> impl Iterator<Item = f64> + '_ {
    events.iter().filter_map(|e| match e {
        DeviceEvent::CommandAccepted { at, .. } => Some(at.as_secs_f64()),
        _ => None,
    })
}

/// The odometry lines fake-3pi sent during a step, as the trace records them.
pub fn report_lines(events: &[DeviceEvent]) -> Option<String> {
    let lines: String = events
        .iter()
        .filter_map(|e| match e {
            DeviceEvent::Report { line, .. } => Some(line.as_str()),
            _ => None,
        })
        .collect();
    (!lines.is_empty()).then_some(lines)
}

/// What became of one pose request that arrived at `at`, as the trace records it on either
/// clock: a mocap record (reply with its latency, dropped, stalled, untracked) and events.
pub fn note_outcome(
    outcome: &Outcome,
    at: std::time::Duration,
    mocap: &mut Vec<MocapRecord>,
    events: &mut Vec<String>,
) {
    match outcome {
        Outcome::Reply {
            send_at, samples, ..
        } => {
            let bodies = samples
                .iter()
                .map(|s| MocapBody {
                    id: s.id,
                    tracked: s.tracked,
                    pose: s.pose,
                    untracked_sent: (!s.tracked).then(|| {
                        if s.pose.iter().all(|v| *v == 0.0) {
                            UntrackedSent::Zeros
                        } else {
                            UntrackedSent::Frozen
                        }
                    }),
                })
                .collect();
            mocap.push(MocapRecord::Reply {
                bodies,
                latency_s: send_at.saturating_sub(at).as_secs_f64(),
                request_link_s: None,
                reply_link_s: None,
            });
        }
        Outcome::Dropped { ids } => {
            events.push(format!("robotat: reply dropped {ids:?}"));
            mocap.push(MocapRecord::Dropped { ids: ids.clone() });
        }
        Outcome::Stalled { ids } => {
            events.push(format!("robotat: stalled, no reply {ids:?}"));
            mocap.push(MocapRecord::Stalled { ids: ids.clone() });
        }
        Outcome::Ignored { dst, cmd } => {
            events.push(format!("robotat: ignored dst {dst} cmd {cmd}"));
        }
        Outcome::Silent { ids } => {
            events.push(format!("robotat: untracked, no reply {ids:?}"));
            mocap.push(MocapRecord::Untracked { ids: ids.clone() });
        }
        Outcome::Reset => events.push("robotat: connection reset".into()),
        Outcome::Close { reason } => {
            events.push(format!("robotat: connection closed ({reason:?})"))
        }
    }
}

/// A robot whose request names another robot's rigid body but not its own steers by that
/// robot's pose (a firmware built with the wrong agent id): the event that says so, from the
/// step's mocap records; `others` are the other robots' (rigid body, name).
pub fn asked_for_another_body(
    own: u32,
    others: &[(u32, String)],
    mocap: &[MocapRecord],
) -> Option<String> {
    mocap.iter().find_map(|record| {
        let MocapRecord::Reply { bodies, .. } = record else {
            return None;
        };
        if bodies.iter().any(|b| b.id == own) {
            return None;
        }
        let (agent, name) = others
            .iter()
            .find(|(agent, _)| bodies.iter().any(|b| b.id == *agent))?;
        Some(format!(
            "robotat: asked for rigid body {agent} ({name}'s), not its own {own}: check the \
             firmware's agent id"
        ))
    })
}

/// Whether one of the step's replies carried body `own`.
pub fn replied_with(own: u32, mocap: &[MocapRecord]) -> bool {
    mocap.iter().any(|record| {
        matches!(record, MocapRecord::Reply { bodies, .. } if bodies.iter().any(|b| b.id == own))
    })
}

/// A parked robot's one event, at the start: where it stands (so its body is in the trace).
pub fn parked_event(start: fake_3pi::TruePose) -> String {
    format!(
        "parked: no firmware, standing at ({:.3}, {:.3}) as an obstacle",
        start.x, start.y
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counters_become_events_once_or_per_count() {
        let changes = [(1, 3, "a"), (4, 4, "b"), (5, 2, "c"), (0, 1, "d")];
        let mut each = Vec::new();
        counter_events(&changes, Tally::Each, &mut each);
        assert_eq!(each, ["a", "a", "d"]);
        let mut once = Vec::new();
        counter_events(&changes, Tally::Once, &mut once);
        assert_eq!(once, ["a", "d"]);
    }

    #[test]
    fn server_counters_name_what_happened() {
        let was = fake_robotat::Counters::default();
        let is = fake_robotat::Counters {
            sessions: 2,
            timed_out: 1,
            ..Default::default()
        };
        let mut log = Vec::new();
        robotat_events(&was, &is, &mut log);
        assert_eq!(
            log,
            [
                "robotat: client connected",
                "robotat: client connected",
                "robotat: idle client timed out"
            ]
        );
    }
}
