//! `hil-runner search` on a `[[robots]]` scenario: the robots as the search sees them (names,
//! rigid bodies, resolved starts), and the scenario a fleet plan makes — the scenario's text
//! with the `--set` and world overrides applied, then the plan's robots written into its
//! `[[robots]]` tables ([`crate::model::fleet_plan::apply_fleet_plan`]). That table is what
//! each run loads and what `minimal.toml` is written from, so the reproducer is the scenario
//! the last run ran.

use std::path::Path;

use crate::error::RunError;
use crate::model::fleet_plan::{apply_fleet_plan, RobotAt};
use crate::model::scenario::{overridden_table, parse_located, Scenario};
use crate::model::search_space::Plan;
use crate::model::setup::{InputKind, Setup};

/// A fleet search's base: the scenario's text and its robots.
pub(super) struct FleetBase {
    text: String,
    pub(super) robots: Vec<RobotAt>,
    /// How far apart two perturbed starts stay: a body and a near miss (m).
    pub(super) clearance_m: f64,
}

impl FleetBase {
    /// Resolves `base`'s robots (reading their routes) and reads its text.
    pub(super) fn new(base: &Scenario) -> Result<FleetBase, RunError> {
        let robots = Setup::resolve_fleet(base)?
            .into_iter()
            .map(|r| RobotAt {
                name: r.name,
                agent: r.agent,
                start: [r.setup.start.x, r.setup.start.y, r.setup.start.theta],
            })
            .collect();
        let text =
            crate::io::input::read_input(&base.path, InputKind::Scenario).map_err(|source| {
                RunError::Scenario(crate::error::ScenarioError::Read {
                    path: base.path.clone(),
                    source,
                })
            })?;
        let world = base.file.world;
        Ok(FleetBase {
            text,
            robots,
            clearance_m: world.robot_diameter_m + world.near_miss_m,
        })
    }

    /// The scenario table `plan` makes, with `overrides` (the search's `--set`, the plan's
    /// seed and world faults) applied first.
    pub(super) fn table(
        &self,
        path: &Path,
        overrides: &[String],
        plan: &Plan,
    ) -> Result<toml::Table, RunError> {
        let mut table = overridden_table(path, &self.text, overrides)?;
        apply_fleet_plan(&mut table, plan, &self.robots)
            .map_err(|e| RunError::Config(format!("{}: {e}", path.display())))?;
        Ok(table)
    }

    /// The scenario `plan` makes, loaded as if it were the file at `path` (its relative paths
    /// resolve against the scenario's folder).
    pub(super) fn scenario(
        &self,
        path: &Path,
        overrides: &[String],
        plan: &Plan,
    ) -> Result<Scenario, RunError> {
        let table = self.table(path, overrides, plan)?;
        let text = toml::to_string(&table)
            .map_err(|e| RunError::Config(format!("{}: {e}", path.display())))?;
        let located = parse_located(path, &text, &[])?;
        Ok(Scenario::from_located(path, located, &[]))
    }
}
