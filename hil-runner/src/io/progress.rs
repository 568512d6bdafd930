//! Progress of a run, on stderr: how far along the route the robot is, the
//! waypoints fed, the current and largest cross-track error and the verdict
//! so far (against `max_cross_track_m`).
//!
//! On a terminal it is a bar over the route's length (redrawn at most 10
//! times a second); off a terminal (CI logs) it is one status line every 5 s
//! of wall time: `route1: t=12.3 s, progress 45% (28/63 waypoints),
//! cross-track 0.021 m (max 0.040 m)`. Nothing is printed for runs shorter
//! than that, and nothing at all when progress is off (the library's
//! default; `hil-runner run -q`).
//!
//! The run loops call [`Progress::update`] with a [`Status`] at every step;
//! it costs a comparison unless something is drawn.

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

#[cfg(feature = "cli")]
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use track::Route;

use crate::model::world::PathSample;

/// Wall time between two status lines off a terminal.
pub const STATUS_EVERY: Duration = Duration::from_secs(5);
/// Wall time between two redraws of the terminal bar.
#[cfg(feature = "cli")]
const BAR_EVERY: Duration = Duration::from_millis(100);

/// Where a run is, as the loops know it.
#[derive(Clone, Copy, Debug)]
pub struct Status {
    /// Run time (simulated or elapsed).
    pub t: Duration,
    pub waypoints_sent: usize,
    /// The latest metrics sample (true position and its cross-track error).
    pub sample: Option<PathSample>,
}

enum Display {
    Off,
    #[cfg(feature = "cli")]
    Bar(ProgressBar),
    Lines(Box<dyn Write + Send>),
}

/// A run's progress display.
pub struct Progress {
    display: Display,
    name: String,
    points: Vec<track::Point>,
    /// Route length up to each point.
    along: Vec<f64>,
    max_limit: Option<f64>,
    max_error: f64,
    last_draw: Instant,
    every: Duration,
}

impl Progress {
    /// A display for the run of scenario `name` along `route`; a bar on a
    /// terminal, status lines otherwise, nothing unless `wanted`.
    pub fn new(wanted: bool, name: &str, route: &Route, max_limit: Option<f64>) -> Progress {
        let display = if !wanted {
            Display::Off
        } else if cfg!(feature = "cli") && std::io::stderr().is_terminal() {
            terminal_bar()
        } else {
            Display::Lines(Box::new(std::io::stderr()))
        };
        Progress::with_display(display, name, route, max_limit, Instant::now())
    }
}

/// The terminal bar (feature `cli`; without it, status lines).
#[cfg(feature = "cli")]
fn terminal_bar() -> Display {
    let bar = ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::stderr_with_hz(10));
    if let Ok(style) = ProgressStyle::with_template("{spinner} {bar:30} {percent:>3}% {msg}") {
        bar.set_style(style);
    }
    Display::Bar(bar)
}

#[cfg(not(feature = "cli"))]
fn terminal_bar() -> Display {
    Display::Lines(Box::new(std::io::stderr()))
}

impl Progress {
    fn with_display(
        display: Display,
        name: &str,
        route: &Route,
        max_limit: Option<f64>,
        now: Instant,
    ) -> Progress {
        let points = route.points.clone();
        let mut along = Vec::with_capacity(points.len());
        let mut total = 0.0;
        for (i, p) in points.iter().enumerate() {
            if i > 0 {
                total += (p.x - points[i - 1].x).hypot(p.y - points[i - 1].y);
            }
            along.push(total);
        }
        let every = match display {
            #[cfg(feature = "cli")]
            Display::Bar(_) => BAR_EVERY,
            _ => STATUS_EVERY,
        };
        Progress {
            display,
            name: name.to_string(),
            points,
            along,
            max_limit,
            max_error: 0.0,
            last_draw: now,
            every,
        }
    }

    /// The run reached `status`.
    pub fn update(&mut self, status: &Status) {
        if matches!(self.display, Display::Off) {
            return;
        }
        self.update_at(status, Instant::now());
    }

    fn update_at(&mut self, status: &Status, now: Instant) {
        if let Some(s) = status.sample {
            self.max_error = self.max_error.max(s.cross_track_m);
        }
        if now.duration_since(self.last_draw) < self.every {
            return;
        }
        self.last_draw = now;
        let fraction = self.fraction(status);
        let error = status
            .sample
            .map_or_else(|| "–".to_string(), |s| format!("{:.3} m", s.cross_track_m));
        let verdict = match self.max_limit {
            Some(limit) if self.max_error > limit => format!(", over max_cross_track_m {limit}"),
            Some(_) => ", within limits so far".to_string(),
            None => String::new(),
        };
        let text = format!(
            "t={:.1} s, progress {:.0}% ({}/{} waypoints), cross-track {error} (max {:.3} m){verdict}",
            status.t.as_secs_f64(),
            fraction * 100.0,
            status.waypoints_sent,
            self.points.len(),
            self.max_error
        );
        match &mut self.display {
            Display::Off => {}
            #[cfg(feature = "cli")]
            Display::Bar(bar) => {
                bar.set_position((fraction * 1000.0) as u64);
                bar.set_message(text);
            }
            Display::Lines(out) => {
                let _ = writeln!(out, "{}: {text}", self.name);
            }
        }
    }

    /// How far along the route the robot is, 0..=1: the route length up to
    /// the route point nearest to it, among those fed so far.
    fn fraction(&self, status: &Status) -> f64 {
        let total = self.along.last().copied().unwrap_or(0.0);
        let Some(s) = status.sample else {
            return 0.0;
        };
        let fed = status.waypoints_sent.clamp(1, self.points.len());
        let nearest = self.points[..fed]
            .iter()
            .enumerate()
            .min_by(|(_, a), (_, b)| {
                let da = (a.x - s.x).hypot(a.y - s.y);
                let db = (b.x - s.x).hypot(b.y - s.y);
                da.total_cmp(&db)
            })
            .map_or(0, |(i, _)| i);
        if total > 0.0 {
            self.along[nearest] / total
        } else {
            0.0
        }
    }

    pub fn finish(&self) {
        #[cfg(feature = "cli")]
        if let Display::Bar(bar) = &self.display {
            bar.finish_and_clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};

    #[derive(Clone, Default)]
    struct Sink(Arc<Mutex<Vec<u8>>>);
    impl Write for Sink {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(b);
            Ok(b.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn off_a_terminal_one_line_every_5_s_of_wall_time() {
        let route = Route::builtin(1).unwrap();
        let sink = Sink::default();
        let t0 = Instant::now();
        let mut p = Progress::with_display(
            Display::Lines(Box::new(sink.clone())),
            "route1",
            &route,
            Some(0.1),
            t0,
        );
        let half = route.points.len() / 2;
        let at = |i: usize, err: f64| Status {
            t: Duration::from_secs_f64(i as f64 * 0.2),
            waypoints_sent: i + 1,
            sample: Some(PathSample {
                t: 0.0,
                x: route.points[i].x,
                y: route.points[i].y,
                cross_track_m: err,
            }),
        };
        p.update_at(&at(1, 0.02), t0 + Duration::from_secs(1));
        p.update_at(&at(2, 0.15), t0 + Duration::from_secs(4));
        assert!(sink.0.lock().unwrap().is_empty(), "nothing before 5 s");
        p.update_at(&at(half, 0.03), t0 + Duration::from_secs(5));
        p.update_at(&at(half + 1, 0.03), t0 + Duration::from_secs(7));
        let text = String::from_utf8(sink.0.lock().unwrap().clone()).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 1, "{text}");
        assert!(lines[0].starts_with("route1: t="), "{text}");
        assert!(lines[0].contains(&format!("({}/{} waypoints)", half + 1, route.points.len())));
        assert!(
            lines[0].contains("cross-track 0.030 m (max 0.150 m), over max_cross_track_m 0.1"),
            "{text}"
        );
        let percent: f64 = lines[0]
            .split("progress ")
            .nth(1)
            .and_then(|r| r.split('%').next())
            .and_then(|n| n.parse().ok())
            .unwrap();
        assert!(
            (40.0..=60.0).contains(&percent),
            "half the route: {percent}"
        );
        p.update_at(
            &at(route.points.len() - 1, 0.01),
            t0 + Duration::from_secs(10),
        );
        let text = String::from_utf8(sink.0.lock().unwrap().clone()).unwrap();
        assert!(
            text.lines().nth(1).unwrap().contains("progress 100%"),
            "{text}"
        );
    }
}
