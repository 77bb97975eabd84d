//! The report page of a subsets analysis. (Placeholder: filled in by the subsets integration.)

use super::Contribution;
use alignlab_scenario::SubsetsScenario;
use std::path::Path;

pub fn write(
    _stem: &str,
    _scenario: &SubsetsScenario,
    _dir: &Path,
) -> anyhow::Result<Contribution> {
    anyhow::bail!("the subsets report page is not built yet")
}
