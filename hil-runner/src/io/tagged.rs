//! Finding a firmware's descendants without a cgroup: the fallback of
//! [`crate::io::process`] where cgroups are not writable. The runner is a child subreaper,
//! so orphans stay in its tree, and each firmware's environment carries a tag
//! ([`TAG_ENV`]) that its descendants inherit; a descendant is a live process with the tag
//! whose parent chain leads to the runner. One that clears its environment (`env -i`) or
//! leaves the runner's tree is not found: said in the README.

/// The environment variable that marks a run's processes (and everything
/// they start that keeps its environment), so the runner can tell its descendants from
/// another run's where there is no cgroup to tell.
pub const TAG_ENV: &str = "HIL_RUNNER_FIRMWARE_TAG";

/// Makes the runner a child subreaper: orphaned descendants (a `setsid` daemon, a child
/// that outlives its parent) are re-parented to it instead of init, so they stay in its tree
/// to be found by their tag and reaped. The fallback where there are no cgroups.
pub fn set_subreaper() {
    // SAFETY: prctl with these arguments only sets a flag of this process.
    unsafe {
        libc::prctl(libc::PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0);
    }
}

/// Live (not zombie) processes carrying `tag` that descend from `me`.
pub fn tagged_descendants(me: i32, tag: &str) -> Vec<i32> {
    let mut found = Vec::new();
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return found;
    };
    for entry in dir.flatten() {
        let Some(pid) = entry
            .file_name()
            .to_str()
            .and_then(|s| s.parse::<i32>().ok())
        else {
            continue;
        };
        if pid == me || !matches!(proc_stat(pid), Some((state, _)) if state != 'Z') {
            continue;
        }
        if has_tag(pid, tag) && descends_from(pid, me) {
            found.push(pid);
        }
    }
    found
}

/// State letter and parent pid of `pid`, from /proc/PID/stat.
pub fn proc_stat(pid: i32) -> Option<(char, i32)> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name is in parentheses and may hold spaces: parse after the last ')'.
    let rest = &text[text.rfind(')')? + 1..];
    let mut fields = rest.split_whitespace();
    let state = fields.next()?.chars().next()?;
    let ppid = fields.next()?.parse().ok()?;
    Some((state, ppid))
}

fn has_tag(pid: i32, tag: &str) -> bool {
    let Ok(env) = std::fs::read(format!("/proc/{pid}/environ")) else {
        return false;
    };
    let want = format!("{TAG_ENV}={tag}");
    env.split(|b| *b == 0).any(|var| var == want.as_bytes())
}

/// Whether `ancestor` is on `pid`'s parent chain (bounded walk).
fn descends_from(pid: i32, ancestor: i32) -> bool {
    let mut p = pid;
    for _ in 0..64 {
        match proc_stat(p) {
            Some((_, ppid)) if ppid == ancestor => return true,
            Some((_, ppid)) if ppid > 1 => p = ppid,
            _ => return false,
        }
    }
    false
}
