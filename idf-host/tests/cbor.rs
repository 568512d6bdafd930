//! The TinyCBOR subset: encoder output equal to minicbor's for the same values, TinyCBOR's
//! out-of-memory and item-count errors, and the parser on minicbor-encoded input.

mod common;

use std::io::Write;
use std::process::{Command, Stdio};

use minicbor::data::Tag;
use minicbor::Encoder;

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn encoded(
    f: impl FnOnce(
        &mut Encoder<Vec<u8>>,
    ) -> Result<(), minicbor::encode::Error<std::convert::Infallible>>,
) -> String {
    let mut e = Encoder::new(Vec::new());
    f(&mut e).expect("encode");
    hex(&e.into_writer())
}

/// Runs the cbor test app with `input` lines on stdin and returns its stdout lines.
fn run(input: &str) -> Vec<String> {
    let exe = common::build("cbor");
    let mut child = test_support::ChildGuard::spawn(
        Command::new(exe)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped()),
    )
    .expect("spawn");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().expect("run");
    assert!(out.status.success(), "{:?}", out.status);
    common::app_lines(
        String::from_utf8(out.stdout)
            .unwrap()
            .lines()
            .map(str::to_string)
            .collect(),
    )
}

fn line<'a>(lines: &'a [String], name: &str) -> &'a str {
    let prefix = format!("{name}:");
    lines
        .iter()
        .find_map(|l| l.strip_prefix(&prefix))
        .unwrap_or_else(|| panic!("no {name} in {lines:?}"))
}

#[test]
fn encoder_bytes_equal_minicbor() {
    let lines = run("");
    let wheels = encoded(|e| e.array(2)?.f32(123.5)?.f32(-42.25).map(drop));
    assert_eq!(line(&lines, "wheels"), wheels);
    assert_eq!(wheels.len(), 22, "the 11-byte wheel command");

    let uints = [
        0u64,
        23,
        24,
        255,
        256,
        65535,
        65536,
        4294967295,
        4294967296,
        u64::MAX,
    ];
    let expected = encoded(|e| {
        e.array(10)?;
        uints.iter().try_for_each(|&u| e.u64(u).map(drop))
    });
    assert_eq!(line(&lines, "uints"), expected);

    let ints = [-1i64, -24, -25, -256, -257, -65537, i64::MIN, 7];
    let expected = encoded(|e| {
        e.array(8)?;
        ints.iter().try_for_each(|&i| e.i64(i).map(drop))
    });
    assert_eq!(line(&lines, "ints"), expected);

    let expected = encoded(|e| {
        e.map(3)?
            .str("x")?
            .f64(1.5)?
            .str("ok")?
            .bool(true)?
            .str("no")?
            .bool(false)
            .map(drop)
    });
    assert_eq!(line(&lines, "map"), expected);

    let expected = encoded(|e| {
        e.begin_array()?
            .null()?
            .undefined()?
            .bytes(&[1, 2, 3])?
            .str("")?
            .f16(1.0)?;
        e.tag(Tag::new(1))?.u64(1_700_000_000)?.end().map(drop)
    });
    assert_eq!(line(&lines, "indefinite"), expected);

    assert_eq!(
        line(&lines, "text30"),
        encoded(|e| e.str(&"a".repeat(30)).map(drop))
    );
    assert!(
        lines.contains(&"overflow: out of memory, 2 more bytes needed".to_string()),
        "{lines:?}"
    );
    assert!(
        lines.contains(&"too few: CborErrorTooFewItems".to_string()),
        "{lines:?}"
    );
}

#[test]
fn parser_reads_what_minicbor_wrote() {
    let nested = encoded(|e| {
        e.map(4)?
            .str("a")?
            .array(5)?
            .u8(1)?
            .i8(-2)?
            .f32(3.5)?
            .f64(2.25)?
            .i64(-1_000_000_000_000)?;
        e.str("b")?.str("text")?;
        e.str("c")?.map(2)?.str("d")?.bool(true)?.str("e")?.null()?;
        e.str("s")?.begin_str()?.str("ab")?.str("cd")?.end()?;
        Ok(())
    });
    let indefinite = encoded(|e| {
        e.begin_array()?
            .bytes(&[0xde, 0xad])?
            .tag(Tag::new(1))?
            .u32(5)?
            .f16(-0.5)?
            .undefined()?
            .array(0)?
            .end()?;
        Ok(())
    });
    let truncated = &encoded(|e| e.array(3)?.u8(1)?.u8(2).map(drop));
    let lines = run(&format!("{nested}\n{indefinite}\n{truncated}\n"));
    let parsed: Vec<&str> = lines
        .iter()
        .filter_map(|l| l.strip_prefix("parsed:"))
        .collect();
    assert_eq!(
        parsed,
        [
            r#"{"a":[1,-2,3.5f,2.25,-1000000000000],"b":"text","c":{"d":true,"e":null},"s":"abcd"} end b="text""#,
            r#"[h'dead',1(5),-0.5h,undefined,[]] end"#,
            "[1,2 error",
        ]
    );
    assert_eq!(lines.last().map(String::as_str), Some("done"));
}
