//! The remote PC's wires on the virtual clock: its Robotat session in-process (replies
//! arrive when fake-robotat sends them), its commands straight into fake-3pi (the agent
//! port's bytes).

use std::time::Duration;

use fake_3pi::Fake3pi;
use fake_robotat::{Outcome, Robotat, Session};

use super::{Connection, PcWires};
use crate::model::link::InFlight;
use crate::model::plant::{counted, Plant};
use crate::model::step_events::note_outcome;
use crate::model::summary::MocapCounts;
use crate::model::trace::MocapRecord;
use crate::model::world::{Platform, Poses};

/// The PC's Robotat session, kept from step to step.
#[derive(Default)]
pub struct InProcessSession(Option<Session>);

impl InProcessSession {
    /// The wires on `plant` and the platform's Robotat for one poll, and the step's event log.
    pub fn wires<'a>(
        &'a mut self,
        plant: &'a mut Plant,
        platform: &'a mut Platform,
    ) -> (InProcessWires<'a>, &'a mut Vec<String>) {
        let Plant {
            robot,
            mocap_counts,
            step,
            ..
        } = plant;
        let wires = InProcessWires {
            robot,
            robotat: &mut platform.robotat,
            poses: &mut platform.poses,
            counts: mocap_counts,
            mocap: &mut step.mocap,
            session: &mut self.0,
        };
        (wires, &mut step.events)
    }
}

/// The plant's parts the PC talks to during one poll.
pub struct InProcessWires<'a> {
    robot: &'a mut Fake3pi,
    robotat: &'a mut Robotat,
    poses: &'a mut Poses,
    counts: &'a mut MocapCounts,
    mocap: &'a mut Vec<MocapRecord>,
    session: &'a mut Option<Session>,
}

impl PcWires for InProcessWires<'_> {
    fn ask(
        &mut self,
        now: Duration,
        request: &[u8],
        replies: &mut InFlight<Vec<u8>>,
        events: &mut Vec<String>,
    ) -> Connection {
        let session = self.session.get_or_insert_with(|| {
            let session = self.robotat.session();
            if let Some(greeting) = session.greeting() {
                // the server greets on accept, before the first reply
                replies.send(now, greeting.to_vec());
            }
            session
        });
        let poses = &mut *self.poses;
        let outcomes = counted(self.robotat, self.counts, |robotat| {
            session.receive(robotat, poses, now, request)
        });
        let mut lost = false;
        for outcome in outcomes {
            note_outcome(&outcome, now, self.mocap, events);
            match outcome {
                Outcome::Reply { send_at, bytes, .. } => replies.send(send_at.max(now), bytes),
                Outcome::Reset | Outcome::Close { .. } => lost = true,
                _ => {}
            }
        }
        if lost {
            *self.session = None;
            return Connection::Lost;
        }
        Connection::Open
    }

    fn receive(
        &mut self,
        _now: Duration,
        _replies: &mut InFlight<Vec<u8>>,
        _events: &mut Vec<String>,
    ) -> Connection {
        // replies were queued with their arrival when asked
        Connection::Open
    }

    fn command(&mut self, now: Duration, command: &[u8], _events: &mut Vec<String>) {
        self.robot.receive(now, command);
    }
}
