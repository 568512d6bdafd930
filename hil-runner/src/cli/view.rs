//! `hil-runner view RUN_DIR`: a recorded run served with play, pause, speed and seek.

use std::path::PathBuf;

use super::say;

/// `hil-runner view RUN_DIR`: serves the recorded run until a signal.
pub(super) fn view_recorded(dir: PathBuf, bind: String) -> Result<i32, String> {
    let recording = crate::out::view::replay::Recording::load(&dir, &crate::io::input::read_input)?;
    let source = crate::out::view::server::Source::Replay {
        recording: recording.to_json().into(),
        report: recording.report.clone().map(Into::into),
    };
    crate::io::signals::install();
    let server = crate::out::view::server::ViewServer::start(&bind, &recording.scene, source)?;
    say(format!("view on {}", server.url()));
    say(format!(
        "{}: {} frames over {:.1} s; Ctrl-C stops",
        dir.display(),
        recording.frames.len(),
        recording.summary.duration_s
    ));
    while crate::io::signals::interrupted().is_none() {
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    server.stop();
    Ok(0)
}
