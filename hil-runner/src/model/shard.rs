//! `--shard I/N`: one of N machines' share of a `run` or a `search`, and the rule that makes
//! the share the same on every machine. Shard I (1-based) of N takes the items at the
//! 0-based positions I-1, I-1+N, I-1+2N, … — of the sorted scenario paths for `run`, of the
//! seeded plan sequence for `search` (plan indices are 0-based, as in `search.jsonl`).

use std::fmt;

/// The most shards a run or a search is split into.
pub const MAX_SHARDS: u32 = 1000;

/// Shard `index` of `count`, 1 ≤ index ≤ count ≤ [`MAX_SHARDS`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Shard {
    pub index: u32,
    pub count: u32,
}

impl Shard {
    /// `I/N` with whole numbers 1 ≤ I ≤ N ≤ 1000, else why not.
    pub fn parse(text: &str) -> Result<Shard, String> {
        let range = format!("must be I/N with whole numbers 1 ≤ I ≤ N ≤ {MAX_SHARDS}");
        let (i, n) = text
            .trim()
            .split_once('/')
            .ok_or_else(|| format!("`{text}` is not I/N; {range}"))?;
        let whole = |s: &str| s.trim().parse::<u32>().ok();
        match (whole(i), whole(n)) {
            (Some(index), Some(count)) if 1 <= index && index <= count && count <= MAX_SHARDS => {
                Ok(Shard { index, count })
            }
            _ => Err(format!("`{text}`: {range}")),
        }
    }

    /// Whether the item at 0-based `position` is this shard's.
    pub fn takes(&self, position: usize) -> bool {
        position % self.count as usize == (self.index - 1) as usize
    }

    /// The 0-based position of this shard's `k`-th (0-based) item.
    pub fn position(&self, k: u64) -> u64 {
        u64::from(self.index - 1) + k * u64::from(self.count)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_range_and_refuses_beyond() {
        assert_eq!(Shard::parse("1/1"), Ok(Shard { index: 1, count: 1 }));
        assert_eq!(
            Shard::parse("1000/1000"),
            Ok(Shard {
                index: 1000,
                count: 1000
            })
        );
        for bad in [
            "0/3", "4/3", "1/1001", "1/0", "-1/3", "1.5/3", "3", "a/b", "", "1/3/4",
        ] {
            let e = Shard::parse(bad).unwrap_err();
            assert!(e.contains("1 ≤ I ≤ N ≤ 1000"), "{bad}: {e}");
        }
    }

    #[test]
    fn shards_partition_positions() {
        let shards: Vec<Shard> = (1..=3).map(|index| Shard { index, count: 3 }).collect();
        for p in 0..20 {
            assert_eq!(shards.iter().filter(|s| s.takes(p)).count(), 1);
        }
        assert_eq!(shards[1].position(0), 1);
        assert_eq!(shards[1].position(2), 7);
        assert!(shards[1].takes(7));
    }
}
