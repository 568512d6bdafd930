//! `run --view`: the live view of a run's one scenario in the browser — its server, the feed
//! the run loop fills, and the end shown to every browser before the view stops.

use std::io::Write;

use super::jobs::{Ended, Job};
use super::say;
use crate::model::target::ClockKind;

/// A live view of the one run: its server and feed.
pub(super) struct LiveView {
    server: crate::out::view::server::ViewServer,
    feed: std::sync::Arc<crate::out::view::LiveFeed>,
}

/// Starts the view of `jobs`' one scenario at `bind` and sets the run to feed it.
pub(super) fn start_live_view(
    jobs: &mut [Job],
    bind: &str,
    speed: f64,
) -> Result<LiveView, String> {
    let [job] = jobs else {
        return Err("--view watches one scenario; name one".into());
    };
    let scenario = job.scenario.as_ref().map_err(Clone::clone)?;
    let setup = crate::model::setup::Setup::resolve(scenario).map_err(|e| e.to_string())?;
    let clock = scenario.effective_clock();
    let title = format!(
        "{} · {} · {clock} clock · network {} · seed {}",
        job.name,
        scenario.target(),
        crate::model::setup::network_name(scenario.target(), &setup),
        setup.seed
    );
    let mut scene = crate::out::view::Scene::of_setup(title, &setup, "live");
    scene.max_cross_track_m = scenario.file.assertions.max_cross_track_m;
    let feed = crate::out::view::LiveFeed::new();
    let pace = (clock == ClockKind::Virtual).then_some(speed);
    let observer =
        crate::out::view::live_observer(feed.clone(), setup.route.clone(), setup.agent, pace);
    let scene = serde_json::to_string(&scene).map_err(|e| format!("view scene: {e}"))?;
    let server = crate::out::view::server::ViewServer::start(
        bind,
        scene,
        crate::out::view::server::Source::Live(feed.clone()),
    )?;
    say(format!("view on {}", server.url()));
    job.scenario = Ok(scenario.clone().observe(observer));
    Ok(LiveView { server, feed })
}

impl LiveView {
    /// Shows the run's end to every browser (up to 2 s for them to read it), then stops; with
    /// `keep`, serves the finished run until a signal first.
    pub(super) fn finish(self, job: &Job, ended: Option<&Ended>, keep: bool) {
        use std::sync::atomic::Ordering;
        let end = match ended {
            Some(Ended::Ran(summary)) => {
                let report = job.out.join("report.html");
                crate::out::view::RunEnd::of_summary(summary, Some(report.display().to_string()))
            }
            Some(Ended::Unavailable(e)) | Some(Ended::Error(e)) => crate::out::view::RunEnd {
                verdict: "not run".into(),
                at_s: 0.0,
                cause: e.clone(),
                passed: false,
                warnings: Vec::new(),
                report: None,
            },
            None => crate::out::view::RunEnd {
                verdict: "interrupted".into(),
                at_s: 0.0,
                cause: "interrupted before it started".into(),
                passed: false,
                warnings: Vec::new(),
                report: None,
            },
        };
        // served from now on: the page links it once the run is over
        let report = end.report.as_ref().and_then(|path| {
            crate::io::input::read_input(
                std::path::Path::new(path),
                crate::model::setup::InputKind::Report,
            )
            .ok()
        });
        self.feed.finish(&end, report);
        self.feed.wait_delivered(std::time::Duration::from_secs(2));
        if keep && crate::io::signals::interrupted().is_none() {
            say(format!(
                "view: the run is over; {} serves it until Ctrl-C",
                self.server.url()
            ));
            while crate::io::signals::interrupted().is_none() {
                std::thread::sleep(std::time::Duration::from_millis(100));
            }
        }
        let _ = writeln!(
            std::io::stderr(),
            "view: {} frames, {} browser(s) connected, {} frames dropped for slow browsers",
            self.feed.frames.load(Ordering::Relaxed),
            self.feed.connected.load(Ordering::Relaxed),
            self.feed.dropped.load(Ordering::Relaxed)
        );
        self.server.stop();
    }
}
