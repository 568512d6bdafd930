//! The reference firmware's tracking figures on the rig (firmware/README.md, "Figures"): the
//! host-built firmware, a process on the real clock, against fake-3pi on a pty and fake-robotat
//! on loopback TCP, each controller on routes 1–3 fed at 0.7 m/s with vMax 0.7 m/s in the
//! field set-up (`route2.toml`). `cargo run -p rig-tests --example rig_tracking_table` (about
//! two minutes: the runs take the real-time turn, one at a time).

use hil_runner::{ClockKind, FirmwareTarget};
use rig_tests::{controllers, reference_firmware, scenario};

fn main() {
    let firmware = FirmwareTarget::Exec(format!("{} --quiet", reference_firmware().display()));
    for n in 1..=3 {
        for (name, kind, gains) in controllers() {
            let mut s = scenario("route2", &[]);
            s.file.route = format!("route{n}");
            s.file.firmware.controller = kind;
            s.file.firmware.pid = gains;
            let summary = {
                let _turn = realtime_turn::take();
                s.firmware(firmware.clone())
                    .clock(ClockKind::Real)
                    .run()
                    .unwrap_or_else(|e| panic!("route {n}, {name}: {e}"))
            };
            let e = summary.cross_track_error_m;
            println!(
                "rig route {n} {name:18} 0.7 m/s: max {:.3} m mean {:.3} m{}",
                e.max,
                e.mean,
                if summary.completed {
                    ""
                } else {
                    " (did not complete)"
                }
            );
        }
    }
}
