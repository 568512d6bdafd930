//! Which task holds the CPU of a running app, read from `/proc`: how the rig names a task that
//! never blocks (each task's thread carries its name).

use std::time::Duration;

/// The task that holds the CPU of a running app `pid`, read from `/proc`: the thread (named
/// after its task) found running most often over a few samples. `None` when no thread runs.
pub fn running_task(pid: u32) -> Option<String> {
    let mut seen: Vec<(String, u32)> = Vec::new();
    for _ in 0..5 {
        for name in running_threads(pid) {
            match seen.iter_mut().find(|(n, _)| *n == name) {
                Some((_, count)) => *count += 1,
                None => seen.push((name, 1)),
            }
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    seen.into_iter().max_by_key(|(_, c)| *c).map(|(n, _)| n)
}

fn running_threads(pid: u32) -> Vec<String> {
    let dir = format!("/proc/{pid}/task");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return Vec::new();
    };
    entries
        .flatten()
        .filter_map(|e| {
            let stat = std::fs::read_to_string(e.path().join("stat")).ok()?;
            // "tid (comm) S …": the state follows the last ')'
            let close = stat.rfind(')')?;
            let open = stat.find('(')?;
            let state = stat[close + 1..].trim_start().chars().next()?;
            (state == 'R').then(|| stat[open + 1..close].to_string())
        })
        .collect()
}
