//! FreeRTOS software timers and esp_timer timers (tests/apps/timers): exact firing times on the
//! virtual clock, with the test as the rig moving the clock to each timeout the app names; and a
//! smoke test of the same app on the real clock: never early, late by at most
//! `common::LATE_TICKS` on a loaded host. The profiling dump of esp_timer
//! (tests/apps/timer_profiling, `CONFIG_ESP_TIMER_PROFILING`): exact counts on the virtual clock,
//! the calls' counts on the real clock, and the plain dump without the option.

mod common;

use std::path::Path;
use std::time::Duration;

use idf_host::vclock::TurnEnd;

const WALL_LIMIT: Option<Duration> = Some(Duration::from_secs(10));

/// Runs `app` on the virtual clock, delivering nothing, moving the clock to every timeout the app
/// names until it names none; returns its stdout lines and the instants the clock stopped at.
fn run_virtual(app: &str) -> (Vec<String>, Vec<Duration>) {
    run_virtual_exe(&common::build(app))
}

/// [`run_virtual`] of a built executable.
fn run_virtual_exe(exe: &Path) -> (Vec<String>, Vec<Duration>) {
    let (mut link, child) = common::rig::spawn_virtual_exe(exe);
    let mut instants = Vec::new();
    let mut turn = link.until_idle(WALL_LIMIT).unwrap();
    for _ in 0..100_000 {
        let next = match turn.end {
            TurnEnd::Idle {
                next_timeout: Some(t),
            } => t,
            TurnEnd::Idle { next_timeout: None } | TurnEnd::Closed => break,
            TurnEnd::TimedOut(limit) => panic!("the app kept the CPU for {limit:?}"),
        };
        instants.push(next);
        turn = link.resume(next, Vec::new(), WALL_LIMIT).unwrap();
    }
    drop(link);
    let out = child.wait_with_output().unwrap();
    let lines: Vec<String> = common::app_lines(
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .map(str::to_string)
            .collect(),
    );
    assert!(out.status.success(), "{:?}: {lines:#?}", out.status);
    (lines, instants)
}

#[test]
fn timers_fire_at_exact_instants_on_the_virtual_clock() {
    let (lines, instants) = run_virtual("timers");
    let expected = [
        // FreeRTOS: the start is a command; the service task (priority 1, like app_main) has not
        // processed it when xTimerStart returns
        "0 blink started, active 0",
        "10000 after the service task ran: active 1",
        "100000 blink 1 in Tmr Svc",
        "200000 blink 2 in Tmr Svc",
        // both due at tick 30: the one-shot was listed first (at tick 5), the reload at tick 20
        "300000 once expired",
        "300000 blink 3 in Tmr Svc",
        "350000 blink ran 3 times, active 0; once active 0",
        // started at tick 40 for 20 ticks, reset at tick 50: expires at 70
        "700000 pushed expired",
        // commands in order: the change of period (starting the dormant timer), the pended call
        "750000 pended call 7 in Tmr Svc",
        "800000 changed expired",
        "900000 periods: changed 5, expiry tick 80",
        "910000 freertos timers done",
        // esp_timer, to the microsecond
        "910000 create without callback: ESP_ERR_INVALID_ARG",
        "1000000 periodic started, active 1; again: ESP_ERR_INVALID_STATE; delete: ESP_ERR_INVALID_STATE",
        "1000333 one-shot fired in esp_timer",
        "1001500 periodic 1",
        "1003000 periodic 2",
        "1004500 periodic 3",
        "1006000 periodic 4",
        "1006000 stop from callback: ESP_OK",
        "1100000 after: periodic active 0, one-shot active 0, stop: ESP_ERR_INVALID_STATE",
        "1100000 restart unarmed: ESP_ERR_INVALID_STATE",
        // started at 1100000 for 50 ms, restarted 2 ms later for 5 ms
        "1107000 restarted fired in esp_timer",
        // one instant: the esp_timer task (22) before the priority-10 task
        "3000000 racer fired in esp_timer",
        "3000000 priority-10 task at tick 300",
        "4200000 steady: 100 calls, none early 1, last 0 us after due, worst 0 us late",
        "4200000 done",
    ];
    assert_eq!(lines, expected);
    // the clock stopped at the esp_timer alarms, between tick boundaries
    for us in [1_000_333u64, 1_001_500, 1_102_000, 1_107_000] {
        assert!(
            instants.contains(&Duration::from_micros(us)),
            "no stop at {us} us: {instants:?}"
        );
    }
}

#[test]
fn two_virtual_runs_are_identical() {
    assert_eq!(run_virtual("timers"), run_virtual("timers"));
}

/// The real clock: the same app, with its times allowed two ticks (20 ms) of lateness — a wake-up
/// on a loaded host can be late by a tick or two — and never earliness; the periodic esp_timer
/// stays drift-free (its 100th call within the same slack of due).
#[test]
fn timers_run_on_the_real_clock() {
    let _turn = realtime_turn::take();
    let exe = common::build("timers");
    let mut app = common::spawn(&exe, &[]);
    let t = Duration::from_secs(20);
    app.expect_line("steady:", t);
    let done = app.expect_line(" done", t);
    assert!(done.ends_with(" done"), "{done}");
    let body: Vec<(u64, String)> = app
        .seen
        .iter()
        .filter_map(|l| {
            let (time, text) = l.split_once(' ')?;
            Some((time.parse().ok()?, text.to_string()))
        })
        .collect();
    let at = |text: &str| -> u64 {
        body.iter()
            .find(|(_, l)| l == text)
            .unwrap_or_else(|| panic!("no line {text:?}: {:#?}", app.seen))
            .0
    };
    let tick = 10_000u64;
    let slack = u64::from(common::LATE_TICKS) * tick;
    // FreeRTOS timers expire at tick boundaries: k periods of 10 ticks after the tick of the
    // start (the tick the "started" line was printed in), never early, at most `slack` late
    let start_tick = at("blink started, active 0") / tick;
    for k in 1..=3u64 {
        let call = at(&format!("blink {k} in Tmr Svc"));
        let due = (start_tick + 10 * k) * tick;
        assert!(
            (due..=due + slack).contains(&call),
            "blink {k} at {call}, due {due}"
        );
    }
    let blink1 = at("blink 1 in Tmr Svc");
    assert!(at("after the service task ran: active 1") < blink1);
    // the periodic timer's k-th call is due at start + 1500 k µs (start: before the line saying it
    // started, which a loaded host may print late): calls in order, at most `slack` late ("never
    // early" is checked in the app, against the time read just before the start: the steady line)
    let started = at(
        "periodic started, active 1; again: ESP_ERR_INVALID_STATE; delete: ESP_ERR_INVALID_STATE",
    );
    let mut previous = 0;
    for k in 1..=4u64 {
        let call = at(&format!("periodic {k}"));
        assert!(
            call >= previous && call <= started + 1500 * k + slack,
            "periodic {k} at {call}, started {started}"
        );
        previous = call;
    }
    let restarted = at("restarted fired in esp_timer");
    let unarmed = at("restart unarmed: ESP_ERR_INVALID_STATE");
    assert!(
        (unarmed + 7000..=unarmed + 7000 + slack).contains(&restarted),
        "restart: {unarmed} .. {restarted}"
    );
    let racer = body
        .iter()
        .position(|(_, l)| l == "racer fired in esp_timer")
        .unwrap();
    let task = body
        .iter()
        .position(|(_, l)| l == "priority-10 task at tick 300")
        .unwrap();
    assert!(racer < task, "the esp_timer task outranks the task");
    let steady = body
        .iter()
        .find(|(_, l)| l.starts_with("steady:"))
        .unwrap()
        .1
        .clone();
    let words: Vec<&str> = steady.split_whitespace().collect();
    assert_eq!(
        &words[..6],
        ["steady:", "100", "calls,", "none", "early", "1,"]
    );
    let last_late: u64 = words[7].parse().unwrap();
    assert!(last_late <= slack, "drift: {steady}");
}

/// ESP-IDF 6.1's absolute starts (tests/apps/idf6, whose main/idf_component.yml says `idf: >=6.1`):
/// on the virtual clock each alarm comes at its µs, and the version the manifest selected is the
/// one the headers, `esp_get_idf_version` and CMake's `IDF_VER` say.
#[test]
fn idf_6_1_absolute_esp_timer_starts_fire_at_their_instants_on_the_virtual_clock() {
    let (mut lines, instants) = run_virtual("idf6");
    // ESP_RETURN_ON_FALSE's log names the function and its line in driver/uart.h
    let refused = lines.remove(2);
    assert!(
        refused.starts_with("E (0) uart: __uart_set_pin_invalid_args__(")
            && refused.ends_with(
                "): Invalid number of arguments to uart_set_pin(). Expected 5 or 7 arguments."
            ),
        "{refused}"
    );
    let expected = [
        "ESP_IDF_VERSION 6.1.0, at least 6.1: 1, esp_get_idf_version v6.1-hil, IDF_VER v6.1-hil (6.1)",
        "uart_set_pin: 5 args ESP_OK, 7 args ESP_OK",
        "uart_set_pin: 6 args ESP_FAIL",
        "100000 t0 100000",
        // ESP-IDF refuses an alarm more than the minimum period (50 µs) in the past
        "100000 once_at 51 us ago 258",
        // 50 µs ago is accepted and due at once: the esp_timer task (22) outranks app_main (1)
        "100000 late fired 0",
        "100000 once_at 50 us ago 0",
        "100000 once_at t0+23450 0",
        "100000 once_at again 259",
        "100000 periodic_at 10000 from t0+50000 0",
        "100000 restart_at unarmed 259",
        "100000 restart_at in the past 258",
        "100000 restart_at 20000 from t0+100000 0",
        "123450 once_at fired 0",
        "150000 periodic_at call 1",
        "160000 periodic_at call 2",
        "170000 periodic_at call 3",
        "200000 restarted_at call 1",
        "220000 restarted_at call 2",
        "300000 done 0",
    ];
    assert_eq!(lines, expected);
    for us in [123_450u64, 150_000, 200_000, 220_000] {
        assert!(
            instants.contains(&Duration::from_micros(us)),
            "no stop at {us} us: {instants:?}"
        );
    }
}

/// The same app on the real clock: every absolute alarm at or after its instant (from the `t0` the
/// app read), at most `common::LATE_TICKS` ticks late.
#[test]
fn idf_6_1_absolute_esp_timer_starts_run_on_the_real_clock() {
    let _turn = realtime_turn::take();
    let exe = common::build("idf6");
    let mut app = common::spawn(&exe, &[]);
    app.expect_line(" done 0", Duration::from_secs(20));
    let stamped: Vec<(u64, String)> = app
        .seen
        .iter()
        .filter_map(|l| {
            let (time, text) = l.split_once(' ')?;
            Some((time.parse().ok()?, text.to_string()))
        })
        .collect();
    let at = |text: &str| -> u64 {
        stamped
            .iter()
            .find(|(_, l)| l == text)
            .unwrap_or_else(|| panic!("no line {text:?}: {:#?}", app.seen))
            .0
    };
    let t0: u64 = stamped
        .iter()
        .find_map(|(_, l)| l.strip_prefix("t0 ")?.parse().ok())
        .unwrap();
    let slack = u64::from(common::LATE_TICKS) * 10_000;
    for (line, due) in [
        ("once_at fired 0", t0 + 23_450),
        ("periodic_at call 1", t0 + 50_000),
        ("periodic_at call 3", t0 + 70_000),
        ("restarted_at call 1", t0 + 100_000),
        ("restarted_at call 2", t0 + 120_000),
    ] {
        let call = at(line);
        assert!(
            (due..=due + slack).contains(&call),
            "{line} at {call}, due {due}"
        );
    }
}

/// The profiling dump's lines (tests/apps/timer_profiling): ESP-IDF's header, then one line per
/// timer, armed ones by alarm, then the unarmed ones newest first.
const PROFILING_HEADER: [&str; 2] = [
    "Timer stats:",
    "Name                  Period      Alarm         Times_armed   Times_trigg   Times_skip    Cb_exec_time",
];

#[test]
fn the_profiling_dump_counts_exactly_on_the_virtual_clock() {
    let (lines, _) = run_virtual("timer_profiling");
    let row = |name: &str, period: u64, alarm: u64, counts: [u64; 4]| {
        let [armed, triggered, skipped, run] = counts;
        format!(
            "{name:<20}  {period:<10}  {alarm:<12}  {armed:<12}  {triggered:<12}  {skipped:<12}  {run:<12}"
        )
    };
    let mut expected: Vec<String> = vec!["dump at 20000".into()];
    expected.extend(PROFILING_HEADER.map(String::from));
    expected.extend([
        // slow's callback (1000) held the task until tick 1 (10000): the skipper, 3000 late by
        // two periods, skipped 2 and went on from 13000; the periodic timer caught up (7000, 14000)
        row("periodic", 7000, 21000, [1, 2, 0, 0]),
        row("skipper", 3000, 22000, [1, 4, 2, 0]),
        row("slow", 0, 0, [1, 1, 0, 9000]),
        row("never", 0, 0, [0, 0, 0, 0]),
    ]);
    expected.push("dump at 30000".into());
    expected.extend(PROFILING_HEADER.map(String::from));
    expected.extend([
        // stopped and started again at 20000 (armed twice, skips reset); the skipper restarted
        // with 5000 (a restart is no arming): 25000, 30000 (before app_main at that instant);
        // "never" deleted
        row("periodic", 7000, 34000, [2, 3, 0, 0]),
        row("skipper", 5000, 35000, [1, 6, 2, 0]),
        row("slow", 0, 0, [1, 1, 0, 9000]),
    ]);
    expected.push("dump to NULL: ESP_OK".into());
    expected.push("done".into());
    let trimmed: Vec<String> = lines.iter().map(|l| l.trim_end().to_string()).collect();
    let expected: Vec<String> = expected.iter().map(|l| l.trim_end().to_string()).collect();
    assert_eq!(trimmed, expected);
}

#[test]
fn without_profiling_the_dump_lists_the_armed_timers_only() {
    let options = idf_host::BuildOptions {
        config: vec![("CONFIG_ESP_TIMER_PROFILING".into(), "n".into())],
    };
    let exe = idf_host::build_with(&common::app_dir("timer_profiling"), &options)
        .unwrap_or_else(|e| panic!("{e}"));
    let (lines, _) = run_virtual_exe(&exe);
    let trimmed: Vec<String> = lines.iter().map(|l| l.trim_end().to_string()).collect();
    assert_eq!(
        trimmed,
        [
            "dump at 20000",
            "Timer stats:",
            "Name                  Period      Alarm",
            "periodic              7000        21000",
            "skipper               3000        22000",
            "dump at 30000",
            "Timer stats:",
            "Name                  Period      Alarm",
            "periodic              7000        34000",
            "skipper               5000        35000",
            "dump to NULL: ESP_OK",
            "done",
        ]
    );
}

/// The real clock: the same counts of arming and of the one-shot, the armed timers (in alarm order,
/// which the host's lateness decides) before the unarmed ones newest first, the slow callback's run
/// time its wait for the next tick; the periodic timers' trigger counts depend on the host's
/// lateness and are only checked to have moved.
#[test]
fn the_profiling_dump_counts_on_the_real_clock() {
    let _turn = realtime_turn::take();
    let exe = common::build("timer_profiling");
    let mut app = common::spawn(&exe, &[]);
    app.expect_line("done", Duration::from_secs(20));
    let mut dumps: Vec<Vec<Vec<String>>> = Vec::new();
    for line in &app.seen {
        if line.starts_with("dump at ") {
            dumps.push(Vec::new());
        } else if ["periodic ", "skipper ", "slow ", "never "]
            .iter()
            .any(|n| line.starts_with(n))
        {
            let row = line.split_whitespace().map(String::from).collect();
            dumps.last_mut().expect("a row after a dump line").push(row);
        }
    }
    let names =
        |dump: &[Vec<String>]| -> Vec<String> { dump.iter().map(|r| r[0].clone()).collect() };
    assert_eq!(dumps.len(), 2, "{:#?}", app.seen);
    let (first, second) = (&dumps[0], &dumps[1]);
    let mut armed = names(&first[..2]);
    armed.sort();
    assert_eq!(armed, ["periodic", "skipper"], "{:#?}", app.seen);
    assert_eq!(names(&first[2..]), ["slow", "never"]);
    let mut armed = names(&second[..2]);
    armed.sort();
    assert_eq!(armed, ["periodic", "skipper"], "{:#?}", app.seen);
    assert_eq!(names(&second[2..]), ["slow"]);
    let row = |dump: &[Vec<String>], name: &str| -> Vec<u64> {
        let r = dump.iter().find(|r| r[0] == name).unwrap();
        r[1..].iter().map(|n| n.parse().unwrap()).collect()
    };
    // columns after the name: period, alarm, armed, triggered, skipped, callback time
    assert_eq!(row(first, "periodic")[2], 1);
    assert_eq!(row(second, "periodic")[2], 2);
    assert_eq!(row(first, "skipper")[2], 1);
    assert_eq!(
        row(second, "skipper")[..3],
        [5000, row(second, "skipper")[1], 1]
    );
    assert_eq!(row(first, "never"), [0, 0, 0, 0, 0, 0]);
    let slow = row(first, "slow");
    assert_eq!(slow[..5], [0, 0, 1, 1, 0], "{slow:?}");
    assert!(
        slow[5] >= 1000,
        "slow's callback waited for the next tick: {slow:?}"
    );
    assert!(row(first, "periodic")[3] >= 1 && row(first, "skipper")[3] >= 1);
    assert!(row(second, "periodic")[3] > row(first, "periodic")[3]);
    for header in PROFILING_HEADER {
        assert!(
            app.seen.iter().any(|l| l.trim_end() == header),
            "{header:?}"
        );
    }
}
