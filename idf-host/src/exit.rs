//! Describing how a host-built app ended (exit status or signal, e.g. a segfault) and how to
//! attach a debugger to it.

use std::path::Path;
use std::process::ExitStatus;

/// Name and meaning of a fatal signal number, e.g. 11 → ("SIGSEGV", "segmentation fault").
pub fn signal_name(signal: i32) -> Option<(&'static str, &'static str)> {
    Some(match signal {
        1 => ("SIGHUP", "hangup"),
        2 => ("SIGINT", "interrupt"),
        3 => ("SIGQUIT", "quit"),
        4 => ("SIGILL", "illegal instruction"),
        5 => ("SIGTRAP", "trace/breakpoint trap"),
        6 => ("SIGABRT", "aborted"),
        7 => ("SIGBUS", "bus error"),
        8 => ("SIGFPE", "arithmetic exception"),
        9 => ("SIGKILL", "killed"),
        11 => ("SIGSEGV", "segmentation fault"),
        13 => ("SIGPIPE", "broken pipe"),
        14 => ("SIGALRM", "alarm clock"),
        15 => ("SIGTERM", "terminated"),
        _ => return None,
    })
}

/// "exited with status 1", "killed by signal 11 (SIGSEGV, segmentation fault)".
pub fn describe_exit(status: ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    if let Some(code) = status.code() {
        return format!("exited with status {code}");
    }
    match status.signal() {
        Some(sig) => match signal_name(sig) {
            Some((name, meaning)) => format!("killed by signal {sig} ({name}, {meaning})"),
            None => format!("killed by signal {sig}"),
        },
        None => "ended".to_string(),
    }
}

/// How to attach gdb to a running app (the build has debug info).
pub fn gdb_hint(exe: &Path, pid: u32) -> String {
    format!(
        "attach with: gdb -p {pid} {} (if ptrace is restricted: sudo, or echo 0 | sudo tee /proc/sys/kernel/yama/ptrace_scope); \
         `thread apply all bt` shows every FreeRTOS task",
        exe.display()
    )
}
