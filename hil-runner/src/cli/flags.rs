//! The command line's numeric flags, checked like scenario values: every one finite and in a
//! documented range (the README's flags table), one rule for every subcommand. A value out of
//! its range is a usage error (exit 2) whose message names the flag and the range.

use std::ops::RangeInclusive;

/// One numeric flag and the values it takes.
pub(super) struct FlagRange {
    pub(super) flag: &'static str,
    pub(super) range: RangeInclusive<f64>,
    /// Whether the lower end itself is refused (`(0, 600]`).
    pub(super) open_below: bool,
    pub(super) unit: &'static str,
}

/// `run --view-speed X`: how many times as fast as the wall clock a viewed virtual-clock run
/// goes.
pub(super) const VIEW_SPEED: FlagRange = closed("--view-speed", 0.01, 10_000.0, "");
/// `run --jobs N`, `search --jobs N`: runs at a time.
pub(super) const JOBS: FlagRange = closed("--jobs", 1.0, 256.0, "");
/// `run --seeds A..B|S,S,…`: how many seeds one sweep runs (per scenario).
pub(super) const SEEDS: FlagRange = closed("--seeds", 1.0, 100_000.0, "");
/// `compare --repeat N`: runs of each firmware on the real clock.
pub(super) const REPEAT: FlagRange = closed("--repeat", 1.0, 100.0, "");
/// `search --budget N`: runs to try.
pub(super) const BUDGET: FlagRange = closed("--budget", 1.0, 10_000_000.0, "");
/// `search --time S`: wall time to search for.
pub(super) const TIME_S: FlagRange = above_zero("--time", 86_400.0, " s");
/// `bench check --wait-s S`: how long to wait for a wheel command.
pub(super) const WAIT_S: FlagRange = above_zero("--wait-s", 600.0, " s");
/// `run --realtime-priority N`, `compare --realtime-priority N`: `SCHED_FIFO`'s priorities.
pub(super) const REALTIME_PRIORITY: FlagRange = closed(
    "--realtime-priority",
    1.0,
    crate::model::host::MAX_REALTIME_PRIORITY as f64,
    "",
);
/// `route --spacing M`: the route's point spacing.
pub(super) const SPACING_M: FlagRange = closed("--spacing", 0.01, 1.0, " m");
/// `map --cell M`: the visibility map's cell size.
pub(super) const CELL_M: FlagRange = closed("--cell", 0.01, 1.0, " m");

const fn closed(flag: &'static str, lo: f64, hi: f64, unit: &'static str) -> FlagRange {
    FlagRange {
        flag,
        range: lo..=hi,
        open_below: false,
        unit,
    }
}

const fn above_zero(flag: &'static str, hi: f64, unit: &'static str) -> FlagRange {
    FlagRange {
        flag,
        range: 0.0..=hi,
        open_below: true,
        unit,
    }
}

impl FlagRange {
    /// `value` if it is in range, else the message.
    pub(super) fn check(&self, value: f64) -> Result<f64, String> {
        let (lo, hi) = (*self.range.start(), *self.range.end());
        let inside =
            value.is_finite() && self.range.contains(&value) && !(self.open_below && value == lo);
        if inside {
            Ok(value)
        } else {
            Err(format!("{} {value}: {}", self.flag, self.describe(lo, hi)))
        }
    }

    /// A whole number in range.
    pub(super) fn check_count(&self, value: u64) -> Result<usize, String> {
        self.check(value as f64)
            .map(|v| v as usize)
            .map_err(|_| format!("{} {value}: {}", self.flag, self.describe_counts()))
    }

    fn describe(&self, lo: f64, hi: f64) -> String {
        let open = if self.open_below { "(" } else { "[" };
        format!("must be a number in {open}{lo}, {hi}]{}", self.unit)
    }

    fn describe_counts(&self) -> String {
        format!(
            "must be a whole number from {} to {}",
            self.range.start(),
            self.range.end()
        )
    }
}

/// Clap's parser for a number flag in `range`: the message says the range.
pub(super) fn number(range: &'static FlagRange) -> impl Fn(&str) -> Result<f64, String> + Clone {
    move |s: &str| {
        let v: f64 = s.trim().parse().map_err(|_| {
            format!(
                "`{s}` is not a number; {}",
                range.describe(*range.range.start(), *range.range.end())
            )
        })?;
        range
            .check(v)
            .map_err(|e| e.split_once(": ").map_or(e.clone(), |(_, m)| m.to_string()))
    }
}

/// Clap's parser for a whole-number flag in `range`.
pub(super) fn count(range: &'static FlagRange) -> impl Fn(&str) -> Result<usize, String> + Clone {
    move |s: &str| {
        let v: u64 = s
            .trim()
            .parse()
            .map_err(|_| format!("`{s}` is not a whole number; {}", range.describe_counts()))?;
        range.check_count(v).map_err(|_| range.describe_counts())
    }
}

/// `--realtime-priority N|off`: `None` is `off` (the host's normal scheduling).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct RealtimePriority(pub(super) Option<u8>);

/// Clap's parser for `--realtime-priority N|off`: `off`, else a whole priority in
/// [`REALTIME_PRIORITY`].
pub(super) fn realtime_priority(s: &str) -> Result<RealtimePriority, String> {
    if s.trim() == "off" {
        return Ok(RealtimePriority(None));
    }
    let parse = count(&REALTIME_PRIORITY);
    parse(s)
        .map(|p| RealtimePriority(Some(p as u8)))
        .map_err(|e| format!("{e}, or off"))
}

/// Clap's parser for `--shard I/N` (`run`, `search`): whole numbers 1 ≤ I ≤ N ≤ 1000.
pub(super) fn shard(s: &str) -> Result<crate::model::shard::Shard, String> {
    crate::model::shard::Shard::parse(s)
}

/// The seeds of `run --seeds`, in the order given.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) struct SeedList(pub(super) Vec<u64>);

/// Clap's parser for `--seeds A..B` (inclusive, A ≤ B) or `--seeds S,S,…` (each once): whole
/// seeds from 0 to 2⁶⁴−1, from 1 to 100 000 of them ([`SEEDS`]).
pub(super) fn seeds(s: &str) -> Result<SeedList, String> {
    let form = "A..B (inclusive) or a list S,S,…";
    let seed = |t: &str| {
        t.trim().parse::<u64>().map_err(|_| {
            format!(
                "`{}` is not a seed; {form} of whole numbers from 0 to {}",
                t.trim(),
                u64::MAX
            )
        })
    };
    let too_many = |n: u128| {
        format!(
            "`{s}` is {n} seeds; {} takes from {} to {}",
            SEEDS.flag,
            SEEDS.range.start(),
            SEEDS.range.end()
        )
    };
    let list: Vec<u64> = if let Some((a, b)) = s.split_once("..") {
        let (a, b) = (seed(a)?, seed(b)?);
        if b < a {
            return Err(format!("`{s}`: in A..B, A must not be above B"));
        }
        let n = u128::from(b - a) + 1;
        if n > *SEEDS.range.end() as u128 {
            return Err(too_many(n));
        }
        (a..=b).collect()
    } else {
        let list = s.split(',').map(seed).collect::<Result<Vec<u64>, _>>()?;
        for (i, x) in list.iter().enumerate() {
            if list[..i].contains(x) {
                return Err(format!("`{s}`: seed {x} is given twice"));
            }
        }
        list
    };
    SEEDS
        .check_count(list.len() as u64)
        .map_err(|_| too_many(list.len() as u128))?;
    Ok(SeedList(list))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_range_takes_its_ends_and_refuses_beyond() {
        assert_eq!(VIEW_SPEED.check(0.01), Ok(0.01));
        assert_eq!(VIEW_SPEED.check(10_000.0), Ok(10_000.0));
        for bad in [1e-300, 0.0099, 10_000.1, f64::NAN, f64::INFINITY, -1.0] {
            let e = VIEW_SPEED.check(bad).unwrap_err();
            assert!(
                e.starts_with("--view-speed") && e.contains("[0.01, 10000]"),
                "{e}"
            );
        }
        assert!(TIME_S.check(0.0).unwrap_err().contains("(0, 86400] s"));
        assert_eq!(TIME_S.check(86_400.0), Ok(86_400.0));
        assert!(TIME_S.check(86_400.001).is_err());
        assert_eq!(WAIT_S.check(1e-9), Ok(1e-9));
    }

    #[test]
    fn counts_are_whole_numbers_in_range() {
        let budget = count(&BUDGET);
        assert_eq!(budget("1"), Ok(1));
        assert_eq!(budget("10000000"), Ok(10_000_000));
        assert!(budget("0").unwrap_err().contains("from 1 to 10000000"));
        assert!(budget("10000001").is_err());
        assert!(budget("-3").unwrap_err().contains("not a whole number"));
        let jobs = count(&JOBS);
        assert_eq!(jobs("256"), Ok(256));
        assert!(jobs("257").is_err() && jobs("0").is_err());
    }

    #[test]
    fn seeds_are_a_range_or_a_list() {
        assert_eq!(seeds("1..3"), Ok(SeedList(vec![1, 2, 3])));
        assert_eq!(seeds("9,1,5"), Ok(SeedList(vec![9, 1, 5])));
        assert_eq!(seeds("7"), Ok(SeedList(vec![7])));
        let top = format!("{0}..{0}", u64::MAX);
        assert_eq!(seeds(&top), Ok(SeedList(vec![u64::MAX])));
        assert!(seeds("3..1").unwrap_err().contains("A must not be above B"));
        assert!(seeds("1,2,1")
            .unwrap_err()
            .contains("seed 1 is given twice"));
        assert!(seeds("1..100001").unwrap_err().contains("from 1 to 100000"));
        assert!(seeds("0..18446744073709551615").is_err());
        for bad in ["", "a..b", "1..", "-1,2", "1.5", "1,,2"] {
            assert!(seeds(bad).unwrap_err().contains("is not a seed"), "{bad}");
        }
    }

    #[test]
    fn numbers_name_their_range() {
        let speed = number(&VIEW_SPEED);
        assert_eq!(speed("4"), Ok(4.0));
        assert_eq!(
            speed("1e-300").unwrap_err(),
            "must be a number in [0.01, 10000]"
        );
        assert!(speed("fast")
            .unwrap_err()
            .starts_with("`fast` is not a number"));
    }
}
