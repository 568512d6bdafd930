//! The run's result in words: the one summary line, the assertion lines and
//! the verdict line the CLI prints and JUnit's `<system-out>` carries.

use crate::model::summary::{AssertionResult, Summary};

/// `scenario: firmware in T s (wall W s): cross-track max …, mean …, p95 …; N waypoints, …`.
pub fn summary_line(summary: &Summary) -> String {
    let e = &summary.cross_track_error_m;
    format!(
        "{}: {} in {:.1} s (wall {:.2} s): cross-track max {:.3} m, mean {:.3} m, p95 {:.3} m; {} waypoints, {} lane departures, completed: {}",
        summary.scenario,
        summary.firmware,
        summary.duration_s,
        summary.wall_s,
        e.max,
        e.mean,
        e.p95,
        summary.waypoints_sent,
        summary.lane_departures,
        summary.completed
    )
}

/// With several robots, a line per robot and one for the world:
/// `  robot ana (agent 1): passed — cross-track max …, mean …; completed: true` and
/// `  world: closest 0.012 m (ana–beto at 4.2 s), 1 near miss, 0 collisions`.
pub fn fleet_lines(summary: &Summary) -> Vec<String> {
    let mut lines: Vec<String> = summary
        .robots
        .iter()
        .map(|r| {
            let e = &r.cross_track_error_m;
            let mut line = format!(
                "  robot {} (agent {}, {}): {} — cross-track max {:.3} m, mean {:.3} m; completed: {}",
                r.robot.as_deref().unwrap_or("?"),
                r.agent.unwrap_or(0),
                r.firmware,
                crate::model::verdict::verdict_name(r.verdict),
                e.max,
                e.mean,
                r.completed
            );
            if r.verdict != crate::model::verdict::Verdict::Passed {
                line.push_str(&format!(" ({})", r.cause));
            }
            line
        })
        .collect();
    if let Some(w) = &summary.world {
        lines.push(format!("  world: {}", world_words(w)));
    }
    lines
}

/// The world's figures in words: `closest 0.012 m (ana–beto at 4.2 s, (0.10, 0.40)), 1 near
/// miss, 0 collisions` (the console and report.html say it alike).
pub fn world_words(w: &crate::model::bodies::WorldFigures) -> String {
    let closest = match &w.min_separation {
        Some(s) => format!(
            "closest {:.3} m ({}–{} at {:.1} s, ({:.2}, {:.2}))",
            s.gap_m, s.robots[0], s.robots[1], s.t, s.x, s.y
        ),
        None => "one robot".into(),
    };
    format!(
        "{closest}, {} near miss{}, {} collision{}",
        w.near_misses,
        if w.near_misses == 1 { "" } else { "es" },
        w.collisions,
        if w.collisions == 1 { "" } else { "s" },
    )
}

/// `  ok   name: value (limit limit)` or `  FAIL …`; a console assertion adds what it found.
pub fn assertion_line(a: &AssertionResult) -> String {
    let mut line = format!(
        "  {} {}: {:.4} (limit {:.4})",
        if a.ok { "ok  " } else { "FAIL" },
        a.name,
        a.value,
        a.limit
    );
    if let Some(detail) = &a.detail {
        line.push_str(" — ");
        line.push_str(detail);
    }
    line
}

/// `  verdict: lost — off the route by more than 0.50 m from t = 4.0 s …` (the time said once:
/// ` at t = 4.0 s` before the dash when the cause does not say it).
pub fn verdict_line(summary: &Summary) -> String {
    format!(
        "  verdict: {}{} — {}",
        crate::model::verdict::verdict_name(summary.verdict),
        verdict_at(summary),
        summary.cause
    )
}

/// ` at t = 4.0 s`, the verdict's time, unless its cause already says it.
pub fn verdict_at(summary: &Summary) -> String {
    let at = format!("t = {:.1} s", summary.verdict_at_s);
    if summary.cause.contains(&at) {
        String::new()
    } else {
        format!(" at {at}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_verdicts_time_is_said_once() {
        let mut s: Summary =
            serde_json::from_str(include_str!("../../tests/data/summary.json")).unwrap();
        s.verdict = crate::model::verdict::Verdict::Lost;
        s.verdict_at_s = 4.0;
        s.cause = "off the route by more than 0.50 m from t = 4.0 s and not back within 5 s".into();
        assert_eq!(
            verdict_line(&s),
            "  verdict: lost — off the route by more than 0.50 m from t = 4.0 s and not back within 5 s"
        );
        s.cause = "assertion completed failed".into();
        assert_eq!(
            verdict_line(&s),
            "  verdict: lost at t = 4.0 s — assertion completed failed"
        );
    }
}
