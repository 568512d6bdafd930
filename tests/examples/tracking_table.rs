//! The reference firmware's tracking figures on the virtual clock (firmware/README.md,
//! "Figures"): each controller on the S route with 0.30 m and 0.35 m curves at vMax 0.5, 0.7
//! and 1.0 m/s, and on routes 1–3 at vMax 0.5 and 0.7 m/s, every route fed at 0.7 m/s in the
//! field set-up (`route2.toml`). `cargo run -p rig-tests --example tracking_table` (seconds).

use hil_runner::{RunOutput, Scenario};
use rig_tests::{controllers, on_route, out_dir, s_curves, scenario};

/// Runs `s` with `controller` (a [`controllers`] entry) at vMax `v_max`, fed at 0.7 m/s.
fn run(
    mut s: Scenario,
    (_, kind, gains): (
        &str,
        robotat_firmware::ControllerKind,
        robotat_firmware::control::PidGains,
    ),
    v_max: f64,
) -> RunOutput {
    s.file.speed = v_max;
    s.file.feed_speed = Some(0.7);
    s.file.firmware.controller = kind;
    s.file.firmware.pid = gains;
    s.run_full().unwrap_or_else(|e| panic!("{}: {e}", s.name))
}

/// Max and mean cross-track error (m), and whether the robot reached the route's end.
fn figures(out: &RunOutput) -> String {
    let s = &out.summary;
    let e = s.cross_track_error_m;
    let end = if s.completed {
        ""
    } else {
        " (did not complete)"
    };
    format!("max {:.3} m mean {:.3} m{end}", e.max, e.mean)
}

fn main() {
    let dir = out_dir("tracking-table");
    for radius in [0.3, 0.35] {
        let route = s_curves(radius);
        let name = format!("s-curves-{radius:.2}");
        for controller in controllers() {
            for v_max in [0.5, 0.7, 1.0] {
                let s = on_route(scenario("route2", &[]), &route, &dir, &name);
                let out = run(s, controller, v_max);
                println!(
                    "S route, {radius:.2} m curves  {:18} vMax {v_max:.1}: {}",
                    controller.0,
                    figures(&out)
                );
            }
        }
    }
    for n in 1..=3 {
        let tightest = track::Route::builtin(n)
            .expect("routes 1–3")
            .tightest_radius()
            .0;
        for controller in controllers() {
            for v_max in [0.5, 0.7] {
                let mut s = scenario("route2", &[]);
                s.file.route = format!("route{n}");
                let out = run(s, controller, v_max);
                println!(
                    "route {n} (R {tightest:.2} m)         {:18} vMax {v_max:.1}: {}",
                    controller.0,
                    figures(&out)
                );
            }
        }
    }
}
