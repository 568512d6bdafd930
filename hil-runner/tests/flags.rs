//! Every numeric flag is checked like a scenario value (finite, in its documented range): a
//! value outside is a usage error, exit 2, naming the flag and its range — before anything
//! runs, never a panic. Each row is a case a hostile user tried.

mod common;
use common::{hil_runner, scratch};

#[test]
fn out_of_range_flags_exit_2_naming_the_flag_and_its_range() {
    let out = scratch("flags");
    let dir = out.to_str().unwrap();
    let scenario = "fixtures/scenarios/route1.toml";
    let search = "fixtures/demos/search-route1.toml";
    let cases: &[(&[&str], &str, &str)] = &[
        // (arguments, the flag named, the range named)
        (
            &[
                "run",
                scenario,
                "--view",
                "127.0.0.1:0",
                "--view-speed",
                "1e-300",
            ],
            "--view-speed",
            "[0.01, 10000]",
        ),
        (
            &[
                "run",
                scenario,
                "--view",
                "127.0.0.1:0",
                "--view-speed",
                "1e-10",
            ],
            "--view-speed",
            "[0.01, 10000]",
        ),
        (
            &[
                "run",
                scenario,
                "--view",
                "127.0.0.1:0",
                "--view-speed",
                "NaN",
            ],
            "--view-speed",
            "[0.01, 10000]",
        ),
        (
            &[
                "run",
                scenario,
                "--view",
                "127.0.0.1:0",
                "--view-speed",
                "inf",
            ],
            "--view-speed",
            "[0.01, 10000]",
        ),
        (&["run", scenario, "--jobs", "0"], "--jobs", "from 1 to 256"),
        (
            &["run", scenario, "--jobs", "257"],
            "--jobs",
            "from 1 to 256",
        ),
        (
            &["search", search, "--out", dir, "--budget", "0"],
            "--budget",
            "from 1 to 10000000",
        ),
        (
            &["search", search, "--out", dir, "--jobs", "0"],
            "--jobs",
            "from 1 to 256",
        ),
        (
            &["search", search, "--out", dir, "--time", "0"],
            "--time",
            "(0, 86400] s",
        ),
        (
            &["search", search, "--out", dir, "--time", "1e300"],
            "--time",
            "(0, 86400] s",
        ),
        (
            &["search", search, "--out", dir, "--seed", "1.5"],
            "--seed",
            "invalid value",
        ),
        (
            &["route", "--from", "0,0", "--to", "1,1", "--spacing", "0"],
            "--spacing",
            "[0.01, 1] m",
        ),
        (
            &["map", "--out", dir, "--cell", "1e-9"],
            "--cell",
            "[0.01, 1] m",
        ),
        (
            &["bench", "check", "--wait-s", "601"],
            "--wait-s",
            "(0, 600] s",
        ),
        (
            &[
                "compare",
                scenario,
                "--firmware",
                "reference",
                "--clock",
                "real",
                "--repeat",
                "0",
                "--out",
                dir,
            ],
            "--repeat",
            "from 1 to 100",
        ),
        (
            &[
                "compare",
                scenario,
                "--firmware",
                "reference",
                "--clock",
                "real",
                "--repeat",
                "101",
                "--out",
                dir,
            ],
            "--repeat",
            "from 1 to 100",
        ),
    ];
    for (args, flag, range) in cases {
        let o = hil_runner(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(flag) && err.contains(range), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    assert!(
        !out.join("summary.json").exists()
            && !out.join("search.jsonl").exists()
            && !out.join("compare.json").exists(),
        "nothing ran"
    );
}

#[test]
fn a_flag_at_the_end_of_its_range_is_taken() {
    let out = scratch("flags-edge");
    let o = hil_runner(&[
        "route",
        "--from",
        "0,0",
        "--to",
        "0.5,0.5",
        "--spacing",
        "1",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = hil_runner(&[
        "search",
        "fixtures/demos/search-route1.toml",
        "--budget",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        matches!(o.status.code(), Some(0 | 1)),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let log = std::fs::read_to_string(out.join("search.jsonl")).unwrap();
    assert_eq!(
        log.lines().filter(|l| l.contains("\"search\"")).count(),
        1,
        "{log}"
    );
}
