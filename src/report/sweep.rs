//! The report page of a sweep analysis. (Placeholder: filled in by the sweep integration.)

use super::Contribution;
use alignlab_scenario::SweepScenario;
use std::path::Path;

pub fn write(_stem: &str, _scenario: &SweepScenario, _dir: &Path) -> anyhow::Result<Contribution> {
    anyhow::bail!("the sweep report page is not built yet")
}
