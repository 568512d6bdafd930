//! esp_console with a REPL on the console (tests/apps/console): commands with argtable3 tables,
//! esp_console_run, split_argv, the help command, the GPIO-matrix calls recorded; on the virtual
//! clock with stdin on /dev/null (as the rig starts an app) the REPL reads EOF and ends with one
//! line, at the instant linenoiseProbe's 500 ms end; on the real clock a pty as the console (as
//! pytest-embedded-hil's service gives it) runs typed lines as commands.

mod common;

use std::io::{Read, Write};
use std::process::Command;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use test_support::ChildGuard;

/// The lines the app prints before its REPL reads anything, on either clock.
const BEFORE_THE_REPL: &[&str] = &[
    // linenoiseProbe's device status request, unanswered
    "\u{1b}[5nregister with a space: ESP_ERR_INVALID_ARG",
    "split 4: [say] [hello world] [a b] [\"q]",
    "sum 42",
    "run add: ESP_OK ret 0",
    "run nonesuch: ESP_ERR_NOT_FOUND",
    "run empty: ESP_ERR_INVALID_ARG",
    "hint of add: <a> <b>",
    "matrix: GPIO5 driven by signal 17, U1RXD from GPIO4, U2RXD from GPIO-1",
    "",
    "Type 'help' to get the list of commands.",
    "Use UP/DOWN arrows to navigate through command history.",
    "Press TAB when typing command name to auto-complete.",
    "",
    "Your terminal application does not support escape sequences.",
    "",
    "Line editing and history features are disabled.",
    "",
    "On Windows, try using Putty instead.",
];

#[test]
fn the_repl_ends_quietly_at_the_end_of_stdin_on_the_virtual_clock() {
    let rig = common::rig::ScriptedRig::start("console", Vec::new());
    let (lines, _) = rig.run_to_exit();
    let lines: Vec<String> = lines
        .iter()
        .map(|l| l.trim_end_matches('\r').to_string())
        .collect();
    let mut expected: Vec<String> = BEFORE_THE_REPL.iter().map(|l| l.to_string()).collect();
    expected.extend([
        // the dumb prompt, EOF, linenoise's newline; the probe waited 50 × 10 ms
        "esp> ".to_string(),
        "I (500) console.repl: stdin ended (EOF): the REPL task ends".to_string(),
        "start again: ESP_ERR_INVALID_STATE".to_string(),
        "I (500) main_task: Returned from app_main()".to_string(),
    ]);
    assert_eq!(common::after_start(lines), expected);
}

/// The far end of the app's console pty: what it printed so far, and waits for more.
struct Console {
    master: std::fs::File,
    bytes: mpsc::Receiver<Vec<u8>>,
    seen: String,
}

impl Console {
    /// Waits until the output after what earlier calls consumed contains `needle`; consumes and
    /// returns it up to the needle's end.
    fn expect(&mut self, needle: &str, timeout: Duration) -> String {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(at) = self.seen.find(needle) {
                return self.seen.drain(..at + needle.len()).collect();
            }
            let left = deadline.saturating_duration_since(Instant::now());
            match self.bytes.recv_timeout(left) {
                Ok(chunk) => self.seen.push_str(&String::from_utf8_lossy(&chunk)),
                Err(_) => panic!("no {needle:?} within {timeout:?}; output:\n{}", self.seen),
            }
        }
    }

    fn type_line(&mut self, line: &str) {
        self.master
            .write_all(format!("{line}\n").as_bytes())
            .unwrap();
    }
}

#[test]
fn typed_lines_run_as_commands_on_the_real_clock() {
    let _turn = realtime_turn::take();
    let exe = common::build("console");
    let pty = common::pty();
    let slave = || {
        std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .open(&pty.path)
            .unwrap()
    };
    let mut cmd = Command::new(exe);
    cmd.stdin(slave()).stdout(slave()).stderr(slave());
    let _app = ChildGuard::spawn(&mut cmd).unwrap();
    drop(cmd);
    let mut reader = pty.master.try_clone().unwrap();
    let (tx, bytes) = mpsc::channel();
    std::thread::spawn(move || {
        let mut buf = [0u8; 4096];
        while let Ok(n) = reader.read(&mut buf) {
            if n == 0 || tx.send(buf[..n].to_vec()).is_err() {
                break;
            }
        }
    });
    let mut console = Console {
        master: pty.master.try_clone().unwrap(),
        bytes,
        seen: String::new(),
    };
    let t = Duration::from_secs(10);
    console.expect("hint of add: <a> <b>", t);
    console.expect("On Windows, try using Putty instead.", t);
    console.expect("esp> ", t);
    // dumb mode echoes each character; the command's output follows the line
    console.type_line("echo -u hi there");
    console.expect("echo -u hi there\nHI THERE\nesp> ", t);
    console.type_line("add 1");
    console.expect("add: missing option <b>", t);
    console.type_line("add 3 4");
    console.expect("sum 7", t);
    console.type_line("counted");
    console.expect("context calls 1", t);
    console.type_line("counted");
    console.expect("context calls 2", t);
    console.type_line("fails");
    console.expect(
        "Command returned non-zero error code: 0x104 (ESP_ERR_INVALID_SIZE)",
        t,
    );
    console.type_line("bogus");
    console.expect("Unrecognized command", t);
    console.type_line("help echo");
    console.expect(
        "echo  [-u] <word> [<word>]...\n  Print the words\n        <word>  words to print\n   -u, --upper  in capitals",
        t,
    );
    console.expect("esp> ", t);
    // "fails" has no help text: help lists the others only
    console.type_line("help");
    let listing = console.expect("counted  (no arguments)\n  Count the calls\n\nesp> ", t);
    for command in ["help  [<string>]", "add  <a> <b>", "echo  [-u] <word>"] {
        assert!(listing.contains(command), "{command:?} in {listing}");
    }
    assert!(!listing.contains("fails"), "{listing}");
}
