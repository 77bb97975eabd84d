//! The report page of a filter analysis. (Placeholder: filled in by the filter integration.)

use super::Contribution;
use alignlab_scenario::FilterScenario;
use std::path::Path;

pub fn write(_stem: &str, _scenario: &FilterScenario, _dir: &Path) -> anyhow::Result<Contribution> {
    anyhow::bail!("the filter report page is not built yet")
}
