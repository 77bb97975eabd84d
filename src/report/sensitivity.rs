//! The report page of a sensitivity analysis. (Placeholder: filled in by the sensitivity integration.)

use super::Contribution;
use alignlab_scenario::SensitivityScenario;
use std::path::Path;

pub fn write(
    _stem: &str,
    _scenario: &SensitivityScenario,
    _dir: &Path,
) -> anyhow::Result<Contribution> {
    anyhow::bail!("the sensitivity report page is not built yet")
}
