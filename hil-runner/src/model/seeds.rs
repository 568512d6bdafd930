//! Per-component seeds split from the run seed, so each part of a run draws
//! from its own ChaCha stream and adding a draw in one part never shifts
//! another's.

use robot_wire::hash::{fnv1a, splitmix64};

/// The seeds of one run's components.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Seeds {
    /// fake-robotat: mocap noise and network faults.
    pub robotat: u64,
    /// fake-3pi: wheel slip, encoder noise and serial faults.
    pub robot: u64,
    /// The runner's own draws (the remote controller's initial heading).
    pub runner: u64,
    /// The Wi-Fi link's delays ([`crate::model::link`]).
    pub link: u64,
}

impl Seeds {
    /// Splits `run_seed` into one seed per component.
    pub fn split(run_seed: u64) -> Seeds {
        Seeds {
            robotat: derive(run_seed, "fake-robotat"),
            robot: derive(run_seed, "fake-3pi"),
            runner: derive(run_seed, "hil-runner"),
            link: derive(run_seed, "wifi-link"),
        }
    }
}

/// The seed of `component` in a run seeded with `run_seed`: FNV-1a of the
/// name mixed with the run seed through SplitMix64 (stable across platforms
/// and releases, unlike `std`'s hashers).
pub fn derive(run_seed: u64, component: &str) -> u64 {
    splitmix64(run_seed ^ fnv1a(component.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn components_get_distinct_stable_seeds() {
        let s = Seeds::split(7);
        assert_ne!(s.robotat, s.robot);
        assert_ne!(s.robot, s.runner);
        assert_ne!(s.runner, s.link);
        assert_eq!(s, Seeds::split(7));
        assert_ne!(Seeds::split(8).robotat, s.robotat);
    }
}
